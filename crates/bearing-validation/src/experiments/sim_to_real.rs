//! Sim-to-real: the model against measured CWRU records, line family by line family (our
//! addition; the paper compares its model with an unpublished rig).
//!
//! For every measured CWRU drive-end record with a seeded fault that is available — the excerpts
//! of `fixtures/recordings/` always; in the full configuration also the full records of
//! `bearing-recordings` and the CWRU drive-end records of `bearing-benchmark` when `../shared`
//! holds them (the directories the `recordings` experiment reads) — the matching record is
//! simulated with [`bearing_datasets::synthetic`]: the same fault type, the record's CWRU size,
//! shaft speed, sample rate and duration, on the unchanged [`BaseMachine`] (the model is not
//! tuned per record). Both records go through the same chain, [`bearing_diagnosis::diagnose`]
//! with its defaults (cepstrum pre-whitening, the fast kurtogram's band, squared envelope
//! spectrum), and the lines of each family are read from the diagnosis's fault bands: level
//! over the local median floor and the false-alarm probability of the band's peak
//! ([`bearing_diagnosis::metrics`]).
//!
//! Lines read (Randall & Antoni, "Rolling element bearing diagnostics — a tutorial", MSSP 25
//! (2011) 485–520, §2: a defect on the turning race is modulated at the shaft rate by the load
//! zone, a ball defect at the cage rate, a defect on the fixed race not at all):
//! * outer race: BPFO, 2×BPFO, 3×BPFO;
//! * inner race: BPFI, 2×BPFI, 3×BPFI, BPFI ± f_r;
//! * ball: BSF (CWRU's "BSF", twice the ball spin frequency), 2×BSF, BSF ± FTF, and FTF.
//!
//! A line is *present* when the diagnosis counts it as detected: its band is not masked by a
//! known line of something else and its peak's false-alarm probability is at most
//! `line_false_alarm` (1e-3).

use crate::claims::{num, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{shared_data_dir, Config, Experiment, ExperimentOutput};
use crate::golden::{DecimatedSpectrum, GoldenLine, GoldenSpectrum};
use crate::plot::spectrum::{covering_max_hz, spectrum_chart};
use crate::plot::{Figure, Series, VLine};
use crate::table::Table;
use bearing_datasets::benchmark::machine_of;
use bearing_datasets::synthetic::{synthesize, BaseMachine, SyntheticSpec};
use bearing_datasets::{load_samples, read_manifest, DatasetError, RecordEntry, RecordFault};
use bearing_diagnosis::{diagnose, Diagnosis, DiagnosisOptions, FaultKind, LineEvidence};
use bearing_kinematics::Geometry;
use std::path::{Path, PathBuf};

/// The sim-to-real comparison.
pub struct SimToReal;

/// SNR of the simulated records, dB: high, so that the comparison is of the lines, not of the
/// noise (the measured records' SNR is not known).
pub const SIM_SNR_DB: f64 = 20.0;

/// Largest difference of a relative level, simulated vs measured, for agreement (dB).
pub const LEVEL_TOLERANCE_DB: f64 = 6.0;

/// Smallest share of the family lines on whose presence simulation and measurement must agree.
pub const MIN_PRESENCE_AGREEMENT: f64 = 0.75;

/// One inch, m.
const INCH_M: f64 = 0.0254;

/// Origin of the committed excerpts.
const EXCERPT: &str = "excerpt";

/// One line of a family to read: harmonic `harmonic` of `fault`'s fundamental, sideband order
/// `sideband` (0: the harmonic itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineSpec {
    /// The family.
    pub fault: FaultKind,
    /// Harmonic number (≥ 1).
    pub harmonic: u32,
    /// Sideband order at the family's modulation rate.
    pub sideband: i32,
    /// Label in tables and figures.
    pub label: &'static str,
}

const fn line(fault: FaultKind, harmonic: u32, sideband: i32, label: &'static str) -> LineSpec {
    LineSpec {
        fault,
        harmonic,
        sideband,
        label,
    }
}

/// The lines read for a record of fault type `fault` (empty for a healthy record).
pub fn family_lines(fault: RecordFault) -> Vec<LineSpec> {
    use FaultKind::{Ball, Cage, InnerRace, OuterRace};
    match fault {
        RecordFault::Healthy => vec![],
        RecordFault::OuterRace => vec![
            line(OuterRace, 1, 0, "BPFO"),
            line(OuterRace, 2, 0, "2×BPFO"),
            line(OuterRace, 3, 0, "3×BPFO"),
        ],
        RecordFault::InnerRace => vec![
            line(InnerRace, 1, 0, "BPFI"),
            line(InnerRace, 2, 0, "2×BPFI"),
            line(InnerRace, 3, 0, "3×BPFI"),
            line(InnerRace, 1, -1, "BPFI−f_r"),
            line(InnerRace, 1, 1, "BPFI+f_r"),
        ],
        RecordFault::Ball => vec![
            line(Ball, 1, 0, "BSF"),
            line(Ball, 2, 0, "2×BSF"),
            line(Ball, 1, -1, "BSF−FTF"),
            line(Ball, 1, 1, "BSF+FTF"),
            line(Cage, 1, 0, "FTF"),
        ],
    }
}

/// What one line shows in one envelope spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct LineReading {
    /// Nominal (kinematic) frequency, Hz.
    pub nominal_hz: f64,
    /// Frequency of the band's peak, Hz (`None`: no local maximum in the band).
    pub peak_hz: Option<f64>,
    /// Peak amplitude (units of the envelope spectrum).
    pub amplitude: f64,
    /// Peak over the local median floor, dB (power ratio).
    pub snr_db: f64,
    /// The known line masking the band, if any.
    pub masked_by: Option<String>,
    /// Present: detected by the diagnosis's rule (not masked, false-alarm probability ≤ 1e-3).
    pub present: bool,
}

impl LineReading {
    fn from_evidence(e: &LineEvidence) -> Self {
        let m = e.metrics;
        Self {
            nominal_hz: e.nominal_hz,
            peak_hz: m.and_then(|m| m.peak_hz),
            amplitude: m.map_or(0.0, |m| m.peak_amplitude),
            snr_db: m.map_or(f64::NEG_INFINITY, |m| m.snr_db),
            masked_by: e.masked_by.clone(),
            present: e.detected,
        }
    }
}

/// The reading of `spec` in diagnosis `d` (`None`: the diagnosis has no band for it, e.g. above
/// the analysed range).
pub fn read_line(d: &Diagnosis, spec: &LineSpec) -> Option<LineReading> {
    let h = d
        .verdict(spec.fault)?
        .harmonics
        .iter()
        .find(|h| h.line.harmonic == spec.harmonic)?;
    let e = if spec.sideband == 0 {
        &h.line
    } else {
        h.sidebands.iter().find(|s| s.sideband == spec.sideband)?
    };
    Some(LineReading::from_evidence(e))
}

/// Level of line `a` relative to line `b`, dB of amplitude: 20 log10(A_a / A_b).
pub fn relative_db(a: &LineReading, b: &LineReading) -> f64 {
    20.0 * (a.amplitude / b.amplitude).log10()
}

/// A measured record and its simulated counterpart, each diagnosed.
pub struct Pair {
    /// Where the measured record comes from (`excerpt`, `bearing-recordings`, …).
    pub origin: String,
    /// The measured record's manifest entry.
    pub entry: RecordEntry,
    /// The defect length simulated, m.
    pub length_m: f64,
    /// Diagnosis of the measured record.
    pub measured: Diagnosis,
    /// Diagnosis of the simulated record.
    pub simulated: Diagnosis,
    /// The simulated record's sensor resonance, Hz.
    pub sim_resonance_hz: f64,
}

impl Pair {
    /// The pair's name in tables, figures and goldens: the record id, with `_excerpt` appended
    /// for a committed excerpt (a full run may hold both the excerpt and its full record).
    pub fn key(&self) -> String {
        if self.origin == EXCERPT {
            format!("{}_{EXCERPT}", self.entry.id)
        } else {
            self.entry.id.clone()
        }
    }
    /// The readings of every family line: (spec, measured, simulated).
    pub fn readings(&self) -> Vec<(LineSpec, Option<LineReading>, Option<LineReading>)> {
        family_lines(self.entry.fault)
            .into_iter()
            .map(|s| {
                (
                    s,
                    read_line(&self.measured, &s),
                    read_line(&self.simulated, &s),
                )
            })
            .collect()
    }
}

/// The defect length of a CWRU fault size such as `"0.007 in"` or `"0.021 in at 6 o'clock"`, m.
pub fn size_m(fault_size: &str) -> Option<f64> {
    let mut words = fault_size.split_whitespace();
    let value: f64 = words.next()?.parse().ok()?;
    (words.next()? == "in" && value > 0.0 && value.is_finite()).then_some(value * INCH_M)
}

/// Why a measured record is not paired with a simulation (`None`: it is).
pub fn skip_reason(entry: &RecordEntry) -> Option<&'static str> {
    let g = Geometry::cwru_6205();
    let b = &entry.bearing;
    if entry.fault == RecordFault::Healthy {
        return Some("healthy record");
    }
    if !entry.id.starts_with("cwru_")
        || b.n_balls != g.n_balls()
        || (b.ball_diameter_m - g.ball_diameter_m()).abs() > 1e-6
        || (b.pitch_diameter_m - g.pitch_diameter_m()).abs() > 1e-6
    {
        return Some("not the CWRU drive-end SKF 6205 (the simulated machine)");
    }
    if size_m(&entry.fault_size).is_none() {
        return Some("fault size not given in inches");
    }
    let s = &entry.fault_size;
    if entry.fault == RecordFault::OuterRace && s.contains("o'clock") && !s.contains("6 o'clock") {
        return Some(
            "outer-race defect away from 6 o'clock (the model puts it at the load-zone centre)",
        );
    }
    None
}

/// The seed of the simulated twin of record `id`: 64-bit FNV-1a of the id (fixed per record,
/// independent of which other records are present).
pub fn seed_of(id: &str) -> u64 {
    id.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The synthetic spec of the twin of `entry`: one case on the unchanged [`BaseMachine`].
pub fn twin_spec(entry: &RecordEntry, length_m: f64) -> SyntheticSpec {
    SyntheticSpec {
        name: format!("s2r_{}", entry.id),
        machine: BaseMachine::default(),
        speeds_rpm: vec![entry.shaft_speed_rpm],
        faults: vec![entry.fault],
        defect_lengths_m: vec![length_m],
        snr_db: vec![SIM_SNR_DB],
        healthy_records: 0,
        records_per_cell: 1,
        duration_s: entry.samples as f64 / entry.sample_rate_hz,
        sample_rate_hz: entry.sample_rate_hz,
        seed: seed_of(&entry.id),
        ..SyntheticSpec::default()
    }
}

/// Both records of a pair are read in the pre-whitened squared envelope spectrum alone: the
/// lines compared (levels in dB, one line against another and simulated against measured) are
/// then in the same units, which the raw record's envelope coherence (dimensionless) is not.
fn diagnosed(x: &[f64], entry: &RecordEntry) -> Result<Diagnosis, ValidationError> {
    let machine = machine_of(entry)?;
    let options = DiagnosisOptions {
        raw_envelope: false,
        ..DiagnosisOptions::default()
    };
    diagnose(x, entry.sample_rate_hz, &machine, &options).map_err(|e| {
        ValidationError::Dataset(DatasetError::Record {
            id: bearing_io::excerpt(&entry.id),
            problem: bearing_datasets::RecordProblem::Diagnosis(e),
        })
    })
}

/// Loads `entry` from `dir`, simulates its twin and diagnoses both.
pub fn make_pair(dir: &Path, entry: &RecordEntry, origin: &str) -> Result<Pair, ValidationError> {
    let length_m = size_m(&entry.fault_size).unwrap_or(0.007 * INCH_M);
    let measured = diagnosed(&load_samples(dir, entry)?, entry)?;
    let case = twin_spec(entry, length_m).case(0)?;
    let simulated = diagnosed(&synthesize(&case)?, &case.entry)?;
    Ok(Pair {
        origin: origin.to_string(),
        entry: entry.clone(),
        length_m,
        measured,
        simulated,
        sim_resonance_hz: case
            .entry
            .truth
            .as_ref()
            .map_or(f64::NAN, |t| t.resonance_hz),
    })
}

/// The record directories of a run: the excerpts always; in the full configuration also the
/// full records and the benchmark records when `../shared` holds them.
fn sources(cfg: &Config) -> Vec<(PathBuf, &'static str)> {
    let mut v = vec![(cfg.excerpts_dir(), EXCERPT)];
    if cfg.quick() {
        return v;
    }
    if let Some(p) = cfg.recordings_dir.path() {
        v.push((p.to_path_buf(), "bearing-recordings"));
    }
    let root = cfg.fixtures_dir.join("..");
    if let Some(p) = shared_data_dir(&root, "bearing-benchmark", "BEARING_BENCHMARK_DIR").path() {
        v.push((p.to_path_buf(), "bearing-benchmark"));
    }
    v
}

/// A record chosen for pairing: its directory, entry and origin.
type Chosen = (PathBuf, RecordEntry, &'static str);

/// Both sides' readings of one line: (measured, simulated).
type Sides = (Option<LineReading>, Option<LineReading>);

/// The records to pair, and a note per record left out.
fn selected(cfg: &Config) -> Result<(Vec<Chosen>, Vec<String>), ValidationError> {
    let mut chosen = Vec::new();
    let mut skipped = Vec::new();
    for (dir, origin) in sources(cfg) {
        for e in read_manifest(&dir)? {
            match skip_reason(&e) {
                None => chosen.push((dir.clone(), e, origin)),
                Some(r) if e.fault != RecordFault::Healthy => {
                    skipped.push(format!("{} ({origin}): {r}", e.id));
                }
                Some(_) => {}
            }
        }
    }
    Ok((chosen, skipped))
}

/// The claims: id, statement, predicate. The criteria were fixed before any number was seen.
const CLAIMS: [(&str, &str, &str); 7] = [
    (
        "sim_to_real.outer_bpfo_harmonics",
        "The simulated outer-race record shows BPFO and 2×BPFO as the measured one does",
        "BPFO and 2×BPFO present (detected, p ≤ 1e-3, not masked) in both the simulated and the measured record, for every outer-race pair",
    ),
    (
        "sim_to_real.inner_bpfi_harmonics",
        "The simulated inner-race record shows BPFI and 2×BPFI as the measured one does",
        "BPFI and 2×BPFI present in both records, for every inner-race pair",
    ),
    (
        "sim_to_real.inner_shaft_sidebands",
        "The simulated inner-race record shows the ±f_r sidebands of BPFI (load-zone modulation at the shaft rate) as the measured one does",
        "BPFI − f_r and BPFI + f_r present in both records, for every inner-race pair",
    ),
    (
        "sim_to_real.ball_bsf_cage_sidebands",
        "The simulated ball record shows BSF (2× ball spin, CWRU's BSF) with a ±FTF sideband, as the measured one does",
        "BSF and at least one of BSF ± FTF present in both records, for every ball pair",
    ),
    (
        "sim_to_real.harmonic_ratio",
        "The level of the 2nd harmonic relative to the 1st agrees between simulation and measurement within 6 dB (outer and inner race)",
        "|Δ 20 log10(A₂/A₁)| ≤ 6 dB for every race pair where both harmonics are present in both records",
    ),
    (
        "sim_to_real.inner_sideband_level",
        "The levels of BPFI ± f_r relative to BPFI agree between simulation and measurement within 6 dB",
        "|Δ 20 log10(A(BPFI ± f_r)/A(BPFI))| ≤ 6 dB for both sidebands, for every inner-race pair where the three lines are present in both records",
    ),
    (
        "sim_to_real.presence_agreement",
        "Simulation and measurement agree on which family lines are present",
        "same presence verdict for at least 75 % of the family lines read over all pairs",
    ),
];

const ESTIMATOR: &str = "bearing-diagnosis defaults on both records (cepstrum pre-whitening, kurtogram band, squared envelope spectrum); line = its fault band's peak over the local median floor, present when p ≤ 1e-3";

fn claim(i: usize, reading: &str, measured: String, verdict: Verdict) -> Claim {
    let (id, statement, predicate) = CLAIMS[i];
    Claim::new(
        id, statement, reading, predicate, ESTIMATOR, measured, verdict,
    )
}

/// A line's reading of one side, as text: `present 23.1 dB`, `absent 4.0 dB`, `masked by …`.
fn fmt_reading(r: Option<&LineReading>) -> String {
    match r {
        None => "no band".into(),
        Some(r) => match &r.masked_by {
            Some(m) => format!("masked by {m}"),
            None => format!(
                "{} {} dB",
                if r.present { "present" } else { "absent" },
                num(r.snr_db)
            ),
        },
    }
}

/// Both sides' readings of the line labelled `label` in `pair`.
fn both(pair: &Pair, label: &str) -> Sides {
    pair.readings()
        .into_iter()
        .find(|(s, _, _)| s.label == label)
        .map_or((None, None), |(_, m, s)| (m, s))
}

fn present(r: &Option<LineReading>) -> bool {
    r.as_ref().is_some_and(|r| r.present)
}

/// Presence claim `i` over the pairs of `fault`: `rule` says whether a side shows what is
/// claimed, given its readings of `labels`.
fn presence_claim(
    i: usize,
    pairs: &[Pair],
    fault: RecordFault,
    labels: &[&str],
    rule: fn(&[bool]) -> bool,
) -> Claim {
    let of: Vec<&Pair> = pairs.iter().filter(|p| p.entry.fault == fault).collect();
    if of.is_empty() {
        let why = format!("no measured {fault:?} record available");
        return claim(i, "CWRU", "(no data)".into(), Verdict::NotEvaluated(why));
    }
    let mut texts = Vec::new();
    let mut holding = 0usize;
    for p in &of {
        let rs: Vec<_> = labels.iter().map(|l| both(p, l)).collect();
        let m: Vec<bool> = rs.iter().map(|(m, _)| present(m)).collect();
        let s: Vec<bool> = rs.iter().map(|(_, s)| present(s)).collect();
        holding += usize::from(rule(&m) && rule(&s));
        let side = |pick: fn(&Sides) -> Option<&LineReading>| {
            labels
                .iter()
                .zip(&rs)
                .map(|(l, r)| format!("{l} {}", fmt_reading(pick(r))))
                .collect::<Vec<_>>()
                .join(", ")
        };
        texts.push(format!(
            "{}: measured {}; simulated {}",
            p.key(),
            side(|r| r.0.as_ref()),
            side(|r| r.1.as_ref())
        ));
    }
    let measured = format!(
        "{holding}/{} pairs show it on both sides. {}",
        of.len(),
        texts.join(" | ")
    );
    claim(
        i,
        &reading_of(&of),
        measured,
        Verdict::from_bool(holding == of.len()),
    )
}

fn reading_of(pairs: &[&Pair]) -> String {
    let ids: Vec<String> = pairs.iter().map(|p| p.key()).collect();
    format!(
        "{} vs simulated twins at {SIM_SNR_DB} dB SNR",
        ids.join(", ")
    )
}

/// Relative-level claim `i`: per pair of `faults`, the differences (simulated − measured) of
/// 20 log10(A_line / A_ref) for each (line, ref) of `ratios`, where all are present in both.
fn level_claim(i: usize, pairs: &[Pair], faults: &[RecordFault], ratios: &[(&str, &str)]) -> Claim {
    let of: Vec<&Pair> = pairs
        .iter()
        .filter(|p| faults.contains(&p.entry.fault))
        .collect();
    let mut texts = Vec::new();
    let mut worst = 0.0f64;
    let (mut evaluated, mut within) = (0usize, 0usize);
    for p in &of {
        for (line, reference) in ratios
            .iter()
            .filter(|(l, _)| family_lines(p.entry.fault).iter().any(|s| s.label == *l))
        {
            let (lm, ls) = both(p, line);
            let (rm, rs) = both(p, reference);
            match (lm, ls, rm, rs) {
                (Some(lm), Some(ls), Some(rm), Some(rs))
                    if lm.present && ls.present && rm.present && rs.present =>
                {
                    let (m, s) = (relative_db(&lm, &rm), relative_db(&ls, &rs));
                    worst = worst.max((s - m).abs());
                    evaluated += 1;
                    within += usize::from((s - m).abs() <= LEVEL_TOLERANCE_DB);
                    texts.push(format!(
                        "{}: {line}/{reference} measured {} dB, simulated {} dB (Δ {} dB)",
                        p.key(),
                        num(m),
                        num(s),
                        num(s - m)
                    ));
                }
                _ => texts.push(format!(
                    "{}: {line}/{reference} not present in both records",
                    p.key()
                )),
            }
        }
    }
    let verdict = if evaluated == 0 {
        Verdict::NotEvaluated(
            "the lines of the ratio are not present in both records of any pair".into(),
        )
    } else {
        Verdict::from_bool(worst <= LEVEL_TOLERANCE_DB)
    };
    let reading = if of.is_empty() {
        "CWRU".to_string()
    } else {
        reading_of(&of)
    };
    let measured = if texts.is_empty() {
        "(no data)".into()
    } else if evaluated == 0 {
        texts.join(" | ")
    } else {
        format!(
            "{within}/{evaluated} ratios evaluated agree, largest |Δ| {} dB. {}",
            num(worst),
            texts.join(" | ")
        )
    };
    claim(i, &reading, measured, verdict)
}

/// The presence-agreement claim over every line of every pair.
fn agreement_claim(pairs: &[Pair]) -> Claim {
    let (mut agree, mut total) = (0usize, 0usize);
    let mut differ = Vec::new();
    for p in pairs {
        for (s, m, sim) in p.readings() {
            if m.is_none() || sim.is_none() {
                continue;
            }
            total += 1;
            if present(&m) == present(&sim) {
                agree += 1;
            } else {
                differ.push(format!(
                    "{} {} (measured {}, simulated {})",
                    p.key(),
                    s.label,
                    if present(&m) { "present" } else { "not" },
                    if present(&sim) { "present" } else { "not" }
                ));
            }
        }
    }
    if total == 0 {
        let why = "no line read in both records".to_string();
        return claim(6, "CWRU", "(no data)".into(), Verdict::NotEvaluated(why));
    }
    let share = agree as f64 / total as f64;
    let all: Vec<&Pair> = pairs.iter().collect();
    claim(
        6,
        &reading_of(&all),
        format!(
            "{agree}/{total} lines agree ({} %); differing: {}",
            num(100.0 * share),
            if differ.is_empty() {
                "none".into()
            } else {
                differ.join(", ")
            }
        ),
        Verdict::from_bool(share >= MIN_PRESENCE_AGREEMENT),
    )
}

/// Every claim of the experiment over `pairs`.
pub fn claims(pairs: &[Pair]) -> Vec<Claim> {
    use RecordFault::{Ball, InnerRace, OuterRace};
    let all_of = |v: &[bool]| v.iter().all(|&b| b);
    vec![
        presence_claim(0, pairs, OuterRace, &["BPFO", "2×BPFO"], all_of),
        presence_claim(1, pairs, InnerRace, &["BPFI", "2×BPFI"], all_of),
        presence_claim(2, pairs, InnerRace, &["BPFI−f_r", "BPFI+f_r"], all_of),
        presence_claim(3, pairs, Ball, &["BSF", "BSF−FTF", "BSF+FTF"], |v| {
            v[0] && (v[1] || v[2])
        }),
        level_claim(
            4,
            pairs,
            &[OuterRace, InnerRace],
            &[("2×BPFO", "BPFO"), ("2×BPFI", "BPFI")],
        ),
        level_claim(
            5,
            pairs,
            &[InnerRace],
            &[("BPFI−f_r", "BPFI"), ("BPFI+f_r", "BPFI")],
        ),
        agreement_claim(pairs),
    ]
}

/// The claims when no measured record could be read.
fn not_evaluated(reason: &str) -> Vec<Claim> {
    (0..CLAIMS.len())
        .map(|i| {
            claim(
                i,
                "CWRU",
                "(no data)".into(),
                Verdict::NotEvaluated(reason.to_string()),
            )
        })
        .collect()
}

fn db_cell(r: Option<&LineReading>) -> String {
    r.map_or("–".into(), |r| num(r.snr_db))
}

fn rel_cell(r: Option<&LineReading>, reference: Option<&LineReading>) -> String {
    match (r, reference) {
        (Some(r), Some(f)) if r.amplitude > 0.0 && f.amplitude > 0.0 => num(relative_db(r, f)),
        _ => "–".into(),
    }
}

fn presence_cell(r: Option<&LineReading>) -> String {
    match r {
        None => "no band".into(),
        Some(r) if r.masked_by.is_some() => "masked".into(),
        Some(r) if r.present => "present".into(),
        Some(_) => "absent".into(),
    }
}

/// The line table: per pair and family line, both sides' level over the floor, level relative to
/// the family's first line, and presence.
fn lines_table(pairs: &[Pair]) -> Table {
    let mut t = Table::new(
        "sim_to_real_lines",
        "Family lines, measured vs simulated: level over the local median floor (dB of power), level relative to the family's first line (dB of amplitude), presence (p ≤ 1e-3, not masked)",
        &[
            "record", "line", "nominal (Hz)", "meas. peak (Hz)", "meas. re floor (dB)",
            "meas. re 1st (dB)", "meas.", "sim. peak (Hz)", "sim. re floor (dB)",
            "sim. re 1st (dB)", "sim.", "agree",
        ],
    );
    for p in pairs {
        let rs = p.readings();
        let (_, m0, s0) = &rs[0];
        for (s, m, sim) in &rs {
            let peak = |r: Option<&LineReading>| {
                r.and_then(|r| r.peak_hz)
                    .map_or("–".into(), |f| format!("{f:.2}"))
            };
            let nominal = m
                .as_ref()
                .or(sim.as_ref())
                .map_or(f64::NAN, |r| r.nominal_hz);
            t.push(vec![
                p.key(),
                s.label.to_string(),
                format!("{nominal:.2}"),
                peak(m.as_ref()),
                db_cell(m.as_ref()),
                rel_cell(m.as_ref(), m0.as_ref()),
                presence_cell(m.as_ref()),
                peak(sim.as_ref()),
                db_cell(sim.as_ref()),
                rel_cell(sim.as_ref(), s0.as_ref()),
                presence_cell(sim.as_ref()),
                if present(m) == present(sim) {
                    "yes"
                } else {
                    "no"
                }
                .into(),
            ]);
        }
    }
    t
}

/// The pair table: what was compared, and the bands each record was demodulated in.
fn pairs_table(pairs: &[Pair]) -> Table {
    let mut t = Table::new(
        "sim_to_real_pairs",
        "Measured records and their simulated twins (same fault, CWRU size, speed, rate, duration; model unchanged)",
        &[
            "record", "origin", "fault", "size (in)", "shaft (rpm)", "fs (Hz)", "duration (s)",
            "meas. band (Hz)", "sim. band (Hz)", "sim. resonance (Hz)", "meas. present",
            "sim. present",
        ],
    );
    let called = |d: &Diagnosis| {
        let v: Vec<&str> = d.present().iter().map(|k| k.name()).collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let band = |d: &Diagnosis| format!("{:.0}–{:.0}", d.band.low_hz, d.band.high_hz);
    for p in pairs {
        let e = &p.entry;
        t.push(vec![
            p.key(),
            p.origin.clone(),
            format!("{:?}", e.fault),
            format!("{:.3}", p.length_m / INCH_M),
            num(e.shaft_speed_rpm),
            num(e.sample_rate_hz),
            format!("{:.3}", e.samples as f64 / e.sample_rate_hz),
            band(&p.measured),
            band(&p.simulated),
            format!("{:.0}", p.sim_resonance_hz),
            called(&p.measured),
            called(&p.simulated),
        ]);
    }
    t
}

/// Marker lines of the family of `pair` (nominal frequencies) and the shaft rate.
fn family_marks(pair: &Pair) -> Vec<VLine> {
    let mut v = vec![VLine::new(pair.entry.shaft_speed_rpm / 60.0, "f_r")];
    for (s, m, sim) in pair.readings() {
        let Some(f) = m.as_ref().or(sim.as_ref()).map(|r| r.nominal_hz) else {
            continue;
        };
        v.push(if s.sideband == 0 {
            VLine::new(f, s.label)
        } else {
            VLine::sideband(f, 0)
        });
    }
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

/// One panel: an envelope spectrum up to `fmax` with the family marks and the present lines.
fn panel(
    d: &Diagnosis,
    name: &str,
    fmax: f64,
    marks: &[VLine],
    lines: &[Option<LineReading>],
) -> crate::plot::LineChart {
    let spec = &d.envelope_spectrum;
    let (x, y): (Vec<f64>, Vec<f64>) = lines
        .iter()
        .flatten()
        .filter(|r| r.present)
        .filter_map(|r| r.peak_hz.map(|f| (f, r.amplitude)))
        .unzip();
    spectrum_chart(
        spec.axis.bin_width_hz(),
        &spec.amplitude,
        fmax,
        &format!("{name}, band {:.0}–{:.0} Hz", d.band.low_hz, d.band.high_hz),
        "squared envelope of the pre-whitened signal (-)",
    )
    .with(Series::markers(format!("{name}: present lines"), x, y))
    .with_vlines(marks.to_vec())
    .with_mark_legend(
        crate::plot::MarkStyle::Sideband(0),
        "sidebands of the 1st line",
    )
}

/// Upper end of the figures and golden spectra of `pair`, Hz.
fn fmax_of(pair: &Pair) -> f64 {
    covering_max_hz(
        &family_marks(pair),
        0.1,
        50.0,
        0.5 * pair.entry.sample_rate_hz,
    )
}

/// The figure of one pair: measured above, simulated below.
fn pair_figure(pair: &Pair) -> Figure {
    let marks = family_marks(pair);
    let fmax = fmax_of(pair);
    let rs = pair.readings();
    let m: Vec<Option<LineReading>> = rs.iter().map(|r| r.1.clone()).collect();
    let s: Vec<Option<LineReading>> = rs.iter().map(|r| r.2.clone()).collect();
    Figure::panels(
        format!("{}_sim_vs_measured", pair.key()),
        format!(
            "{} ({:?}, {:.3} in, {} rpm): squared envelope spectrum of the measured record (top) and of its simulated twin (bottom, {SIM_SNR_DB} dB SNR, resonance {:.0} Hz); nominal family lines marked, present lines as markers",
            pair.key(),
            pair.entry.fault,
            pair.length_m / INCH_M,
            pair.entry.shaft_speed_rpm,
            pair.sim_resonance_hz
        ),
        vec![
            panel(&pair.measured, "measured", fmax, &marks, &m),
            panel(&pair.simulated, "simulated", fmax, &marks, &s),
        ],
    )
}

/// The golden spectrum of one side of a pair: band centre and kurtosis, every family line, and
/// the envelope spectrum in 200 blocks.
fn golden_side(
    pair: &Pair,
    side: &str,
    d: &Diagnosis,
    lines: &[(LineSpec, Option<LineReading>)],
) -> GoldenSpectrum {
    let mut g = vec![GoldenLine {
        label: "band centre".into(),
        freq_hz: 0.5 * (d.band.low_hz + d.band.high_hz),
        amplitude: d.band.kurtosis.unwrap_or(0.0),
    }];
    g.extend(lines.iter().map(|(s, r)| GoldenLine {
        label: s.label.to_string(),
        freq_hz: r.as_ref().and_then(|r| r.peak_hz).unwrap_or(0.0),
        amplitude: r.as_ref().map_or(0.0, |r| r.amplitude),
    }));
    let spec = &d.envelope_spectrum;
    GoldenSpectrum {
        name: format!("{} {side}", pair.key()),
        lines: g,
        decimated: DecimatedSpectrum::from_spectrum(
            spec.axis.bin_width_hz(),
            &spec.amplitude,
            fmax_of(pair),
            200,
        ),
    }
}

fn golden_of(pair: &Pair) -> [GoldenSpectrum; 2] {
    let rs = pair.readings();
    let m: Vec<_> = rs.iter().map(|r| (r.0, r.1.clone())).collect();
    let s: Vec<_> = rs.iter().map(|r| (r.0, r.2.clone())).collect();
    [
        golden_side(pair, "measured", &pair.measured, &m),
        golden_side(pair, "simulated", &pair.simulated, &s),
    ]
}

/// One sentence per pair: which lines both show, which only one shows.
fn differences_note(pair: &Pair) -> String {
    let (mut both_show, mut only_m, mut only_s) = (Vec::new(), Vec::new(), Vec::new());
    for (s, m, sim) in pair.readings() {
        match (present(&m), present(&sim)) {
            (true, true) => both_show.push(s.label),
            (true, false) => only_m.push(s.label),
            (false, true) => only_s.push(s.label),
            (false, false) => {}
        }
    }
    let list = |v: &[&str]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let offset = |r: Option<LineReading>| {
        r.filter(|r| r.present)
            .and_then(|r| {
                r.peak_hz
                    .map(|f| format!("{} %", num(100.0 * (f / r.nominal_hz - 1.0))))
            })
            .unwrap_or_else(|| "– (not present)".into())
    };
    let first = pair.readings().into_iter().next();
    let (m0, s0) = first.map_or((None, None), |(_, m, s)| (m, s));
    format!(
        "{}: both show {}; only the measured record shows {}; only the simulation shows {}. \
         Offset of the first line's peak from its kinematic frequency: measured {}, simulated {}.",
        pair.key(),
        list(&both_show),
        list(&only_m),
        list(&only_s),
        offset(m0),
        offset(s0)
    )
}

const METHOD_NOTE: &str = "Choices. Twin: bearing_datasets::synthetic with the unchanged BaseMachine (CWRU 6205 in a 1 kg housing, 500 N radial load, 1000 N s/m, K from bearing-contact), one case per measured record: its fault type, its CWRU size as spall length (0.28 mm pit), its shaft speed, sample rate and duration, SNR 20 dB, seed = FNV-1a of the record id; the sensor resonance (2.5–4 kHz), slip (1–2 %), speed fluctuation (≤ 1 %) and shaft harmonics are drawn by the spec, not fitted. Nothing is tuned per record. Demodulation: each record's own kurtogram band (bearing-diagnosis defaults), because the twin's drawn resonance and the CWRU housing resonance are not the same frequency: one fixed band would put one of the two records off its resonance. Lines: the diagnosis's fault bands (±2 % slip, trimmed against shaft lines and other families); level = band peak over the median of its neighbourhood without known lines; present = detected (p ≤ 1e-3, not masked). Levels over the floor, and so presence, depend on the twin's SNR (the measured records' is not known); levels relative to the family's first line do not. The quick configuration pairs the committed excerpts only (golden); the full one adds the full records and the CWRU drive-end benchmark records when ../shared holds them.";

impl Experiment for SimToReal {
    fn id(&self) -> &'static str {
        "sim_to_real"
    }
    fn title(&self) -> &'static str {
        "Sim-to-real: simulated vs measured CWRU envelope spectra, line family by family"
    }
    fn paper_figures(&self) -> &'static str {
        "— (our addition)"
    }
    fn paper_shows(&self) -> &'static str {
        "The paper does not do this: its model is compared with an unpublished rig. We simulate the CWRU 6205 at the \
         speed of each measured CWRU record with an inner-race, outer-race or ball defect of that record's size, \
         demodulate both records with the same chain, and compare the families of lines (BPFO harmonics; BPFI \
         harmonics with ±f_r sidebands; BSF with ±FTF sidebands and FTF): which lines both show, their relative \
         levels, and what differs. The model is not tuned per record; differences are reported."
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        use rayon::prelude::*;
        let mut out = ExperimentOutput::default();
        let (chosen, skipped) = match selected(cfg) {
            Ok(v) => v,
            Err(e) => {
                let reason = format!("measured records not readable: {e}");
                out.notes.push(reason.clone());
                out.claims = not_evaluated(&reason);
                return Ok(out);
            }
        };
        let pairs: Vec<Pair> = chosen
            .par_iter()
            .with_max_len(1)
            .map(|(dir, e, origin)| make_pair(dir, e, origin))
            .collect::<Result<_, _>>()?;
        out.notes.push(METHOD_NOTE.into());
        if !skipped.is_empty() {
            out.notes
                .push(format!("Records left out: {}.", skipped.join("; ")));
        }
        out.notes.extend(pairs.iter().map(differences_note));
        out.claims = claims(&pairs);
        out.tables.push(pairs_table(&pairs));
        out.tables.push(lines_table(&pairs));
        for p in &pairs {
            out.figures.push(pair_figure(p));
            if p.origin == EXCERPT {
                out.golden.spectra.extend(golden_of(p));
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_skips() {
        assert!((size_m("0.007 in").unwrap() - 0.1778e-3).abs() < 1e-12);
        assert!((size_m("0.021 in at 6 o'clock").unwrap() - 0.5334e-3).abs() < 1e-12);
        assert_eq!(size_m("seeded"), None);
        assert_eq!(size_m("0.007 mm"), None);
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/recordings");
        let entries = read_manifest(&dir).unwrap();
        let faulted: Vec<_> = entries
            .iter()
            .filter(|e| skip_reason(e).is_none())
            .collect();
        assert_eq!(faulted.len(), 3, "the three faulted excerpts are paired");
        let mut e = faulted[0].clone();
        e.fault = RecordFault::OuterRace;
        e.fault_size = "0.007 in at 12 o'clock".into();
        assert!(skip_reason(&e).is_some());
        e.fault_size = "0.007 in at 6 o'clock".into();
        assert!(skip_reason(&e).is_none());
        e.bearing.n_balls = 8;
        assert!(skip_reason(&e).is_some());
    }

    #[test]
    fn lines_and_seeds() {
        assert_eq!(family_lines(RecordFault::OuterRace).len(), 3);
        assert_eq!(family_lines(RecordFault::InnerRace).len(), 5);
        assert_eq!(family_lines(RecordFault::Ball).len(), 5);
        assert!(family_lines(RecordFault::Healthy).is_empty());
        // FNV-1a test vectors.
        assert_eq!(seed_of(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(seed_of("a"), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(
            seed_of("cwru_105_ir007_12k_de"),
            seed_of("cwru_130_or007_12k_de")
        );
    }

    #[test]
    fn twin_matches_the_record() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/recordings");
        let e = read_manifest(&dir)
            .unwrap()
            .into_iter()
            .find(|e| e.fault == RecordFault::InnerRace)
            .unwrap();
        let case = twin_spec(&e, 0.007 * INCH_M).case(0).unwrap();
        assert_eq!(case.entry.fault, RecordFault::InnerRace);
        assert_eq!(case.entry.samples, e.samples);
        assert_eq!(case.entry.shaft_speed_rpm, e.shaft_speed_rpm);
        assert_eq!(case.entry.sample_rate_hz, e.sample_rate_hz);
        assert_eq!(case.entry.fault_size, "0.007 in");
    }

    #[test]
    fn claims_without_pairs_are_not_evaluated() {
        let c = claims(&[]);
        assert_eq!(c.len(), CLAIMS.len());
        assert!(c
            .iter()
            .all(|c| matches!(c.verdict, Verdict::NotEvaluated(_))));
    }

    #[test]
    fn outer_race_excerpt_pair_reads_its_family() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/recordings");
        let e = read_manifest(&dir)
            .unwrap()
            .into_iter()
            .find(|e| e.fault == RecordFault::OuterRace)
            .unwrap();
        let p = make_pair(&dir, &e, EXCERPT).unwrap();
        assert_eq!(p.key(), "cwru_130_or007_12k_de_excerpt");
        let rs = p.readings();
        assert_eq!(rs.len(), 3);
        for (s, m, sim) in &rs {
            let (m, sim) = (m.as_ref().unwrap(), sim.as_ref().unwrap());
            assert!((m.nominal_hz - sim.nominal_hz).abs() < 0.1, "{}", s.label);
        }
        // The simulated twin shows its own fault's fundamental, whatever the measured record does.
        assert!(rs[0].2.as_ref().unwrap().present);
        let c = claims(std::slice::from_ref(&p));
        assert!(matches!(
            c[0].verdict,
            Verdict::Holds | Verdict::DoesNotHold
        ));
        assert!(
            matches!(c[1].verdict, Verdict::NotEvaluated(_)),
            "no inner-race pair"
        );
        assert!(c[0].measured.starts_with("1/1 pairs") || c[0].measured.starts_with("0/1 pairs"));
    }

    #[test]
    fn relative_level_is_amplitude_db() {
        let r = |a: f64| LineReading {
            nominal_hz: 100.0,
            peak_hz: Some(99.0),
            amplitude: a,
            snr_db: 20.0,
            masked_by: None,
            present: true,
        };
        assert!((relative_db(&r(1.0), &r(10.0)) + 20.0).abs() < 1e-12);
    }
}
