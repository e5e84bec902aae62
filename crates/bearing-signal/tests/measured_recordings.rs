//! Envelope analysis of measured bearing recordings (CWRU, MFPT) in the fast-kurtogram band.
//!
//! Records: the CWRU excerpts committed in `fixtures/recordings/` (always), and the full records of
//! `../shared/data/bearing-recordings` (env `BEARING_RECORDINGS_DIR` overrides), which are
//! skipped with a note when absent or when `BEARING_NO_SHARED` is set.
//!
//! Rule fixed before looking at the results: the kurtogram depth is the deepest level whose
//! bands are still at least twice as wide as the highest kinematic fault frequency
//! (max(BPFO, BPFI)), so that a selected band can carry a carrier and its first pair of fault
//! sidebands; all levels and bands are eligible. Pass: the envelope spectrum (Hann, mean
//! removed) has its largest bin within ±2 % of the kinematic BPFI (inner-race records) or BPFO
//! (outer-race records), and that peak is ≥ 10× the median of the bins in 0.5–1.5× that frequency.
//! The healthy record must show neither. The ball-fault record is reported, not judged.
//!
//! The kinematic lines are computed here from the manifest geometry with the textbook formulas
//! (docs/model.md §2, inner race turning, outer race fixed), independently of bearing-kinematics,
//! which this crate does not depend on.

use bearing_signal::{fast_kurtogram, EnvelopeOptions, KurtogramOptions, SpectrumAnalyzer, Window};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
enum Race {
    Inner,
    Outer,
}

#[derive(Debug, Deserialize, PartialEq, Clone, Copy)]
enum Fault {
    Healthy,
    InnerRace,
    OuterRace,
    Ball,
}

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct Bearing {
    name: String,
    n_balls: usize,
    ball_diameter_m: f64,
    pitch_diameter_m: f64,
    contact_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct Multipliers {
    bpfi: f64,
    bpfo: f64,
    ftf: f64,
    bsf_twice_spin: f64,
}

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct Record {
    id: String,
    file: String,
    source: String,
    units: String,
    sample_rate_hz: f64,
    shaft_speed_rpm: f64,
    rotating_race: Race,
    load: String,
    fault: Fault,
    fault_size: String,
    bearing: Bearing,
    published_multipliers: Option<Multipliers>,
    samples: usize,
}

/// Kinematic lines (Hz) of a record whose shaft turns the inner race, outer race fixed.
struct Lines {
    shaft_hz: f64,
    cage_hz: f64,
    ball_spin_hz: f64,
    ball_spin_twice_hz: f64,
    bpfo_hz: f64,
    bpfi_hz: f64,
}

impl Lines {
    /// γ = (D_b / D) cos α; FTF = f_r (1 − γ)/2; BPFO = N f_r (1 − γ)/2; BPFI = N f_r (1 + γ)/2;
    /// f_b = (D / 2 D_b) f_r (1 − γ²).
    fn of(r: &Record) -> Self {
        assert!(
            matches!(r.rotating_race, Race::Inner),
            "{}: inner race turns",
            r.id
        );
        let b = &r.bearing;
        let fr = r.shaft_speed_rpm / 60.0;
        let g = b.ball_diameter_m / b.pitch_diameter_m * b.contact_angle_deg.to_radians().cos();
        let n = b.n_balls as f64;
        let spin = b.pitch_diameter_m / (2.0 * b.ball_diameter_m) * fr * (1.0 - g * g);
        Self {
            shaft_hz: fr,
            cage_hz: 0.5 * fr * (1.0 - g),
            ball_spin_hz: spin,
            ball_spin_twice_hz: 2.0 * spin,
            bpfo_hz: 0.5 * n * fr * (1.0 - g),
            bpfi_hz: 0.5 * n * fr * (1.0 + g),
        }
    }
}

fn load(dir: &Path, r: &Record) -> Vec<f64> {
    let path = dir.join(&r.file);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "measured record {} missing at {} ({e})",
            r.id,
            path.display()
        )
    });
    let npy = npyz::NpyFile::new(&bytes[..])
        .unwrap_or_else(|e| panic!("{}: not a .npy file: {e}", path.display()));
    let x: Vec<f64> = npy
        .into_vec()
        .unwrap_or_else(|e| panic!("{}: not float64: {e}", path.display()));
    assert_eq!(x.len(), r.samples, "{}: sample count", r.id);
    x
}

/// Peak within ±2 % of `f` and its ratio to the median over 0.5–1.5 f.
fn line_check(es: &bearing_signal::AmplitudeSpectrum, f: f64) -> (f64, f64) {
    let (fp, a) = es
        .peak_in(0.98 * f, 1.02 * f)
        .expect("band inside the spectrum");
    let med = es
        .median_in(0.5 * f, 1.5 * f)
        .expect("band inside the spectrum");
    (fp, a / med)
}

#[test]
fn envelope_in_kurtogram_band_shows_the_fault_lines() {
    if let Some(dir) = bearing_testkit::shared_recordings("the full recordings") {
        check_records(&dir, 6);
    }
}

#[test]
fn excerpts_show_the_fault_lines() {
    check_records(&bearing_testkit::excerpts_dir(), 4);
}

/// Applies the rule of the module documentation to every record of `dir/manifest.ron`.
fn check_records(dir: &Path, n_records: usize) {
    let manifest_path = dir.join("manifest.ron");
    let text = std::fs::read_to_string(&manifest_path).unwrap_or_else(|e| {
        panic!(
            "measured recordings manifest missing at {} ({e})",
            manifest_path.display()
        )
    });
    let records: Vec<Record> = ron::from_str(&text).expect("manifest.ron parses");
    assert_eq!(records.len(), n_records, "{}", manifest_path.display());
    let mut analyzer = SpectrumAnalyzer::new();
    let mut failures = Vec::new();
    eprintln!(
        "{:<24} {:>6} {:>9} {:>9} | {:>6} {:>9} {:>8} | {:>9} {:>7} {:>9} {:>7}",
        "record",
        "fault",
        "BPFO",
        "BPFI",
        "level",
        "fc",
        "bw",
        "f@BPFO",
        "ratio",
        "f@BPFI",
        "ratio"
    );
    for r in &records {
        let x = load(dir, r);
        let f = Lines::of(r);
        if let Some(p) = &r.published_multipliers {
            // The formulas above against the data provider's published multipliers.
            for (name, ours, published) in [
                ("BPFI", f.bpfi_hz, p.bpfi),
                ("BPFO", f.bpfo_hz, p.bpfo),
                ("FTF", f.cage_hz, p.ftf),
                ("BSF", f.ball_spin_twice_hz, p.bsf_twice_spin),
            ] {
                let rel = (ours / f.shaft_hz - published).abs() / published;
                assert!(rel < 1e-4, "{}: {name} multiplier off by {rel:.1e}", r.id);
            }
        }
        let fs = r.sample_rate_hz;
        let f_max = f.bpfo_hz.max(f.bpfi_hz);
        let by_length = (x.len() as f64).log2().floor() as usize - 7;
        let by_band = ((fs / (2.0 * f_max)).log2() - 1.0).floor() as usize;
        let max_level = by_length.min(by_band).max(1);
        let kg = fast_kurtogram(&x, fs, &KurtogramOptions::new(max_level)).expect("kurtogram");
        let band = kg.best.band();
        let es = analyzer
            .envelope_spectrum(
                &x,
                fs,
                &EnvelopeOptions {
                    band: Some(band),
                    squared: false,
                    window: Window::Hann,
                    n_fft: None,
                },
            )
            .expect("envelope spectrum");
        let s = &es.spectrum;
        let (fo, ro) = line_check(s, f.bpfo_hz);
        let (fi, ri) = line_check(s, f.bpfi_hz);
        eprintln!(
            "{:<24} {:>6} {:>9.3} {:>9.3} | {:>6.3} {:>9.1} {:>8.1} | {:>9.3} {:>7.1} {:>9.3} {:>7.1}  (max level {max_level}, K {:.2})",
            r.id,
            format!("{:?}", r.fault).chars().take(6).collect::<String>(),
            f.bpfo_hz,
            f.bpfi_hz,
            kg.best.level,
            kg.best.centre_hz,
            kg.best.bandwidth_hz,
            fo,
            ro,
            fi,
            ri,
            kg.best.kurtosis,
        );
        // For information only (no pass rule): the same with level 0 (the whole band) excluded.
        let mut o1 = KurtogramOptions::new(max_level);
        o1.min_level = 1.0;
        let kg1 = fast_kurtogram(&x, fs, &o1).expect("kurtogram");
        let es1 = analyzer
            .envelope_spectrum(
                &x,
                fs,
                &EnvelopeOptions {
                    band: Some(kg1.best.band()),
                    ..EnvelopeOptions::default()
                },
            )
            .expect("envelope spectrum");
        let (fo1, ro1) = line_check(&es1.spectrum, f.bpfo_hz);
        let (fi1, ri1) = line_check(&es1.spectrum, f.bpfi_hz);
        eprintln!(
            "    (info) level >= 1: level {:.3} fc {:.1} bw {:.1} K {:.2}: BPFO {fo1:.3} x{ro1:.1}, BPFI {fi1:.3} x{ri1:.1}",
            kg1.best.level, kg1.best.centre_hz, kg1.best.bandwidth_hz, kg1.best.kurtosis
        );
        match r.fault {
            Fault::InnerRace if ri < 10.0 => {
                failures.push(format!("{}: BPFI peak/median {ri:.2} < 10", r.id))
            }
            Fault::OuterRace if ro < 10.0 => {
                failures.push(format!("{}: BPFO peak/median {ro:.2} < 10", r.id))
            }
            Fault::Healthy if ri >= 10.0 || ro >= 10.0 => failures.push(format!(
                "{}: healthy record shows a fault line (BPFO {ro:.2}, BPFI {ri:.2})",
                r.id
            )),
            Fault::Ball => {
                let lines = [
                    ("cage", f.cage_hz),
                    ("ball spin f_b", f.ball_spin_hz),
                    ("2 f_b (BSF)", f.ball_spin_twice_hz),
                    ("shaft", f.shaft_hz),
                ];
                for (name, fl) in lines {
                    let (fp, rr) = line_check(s, fl);
                    eprintln!(
                        "    ball record {name:>14}: kinematic {fl:8.3} Hz, largest bin within ±2 % at {fp:8.3} Hz, peak/median(0.5–1.5×) {rr:6.2}"
                    );
                }
                let (fp, a) = s.peak_in(1.0, 400.0).expect("spectrum");
                eprintln!("    ball record: largest envelope line 1–400 Hz at {fp:.3} Hz (amplitude {a:.4e} g)");
            }
            _ => {}
        }
    }
    assert!(failures.is_empty(), "failed records: {failures:#?}");
}
