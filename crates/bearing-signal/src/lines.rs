//! Amplitudes of spectral lines at known frequencies, by two estimators, with a resolution guard.
//!
//! * [`Estimator::PeakSearch`]: windowed amplitude spectrum (no zero padding, mean removed), the
//!   largest bin within ±`search_half_width_hz` of the nominal frequency, then the offset δ of the
//!   tone from that bin is solved from the ratio of the larger neighbour bin to the peak bin,
//!   `|W(1−δ)|/|W(δ)| = A_{k±1}/A_k`, with the window's exact finite-N kernel
//!   ([`Window::kernel_exact`]), and the amplitude is corrected for scalloping,
//!   `A = A_k / |W(δ)|`. Exact for an isolated noise-free tone (Rectangular: Jain et al. 1979;
//!   Hann: Grandke 1983, IEEE Trans. Instrum. Meas. 32(2), here generalised to any cosine window
//!   by bisection), apart from the leakage of the negative-frequency image.
//!
//!   **Resolution criterion**: a line is *resolved* when its nearest other known line (among the
//!   requested and the context lines) is more than `k · ENBW · fs / n` away, with `k` the
//!   estimator's `resolution_factor` (default [`Window::default_resolution_factor`]: Hann k = 3,
//!   i.e. 4.5 bins; see there for the reasoning). Example (model.md §7): 70.39 Hz and 72.12 Hz,
//!   1.73 Hz apart: with Hann, a 1 s record has a limit of 4.5 Hz (flagged), a 4 s record 1.125 Hz
//!   (resolved).
//!
//! * [`Estimator::LeastSquares`]: fits `x(t) ≈ c + Σ_l [a_l cos(2πf_l t') + b_l sin(2πf_l t')]`
//!   for all requested and context lines jointly, t' measured from the centre of the record. With
//!   centred time the normal equations split exactly into a cosine block (L+1 unknowns, with the
//!   mean) and a sine block (L unknowns) whose entries are closed-form Dirichlet sums
//!   `Σ_i cos(θ m_i) = sin(Nθ/2)/sin(θ/2)`, m_i = i − (N−1)/2; each block is solved by Cholesky.
//!   Only the right-hand sides `Σ x_i cos/sin(θ_l m_i)` touch the data (O(N·L), no FFT). The fit
//!   is exact for a noise-free signal made of the fitted lines whatever their spacing, but its
//!   conditioning degrades as (T Δf)^{-2} once the record T is shorter than 1/Δf. **Resolution
//!   criterion**: resolved when the neighbour is more than `LEAST_SQUARES_MIN_CYCLES / T`
//!   (= 1/T) away.
//!
//! * [`Estimator::WeightedLeastSquares`]: the same joint model, fitted by minimising
//!   `Σ_i w_i (x_i − model_i)²` with the weights of a cosine-sum window centred on the record,
//!   `w_i = Σ_r a_r cos(2π r m_i / N)` (the window's coefficients a_r, [`Window::cosine_coefficients`];
//!   the periodic window sampled half a sample off, so that it is exactly symmetric about the centre).
//!   The plain fit weights every sample alike, so a line that is *not* in the model leaks into a
//!   fitted line 𝛥f away through the rectangular kernel, `|sin(π T Δf)/(π T Δf)|` of itself (a line
//!   1.73 Hz away in a 4 s record: up to 1/(π·4·1.73) ≈ 4.6 %); the weights replace that kernel by
//!   the window's, whose side lobes fall as Δf⁻³ for Hann (≤ 0.1 % at 1.73 Hz in 4 s) and stay
//!   below −90 dB for the flat top. Symmetric weights keep the cosine and sine blocks decoupled,
//!   and their entries stay closed-form: `Σ_i w_i cos(θ m_i) = a_0 D(θ) + Σ_{r≥1} (a_r/2)
//!   [D(θ + 2πr/N) + D(θ − 2πr/N)]` with D the Dirichlet sum above (Harris 1978 for the kernel
//!   of a cosine-sum window). The fit is exact on noise-free fitted lines like the plain one.
//!   **Resolution criterion**: two fitted lines are correlated in the weighted fit by the
//!   window's kernel, which first vanishes at its main-lobe half width (Hann 2 bins, as the
//!   rectangular kernel at 1 bin for the plain fit): resolved when the neighbour is more than
//!   `main-lobe half width · fs / N` away. The residual reported is the weighted RMS
//!   `√(Σ w r² / Σ w)`.

use crate::error::{check_sample_rate, check_signal, Result, SignalError, MAX_SAMPLE_RATE_HZ};
use crate::spectrum::{AmplitudeSpectrum, SpectrumAnalyzer, SpectrumOptions};
use crate::window::Window;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The least-squares estimator counts two lines as resolved when they are more than
/// `LEAST_SQUARES_MIN_CYCLES / T` apart (T the record duration).
pub const LEAST_SQUARES_MIN_CYCLES: f64 = 1.0;

/// How line amplitudes are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Estimator {
    /// Interpolated peak search in a windowed amplitude spectrum (see the module docs).
    PeakSearch {
        /// Window of the spectrum.
        window: Window,
        /// Search the largest bin within ± this many Hz of the nominal frequency.
        search_half_width_hz: f64,
        /// Resolution factor k: resolved when the neighbour is > k·ENBW·fs/n away.
        resolution_factor: f64,
    },
    /// Joint least-squares fit of all known lines (cos + sin per line, plus mean).
    LeastSquares,
    /// The same joint fit, weighted by a window centred on the record, so that lines outside the
    /// model do not leak in through rectangular side lobes (see the module docs).
    WeightedLeastSquares {
        /// The window whose coefficients weight the samples (Hann is the usual choice).
        window: Window,
    },
}

impl Estimator {
    /// Peak search with a Hann window, the given half-width and the default k = 3.
    pub fn hann_peak_search(search_half_width_hz: f64) -> Self {
        Estimator::PeakSearch {
            window: Window::Hann,
            search_half_width_hz,
            resolution_factor: Window::Hann.default_resolution_factor(),
        }
    }

    /// The separation (Hz) below which two lines count as unresolved for a record of `n_samples`
    /// samples at `sample_rate_hz`.
    pub fn resolution_limit_hz(&self, n_samples: usize, sample_rate_hz: f64) -> f64 {
        let n = n_samples.max(1) as f64;
        match self {
            Estimator::PeakSearch {
                window,
                resolution_factor,
                ..
            } => resolution_factor * window.enbw_bins() * sample_rate_hz / n,
            Estimator::LeastSquares => LEAST_SQUARES_MIN_CYCLES * sample_rate_hz / n,
            Estimator::WeightedLeastSquares { window } => {
                window.main_lobe_half_width_bins() * sample_rate_hz / n
            }
        }
    }

    /// Checks the estimator's parameters, naming the field: peak search needs a finite
    /// `search_half_width_hz` in [0, [`MAX_SAMPLE_RATE_HZ`]/2] (no record has a wider spectrum;
    /// −2 gave NaN for every line, 10³⁰⁰ a "peak" anywhere in the spectrum) and a finite
    /// `resolution_factor` in (0, [`MAX_RESOLUTION_FACTOR`]] (0 would call lines 1 bin apart
    /// resolved); the weighted fit a window with non-negative weights. Every estimating function
    /// calls it; call it where an estimator is read from a file to refuse it there.
    ///
    /// # Errors
    /// [`SignalError::InvalidParameter`] naming `estimator.FIELD`.
    pub fn validate(&self) -> Result<()> {
        if let Estimator::WeightedLeastSquares { window } = self {
            let w_min = min_weight(*window);
            if w_min < -1e-12 {
                return Err(SignalError::InvalidParameter {
                    field: "estimator.window",
                    value: w_min,
                    reason:
                        "least-squares weights must be non-negative (the value is the window's \
                             smallest weight): use Hann or Rectangular",
                });
            }
        }
        if let Estimator::PeakSearch {
            search_half_width_hz,
            resolution_factor,
            ..
        } = self
        {
            let hw = *search_half_width_hz;
            if !(hw.is_finite() && (0.0..=0.5 * MAX_SAMPLE_RATE_HZ).contains(&hw)) {
                return Err(SignalError::InvalidParameter {
                    field: "estimator.search_half_width_hz",
                    value: hw,
                    reason: "must be finite, >= 0 and at most 5e11 Hz (half the largest sample \
                             rate)",
                });
            }
            let k = *resolution_factor;
            if !(k.is_finite() && k > 0.0 && k <= MAX_RESOLUTION_FACTOR) {
                return Err(SignalError::InvalidParameter {
                    field: "estimator.resolution_factor",
                    value: k,
                    reason: "must be finite, > 0 and at most 1000 (a multiple of the window's \
                             equivalent noise bandwidth; 3 is usual)",
                });
            }
        }
        Ok(())
    }
}

/// Largest [`Estimator::PeakSearch`] resolution factor k accepted: k counts equivalent noise
/// bandwidths (3 is usual); beyond 1000 every neighbour within a thousand resolution cells would
/// count as unresolved, which no record can use.
pub const MAX_RESOLUTION_FACTOR: f64 = 1000.0;

/// The estimate of one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineEstimate {
    /// The known (nominal) frequency, Hz.
    pub nominal_hz: f64,
    /// Peak search: interpolated frequency of the peak found; least squares: the nominal frequency.
    pub measured_hz: f64,
    /// Amplitude (peak, units of the signal).
    pub amplitude: f64,
    /// Least squares (plain or weighted): phase φ at t = 0 of `A cos(2π f t + φ)`, radians; peak
    /// search: `None`.
    pub phase_rad: Option<f64>,
    /// Whether the nearest other known line lies beyond the resolution limit.
    pub resolved: bool,
    /// The nearest other known line, Hz (`None` if there is none).
    pub nearest_neighbour_hz: Option<f64>,
    /// The resolution limit that was applied, Hz.
    pub resolution_limit_hz: f64,
    /// The estimator that produced this number.
    pub estimator: Estimator,
}

/// Line estimates of one record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// The requested lines, in the order requested.
    pub lines: Vec<LineEstimate>,
    /// The context lines (used by the guard, and fitted by least squares), in the order given.
    pub context: Vec<LineEstimate>,
    /// The estimator used.
    pub estimator: Estimator,
    /// Whether every requested line is resolved.
    pub all_resolved: bool,
    /// Least squares: the fitted mean; peak search: `None`.
    pub mean: Option<f64>,
    /// Least squares: RMS of the residual (weighted RMS for the weighted fit); peak search: `None`.
    pub residual_rms: Option<f64>,
    /// Record length, samples.
    pub n_samples: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl LineFit {
    /// The fit of the requested and the context lines (`(lines_hz, context_hz)`), each line
    /// estimated by `est`; no mean nor residual (the least-squares fits set theirs).
    fn of(
        (lines_hz, context_hz): (&[f64], &[f64]),
        est: impl Fn(f64) -> LineEstimate,
        estimator: Estimator,
        n_samples: usize,
        sample_rate_hz: f64,
    ) -> Self {
        let lines: Vec<LineEstimate> = lines_hz.iter().map(|&f| est(f)).collect();
        LineFit {
            all_resolved: lines.iter().all(|l| l.resolved),
            lines,
            context: context_hz.iter().map(|&f| est(f)).collect(),
            estimator,
            mean: None,
            residual_rms: None,
            n_samples,
            sample_rate_hz,
        }
    }

    /// Record duration `n / fs`, s.
    pub fn record_duration_s(&self) -> f64 {
        self.n_samples as f64 / self.sample_rate_hz
    }
}

fn check_lines(
    field: &'static str,
    lines: &[f64],
    sample_rate_hz: f64,
    strict: bool,
) -> Result<()> {
    let nyq = 0.5 * sample_rate_hz;
    for (index, &f) in lines.iter().enumerate() {
        if !f.is_finite() {
            return Err(SignalError::NonFinite {
                field,
                index,
                value: f,
            });
        }
        if f < 0.0 || (strict && f == 0.0) {
            return Err(SignalError::InvalidParameter {
                field,
                value: f,
                reason: if strict {
                    "line frequencies must be > 0 Hz (the mean is fitted separately)"
                } else {
                    "line frequencies must be >= 0 Hz"
                },
            });
        }
        if f > nyq || (strict && f == nyq) {
            return Err(SignalError::AboveNyquist {
                field,
                value_hz: f,
                nyquist_hz: nyq,
            });
        }
    }
    Ok(())
}

/// Whether two frequencies are the same line (equal within 1e-9 relative, 1e-9 Hz absolute
/// below 1 Hz): the one test of "same line" of the workspace (e.g. FVC = BPFO with the outer race
/// fixed).
pub fn same_line(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Nearest other distinct frequency of `all` to `f`.
fn nearest_other(f: f64, all: &[f64]) -> Option<f64> {
    all.iter()
        .copied()
        .filter(|&g| !same_line(f, g))
        .min_by(|a, b| (a - f).abs().total_cmp(&(b - f).abs()))
}

/// Distinct frequencies of `lines ∪ context`, in first-seen order.
fn distinct(lines: &[f64], context: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &f in lines.iter().chain(context) {
        if !out.iter().any(|&g| same_line(f, g)) {
            out.push(f);
        }
    }
    out
}

fn guard(f: f64, all: &[f64], limit: f64) -> (bool, Option<f64>) {
    let nb = nearest_other(f, all);
    let resolved = nb.is_none_or(|g| (g - f).abs() > limit);
    (resolved, nb)
}

/// Solves `|W(1−δ)|/|W(δ)| = ratio` for δ ∈ [0, 0.5] by bisection.
fn solve_offset(window: Window, n: usize, ratio: f64) -> f64 {
    let r = |d: f64| window.kernel_exact(1.0 - d, n) / window.kernel_exact(d, n).max(1e-300);
    let f0 = r(0.0) - ratio;
    if f0 >= 0.0 {
        return 0.0;
    }
    if ratio >= 1.0 {
        return 0.5;
    }
    // r rises monotonically from r(0) to r(0.5) = 1 (a symmetric kernel): the root of
    // r(d) − ratio in [0, 0.5] by the Illinois variant of false position (Dowell & Jarratt,
    // BIT 11 (1971) 168–174), superlinear, bracketing. It needs about 8 evaluations where a
    // bisection to the same precision took 60, each two exact kernels with several sines.
    let (mut lo, mut f_lo, mut hi, mut f_hi) = (0.0, f0, 0.5, r(0.5) - ratio);
    let mut best = if -f_lo < f_hi {
        (-f_lo, lo)
    } else {
        (f_hi, hi)
    };
    let mut side = 0i8;
    for _ in 0..100 {
        if hi - lo <= 4.0 * f64::EPSILON * hi || f_hi <= f_lo {
            break;
        }
        let mut mid = hi - f_hi * (hi - lo) / (f_hi - f_lo);
        if !(mid > lo && mid < hi) {
            mid = 0.5 * (lo + hi);
        }
        let f = r(mid) - ratio;
        if f.abs() < best.0 {
            best = (f.abs(), mid);
        }
        if f == 0.0 {
            break;
        }
        if f < 0.0 {
            (lo, f_lo) = (mid, f);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (hi, f_hi) = (mid, f);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    best.1
}

/// Interpolated peak reading of `spectrum` near `f_hz` (see the module docs):
/// returns `(measured_hz, amplitude)`.
pub fn interpolated_peak(
    spectrum: &AmplitudeSpectrum,
    f_hz: f64,
    search_half_width_hz: f64,
) -> (f64, f64) {
    let a = &spectrum.amplitude;
    let nb = a.len();
    let axis = spectrum.axis;
    let mut r = spectrum.bin_range(f_hz - search_half_width_hz, f_hz + search_half_width_hz);
    if r.is_empty() {
        let k = axis.nearest_bin(f_hz);
        r = k..k + 1;
    }
    let k0 = r
        .clone()
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))
        .unwrap_or(axis.nearest_bin(f_hz));
    let a0 = a[k0];
    if a0 <= 0.0 {
        return (axis.frequency_hz(k0), 0.0);
    }
    let ap = if k0 + 1 < nb { a[k0 + 1] } else { 0.0 };
    let am = if k0 > 0 { a[k0 - 1] } else { 0.0 };
    // Interpolation is only valid on the unpadded grid of the record.
    let n = spectrum.n_signal;
    if axis.n_fft != n {
        return (axis.frequency_hz(k0), a0);
    }
    let w = spectrum.window;
    let delta = if ap >= am {
        solve_offset(w, n, ap / a0)
    } else {
        -solve_offset(w, n, am / a0)
    };
    let gain = w.kernel_exact(delta, n);
    ((k0 as f64 + delta) * axis.bin_width_hz(), a0 / gain)
}

/// Peak-search estimates of `lines_hz` in a precomputed spectrum (no zero padding for the
/// interpolation to apply). `context_hz` only enters the resolution guard.
pub fn peak_search_lines(
    spectrum: &AmplitudeSpectrum,
    lines_hz: &[f64],
    context_hz: &[f64],
    search_half_width_hz: f64,
    resolution_factor: f64,
) -> Result<LineFit> {
    let fs = spectrum.axis.sample_rate_hz;
    check_lines("lines_hz", lines_hz, fs, false)?;
    check_lines("context_hz", context_hz, fs, false)?;
    let estimator = Estimator::PeakSearch {
        window: spectrum.window,
        search_half_width_hz,
        resolution_factor,
    };
    estimator.validate()?;
    let limit = estimator.resolution_limit_hz(spectrum.n_signal, fs);
    let all = distinct(lines_hz, context_hz);
    let est = |f: f64| {
        let (measured_hz, amplitude) = interpolated_peak(spectrum, f, search_half_width_hz);
        let (resolved, nb) = guard(f, &all, limit);
        LineEstimate {
            nominal_hz: f,
            measured_hz,
            amplitude,
            phase_rad: None,
            resolved,
            nearest_neighbour_hz: nb,
            resolution_limit_hz: limit,
            estimator,
        }
    };
    Ok(LineFit::of(
        (lines_hz, context_hz),
        est,
        estimator,
        spectrum.n_signal,
        fs,
    ))
}

/// `Σ_{i<N} cos(θ (i − (N−1)/2)) = sin(Nθ/2)/sin(θ/2)`.
fn dirichlet_sum(theta: f64, n: usize) -> f64 {
    let nf = n as f64;
    let k = (theta / (2.0 * PI)).round();
    let eps = theta - 2.0 * PI * k;
    let sign = if ((k as i64) * (n as i64 - 1)).rem_euclid(2) == 0 {
        1.0
    } else {
        -1.0
    };
    if eps.abs() < 1e-300 {
        return sign * nf;
    }
    sign * (0.5 * nf * eps).sin() / (0.5 * eps).sin()
}

/// In-place Cholesky solve of the dense SPD system `g x = r` (g row-major, size m).
fn cholesky_solve(g: &mut [f64], r: &mut [f64], m: usize) -> std::result::Result<(), String> {
    for j in 0..m {
        let diag0 = g[j * m + j];
        let mut d = diag0;
        for k in 0..j {
            d -= g[j * m + k] * g[j * m + k];
        }
        if d.is_nan() || d <= 1e-13 * diag0.abs().max(f64::MIN_POSITIVE) {
            return Err(format!(
                "normal matrix not positive definite at unknown {j} (pivot {d:.3e} of {diag0:.3e}): \
                 duplicate lines or lines closer than the record can separate"
            ));
        }
        let l = d.sqrt();
        g[j * m + j] = l;
        for i in j + 1..m {
            let mut s = g[i * m + j];
            for k in 0..j {
                s -= g[i * m + k] * g[j * m + k];
            }
            g[i * m + j] = s / l;
        }
    }
    for i in 0..m {
        let mut s = r[i];
        for k in 0..i {
            s -= g[i * m + k] * r[k];
        }
        r[i] = s / g[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = r[i];
        for k in i + 1..m {
            s -= g[k * m + i] * r[k];
        }
        r[i] = s / g[i * m + i];
    }
    Ok(())
}

/// Correlations `Σ x_i cos(θ m_i)`, `Σ x_i sin(θ m_i)` with m_i = i − (N−1)/2, by a rotating
/// phasor re-synchronised every 1024 samples.
fn correlate(x: &[f64], theta: f64) -> (f64, f64) {
    const BLOCK: usize = 1024;
    let n = x.len();
    let c_off = 0.5 * (n as f64 - 1.0);
    let (sd, cd) = theta.sin_cos();
    let (mut sc, mut ss) = (0.0, 0.0);
    for (b, chunk) in x.chunks(BLOCK).enumerate() {
        let m0 = (b * BLOCK) as f64 - c_off;
        let (mut s, mut c) = (theta * m0).sin_cos();
        let (mut bc, mut bs) = (0.0, 0.0);
        for &v in chunk {
            bc += v * c;
            bs += v * s;
            let c2 = c * cd - s * sd;
            s = s * cd + c * sd;
            c = c2;
        }
        sc += bc;
        ss += bs;
    }
    (sc, ss)
}

/// Joint least-squares fit of `lines_hz ∪ context_hz` (see the module docs).
pub fn least_squares_lines(
    x: &[f64],
    sample_rate_hz: f64,
    lines_hz: &[f64],
    context_hz: &[f64],
) -> Result<LineFit> {
    fit_lines(x, sample_rate_hz, lines_hz, context_hz, None)
}

/// Joint least-squares fit of `lines_hz ∪ context_hz` weighted by `window` centred on the record
/// (see the module docs): lines outside the model leak in only through the window's side lobes.
/// `window` must have non-negative weights (Rectangular, Hann); Rectangular gives the plain fit's
/// numbers.
pub fn weighted_least_squares_lines(
    x: &[f64],
    sample_rate_hz: f64,
    lines_hz: &[f64],
    context_hz: &[f64],
    window: Window,
) -> Result<LineFit> {
    Estimator::WeightedLeastSquares { window }.validate()?;
    fit_lines(x, sample_rate_hz, lines_hz, context_hz, Some(window))
}

/// Smallest value of the cosine sum `Σ_r a_r cos(r φ)` over φ (grid of 4096 points).
fn min_weight(window: Window) -> f64 {
    let a = window.cosine_coefficients();
    (0..=4096)
        .map(|k| {
            let phi = PI * k as f64 / 4096.0;
            a.iter()
                .enumerate()
                .map(|(r, ar)| ar * (r as f64 * phi).cos())
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

/// `Σ_i w_i cos(θ m_i)` for the centred weights of `window` (`None`: all ones, the Dirichlet sum).
fn weighted_sum(theta: f64, n: usize, window: Option<Window>) -> f64 {
    let Some(w) = window else {
        return dirichlet_sum(theta, n);
    };
    let step = 2.0 * PI / n as f64;
    let mut s = 0.0;
    for (r, a) in w.cosine_coefficients().iter().enumerate() {
        if r == 0 {
            s += a * dirichlet_sum(theta, n);
        } else {
            let d = r as f64 * step;
            s += 0.5 * a * (dirichlet_sum(theta + d, n) + dirichlet_sum(theta - d, n));
        }
    }
    s
}

/// The centred weights `w_i = Σ_r a_r cos(2π r m_i / N)` of `window`.
fn centred_weights(window: Window, n: usize) -> Vec<f64> {
    let c_off = 0.5 * (n as f64 - 1.0);
    let a = window.cosine_coefficients();
    (0..n)
        .map(|i| {
            let phi = 2.0 * PI * (i as f64 - c_off) / n as f64;
            a.iter()
                .enumerate()
                .map(|(r, ar)| ar * (r as f64 * phi).cos())
                .sum()
        })
        .collect()
}

/// The normal matrices of the cosine block (mean + L cosines) and the sine block (L sines).
fn normal_matrices(theta: &[f64], n: usize, window: Option<Window>) -> (Vec<f64>, Vec<f64>) {
    let l = theta.len();
    let mc = l + 1;
    let mut gc = vec![0.0; mc * mc];
    let mut gs = vec![0.0; l * l];
    gc[0] = weighted_sum(0.0, n, window);
    for i in 0..l {
        let d = weighted_sum(theta[i], n, window);
        gc[i + 1] = d;
        gc[(i + 1) * mc] = d;
        for j in 0..l {
            let dm = weighted_sum(theta[i] - theta[j], n, window);
            let dp = weighted_sum(theta[i] + theta[j], n, window);
            gc[(i + 1) * mc + j + 1] = 0.5 * (dm + dp);
            gs[i * l + j] = 0.5 * (dm - dp);
        }
    }
    (gc, gs)
}

fn check_fit_input(
    x: &[f64],
    sample_rate_hz: f64,
    lines_hz: &[f64],
    context_hz: &[f64],
) -> Result<()> {
    check_sample_rate(sample_rate_hz)?;
    check_signal("signal", x, 3)?;
    check_lines("lines_hz", lines_hz, sample_rate_hz, true)?;
    check_lines("context_hz", context_hz, sample_rate_hz, true)?;
    if lines_hz.is_empty() {
        return Err(SignalError::TooShort {
            field: "lines_hz",
            len: 0,
            min: 1,
        });
    }
    Ok(())
}

/// The plain (`window = None`) or weighted joint fit.
fn fit_lines(
    x: &[f64],
    sample_rate_hz: f64,
    lines_hz: &[f64],
    context_hz: &[f64],
    window: Option<Window>,
) -> Result<LineFit> {
    check_fit_input(x, sample_rate_hz, lines_hz, context_hz)?;
    let n = x.len();
    let all = distinct(lines_hz, context_hz);
    let l = all.len();
    if 2 * l + 1 > n {
        return Err(SignalError::TooShort {
            field: "signal",
            len: n,
            min: 2 * l + 1,
        });
    }
    let theta: Vec<f64> = all.iter().map(|f| 2.0 * PI * f / sample_rate_hz).collect();
    let (mut gc, mut gs) = normal_matrices(&theta, n, window);
    let weighted = window.map(|w| windowed_signal(x, w));
    let xw: &[f64] = weighted.as_deref().unwrap_or(x);
    let (mut rc, mut rs) = right_hand_sides(xw, &theta);
    let rc0 = rc.clone();
    let rs0 = rs.clone();
    let singular = |reason| SignalError::SingularFit {
        field: "lines_hz",
        reason,
    };
    cholesky_solve(&mut gc, &mut rc, l + 1).map_err(singular)?;
    cholesky_solve(&mut gs, &mut rs, l).map_err(singular)?;
    // Σ w x² and Σ w (with w = 1 for the plain fit).
    let energy: f64 = xw.iter().zip(x).map(|(a, b)| a * b).sum();
    let weight_sum = if window.is_some() {
        weighted_sum(0.0, n, window)
    } else {
        n as f64
    };
    let explained: f64 = rc.iter().zip(&rc0).map(|(a, b)| a * b).sum::<f64>()
        + rs.iter().zip(&rs0).map(|(a, b)| a * b).sum::<f64>();
    let residual_rms = ((energy - explained).max(0.0) / weight_sum).sqrt();
    let estimator = match window {
        None => Estimator::LeastSquares,
        Some(window) => Estimator::WeightedLeastSquares { window },
    };
    let limit = estimator.resolution_limit_hz(n, sample_rate_hz);
    let t_c = 0.5 * (n as f64 - 1.0) / sample_rate_hz;
    let est = |f: f64| line_estimate(f, &all, &rc, &rs, t_c, limit, estimator);
    let mut fit = LineFit::of((lines_hz, context_hz), est, estimator, n, sample_rate_hz);
    fit.mean = Some(rc[0]);
    fit.residual_rms = Some(residual_rms);
    Ok(fit)
}

/// `x` times the window's weights centred on the record.
fn windowed_signal(x: &[f64], w: Window) -> Vec<f64> {
    let wt = centred_weights(w, x.len());
    x.iter().zip(&wt).map(|(v, w)| v * w).collect()
}

/// The right-hand sides of the normal equations: `rc` = [Σ x, Σ x cos θᵢk ..] and
/// `rs` = [Σ x sin θᵢk ..], one entry per angular frequency of `theta`.
fn right_hand_sides(xw: &[f64], theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let l = theta.len();
    let mut rc = vec![0.0; l + 1];
    let mut rs = vec![0.0; l];
    rc[0] = xw.iter().sum();
    for (i, &t) in theta.iter().enumerate() {
        let (c, s) = correlate(xw, t);
        rc[i + 1] = c;
        rs[i] = s;
    }
    (rc, rs)
}

/// The estimate of line `f` from the solved cosine (`rc`) and sine (`rs`) coefficients, its
/// phase referred to the record's start (`t_c` is the record's centre, the fit's time origin).
fn line_estimate(
    f: f64,
    all: &[f64],
    rc: &[f64],
    rs: &[f64],
    t_c: f64,
    limit: f64,
    estimator: Estimator,
) -> LineEstimate {
    let idx = all.iter().position(|&g| same_line(f, g)).unwrap_or(0);
    let (a, b) = (rc[idx + 1], rs[idx]);
    let psi = b.atan2(a);
    let mut phase = -(2.0 * PI * f * t_c + psi);
    phase = (phase + PI).rem_euclid(2.0 * PI) - PI;
    let (resolved, nb) = guard(f, all, limit);
    LineEstimate {
        nominal_hz: f,
        measured_hz: f,
        amplitude: a.hypot(b),
        phase_rad: Some(phase),
        resolved,
        nearest_neighbour_hz: nb,
        resolution_limit_hz: limit,
        estimator,
    }
}

impl SpectrumAnalyzer {
    /// Estimates the amplitudes of `lines_hz` in `x` with `estimator`; `context_hz` are other
    /// known lines of the signal (they enter the resolution guard, and the least-squares model).
    pub fn estimate_lines(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        lines_hz: &[f64],
        context_hz: &[f64],
        estimator: &Estimator,
    ) -> Result<LineFit> {
        estimator.validate()?;
        match *estimator {
            Estimator::LeastSquares => least_squares_lines(x, sample_rate_hz, lines_hz, context_hz),
            Estimator::WeightedLeastSquares { window } => {
                weighted_least_squares_lines(x, sample_rate_hz, lines_hz, context_hz, window)
            }
            Estimator::PeakSearch {
                window,
                search_half_width_hz,
                resolution_factor,
            } => {
                check_sample_rate(sample_rate_hz)?;
                check_lines("lines_hz", lines_hz, sample_rate_hz, false)?;
                check_lines("context_hz", context_hz, sample_rate_hz, false)?;
                let spec = self.amplitude_spectrum(
                    x,
                    sample_rate_hz,
                    &SpectrumOptions {
                        window,
                        n_fft: None,
                        remove_mean: true,
                    },
                )?;
                peak_search_lines(
                    &spec,
                    lines_hz,
                    context_hz,
                    search_half_width_hz,
                    resolution_factor,
                )
            }
        }
    }
}

/// [`SpectrumAnalyzer::estimate_lines`] with a temporary analyzer.
pub fn estimate_lines(
    x: &[f64],
    sample_rate_hz: f64,
    lines_hz: &[f64],
    context_hz: &[f64],
    estimator: &Estimator,
) -> Result<LineFit> {
    crate::spectrum::with_thread_analyzer(|a| {
        a.estimate_lines(x, sample_rate_hz, lines_hz, context_hz, estimator)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The offset whose bin ratio is `ratio`, by a bisection run to the end (the former method).
    fn bisection(window: Window, n: usize, ratio: f64) -> f64 {
        let r = |d: f64| window.kernel_exact(1.0 - d, n) / window.kernel_exact(d, n).max(1e-300);
        let (mut lo, mut hi) = (0.0, 0.5);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if r(mid) < ratio {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn false_position_finds_the_offset_the_bisection_finds() {
        let windows = [
            Window::Rectangular,
            Window::Hann,
            Window::FlatTop,
            Window::BlackmanHarris,
        ];
        for w in windows {
            for n in [16, 1000, 480_000] {
                for i in 1..50 {
                    let d = 0.5 * i as f64 / 50.0;
                    let ratio = w.kernel_exact(1.0 - d, n) / w.kernel_exact(d, n);
                    let (fast, slow) = (solve_offset(w, n, ratio), bisection(w, n, ratio));
                    assert!((fast - d).abs() < 1e-10, "{w:?} n {n} d {d}: {fast}");
                    assert!(
                        (fast - slow).abs() < 1e-12,
                        "{w:?} n {n} d {d}: {fast} {slow}"
                    );
                }
                // The ends: a ratio at or below r(0) is offset 0, one of 1 or more is 0.5.
                assert_eq!(solve_offset(w, n, 0.0), 0.0);
                assert_eq!(solve_offset(w, n, 1.0), 0.5);
            }
        }
    }
}
