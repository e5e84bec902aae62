//! Single-sided amplitude spectra, Welch power spectral density, the frequency axis, and the
//! [`SpectrumAnalyzer`] that caches FFT plans and scratch buffers.
//!
//! Scaling (amplitude-correct): with window `w` of the signal length `n` (zero padding to `n_fft`
//! does not change it) and DFT `X_k = Σ x_i w_i e^{-j2πik/n_fft}`,
//! `A_k = 2 |X_k| / Σ w_i` for 0 < k < n_fft/2 and `A_k = |X_k| / Σ w_i` at DC and (even `n_fft`)
//! Nyquist. A sine `A cos(2π f t + φ)` centred on bin k therefore reads `A` there (leakage of the
//! negative-frequency image aside). Between bins the reading drops by at most the window's
//! scalloping loss ([`Window::worst_case_scalloping`]).
//!
//! Welch PSD (Welch 1967, IEEE Trans. Audio Electroacoust. 15(2)), one-sided density in units²/Hz:
//! `P_k = c_k |X_k|² / (fs Σ w_i²)` averaged over segments, `c_k = 2` except DC and Nyquist (1),
//! so `Σ_k P_k Δf` equals the mean square of the (detrended) segment — Parseval.

use crate::error::{check_sample_rate, check_signal, dft_length, Result, SignalError};
use crate::window::Window;
use realfft::num_complex::Complex64;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

/// The frequency axis of a DFT of length `n_fft` at sample rate `sample_rate_hz`
/// (bins 0..=n_fft/2, bin k at `k · fs / n_fft`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrequencyAxis {
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// DFT length (after zero padding).
    pub n_fft: usize,
}

impl FrequencyAxis {
    /// Bin width `fs / n_fft`, Hz.
    pub fn bin_width_hz(&self) -> f64 {
        self.sample_rate_hz / self.n_fft as f64
    }
    /// Number of single-sided bins, `n_fft/2 + 1`.
    pub fn n_bins(&self) -> usize {
        self.n_fft / 2 + 1
    }
    /// Nyquist frequency `fs/2`, Hz.
    pub fn nyquist_hz(&self) -> f64 {
        0.5 * self.sample_rate_hz
    }
    /// Frequency of bin `bin`, Hz.
    pub fn frequency_hz(&self, bin: usize) -> f64 {
        bin as f64 * self.bin_width_hz()
    }
    /// Fractional bin position of frequency `f_hz`.
    pub fn bin_of_hz(&self, f_hz: f64) -> f64 {
        f_hz / self.bin_width_hz()
    }
    /// Nearest bin to `f_hz`, clamped to 0..n_bins.
    pub fn nearest_bin(&self, f_hz: f64) -> usize {
        let b = self.bin_of_hz(f_hz).round();
        if b <= 0.0 || !b.is_finite() {
            0
        } else {
            (b as usize).min(self.n_bins() - 1)
        }
    }
    /// All bin frequencies, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.n_bins()).map(|k| self.frequency_hz(k)).collect()
    }
}

/// Frequency resolution of a record of `n_signal` samples at `sample_rate_hz` under `window`:
/// the equivalent noise bandwidth `ENBW · fs / n_signal`, Hz (zero padding does not improve it).
pub fn resolution_hz(window: Window, n_signal: usize, sample_rate_hz: f64) -> f64 {
    window.enbw_bins() * sample_rate_hz / n_signal.max(1) as f64
}

/// Options of [`SpectrumAnalyzer::amplitude_spectrum`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpectrumOptions {
    /// Window applied to the whole record.
    pub window: Window,
    /// Zero-pad to this DFT length (must be ≥ the signal length); `None`: no padding.
    pub n_fft: Option<usize>,
    /// Subtract the mean before windowing.
    pub remove_mean: bool,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        Self {
            window: Window::Hann,
            n_fft: None,
            remove_mean: false,
        }
    }
}

/// A single-sided, amplitude-scaled spectrum (units of the signal, peak amplitude).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmplitudeSpectrum {
    /// Frequency axis.
    pub axis: FrequencyAxis,
    /// Number of signal samples (before zero padding).
    pub n_signal: usize,
    /// Window used.
    pub window: Window,
    /// Amplitude per bin, length `axis.n_bins()`.
    pub amplitude: Vec<f64>,
}

impl AmplitudeSpectrum {
    /// Bin frequencies, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.axis.frequencies_hz()
    }
    /// Resolution (ENBW · fs / n_signal), Hz.
    pub fn resolution_hz(&self) -> f64 {
        resolution_hz(self.window, self.n_signal, self.axis.sample_rate_hz)
    }
    /// Bin range covering `[low_hz, high_hz]` (clamped to the axis); empty if outside.
    pub fn bin_range(&self, low_hz: f64, high_hz: f64) -> std::ops::Range<usize> {
        let n = self.amplitude.len();
        let lo = self.axis.bin_of_hz(low_hz).ceil().max(0.0);
        let hi = self.axis.bin_of_hz(high_hz).floor();
        if !(lo.is_finite() && hi.is_finite()) || hi < lo {
            return 0..0;
        }
        let lo = (lo as usize).min(n);
        let hi = ((hi as usize) + 1).min(n);
        lo..hi.max(lo)
    }
    /// Largest bin in `[low_hz, high_hz]`: `(frequency_hz, amplitude)`, `None` if the range is empty.
    pub fn peak_in(&self, low_hz: f64, high_hz: f64) -> Option<(f64, f64)> {
        let r = self.bin_range(low_hz, high_hz);
        let start = r.start;
        self.amplitude[r]
            .iter()
            .enumerate()
            .fold(None, |best: Option<(usize, f64)>, (i, &a)| match best {
                Some((_, b)) if b >= a => best,
                _ => Some((i, a)),
            })
            .map(|(i, a)| (self.axis.frequency_hz(start + i), a))
    }
    /// Median amplitude of the bins in `[low_hz, high_hz]`, `None` if the range is empty.
    pub fn median_in(&self, low_hz: f64, high_hz: f64) -> Option<f64> {
        let r = self.bin_range(low_hz, high_hz);
        if r.is_empty() {
            return None;
        }
        let mut v: Vec<f64> = self.amplitude[r].to_vec();
        v.sort_by(|a, b| a.total_cmp(b));
        let m = v.len();
        Some(if m % 2 == 1 {
            v[m / 2]
        } else {
            0.5 * (v[m / 2 - 1] + v[m / 2])
        })
    }
}

/// Options of Welch's PSD.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchOptions {
    /// Segment length in samples (also the DFT length).
    pub segment_len: usize,
    /// Overlap between consecutive segments in samples (< segment_len).
    pub overlap: usize,
    /// Window of each segment.
    pub window: Window,
    /// Subtract each segment's mean before windowing (scipy's `detrend='constant'`).
    pub detrend_mean: bool,
}

impl WelchOptions {
    /// Hann segments of `segment_len` with 50 % overlap and mean removal.
    pub fn hann(segment_len: usize) -> Self {
        Self {
            segment_len,
            overlap: segment_len / 2,
            window: Window::Hann,
            detrend_mean: true,
        }
    }
}

/// One-sided power spectral density (units²/Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PowerSpectralDensity {
    /// Frequency axis (n_fft = segment length).
    pub axis: FrequencyAxis,
    /// Options used.
    pub options: WelchOptions,
    /// Number of averaged segments.
    pub n_segments: usize,
    /// Density per bin, units²/Hz.
    pub psd: Vec<f64>,
}

impl PowerSpectralDensity {
    /// Bin frequencies, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.axis.frequencies_hz()
    }
    /// Total power `Σ P_k Δf` (mean square of the signal by Parseval), units².
    pub fn total_power(&self) -> f64 {
        self.psd.iter().sum::<f64>() * self.axis.bin_width_hz()
    }
}

/// Caches realfft plans (through a [`RealFftPlanner`]), windows, and scratch buffers so that
/// repeated spectra, envelopes and line fits of the same length do not re-plan or re-allocate
/// their work buffers. Not `Sync`: use one analyzer per thread.
pub struct SpectrumAnalyzer {
    planner: RealFftPlanner<f64>,
    pub(crate) real_buf: Vec<f64>,
    pub(crate) real_buf2: Vec<f64>,
    pub(crate) spec_buf: Vec<Complex64>,
    pub(crate) spec_buf2: Vec<Complex64>,
    scratch: Vec<Complex64>,
    /// Complex FFT planner and buffer of the band envelopes ([`crate::band_envelope`]).
    complex_planner: rustfft::FftPlanner<f64>,
    pub(crate) complex_buf: Vec<Complex64>,
    /// Keep FFT plans (and the FFT scratch) for reuse; see [`Self::without_plan_cache`].
    cache_plans: bool,
}

impl Default for SpectrumAnalyzer {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for SpectrumAnalyzer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectrumAnalyzer").finish_non_exhaustive()
    }
}

impl SpectrumAnalyzer {
    /// A new analyzer with empty caches.
    pub fn new() -> Self {
        Self {
            planner: RealFftPlanner::new(),
            real_buf: Vec::new(),
            real_buf2: Vec::new(),
            spec_buf: Vec::new(),
            spec_buf2: Vec::new(),
            scratch: Vec::new(),
            complex_planner: rustfft::FftPlanner::new(),
            complex_buf: Vec::new(),
            cache_plans: true,
        }
    }

    /// An analyzer that frees every FFT plan and the FFT scratch as soon as the transform is
    /// done, for records so long that memory matters more than planning time: a plan of a real
    /// FFT of length n holds twiddle factors of about 1.5 × 8n bytes (n/4 of realfft's, n/2 of
    /// the inner complex FFT's), and a cached forward and inverse plan together take three times
    /// the record's bytes. Results are the same bits (a plan is deterministic). Plans small
    /// enough for the process-wide cache ([`crate::plan_cache`], bounded to
    /// [`PLAN_CACHE_BYTES`](crate::plan_cache::PLAN_CACHE_BYTES)) are still taken from and kept
    /// there; only this analyzer's own planner and scratch are freed.
    pub fn without_plan_cache() -> Self {
        Self {
            cache_plans: false,
            ..Self::new()
        }
    }

    /// Drops the cached plans and scratch unless plans are cached.
    fn after_transform(&mut self) {
        if !self.cache_plans {
            self.planner = RealFftPlanner::new();
            self.complex_planner = rustfft::FftPlanner::new();
            self.scratch = Vec::new();
        }
    }

    /// Inverse complex FFT (unnormalised, `z_u = Σ_k Z_k e^{+j2πku/m}`) of `z` in place.
    pub(crate) fn complex_inverse_in_place(&mut self, z: &mut [Complex64]) {
        let plan = crate::plan_cache::complex_inverse(&mut self.complex_planner, z.len());
        let need = plan.get_inplace_scratch_len();
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex64::new(0.0, 0.0));
        }
        plan.process_with_scratch(z, &mut self.scratch[..need]);
        drop(plan);
        self.after_transform();
    }

    /// Forward real FFT of `self.real_buf` (length `n`) into `self.spec_buf` (n/2+1 bins).
    /// `real_buf` is destroyed.
    pub(crate) fn forward_in_place(&mut self, n: usize) -> Result<()> {
        let mut input = std::mem::take(&mut self.real_buf);
        let r = self.forward_of(&mut input[..n]);
        self.real_buf = input;
        r
    }

    /// Forward real FFT of `input` into `self.spec_buf` (`input.len()/2 + 1` bins, allocated to
    /// that size exactly). `input` is destroyed.
    pub(crate) fn forward_of(&mut self, input: &mut [f64]) -> Result<()> {
        let n = input.len();
        let plan = crate::plan_cache::forward(&mut self.planner, n);
        self.spec_buf.clear();
        self.spec_buf.reserve_exact(n / 2 + 1);
        self.spec_buf.resize(n / 2 + 1, Complex64::new(0.0, 0.0));
        let need = plan.get_scratch_len();
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex64::new(0.0, 0.0));
        }
        let r = plan
            .process_with_scratch(input, &mut self.spec_buf, &mut self.scratch[..need])
            .map_err(|e| SignalError::Fft(e.to_string()));
        drop(plan);
        self.after_transform();
        r
    }

    /// Inverse real FFT (unnormalised) of `self.spec_buf2` (n/2+1 bins) into `out` (length n).
    /// The imaginary parts of DC (and Nyquist for even n) are zeroed first. `spec_buf2` is destroyed.
    pub(crate) fn inverse_from_buf2(&mut self, n: usize, out: &mut [f64]) -> Result<()> {
        let mut spec = std::mem::take(&mut self.spec_buf2);
        let r = self.inverse_of(&mut spec[..n / 2 + 1], &mut out[..n]);
        self.spec_buf2 = spec;
        r
    }

    /// Inverse real FFT (unnormalised) of `spec` (`out.len()/2 + 1` bins) into `out`. The
    /// imaginary parts of DC (and Nyquist for even lengths) are zeroed first. `spec` is destroyed.
    pub(crate) fn inverse_of(&mut self, spec: &mut [Complex64], out: &mut [f64]) -> Result<()> {
        let n = out.len();
        let plan = crate::plan_cache::inverse(&mut self.planner, n);
        spec[0].im = 0.0;
        if n.is_multiple_of(2) {
            spec[n / 2].im = 0.0;
        }
        let need = plan.get_scratch_len();
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex64::new(0.0, 0.0));
        }
        let r = plan
            .process_with_scratch(spec, out, &mut self.scratch[..need])
            .map_err(|e| SignalError::Fft(e.to_string()));
        drop(plan);
        self.after_transform();
        r
    }

    /// Unnormalised single-sided DFT `X_k = Σ x_i e^{-j2πik/n}`, k = 0..=n/2.
    pub fn fft(&mut self, x: &[f64]) -> Result<Vec<Complex64>> {
        check_signal("signal", x, 1)?;
        let n = x.len();
        self.real_buf.clear();
        self.real_buf.extend_from_slice(x);
        self.forward_in_place(n)?;
        Ok(self.spec_buf[..n / 2 + 1].to_vec())
    }

    /// Single-sided amplitude spectrum of `x` sampled at `sample_rate_hz` (see the module docs
    /// for the scaling).
    pub fn amplitude_spectrum(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        options: &SpectrumOptions,
    ) -> Result<AmplitudeSpectrum> {
        let (n, n_fft, mean) = spectrum_inputs(x, sample_rate_hz, options)?;
        let w = window_coefficients(options.window, n);
        let win_sum: f64 = w.iter().sum();
        self.real_buf.clear();
        self.real_buf
            .extend(x.iter().zip(w.iter()).map(|(xi, wi)| (xi - mean) * wi));
        self.real_buf.resize(n_fft, 0.0);
        self.forward_in_place(n_fft)?;
        Ok(self.amplitude_of_spec_buf(sample_rate_hz, n, n_fft, options.window, win_sum))
    }

    /// [`Self::amplitude_spectrum`] of the signal `x`, whose buffer it takes as work space: the
    /// same bits, with no copy of `x` (the window from the process-wide cache, or computed as it
    /// is applied when too long to be cached); memory besides `x` is its spectrum.
    pub fn amplitude_spectrum_of(
        &mut self,
        x: Vec<f64>,
        sample_rate_hz: f64,
        options: &SpectrumOptions,
    ) -> Result<AmplitudeSpectrum> {
        let (_, n_fft, mean) = spectrum_inputs(&x, sample_rate_hz, options)?;
        self.windowed_amplitude_of(x, sample_rate_hz, n_fft, options.window, mean)
    }

    /// The amplitude spectrum of `x − offset` weighted in place by the periodic `window` (its
    /// coefficients computed as applied) and zero-padded to `n_fft ≥ x.len()`. No checks: the
    /// callers check their inputs.
    pub(crate) fn windowed_amplitude_of(
        &mut self,
        mut x: Vec<f64>,
        sample_rate_hz: f64,
        n_fft: usize,
        window: Window,
        offset: f64,
    ) -> Result<AmplitudeSpectrum> {
        let n = x.len();
        let win_sum = apply_window(window, &mut x, offset);
        x.resize(n_fft, 0.0);
        self.forward_of(&mut x)?;
        drop(x);
        Ok(self.amplitude_of_spec_buf(sample_rate_hz, n, n_fft, window, win_sum))
    }

    /// The amplitude spectrum held in `spec_buf`: the DFT of length `n_fft` of `n` samples
    /// weighted by `window`, whose coefficients sum to `win_sum`.
    pub(crate) fn amplitude_of_spec_buf(
        &self,
        sample_rate_hz: f64,
        n: usize,
        n_fft: usize,
        window: Window,
        win_sum: f64,
    ) -> AmplitudeSpectrum {
        AmplitudeSpectrum {
            axis: FrequencyAxis {
                sample_rate_hz,
                n_fft,
            },
            n_signal: n,
            window,
            amplitude: scale_amplitude(&self.spec_buf[..n_fft / 2 + 1], n_fft, win_sum),
        }
    }

    /// Welch power spectral density (one-sided, density scaling units²/Hz).
    pub fn welch_psd(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        options: &WelchOptions,
    ) -> Result<PowerSpectralDensity> {
        check_sample_rate(sample_rate_hz)?;
        let m = options.segment_len;
        if m < 2 {
            return Err(SignalError::InvalidParameter {
                field: "segment_len",
                value: m as f64,
                reason: "must be >= 2",
            });
        }
        if options.overlap >= m {
            return Err(SignalError::InvalidParameter {
                field: "overlap",
                value: options.overlap as f64,
                reason: "must be < segment_len",
            });
        }
        check_signal("signal", x, m)?;
        let step = m - options.overlap;
        let n_segments = (x.len() - m) / step + 1;
        let w = window_coefficients(options.window, m);
        let w2: f64 = w.iter().map(|v| v * v).sum();
        let nb = m / 2 + 1;
        let mut acc = vec![0.0; nb];
        for s in 0..n_segments {
            let seg = &x[s * step..s * step + m];
            let mean = if options.detrend_mean {
                seg.iter().sum::<f64>() / m as f64
            } else {
                0.0
            };
            self.real_buf.clear();
            self.real_buf
                .extend(seg.iter().zip(w.iter()).map(|(xi, wi)| (xi - mean) * wi));
            self.forward_in_place(m)?;
            for (a, c) in acc.iter_mut().zip(&self.spec_buf[..nb]) {
                *a += c.norm_sqr();
            }
        }
        let scale = 1.0 / (sample_rate_hz * w2 * n_segments as f64);
        for (k, a) in acc.iter_mut().enumerate() {
            let edge = k == 0 || (m.is_multiple_of(2) && k == m / 2);
            *a *= if edge { scale } else { 2.0 * scale };
        }
        Ok(PowerSpectralDensity {
            axis: FrequencyAxis {
                sample_rate_hz,
                n_fft: m,
            },
            options: *options,
            n_segments,
            psd: acc,
        })
    }
}

/// `x[i] ← (x[i] − offset) · w[i]` for the periodic `window` of `x`'s length, its coefficients
/// computed as they are applied ([`Window::value`], the values of [`Window::coefficients`]);
/// returns `Σ w[i]`, summed in the order `Σ` of the stored coefficients is.
pub(crate) fn apply_window(window: Window, x: &mut [f64], offset: f64) -> f64 {
    let n = x.len();
    if let Some(w) = crate::plan_cache::window(window, n) {
        let win_sum: f64 = w.iter().sum();
        for (v, wi) in x.iter_mut().zip(w.iter()) {
            *v = (*v - offset) * wi;
        }
        return win_sum;
    }
    // Too long to be cached: each coefficient computed once, as it is applied (the same sum in
    // the same order, so the same bits).
    let mut win_sum = -0.0;
    for (i, v) in x.iter_mut().enumerate() {
        let wi = window.value(i, n);
        win_sum += wi;
        *v = (*v - offset) * wi;
    }
    win_sum
}

/// The periodic `window` of length `n` ([`Window::coefficients`]): from the process-wide cache
/// ([`crate::plan_cache`]), or computed when it is too long to be kept there.
pub(crate) fn window_coefficients(window: Window, n: usize) -> std::sync::Arc<[f64]> {
    crate::plan_cache::window(window, n).unwrap_or_else(|| window.coefficients(n).into())
}

/// The checked inputs of an amplitude spectrum of `x`: its length, the DFT length, and the mean
/// to remove (0 unless `options.remove_mean`).
fn spectrum_inputs(
    x: &[f64],
    sample_rate_hz: f64,
    options: &SpectrumOptions,
) -> Result<(usize, usize, f64)> {
    check_signal("signal", x, 1)?;
    check_sample_rate(sample_rate_hz)?;
    let n = x.len();
    let n_fft = dft_length(options.n_fft, n)?;
    let mean = if options.remove_mean {
        x.iter().sum::<f64>() / n as f64
    } else {
        0.0
    };
    Ok((n, n_fft, mean))
}

/// Amplitude scaling of a single-sided DFT (see module docs).
pub(crate) fn scale_amplitude(spec: &[Complex64], n_fft: usize, win_sum: f64) -> Vec<f64> {
    let inv = if win_sum != 0.0 { 1.0 / win_sum } else { 0.0 };
    spec.iter()
        .enumerate()
        .map(|(k, c)| {
            let edge = k == 0 || (n_fft.is_multiple_of(2) && k == n_fft / 2);
            magnitude(*c) * if edge { inv } else { 2.0 * inv }
        })
        .collect()
}

/// `|c|`: `√(re² + im²)` (correctly rounded square root of the rounded sum, within an ulp of the
/// exact value), with `hypot`'s scaling only where the squares would overflow or underflow:
/// the same number as [`Complex64::norm`] to an ulp, at a fraction of its cost on every bin.
#[inline]
pub(crate) fn magnitude(c: Complex64) -> f64 {
    let s = c.re * c.re + c.im * c.im;
    if s.is_finite() && s >= f64::MIN_POSITIVE {
        s.sqrt()
    } else {
        c.norm()
    }
}

/// Largest work space, bytes, that a thread's analyzer of the free functions keeps between calls
/// (256 MiB: the buffers of a 4 M-point envelope spectrum, about 130 MB, stay; a larger call's
/// are freed when it returns).
pub const MAX_RETAINED_WORK_BYTES: usize = 256 << 20;

impl SpectrumAnalyzer {
    /// Bytes of the work buffers this analyzer holds.
    fn work_bytes(&self) -> usize {
        let reals = self.real_buf.capacity() + self.real_buf2.capacity();
        let complexes = self.spec_buf.capacity()
            + self.spec_buf2.capacity()
            + self.scratch.capacity()
            + self.complex_buf.capacity();
        reals * 8 + complexes * 16
    }
}

/// Runs `f` on this thread's analyzer of the free functions: its work buffers are reused from
/// call to call (a one-shot call of a long record then touches no fresh memory), and freed when
/// they exceed [`MAX_RETAINED_WORK_BYTES`]; its planners are emptied after each call (the plans
/// live in the process-wide cache, [`crate::plan_cache`]). Buffers are overwritten before they
/// are read, so results are the same bits as with a fresh analyzer. A nested call (from inside
/// `f`) gets a fresh analyzer.
pub(crate) fn with_thread_analyzer<R>(f: impl FnOnce(&mut SpectrumAnalyzer) -> R) -> R {
    thread_local! {
        static ANALYZER: std::cell::RefCell<SpectrumAnalyzer> =
            std::cell::RefCell::new(SpectrumAnalyzer::new());
    }
    ANALYZER.with(|cell| match cell.try_borrow_mut() {
        Ok(mut a) => {
            let r = f(&mut a);
            a.planner = RealFftPlanner::new();
            a.complex_planner = rustfft::FftPlanner::new();
            if a.work_bytes() > MAX_RETAINED_WORK_BYTES {
                *a = SpectrumAnalyzer::new();
            }
            r
        }
        Err(_) => f(&mut SpectrumAnalyzer::new()),
    })
}

/// Frees this thread's work buffers of the free functions ([`MAX_RETAINED_WORK_BYTES`] at most).
pub fn release_thread_work_buffers() {
    with_thread_analyzer(|a| *a = SpectrumAnalyzer::new());
}

/// Single-sided amplitude spectrum with this thread's reusable [`SpectrumAnalyzer`].
pub fn amplitude_spectrum(
    x: &[f64],
    sample_rate_hz: f64,
    options: &SpectrumOptions,
) -> Result<AmplitudeSpectrum> {
    with_thread_analyzer(|a| a.amplitude_spectrum(x, sample_rate_hz, options))
}

/// Welch PSD with this thread's reusable [`SpectrumAnalyzer`].
pub fn welch_psd(
    x: &[f64],
    sample_rate_hz: f64,
    options: &WelchOptions,
) -> Result<PowerSpectralDensity> {
    with_thread_analyzer(|a| a.welch_psd(x, sample_rate_hz, options))
}

#[cfg(test)]
mod magnitude_tests {
    use super::*;

    /// `magnitude` is within an ulp of `hypot` from subnormal to near-overflow values.
    #[test]
    fn magnitude_is_hypot_to_an_ulp_at_every_scale() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for e in (-320..=307).step_by(7) {
            let scale = 10f64.powi(e);
            for _ in 0..50 {
                let c = Complex64::new(next() * scale, next() * scale);
                let (a, b) = (magnitude(c), c.norm());
                let ulps = (a.to_bits() as i64 - b.to_bits() as i64).abs();
                assert!(ulps <= 1, "{c}: {a} vs {b}");
            }
        }
        assert_eq!(magnitude(Complex64::new(0.0, 0.0)), 0.0);
        assert_eq!(magnitude(Complex64::new(3.0, -4.0)), 5.0);
        assert_eq!(
            magnitude(Complex64::new(1e300, 1e300)),
            Complex64::new(1e300, 1e300).norm()
        );
        assert!(magnitude(Complex64::new(f64::NAN, 1.0)).is_nan());
    }
}

#[cfg(test)]
mod thread_analyzer_tests {
    use super::*;
    use crate::{Band, EnvelopeOptions};

    /// The free functions, run one after another on this thread's reused analyzer (other
    /// lengths, other functions in between), give the bits of a fresh analyzer, and the
    /// analyzer keeps no more than its bound.
    #[test]
    fn reused_thread_analyzer_gives_the_bits_of_a_fresh_one() {
        let fs = 10_000.0;
        let sig = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| (i as f64 * 0.61).sin() * (1.0 + (i as f64 * 0.013).cos()))
                .collect()
        };
        let opts = EnvelopeOptions {
            band: Some(Band::new(1000.0, 3000.0).unwrap()),
            squared: true,
            ..EnvelopeOptions::default()
        };
        for n in [5000usize, 777, 5000, 12_345, 64] {
            let x = sig(n);
            let free = crate::envelope_spectrum(&x, fs, &opts).unwrap();
            let fresh = SpectrumAnalyzer::new()
                .envelope_spectrum(&x, fs, &opts)
                .unwrap();
            assert_eq!(free, fresh);
            let so = SpectrumOptions::default();
            let a = amplitude_spectrum(&x, fs, &so).unwrap();
            assert_eq!(
                a,
                SpectrumAnalyzer::new()
                    .amplitude_spectrum(&x, fs, &so)
                    .unwrap()
            );
            let env = crate::hilbert_envelope(&x).unwrap();
            assert_eq!(
                env,
                SpectrumAnalyzer::new().envelope(&x, 1.0, None).unwrap()
            );
            with_thread_analyzer(|a| assert!(a.work_bytes() > 0));
        }
        with_thread_analyzer(|a| assert!(a.work_bytes() <= MAX_RETAINED_WORK_BYTES));
        release_thread_work_buffers();
        with_thread_analyzer(|a| assert_eq!(a.work_bytes(), 0));
        // A nested call gets its own analyzer.
        let x = sig(1000);
        let nested = with_thread_analyzer(|_| crate::hilbert_envelope(&x).unwrap());
        assert_eq!(nested, crate::hilbert_envelope(&x).unwrap());
    }
}
