//! The diagnosis scored on a synthetic set: calibration of the stated false-alarm probability on
//! healthy records, and detection power against SNR and defect size on faulted ones.
//!
//! * [`score_set`] simulates every case of a [`SyntheticSpec`] and diagnoses it, on `threads`
//!   threads; each record is simulated, diagnosed and dropped (only its verdicts are kept), so
//!   the memory is a few records whatever the size of the set, and the result is the same for
//!   any number of threads (cases are independent and collected in case order).
//! * [`Calibration::of`]: on the healthy records, the number of "present" verdicts against what
//!   the stated threshold predicts — `tests × fault_false_alarm`, with the 95 % quantile of
//!   that binomial law as the bound — and, for a grid of levels α, the fraction of tests whose
//!   stated probability is ≤ α (a fault's, and each harmonic line's) with a Wilson 95 % interval
//!   (E. B. Wilson, JASA 22 (1927) 209–212). Under the noise model a calibrated test has
//!   observed ≤ α.
//! * [`power_cells`]: per (fault, defect length, SNR) the fraction found present and the
//!   fraction with a wrong class present; [`snr_for_power`] the SNR at which a (fault, length)
//!   reaches a power (linear interpolation on the SNR grid).
//! * [`absent_limit_checks`]: on every faulted record whose true fault is called "absent", the
//!   stated detection limit against the truth — the fault's lines in the same record simulated
//!   without its noise, read in the limit's band: an honest limit is one the noise-free fault
//!   does not reach (at most `min_harmonics − 1` of its harmonics at the amplitude at which
//!   each is called with the detection probability).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use bearing_diagnosis::{diagnose, DiagnosisOptions, FaultKind, Status, Verdict};

use crate::benchmark::{machine_of, truth_kind};
use crate::manifest::{RecordEntry, RecordFault};
use crate::synthetic::{synthesize, SyntheticSpec};
use crate::{DatasetError, RecordProblem};

/// One scored synthetic record: its entry (with the truth) and the verdicts.
#[derive(Debug, Clone)]
pub struct ScoredRecord {
    /// The manifest entry of the record.
    pub entry: RecordEntry,
    /// One verdict per fault type.
    pub verdicts: Vec<Verdict>,
}

impl ScoredRecord {
    /// The fault types found present.
    pub fn present(&self) -> Vec<FaultKind> {
        bearing_diagnosis::present_faults(&self.verdicts)
    }
    /// Whether the true fault is present.
    pub fn found(&self) -> bool {
        truth_kind(self.entry.fault).is_some_and(|t| self.present().contains(&t))
    }
    /// Whether a fault type other than the truth is present.
    pub fn wrong_class(&self) -> bool {
        let t = truth_kind(self.entry.fault);
        self.present().iter().any(|&f| Some(f) != t)
    }
}

/// Simulates and diagnoses every case of `spec` on `threads` threads (≥ 1); `progress(done,
/// total)` is called after each record, from the worker threads.
pub fn score_set(
    spec: &SyntheticSpec,
    options: &DiagnosisOptions,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<ScoredRecord>, DatasetError> {
    let n = spec.n_cases();
    spec.case(0)?; // validates the spec before any thread starts
    score_in_parallel(n, threads, progress, |i| score_case(spec, i, options))
}

/// `score(i)` for every i < n on `threads` threads, in index order whatever the thread count;
/// the first error (in index order) stops the workers from taking more cases and is returned.
pub(crate) fn score_in_parallel<T: Send>(
    n: usize,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    score: impl Fn(usize) -> Result<T, DatasetError> + Sync,
) -> Result<Vec<T>, DatasetError> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<T, DatasetError>>>> =
        Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = score(i);
                let failed = r.is_err();
                if let Ok(mut s) = slots.lock() {
                    s[i] = Some(r);
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, n);
                if failed {
                    next.store(n, Ordering::Relaxed);
                }
            });
        }
    });
    let slots = slots.into_inner().unwrap_or_default();
    slots.into_iter().flatten().collect()
}

/// Case `i` simulated and diagnosed.
pub fn score_case(
    spec: &SyntheticSpec,
    i: usize,
    options: &DiagnosisOptions,
) -> Result<ScoredRecord, DatasetError> {
    let case = spec.case(i)?;
    let x = synthesize(&case)?;
    let machine = machine_of(&case.entry)?;
    let d = diagnose(&x, case.entry.sample_rate_hz, &machine, options).map_err(|e| {
        DatasetError::Record {
            id: bearing_io::excerpt(&case.entry.id),
            problem: RecordProblem::Diagnosis(e),
        }
    })?;
    Ok(ScoredRecord {
        entry: case.entry,
        verdicts: d.verdicts,
    })
}

/// The stated detection limit of an "absent" verdict against the noise-free truth.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCheck {
    /// The record's manifest id.
    pub id: String,
    /// The true fault.
    pub fault: FaultKind,
    /// The record's SNR, dB.
    pub snr_db: f64,
    /// Per harmonic of the limit.
    pub harmonics: Vec<LineCheck>,
    /// The options' `min_harmonics`: a limit is contradicted when [`LimitCheck::reached`] is
    /// at least this.
    pub min_harmonics: usize,
}

/// One harmonic of a [`LimitCheck`] (amplitudes of the raw squared envelope spectrum, units²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineCheck {
    /// The harmonic.
    pub harmonic: u32,
    /// The line at which it alone reaches the test's level (called about half the time).
    pub threshold: f64,
    /// The line at which it is called with the detection probability.
    pub detected: f64,
    /// The noise-free record's line there (the largest bin of its fault band).
    pub noise_free: f64,
}

impl LimitCheck {
    /// Harmonics whose noise-free line reaches the amplitude at which it is called with the
    /// detection probability ([`bearing_diagnosis::DetectionLimit::harmonics_detected`]).
    pub fn reached(&self) -> usize {
        self.harmonics
            .iter()
            .filter(|h| h.noise_free >= h.detected)
            .count()
    }
    /// Whether the noise-free fault stays below the stated limit.
    pub fn honest(&self) -> bool {
        self.reached() < self.min_harmonics
    }
}

/// [`LimitCheck`] of every faulted record of `records` (scored from `spec`) whose true fault is
/// absent with a detection limit: the case simulated again without its noise (the same draws
/// otherwise), its raw squared envelope spectrum in the limit's band (Hann window, as the
/// diagnosis reads it), and per harmonic of the limit the largest bin of that harmonic's fault
/// band.
///
/// # Errors
/// A case that cannot be rebuilt or simulated, or a band outside the record.
pub fn absent_limit_checks(
    spec: &SyntheticSpec,
    records: &[ScoredRecord],
    options: &DiagnosisOptions,
) -> Result<Vec<LimitCheck>, DatasetError> {
    let mut out = Vec::new();
    for r in records {
        let (Some(kind), Some(truth)) = (truth_kind(r.entry.fault), r.entry.truth.as_ref()) else {
            continue;
        };
        let Some(v) = r
            .verdicts
            .iter()
            .find(|v| v.fault == kind && v.status == Status::Absent)
        else {
            continue;
        };
        let Some(limit) = &v.detection_limit else {
            continue;
        };
        let mut case = spec.case(truth.case)?;
        if let Some(m) = case.scenario.measurement.as_mut() {
            m.noise = None;
        }
        let harmonics =
            noise_free_lines(synthesize(&case)?, &case.entry, v, limit).map_err(|problem| {
                DatasetError::Record {
                    id: bearing_io::excerpt(&r.entry.id),
                    problem,
                }
            })?;
        out.push(LimitCheck {
            id: r.entry.id.clone(),
            fault: kind,
            snr_db: truth.snr_db,
            harmonics,
            min_harmonics: options.min_harmonics as usize,
        });
    }
    Ok(out)
}

/// Per harmonic of `limit`: its amplitudes and the noise-free record's largest bin in that
/// harmonic's fault band of `v` (the record prepared as the diagnosis prepares it).
fn noise_free_lines(
    mut clean: Vec<f64>,
    entry: &RecordEntry,
    v: &Verdict,
    limit: &bearing_diagnosis::DetectionLimit,
) -> Result<Vec<LineCheck>, RecordProblem> {
    let mut a = bearing_signal::SpectrumAnalyzer::new();
    bearing_diagnosis::preprocess_in_place(&mut clean, bearing_diagnosis::Prewhiten::None, &mut a)?;
    let spectrum = a.record_spectrum(&clean, entry.sample_rate_hz)?;
    let band = bearing_signal::Band {
        low_hz: limit.band_hz[0],
        high_hz: limit.band_hz[1],
    };
    let ses = a
        .band_squared_envelope_spectrum(&spectrum, &band, bearing_signal::Window::Hann)?
        .spectrum;
    Ok(limit
        .harmonics
        .iter()
        .zip(&limit.harmonics_detected)
        .filter_map(|(&(harmonic, threshold), &(_, detected))| {
            let line = v
                .harmonics
                .iter()
                .find(|e| e.line.harmonic == harmonic)
                .map(|e| e.line.band_hz)?;
            let (_, noise_free) = ses.peak_in(line[0], line[1])?;
            Some(LineCheck {
                harmonic,
                threshold,
                detected,
                noise_free,
            })
        })
        .collect())
}

/// The fault types a record is scored on (the cage has no seeded fault in the sets).
pub const SCORED_KINDS: [FaultKind; 3] =
    [FaultKind::OuterRace, FaultKind::InnerRace, FaultKind::Ball];

/// Levels α of the calibration table.
pub const ALPHAS: [f64; 7] = [1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.2, 0.5];

/// One row of a calibration table: of `tests` tests, `observed` had a stated probability ≤ α.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationRow {
    /// The level α.
    pub alpha: f64,
    /// Number of tests.
    pub tests: usize,
    /// Tests with stated probability ≤ α.
    pub observed: usize,
    /// Wilson 95 % interval of the observed fraction.
    pub interval: (f64, f64),
}

/// Calibration on the healthy records of a scored set.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Healthy records.
    pub records: usize,
    /// Fault tests on them (verdicts present or absent, and balls without lines, which carry a
    /// detection limit; other inconclusive ones state no probability).
    pub tests: usize,
    /// "present" verdicts among them.
    pub present: usize,
    /// The threshold `fault_false_alarm`.
    pub threshold: f64,
    /// The 95 % quantile of Binomial(tests, threshold): the bound `present` must not exceed.
    pub bound_95: usize,
    /// The faults' stated probabilities against α.
    pub faults: Vec<CalibrationRow>,
    /// Each testable harmonic line's stated probability against α.
    pub lines: Vec<CalibrationRow>,
    /// The same per fault family (the healthy model has a real line at the varying-compliance
    /// frequency, which for a fixed outer race is BPFO: its family is shown apart).
    pub lines_by_fault: Vec<(FaultKind, Vec<CalibrationRow>)>,
}

impl Calibration {
    /// The calibration of the healthy records among `records`.
    #[must_use]
    pub fn of(records: &[ScoredRecord], options: &DiagnosisOptions) -> Self {
        let healthy: Vec<&ScoredRecord> = records
            .iter()
            .filter(|r| r.entry.fault == RecordFault::Healthy)
            .collect();
        let mut fault_p = Vec::new();
        let mut line_p = Vec::new();
        let mut by_fault: Vec<(FaultKind, Vec<f64>)> =
            SCORED_KINDS.iter().map(|&k| (k, Vec::new())).collect();
        for r in &healthy {
            for v in r
                .verdicts
                .iter()
                .filter(|v| SCORED_KINDS.contains(&v.fault))
            {
                if v.status != Status::Inconclusive || v.detection_limit.is_some() {
                    fault_p.push(v.false_alarm_probability);
                }
                for h in &v.harmonics {
                    if h.line.masked_by.is_none() {
                        if let Some(m) = h.line.metrics {
                            line_p.push(m.false_alarm_probability);
                            if let Some(b) = by_fault.iter_mut().find(|b| b.0 == v.fault) {
                                b.1.push(m.false_alarm_probability);
                            }
                        }
                    }
                }
            }
        }
        let present = healthy
            .iter()
            .map(|r| {
                r.present()
                    .iter()
                    .filter(|f| SCORED_KINDS.contains(f))
                    .count()
            })
            .sum();
        let threshold = options.fault_false_alarm;
        Calibration {
            records: healthy.len(),
            tests: fault_p.len(),
            present,
            threshold,
            bound_95: binomial_quantile(fault_p.len(), threshold, 0.95),
            faults: table(&fault_p),
            lines: table(&line_p),
            lines_by_fault: by_fault.iter().map(|(k, p)| (*k, table(p))).collect(),
        }
    }

    /// Whether the present verdicts stay within the bound.
    #[must_use]
    pub fn holds(&self) -> bool {
        self.present <= self.bound_95
    }
}

fn table(p: &[f64]) -> Vec<CalibrationRow> {
    ALPHAS
        .iter()
        .map(|&alpha| {
            let observed = p.iter().filter(|&&v| v <= alpha).count();
            CalibrationRow {
                alpha,
                tests: p.len(),
                observed,
                interval: wilson_interval(observed, p.len()),
            }
        })
        .collect()
}

/// The Wilson score interval of k successes in n trials at 95 % (z = 1.959964).
#[must_use]
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_964;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// The smallest k with P(X ≤ k) ≥ q for X ~ Binomial(n, p) (pmf by the recurrence
/// pmf(k+1) = pmf(k) (n−k)/(k+1) · p/(1−p), from pmf(0) = (1−p)^n in logs).
#[must_use]
pub fn binomial_quantile(n: usize, p: f64, q: f64) -> usize {
    if p <= 0.0 || n == 0 {
        return 0;
    }
    if p >= 1.0 {
        return n;
    }
    let mut pmf = (n as f64 * (-p).ln_1p()).exp();
    let mut cdf = pmf;
    let mut k = 0usize;
    while cdf < q && k < n {
        pmf *= (n - k) as f64 / (k + 1) as f64 * p / (1.0 - p);
        k += 1;
        cdf += pmf;
    }
    k
}

/// Detection on one (fault, defect length, SNR) cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerCell {
    /// The true fault.
    pub fault: RecordFault,
    /// Spall length, m.
    pub length_m: f64,
    /// SNR, dB.
    pub snr_db: f64,
    /// Records.
    pub records: usize,
    /// Records with the true fault present.
    pub found: usize,
    /// Records with another fault type present.
    pub wrong_class: usize,
}

impl PowerCell {
    /// found / records.
    #[must_use]
    pub fn power(&self) -> f64 {
        self.found as f64 / self.records.max(1) as f64
    }
}

/// The cells of the faulted records, in the order of first appearance.
#[must_use]
pub fn power_cells(records: &[ScoredRecord]) -> Vec<PowerCell> {
    let mut cells: Vec<PowerCell> = Vec::new();
    for r in records
        .iter()
        .filter(|r| r.entry.fault != RecordFault::Healthy)
    {
        let Some(t) = &r.entry.truth else { continue };
        let pos = cells.iter().position(|c| {
            c.fault == r.entry.fault && c.length_m == t.defect_length_m && c.snr_db == t.snr_db
        });
        let i = pos.unwrap_or_else(|| {
            cells.push(PowerCell {
                fault: r.entry.fault,
                length_m: t.defect_length_m,
                snr_db: t.snr_db,
                records: 0,
                found: 0,
                wrong_class: 0,
            });
            cells.len() - 1
        });
        cells[i].records += 1;
        cells[i].found += usize::from(r.found());
        cells[i].wrong_class += usize::from(r.wrong_class());
    }
    cells
}

/// The lowest SNR at which (fault, length) reaches `power`, by linear interpolation between the
/// SNRs of the grid (None when no SNR of the grid reaches it).
#[must_use]
pub fn snr_for_power(
    cells: &[PowerCell],
    fault: RecordFault,
    length_m: f64,
    power: f64,
) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = cells
        .iter()
        .filter(|c| c.fault == fault && c.length_m == length_m)
        .map(|c| (c.snr_db, c.power()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first = pts.iter().position(|p| p.1 >= power)?;
    if first == 0 {
        return Some(pts[0].0);
    }
    let (a, b) = (pts[first - 1], pts[first]);
    Some(a.0 + (power - a.1) / (b.1 - a.1) * (b.0 - a.0))
}

/// Every healthy record of the manifests in `dirs` cut into consecutive segments of
/// `segment_s` seconds (the remainder dropped), each diagnosed as a record of its own: the
/// measured counterpart of the synthetic calibration. A segment's entry is its record's with
/// `#k` appended to the id and `samples` set to the segment's length. One record in memory at a
/// time.
pub fn score_measured_segments(
    dirs: &[std::path::PathBuf],
    segment_s: f64,
    options: &DiagnosisOptions,
) -> Result<Vec<ScoredRecord>, DatasetError> {
    let mut out = Vec::new();
    for dir in dirs {
        if !dir.join("manifest.ron").exists() {
            continue;
        }
        for entry in crate::read_manifest(dir)? {
            if entry.fault != RecordFault::Healthy {
                continue;
            }
            let x = crate::load_samples(dir, &entry)?;
            let machine = machine_of(&entry)?;
            let len = (segment_s * entry.sample_rate_hz).round() as usize;
            for (k, seg) in x.chunks_exact(len.max(1)).enumerate() {
                let id = format!("{}#{k}", entry.id);
                let d = diagnose(seg, entry.sample_rate_hz, &machine, options).map_err(|e| {
                    DatasetError::Record {
                        id: bearing_io::excerpt(&id),
                        problem: RecordProblem::Diagnosis(e),
                    }
                })?;
                let mut e = entry.clone();
                e.id = id;
                e.samples = seg.len();
                out.push(ScoredRecord {
                    entry: e,
                    verdicts: d.verdicts,
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_quantile_matches_the_poisson_limit_and_exact_small_cases() {
        // Binomial(8000, 1e-4): mean 0.8; P(X ≤ 1) = 0.8088, P(X ≤ 2) = 0.9526.
        assert_eq!(binomial_quantile(8000, 1e-4, 0.95), 2);
        // Binomial(10, 0.5): P(X ≤ 7) = 0.9453, P(X ≤ 8) = 0.9893.
        assert_eq!(binomial_quantile(10, 0.5, 0.95), 8);
        assert_eq!(binomial_quantile(10, 0.0, 0.95), 0);
    }

    #[test]
    fn wilson_interval_contains_the_fraction_and_matches_a_published_value() {
        // Wilson's interval for 0 of 10: (0, 0.2775) (Agresti & Coull, Am. Stat. 52 (1998) 119).
        let (lo, hi) = wilson_interval(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-3, "{hi}");
        let (lo, hi) = wilson_interval(30, 100);
        assert!(
            lo < 0.3 && hi > 0.3 && (hi - lo - 0.1758).abs() < 2e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn snr_for_power_interpolates_between_grid_points() {
        let cell = |snr, found| PowerCell {
            fault: RecordFault::OuterRace,
            length_m: 1e-4,
            snr_db: snr,
            records: 10,
            found,
            wrong_class: 0,
        };
        let cells = [cell(-10.0, 0), cell(-5.0, 5), cell(0.0, 10)];
        let s = snr_for_power(&cells, RecordFault::OuterRace, 1e-4, 0.9).unwrap();
        assert!((s - (-1.0)).abs() < 1e-12, "{s}");
        assert_eq!(snr_for_power(&cells, RecordFault::Ball, 1e-4, 0.9), None);
    }
}
