//! Analytic and reference tests of bearing-signal.

use bearing_signal::*;
use proptest::prelude::*;
use std::f64::consts::PI;

/// Deterministic Gaussian noise (splitmix64 + Box–Muller).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

fn am_signal(n: usize, fs: f64, fc: f64, depth: f64, fm: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (1.0 + depth * (2.0 * PI * fm * t).cos()) * (2.0 * PI * fc * t + 0.3).cos()
        })
        .collect()
}

use bearing_testkit::rel;

#[test]
fn am_envelope_spectrum_bin_centred_even_and_odd() {
    // 1 Hz bins: fs = n. Even and odd lengths.
    for &n in &[4000usize, 3999] {
        let fs = n as f64;
        let (fc, m, fm) = (1000.0, 0.4, 37.0);
        let x = am_signal(n, fs, fc, m, fm);
        let mut an = SpectrumAnalyzer::new();
        for window in [
            Window::Rectangular,
            Window::Hann,
            Window::FlatTop,
            Window::BlackmanHarris,
        ] {
            let opts = EnvelopeOptions {
                window,
                ..Default::default()
            };
            let es = an.envelope_spectrum(&x, fs, &opts).unwrap();
            let a = &es.spectrum.amplitude;
            assert!(rel(a[37], m) < 1e-9, "{window:?} n={n}: {}", a[37]);
            // Envelope mean 1 removed; nothing at 2 fm.
            assert!(
                a[74] < 1e-9 && a[0] < 1e-9,
                "{window:?}: {} {}",
                a[74],
                a[0]
            );
            // Squared envelope: 2m at fm, m²/2 at 2fm.
            let sq = an
                .envelope_spectrum(
                    &x,
                    fs,
                    &EnvelopeOptions {
                        squared: true,
                        window,
                        ..Default::default()
                    },
                )
                .unwrap();
            let s = &sq.spectrum.amplitude;
            assert!(rel(s[37], 2.0 * m) < 1e-9, "{}", s[37]);
            assert!(rel(s[74], m * m / 2.0) < 1e-9, "{}", s[74]);
            assert!(rel(sq.envelope_mean, 1.0 + m * m / 2.0) < 1e-12);
        }
        // With a demodulation band around the carrier the result is the same.
        let band = Band::new(900.0, 1100.0).unwrap();
        let es = an
            .envelope_spectrum(
                &x,
                fs,
                &EnvelopeOptions {
                    band: Some(band),
                    ..Default::default()
                },
            )
            .unwrap();
        assert!(rel(es.spectrum.amplitude[37], m) < 1e-9);
    }
}

#[test]
fn am_envelope_spectrum_off_bin_within_scalloping_bound() {
    let n = 20_000;
    let fs = 10_000.0; // 0.5 Hz bins
    let (fc, m, fm) = (2000.37, 0.3, 50.13); // fm is 0.26 bins off a bin
    let x = am_signal(n, fs, fc, m, fm);
    for window in [
        Window::Rectangular,
        Window::Hann,
        Window::FlatTop,
        Window::BlackmanHarris,
    ] {
        let es = envelope_spectrum(
            &x,
            fs,
            &EnvelopeOptions {
                window,
                ..Default::default()
            },
        )
        .unwrap();
        let (_, a) = es.spectrum.peak_in(45.0, 55.0).unwrap();
        let lo = m * (1.0 - window.worst_case_scalloping());
        // 1e-3 allowance for the Hilbert edge effect of a non-periodic record and leakage.
        assert!(
            a <= m * (1.0 + 1e-3) && a >= lo * (1.0 - 1e-3),
            "{window:?}: {a} not in [{lo}, {m}]"
        );
        // The interpolated reading removes the scalloping (not for the rectangular window,
        // whose leakage from the record edges is large).
        if window != Window::Rectangular {
            let (f, a) = interpolated_peak(&es.spectrum, fm, 2.0);
            assert!(rel(a, m) < 2e-3, "{window:?}: interpolated {a}");
            assert!((f - fm).abs() < 2e-3, "{window:?}: {f}");
        }
    }
    // Theory check of the bound itself: Hann 1.42 dB, FlatTop < 0.02 dB.
    assert!((Window::Hann.worst_case_scalloping() - 0.1512).abs() < 2e-3);
    assert!(Window::FlatTop.worst_case_scalloping() < 3e-3);
}

#[test]
fn hilbert_of_cos_is_sin_any_length() {
    for &n in &[64usize, 63, 1000, 1001, 17] {
        let k = 5.0;
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * k * i as f64 / n as f64).cos())
            .collect();
        let z = analytic_signal(&x).unwrap();
        for (i, zi) in z.iter().enumerate() {
            let s = (2.0 * PI * k * i as f64 / n as f64).sin();
            assert!((zi.im - s).abs() < 1e-12, "n={n} i={i}");
            assert!((zi.re - x[i]).abs() < 1e-12);
        }
        let e = hilbert_envelope(&x).unwrap();
        assert!(e.iter().all(|v| (v - 1.0).abs() < 1e-12));
    }
}

#[test]
fn parseval_fft_and_welch() {
    let mut rng = Rng(7);
    let x: Vec<f64> = (0..4097).map(|_| rng.gauss()).collect();
    let mut an = SpectrumAnalyzer::new();
    let n = x.len();
    let spec = an.fft(&x).unwrap();
    let energy: f64 = x.iter().map(|v| v * v).sum();
    let mut e2 = spec[0].norm_sqr();
    for c in &spec[1..] {
        e2 += 2.0 * c.norm_sqr(); // n odd: no Nyquist bin
    }
    assert!(rel(e2 / n as f64, energy) < 1e-12);
    // Welch, one rectangular segment, no detrend: Σ P Δf = mean square exactly.
    let even = &x[..4096];
    let p = an
        .welch_psd(
            even,
            1234.0,
            &WelchOptions {
                segment_len: 4096,
                overlap: 0,
                window: Window::Rectangular,
                detrend_mean: false,
            },
        )
        .unwrap();
    let ms = even.iter().map(|v| v * v).sum::<f64>() / 4096.0;
    assert!(rel(p.total_power(), ms) < 1e-12);
    // Hann, 50 % overlap: one-sided density of unit white noise = 2/fs, power = 1 (statistically).
    let mut rng = Rng(11);
    let w: Vec<f64> = (0..200_000).map(|_| rng.gauss()).collect();
    let fs = 1000.0;
    let p = welch_psd(&w, fs, &WelchOptions::hann(1024)).unwrap();
    assert!((p.total_power() - 1.0).abs() < 0.02, "{}", p.total_power());
    let mid: f64 = p.psd[50..450].iter().sum::<f64>() / 400.0;
    assert!(rel(mid, 2.0 / fs) < 0.02, "{mid}");
    // A sine of amplitude A: the PSD integrates to A²/2 around its line.
    let a = 3.0;
    let s: Vec<f64> = (0..65_536)
        .map(|i| a * (2.0 * PI * 123.4 * i as f64 / fs).sin())
        .collect();
    let p = welch_psd(&s, fs, &WelchOptions::hann(4096)).unwrap();
    let df = p.axis.bin_width_hz();
    let k0 = p.axis.nearest_bin(123.4);
    let pw: f64 = p.psd[k0 - 10..=k0 + 10].iter().sum::<f64>() * df;
    assert!(rel(pw, a * a / 2.0) < 1e-3, "{pw}");
}

#[test]
fn amplitude_spectrum_scaling_and_zero_padding() {
    let n = 1000;
    let fs = 1000.0;
    let x: Vec<f64> = (0..n)
        .map(|i| 0.5 + 2.5 * (2.0 * PI * 100.0 * i as f64 / fs + 1.0).cos())
        .collect();
    let mut an = SpectrumAnalyzer::new();
    for window in [
        Window::Rectangular,
        Window::Hann,
        Window::FlatTop,
        Window::BlackmanHarris,
    ] {
        for pad in [None, Some(2000), Some(4000)] {
            let s = an
                .amplitude_spectrum(
                    &x,
                    fs,
                    &SpectrumOptions {
                        window,
                        n_fft: pad,
                        remove_mean: false,
                    },
                )
                .unwrap();
            let k = s.axis.nearest_bin(100.0);
            assert!(rel(s.amplitude[k], 2.5) < 1e-9, "{window:?} {pad:?}");
            assert!(rel(s.amplitude[0], 0.5) < 1e-9);
            assert_eq!(s.resolution_hz(), window.enbw_bins() * fs / n as f64);
        }
    }
    // Plans and buffers are reused: identical input → bit-identical output.
    let o = SpectrumOptions::default();
    let a = an.amplitude_spectrum(&x, fs, &o).unwrap();
    let _ = an.amplitude_spectrum(&x[..999], fs, &o).unwrap();
    let b = an.amplitude_spectrum(&x, fs, &o).unwrap();
    assert_eq!(a, b);
    // Frequency axis helpers.
    let ax = FrequencyAxis {
        sample_rate_hz: 48_000.0,
        n_fft: 4800,
    };
    assert_eq!(ax.bin_width_hz(), 10.0);
    assert_eq!(ax.nearest_bin(104.9), 10);
    assert_eq!(ax.frequency_hz(10), 100.0);
    assert_eq!(ax.n_bins(), 2401);
}

#[test]
fn window_figures_match_numeric_definitions() {
    for w in [
        Window::Rectangular,
        Window::Hann,
        Window::FlatTop,
        Window::BlackmanHarris,
    ] {
        let n = 1024;
        let c = w.coefficients(n);
        let s1: f64 = c.iter().sum();
        let s2: f64 = c.iter().map(|v| v * v).sum();
        assert!(
            rel(n as f64 * s2 / (s1 * s1), w.enbw_bins()) < 1e-12,
            "{w:?}"
        );
        assert!(rel(s1 / n as f64, w.coherent_gain()) < 1e-12);
        // Exact kernel vs brute-force DTFT.
        for nu in [0.0, 0.3, 0.5, 1.0, 1.7, 4.2] {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in c.iter().enumerate() {
                let ph = -2.0 * PI * nu * i as f64 / n as f64;
                re += v * ph.cos();
                im += v * ph.sin();
            }
            let brute = re.hypot(im) / s1;
            assert!((w.kernel_exact(nu, n) - brute).abs() < 1e-12, "{w:?} {nu}");
            assert!((w.kernel(nu) - brute).abs() < 1e-4, "{w:?} {nu}");
        }
    }
    assert!((Window::Hann.enbw_bins() - 1.5).abs() < 1e-15);
    assert!((Window::FlatTop.enbw_bins() - 3.77).abs() < 0.01);
    // Harris (1978), Table I, minimum 4-term Blackman-Harris: ENBW 2.00 bins, scalloping 0.83 dB,
    // highest side lobe -92 dB (searched beyond the 4-bin main lobe).
    let bh = Window::BlackmanHarris;
    assert!((bh.enbw_bins() - 2.0).abs() < 0.01, "{}", bh.enbw_bins());
    assert!((-20.0 * (1.0 - bh.worst_case_scalloping()).log10() - 0.83).abs() < 0.01);
    let side = (400..4000)
        .map(|k| bh.kernel(k as f64 * 0.01))
        .fold(0.0, f64::max);
    assert!(
        (20.0 * side.log10() + 92.0).abs() < 0.5,
        "{}",
        20.0 * side.log10()
    );
}

fn naive_analytic(x: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len();
    let nf = n as f64;
    let mut xr = vec![(0.0, 0.0); n];
    for (k, xk) in xr.iter_mut().enumerate() {
        for (i, v) in x.iter().enumerate() {
            let ph = -2.0 * PI * (k * i) as f64 / nf;
            xk.0 += v * ph.cos();
            xk.1 += v * ph.sin();
        }
    }
    let h = |k: usize| -> f64 {
        if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
            1.0
        } else if k < n.div_ceil(2) {
            2.0
        } else {
            0.0
        }
    };
    (0..n)
        .map(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, xk) in xr.iter().enumerate() {
                let ph = 2.0 * PI * (k * i) as f64 / nf;
                let (c, s) = (ph.cos(), ph.sin());
                re += h(k) * (xk.0 * c - xk.1 * s);
                im += h(k) * (xk.0 * s + xk.1 * c);
            }
            (re / nf, im / nf)
        })
        .collect()
}

/// Naive envelope spectrum: DFT (O(n²)) of x − mean, ideal band mask on bins lo..=hi, analytic
/// signal, |z|, mean removed, Hann window, DFT, amplitude scaling 2|X|/Σw (1× at DC, Nyquist).
fn naive_envelope_spectrum(x: &[f64], lo: usize, hi: usize) -> Vec<f64> {
    let n = x.len();
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let dft = |v: &[f64], k: usize| -> (f64, f64) {
        v.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, vi)| {
            let ph = -2.0 * PI * (k * i) as f64 / nf;
            (re + vi * ph.cos(), im + vi * ph.sin())
        })
    };
    let xc: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let spec: Vec<(f64, f64)> = (0..n).map(|k| dft(&xc, k)).collect();
    let weight = |k: usize| -> f64 {
        let kk = k.min(n - k); // frequency index of bin k
        let positive = k <= n / 2;
        if kk < lo || kk > hi {
            return if positive && k == 0 && lo == 0 {
                1.0
            } else {
                0.0
            };
        }
        if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
            1.0
        } else if positive {
            2.0
        } else {
            0.0
        }
    };
    let env: Vec<f64> = (0..n)
        .map(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, xk) in spec.iter().enumerate() {
                let w = weight(k);
                if w == 0.0 {
                    continue;
                }
                let ph = 2.0 * PI * (k * i) as f64 / nf;
                re += w * (xk.0 * ph.cos() - xk.1 * ph.sin());
                im += w * (xk.0 * ph.sin() + xk.1 * ph.cos());
            }
            (re / nf).hypot(im / nf)
        })
        .collect();
    let em = env.iter().sum::<f64>() / nf;
    let w = Window::Hann.coefficients(n);
    let ws: f64 = w.iter().sum();
    let ew: Vec<f64> = env.iter().zip(&w).map(|(e, wi)| (e - em) * wi).collect();
    (0..=n / 2)
        .map(|k| {
            let (re, im) = dft(&ew, k);
            let edge = k == 0 || (n.is_multiple_of(2) && k == n / 2);
            re.hypot(im) / ws * if edge { 1.0 } else { 2.0 }
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn envelope_spectrum_matches_naive_reference(
        x in proptest::collection::vec(-5.0f64..5.0, 4..40),
        lo_frac in 0.0f64..0.5,
        width_frac in 0.05f64..0.5,
        banded in proptest::bool::ANY,
    ) {
        let n = x.len();
        let fs = n as f64; // 1 Hz bins
        let (band, lo, hi) = if banded {
            let lo = (lo_frac * fs * 0.5).ceil();
            let hi = (lo + (width_frac * fs * 0.5).max(1.0)).min(fs / 2.0).floor();
            prop_assume!(hi > lo);
            (Some(Band::new(lo, hi).unwrap()), lo as usize, hi as usize)
        } else {
            (None, 0, n / 2)
        };
        let got = envelope_spectrum(&x, fs, &EnvelopeOptions { band, ..Default::default() }).unwrap();
        let want = naive_envelope_spectrum(&x, lo, hi);
        prop_assert_eq!(got.spectrum.amplitude.len(), want.len());
        for (g, w) in got.spectrum.amplitude.iter().zip(&want) {
            prop_assert!((g - w).abs() < 1e-9, "{} vs {}", g, w);
        }
    }

    #[test]
    fn analytic_signal_matches_naive_dft(x in proptest::collection::vec(-10.0f64..10.0, 1..48)) {
        let z = analytic_signal(&x).unwrap();
        let r = naive_analytic(&x);
        let e = hilbert_envelope(&x).unwrap();
        for i in 0..x.len() {
            prop_assert!((z[i].re - r[i].0).abs() < 1e-9);
            prop_assert!((z[i].im - r[i].1).abs() < 1e-9);
            prop_assert!((e[i] - r[i].0.hypot(r[i].1)).abs() < 1e-9);
        }
    }

    #[test]
    fn least_squares_recovers_random_line_sets(
        amps in proptest::collection::vec(0.1f64..2.0, 3),
        phases in proptest::collection::vec(-3.0f64..3.0, 3),
        f0 in 20.0f64..200.0,
        gap in 1.2f64..5.0,
    ) {
        // Three lines gap Hz apart in a 1 s record at 1 kHz: T·Δf ≥ 1.2.
        let fs = 1000.0;
        let freqs = [f0, f0 + gap, f0 + 2.0 * gap];
        let x: Vec<f64> = (0..1000).map(|i| {
            let t = i as f64 / fs;
            0.7 + (0..3).map(|l| amps[l] * (2.0 * PI * freqs[l] * t + phases[l]).cos()).sum::<f64>()
        }).collect();
        let fit = least_squares_lines(&x, fs, &freqs, &[]).unwrap();
        for l in 0..3 {
            prop_assert!((fit.lines[l].amplitude - amps[l]).abs() < 1e-7);
            let dphi = (fit.lines[l].phase_rad.unwrap() - phases[l] + PI).rem_euclid(2.0 * PI) - PI;
            prop_assert!(dphi.abs() < 1e-6);
        }
        prop_assert!((fit.mean.unwrap() - 0.7).abs() < 1e-7);
        prop_assert!(fit.residual_rms.unwrap() < 1e-6);
        prop_assert!(fit.all_resolved);
    }
}

fn two_lines(duration_s: f64, fs: f64) -> Vec<f64> {
    let n = (duration_s * fs).round() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * 70.39 * t + 0.4).cos() + 0.6 * (2.0 * PI * 72.12 * t - 1.1).cos()
        })
        .collect()
}

#[test]
fn resolution_trap_two_lines_1p73_hz_apart() {
    let fs = 1000.0;
    let lines = [70.39, 72.12];
    let truth = [1.0, 0.6];
    let ps = Estimator::hann_peak_search(0.6);
    // 1 s record: Hann limit 3 × 1.5 × 1 Hz = 4.5 Hz > 1.73 Hz → both flagged.
    let short = two_lines(1.0, fs);
    let fit = estimate_lines(&short, fs, &lines, &[], &ps).unwrap();
    assert!(!fit.all_resolved);
    for (l, other) in fit.lines.iter().zip([72.12, 70.39]) {
        assert!(!l.resolved);
        assert_eq!(l.nearest_neighbour_hz, Some(other));
        assert!((l.resolution_limit_hz - 4.5).abs() < 1e-12);
        assert!(matches!(l.estimator, Estimator::PeakSearch { .. }));
    }
    // 4 s Hann record: limit 1.125 Hz → resolved, amplitudes within 1 %.
    let long = two_lines(4.0, fs);
    let fit = estimate_lines(&long, fs, &lines, &[], &ps).unwrap();
    assert!(fit.all_resolved);
    for (l, a) in fit.lines.iter().zip(truth) {
        assert!(rel(l.amplitude, a) < 0.01, "{} vs {a}", l.amplitude);
        eprintln!(
            "peak search 4 s: {} Hz → {:.5} (true {a})",
            l.nominal_hz, l.amplitude
        );
    }
    // Least squares from the 1 s record: within 1e-6, resolved (T Δf = 1.73 > 1).
    let fit = estimate_lines(&short, fs, &lines, &[], &Estimator::LeastSquares).unwrap();
    assert!(fit.all_resolved);
    for (l, a) in fit.lines.iter().zip(truth) {
        assert!((l.amplitude - a).abs() < 1e-6, "{}", l.amplitude);
        assert_eq!(l.estimator, Estimator::LeastSquares);
    }
    // Least squares flags a 0.5 s record (T Δf = 0.87 < 1) but still solves it without noise.
    let half = two_lines(0.5, fs);
    let fit = least_squares_lines(&half, fs, &lines, &[]).unwrap();
    assert!(!fit.all_resolved);
    assert!((fit.lines[0].amplitude - 1.0).abs() < 1e-6);
}

#[test]
fn hann_resolution_factor_is_honest() {
    // At separations just beyond the guard (k = 3 → 4.5 bins), the interpolated peak search must be
    // within 1 % for amplitude ratios 1 : 0.6, over sub-bin offsets of the pair.
    let fs = 1000.0;
    let n = 2000; // 0.5 Hz bins
    let limit = Estimator::hann_peak_search(1.0).resolution_limit_hz(n, fs);
    assert!((limit - 2.25).abs() < 1e-12);
    let mut worst: f64 = 0.0;
    for step in 0..10 {
        let f1 = 100.0 + 0.05 * step as f64;
        let f2 = f1 + limit * 1.01;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                (2.0 * PI * f1 * t).cos() + 0.6 * (2.0 * PI * f2 * t + 0.7).cos()
            })
            .collect();
        let fit =
            estimate_lines(&x, fs, &[f1, f2], &[], &Estimator::hann_peak_search(0.5)).unwrap();
        assert!(fit.all_resolved);
        worst = worst
            .max(rel(fit.lines[0].amplitude, 1.0))
            .max(rel(fit.lines[1].amplitude, 0.6));
    }
    eprintln!("worst peak-search error just beyond the Hann guard: {worst:.4}");
    assert!(worst < 0.01, "{worst}");
    // The same for the flat-top window (k = 2 → 7.54 bins).
    let ft = Estimator::PeakSearch {
        window: Window::FlatTop,
        search_half_width_hz: 0.5,
        resolution_factor: Window::FlatTop.default_resolution_factor(),
    };
    let limit = ft.resolution_limit_hz(n, fs);
    let mut worst: f64 = 0.0;
    for step in 0..10 {
        let f1 = 100.0 + 0.05 * step as f64;
        let f2 = f1 + limit * 1.01;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                (2.0 * PI * f1 * t).cos() + 0.6 * (2.0 * PI * f2 * t + 0.7).cos()
            })
            .collect();
        let fit = estimate_lines(&x, fs, &[f1, f2], &[], &ft).unwrap();
        assert!(fit.all_resolved);
        worst = worst
            .max(rel(fit.lines[0].amplitude, 1.0))
            .max(rel(fit.lines[1].amplitude, 0.6));
    }
    eprintln!("worst flat-top peak-search error just beyond its guard: {worst:.4}");
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn kurtogram_and_line_fit_serialise() {
    let fs = 8000.0;
    let x: Vec<f64> = (0..8192)
        .map(|i| (0.37 * i as f64).sin() + if i % 500 == 0 { 5.0 } else { 0.0 })
        .collect();
    let kg = fast_kurtogram(&x, fs, &KurtogramOptions::new(4)).unwrap();
    let back: Kurtogram = ron::from_str(&ron::to_string(&kg).unwrap()).unwrap();
    assert_eq!(back, kg);
    let fit = estimate_lines(&x, fs, &[470.0], &[], &Estimator::LeastSquares).unwrap();
    let back: LineFit = ron::from_str(&ron::to_string(&fit).unwrap()).unwrap();
    assert_eq!(back, fit);
}

#[test]
fn sideband_family_and_ratio() {
    // Paper-like lines at 3600 rpm: f_b = 142.506, f_c = 36.058; cage harmonics as context.
    let (fb, fc) = (142.506, 36.058);
    let fs = 2000.0;
    let amps = [1.0, 0.30, 0.45, 0.25, 0.35]; // f_b, f_b−f_c, f_b−2f_c, f_b+f_c, f_b+2f_c
    let freqs = [fb, fb - fc, fb - 2.0 * fc, fb + fc, fb + 2.0 * fc];
    let cage: Vec<f64> = (1..=6).map(|k| k as f64 * fc).collect();
    let make = |dur: f64| -> Vec<f64> {
        let n = (dur * fs) as usize;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let mut v: f64 = freqs
                    .iter()
                    .zip(amps)
                    .map(|(f, a)| a * (2.0 * PI * f * t).cos())
                    .sum();
                v += cage
                    .iter()
                    .map(|f| 0.8 * (2.0 * PI * f * t + 0.5).cos())
                    .sum::<f64>();
                v
            })
            .collect()
    };
    let x1 = make(1.0);
    let r = sideband_ratio(&x1, fs, fb, fc, &cage, &Estimator::LeastSquares).unwrap();
    assert!(r.resolved, "{r:?}");
    assert!((r.lower.unwrap() - 0.45 / 0.30).abs() < 1e-6);
    assert!((r.upper.unwrap() - 0.35 / 0.25).abs() < 1e-6);
    // Peak search on the 1 s record flags the lines next to the cage harmonics.
    let r = sideband_ratio(&x1, fs, fb, fc, &cage, &Estimator::hann_peak_search(1.0)).unwrap();
    assert!(!r.resolved);
    assert!(r
        .unresolved
        .iter()
        .any(|u| (u.line_hz - (fb - 2.0 * fc)).abs() < 1e-9
            && (u.neighbour_hz - 2.0 * fc).abs() < 1e-9));
    // 8 s: resolved (limit 0.56 Hz < 1.73 Hz) and within 1 %.
    let x8 = make(8.0);
    let fam =
        sideband_family(&x8, fs, fb, fc, 2, &cage, &Estimator::hann_peak_search(0.5)).unwrap();
    assert!(fam.all_resolved);
    let r = fam.ratio().unwrap();
    assert!(
        rel(r.lower.unwrap(), 1.5) < 0.01 && rel(r.upper.unwrap(), 1.4) < 0.01,
        "{r:?}"
    );
    assert!(rel(fam.carrier.amplitude, 1.0) < 0.01);
    // Serialisable.
    let s = ron::to_string(&r).unwrap();
    let back: SidebandRatio = ron::from_str(&s).unwrap();
    assert_eq!(back, r);
}

#[test]
fn statistics_of_sine_and_noise() {
    let n = 10_000;
    let x: Vec<f64> = (0..n)
        .map(|i| 2.0 * (2.0 * PI * 7.0 * i as f64 / n as f64).sin())
        .collect();
    let s = statistics(&x).unwrap();
    assert!(rel(s.rms, 2.0 / 2f64.sqrt()) < 1e-12);
    assert!(rel(s.crest_factor.unwrap(), 2f64.sqrt()) < 1e-6);
    assert!(rel(s.kurtosis.unwrap(), 1.5) < 1e-12);
    assert!(s.skewness.unwrap().abs() < 1e-12);
    let mut rng = Rng(3);
    let g: Vec<f64> = (0..200_000).map(|_| rng.gauss()).collect();
    // Std. error of kurtosis √(24/n) ≈ 0.011.
    assert!((kurtosis(&g).unwrap() - 3.0).abs() < 0.05);
    assert!(skewness(&g).unwrap().abs() < 0.02);
    // Exponential samples: skewness 2, kurtosis 9.
    let e: Vec<f64> = (0..400_000).map(|_| -rng.uniform().ln()).collect();
    assert!((skewness(&e).unwrap() - 2.0).abs() < 0.1);
    assert!((kurtosis(&e).unwrap() - 9.0).abs() < 1.0);
    assert!(matches!(
        kurtosis(&[1.0, 1.0]),
        Err(SignalError::ZeroVariance { .. })
    ));
}

#[test]
fn butterworth_responses_match_analytic_formulas() {
    let fs = 20_000.0;
    let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
    let band = Band::new(2000.0, 4000.0).unwrap();
    for order in [1usize, 2, 3, 4, 5] {
        let bp = SosFilter::butterworth_bandpass(order, &band, fs).unwrap();
        assert_eq!(bp.sections.len(), order);
        let (w1, w2) = (warp(2000.0), warp(4000.0));
        let (w0, b) = ((w1 * w2).sqrt(), w2 - w1);
        for f in [
            100.0, 1000.0, 2000.0, 2828.0, 3000.0, 4000.0, 6000.0, 9000.0,
        ] {
            let w = warp(f);
            let q = (w * w - w0 * w0) / (b * w);
            let expect = 1.0 / (1.0 + q.powi(2 * order as i32));
            let got = bp.frequency_response(f).norm_sqr();
            assert!(
                (got - expect).abs() < 1e-9,
                "order {order} f {f}: {got} vs {expect}"
            );
        }
        let lp = SosFilter::butterworth_lowpass(order, 1500.0, fs).unwrap();
        let wc = warp(1500.0);
        for f in [0.0, 500.0, 1500.0, 3000.0, 9000.0] {
            let expect = 1.0 / (1.0 + (warp(f) / wc).powi(2 * order as i32));
            let got = lp.frequency_response(f).norm_sqr();
            assert!((got - expect).abs() < 1e-9, "lp order {order} f {f}");
        }
    }
    // Zero-phase filtering: a sine comes out with gain |H|² and no phase shift (away from the edges).
    let bp = SosFilter::butterworth_bandpass(3, &band, fs).unwrap();
    for f in [1500.0, 2500.0, 4500.0] {
        let x: Vec<f64> = (0..20_000)
            .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
            .collect();
        let y = bp.filtfilt(&x).unwrap();
        let g = bp.frequency_response(f).norm_sqr();
        for i in 5000..15_000 {
            assert!(
                (y[i] - g * x[i]).abs() < 1e-6,
                "f {f} i {i}: {} vs {}",
                y[i],
                g * x[i]
            );
        }
    }
}

#[test]
fn decimation_keeps_the_band_and_rejects_aliases() {
    let fs = 48_000.0;
    let q = 4; // new fs 12 kHz, Nyquist 6 kHz
    let n = 48_000;
    let low: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * 1000.0 * i as f64 / fs).cos())
        .collect();
    let d = decimate(&low, fs, q).unwrap();
    assert_eq!(d.sample_rate_hz, 12_000.0);
    assert_eq!(d.signal.len(), n / q);
    for (j, v) in d.signal.iter().enumerate().skip(100).take(11_000) {
        let t = j as f64 / d.sample_rate_hz;
        assert!((v - (2.0 * PI * 1000.0 * t).cos()).abs() < 1e-4);
    }
    // 9 kHz would alias to 3 kHz: attenuated by > 60 dB (1.5 f_N').
    let high: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * 9000.0 * i as f64 / fs).cos())
        .collect();
    let d = decimate(&high, fs, q).unwrap();
    let r = rms(&d.signal[200..11_800]).unwrap();
    assert!(r < 1e-3 / 2f64.sqrt(), "{r}");
}

#[test]
fn kurtogram_finds_the_band_of_an_impulse_train_in_noise() {
    let fs = 20_000.0;
    let n = 1 << 16;
    let f_res = 3000.0;
    let period_s = 1.0 / 87.0;
    let mut rng = Rng(42);
    let mut x: Vec<f64> = (0..n).map(|_| 0.5 * rng.gauss()).collect();
    // Impulses ringing at 3 kHz, decay 1.5 ms, at a jittered 87 Hz rate.
    let mut t0 = 0.003;
    while t0 < n as f64 / fs {
        let i0 = (t0 * fs).ceil() as usize;
        for (i, v) in x.iter_mut().enumerate().skip(i0).take(400) {
            let t = i as f64 / fs - t0;
            *v += 1.0 * (-t / 1.5e-3).exp() * (2.0 * PI * f_res * t).sin();
        }
        t0 += period_s * (1.0 + 0.01 * (rng.uniform() - 0.5));
    }
    // The impulses are buried: overall kurtosis only modestly above 3.
    let k_all = kurtosis(&x).unwrap();
    let kg = fast_kurtogram(&x, fs, &KurtogramOptions::new(6)).unwrap();
    let b = kg.best;
    eprintln!(
        "kurtosis {k_all:.2}; best level {} centre {} Hz bw {} Hz K {:.2}",
        b.level, b.centre_hz, b.bandwidth_hz, b.kurtosis
    );
    assert!(b.band().low_hz < f_res && f_res < b.band().high_hz, "{b:?}");
    assert!(b.bandwidth_hz <= 2500.0);
    // Far from the resonance (bands entirely outside 1.5–4.5 kHz) the noise scores much lower.
    let mut far_max = f64::NEG_INFINITY;
    for (r, row) in kg.kurtosis.iter().enumerate() {
        for bi in 0..row.len() {
            let c = kg.cell(r, bi).unwrap();
            if c.band().high_hz < 1500.0 || c.band().low_hz > 4500.0 {
                far_max = far_max.max(c.kurtosis);
            }
        }
    }
    eprintln!("largest kurtosis of bands away from the resonance: {far_max:.3}");
    assert!(
        b.kurtosis > 5.0 * far_max.max(0.0) && b.kurtosis > 0.5,
        "{far_max}"
    );
    assert_eq!(kg.levels.len(), 12);
    assert_eq!(kg.matrix().len(), 12);
    assert!(kg.matrix().iter().all(|r| r.len() == 3 * 64));
    // Demodulating in that band shows the 87 Hz repetition rate.
    let es = envelope_spectrum(
        &x,
        fs,
        &EnvelopeOptions {
            band: Some(b.band()),
            ..Default::default()
        },
    )
    .unwrap();
    let (f, a) = es.spectrum.peak_in(60.0, 120.0).unwrap();
    let med = es.spectrum.median_in(60.0, 120.0).unwrap();
    assert!((f - 87.0).abs() < 1.0 && a > 10.0 * med, "{f} {a} {med}");
    // STFT spectral kurtosis peaks near the resonance too (segments of 3.2 ms, shorter than the
    // 11.5 ms impulse spacing, so that the energy of a bin fluctuates from segment to segment).
    let sk = SpectrumAnalyzer::new()
        .spectral_kurtosis(&x, fs, 64)
        .unwrap();
    let kmax = (0..sk.sk.len())
        .max_by(|&i, &j| sk.sk[i].total_cmp(&sk.sk[j]))
        .unwrap();
    assert!(
        (sk.axis.frequency_hz(kmax) - f_res).abs() < 1000.0,
        "{}",
        sk.axis.frequency_hz(kmax)
    );
}

#[test]
fn bad_input_gives_typed_errors_naming_the_field() {
    let opts = EnvelopeOptions::default();
    assert!(matches!(
        envelope_spectrum(&[], 1000.0, &opts),
        Err(SignalError::TooShort {
            field: "signal",
            len: 0,
            ..
        })
    ));
    let mut x = vec![1.0; 100];
    x[17] = f64::NAN;
    assert!(matches!(
        envelope_spectrum(&x, 1000.0, &opts),
        Err(SignalError::NonFinite {
            field: "signal",
            index: 17,
            ..
        })
    ));
    let ok = vec![1.0; 100];
    for fs in [0.0, -1.0] {
        assert!(matches!(
            amplitude_spectrum(&ok, fs, &SpectrumOptions::default()),
            Err(SignalError::InvalidParameter {
                field: "sample_rate_hz",
                ..
            })
        ));
    }
    assert!(matches!(
        amplitude_spectrum(&ok, f64::NAN, &SpectrumOptions::default()),
        Err(SignalError::NonFinite {
            field: "sample_rate_hz",
            ..
        })
    ));
    let above = EnvelopeOptions {
        band: Some(Band::new(100.0, 600.0).unwrap()),
        ..Default::default()
    };
    assert!(matches!(
        envelope_spectrum(&ok, 1000.0, &above),
        Err(SignalError::AboveNyquist {
            field: "band.high_hz",
            ..
        })
    ));
    assert!(matches!(
        Band::new(300.0, 200.0),
        Err(SignalError::InvalidParameter {
            field: "band.high_hz",
            ..
        })
    ));
    assert!(matches!(
        least_squares_lines(&ok, 1000.0, &[700.0], &[]),
        Err(SignalError::AboveNyquist {
            field: "lines_hz",
            ..
        })
    ));
    assert!(matches!(
        least_squares_lines(&ok, 1000.0, &[100.0, 100.0 + 1e-12], &[]).map(|f| f.lines.len()),
        Ok(2)
    ));
    let xs: Vec<f64> = (0..100).map(|i| (i as f64).sin()).collect();
    assert!(matches!(
        least_squares_lines(&xs, 1000.0, &[100.0], &[100.0 + 5e-7]),
        Err(SignalError::SingularFit {
            field: "lines_hz",
            ..
        })
    ));
    assert!(matches!(
        fast_kurtogram(&ok, 1000.0, &KurtogramOptions::new(3)),
        Err(SignalError::TooShort {
            field: "signal",
            ..
        })
    ));
    let long = vec![0.5; 4096];
    assert!(matches!(
        fast_kurtogram(&long, 1000.0, &KurtogramOptions::new(6)),
        Err(SignalError::InvalidParameter {
            field: "max_level",
            ..
        })
    ));
    assert!(matches!(
        SosFilter::butterworth_bandpass(4, &Band::new(100.0, 500.0).unwrap(), 1000.0),
        Err(SignalError::AboveNyquist {
            field: "band.high_hz",
            ..
        })
    ));
    assert!(matches!(
        decimate(&ok, 1000.0, 0),
        Err(SignalError::InvalidParameter {
            field: "factor",
            ..
        })
    ));
    assert!(matches!(
        sideband_family(&ok, 1000.0, 50.0, 30.0, 2, &[], &Estimator::LeastSquares),
        Err(SignalError::InvalidParameter {
            field: "carrier_hz",
            ..
        })
    ));
    assert!(matches!(
        estimate_lines(
            &ok,
            1000.0,
            &[f64::INFINITY],
            &[],
            &Estimator::hann_peak_search(1.0)
        ),
        Err(SignalError::NonFinite {
            field: "lines_hz",
            ..
        })
    ));
    // Display names the field.
    let e = envelope_spectrum(&x, 1000.0, &opts).unwrap_err();
    assert!(e.to_string().contains("signal"));
}

#[test]
fn decimation_by_large_factors_from_1_mhz() {
    // The validation pipeline decimates 1 MHz records by 20 and more: the pass band must stay
    // exact to 1e-4 and the filter stable at low normalised cutoffs.
    let fs = 1.0e6;
    let n = 400_000;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * 142.5 * t).cos() + 0.5 * (2.0 * PI * 150_000.0 * t).sin()
        })
        .collect();
    for q in [20usize, 100, 500] {
        let d = decimate(&x, fs, q).unwrap();
        let m = d.signal.len();
        let mut worst: f64 = 0.0;
        for (j, v) in d.signal.iter().enumerate().skip(m / 10).take(8 * m / 10) {
            let t = (j * q) as f64 / fs;
            worst = worst.max((v - (2.0 * PI * 142.5 * t).cos()).abs());
        }
        assert!(worst < 1e-4, "factor {q}: {worst}");
    }
}

#[test]
fn memory_lean_forms_give_the_same_bits_as_the_caching_forms() {
    // envelope_and_spectrum_of / envelope_spectrum_of / amplitude_spectrum_of take the signal's
    // buffer and free their FFT plans; the caching forms of the same quantities (their original
    // implementation) are the reference, bit for bit. Even and odd lengths; a band away from DC
    // and one holding DC (where the envelope and the envelope spectrum differ).
    let fs = 10_000.0;
    let mut rng = Rng(11);
    for n in [4096usize, 3001] {
        let x: Vec<f64> = am_signal(n, fs, 2000.0, 0.5, 37.0)
            .iter()
            .map(|v| v + 0.1 * rng.gauss() + 0.25)
            .collect();
        let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
        for band in [
            Band::new(1500.0, 2500.0).unwrap(),
            Band::new(0.0, 2500.0).unwrap(),
        ] {
            for squared in [false, true] {
                let opts = EnvelopeOptions {
                    band: Some(band),
                    squared,
                    ..EnvelopeOptions::default()
                };
                let mut reference = SpectrumAnalyzer::new();
                let env = reference.envelope(&x, fs, Some(&band)).unwrap();
                let es = reference.envelope_spectrum(&x, fs, &opts).unwrap();
                let (env2, es2) = SpectrumAnalyzer::without_plan_cache()
                    .envelope_and_spectrum_of(x.clone(), fs, &band, &opts)
                    .unwrap();
                assert_eq!(bits(&env), bits(&env2), "n {n} band {band:?}");
                assert_eq!(es, es2, "n {n} band {band:?} squared {squared}");
                assert_eq!(bits(&es.spectrum.amplitude), bits(&es2.spectrum.amplitude));
                let es3 = SpectrumAnalyzer::without_plan_cache()
                    .envelope_spectrum_of(x.clone(), fs, &opts)
                    .unwrap();
                assert_eq!(bits(&es.spectrum.amplitude), bits(&es3.spectrum.amplitude));
                assert_eq!(es.envelope_mean.to_bits(), es3.envelope_mean.to_bits());
            }
        }
        let so = SpectrumOptions {
            remove_mean: true,
            ..SpectrumOptions::default()
        };
        let a = SpectrumAnalyzer::new()
            .amplitude_spectrum(&x, fs, &so)
            .unwrap();
        let b = SpectrumAnalyzer::without_plan_cache()
            .amplitude_spectrum_of(x.clone(), fs, &so)
            .unwrap();
        assert_eq!(bits(&a.amplitude), bits(&b.amplitude));
        // The in-place pre-whitening is the pre-whitening.
        let w = cepstrum_prewhiten(&x).unwrap();
        let mut v = x.clone();
        SpectrumAnalyzer::without_plan_cache()
            .cepstrum_prewhiten_in_place(&mut v)
            .unwrap();
        assert_eq!(bits(&w), bits(&v));
    }
}

/// The kurtosis of one band's complex envelope and its null spread: over 400 records of
/// Gaussian noise, white and coloured by a resonance (whose correlated samples the spread must
/// account for), the z-scores have mean 0 and standard deviation 1 within their sampling
/// error; a tone in noise scores about −1 and a train of short bursts far above 0.
#[test]
fn band_kurtosis_is_calibrated_on_noise_and_tells_tones_from_impulses() {
    let fs = 12_000.0;
    let n = 12_000;
    let band = Band {
        low_hz: 2000.0,
        high_hz: 4000.0,
    };
    let mut a = SpectrumAnalyzer::new();
    let mut rng = Rng(7);
    for resonance in [false, true] {
        let zs: Vec<f64> = (0..400)
            .map(|_| {
                let mut x: Vec<f64> = (0..n).map(|_| rng.gauss()).collect();
                if resonance {
                    // A two-pole resonance at 3 kHz, ~100 Hz wide: strongly coloured band.
                    let (r, w) = (0.975f64, 2.0 * PI * 3000.0 / fs);
                    let (mut y1, mut y2) = (0.0, 0.0);
                    for v in x.iter_mut() {
                        let y = *v + 2.0 * r * w.cos() * y1 - r * r * y2;
                        (y2, y1) = (y1, y);
                        *v = y;
                    }
                }
                let s = a.record_spectrum(&x, fs).unwrap();
                a.band_kurtosis(&s, &band).unwrap().z_score()
            })
            .collect();
        let mean = zs.iter().sum::<f64>() / zs.len() as f64;
        let sd = (zs.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / zs.len() as f64).sqrt();
        eprintln!("resonance {resonance}: z mean {mean:.3}, sd {sd:.3}");
        // Standard error of the mean 0.05, of the sd about 0.035.
        assert!(mean.abs() < 0.2, "{mean}");
        assert!((0.8..1.2).contains(&sd), "{sd}");
    }
    let tone: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * 3000.0 * i as f64 / fs).sin() + 0.1 * rng.gauss())
        .collect();
    let s = a.record_spectrum(&tone, fs).unwrap();
    let k = a.band_kurtosis(&s, &band).unwrap();
    // (A line spectrum widens the Gaussian spread, so the z-score is only negative.)
    assert!(k.kurtosis < -0.9 && k.z_score() < 0.0, "{k:?}");
    // Bursts of 1 ms every 10 ms: duty 0.1, kurtosis about 1/duty − 2 for unit bursts.
    let bursts: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let on = (t % 0.01) < 0.001;
            f64::from(u8::from(on)) * (2.0 * PI * 3000.0 * t).sin() + 0.1 * rng.gauss()
        })
        .collect();
    let s = a.record_spectrum(&bursts, fs).unwrap();
    let k = a.band_kurtosis(&s, &band).unwrap();
    assert!(k.kurtosis > 4.0 && k.z_score() > 10.0, "{k:?}");
}
