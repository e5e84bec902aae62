//! Envelope spectra of many bands from one spectrum of the record.
//!
//! The analytic signal of `x` in the band of DFT bins `lo..=hi` is
//! `z(t) = Σ_{k=lo}^{hi} c_k e^{j2πkt/n}` with `c_k = 2 X_k / n` (`X_k` the DFT of the record of
//! n samples; Bendat & Piersol, *Random Data*, 4th ed., §13.1). Its squared envelope `|z|²`
//! holds only the differences `k − k'` of the band's bins, `|k − k'| ≤ hi − lo`: it is band
//! limited to the band's width B, and so is a periodic cosine-sum window of T terms times it,
//! widened by T − 1 bins. Shifted down by `lo` bins (which leaves `|z|` unchanged) and sampled on
//! `m ≥ 2 (hi − lo) + max(2T − 1, 3)` points of the same record duration, it is therefore *exactly* the
//! full-rate squared envelope at those instants, and its windowed DFT of length m is the
//! full-rate windowed DFT (times m/n, which the window sum cancels), bin for bin up to the band
//! width — computed from one inverse complex FFT and one real FFT of length m ≈ 2n·B/f_s instead
//! of three of length n. Summed over a kurtogram level (bands of width f_s / 2^{L+1}) that is
//! about n of work per level: every band of the tree for the price of a few full-rate envelopes.
//! [`SpectrumAnalyzer::record_spectrum`] takes the record's spectrum once;
//! [`SpectrumAnalyzer::band_squared_envelope_spectrum`] reads a band from it (the squared
//! envelope only: |z| itself is not band limited). The test
//! `band_envelope_matches_the_full_rate_envelope` checks it against
//! [`SpectrumAnalyzer::envelope_spectrum`] to 1e-9. The squared envelope spectrum of a band
//! that [`SpectrumAnalyzer::envelope_spectrum`] (and its memory-lean forms) returns is computed
//! this way whenever m < n (no zero padding asked): the full-rate numbers to round-off (checked
//! to 1e-12 of the largest line on every bin), its bins above the decimated Nyquist frequency
//! exactly 0.

use crate::envelope::{Band, EnvelopeOptions, EnvelopeSpectrum};
use crate::error::{check_sample_rate, check_signal, Result};
use crate::spectrum::{apply_window, AmplitudeSpectrum, FrequencyAxis, SpectrumAnalyzer};
use crate::window::Window;
use crate::Complex64;

/// The single-sided spectrum of a record, mean removed, from which the envelope spectra of any
/// number of bands are read ([`SpectrumAnalyzer::band_squared_envelope_spectrum`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSpectrum {
    /// `X_k`, k = 0..=n/2 (unnormalised DFT), with `X_0 = 0`.
    pub bins: Vec<Complex64>,
    /// Samples of the record.
    pub samples: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl RecordSpectrum {
    /// The spectrum of the cepstrum-pre-whitened record ([`SpectrumAnalyzer::cepstrum_prewhiten`]):
    /// each bin's unit phasor, DC and Nyquist zeroed, scaled to unit RMS — the spectrum of
    /// `cepstrum_prewhiten(x)` without transforming it back and forth.
    pub fn prewhitened(&self) -> RecordSpectrum {
        let n = self.samples;
        let nb = self.bins.len();
        let mut bins: Vec<Complex64> = self
            .bins
            .iter()
            .map(|&c| {
                let m = c.norm();
                if m > 0.0 && m.is_finite() {
                    c / m
                } else {
                    Complex64::new(0.0, 0.0)
                }
            })
            .collect();
        bins[0] = Complex64::new(0.0, 0.0);
        if n.is_multiple_of(2) {
            bins[nb - 1] = Complex64::new(0.0, 0.0);
        }
        let kept = bins.iter().filter(|c| c.norm_sqr() > 0.0).count();
        if kept > 0 {
            // The DFT of the unit-RMS record: n unit phasors over √(2·kept) (Parseval).
            let scale = n as f64 / (2.0 * kept as f64).sqrt();
            bins.iter_mut().for_each(|c| *c *= scale);
        }
        RecordSpectrum {
            bins,
            samples: n,
            sample_rate_hz: self.sample_rate_hz,
        }
    }
}

/// The smallest length ≥ `n` whose only prime factors are 2, 3 and 5 (a fast FFT length).
pub fn next_fast_len(n: usize) -> usize {
    let smooth = |mut m: usize| {
        for p in [2, 3, 5] {
            while m > 1 && m.is_multiple_of(p) {
                m /= p;
            }
        }
        m == 1
    };
    (n.max(1)..).find(|&m| smooth(m)).unwrap_or(n)
}

impl SpectrumAnalyzer {
    /// The spectrum of `x` (mean removed) for [`Self::band_squared_envelope_spectrum`].
    ///
    /// # Errors
    /// An empty or non-finite record, a bad sample rate.
    pub fn record_spectrum(&mut self, x: &[f64], sample_rate_hz: f64) -> Result<RecordSpectrum> {
        check_signal("signal", x, 2)?;
        check_sample_rate(sample_rate_hz)?;
        let mut buf = x.to_vec();
        self.forward_of(&mut buf)?;
        let mut bins = std::mem::take(&mut self.spec_buf);
        bins[0] = Complex64::new(0.0, 0.0);
        Ok(RecordSpectrum {
            bins,
            samples: x.len(),
            sample_rate_hz,
        })
    }

    /// The squared envelope |z|² of `x` in `band` at four times the band's own rate (at most
    /// the record's): m ≥ 4 · `band_envelope_len` ≈ 8n·B/f_s samples spanning the record (rate f_s·m/n, the first
    /// at t = 0), exactly the full-rate squared envelope at those instants (module docs: |z|² is
    /// band limited to the band's width B, and the baseband spectrum zero-padded fourfold samples
    /// it four times as densely, so that a cubic interpolation of it, as the angular resampling
    /// does, is accurate to a few thousandths at its highest frequency). One real FFT of n and
    /// one complex FFT of m, against three FFTs of n and a decimation for the full-rate envelope.
    /// Returns the samples and their rate.
    ///
    /// # Errors
    /// An empty or non-finite record, a bad sample rate, a band outside the record's range or
    /// holding no DFT bin.
    pub fn band_squared_envelope(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        band: &Band,
    ) -> Result<(Vec<f64>, f64)> {
        let spectrum = self.record_spectrum(x, sample_rate_hz)?;
        let n = x.len();
        let bins = self.band_bins(n, sample_rate_hz, band)?;
        self.band_baseband(&spectrum.bins, n, bins, Window::Rectangular);
        self.spec_buf = spectrum.bins;
        let mut z = std::mem::take(&mut self.complex_buf);
        // Never denser than the record itself.
        let m = transform_len_at_least((ENVELOPE_OVERSAMPLING * z.len()).min(n).max(z.len()));
        z.resize(m, Complex64::new(0.0, 0.0));
        self.complex_inverse_in_place(&mut z);
        let m = z.len();
        let env = z.iter().map(|c| c.norm_sqr()).collect();
        self.complex_buf = z;
        Ok((env, sample_rate_hz * m as f64 / n as f64))
    }

    /// The squared envelope spectrum of the record of `spectrum` in `band` with `window`: the
    /// numbers of [`Self::envelope_spectrum`] with `options.band = Some(band)`, `squared` and no
    /// zero padding, up to the band's width (the module docs say why it is exact; the plain
    /// envelope |z| is not band limited, so only the squared one is computed this way), on a
    /// frequency axis of the same bin width that ends just above the band width.
    ///
    /// # Errors
    /// A band outside the record's range or holding no DFT bin.
    pub fn band_squared_envelope_spectrum(
        &mut self,
        spectrum: &RecordSpectrum,
        band: &Band,
        window: Window,
    ) -> Result<EnvelopeSpectrum> {
        let n = spectrum.samples;
        let fs = spectrum.sample_rate_hz;
        let bins = self.band_bins(n, fs, band)?;
        self.band_baseband(&spectrum.bins, n, bins, window);
        let (out, env_mean) = self.squared_envelope_of_baseband(n, fs, window)?;
        Ok(EnvelopeSpectrum {
            spectrum: out,
            options: EnvelopeOptions {
                band: Some(*band),
                squared: true,
                window,
                n_fft: None,
            },
            envelope_mean: env_mean,
        })
    }

    /// The analytic signal of the bins `lo..=hi` of `bins` (of a record of n samples), shifted
    /// down by `lo` bins, as its spectrum on `band_envelope_len(hi − lo, window)` points, into
    /// `complex_buf`.
    pub(crate) fn band_baseband(
        &mut self,
        bins: &[Complex64],
        n: usize,
        (lo, hi): (usize, usize),
        window: Window,
    ) {
        let m = band_envelope_len(hi - lo, window);
        let z = &mut self.complex_buf;
        z.clear();
        z.resize(m, Complex64::new(0.0, 0.0));
        let nyquist_bin = n.is_multiple_of(2).then_some(n / 2);
        for (k, zk) in (lo..=hi).zip(z.iter_mut()) {
            // 2 X_k / n on the positive frequencies; DC (removed) and Nyquist count once.
            let weight = if k == 0 {
                0.0
            } else if Some(k) == nyquist_bin {
                1.0
            } else {
                2.0
            };
            *zk = bins[k] * (weight / n as f64);
        }
    }

    /// The windowed spectrum of `|z|²` of the baseband analytic signal in `complex_buf` (its m
    /// points spanning a record of n samples at `fs`) and its mean (`real_buf` and `spec_buf`
    /// are the work space).
    pub(crate) fn squared_envelope_of_baseband(
        &mut self,
        n: usize,
        fs: f64,
        window: Window,
    ) -> Result<(AmplitudeSpectrum, f64)> {
        let mut z = std::mem::take(&mut self.complex_buf);
        self.complex_inverse_in_place(&mut z);
        let m = z.len();
        let mut env = std::mem::take(&mut self.real_buf);
        env.clear();
        env.extend(z.iter().map(|c| c.norm_sqr()));
        self.complex_buf = z;
        let env_mean = env.iter().sum::<f64>() / m as f64;
        let win_sum = apply_window(window, &mut env, env_mean);
        self.forward_of(&mut env)?;
        self.real_buf = env;
        let rate = fs * m as f64 / n as f64;
        Ok((
            self.amplitude_of_spec_buf(rate, m, m, window, win_sum),
            env_mean,
        ))
    }

    /// The windowed squared envelope spectrum of the bins `lo..=hi` of the spectrum `bins` of n
    /// samples at `fs` (the windowed |z|² of the band on `band_envelope_len(hi − lo, window)`
    /// points, module docs) on the record's own axis
    /// (n/2 + 1 bins at `fs`): the numbers of the full-rate computation to round-off, and the
    /// bins above the decimated rate's Nyquist frequency (beyond the windowed envelope's band
    /// limit) exactly 0, where the full-rate computation holds round-off. Worth it when
    /// [`decimation_shortens`] says so.
    pub(crate) fn squared_envelope_at_band_rate(
        &mut self,
        bins: &[Complex64],
        n: usize,
        fs: f64,
        band_bins: (usize, usize),
        window: Window,
    ) -> Result<(AmplitudeSpectrum, f64)> {
        self.band_baseband(bins, n, band_bins, window);
        let (dec, env_mean) = self.squared_envelope_of_baseband(n, fs, window)?;
        Ok(Self::on_record_axis(dec, n, fs, window, env_mean))
    }

    /// A decimated squared envelope spectrum `dec` laid on the axis of the record (n samples at
    /// `fs`): its bins below its Nyquist bin, zeros above.
    pub(crate) fn on_record_axis(
        dec: AmplitudeSpectrum,
        n: usize,
        fs: f64,
        window: Window,
        env_mean: f64,
    ) -> (AmplitudeSpectrum, f64) {
        let mut amplitude = vec![0.0; n / 2 + 1];
        // The decimated bins below its Nyquist bin (which holds nothing: the band limit is below).
        let keep = dec.axis.n_fft.div_ceil(2).min(amplitude.len());
        amplitude[..keep].copy_from_slice(&dec.amplitude[..keep]);
        let spectrum = AmplitudeSpectrum {
            axis: FrequencyAxis {
                sample_rate_hz: fs,
                n_fft: n,
            },
            n_signal: n,
            window,
            amplitude,
        };
        (spectrum, env_mean)
    }
}

/// How much denser than its shortest exact rate [`SpectrumAnalyzer::band_squared_envelope`]
/// samples the squared envelope.
const ENVELOPE_OVERSAMPLING: usize = 4;

/// Length of the decimated squared envelope of a band `width_bins` wide under `window`: the
/// windowed |z|² reaches `width_bins` plus the window's `terms − 1` bins on each side, so a DFT
/// of `2·width_bins + 2·terms − 1` points (at least 3 more than twice the width) holds it
/// without aliasing; the next fast FFT length.
pub(crate) fn band_envelope_len(width_bins: usize, window: Window) -> usize {
    let spread = 2 * window.cosine_coefficients().len() - 1;
    transform_len_at_least(2 * width_bins + spread.max(3))
}

/// The length ≥ `n` of the cheapest FFT for a length free to grow: the next power of two when
/// it is at most 5 % longer than the next 5-smooth length (rustfft's radix-2 kernels are about
/// 15 % faster per point than its mixed-radix ones: 36 against 42 ms for complex FFTs of 2^21
/// and 2 025 000 points here), else the next 5-smooth length.
fn transform_len_at_least(n: usize) -> usize {
    let smooth = next_fast_len(n);
    let pow2 = n.checked_next_power_of_two().unwrap_or(smooth);
    if (pow2 as f64) <= 1.05 * smooth as f64 {
        pow2
    } else {
        smooth
    }
}

/// Whether the squared envelope spectrum of the bins `lo..=hi` of a record of `n` samples is
/// computed on fewer points at the band's rate than at the record's (three transforms of the
/// decimated length m, one of them complex, against three real ones of n).
pub(crate) fn decimation_shortens(n: usize, (lo, hi): (usize, usize), window: Window) -> bool {
    band_envelope_len(hi - lo, window) < n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_signal(n: usize, fs: f64) -> Vec<f64> {
        // A 3 kHz carrier amplitude-modulated at 107 Hz and 33 Hz, plus a tone and a ramp.
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let tau = std::f64::consts::TAU;
                (1.0 + 0.6 * (tau * 107.0 * t).cos() + 0.2 * (tau * 33.0 * t).sin())
                    * (tau * 3000.0 * t).sin()
                    + 0.3 * (tau * 1234.5 * t).sin()
                    + 0.1 * ((i * 7919) % 101) as f64 / 101.0
            })
            .collect()
    }

    /// The band-rate squared envelope is the full-rate one at its own instants: the full-rate
    /// |z|² (of [`SpectrumAnalyzer::envelope`]), band limited, interpolated exactly by its DFT
    /// (a direct sum) at t_i = i·n/(m f_s), agrees to 1e-9 of its largest value.
    #[test]
    fn band_squared_envelope_is_the_full_rate_one_at_its_instants() {
        let fs = 12_000.0;
        for n in [6_000usize, 6_001] {
            let x = test_signal(n, fs);
            let band = Band::new(2750.0, 3250.0).unwrap();
            let mut an = SpectrumAnalyzer::new();
            let full: Vec<f64> = an
                .envelope(&x, fs, Some(&band))
                .unwrap()
                .iter()
                .map(|v| v * v)
                .collect();
            let (dec, rate) = an.band_squared_envelope(&x, fs, &band).unwrap();
            let m = dec.len();
            assert!(
                (rate - fs * m as f64 / n as f64).abs() < 1e-9 && m < n / 2,
                "{m}"
            );
            // The DFT of the full-rate |z|² up to the band's width (500 Hz = 250 bins).
            let tau = std::f64::consts::TAU;
            let width = 260;
            let coef: Vec<Complex64> = (0..=width)
                .map(|k| {
                    full.iter()
                        .enumerate()
                        .map(|(j, &e)| {
                            let (sn, cs) = (-tau * (k * j % n) as f64 / n as f64).sin_cos();
                            Complex64::new(cs, sn) * e
                        })
                        .sum::<Complex64>()
                        / n as f64
                })
                .collect();
            let top = full.iter().fold(0.0f64, |a, &b| a.max(b));
            for i in [0, 1, m / 3, m / 2 + 1, m - 1] {
                let t = i as f64 * n as f64 / m as f64; // in full-rate samples
                let v: f64 = coef
                    .iter()
                    .enumerate()
                    .map(|(k, c)| {
                        let w = if k == 0 { 1.0 } else { 2.0 };
                        let (sn, cs) = (tau * k as f64 * t / n as f64).sin_cos();
                        w * (c * Complex64::new(cs, sn)).re
                    })
                    .sum();
                assert!(
                    (v - dec[i]).abs() < 1e-9 * top,
                    "n {n}, i {i}: {v} vs {}",
                    dec[i]
                );
            }
        }
    }

    /// The decimated squared band envelope equals the full-rate one of `envelope_spectrum` bin
    /// for bin up to the band width (to 1e-9 of the largest line), for odd and even record
    /// lengths, Hann and rectangular windows.
    #[test]
    fn band_envelope_matches_the_full_rate_envelope() {
        let fs = 12_000.0;
        for n in [12_000usize, 12_001] {
            let x = test_signal(n, fs);
            let mut an = SpectrumAnalyzer::new();
            let rs = an.record_spectrum(&x, fs).unwrap();
            for (band, window) in [
                (Band::new(2250.0, 3750.0).unwrap(), Window::Hann),
                (Band::new(2500.0, 3250.0).unwrap(), Window::Hann),
                (Band::new(1000.0, 4000.0).unwrap(), Window::Rectangular),
            ] {
                let fast = an
                    .band_squared_envelope_spectrum(&rs, &band, window)
                    .unwrap();
                let opts = EnvelopeOptions {
                    band: Some(band),
                    squared: true,
                    window,
                    n_fft: None,
                };
                let full = an.envelope_spectrum(&x, fs, &opts).unwrap();
                let (a, b) = (&fast.spectrum, &full.spectrum);
                assert_eq!(a.axis.bin_width_hz(), b.axis.bin_width_hz());
                assert!((a.resolution_hz() - b.resolution_hz()).abs() < 1e-12);
                let top = b.amplitude.iter().cloned().fold(0.0, f64::max);
                let upto = b.axis.nearest_bin(band.bandwidth_hz());
                assert!(a.amplitude.len() > upto, "{} <= {upto}", a.amplitude.len());
                for k in 0..=upto {
                    let d = (a.amplitude[k] - b.amplitude[k]).abs();
                    assert!(
                        d <= 1e-9 * top,
                        "n {n} bin {k}: {} vs {}",
                        a.amplitude[k],
                        b.amplitude[k]
                    );
                }
                assert!(
                    (fast.envelope_mean - full.envelope_mean).abs()
                        <= 1e-12 * full.envelope_mean.abs().max(1.0)
                );
            }
        }
    }

    /// The squared envelope spectrum in a band, which `envelope_spectrum` (and its memory-lean
    /// forms, bit for bit) computes at the band's rate, agrees with the full-rate computation
    /// (the same options with an explicit `n_fft = n`) to 1e-12 of its largest line on every bin,
    /// for every window, odd and even lengths, bands holding DC or the Nyquist frequency; above
    /// the decimated rate's Nyquist frequency it is exactly 0.
    #[test]
    fn envelope_spectrum_at_the_band_rate_matches_the_full_rate_one() {
        let fs = 12_000.0;
        let windows = [
            Window::Hann,
            Window::Rectangular,
            Window::FlatTop,
            Window::BlackmanHarris,
        ];
        for n in [12_000usize, 12_001] {
            let x = test_signal(n, fs);
            for (lo, hi) in [
                (0.0, 1500.0),
                (2250.0, 3750.0),
                (4000.0, 6000.0),
                (10.0, 60.0),
            ] {
                let band = Band::new(lo, hi).unwrap();
                for window in windows {
                    let mut opts = EnvelopeOptions {
                        band: Some(band),
                        squared: true,
                        window,
                        n_fft: None,
                    };
                    let mut an = SpectrumAnalyzer::new();
                    let fast = an.envelope_spectrum(&x, fs, &opts).unwrap();
                    let lean = an.envelope_spectrum_of(x.clone(), fs, &opts).unwrap();
                    let (_, both) = an
                        .envelope_and_spectrum_of(x.clone(), fs, &band, &opts)
                        .unwrap();
                    assert_eq!(fast, lean);
                    assert_eq!(fast, both);
                    opts.n_fft = Some(n);
                    let full = an.envelope_spectrum(&x, fs, &opts).unwrap();
                    let (a, b) = (&fast.spectrum, &full.spectrum);
                    assert_eq!(
                        (a.axis, a.n_signal, a.window),
                        (b.axis, b.n_signal, b.window)
                    );
                    assert_eq!(a.amplitude.len(), b.amplitude.len());
                    let top = b.amplitude.iter().cloned().fold(0.0, f64::max);
                    for (k, (u, v)) in a.amplitude.iter().zip(&b.amplitude).enumerate() {
                        assert!(
                            (u - v).abs() <= 1e-12 * top,
                            "n {n} {band:?} {window:?} bin {k}: {u} vs {v}"
                        );
                    }
                    let mean = full.envelope_mean;
                    assert!((fast.envelope_mean - mean).abs() <= 1e-12 * mean.abs());
                    let (l, h) = an.band_bins(n, fs, &band).unwrap();
                    let m = band_envelope_len(h - l, window);
                    if m < n {
                        assert!(a.amplitude[m.div_ceil(2)..].iter().all(|&v| v == 0.0));
                    }
                }
            }
        }
    }

    /// The pre-whitened record spectrum is the spectrum of `cepstrum_prewhiten(x)`.
    #[test]
    fn prewhitened_spectrum_is_the_spectrum_of_the_prewhitened_record() {
        let fs = 12_000.0;
        let x = test_signal(6000, fs);
        let mut an = SpectrumAnalyzer::new();
        let pw = an.cepstrum_prewhiten(&x).unwrap();
        let direct = an.record_spectrum(&pw, fs).unwrap();
        let derived = an.record_spectrum(&x, fs).unwrap().prewhitened();
        for (a, b) in direct.bins.iter().zip(&derived.bins) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn transform_len_prefers_a_power_of_two_within_5_percent() {
        assert_eq!(transform_len_at_least(2_000_003), 2_097_152);
        assert_eq!(transform_len_at_least(1_500_000), 1_500_000);
        assert_eq!(transform_len_at_least(1000), 1024);
        assert_eq!(transform_len_at_least(1025), 1080);
        for n in 1..5000 {
            let m = transform_len_at_least(n);
            assert!(m >= n && m <= next_fast_len(n) * 21 / 20, "{n} -> {m}");
        }
    }

    #[test]
    fn next_fast_len_is_the_next_5_smooth_number() {
        assert_eq!(next_fast_len(0), 1);
        assert_eq!(next_fast_len(7), 8);
        assert_eq!(next_fast_len(121), 125);
        assert_eq!(next_fast_len(1001), 1024);
        assert_eq!(next_fast_len(4001), 4050);
    }
}
