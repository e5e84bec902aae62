//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use bearing_dynamics::Scenario;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

/// Path of a fixture scenario.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenarios"
    ))
    .join(name)
}

/// Loads a fixture and shortens it: transient, duration, output rate.
pub fn short(name: &str, transient_s: f64, duration_s: f64, rate_hz: f64) -> Scenario {
    let mut s = Scenario::from_ron_file(fixture(name)).expect("fixture loads");
    s.transient_s = transient_s;
    s.duration_s = duration_s;
    s.output_rate_hz = rate_hz;
    s
}

/// Single-sided amplitude spectrum of `x` (mean removed, Hann window, amplitude-corrected so a
/// sinusoid of amplitude A on a bin reads A). Returns (bin width Hz, amplitudes).
pub fn amplitude_spectrum(x: &[f64], fs: f64) -> (f64, Vec<f64>) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect();
    let wsum: f64 = w.iter().sum();
    let mut buf: Vec<f64> = x.iter().zip(&w).map(|(v, w)| (v - mean) * w).collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut out = fft.make_output_vec();
    fft.process(&mut buf, &mut out).expect("fft");
    let amp = out.iter().map(|c| 2.0 * c.norm() / wsum).collect();
    (fs / n as f64, amp)
}

/// Envelope |x + i H(x)| of the mean-removed signal, Hilbert transform by FFT (−i sgn(f)).
pub fn hilbert_envelope(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf.clone(), &mut spec).expect("fft");
    let last = spec.len() - 1;
    for (k, c) in spec.iter_mut().enumerate() {
        if k == 0 || (n.is_multiple_of(2) && k == last) {
            *c = Complex::new(0.0, 0.0);
        } else {
            *c = Complex::new(c.im, -c.re); // × (−i)
        }
    }
    let mut h = vec![0.0; n];
    inv.process(&mut spec, &mut h).expect("ifft");
    for (b, hv) in buf.iter_mut().zip(&h) {
        let hv = hv / n as f64;
        *b = (*b * *b + hv * hv).sqrt();
    }
    buf
}

/// Frequency of the strongest bin in [f_lo, f_hi].
pub fn strongest(df: f64, amp: &[f64], f_lo: f64, f_hi: f64) -> (f64, f64) {
    let lo = (f_lo / df).ceil() as usize;
    let hi = ((f_hi / df).floor() as usize).min(amp.len() - 1);
    let (k, a) = (lo..=hi)
        .map(|k| (k, amp[k]))
        .fold((lo, f64::MIN), |b, c| if c.1 > b.1 { c } else { b });
    (k as f64 * df, a)
}

/// Largest amplitude within ±`tol_hz` of `f`.
pub fn peak_near(df: f64, amp: &[f64], f: f64, tol_hz: f64) -> f64 {
    strongest(df, amp, f - tol_hz, f + tol_hz).1
}

/// Root mean square sqrt(mean(x²)) (mean not removed).
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}
