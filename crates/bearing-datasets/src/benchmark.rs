//! The diagnosis benchmark: every record of one or more manifests through
//! [`bearing_diagnosis::diagnose`], scored against the manifest's truth.
//!
//! Scoring: a record's truth is its `fault` (`Healthy` or one fault type); the verdict of each
//! fault type is present / absent / inconclusive. A record is *found* when the true fault is
//! present; a *false alarm* is any other fault type present (on a healthy record, any fault).
//! The confusion table counts, per truth class, the records whose verdicts put each fault type
//! present, and the records with no fault present.

use crate::manifest::{load_samples, read_manifest, RecordEntry, RecordFault};
use crate::DatasetError;
use bearing_diagnosis::{diagnose, Diagnosis, DiagnosisOptions, FaultKind, Machine, Status};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One diagnosed record.
#[derive(Debug, Clone)]
pub struct BenchmarkRecord {
    /// Manifest directory.
    pub dir: PathBuf,
    /// The manifest entry.
    pub entry: RecordEntry,
    /// The diagnosis.
    pub diagnosis: Diagnosis,
    /// Wall time of the diagnosis, s (reported, never compared).
    pub seconds: f64,
}

impl BenchmarkRecord {
    /// The truth as a fault type (`None`: healthy).
    pub fn truth(&self) -> Option<FaultKind> {
        truth_kind(self.entry.fault)
    }
    /// Whether the true fault is present.
    pub fn found(&self) -> bool {
        self.truth()
            .is_some_and(|t| self.diagnosis.present().contains(&t))
    }
    /// Faults present that are not the truth.
    pub fn false_alarms(&self) -> Vec<FaultKind> {
        let t = self.truth();
        self.diagnosis
            .present()
            .into_iter()
            .filter(|&f| Some(f) != t)
            .collect()
    }
}

/// The truth of a manifest fault as a fault type.
pub fn truth_kind(f: RecordFault) -> Option<FaultKind> {
    match f {
        RecordFault::Healthy => None,
        RecordFault::InnerRace => Some(FaultKind::InnerRace),
        RecordFault::OuterRace => Some(FaultKind::OuterRace),
        RecordFault::Ball => Some(FaultKind::Ball),
    }
}

/// The machine of a manifest entry (the bearing under that channel, its speed; no mains).
pub fn machine_of(entry: &RecordEntry) -> Result<Machine, DatasetError> {
    Ok(Machine {
        geometry: entry.bearing.geometry()?,
        speed_rpm: entry.shaft_speed_rpm,
        rotating: entry.rotating_race,
        mains_hz: None,
    })
}

/// Diagnoses every record of the manifests in `dirs` (a directory without `manifest.ron` is
/// skipped with a warning).
pub fn run_benchmark(
    dirs: &[PathBuf],
    options: &DiagnosisOptions,
) -> Result<Vec<BenchmarkRecord>, DatasetError> {
    run_benchmark_at(dirs, options, 1.0)
}

/// [`run_benchmark`] with every record's speed given as `speed_factor` times its manifest speed:
/// how the diagnosis fares with a speed that is off (a nameplate speed), alone or with
/// [`DiagnosisOptions::speed_tolerance`]. A factor of 1 is [`run_benchmark`].
pub fn run_benchmark_at(
    dirs: &[PathBuf],
    options: &DiagnosisOptions,
    speed_factor: f64,
) -> Result<Vec<BenchmarkRecord>, DatasetError> {
    let mut out = Vec::new();
    for dir in dirs {
        if !dir.join("manifest.ron").exists() {
            tracing::warn!(dir = %dir.display(), "no manifest.ron: skipped");
            continue;
        }
        for entry in read_manifest(dir)? {
            out.push(diagnose_entry_at(dir, entry, options, speed_factor)?);
        }
    }
    Ok(out)
}

/// Diagnoses one manifest entry.
pub fn diagnose_entry(
    dir: &Path,
    entry: RecordEntry,
    options: &DiagnosisOptions,
) -> Result<BenchmarkRecord, DatasetError> {
    diagnose_entry_at(dir, entry, options, 1.0)
}

/// [`diagnose_entry`] with the speed given as `speed_factor` times the entry's.
pub fn diagnose_entry_at(
    dir: &Path,
    entry: RecordEntry,
    options: &DiagnosisOptions,
    speed_factor: f64,
) -> Result<BenchmarkRecord, DatasetError> {
    let x = load_samples(dir, &entry)?;
    let mut machine = machine_of(&entry)?;
    machine.speed_rpm *= speed_factor;
    let t0 = Instant::now();
    let diagnosis = diagnose(&x, entry.sample_rate_hz, &machine, options).map_err(|e| {
        DatasetError::Record {
            id: bearing_io::excerpt(&entry.id),
            problem: crate::RecordProblem::Diagnosis(e),
        }
    })?;
    Ok(BenchmarkRecord {
        dir: dir.to_path_buf(),
        entry,
        diagnosis,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

const CLASSES: [(&str, Option<FaultKind>); 4] = [
    ("healthy", None),
    ("outer_race", Some(FaultKind::OuterRace)),
    ("inner_race", Some(FaultKind::InnerRace)),
    ("ball", Some(FaultKind::Ball)),
];
const KINDS: [FaultKind; 4] = [
    FaultKind::OuterRace,
    FaultKind::InnerRace,
    FaultKind::Ball,
    FaultKind::Cage,
];

/// The benchmark's summary numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Score {
    /// Records.
    pub records: usize,
    /// Faulted records of each class (outer, inner, ball) and how many were found.
    pub found: [(usize, usize); 3],
    /// Healthy records with a fault present.
    pub healthy_alarms: usize,
    /// Healthy records.
    pub healthy: usize,
    /// Faulted records with a wrong fault type present.
    pub wrong_class: usize,
}

/// Scores a benchmark run.
pub fn score(records: &[BenchmarkRecord]) -> Score {
    let count = |k: FaultKind| {
        let of: Vec<&BenchmarkRecord> = records.iter().filter(|r| r.truth() == Some(k)).collect();
        (of.len(), of.iter().filter(|r| r.found()).count())
    };
    let healthy: Vec<&BenchmarkRecord> = records.iter().filter(|r| r.truth().is_none()).collect();
    Score {
        records: records.len(),
        found: [
            count(FaultKind::OuterRace),
            count(FaultKind::InnerRace),
            count(FaultKind::Ball),
        ],
        healthy_alarms: healthy
            .iter()
            .filter(|r| !r.false_alarms().is_empty())
            .count(),
        healthy: healthy.len(),
        wrong_class: records
            .iter()
            .filter(|r| r.truth().is_some() && !r.false_alarms().is_empty())
            .count(),
    }
}

/// The confusion table as markdown: rows = truth, columns = records with each fault present,
/// and with none present.
pub fn confusion_markdown(records: &[BenchmarkRecord]) -> String {
    let mut s = String::from(
        "| truth | records | outer_race present | inner_race present | ball present | cage present | none present |\n|---|---|---|---|---|---|---|\n",
    );
    for (name, truth) in CLASSES {
        let of: Vec<&BenchmarkRecord> = records.iter().filter(|r| r.truth() == truth).collect();
        let _ = write!(s, "| {name} | {} |", of.len());
        for k in KINDS {
            let n = of
                .iter()
                .filter(|r| r.diagnosis.present().contains(&k))
                .count();
            let _ = write!(s, " {n} |");
        }
        let none = of
            .iter()
            .filter(|r| r.diagnosis.present().is_empty())
            .count();
        let _ = writeln!(s, " {none} |");
    }
    s
}

/// Per truth class, the verdict of the true fault (present / absent / inconclusive), the records
/// with a wrong fault present, and the false alarms (a fault present that is not the truth),
/// as markdown; then the empirical false-alarm rate against the stated one: every verdict of a
/// fault type that is not the record's truth is one test under the null, each stated at most
/// `fault_false_alarm` (the cage is never called present and is left out).
pub fn verdicts_markdown(records: &[BenchmarkRecord], fault_false_alarm: f64) -> String {
    let mut s = String::from(
        "| truth | records | true fault present | absent | inconclusive | wrong fault present |\n|---|---|---|---|---|---|\n",
    );
    for (name, truth) in CLASSES {
        let of: Vec<&BenchmarkRecord> = records.iter().filter(|r| r.truth() == truth).collect();
        let count = |st: Status| {
            of.iter()
                .filter(|r| {
                    truth.and_then(|t| r.diagnosis.verdict(t)).map(|v| v.status) == Some(st)
                })
                .count()
        };
        let wrong = of.iter().filter(|r| !r.false_alarms().is_empty()).count();
        let cell = |st| {
            if truth.is_some() {
                count(st).to_string()
            } else {
                "–".into()
            }
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {wrong} |",
            of.len(),
            cell(Status::Present),
            cell(Status::Absent),
            cell(Status::Inconclusive)
        );
    }
    let tests: usize = records
        .iter()
        .map(|r| {
            KINDS
                .iter()
                .filter(|&&k| k != FaultKind::Cage && Some(k) != r.truth())
                .count()
        })
        .sum();
    let alarms: usize = records.iter().map(|r| r.false_alarms().len()).sum();
    let _ = writeln!(
        s,
        "\nFalse alarms: {alarms} of {tests} fault tests under the null (every fault type but the \
         record's truth and the cage), empirical rate {:.1e}; stated: at most {fault_false_alarm:.0e} \
         per test, so {:.2} expected. A fault of another class that is really there (a damaged \
         second race) counts here too.\n",
        alarms as f64 / tests.max(1) as f64,
        fault_false_alarm * tests as f64
    );
    let absent: Vec<String> = records
        .iter()
        .filter_map(|r| {
            let v = r.diagnosis.verdict(r.truth()?)?;
            (v.status == Status::Absent).then(|| {
                let limit = v.detection_limit.as_ref().map_or("-".into(), |l| {
                    format!("{:.1e} of the mean square", l.relative_to_mean_square)
                });
                format!("{} ({limit})", r.entry.id)
            })
        })
        .collect();
    let _ = writeln!(
        s,
        "Faulted records whose true fault is \"absent\" (with the detection limit stated): {}\n",
        if absent.is_empty() {
            "none".into()
        } else {
            absent.join(", ")
        }
    );
    s
}

fn status_char(s: Status) -> &'static str {
    match s {
        Status::Present => "**present**",
        Status::Absent => "absent",
        Status::Inconclusive => "inconclusive",
    }
}

/// Per-record evidence as markdown.
pub fn records_markdown(records: &[BenchmarkRecord]) -> String {
    let mut s = String::from(
        "| record | truth | band (Hz) | outer_race | inner_race | ball | cage | ms |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in records {
        let d = &r.diagnosis;
        let _ = write!(
            s,
            "| {} | {:?} | {:.0}–{:.0} |",
            r.entry.id, r.entry.fault, d.band.low_hz, d.band.high_hz
        );
        for v in &d.verdicts {
            let _ = write!(
                s,
                " {} (P_FA {:.0e}, SNR {}) |",
                status_char(v.status),
                v.false_alarm_probability,
                v.snr_db.map_or("-".into(), |x| format!("{x:.1} dB"))
            );
        }
        let _ = writeln!(s, " {:.0} |", 1e3 * r.seconds);
    }
    s
}

/// Per-record verdicts and evidence as CSV.
pub fn records_csv(records: &[BenchmarkRecord]) -> String {
    let mut s = String::from(
        "record,truth,sample_rate_hz,samples,band_low_hz,band_high_hz,band_level,fault,status,fundamental_hz,measured_hz,snr_db,false_alarm_probability,reason,seconds\n",
    );
    for r in records {
        let d = &r.diagnosis;
        for v in &d.verdicts {
            let _ = writeln!(
                s,
                "{},{:?},{},{},{},{},{},{},{},{},{},{},{:e},\"{}\",{:.4}",
                r.entry.id,
                r.entry.fault,
                r.entry.sample_rate_hz,
                d.record.samples,
                d.band.low_hz,
                d.band.high_hz,
                d.band.level.map_or(String::new(), |l| l.to_string()),
                v.fault.name(),
                v.status.name(),
                v.fundamental_hz,
                v.measured_hz.map_or(String::new(), |m| m.to_string()),
                v.snr_db.map_or(String::new(), |m| format!("{m:.2}")),
                v.false_alarm_probability,
                v.reason.replace('"', "'"),
                r.seconds
            );
        }
    }
    s
}

/// The summary sentence of a score.
pub fn summary_line(sc: &Score) -> String {
    let [o, i, b] = sc.found;
    format!(
        "{} records: outer race found {}/{}, inner race {}/{}, ball {}/{}; healthy records with a fault present {}/{}; faulted records with a wrong fault present {}",
        sc.records, o.1, o.0, i.1, i.0, b.1, b.0, sc.healthy_alarms, sc.healthy, sc.wrong_class
    )
}
