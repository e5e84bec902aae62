//! Synthetic records with a known truth: an impulse train at a fault frequency exciting a
//! resonance, shaft harmonics, and Gaussian noise.

use bearing_diagnosis::{
    diagnose, BandChoice, DiagnosisError, DiagnosisOptions, FaultKind, Machine, Status,
};
use bearing_kinematics::Geometry;
use proptest::prelude::*;
use std::f64::consts::PI;

const FS: f64 = 12_000.0;

struct Gauss(u64);
impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// Shaft harmonics 1..=8 of `shaft_hz` (amplitude 0.5/h) plus unit Gaussian noise × `noise`.
fn background(n: usize, shaft_hz: f64, noise: f64, seed: u64) -> Vec<f64> {
    let mut g = Gauss(seed);
    (0..n)
        .map(|i| {
            let t = i as f64 / FS;
            let shaft: f64 = (1..=8)
                .map(|h| 0.5 / h as f64 * (2.0 * PI * h as f64 * shaft_hz * t + h as f64).cos())
                .sum();
            shaft + noise * g.next()
        })
        .collect()
}

/// Adds decaying 3 kHz rings struck at `rate_hz` (amplitude `a`), optionally amplitude-modulated
/// at `mod_hz` (depth 100 %: the load zone), as an inner-race defect passing through the load zone. Each impact
/// is moved by an independent random 0.5 % of the period (rolling elements slip; Randall & Antoni
/// 2011, §2.2): without it the record would be strictly periodic, a pure line spectrum that
/// cepstrum pre-whitening flattens with the noise.
fn add_impacts(x: &mut [f64], rate_hz: f64, a: f64, mod_hz: Option<f64>) {
    let period = 1.0 / rate_hz;
    let mut g = Gauss(99);
    let duration = x.len() as f64 / FS;
    let mut k = 0.0;
    while k * period < duration {
        let t0 = k * period + 0.005 * period * g.next();
        let m = mod_hz.map_or(1.0, |f| 0.5 * (1.0 + (2.0 * PI * f * t0).cos()));
        let first = ((t0 * FS).ceil().max(0.0)) as usize;
        let last = (((t0 + 8e-3) * FS) as usize).min(x.len());
        for (i, v) in x.iter_mut().enumerate().take(last).skip(first) {
            let since = i as f64 / FS - t0;
            *v += a * m * (-since * 900.0).exp() * (2.0 * PI * 3000.0 * since).sin();
        }
        k += 1.0;
    }
}

fn cwru() -> Machine {
    Machine::inner_rotating(Geometry::cwru_6205(), 1797.0)
}

#[test]
fn outer_race_impacts_are_present_and_nothing_else() {
    let m = cwru();
    let f = m.frequencies().unwrap();
    let mut x = background(60_000, m.shaft_hz(), 0.5, 1);
    add_impacts(&mut x, f.bpfo_hz, 1.0, None);
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    let o = d.verdict(FaultKind::OuterRace).unwrap();
    assert_eq!(o.status, Status::Present, "{}", o.reason);
    // The measured fundamental is BPFO within one bin of the 5 s record.
    let meas = o.measured_hz.unwrap();
    assert!(
        (meas - f.bpfo_hz).abs() < d.record.bin_hz,
        "{meas} vs {}",
        f.bpfo_hz
    );
    assert!(o.false_alarm_probability < 1e-10);
    assert_eq!(d.present(), vec![FaultKind::OuterRace]);
}

#[test]
fn inner_race_impacts_with_shaft_modulation_are_present() {
    let m = cwru();
    let f = m.frequencies().unwrap();
    let mut x = background(60_000, m.shaft_hz(), 0.5, 2);
    add_impacts(&mut x, f.bpfi_hz, 3.0, Some(m.shaft_hz()));
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    let v = d.verdict(FaultKind::InnerRace).unwrap();
    assert_eq!(v.status, Status::Present, "{}", v.reason);
    // Sidebands at ± shaft are found, and those at their carriers count in the evidence: the
    // stated log-probability is that of the agreeing harmonics times C(T_s, |S|) Π p_s.
    assert!(v.sidebands_detected[0] >= 2, "{:?}", v.sidebands_detected);
    let [k, t] = v.sidebands_agreeing;
    assert!(k >= 2 && k <= t, "{:?}", v.sidebands_agreeing);
    let p = |l: &bearing_diagnosis::LineEvidence| {
        l.metrics
            .unwrap()
            .false_alarm_probability
            .max(f64::MIN_POSITIVE)
            .log10()
    };
    let group: Vec<_> = v.harmonics.iter().filter(|h| h.agrees).collect();
    let choose = |n: usize, r: usize| -> f64 {
        (0..r)
            .map(|i| ((n - i) as f64 / (i + 1) as f64).log10())
            .sum()
    };
    let testable = v
        .harmonics
        .iter()
        .filter(|h| h.line.masked_by.is_none() && h.line.metrics.is_some())
        .count();
    let harmonics_only =
        choose(testable, group.len()) + group.iter().map(|h| p(&h.line)).sum::<f64>();
    let sidebands: f64 = group
        .iter()
        .flat_map(|h| &h.sidebands)
        .filter(|s| s.agrees_with_carrier)
        .map(p)
        .sum::<f64>()
        + choose(t, k);
    // Divided by the primary spectrum's Bonferroni weight: 1/2 of the budget when the raw
    // record's envelope coherence is searched beside it (the default).
    let weight: f64 = if v.spectra_searched > 1 { 0.5 } else { 1.0 };
    let expected = (harmonics_only + sidebands - weight.log10()).min(0.0);
    assert!(
        (v.false_alarm_log10 - expected).abs() < 1e-9 * expected.abs().max(1.0),
        "{} vs {expected}",
        v.false_alarm_log10
    );
    assert!(
        v.false_alarm_log10 < harmonics_only,
        "the sidebands strengthen the evidence"
    );
    assert!(
        v.reason
            .contains(&format!("with {k} of their {t} sidebands")),
        "{}",
        v.reason
    );
    assert_eq!(d.present(), vec![FaultKind::InnerRace]);
}

#[test]
fn shaft_harmonics_and_noise_are_never_a_fault() {
    let m = cwru();
    for seed in 10..16 {
        let x = background(48_000, m.shaft_hz(), 1.0, seed);
        let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
        assert!(d.present().is_empty(), "seed {seed}: {:?}", d.present());
    }
}

/// Issue 24, item 4: the envelope may state a race absent, never a ball: a healthy record's races
/// are absent with their detection limits, its ball inconclusive with the limit kept and the
/// reason why; where impacts at another rate are modulated at the cage rate, the ball's reason
/// names that modulation too.
#[test]
fn a_ball_is_never_called_absent_and_says_why() {
    let m = cwru();
    let f = m.frequencies().unwrap();
    let x = background(60_000, m.shaft_hz(), 1.0, 21);
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    for race in [FaultKind::OuterRace, FaultKind::InnerRace] {
        let v = d.verdict(race).unwrap();
        assert_eq!(v.status, Status::Absent, "{race:?}: {}", v.reason);
    }
    let ball = d.verdict(FaultKind::Ball).unwrap();
    assert_eq!(ball.status, Status::Inconclusive, "{}", ball.reason);
    assert!(ball.detection_limit.is_some(), "{ball:?}");
    assert!(ball.reason.contains("rolling track"), "{}", ball.reason);
    assert!(!ball.reason.contains("cage rate"), "{}", ball.reason);
    // Broadband noise fully modulated at the cage rate (rolling elements of unequal size, or a
    // ball defect carried through the load zone): the envelope holds the cage lines alone.
    let mut g = Gauss(23);
    let mut y = background(60_000, m.shaft_hz(), 0.2, 22);
    for (i, v) in y.iter_mut().enumerate() {
        let t = i as f64 / FS;
        *v += (1.0 + (2.0 * PI * f.cage_hz * t).cos()) * g.next();
    }
    let d = diagnose(&y, FS, &m, &DiagnosisOptions::default()).unwrap();
    let cage = d.verdict(FaultKind::Cage).unwrap();
    assert!(cage.harmonics.iter().any(|h| h.line.detected), "{cage:?}");
    let ball = d.verdict(FaultKind::Ball).unwrap();
    assert_eq!(ball.status, Status::Inconclusive, "{}", ball.reason);
    assert!(ball.reason.contains("cage rate"), "{}", ball.reason);
    assert!(d.present().is_empty(), "{:?}", d.present());
}

#[test]
fn a_fault_line_on_a_shaft_harmonic_is_inconclusive() {
    // N = 9, d/D = 1/9: BPFO = N/2 (1 − d/D) f_r = 4 f_r exactly, on the 4th shaft harmonic.
    let g = Geometry::new(9, 5e-3, 45e-3, 0.0, 0.0).unwrap();
    let m = Machine::inner_rotating(g, 1800.0);
    let f = m.frequencies().unwrap();
    assert!((f.bpfo_hz - 120.0).abs() < 1e-9);
    let mut x = background(60_000, m.shaft_hz(), 0.5, 3);
    add_impacts(&mut x, f.bpfo_hz, 1.0, None);
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    let o = d.verdict(FaultKind::OuterRace).unwrap();
    assert_eq!(o.status, Status::Inconclusive, "{}", o.reason);
    assert!(o.harmonics.iter().all(|h| h.line.masked_by.is_some()));
}

#[test]
fn a_record_too_short_for_the_cage_lines_is_inconclusive_for_the_cage() {
    // 0.25 s: bins of 4 Hz; the cage band (12 Hz ± 2 %) holds no bins.
    let m = cwru();
    let x = background(3_000, m.shaft_hz(), 1.0, 4);
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    let c = d.verdict(FaultKind::Cage).unwrap();
    assert_eq!(c.status, Status::Inconclusive, "{}", c.reason);
}

#[test]
fn bad_input_is_one_clear_error() {
    let m = cwru();
    let x = background(20_000, m.shaft_hz(), 1.0, 5);
    let opts = DiagnosisOptions::default();
    let field = |e: DiagnosisError| e.to_string();
    assert!(field(diagnose(&[], FS, &m, &opts).unwrap_err()).contains("record"));
    assert!(field(diagnose(&x, 0.0, &m, &opts).unwrap_err()).contains("fs_hz"));
    assert!(field(diagnose(&x, f64::NAN, &m, &opts).unwrap_err()).contains("fs_hz"));
    let mut y = x.clone();
    y[7] = f64::NAN;
    assert!(field(diagnose(&y, FS, &m, &opts).unwrap_err()).contains("[7]"));
    let slow = Machine {
        speed_rpm: -5.0,
        ..m
    };
    assert!(field(diagnose(&x, FS, &slow, &opts).unwrap_err()).contains("speed_rpm"));
    let above = DiagnosisOptions {
        band: BandChoice::Fixed {
            low_hz: 2000.0,
            high_hz: 7000.0,
        },
        ..opts
    };
    assert!(field(diagnose(&x, FS, &m, &above).unwrap_err()).contains("Nyquist"));
    let narrow = DiagnosisOptions {
        band: BandChoice::Fixed {
            low_hz: 3000.0,
            high_hz: 3100.0,
        },
        ..opts
    };
    assert!(field(diagnose(&x, FS, &m, &narrow).unwrap_err()).contains("narrower"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]
    /// Scaling the record by any non-zero constant changes no verdict and no false-alarm
    /// probability (every statistic is a ratio).
    #[test]
    fn scaling_changes_no_verdict(scale in prop_oneof![1e-6f64..1e-3, 1e3f64..1e6, -1e3f64..-1e-3]) {
        let m = cwru();
        let f = m.frequencies().unwrap();
        let mut x = background(36_000, m.shaft_hz(), 0.7, 6);
        add_impacts(&mut x, f.bpfo_hz, 0.4, None);
        let a = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
        let y: Vec<f64> = x.iter().map(|v| v * scale).collect();
        let b = diagnose(&y, FS, &m, &DiagnosisOptions::default()).unwrap();
        prop_assert_eq!(&a.band.low_hz, &b.band.low_hz);
        for (va, vb) in a.verdicts.iter().zip(&b.verdicts) {
            prop_assert_eq!(va.status, vb.status);
            let (pa, pb) = (va.false_alarm_probability, vb.false_alarm_probability);
            prop_assert!((pa - pb).abs() <= 1e-6 * pa.max(pb) + 1e-300, "{} vs {}", pa, pb);
        }
    }
}

/// Issue "hostile inputs, second round", item 1: a dead sensor (constant, zero, round-off only)
/// is an error naming the record, not four verdicts computed from round-off.
#[test]
fn a_record_with_no_signal_is_an_error() {
    let m = cwru();
    for (x, what) in [
        (vec![0.0; 12_000], "every sample is 0"),
        (vec![3.0; 12_000], "every sample is 3"),
        (vec![-0.37; 12_000], "every sample is -0.37"),
    ] {
        let e = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap_err();
        assert!(matches!(e, DiagnosisError::Record(_)), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains("record") && msg.contains("no signal"), "{msg}");
        assert!(msg.contains(what), "{msg}");
    }
}

/// Gains of 1e-30 and 1e30 and a DC offset of 1e12 change no verdict (item 1 must keep this).
#[test]
fn extreme_gains_and_a_large_offset_change_no_verdict() {
    let m = cwru();
    let f = m.frequencies().unwrap();
    let mut x = background(36_000, m.shaft_hz(), 0.7, 6);
    add_impacts(&mut x, f.bpfo_hz, 0.4, None);
    let a = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    // (what, gain, offset)
    let transforms = [
        ("gain 1e-30", 1e-30, 0.0),
        ("gain 1e30", 1e30, 0.0),
        ("offset 1e12", 1.0, 1e12),
    ];
    for (what, gain, offset) in transforms {
        let y: Vec<f64> = x.iter().map(|&v| v * gain + offset).collect();
        let b = diagnose(&y, FS, &m, &DiagnosisOptions::default()).unwrap();
        for (va, vb) in a.verdicts.iter().zip(&b.verdicts) {
            assert_eq!(va.status, vb.status, "{what}: {:?}", va.fault);
        }
    }
}

/// Item 5: an implausible sample rate and a mains frequency outside 15..=420 Hz are refused
/// naming the field.
#[test]
fn implausible_rates_and_mains_are_refused() {
    let m = cwru();
    let f = m.frequencies().unwrap();
    let mut x = background(12_000, m.shaft_hz(), 0.7, 6);
    add_impacts(&mut x, f.bpfo_hz, 0.4, None);
    let o = DiagnosisOptions::default();
    let msg = diagnose(&x, 1e300, &m, &o).unwrap_err().to_string();
    assert!(
        msg.contains("fs_hz") && msg.contains("1e300") && msg.len() < 200,
        "{msg}"
    );
    for mains in [0.001, 14.0, 1000.0] {
        let bad = Machine {
            mains_hz: Some(mains),
            ..m
        };
        let msg = diagnose(&x, FS, &bad, &o).unwrap_err().to_string();
        assert!(
            msg.contains("machine.mains_hz") && msg.contains("15..=420"),
            "{msg}"
        );
    }
    for mains in [16.7, 50.0, 60.0, 400.0] {
        let ok = Machine {
            mains_hz: Some(mains),
            ..m
        };
        ok.check().unwrap();
    }
}

/// Item 9: a harmonic masked by a mains line is not tested, so its band's number does not
/// become the "smallest false-alarm probability" of an absent verdict.
#[test]
fn a_masked_harmonic_does_not_set_the_smallest_false_alarm() {
    let m0 = cwru();
    let f = m0.frequencies().unwrap();
    // Electrical modulation at 2 x BPFO: a strong envelope line on BPFO's 2nd harmonic, which
    // the mains (given as that frequency) masks.
    let mains = 2.0 * f.bpfo_hz;
    let m = Machine {
        mains_hz: Some(mains),
        ..m0
    };
    let mut x = background(60_000, m.shaft_hz(), 0.5, 3);
    add_impacts(&mut x, mains, 1.0, None);
    let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
    let o = d.verdict(FaultKind::OuterRace).unwrap();
    let masked: Vec<_> = o
        .harmonics
        .iter()
        .filter(|h| h.line.masked_by.is_some())
        .collect();
    assert!(!masked.is_empty(), "{o:?}");
    if o.status == Status::Absent {
        let tested_min = o
            .harmonics
            .iter()
            .filter(|h| h.line.masked_by.is_none())
            .filter_map(|h| h.line.metrics.map(|m| m.false_alarm_probability))
            .fold(1.0, f64::min);
        assert!(
            o.reason.contains(&format!("{tested_min:.1e}")),
            "{tested_min:.1e} not in {}",
            o.reason
        );
        for h in masked {
            if let Some(mm) = h.line.metrics {
                if mm.false_alarm_probability < tested_min {
                    assert!(
                        !o.reason
                            .contains(&format!("{:.1e}", mm.false_alarm_probability)),
                        "{}",
                        o.reason
                    );
                }
            }
        }
    } else {
        panic!("expected absent: {:?} {}", o.status, o.reason);
    }
}
