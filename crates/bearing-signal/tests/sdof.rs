//! The structural-mode section `SosFilter::sdof_transmissibility` against the analytic
//! transmissibility of a base-excited SDOF resonator, `H(s) = (2ζω s + ω²)/(s² + 2ζω s + ω²)`
//! (Rao, "Mechanical Vibrations", base excitation), and the streaming runner `SosStream` against
//! `SosFilter::filter`.

use bearing_signal::{Complex64, SignalError, SosFilter};
use std::f64::consts::PI;

/// The bilinear map of a digital frequency to the analog one, `Ω(f) = 2 fs tan(π f/fs)`.
fn omega(f: f64, fs: f64) -> f64 {
    2.0 * fs * (PI * f / fs).tan()
}

/// Analytic `H(jΩ)` of the pre-warped prototype (resonance at `ω_a = Ω(f_n)`).
fn analytic(f: f64, fn_hz: f64, zeta: f64, fs: f64) -> Complex64 {
    let s = Complex64::new(0.0, omega(f, fs));
    let w = omega(fn_hz, fs);
    (2.0 * zeta * w * s + w * w) / (s * s + 2.0 * zeta * w * s + w * w)
}

const CASES: [(f64, f64, f64); 5] = [
    (3000.0, 0.05, 1e6),
    (3000.0, 0.05, 12_000.0),
    (2500.0, 0.02, 48_000.0),
    (4000.0, 0.3, 100_000.0),
    (21_000.0, 0.01, 51_200.0),
];

#[test]
fn the_peak_is_at_the_natural_frequency_with_the_analytic_height() {
    for (fn_hz, zeta, fs) in CASES {
        let h = SosFilter::sdof_transmissibility(fn_hz, zeta, fs).unwrap();
        assert_eq!(h.sections.len(), 1);
        let peak = (1.0 + 4.0 * zeta * zeta).sqrt() / (2.0 * zeta);
        let got = h.frequency_response(fn_hz).norm();
        assert!(
            (got / peak - 1.0).abs() < 1e-12,
            "f_n {fn_hz} ζ {zeta} fs {fs}: {got} vs {peak}"
        );
    }
}

#[test]
fn far_below_the_mode_the_transmissibility_is_one() {
    for (fn_hz, zeta, fs) in CASES {
        let h = SosFilter::sdof_transmissibility(fn_hz, zeta, fs).unwrap();
        assert!((h.frequency_response(0.0) - 1.0).norm() < 1e-12);
        // |H|² = (1 + 4ζ²r²)/((1 − r²)² + 4ζ²r²) with r = 1e-3: 1 + O(1e-6).
        let g = h.frequency_response(fn_hz * 1e-3).norm();
        assert!((g - 1.0).abs() < 2e-6, "{g}");
    }
}

#[test]
fn the_response_is_the_analytic_one_at_the_warped_frequency() {
    for (fn_hz, zeta, fs) in CASES {
        let h = SosFilter::sdof_transmissibility(fn_hz, zeta, fs).unwrap();
        for frac in [0.01, 0.2, 0.5, 0.9, 1.1, 2.0, 5.0] {
            let f = fn_hz * frac;
            if f >= 0.49 * fs {
                continue;
            }
            let want = analytic(f, fn_hz, zeta, fs);
            let got = h.frequency_response(f);
            assert!(
                (got - want).norm() < 1e-10 * want.norm(),
                "f {f}: {got} vs {want}"
            );
        }
    }
    // Far below Nyquist the warping is small: the continuous-time |H(j2πf)|² =
    // (1 + 4ζ²r²)/((1 − r²)² + 4ζ²r²), r = f/f_n, holds to (πf/fs)² (here 0.4 %).
    let h = SosFilter::sdof_transmissibility(1000.0, 0.05, 1e6).unwrap();
    for r in [0.5f64, 0.9, 1.05, 3.0, 20.0] {
        let g = h.frequency_response(1000.0 * r).norm();
        let q = 4.0 * 0.05 * 0.05 * r * r;
        let want = ((1.0 + q) / ((1.0 - r * r).powi(2) + q)).sqrt();
        assert!((g / want - 1.0).abs() < 5e-3, "r {r}: {g} vs {want}");
    }
}

/// The impulse response rings at the damped frequency with envelope `exp(−ζω_n t)`: the log of
/// successive positive peaks falls by ζω_n per second (fitted over 40 cycles, to 1 %).
#[test]
fn the_impulse_response_decays_at_zeta_omega_n() {
    let (fn_hz, zeta, fs) = (3000.0, 0.02, 1e6);
    let h = SosFilter::sdof_transmissibility(fn_hz, zeta, fs).unwrap();
    let mut x = vec![0.0; 20_000];
    x[0] = 1.0;
    let y = h.filter(&x).unwrap();
    let peaks: Vec<(f64, f64)> = (1..y.len() - 1)
        .filter(|&i| y[i] > 0.0 && y[i] > y[i - 1] && y[i] >= y[i + 1])
        .map(|i| (i as f64 / fs, y[i].ln()))
        .skip(1)
        .take(40)
        .collect();
    assert_eq!(peaks.len(), 40);
    let n = peaks.len() as f64;
    let (mt, ml) = peaks
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, l)| (a + t / n, b + l / n));
    let (sxy, sxx) = peaks.iter().fold((0.0, 0.0), |(a, b), &(t, l)| {
        (a + (t - mt) * (l - ml), b + (t - mt) * (t - mt))
    });
    let rate = -sxy / sxx;
    let want = zeta * 2.0 * PI * fn_hz;
    assert!((rate / want - 1.0).abs() < 0.01, "{rate} vs {want}");
    // and the ringing period is that of the damped frequency f_n √(1 − ζ²)
    let period = (peaks[39].0 - peaks[0].0) / 39.0;
    let fd = fn_hz * (1.0 - zeta * zeta).sqrt();
    assert!((period * fd - 1.0).abs() < 2e-3, "{}", 1.0 / period);
}

#[test]
fn invalid_modes_are_refused_naming_the_field() {
    let field = |r: Result<SosFilter, SignalError>| match r.unwrap_err() {
        SignalError::InvalidParameter { field, .. } | SignalError::NonFinite { field, .. } => field,
        e => panic!("{e}"),
    };
    let sdof = SosFilter::sdof_transmissibility;
    assert_eq!(field(sdof(5400.0, 0.05, 12_000.0)), "natural_hz");
    assert_eq!(field(sdof(0.0, 0.05, 12_000.0)), "natural_hz");
    assert_eq!(field(sdof(f64::NAN, 0.05, 12_000.0)), "natural_hz");
    assert_eq!(field(sdof(3000.0, 0.0, 12_000.0)), "damping_ratio");
    assert_eq!(field(sdof(3000.0, 1.0, 12_000.0)), "damping_ratio");
    assert_eq!(
        field(sdof(3000.0, f64::INFINITY, 12_000.0)),
        "damping_ratio"
    );
    assert_eq!(field(sdof(3000.0, 0.05, -1.0)), "sample_rate_hz");
    assert!(sdof(5399.0, 0.05, 12_000.0).is_ok());
    let msg = sdof(5400.0, 0.05, 12_000.0).unwrap_err().to_string();
    assert!(msg.contains("natural_hz") && !msg.contains('\n'), "{msg}");
}

#[test]
fn streaming_gives_the_bits_of_the_block_filter() {
    let lp = SosFilter::butterworth_lowpass(7, 1234.0, 10_000.0).unwrap();
    let mode = SosFilter::sdof_transmissibility(2000.0, 0.03, 10_000.0).unwrap();
    let x: Vec<f64> = (0..5000)
        .map(|i| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5)
        .collect();
    for f in [&lp, &mode] {
        let block = f.filter(&x).unwrap();
        let mut s = f.stream();
        let streamed: Vec<f64> = x.iter().map(|&v| s.push(v)).collect();
        assert!(block
            .iter()
            .zip(&streamed)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
