//! The window-weighted least-squares line fit (`Estimator::WeightedLeastSquares`): exact on
//! noise-free fitted lines, and not biased by a strong line outside the model, where the plain
//! fit is biased by the rectangular kernel `sin(π T Δf)/(π T Δf)`.

use bearing_signal::{
    estimate_lines, least_squares_lines, weighted_least_squares_lines, Estimator, SignalError,
    Window,
};
use std::f64::consts::PI;

use bearing_testkit::rel;

/// `c + Σ a cos(2π f t + φ)` sampled at `fs` for `n` samples.
fn lines_signal(n: usize, fs: f64, mean: f64, lines: &[(f64, f64, f64)]) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            mean + lines
                .iter()
                .map(|(f, a, p)| a * (2.0 * PI * f * t + p).cos())
                .sum::<f64>()
        })
        .collect()
}

const WEIGHTS: [Window; 2] = [Window::Hann, Window::BlackmanHarris];

#[test]
fn weighted_fit_is_exact_on_noise_free_lines() {
    // Pairs 1.73 Hz apart (model.md §7) in a 4 s record, a line near DC, a mean.
    let (fs, n) = (1000.0, 4000);
    let truth = [
        (3.1, 0.2, 0.3),
        (70.39, 1.0, -1.0),
        (72.12, 0.4, 2.0),
        (142.506, 0.05, 0.7),
        (144.236, 0.8, -2.9),
        (400.3, 0.01, 0.0),
    ];
    let x = lines_signal(n, fs, 0.7, &truth);
    let freqs: Vec<f64> = truth.iter().map(|l| l.0).collect();
    for window in WEIGHTS {
        let fit = weighted_least_squares_lines(&x, fs, &freqs[..2], &freqs[2..], window).unwrap();
        assert_eq!(fit.estimator, Estimator::WeightedLeastSquares { window });
        for (est, (f, a, p)) in fit.lines.iter().chain(&fit.context).zip(&truth) {
            assert!(
                rel(est.amplitude, *a) < 1e-9,
                "{window:?} {f}: {}",
                est.amplitude
            );
            let dp = (est.phase_rad.unwrap() - p + PI).rem_euclid(2.0 * PI) - PI;
            assert!(dp.abs() < 1e-8, "{window:?} {f}: phase off by {dp}");
            assert!(est.resolved, "{window:?} {f}");
        }
        assert!(rel(fit.mean.unwrap(), 0.7) < 1e-9);
        assert!(fit.residual_rms.unwrap() < 1e-9);
        // Resolution limit: the main-lobe half width (Hann 2, Blackman-Harris 4 bins of 0.25 Hz).
        let limit = window.main_lobe_half_width_bins() * fs / n as f64;
        assert_eq!(fit.lines[0].resolution_limit_hz, limit);
    }
    // The same through `estimate_lines`.
    let e = Estimator::WeightedLeastSquares {
        window: Window::BlackmanHarris,
    };
    let fit = estimate_lines(&x, fs, &[70.39], &freqs, &e).unwrap();
    assert!(rel(fit.lines[0].amplitude, 1.0) < 1e-9);
}

#[test]
fn rectangular_weights_give_the_plain_fit_bit_for_bit() {
    let (fs, n) = (500.0, 1999);
    let x: Vec<f64> = lines_signal(n, fs, 0.1, &[(37.0, 1.0, 0.2), (61.3, 0.3, 1.0)])
        .iter()
        .enumerate()
        .map(|(i, v)| v + 0.05 * ((i * 7919 % 1000) as f64 / 1000.0 - 0.5))
        .collect();
    let plain = least_squares_lines(&x, fs, &[37.0], &[61.3, 90.0]).unwrap();
    let rect =
        weighted_least_squares_lines(&x, fs, &[37.0], &[61.3, 90.0], Window::Rectangular).unwrap();
    for (a, b) in plain
        .lines
        .iter()
        .chain(&plain.context)
        .zip(rect.lines.iter().chain(&rect.context))
    {
        assert_eq!(a.amplitude, b.amplitude);
        assert_eq!(a.phase_rad, b.phase_rad);
    }
    assert_eq!(plain.mean, rect.mean);
    assert_eq!(plain.residual_rms, rect.residual_rms);
}

/// Amplitude read at 100 Hz by `estimator` fitting only that line, when a unit line 1.73 Hz away,
/// in phase with it at the centre of the record, is not in the model.
fn read_next_to_unmodelled(n: usize, fs: f64, estimator: &Estimator) -> f64 {
    let (f0, f1) = (100.0, 101.73);
    let tc = 0.5 * (n as f64 - 1.0) / fs;
    let x = lines_signal(
        n,
        fs,
        0.0,
        &[
            (f0, 1.0, -2.0 * PI * f0 * tc),
            (f1, 1.0, -2.0 * PI * f1 * tc),
        ],
    );
    estimate_lines(&x, fs, &[f0], &[], estimator).unwrap().lines[0].amplitude
}

#[test]
fn an_unmodelled_line_biases_the_plain_fit_but_not_the_weighted_one() {
    let fs = 1000.0;
    let bh = Estimator::WeightedLeastSquares {
        window: Window::BlackmanHarris,
    };
    let hann = Estimator::WeightedLeastSquares {
        window: Window::Hann,
    };
    // Worst case of the rectangular kernel: T·Δf = 6.5 (T = 3.757 s); the paper's 4 s record
    // (T·Δf = 6.92): Dirichlet kernel sin(π T Δf)/(N sin(π T Δf/N)).
    for (n, bound) in [(3757usize, 0.045), (4000, 0.011)] {
        let u = PI * 1.73 * n as f64 / fs;
        let dirichlet = u.sin() / (n as f64 * (u / n as f64).sin());
        let plain = read_next_to_unmodelled(n, fs, &Estimator::LeastSquares) - 1.0;
        assert!(plain.abs() > bound, "n = {n}: plain bias {plain}");
        assert!(
            (plain - dirichlet).abs() < 0.05 * dirichlet.abs(),
            "n = {n}: plain bias {plain} vs Dirichlet {dirichlet}"
        );
        let w = read_next_to_unmodelled(n, fs, &bh) - 1.0;
        assert!(w.abs() < 1e-4, "n = {n}: Blackman-Harris-weighted bias {w}");
        // Hann: side lobes 1/(π ν (ν² − 1)) ≈ 0.12 % at ν = 6.5 bins.
        let h = read_next_to_unmodelled(n, fs, &hann) - 1.0;
        assert!(h.abs() < 1.5e-3, "n = {n}: Hann-weighted bias {h}");
    }
}

#[test]
fn weights_must_be_non_negative() {
    let x = lines_signal(1000, 1000.0, 0.0, &[(50.0, 1.0, 0.0)]);
    let e = weighted_least_squares_lines(&x, 1000.0, &[50.0], &[], Window::FlatTop).unwrap_err();
    match e {
        SignalError::InvalidParameter { field, value, .. } => {
            assert_eq!(field, "estimator.window");
            assert!(value < 0.0);
        }
        other => panic!("{other:?}"),
    }
}

/// The line structure of the paper's 4 s envelope records (f_b = 142.506 Hz, f_c = 36.058 Hz;
/// amplitudes of f_b − 2f_c, f_b − f_c, f_b, f_b + f_c, f_b + 2f_c as read from the simulated
/// f_ce = 2 N and 100 N records), each family line with a cage harmonic k·f_c 1.73 Hz away
/// (2f_c, 3f_c, 4f_c, 5f_c, 6f_c, of the amplitude of the strongest family line) and a line at
/// 5 f_b, none of which the fit models: the weighted fit reads R_L and R_U within 0.5 %.
#[test]
fn weighted_fit_reads_the_paper_family_next_to_unmodelled_lines() {
    let (fb, fc) = (142.5062, 36.0580);
    let (fs, n) = (5000.0, 20_000);
    let cases = [
        ("2 N", [0.003376, 0.05015, 0.06401, 0.03089, 0.004688]),
        ("100 N", [0.2081, 0.07231, 1.440, 0.06565, 0.4317]),
    ];
    let family: Vec<f64> = (-2..=2).map(|k| fb + f64::from(k) * fc).collect();
    let bh = Estimator::WeightedLeastSquares {
        window: Window::BlackmanHarris,
    };
    for (name, amps) in cases {
        let strongest = amps.iter().copied().fold(0.0, f64::max);
        let mut lines: Vec<(f64, f64, f64)> = family
            .iter()
            .zip(amps)
            .enumerate()
            .map(|(i, (&f, a))| (f, a, 0.4 + 1.3 * i as f64))
            .collect();
        lines.extend((2..=6).map(|k| (k as f64 * fc, strongest, 0.9 * k as f64)));
        lines.push((5.0 * fb, 0.3 * strongest, 0.2));
        let x = lines_signal(n, fs, 0.0, &lines);
        let r_true = (amps[0] / amps[1], amps[4] / amps[3]);
        let ratios = |e: &Estimator| {
            let fit = estimate_lines(&x, fs, &family, &[], e).unwrap();
            let a: Vec<f64> = fit.lines.iter().map(|l| l.amplitude).collect();
            (a[0] / a[1], a[4] / a[3])
        };
        let w = ratios(&bh);
        assert!(
            rel(w.0, r_true.0) < 5e-3,
            "{name}: R_L {} vs {}",
            w.0,
            r_true.0
        );
        assert!(
            rel(w.1, r_true.1) < 5e-3,
            "{name}: R_U {} vs {}",
            w.1,
            r_true.1
        );
        // The plain fit of the same model is pulled by the neighbours.
        let p = ratios(&Estimator::LeastSquares);
        let worst_plain = rel(p.0, r_true.0).max(rel(p.1, r_true.1));
        assert!(
            worst_plain > 0.02,
            "{name}: plain fit only {worst_plain} off"
        );
    }
}
