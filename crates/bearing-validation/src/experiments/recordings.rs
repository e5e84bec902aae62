//! The diagnosis chain on the measured recordings (the paper's test rig, Figs. 36–42, has no
//! published data): fast kurtogram → demodulation band → envelope spectrum → the kinematic fault
//! line of the seeded fault, searched from 3 % below to 1 % above its no-slip value (slip puts
//! measured lines up to ~2 % low).

use crate::claims::{num, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::golden::{DecimatedSpectrum, GoldenLine, GoldenSpectrum};
use crate::plot::{Figure, HeatMap, LineChart, Series, VLine};
use crate::recordings::{load_samples, read_manifest, RecordEntry, RecordFault};
use bearing_kinematics::RaceSpeeds;
use bearing_signal::{EnvelopeOptions, KurtogramOptions, SpectrumAnalyzer};
use rayon::prelude::*;
use std::path::Path;

/// Measured recordings.
pub struct Recordings;

/// Deepest kurtogram level.
pub const KURTOGRAM_LEVEL: usize = 6;
/// Detected when the peak exceeds this multiple of the median envelope spectrum around it.
pub const PROMINENCE: f64 = 3.0;
/// Search window around the kinematic line, relative.
pub const SEARCH_BELOW: f64 = 0.03;
/// Search window above.
pub const SEARCH_ABOVE: f64 = 0.01;

struct RecordResult {
    figures: Vec<Figure>,
    claim: Claim,
    golden: GoldenSpectrum,
}

/// The records this experiment reports on, one claim each (the records of
/// `../shared/data/bearing-recordings/manifest.ron`). When the data are absent their claims are
/// listed as not evaluated, with the reason, instead of vanishing from the count.
pub const RECORDS: [(&str, RecordFault, &str); 6] = [
    (
        "cwru_97_normal_48k_de",
        RecordFault::Healthy,
        "CWRU Bearing Data Center, 1796 rpm",
    ),
    (
        "cwru_105_ir007_12k_de",
        RecordFault::InnerRace,
        "CWRU Bearing Data Center, 1797 rpm",
    ),
    (
        "cwru_130_or007_12k_de",
        RecordFault::OuterRace,
        "CWRU Bearing Data Center, 1796 rpm",
    ),
    (
        "cwru_118_b007_12k_de",
        RecordFault::Ball,
        "CWRU Bearing Data Center, 1796 rpm",
    ),
    (
        "mfpt_outer_vload_1",
        RecordFault::OuterRace,
        "MFPT bearing fault data, 1500 rpm",
    ),
    (
        "mfpt_inner_vload_1",
        RecordFault::InnerRace,
        "MFPT bearing fault data, 1500 rpm",
    ),
];

/// The kinematic line searched for a record with this seeded fault.
fn target_line(fault: RecordFault) -> &'static str {
    match fault {
        RecordFault::InnerRace => "BPFI",
        RecordFault::OuterRace | RecordFault::Healthy => "BPFO",
        RecordFault::Ball => "BSF = 2 f_b",
    }
}

/// The claim of one record (statement and predicate follow from its fault).
fn record_claim(
    id: &str,
    fault: RecordFault,
    reading: String,
    measured: String,
    verdict: Verdict,
) -> Claim {
    let name = target_line(fault);
    let (statement, predicate) = if fault == RecordFault::Healthy {
        (
            "Healthy record: no fault line stands out at BPFO".to_string(),
            format!("peak near BPFO < {PROMINENCE} × local median"),
        )
    } else {
        (
            format!(
                "The {name} line of the seeded {fault:?} fault is found in the envelope spectrum"
            ),
            format!("peak in [−3 %, +1 %] of {name} ≥ {PROMINENCE} × local median"),
        )
    };
    Claim::new(
        format!("recordings.{id}"),
        statement,
        reading,
        predicate,
        "kurtogram band + Hann envelope spectrum, largest bin in [−3 %, +1 %] of the line",
        measured,
        verdict,
    )
}

/// The claims of the records that could not be analysed, as not evaluated with `reason`.
fn not_evaluated(ids: &[&str], reason: &str) -> Vec<Claim> {
    RECORDS
        .iter()
        .filter(|(id, _, _)| ids.contains(id))
        .map(|&(id, fault, reading)| {
            record_claim(
                id,
                fault,
                reading.to_string(),
                "(no data)".into(),
                Verdict::NotEvaluated(reason.to_string()),
            )
        })
        .collect()
}

fn analyse(dir: &Path, e: &RecordEntry) -> Result<RecordResult, ValidationError> {
    let x = load_samples(dir, e)?;
    let fs = e.sample_rate_hz;
    let geo = e.bearing.geometry()?;
    let sp = RaceSpeeds::from_rpm(e.rotating_race, e.shaft_speed_rpm)
        .map_err(|er| ValidationError::analysis("speeds", er))?;
    let f = geo.frequencies(&sp);
    let shaft = e.shaft_speed_rpm / 60.0;
    let opts = KurtogramOptions {
        max_level: KURTOGRAM_LEVEL,
        min_level: 1.0,
        exclude_lowest_band: true,
    };
    let kg = bearing_signal::fast_kurtogram(&x, fs, &opts)
        .map_err(|er| ValidationError::analysis("kurtogram", er))?;
    let band = kg.best.band();
    let mut an = SpectrumAnalyzer::new();
    let es = an
        .envelope_spectrum(
            &x,
            fs,
            &EnvelopeOptions {
                band: Some(band),
                ..EnvelopeOptions::default()
            },
        )
        .map_err(|er| ValidationError::analysis("envelope spectrum", er))?;
    let spec = &es.spectrum;
    let target_name = target_line(e.fault);
    let target = match e.fault {
        RecordFault::InnerRace => f.bpfi_hz,
        RecordFault::OuterRace | RecordFault::Healthy => f.bpfo_hz,
        RecordFault::Ball => f.ball_spin_twice_hz,
    };
    let (fdet, adet) = spec
        .peak_in(target * (1.0 - SEARCH_BELOW), target * (1.0 + SEARCH_ABOVE))
        .unwrap_or((f64::NAN, 0.0));
    let median = spec
        .median_in(0.5 * target, 1.5 * target)
        .unwrap_or(f64::NAN);
    let prominence = adet / median;
    let detected = prominence >= PROMINENCE;
    let fmax = 3.3 * f.bpfi_hz.max(f.ball_spin_twice_hz);
    let df = spec.axis.bin_width_hz();
    let n = ((fmax / df) as usize).min(spec.amplitude.len());
    let fr: Vec<f64> = (0..n).map(|k| k as f64 * df).collect();
    let mut marks = vec![
        VLine::new(shaft, "f_r"),
        VLine::new(f.cage_hz, "FTF"),
        VLine::new(f.bpfo_hz, "BPFO"),
        VLine::new(f.bpfi_hz, "BPFI"),
        VLine::new(f.ball_spin_twice_hz, "BSF"),
        VLine::new(2.0 * target, format!("2×{target_name}")),
        VLine::new(3.0 * target, format!("3×{target_name}")),
    ];
    if fdet.is_finite() {
        marks.push(VLine::new(fdet, format!("detected {:.1} Hz", fdet)));
    }
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    let fault_txt = format!("{:?}", e.fault);
    let mut figures = vec![Figure::line(
        format!("{}_envelope", e.id),
        format!(
            "{} ({}, {} rpm): envelope spectrum in the kurtogram band {:.0}–{:.0} Hz",
            e.id, fault_txt, e.shaft_speed_rpm, band.low_hz, band.high_hz
        ),
        LineChart::new(
            "frequency (Hz)",
            format!("envelope amplitude ({})", e.units),
        )
        .with(Series::line(
            "envelope spectrum (Hann)",
            fr,
            spec.amplitude[..n].to_vec(),
        ))
        .with_vlines(marks)
        .log_y(true)
        .x_range(0.0, fmax),
    )];
    let m = kg.matrix();
    let cols = m.first().map(|r| r.len()).unwrap_or(0);
    let cw = fs / 2.0 / cols.max(1) as f64;
    figures.push(Figure::heat(
        format!("{}_kurtogram", e.id),
        format!(
            "{}: fast kurtogram (best band centre {:.0} Hz, bandwidth {:.0} Hz, level {:.2})",
            e.id, kg.best.centre_hz, kg.best.bandwidth_hz, kg.best.level
        ),
        HeatMap {
            x_label: "frequency (Hz)".into(),
            y_label: "kurtogram row (levels 0, 1, 1.6, 2, …)".into(),
            z_label: "spectral kurtosis (-)".into(),
            x: (0..cols).map(|c| (c as f64 + 0.5) * cw).collect(),
            y: (0..m.len()).map(|r| r as f64).collect(),
            z: m,
            log_z: false,
        },
    ));
    let rel = (fdet - target) / target;
    let reading = format!("{}, {} rpm", e.source, e.shaft_speed_rpm);
    let measured = if e.fault == RecordFault::Healthy {
        format!(
            "BPFO {} Hz: peak {} at {} Hz, prominence {}",
            num(target),
            num(adet),
            num(fdet),
            num(prominence)
        )
    } else {
        format!(
            "{target_name} {} Hz: detected {} Hz ({:+.2} %), amplitude {} {}, prominence {}",
            num(target),
            num(fdet),
            100.0 * rel,
            num(adet),
            e.units,
            num(prominence)
        )
    };
    let verdict = Verdict::from_bool(detected != (e.fault == RecordFault::Healthy));
    let claim = record_claim(&e.id, e.fault, reading, measured, verdict);
    let golden = GoldenSpectrum {
        name: e.id.clone(),
        lines: vec![
            GoldenLine {
                label: "detected".into(),
                freq_hz: fdet,
                amplitude: adet,
            },
            GoldenLine {
                label: "kurtogram band centre".into(),
                freq_hz: kg.best.centre_hz,
                amplitude: kg.best.kurtosis,
            },
        ],
        decimated: DecimatedSpectrum::from_spectrum(df, &spec.amplitude, fmax, 200),
    };
    Ok(RecordResult {
        figures,
        claim,
        golden,
    })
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
         run the same diagnosis chain (band selection, envelope spectrum, kinematic fault lines) on public measured \
         records with seeded faults, to show the analysis side finds known fault lines in real data."
    }
    fn uses_recordings(&self) -> bool {
        true
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let all: Vec<&str> = RECORDS.iter().map(|r| r.0).collect();
        let dir = match cfg.recordings_dir.found() {
            Ok(d) => d,
            Err(reason) => {
                let reason = format!("recordings absent: {reason}");
                out.notes.push(format!(
                    "{reason}. The {} claims of this section are listed as not evaluated; the CWRU \
                     excerpts in fixtures/recordings/ serve the tests, not this report.",
                    all.len()
                ));
                out.claims = not_evaluated(&all, &reason);
                return Ok(out);
            }
        };
        let entries = read_manifest(dir)?;
        out.notes.push(format!(
            "Detection: largest envelope-spectrum bin within −{:.0} %…+{:.0} % of the kinematic line, divided by the median of the \
             envelope spectrum from 0.5 to 1.5 times the line (prominence). The healthy record's prominence at BPFO is the \
             reference for noise: with ~50 bins in the window the largest noise bin is typically 2–3 times the median.",
            100.0 * SEARCH_BELOW,
            100.0 * SEARCH_ABOVE
        ));
        let res: Vec<RecordResult> = entries
            .par_iter()
            .map(|e| analyse(dir, e))
            .collect::<Result<_, _>>()?;
        for r in res {
            out.figures.extend(r.figures);
            out.claims.push(r.claim);
            out.golden.spectra.push(r.golden);
        }
        let missing: Vec<&str> = all
            .iter()
            .copied()
            .filter(|id| !entries.iter().any(|e| e.id == *id))
            .collect();
        let reason = format!("record not in {}", dir.join("manifest.ron").display());
        out.claims.extend(not_evaluated(&missing, &reason));
        Ok(out)
    }
}
