//! Fault impulse trains with and without slip, through every record the test can read
//! (issue 24, item 3): a strictly periodic train is removed by cepstrum pre-whitening, the raw
//! envelope keeps it, an outer-race comb is never taken for the inner race, and no stated
//! probability is 0.

use bearing_diagnosis::{
    diagnose, DiagnosisOptions, EnvelopeSource, FaultKind, Machine, Prewhiten, Status,
};
use bearing_kinematics::random::{standard_normal, uniform_open};
use bearing_kinematics::Geometry;

const FS: f64 = 12_000.0;

/// 10 s of a 3 kHz resonance (decay 800 /s: a −3 dB width of 255 Hz, about two BPFO spacings)
/// struck at BPFO of the CWRU 6205 at 1797 rpm, each impact `jitter` (fraction of a period,
/// uniform) early or late, plus Gaussian noise of `noise` times the train's standard deviation.
fn train(jitter: f64, noise: f64, seed: u64) -> (Vec<f64>, Machine) {
    train_with_decay(jitter, noise, seed, 800.0)
}

/// [`train`] with the resonance's decay rate `decay` (1/s).
fn train_with_decay(jitter: f64, noise: f64, seed: u64, decay: f64) -> (Vec<f64>, Machine) {
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
    let bpfo = machine.frequencies().unwrap().bpfo_hz;
    let n = 120_000;
    let mut x = vec![0.0; n];
    for k in 0..(10.0 * bpfo) as u64 {
        let t0 = (k as f64 + jitter * (uniform_open(seed, 1, k) - 0.5)) / bpfo;
        for i in (t0 * FS).ceil() as usize..((t0 + 0.008) * FS) as usize {
            let dt = i as f64 / FS - t0;
            if let Some(v) = x.get_mut(i) {
                *v += (-dt * decay).exp() * (std::f64::consts::TAU * 3000.0 * dt).sin();
            }
        }
    }
    let sd = bearing_signal::statistics(&x).unwrap().std_dev;
    for (i, v) in x.iter_mut().enumerate() {
        *v += noise * sd * standard_normal(seed, 2, i as u64);
    }
    (x, machine)
}

/// The default options with the raw record's envelope coherence read too.
fn with_coherence() -> DiagnosisOptions {
    DiagnosisOptions {
        raw_envelope: true,
        ..DiagnosisOptions::default()
    }
}

fn status(d: &bearing_diagnosis::Diagnosis, f: FaultKind) -> Status {
    d.verdict(f).unwrap().status
}

/// With slip (2 % jitter) and noise up to the train's standard deviation, the default chain
/// finds the outer race and nothing else, over several seeds.
#[test]
fn slipping_outer_race_train_is_found_with_noise_up_to_its_own_level() {
    for seed in 1..=4 {
        for noise in [0.5, 1.0] {
            let (x, m) = train(0.02, noise, seed);
            let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
            assert_eq!(
                d.present(),
                vec![FaultKind::OuterRace],
                "seed {seed} noise {noise}"
            );
            for v in &d.verdicts {
                assert!(v.false_alarm_probability > 0.0);
            }
        }
    }
}

/// Without slip: pre-whitened alone, the train is gone (never a wrong fault); raw, it is the
/// outer race (never the inner race, whose folded lattice holds BPFO = N f_r − BPFI), with a
/// stated probability above 0 and its exact size in logs. With `raw_envelope` the raw record's
/// envelope coherence is read beside the pre-whitened one: it never calls a wrong fault, but on this
/// narrow resonance (about six lines of the comb carry its power) the comb is no stronger
/// evidence of locked phases than six tones would give by chance (module docs of
/// `bearing_signal::envelope_coherence`), so it may stay absent.
#[test]
fn strictly_periodic_train_is_read_in_the_raw_envelope() {
    for (noise, seed) in [(0.0, 1), (0.5, 2), (1.0, 3)] {
        let (x, m) = train(0.0, noise, seed);
        let d = diagnose(&x, FS, &m, &DiagnosisOptions::default()).unwrap();
        if noise > 0.0 {
            // Pre-whitening removes the train; what is left is noise. (Noise-free, the floor is
            // the window's leakage of the comb, not noise, and the noise model does not hold.)
            assert!(d.present().is_empty(), "noise {noise}: {:?}", d.present());
        }
        if noise > 0.0 {
            let d = diagnose(&x, FS, &m, &with_coherence()).unwrap();
            let present = d.present();
            assert!(
                present.iter().all(|f| *f == FaultKind::OuterRace),
                "noise {noise}: {present:?}"
            );
        }
        let raw = DiagnosisOptions {
            prewhiten: Prewhiten::None,
            ..DiagnosisOptions::default()
        };
        let d = diagnose(&x, FS, &m, &raw).unwrap();
        // Noise-free, the floor is the comb's leakage and no stated probability means anything
        // (a ball "present" at 1e-1537 there, with or without the band search): only the
        // bounds of the stated numbers are checked.
        if noise > 0.0 {
            assert_eq!(d.present(), vec![FaultKind::OuterRace], "noise {noise}");
            let outer = d.verdict(FaultKind::OuterRace).unwrap();
            assert_eq!(
                outer.status,
                Status::Present,
                "noise {noise}: {}",
                outer.reason
            );
            assert_eq!(outer.envelope_source, EnvelopeSource::Raw);
            assert_ne!(
                status(&d, FaultKind::InnerRace),
                Status::Present,
                "noise {noise}"
            );
        }
        for v in &d.verdicts {
            assert!(v.false_alarm_probability > 0.0, "{v:?}");
            assert!(v.false_alarm_log10 <= 0.0);
        }
    }
}

/// The same strictly periodic train on a broader resonance (decay 3000 /s: some twenty lines of
/// the comb carry its power) in noise at half its level: over six seeds `raw_envelope` finds the
/// outer race, from the raw record's envelope coherence, on at least four (five when written;
/// on the narrow resonance of [`train`] none, at 800 and 1500 /s, as the physics bounds it), and
/// never another fault, at either resonance or at noise up to the train's own level.
#[test]
fn strictly_periodic_train_on_a_broad_resonance_is_found_with_the_raw_envelope() {
    let mut found = 0;
    for seed in 1..=6 {
        for (decay, noise) in [(3000.0, 0.5), (3000.0, 1.0), (800.0, 0.5)] {
            let (x, m) = train_with_decay(0.0, noise, seed, decay);
            let d = diagnose(&x, FS, &m, &with_coherence()).unwrap();
            let present = d.present();
            assert!(
                present.iter().all(|f| *f == FaultKind::OuterRace),
                "seed {seed} decay {decay} noise {noise}: {present:?}"
            );
            if decay == 3000.0 && noise == 0.5 && present == vec![FaultKind::OuterRace] {
                let outer = d.verdict(FaultKind::OuterRace).unwrap();
                assert_eq!(outer.envelope_source, EnvelopeSource::RawCoherence);
                // The kurtogram's band of the raw record beside every band of the tree.
                assert!(outer.spectra_searched > 2, "{}", outer.spectra_searched);
                found += 1;
            }
        }
    }
    assert!(found >= 4, "{found} of 6");
}

/// Tones at the harmonics of BPFO with unrelated phases (a comb of lines that is not an impulse
/// train: electrical or structural tones that happen to be spaced by BPFO) in noise: their beats
/// stand at BPFO in the raw squared envelope spectrum, but the raw envelope coherence does not
/// take them for a fault, over several seeds.
#[test]
fn a_comb_of_unlocked_tones_is_not_a_fault() {
    for seed in 1..=4u64 {
        let (_, m) = train(0.0, 0.0, seed);
        let bpfo = m.frequencies().unwrap().bpfo_hz;
        let x: Vec<f64> = (0..120_000)
            .map(|i| {
                let t = i as f64 / FS;
                let tones: f64 = (20..40)
                    .map(|k| {
                        let phase = std::f64::consts::TAU * uniform_open(seed, 4, k);
                        (std::f64::consts::TAU * k as f64 * bpfo * t + phase).cos()
                    })
                    .sum();
                tones + 0.3 * standard_normal(seed, 5, i as u64)
            })
            .collect();
        let d = diagnose(&x, FS, &m, &with_coherence()).unwrap();
        assert!(d.present().is_empty(), "seed {seed}: {:?}", d.present());
    }
}

/// An absent verdict on a noise record states its detection limit, below a tenth of the
/// record's mean square and named in its reason, and the share of the band's envelope power a
/// train would need, in (0, 1).
#[test]
fn absent_states_its_detection_limit() {
    let (noise_only, m) = {
        let (mut x, m) = train(0.02, 0.0, 9);
        for (i, v) in x.iter_mut().enumerate() {
            *v = standard_normal(9, 3, i as u64);
        }
        (x, m)
    };
    let d = diagnose(&noise_only, FS, &m, &DiagnosisOptions::default()).unwrap();
    let outer = d.verdict(FaultKind::OuterRace).unwrap();
    assert_eq!(outer.status, Status::Absent, "{}", outer.reason);
    let limit = outer
        .detection_limit
        .as_ref()
        .expect("absent states its limit");
    assert!(limit.amplitude > 0.0 && limit.relative_to_mean_square > 0.0);
    assert!(limit.relative_to_mean_square < 0.1, "{limit:?}");
    let share = limit.train_fraction.unwrap();
    assert!(share > 0.0 && share < 1.0, "{share}");
    for named in ["would have called", "of the band's envelope power"] {
        assert!(outer.reason.contains(named), "{}", outer.reason);
    }
}

/// The share of the band's envelope power an "absent" verdict states (`train_fraction`) rests
/// on a bound: a train's squared envelope is non-negative, so its lines are at most twice its
/// mean. Checked on the train itself: its first harmonic, read in the raw envelope of the
/// diagnosis band, lies between 0.5 and 1 times twice the mean squared envelope of that band (a
/// full-rate envelope, another code path), close to the bound for these short impulses (a
/// noise record's share: `absent_states_its_detection_limit`).
#[test]
fn an_absent_verdict_states_the_share_a_train_would_need() {
    let (x, m) = train_with_decay(0.0, 0.0, 4, 3000.0);
    let raw = DiagnosisOptions {
        prewhiten: Prewhiten::None,
        ..DiagnosisOptions::default()
    };
    let d = diagnose(&x, FS, &m, &raw).unwrap();
    let outer = d.verdict(FaultKind::OuterRace).unwrap();
    let line = outer.harmonics[0].line.metrics.unwrap().peak_amplitude;
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let env = bearing_signal::envelope_spectrum(
        &centred,
        FS,
        &bearing_signal::EnvelopeOptions {
            band: Some(bearing_signal::Band {
                low_hz: outer.band_hz[0],
                high_hz: outer.band_hz[1],
            }),
            squared: true,
            window: bearing_signal::Window::Hann,
            n_fft: None,
        },
    )
    .unwrap();
    let bound = 2.0 * env.envelope_mean;
    assert!(line <= bound * (1.0 + 1e-6), "{line} > {bound}");
    assert!(line >= 0.5 * bound, "{line} vs {bound}");
    eprintln!(
        "first harmonic {line:.3e} = {:.3} of the bound",
        line / bound
    );
}

/// The detection limit an "absent" verdict states is the line the test calls. Over 24 seeds: 2 s
/// of noise and a steady 3 kHz carrier (fixed band 2–4 kHz, no pre-whitening) is absent for the
/// outer race, with its limit; the same record with the carrier's squared envelope modulated at
/// BPFO and 2×BPFO so that those lines stand at the limit's per-harmonic `harmonics_detected`
/// (called with probability 0.9 each, so both with about 0.81) is called present on at least 17
/// seeds; at the per-harmonic threshold `harmonics` (each called a little over half the time)
/// on 2 to 14; at half of it on at most 2. (The modulation's scale is
/// read from the noise-free carrier's own squared envelope spectrum.)
#[test]
fn a_fault_at_the_stated_limit_is_called_with_the_stated_probability() {
    let m = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
    let bpfo = m.frequencies().unwrap().bpfo_hz;
    let options = DiagnosisOptions {
        band: bearing_diagnosis::BandChoice::Fixed {
            low_hz: 2000.0,
            high_hz: 4000.0,
        },
        prewhiten: Prewhiten::None,
        ..DiagnosisOptions::default()
    };
    let n = 24_000;
    let carrier = |a: [f64; 2]| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / FS;
                let tau = std::f64::consts::TAU;
                let power =
                    1.0 + a[0] * (tau * bpfo * t).cos() + a[1] * (tau * 2.0 * bpfo * t).cos();
                power.sqrt() * (tau * 3000.0 * t).cos()
            })
            .collect()
    };
    // The squared envelope spectrum's line per unit of modulation depth, harmonics 1 and 2.
    let mut a = bearing_signal::SpectrumAnalyzer::new();
    let band = bearing_signal::Band {
        low_hz: 2000.0,
        high_hz: 4000.0,
    };
    let mut scale = [0.0; 2];
    for (h, s) in scale.iter_mut().enumerate() {
        let mut depth = [0.0; 2];
        depth[h] = 0.1;
        let spectrum = a.record_spectrum(&carrier(depth), FS).unwrap();
        let ses = a
            .band_squared_envelope_spectrum(&spectrum, &band, bearing_signal::Window::Hann)
            .unwrap()
            .spectrum;
        let f = (h + 1) as f64 * bpfo;
        *s = ses.peak_in(0.99 * f, 1.01 * f).unwrap().1 / 0.1;
    }
    let (mut at_detected, mut at_threshold, mut at_half, mut seeds) = (0, 0, 0, 0);
    for seed in 1..=24u64 {
        let noise: Vec<f64> = (0..n).map(|i| standard_normal(seed, 7, i as u64)).collect();
        let with = |depth: [f64; 2]| -> Vec<f64> {
            carrier(depth)
                .iter()
                .zip(&noise)
                .map(|(c, w)| c + w)
                .collect()
        };
        let d0 = diagnose(&with([0.0, 0.0]), FS, &m, &options).unwrap();
        let outer = d0.verdict(FaultKind::OuterRace).unwrap();
        assert_eq!(
            outer.status,
            Status::Absent,
            "seed {seed}: {}",
            outer.reason
        );
        let limit = outer.detection_limit.as_ref().unwrap();
        let need = |list: &[(u32, f64)], h: u32| list.iter().find(|l| l.0 == h).unwrap().1;
        let depth_for = |list: &[(u32, f64)], factor: f64| {
            [
                factor * need(list, 1) / scale[0],
                factor * need(list, 2) / scale[1],
            ]
        };
        let called = |depth: [f64; 2]| {
            let d = diagnose(&with(depth), FS, &m, &options).unwrap();
            status(&d, FaultKind::OuterRace) == Status::Present
        };
        at_detected += usize::from(called(depth_for(&limit.harmonics_detected, 1.0)));
        at_threshold += usize::from(called(depth_for(&limit.harmonics, 1.0)));
        at_half += usize::from(called(depth_for(&limit.harmonics, 0.5)));
        seeds += 1;
    }
    eprintln!(
        "at the 0.9 line: {at_detected} of {seeds}; at the threshold: {at_threshold}; at half \
         the threshold: {at_half}"
    );
    assert!(at_detected >= 17, "{at_detected} of {seeds}");
    // At the threshold each line is called a little over half the time: both about 0.3.
    assert!(
        (2..=14).contains(&at_threshold),
        "{at_threshold} of {seeds}"
    );
    assert!(at_half <= 2, "{at_half} of {seeds}");
}
