//! The measurement chain (`bearing_dynamics::measurement`) against independent truth: the
//! analytic transmissibility of a base-excited SDOF resonator, the stated SNR, white Gaussian
//! statistics, exact DFTs of the interference lines, the anti-alias decimation, the identity of
//! the default chain, and the RON form.

use bearing_dynamics::measurement::{
    measure, GearMesh, Interference, Mains, Measurement, MeasurementError, Mode, Noise, SensorAxis,
    NOISE_STREAM,
};
use realfft::num_complex::Complex64;
use std::f64::consts::{PI, TAU};

/// Exact DFT of `x` (rate `fs`, sample i at `t0 + i/fs`) at frequency `f`: the complex amplitude
/// `(2/N) Σ x_i e^{−j2πf t_i}`, i.e. `A e^{jφ}` for `A cos(2πf t + φ)` over whole cycles.
fn dft(x: &[f64], fs: f64, t0: f64, f: f64) -> Complex64 {
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let cycles = (f * (t0 + i as f64 / fs)).rem_euclid(1.0);
            Complex64::from_polar(v, -TAU * cycles)
        })
        .sum::<Complex64>()
        * (2.0 / n)
}

/// Population variance (mean removed, divided by N), two-pass.
fn var(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
}

fn tone(n: usize, fs: f64, f: f64, a: f64) -> Vec<f64> {
    (0..n)
        .map(|i| a * (TAU * f * i as f64 / fs).cos())
        .collect()
}

fn no_shaft(_: f64) -> f64 {
    0.0
}

fn invalid_field(e: MeasurementError) -> String {
    match e {
        MeasurementError::Invalid { field, message } => {
            assert!(!message.contains('\n'), "{message}");
            field
        }
        e => panic!("{e}"),
    }
}

/// Analytic base-excitation transmissibility `(2ζω s + ω²)/(s² + 2ζω s + ω²)` at `s = jΩ`.
fn transmissibility(omega: f64, natural: f64, zeta: f64) -> Complex64 {
    let s = Complex64::new(0.0, omega);
    (2.0 * zeta * natural * s + natural * natural)
        / (s * s + 2.0 * zeta * natural * s + natural * natural)
}

/// (a) A sine through one mode and through two summed modes comes out, after the transient, with
/// amplitude and phase of `Σ gain_i H_i(jΩ(f))`, Ω(f) = 2 fs tan(πf/fs) the bilinear map (exact);
/// and within (πf/fs)² of the continuous-time H(j2πf).
#[test]
fn a_sine_through_the_modes_has_the_analytic_gain() {
    let fs = 100_000.0;
    let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
    let modes = [
        Mode::default(),
        Mode {
            natural_hz: 7000.0,
            damping_ratio: 0.02,
            gain: -0.5,
        },
    ];
    for f in [1000.0, 2900.0, 3000.0, 5000.0] {
        let x = tone(30_000, fs, f, 1.0); // 0.3 s; the transient decays as exp(−ζω_n t)
        for k in 1..=2 {
            let m = Measurement {
                transmission: modes[..k].to_vec(),
                ..Measurement::default()
            };
            let y = measure(&x, fs, 0.0, &no_shaft, &m).unwrap().signal;
            let got = dft(&y[10_000..], fs, 0.1, f); // 0.2 s = whole cycles of every f
            let want: Complex64 = modes[..k]
                .iter()
                .map(|md| {
                    let w = warp(md.natural_hz);
                    transmissibility(warp(f), w, md.damping_ratio) * md.gain
                })
                .sum();
            assert!(
                (got - want).norm() < 1e-6 * want.norm(),
                "{f} {k}: {got} vs {want}"
            );
            let analog: Complex64 = modes[..k]
                .iter()
                .map(|md| {
                    transmissibility(TAU * f, TAU * md.natural_hz, md.damping_ratio) * md.gain
                })
                .sum();
            assert!((got.norm() / analog.norm() - 1.0).abs() < 2e-2, "{f}");
        }
    }
    // At the resonance of the default mode: |H| = √(1 + 4ζ²)/(2ζ) = 10.0499.
    let x = tone(30_000, fs, 3000.0, 1.0);
    let m = Measurement {
        transmission: vec![Mode::default()],
        ..Measurement::default()
    };
    let y = measure(&x, fs, 0.0, &no_shaft, &m).unwrap().signal;
    let a = dft(&y[10_000..], fs, 0.1, 3000.0).norm();
    assert!(
        (a - (1.0f64 + 4.0 * 0.0025).sqrt() / 0.1).abs() < 1e-5,
        "{a}"
    );
}

fn noisy_case(snr_db: f64, seed: u64) -> (Vec<f64>, Vec<f64>, f64, f64) {
    let fs = 48_000.0;
    let n = 1 << 16;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            0.3 + (TAU * 1234.5 * t).sin() + 0.2 * (TAU * 9000.0 * t).cos()
        })
        .collect();
    let mut m = Measurement {
        transmission: vec![Mode::default()],
        interference: Interference {
            shaft_harmonics_m_s2: vec![0.4, 0.1],
            ..Interference::default()
        },
        ..Measurement::default()
    };
    let shaft = |t: f64| 29.95 * t;
    let clean = measure(&x, fs, 0.0, &shaft, &m).unwrap();
    assert_eq!(clean.noise_rms_m_s2, 0.0);
    m.noise = Some(Noise { snr_db, seed });
    let noisy = measure(&x, fs, 0.0, &shaft, &m).unwrap();
    assert_eq!(clean.signal_rms_m_s2, noisy.signal_rms_m_s2);
    assert!((clean.signal_rms_m_s2 / var(&clean.signal).sqrt() - 1.0).abs() < 1e-12);
    (
        clean.signal,
        noisy.signal,
        noisy.signal_rms_m_s2,
        noisy.noise_rms_m_s2,
    )
}

/// (b) The stated SNR is met: 10 log10(P_s/P_n), both computed here from the clean and noisy
/// records, equals snr_db (to round-off; the bound is 0.05 dB), and the reported RMS agree.
#[test]
fn the_stated_snr_is_met() {
    for snr in [-20.0, 0.0, 6.0, 20.0, 60.0, 110.0] {
        let (clean, noisy, s_rms, n_rms) = noisy_case(snr, 3);
        let noise: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a - b).collect();
        let got = 10.0 * (var(&clean) / var(&noise)).log10();
        assert!((got - snr).abs() < 0.05, "{snr}: {got}");
        assert!(
            (got - snr).abs() < 1e-6,
            "{snr}: {got} (the scaling is exact)"
        );
        assert!((n_rms / var(&noise).sqrt() - 1.0).abs() < 1e-6);
        assert!((20.0 * (s_rms / n_rms).log10() - snr).abs() < 1e-9);
    }
}

/// (b) The noise is white Gaussian: its periodogram, averaged over 16 bands of 2048 bins, is flat
/// (each band's mean within 5 standard errors, 5/√2048 = 11 %, of the overall mean); kurtosis
/// within 5 standard errors (5 √(24/N) = 0.096) of 3, skewness within 5 √(6/N) = 0.048 of 0.
#[test]
fn the_noise_is_white_and_gaussian() {
    let (clean, noisy, _, _) = noisy_case(0.0, 11);
    let e: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a - b).collect();
    let n = e.len();
    let mean = e.iter().sum::<f64>() / n as f64;
    let m2 = var(&e);
    let m3 = e.iter().map(|v| (v - mean).powi(3)).sum::<f64>() / n as f64;
    let m4 = e.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n as f64;
    let kurt = m4 / (m2 * m2);
    let skew = m3 / m2.powf(1.5);
    assert!(
        (kurt - 3.0).abs() < 5.0 * (24.0 / n as f64).sqrt(),
        "{kurt}"
    );
    assert!(skew.abs() < 5.0 * (6.0 / n as f64).sqrt(), "{skew}");
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut input = e.clone();
    let mut spec = fft.make_output_vec();
    fft.process(&mut input, &mut spec).unwrap();
    let p: Vec<f64> = spec[1..n / 2].iter().map(|c| c.norm_sqr()).collect();
    let total = p.iter().sum::<f64>() / p.len() as f64;
    let band = p.len() / 16;
    for b in 0..16 {
        let m = p[b * band..(b + 1) * band].iter().sum::<f64>() / band as f64;
        assert!(
            (m / total - 1.0).abs() < 5.0 / (band as f64).sqrt(),
            "band {b}: {}",
            m / total
        );
    }
}

/// (b) The noise is a pure function of the seed: the same seed gives the same bits, another seed
/// other values; the draw is `standard_normal(seed, NOISE_STREAM, i)` scaled.
#[test]
fn the_noise_is_a_function_of_the_seed() {
    let (_, a, _, _) = noisy_case(10.0, 5);
    let (_, b, _, _) = noisy_case(10.0, 5);
    let (clean, c, _, _) = noisy_case(10.0, 6);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let differ = a.iter().zip(&c).filter(|(x, y)| x != y).count();
    assert!(differ > a.len() - 10, "{differ}");
    // the noise of seed 6 is proportional to the counter-based normals of that seed
    let z: Vec<f64> = (0..c.len() as u64)
        .map(|i| bearing_kinematics::random::standard_normal(6, NOISE_STREAM, i))
        .collect();
    let scale = (c[0] - clean[0]) / z[0];
    for i in [1, 100, 65_000] {
        assert!(((c[i] - clean[i]) / z[i] / scale - 1.0).abs() < 1e-6);
    }
}

/// (c) Shaft orders, gear-mesh orders and mains lines sit at their frequencies with their
/// amplitudes and the documented phases (shaft 0.7 k, gear 1.1 h, mains 0.3 h rad), read by exact
/// DFTs over whole cycles of a record starting at t0 = 0.25 s.
#[test]
fn interference_lines_have_their_amplitudes_and_phases() {
    let (fs, f_shaft, t0) = (12_000.0, 30.0, 0.25);
    let m = Measurement {
        interference: Interference {
            shaft_harmonics_m_s2: vec![0.5, 0.2, 0.1],
            gear_mesh: Some(GearMesh {
                teeth: 20,
                amplitude_m_s2: 0.05,
                harmonics: 3,
            }),
            mains: Some(Mains {
                frequency_hz: 50.0,
                amplitudes_m_s2: vec![0.3, 0.07],
            }),
        },
        ..Measurement::default()
    };
    let x = vec![0.0; 12_000];
    let y = measure(&x, fs, t0, &|t| f_shaft * t, &m).unwrap().signal;
    let mut lines = vec![];
    for (k, a) in [0.5, 0.2, 0.1].into_iter().enumerate() {
        let k = (k + 1) as f64;
        lines.push((k * f_shaft, a, 0.7 * k));
    }
    for h in 1..=3 {
        lines.push((20.0 * h as f64 * f_shaft, 0.05, 1.1 * h as f64));
    }
    lines.push((50.0, 0.3, 0.3));
    lines.push((100.0, 0.07, 0.6));
    for (f, a, phase) in lines {
        let want = Complex64::from_polar(a, phase);
        // referred to absolute time: sample i at t0 + i/fs
        let got = dft(&y, fs, t0, f);
        assert!((got - want).norm() < 1e-9, "{f} Hz: {got} vs {want}");
    }
    // nothing else: the record is exactly these lines
    let rest: f64 = [45.0, 75.0, 150.0, 610.0]
        .iter()
        .map(|&f| dft(&y, fs, 0.0, f).norm())
        .sum();
    assert!(rest < 1e-9, "{rest}");
}

/// (c) With a linear speed ramp φ(t) = f0 t + a t²/2 the instantaneous phase of an order follows
/// 2π k φ(t) + 0.7 k (read by the Hilbert transform in the middle of the record, to 0.01 rad).
#[test]
fn shaft_lines_follow_a_speed_ramp() {
    let (fs, f0, a, k) = (12_000.0, 20.0, 40.0, 3usize);
    let phi = |t: f64| f0 * t + 0.5 * a * t * t;
    let mut amps = vec![0.0; k];
    amps[k - 1] = 1.0;
    let m = Measurement {
        interference: Interference {
            shaft_harmonics_m_s2: amps,
            ..Interference::default()
        },
        ..Measurement::default()
    };
    let y = measure(&vec![0.0; 24_000], fs, 0.0, &phi, &m)
        .unwrap()
        .signal;
    let z = bearing_signal::analytic_signal(&y).unwrap();
    for i in (4_000..20_000).step_by(997) {
        let t = i as f64 / fs;
        let want = TAU * k as f64 * phi(t) + 0.7 * k as f64;
        let d = (z[i].arg() - want).rem_euclid(TAU);
        let d = d.min(TAU - d);
        assert!(d < 0.01, "t {t}: {d}");
        assert!((z[i].norm() - 1.0).abs() < 0.01);
    }
}

/// (c) Lines at or above 0.45 × the output rate are dropped whole; those below are kept. With a
/// ramp the highest shaft rate over the record decides.
#[test]
fn lines_above_the_limit_are_dropped() {
    let fs = 12_000.0; // limit 5400 Hz: orders up to 174 of 31 Hz (5394 Hz) are kept
    let m = Measurement {
        interference: Interference {
            shaft_harmonics_m_s2: vec![1e-3; 200],
            mains: Some(Mains {
                frequency_hz: 1800.0,
                amplitudes_m_s2: vec![0.1, 0.1, 0.1, 0.1], // 1800, 3600 kept; 5400, 7200 dropped
            }),
            ..Interference::default()
        },
        ..Measurement::default()
    };
    let y = measure(&vec![0.0; 12_000], fs, 0.0, &|t| 31.0 * t, &m)
        .unwrap()
        .signal;
    let a = |f: f64| dft(&y, fs, 0.0, f).norm();
    assert!((a(174.0 * 31.0) - 1e-3).abs() < 1e-9);
    assert!((a(3600.0) - 0.1).abs() < 1e-9);
    assert!(a(175.0 * 31.0) < 1e-9, "{}", a(175.0 * 31.0));
    assert!(a(5400.0) < 1e-9, "{}", a(5400.0));
    // 7200 Hz would alias to 4800 Hz, order 190 (5890 Hz) would alias to 6110 → 5890
    assert!(a(4800.0) < 1e-9 && a(190.0 * 31.0) < 1e-9);
    // A ramp from 10 to 30 rev/s: order 181 reaches 5430 Hz at the end, so it is dropped
    // everywhere; order 179 (at most 5370 Hz) is kept.
    let ramp = |t: f64| 10.0 * t + 10.0 * t * t;
    let one_order = |k: usize| {
        let mut amps = vec![0.0; k];
        amps[k - 1] = 1.0;
        let mut m = Measurement::default();
        m.interference.shaft_harmonics_m_s2 = amps;
        measure(&vec![0.0; 12_000], fs, 0.0, &ramp, &m)
            .unwrap()
            .signal
    };
    assert!(one_order(181).iter().all(|&v| v == 0.0));
    let kept = one_order(179);
    assert!((var(&kept) - 0.5).abs() < 1e-3, "{}", var(&kept));
}

/// (d) Decimation 1.2 MHz → 12 kHz (factor 100): length ⌈N/100⌉ and rate; a 3 kHz tone passes
/// with loss < 1e-3; 7.5 kHz (above the new Nyquist 6 kHz, alias at 4.5 kHz) comes out ≥ 35 dB
/// down; 204.8 kHz → 51.2 kHz works.
#[test]
fn decimation_to_a_daq_rate() {
    let fs = 1.2e6;
    let n = 240_050; // 0.2 s and a bit: ⌈n/100⌉ = 2401
    let m = Measurement {
        sample_rate_hz: Some(12_000.0),
        ..Measurement::default()
    };
    let x = tone(n, fs, 3000.0, 1.0);
    let r = measure(&x, fs, 0.0, &no_shaft, &m).unwrap();
    assert_eq!((r.signal.len(), r.sample_rate_hz), (2401, 12_000.0));
    let mid = &r.signal[600..1800]; // 0.1 s, whole cycles, away from the ends
    let a = dft(mid, 12_000.0, 0.05, 3000.0);
    assert!((a.norm() - 1.0).abs() < 1e-3 && a.arg().abs() < 1e-3, "{a}");
    for (i, v) in r.signal.iter().enumerate().skip(200).take(2000) {
        assert!((v - (TAU * 3000.0 * i as f64 / 12_000.0).cos()).abs() < 1e-3);
    }
    let x = tone(n, fs, 7500.0, 1.0);
    let r = measure(&x, fs, 0.0, &no_shaft, &m).unwrap();
    let alias = dft(&r.signal[600..1800], 12_000.0, 0.05, 4500.0).norm();
    assert!(20.0 * alias.log10() <= -35.0, "{alias}");
    let m = Measurement {
        sample_rate_hz: Some(51_200.0),
        ..Measurement::default()
    };
    let x = tone(20_480, 204_800.0, 1000.0, 1.0);
    let r = measure(&x, 204_800.0, 0.0, &no_shaft, &m).unwrap();
    assert_eq!((r.signal.len(), r.sample_rate_hz), (5120, 51_200.0));
    let a = dft(&r.signal[1024..4096], 51_200.0, 0.02, 1000.0).norm();
    assert!((a - 1.0).abs() < 1e-3);
}

/// (d) A DAQ rate that does not divide the source rate (1 MHz / 12 kHz = 83.33) or lies above it
/// is refused in one line naming `measurement.sample_rate_hz`, suggesting source rates that work.
#[test]
fn a_non_integer_decimation_is_refused() {
    let x = vec![0.0; 1000];
    let m = Measurement {
        sample_rate_hz: Some(12_000.0),
        ..Measurement::default()
    };
    let e = measure(&x, 1e6, 0.0, &no_shaft, &m).unwrap_err();
    let msg = e.to_string();
    assert_eq!(invalid_field(e), "measurement.sample_rate_hz");
    assert!(
        msg.contains("83.333333") && msg.contains("9.96e5") && msg.contains("1.008e6"),
        "{msg}"
    );
    let m = Measurement {
        sample_rate_hz: Some(2e6),
        ..Measurement::default()
    };
    let e = measure(&x, 1e6, 0.0, &no_shaft, &m).unwrap_err();
    assert_eq!(invalid_field(e), "measurement.sample_rate_hz");
    // 1 MHz → 12.5 kHz is the integer 80; a ratio off by 1e-12 relative is accepted
    let m = Measurement {
        sample_rate_hz: Some(12_500.0 * (1.0 + 1e-12)),
        ..Measurement::default()
    };
    assert_eq!(
        measure(&x, 1e6, 0.0, &no_shaft, &m).unwrap().signal.len(),
        13
    );
}

/// (e) The default chain returns the source bit for bit (signed zeros included), and so does an
/// explicit DAQ rate equal to the source rate.
#[test]
fn the_default_chain_is_the_identity() {
    let x: Vec<f64> = (0..5000)
        .map(|i| {
            if i % 7 == 0 {
                -0.0
            } else {
                (i as f64 * 0.37).sin() * 1e-3
            }
        })
        .collect();
    for m in [
        Measurement::default(),
        Measurement {
            sample_rate_hz: Some(1e5),
            channel: SensorAxis::Y,
            ..Measurement::default()
        },
    ] {
        let r = measure(&x, 1e5, 0.7, &|_| f64::NAN, &m).unwrap();
        assert_eq!(r.sample_rate_hz, 1e5);
        assert!(r
            .signal
            .iter()
            .zip(&x)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(r.noise_rms_m_s2, 0.0);
        assert!((r.signal_rms_m_s2 / var(&x).sqrt() - 1.0).abs() < 1e-12);
    }
    let d = Measurement::default();
    assert_eq!(d.channel, SensorAxis::X);
    assert!(d.transmission.is_empty() && d.noise.is_none() && d.sample_rate_hz.is_none());
    assert_eq!(
        (
            Mode::default().natural_hz,
            Mode::default().damping_ratio,
            Mode::default().gain
        ),
        (3000.0, 0.05, 1.0)
    );
    assert_eq!(Mains::default().frequency_hz, 50.0);
}

/// (f) RON: a full chain round-trips; a misspelt field is refused naming it; defaults fill in.
#[test]
fn ron_round_trip_and_unknown_fields() {
    let m = Measurement {
        channel: SensorAxis::Y,
        transmission: vec![
            Mode::default(),
            Mode {
                natural_hz: 7200.0,
                damping_ratio: 0.03,
                gain: 0.4,
            },
        ],
        interference: Interference {
            shaft_harmonics_m_s2: vec![0.1, 0.05],
            gear_mesh: Some(GearMesh {
                teeth: 23,
                amplitude_m_s2: 0.2,
                harmonics: 2,
            }),
            mains: Some(Mains {
                frequency_hz: 60.0,
                amplitudes_m_s2: vec![0.01],
            }),
        },
        noise: Some(Noise {
            snr_db: 12.5,
            seed: 99,
        }),
        sample_rate_hz: Some(48_000.0),
    };
    let text = ron::ser::to_string_pretty(&m, ron::ser::PrettyConfig::default()).unwrap();
    assert_eq!(Measurement::from_ron_str(&text).unwrap(), m);
    let short = Measurement::from_ron_str(
        "(transmission: [(natural_hz: 2500.0)], noise: Some((snr_db: 3.0)), \
         interference: (gear_mesh: Some((teeth: 10, amplitude_m_s2: 1.0))))",
    )
    .unwrap();
    assert_eq!(short.transmission[0].damping_ratio, 0.05);
    assert_eq!(short.noise.unwrap().seed, 0);
    assert_eq!(short.interference.gear_mesh.unwrap().harmonics, 3);
    for (text, bad) in [
        ("(transmision: [])", "transmision"),
        (
            "(transmission: [(natural_hz: 3e3, dampng_ratio: 0.1)])",
            "dampng_ratio",
        ),
        ("(noise: Some((snr: 3.0)))", "snr"),
    ] {
        let e = Measurement::from_ron_str(text).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(bad) && !msg.contains('\n'), "{msg}");
    }
}

/// Invalid values are refused naming the field's path or the argument.
#[test]
fn invalid_input_names_the_field() {
    let x = tone(1000, 1e5, 1000.0, 1.0);
    let case = |m: Measurement| invalid_field(measure(&x, 1e5, 0.0, &no_shaft, &m).unwrap_err());
    let mode = |natural_hz, damping_ratio| Measurement {
        transmission: vec![
            Mode::default(),
            Mode {
                natural_hz,
                damping_ratio,
                gain: 1.0,
            },
        ],
        ..Measurement::default()
    };
    assert_eq!(
        case(mode(3000.0, 1.5)),
        "measurement.transmission[1].damping_ratio"
    );
    assert_eq!(
        case(mode(3000.0, 0.0)),
        "measurement.transmission[1].damping_ratio"
    );
    assert_eq!(
        case(mode(-3.0, 0.1)),
        "measurement.transmission[1].natural_hz"
    );
    assert_eq!(
        case(mode(45_000.0, 0.1)),
        "measurement.transmission[1].natural_hz"
    );
    assert!(measure(&x, 1e5, 0.0, &no_shaft, &mode(44_999.0, 0.1)).is_ok());
    let noise = |snr_db| Measurement {
        noise: Some(Noise { snr_db, seed: 0 }),
        ..Measurement::default()
    };
    for snr in [f64::NAN, 121.0, -41.0] {
        assert_eq!(case(noise(snr)), "measurement.noise.snr_db");
    }
    // a silent record has no power to state an SNR against
    let e = measure(&[0.0; 100], 1e5, 0.0, &no_shaft, &noise(10.0)).unwrap_err();
    assert_eq!(invalid_field(e), "measurement.noise.snr_db");
    let shaft = Measurement {
        interference: Interference {
            shaft_harmonics_m_s2: vec![1.0, -0.1],
            ..Interference::default()
        },
        ..Measurement::default()
    };
    assert_eq!(
        case(shaft.clone()),
        "measurement.interference.shaft_harmonics_m_s2[1]"
    );
    let mut ok = shaft;
    ok.interference.shaft_harmonics_m_s2[1] = 0.1;
    let e = measure(&x, 1e5, 0.0, &|t| if t > 0.005 { f64::NAN } else { t }, &ok).unwrap_err();
    assert_eq!(invalid_field(e), "shaft_turns");
    let mut bad = x.clone();
    bad[3] = f64::INFINITY;
    let e = measure(&bad, 1e5, 0.0, &no_shaft, &Measurement::default()).unwrap_err();
    assert_eq!(invalid_field(e), "source[3]");
    let e = measure(&x, 0.0, 0.0, &no_shaft, &Measurement::default()).unwrap_err();
    assert_eq!(invalid_field(e), "source_rate_hz");
    let e = measure(&[], 1e5, 0.0, &no_shaft, &Measurement::default()).unwrap_err();
    assert_eq!(invalid_field(e), "source");
    let gear = Measurement {
        interference: Interference {
            gear_mesh: Some(GearMesh {
                teeth: 0,
                amplitude_m_s2: 1.0,
                harmonics: 3,
            }),
            ..Interference::default()
        },
        ..Measurement::default()
    };
    assert_eq!(case(gear), "measurement.interference.gear_mesh.teeth");
}
