//! The diagnosis on the measured recordings (the paper's test rig, Figs. 36–42, has no published
//! data): every record of `bearing-recordings` (and of `bearing-benchmark` when present) through
//! [`bearing_diagnosis::diagnose`] with its default options, scored against the manifests' truth
//! (see [`crate::benchmark`]). Claims: no false alarm (no fault present on a healthy channel, no
//! wrong fault class on a faulted record) and every race fault found. The figures show each
//! recording's squared envelope spectrum (pre-whitened, in the chosen band) with the fault lines,
//! and its kurtogram.

use crate::benchmark::{self, BenchmarkRecord};
use crate::claims::{Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{shared_data_dir, Config, Experiment, ExperimentOutput};
use crate::golden::{DecimatedSpectrum, GoldenLine, GoldenSpectrum};
use crate::plot::spectrum::spectrum_chart;
use crate::plot::{Figure, HeatMap, VLine};
use crate::table::Table;
use bearing_diagnosis::{BandReport, DiagnosisOptions, FaultKind, Status};
use bearing_signal::Kurtogram;
use std::path::{Path, PathBuf};

/// Measured recordings.
pub struct Recordings;

struct RecordResult {
    figures: Vec<Figure>,
    golden: GoldenSpectrum,
}

/// The claims of this experiment, with their statements and predicates.
const CLAIMS: [(&str, &str, &str); 2] = [
    (
        "recordings.no_false_alarm",
        "No fault is called present on a healthy-bearing channel, and no wrong fault class on a faulted record",
        "healthy records with a fault present = 0 and faulted records with another fault present = 0",
    ),
    (
        "recordings.race_faults_found",
        "Every outer- and inner-race record has its fault called present",
        "found = all outer-race and inner-race records",
    ),
];

fn claim(i: usize, reading: &str, measured: String, verdict: Verdict) -> Claim {
    let (id, statement, predicate) = CLAIMS[i];
    Claim::new(
        id,
        statement,
        reading,
        predicate,
        "bearing-diagnosis defaults: cepstrum pre-whitening, restricted kurtogram band, squared envelope spectrum, 2 agreeing harmonics at false-alarm probability <= 1e-4",
        measured,
        verdict,
    )
}

fn not_evaluated(reason: &str) -> Vec<Claim> {
    (0..CLAIMS.len())
        .map(|i| {
            claim(
                i,
                "CWRU and MFPT records",
                "(no data)".into(),
                Verdict::NotEvaluated(reason.to_string()),
            )
        })
        .collect()
}

/// Level of a kurtogram row as printed on the axis: 0, 1, 1.6, 2, 2.6, …
fn level_txt(l: f64) -> String {
    let t = format!("{l:.1}");
    t.strip_suffix(".0").map(str::to_string).unwrap_or(t)
}

/// The kurtogram as a heat map: one row per level, labelled by its level at the row centre, the
/// chosen band outlined, and the caption saying which cells were not eligible.
fn kurtogram_figure(id: &str, kg: &Kurtogram, band: &BandReport) -> Figure {
    let m = kg.matrix();
    let cols = m.first().map(|r| r.len()).unwrap_or(0);
    let cw = kg.sample_rate_hz / 2.0 / cols.max(1) as f64;
    let level = band.level.unwrap_or(f64::NAN);
    let row = kg.levels.iter().position(|&l| (l - level).abs() < 1e-9);
    Figure::heat(
        format!("{id}_kurtogram"),
        format!(
            "{id}: fast kurtogram of the pre-whitened record; chosen band {:.0}–{:.0} Hz, level {} \
             (outlined); levels < 1, the lowest and highest band of each level and bands narrower \
             than {:.0} Hz not eligible",
            band.low_hz,
            band.high_hz,
            level_txt(level),
            band.min_bandwidth_hz
        ),
        HeatMap {
            x_label: "frequency (Hz)".into(),
            y_label: "level (bandwidth fs / 2^(level+1))".into(),
            z_label: "spectral kurtosis (-)".into(),
            x: (0..cols).map(|c| (c as f64 + 0.5) * cw).collect(),
            y: (0..m.len()).map(|r| r as f64).collect(),
            z: m,
            log_z: false,
            y_ticks: kg
                .levels
                .iter()
                .enumerate()
                .map(|(r, &l)| (r as f64, level_txt(l)))
                .collect(),
            highlight: row.map(|r| [band.low_hz, band.high_hz, r as f64 - 0.5, r as f64 + 0.5]),
        },
    )
}

/// The figures and golden spectrum of one diagnosed record.
fn record_figures(r: &BenchmarkRecord) -> RecordResult {
    let d = &r.diagnosis;
    let e = &r.entry;
    let spec = &d.envelope_spectrum;
    let f = &d.frequencies;
    let fmax = 3.3 * f.bpfi_hz.max(f.ball_spin_twice_hz);
    let df = spec.axis.bin_width_hz();
    let mut marks = vec![
        VLine::new(e.shaft_speed_rpm / 60.0, "f_r"),
        VLine::new(f.cage_hz, "FTF"),
        VLine::new(f.bpfo_hz, "BPFO"),
        VLine::new(f.bpfi_hz, "BPFI"),
        VLine::new(f.ball_spin_twice_hz, "BSF"),
    ];
    for v in d.verdicts.iter().filter(|v| v.status == Status::Present) {
        for h in v.harmonics.iter().filter(|h| h.agrees) {
            if let Some(p) = h.line.metrics.and_then(|m| m.peak_hz) {
                marks.push(VLine::new(
                    p,
                    format!("{} h{}", v.fault.name(), h.line.harmonic),
                ));
            }
        }
    }
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    let present = d.present();
    let called = if present.is_empty() {
        "none present".to_string()
    } else {
        present
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
            + " present"
    };
    let mut figures = vec![Figure::line(
        format!("{}_envelope", e.id),
        format!(
            "{} ({:?}, {} rpm): squared envelope spectrum, band {:.0}–{:.0} Hz — {called}",
            e.id, e.fault, e.shaft_speed_rpm, d.band.low_hz, d.band.high_hz
        ),
        spectrum_chart(
            df,
            &spec.amplitude,
            fmax,
            "squared envelope spectrum (Hann)",
            "squared envelope of the pre-whitened signal (-)",
        )
        .with_vlines(marks),
    )];
    if let Some(kg) = &d.kurtogram {
        figures.push(kurtogram_figure(&e.id, kg, &d.band));
    }
    let mut lines = vec![GoldenLine {
        label: "band centre".into(),
        freq_hz: 0.5 * (d.band.low_hz + d.band.high_hz),
        amplitude: d.band.kurtosis.unwrap_or(0.0),
    }];
    for v in &d.verdicts {
        lines.push(GoldenLine {
            label: format!("{} {}", v.fault.name(), v.status.name()),
            freq_hz: v.measured_hz.unwrap_or(0.0),
            amplitude: v.snr_db.unwrap_or(0.0),
        });
    }
    RecordResult {
        figures,
        golden: GoldenSpectrum {
            name: e.id.clone(),
            lines,
            decimated: DecimatedSpectrum::from_spectrum(df, &spec.amplitude, fmax, 200),
        },
    }
}

/// The claims and tables of a scored set of records.
fn score_output(records: &[BenchmarkRecord], dirs: &[PathBuf], out: &mut ExperimentOutput) {
    let sc = benchmark::score(records);
    let reading = format!(
        "{} records of {}",
        sc.records,
        dirs.iter()
            .map(|d| d
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(" + ")
    );
    let [o, i, b] = sc.found;
    out.claims.push(claim(
        0,
        &reading,
        format!(
            "healthy records with a fault present: {}/{}; faulted records with a wrong fault present: {}",
            sc.healthy_alarms, sc.healthy, sc.wrong_class
        ),
        Verdict::from_bool(sc.healthy_alarms == 0 && sc.wrong_class == 0),
    ));
    out.claims.push(claim(
        1,
        &reading,
        format!(
            "outer race {}/{}, inner race {}/{} (ball, not claimed: {}/{})",
            o.1, o.0, i.1, i.0, b.1, b.0
        ),
        Verdict::from_bool(o.1 == o.0 && i.1 == i.0),
    ));
    out.tables.push(confusion_table(records));
    out.tables.push(verdict_table(records));
}

/// Records of each truth class with each fault type called present.
fn confusion_table(records: &[BenchmarkRecord]) -> Table {
    let mut confusion = Table::new(
        "recordings_confusion",
        "Confusion table: records of each truth class with each fault type called present",
        &[
            "truth",
            "records",
            "outer_race",
            "inner_race",
            "ball",
            "cage",
            "none present",
        ],
    );
    for (name, truth) in [
        ("healthy", None),
        ("outer_race", Some(FaultKind::OuterRace)),
        ("inner_race", Some(FaultKind::InnerRace)),
        ("ball", Some(FaultKind::Ball)),
    ] {
        let of: Vec<&BenchmarkRecord> = records.iter().filter(|r| r.truth() == truth).collect();
        let mut row = vec![name.to_string(), of.len().to_string()];
        for k in [
            FaultKind::OuterRace,
            FaultKind::InnerRace,
            FaultKind::Ball,
            FaultKind::Cage,
        ] {
            row.push(
                of.iter()
                    .filter(|r| r.diagnosis.present().contains(&k))
                    .count()
                    .to_string(),
            );
        }
        row.push(
            of.iter()
                .filter(|r| r.diagnosis.present().is_empty())
                .count()
                .to_string(),
        );
        confusion.push(row);
    }
    confusion
}

/// The verdict of each record for each fault type.
fn verdict_table(records: &[BenchmarkRecord]) -> Table {
    let mut per = Table::new(
        "recordings_verdicts",
        "Verdict per record and fault type (false-alarm probability of the agreeing harmonics)",
        &[
            "record",
            "truth",
            "band (Hz)",
            "outer_race",
            "inner_race",
            "ball",
            "cage",
        ],
    );
    for r in records {
        let d = &r.diagnosis;
        let mut row = vec![
            r.entry.id.clone(),
            format!("{:?}", r.entry.fault),
            format!("{:.0}–{:.0}", d.band.low_hz, d.band.high_hz),
        ];
        row.extend(d.verdicts.iter().map(|v| match v.status {
            Status::Absent => "absent".to_string(),
            s => format!("{} ({:.0e})", s.name(), v.false_alarm_probability),
        }));
        per.push(row);
    }
    per
}

fn data_dirs(cfg: &Config, workspace_root: &Path) -> Result<Vec<PathBuf>, String> {
    let rec = cfg.recordings_dir.found()?.to_path_buf();
    let mut dirs = vec![rec];
    if let Some(b) =
        shared_data_dir(workspace_root, "bearing-benchmark", "BEARING_BENCHMARK_DIR").path()
    {
        dirs.push(b.to_path_buf());
    }
    Ok(dirs)
}

impl Experiment for Recordings {
    fn id(&self) -> &'static str {
        "recordings"
    }
    fn title(&self) -> &'static str {
        "Measured recordings: the diagnosis chain on CWRU and MFPT data"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 36–42 (substitute)"
    }
    fn paper_shows(&self) -> &'static str {
        "The paper checks its simulation against a flywheel test rig whose data are not published. In its place we \
         run the project's diagnosis (bearing-diagnosis: band selection, squared envelope spectrum, fault bands, a stated \
         decision) on public measured records with seeded faults and on healthy-bearing channels, and score it: no false \
         alarm, every race fault found."
    }
    fn uses_recordings(&self) -> bool {
        true
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let root = cfg.fixtures_dir.join("..");
        let dirs = match data_dirs(cfg, &root) {
            Ok(d) => d,
            Err(reason) => {
                let reason = format!("recordings absent: {reason}");
                out.notes.push(format!(
                    "{reason}. The claims of this section are listed as not evaluated; the CWRU \
                     excerpts in fixtures/recordings/ serve the tests, not this report."
                ));
                out.claims = not_evaluated(&reason);
                return Ok(out);
            }
        };
        let records = benchmark::run_benchmark(&dirs, &DiagnosisOptions::default())?;
        out.notes.push(
            "Each record is diagnosed with bearing-diagnosis's defaults, unchanged per record: cepstrum pre-whitening, \
             the fast kurtogram restricted to bands at least 3 × (BPFI + 2 f_r) wide away from DC and Nyquist, the squared \
             envelope spectrum, fault bands ±2 % trimmed against shaft harmonics and other families, and a fault present \
             when ≥ 2 harmonics agree in slip with a joint false-alarm probability ≤ 1e-4. The cage is never called \
             present from the envelope (ball defects modulate at the cage rate too). A healthy channel of a test whose \
             fault is in the other bearing counts as healthy."
                .into(),
        );
        score_output(&records, &dirs, &mut out);
        for r in records.iter().filter(|r| r.dir == dirs[0]) {
            let rr = record_figures(r);
            out.figures.extend(rr.figures);
            out.golden.spectra.push(rr.golden);
        }
        Ok(out)
    }
}
