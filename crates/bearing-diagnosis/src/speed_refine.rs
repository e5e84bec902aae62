//! A constant speed that is only roughly known (a nameplate speed, an induction motor's slip): the
//! shaft speed refined from the record's own shaft lines before the fault lines are looked for.
//!
//! The speed given is `f_0` (the turning race's rate) within ± `tolerance` (a fraction). The
//! shaft harmonics `h·f_r`, h = 1..=[`SPEED_HARMONICS`], are looked for in the raw record's power
//! spectrum `P_k = |X_k|²`: for every candidate rate `f` on a grid of step `Δf/(2H)` (Δf the bin
//! width) over `f_0 (1 ± tolerance)`, the statistic is
//!
//! `S(f) = Σ_h P(round(h f / Δf)) / m_h`,
//!
//! with `m_h` the median power over the search range of harmonic h, widened to three times its
//! width (a robust noise floor: a line takes a few bins of it). Bins within two bins of a mains
//! harmonic count as 0 (no evidence). The estimate is the `f` of largest `S`.
//!
//! **Stated, not assumed.** In noise alone each `P/m · ln 2` is an exponential of mean 1 (a
//! periodogram bin; the median of an exponential is ln 2 times its mean), so their sum over H
//! harmonics is a Gamma(H, 1) variable with tail `Q(H, s) = e^{-s} Σ_{j<H} s^j / j!`. The largest
//! of `M` candidates — `M` the bins the range spans at the highest harmonic, the candidates that
//! can be told apart — passes `s` with probability at most `M · Q(H, s)` (Bonferroni). The speed
//! is refined only when that probability is at most the diagnosis's per-line threshold
//! ([`DiagnosisOptions::line_false_alarm`]); otherwise the given speed is kept and every fault
//! band is widened by the tolerance (`slip + tolerance`), whose extra bins the bands'
//! false-alarm probabilities count, so the verdicts' stated probabilities stay true either way.
//! The estimate uses the shaft lines only, not the fault lines, so it adds no search to the fault
//! test itself.

use crate::error::Result;
use crate::machine::Machine;
use crate::options::DiagnosisOptions;
use bearing_signal::RecordSpectrum;
use serde::{Deserialize, Serialize};

/// Shaft harmonics whose power the speed statistic sums.
pub const SPEED_HARMONICS: u32 = 3;

/// The speed the diagnosis used when the given one was only roughly known
/// ([`DiagnosisOptions::speed_tolerance`] > 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedEstimate {
    /// The speed given, rpm.
    pub given_rpm: f64,
    /// Its tolerance, a fraction (the search range is `given_rpm · (1 ± tolerance)`).
    pub tolerance: f64,
    /// The speed the diagnosis used, rpm: the refined speed, or the given one.
    pub rpm: f64,
    /// Whether the speed was refined from the record's shaft lines.
    pub refined: bool,
    /// Refined: half a bin of the highest harmonic, in rpm of the turning race; kept: the
    /// tolerance, in rpm.
    pub uncertainty_rpm: f64,
    /// The probability that noise alone gives shaft lines as strong somewhere in the range.
    pub false_alarm_probability: f64,
    /// The slip allowance of the fault bands: the option's, widened by the tolerance when the
    /// speed was kept.
    pub slip_used: f64,
    /// What was done, in words.
    pub reason: String,
}

/// The machine and options the diagnosis runs with, and what was estimated: unchanged (and no
/// estimate) with a tolerance of 0.
pub(crate) fn refined_inputs(
    raw: &RecordSpectrum,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<(Machine, DiagnosisOptions, Option<SpeedEstimate>)> {
    if options.speed_tolerance <= 0.0 {
        return Ok((*machine, *options, None));
    }
    let est = estimate_speed(raw, machine, options)?;
    let (mut m, mut o) = (*machine, *options);
    m.speed_rpm = est.rpm;
    o.slip = est.slip_used;
    Ok((m, o, Some(est)))
}

/// The shaft speed of the record within `machine.speed_rpm · (1 ± options.speed_tolerance)`
/// (module docs).
///
/// # Errors
/// [`crate::DiagnosisError::InvalidParameter`] naming the option or machine field out of range
/// (the tolerance must lie in 0..=0.2).
pub fn estimate_speed(
    raw: &RecordSpectrum,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<SpeedEstimate> {
    options.check()?;
    machine.check()?;
    let (given_rpm, tol) = (machine.speed_rpm, options.speed_tolerance);
    let estimate = |rpm: f64, uncertainty_rpm: f64, p: f64, reason: String| SpeedEstimate {
        given_rpm,
        tolerance: tol,
        rpm,
        refined: false,
        uncertainty_rpm,
        false_alarm_probability: p,
        slip_used: options.slip,
        reason,
    };
    let kept = |p: f64, why: String| {
        let slip_used = options.slip + tol;
        SpeedEstimate {
            slip_used,
            ..estimate(
                given_rpm,
                given_rpm * tol,
                p,
                format!(
                    "{why}: the given {given_rpm} rpm kept, the fault bands widened by ±{:.1} % \
                     (slip {:.1} %)",
                    100.0 * tol,
                    100.0 * slip_used
                ),
            )
        }
    };
    let Some(search) = ShaftSearch::new(raw, machine, tol) else {
        return Ok(kept(
            1.0,
            "the record cannot resolve the shaft harmonics".into(),
        ));
    };
    let (f_best, s_best) = search.best();
    // Never stated as 0 (as the verdicts' probabilities, clamped at 1e-300).
    let q = gamma_tail(SPEED_HARMONICS, s_best * std::f64::consts::LN_2);
    let p = (search.candidates() as f64 * q).clamp(1e-300, 1.0);
    if p > options.line_false_alarm {
        let why = format!(
            "no shaft line stands out within ±{:.1} % (p = {p:.1e})",
            100.0 * tol
        );
        return Ok(kept(p, why));
    }
    let rpm = 60.0 * f_best;
    let uncertainty_rpm = 60.0 * search.bin_hz / (2.0 * f64::from(SPEED_HARMONICS));
    let reason = format!(
        "refined from the shaft harmonics 1-{SPEED_HARMONICS} of the record: {rpm:.2} ± \
         {uncertainty_rpm:.2} rpm ({:+.2} % from the given {given_rpm} rpm; p = {p:.1e})",
        100.0 * (rpm / given_rpm - 1.0)
    );
    Ok(SpeedEstimate {
        refined: true,
        ..estimate(rpm, uncertainty_rpm, p, reason)
    })
}

/// The shaft-line search over one record (module docs).
struct ShaftSearch {
    /// `P_k / m_h` per harmonic, over the bins of its range: (first bin, normalised powers).
    ranges: Vec<(usize, Vec<f64>)>,
    bin_hz: f64,
    lo_hz: f64,
    hi_hz: f64,
}

impl ShaftSearch {
    /// `None` when the range at the first harmonic is under one bin wide, or a harmonic lies
    /// beyond the spectrum.
    fn new(raw: &RecordSpectrum, machine: &Machine, tol: f64) -> Option<Self> {
        let n = raw.samples;
        let bin_hz = raw.sample_rate_hz / n as f64;
        let f0 = machine.shaft_hz();
        let (lo_hz, hi_hz) = (f0 * (1.0 - tol), f0 * (1.0 + tol));
        if !bin_hz.is_finite() || bin_hz <= 0.0 || hi_hz - lo_hz < bin_hz {
            return None;
        }
        let nb = raw.bins.len();
        let power = |k: usize| raw.bins[k].norm_sqr();
        let mains = |k: usize| {
            machine.mains_hz.is_some_and(|m| {
                let f = k as f64 * bin_hz;
                let h = (f / m).round().max(1.0);
                (f - h * m).abs() <= 2.0 * bin_hz
            })
        };
        let mut ranges = Vec::new();
        for h in 1..=SPEED_HARMONICS {
            let h = f64::from(h);
            let k0 = (h * lo_hz / bin_hz).floor() as usize;
            let k1 = (h * hi_hz / bin_hz).ceil() as usize + 1;
            let w = k1 - k0;
            let (f0k, f1k) = (k0.saturating_sub(w).max(1), k1 + w);
            if f1k > nb || k0 == 0 {
                return None;
            }
            let mut floor: Vec<f64> = (f0k..f1k).filter(|&k| !mains(k)).map(power).collect();
            if floor.is_empty() {
                return None;
            }
            let mid = floor.len() / 2;
            let (_, m, _) = floor.select_nth_unstable_by(mid, f64::total_cmp);
            let m = m.max(f64::MIN_POSITIVE);
            let norm = (k0..k1)
                .map(|k| if mains(k) { 0.0 } else { power(k) / m })
                .collect();
            ranges.push((k0, norm));
        }
        Some(Self {
            ranges,
            bin_hz,
            lo_hz,
            hi_hz,
        })
    }

    /// The candidates that can be told apart: the bins of the highest harmonic's range.
    fn candidates(&self) -> usize {
        self.ranges.last().map_or(1, |(_, v)| v.len().max(1))
    }

    /// The candidate rate of largest statistic and the statistic, on the grid of step
    /// `Δf / (2H)`.
    fn best(&self) -> (f64, f64) {
        let step = self.bin_hz / (2.0 * f64::from(SPEED_HARMONICS));
        let count = ((self.hi_hz - self.lo_hz) / step).ceil() as usize + 1;
        let mut best = (self.lo_hz, f64::NEG_INFINITY);
        for i in 0..count {
            let f = (self.lo_hz + i as f64 * step).min(self.hi_hz);
            let s: f64 = self
                .ranges
                .iter()
                .enumerate()
                .map(|(h, (k0, v))| {
                    let k = ((h + 1) as f64 * f / self.bin_hz).round() as usize;
                    k.checked_sub(*k0)
                        .and_then(|i| v.get(i))
                        .copied()
                        .unwrap_or(0.0)
                })
                .sum();
            if s > best.1 {
                best = (f, s);
            }
        }
        best
    }
}

/// `Q(h, s) = P(Gamma(h, 1) > s) = e^{-s} Σ_{j<h} s^j / j!` (the sum of h exponentials of mean 1).
fn gamma_tail(h: u32, s: f64) -> f64 {
    if s <= 0.0 {
        return 1.0;
    }
    let (mut term, mut sum) = (1.0, 1.0);
    for j in 1..h {
        term *= s / f64::from(j);
        sum += term;
    }
    ((-s).exp() * sum).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bearing_kinematics::Geometry;
    use bearing_signal::SpectrumAnalyzer;
    use std::f64::consts::TAU;

    fn spectrum(x: &[f64], fs: f64) -> RecordSpectrum {
        SpectrumAnalyzer::new().record_spectrum(x, fs).unwrap()
    }

    /// Shaft harmonics at `fr` (amplitudes 0.2, 0.1, 0.05) in unit white noise, 10 s at 12 kHz.
    fn record(fr: f64, seed: u64) -> Vec<f64> {
        let fs = 12_000.0;
        let mut state = seed;
        let mut u = || bearing_testkit::lcg_uniform(&mut state);
        (0..120_000)
            .map(|i| {
                let t = i as f64 / fs;
                let shaft: f64 = [0.2, 0.1, 0.05]
                    .iter()
                    .enumerate()
                    .map(|(h, a)| a * (TAU * (h + 1) as f64 * fr * t + 0.3).cos())
                    .sum();
                // Uniform noise of unit variance.
                shaft + u() * 12f64.sqrt()
            })
            .collect()
    }

    fn options(tol: f64) -> DiagnosisOptions {
        DiagnosisOptions {
            speed_tolerance: tol,
            ..DiagnosisOptions::default()
        }
    }

    #[test]
    fn the_shaft_rate_is_found_within_the_tolerance() {
        // An induction motor at 1752 rpm given by its 1800 rpm nameplate (-2.7 %).
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1800.0);
        for seed in 1..4 {
            let raw = spectrum(&record(1752.0 / 60.0, seed), 12_000.0);
            let e = estimate_speed(&raw, &machine, &options(0.04)).unwrap();
            assert!(e.refined, "{e:?}");
            assert!((e.rpm - 1752.0).abs() <= e.uncertainty_rpm, "{e:?}");
            // Half a bin (0.1 Hz) of the third harmonic: 1 rpm.
            assert!((e.uncertainty_rpm - 1.0).abs() < 1e-9, "{e:?}");
            assert!(e.false_alarm_probability > 0.0 && e.false_alarm_probability < 1e-6);
            assert_eq!(e.slip_used, 0.02);
        }
    }

    #[test]
    fn in_noise_alone_the_speed_is_kept_and_the_bands_widened() {
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1800.0);
        let mut state = 9;
        let mut u = || bearing_testkit::lcg_uniform(&mut state);
        let mut kept = 0;
        for _ in 0..20 {
            let x: Vec<f64> = (0..120_000).map(|_| u()).collect();
            let e = estimate_speed(&spectrum(&x, 12_000.0), &machine, &options(0.04)).unwrap();
            if !e.refined {
                kept += 1;
                assert_eq!(e.rpm, 1800.0);
                assert!((e.slip_used - 0.06).abs() < 1e-12, "{e:?}");
                assert!(e.reason.contains("kept"), "{}", e.reason);
            }
        }
        // The stated rate is 1e-3 per record: all 20 noise records keep the given speed.
        assert_eq!(kept, 20);
    }

    #[test]
    fn the_gamma_tail_is_the_sum_of_exponentials() {
        // h = 1: e^{-s}; h = 2: (1 + s) e^{-s}; P(Gamma(3) > 0) = 1.
        assert!((gamma_tail(1, 2.0) - (-2.0f64).exp()).abs() < 1e-15);
        assert!((gamma_tail(2, 2.0) - 3.0 * (-2.0f64).exp()).abs() < 1e-15);
        assert_eq!(gamma_tail(3, 0.0), 1.0);
    }

    #[test]
    fn no_tolerance_changes_nothing() {
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1800.0);
        let raw = spectrum(&record(29.2, 1), 12_000.0);
        let o = DiagnosisOptions::default();
        let (m, o2, e) = refined_inputs(&raw, &machine, &o).unwrap();
        assert_eq!((m, o2, e), (machine, o, None));
        // A tolerance out of range is refused naming it, not searched.
        let e = estimate_speed(&raw, &machine, &options(5.0)).unwrap_err();
        assert!(e.to_string().contains("options.speed_tolerance"), "{e}");
    }
}
