//! The squared envelope spectrum of a band normalised by its spread under random phases: a test
//! statistic for periodic modulation that the record's own discrete lines cannot fake.
//!
//! At a modulation frequency of m bins, the (unwindowed) squared envelope spectrum of the band of
//! DFT bins `Z_k` is `S(m) = Σ_k Z_{k+m} Z̄_k` (module [`crate::band_envelope`]): a sum of products
//! of bins m apart. If the phases of the bins were independent and uniform — noise of any
//! spectrum, tones of any amplitudes whose phases are not locked to each other — S(m) would be a
//! sum of independent random phasors of lengths `|Z_{k+m}| |Z_k|`, with mean 0 and
//! `E|S(m)|² = W(m) = Σ_k |Z_{k+m}|² |Z_k|²`, and for many comparable terms approximately
//! complex Gaussian, so that `c(m) = |S(m)|² / W(m)` is a standard exponential
//! (P(c > x) = e^{−x}). This is the phase-randomisation null of surrogate-data tests (Theiler,
//! Eubank, Longtin, Galdrikian, Farmer, Physica D 58 (1992) 77–94) applied to the squared
//! envelope, and `c(m)` is the band-integrated squared cyclic coherence of the band up to its
//! normalisation (Antoni, MSSP 21 (2007) 597–630; Antoni, Xin, Hamzaoui, MSSP 92 (2017) 248–277).
//! Phase-locked bins raise it: an impulse train, periodic or not, locks its harmonics' phases to
//! its impact times, and a cyclostationary (slipping) train correlates bins m apart across the
//! band. A comb of independent tones, or the beat of two unrelated lines, does not: in the plain
//! squared envelope spectrum their difference lines stand far above the floor, here they are as
//! likely as any bin. With unit-magnitude bins (a cepstrum-pre-whitened record) `c(m)` is the
//! pre-whitened squared envelope spectrum over its own mean.
//!
//! [`SpectrumAnalyzer::band_envelope_coherence`] returns `√c(m)` as an [`AmplitudeSpectrum`] on
//! the record's bin width (rectangular window: bins m are the lags), so that a peak's power over
//! the median of its neighbours follows the same exponential law as a squared-envelope bin.
//!
//! ```
//! use bearing_signal::{Band, SpectrumAnalyzer};
//! let fs = 12_000.0;
//! // Impacts every 1/107 s exciting a broad 3 kHz resonance (decay 3000 /s: some twenty lines
//! // of the comb carry its power), in noise: strictly periodic, as a defect on balls that do
//! // not slip.
//! let n = 24_000;
//! let mut seed = 7u64;
//! let mut noise = || { seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
//!                      ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5 };
//! let x: Vec<f64> = (0..n).map(|i| {
//!     let t = i as f64 / fs;
//!     let tau = t % (1.0 / 107.0);
//!     (-3000.0 * tau).exp() * (2.0 * std::f64::consts::PI * 3000.0 * tau).sin() + 0.4 * noise()
//! }).collect();
//! let mut a = SpectrumAnalyzer::new();
//! let spectrum = a.record_spectrum(&x, fs)?;
//! let c = a.band_envelope_coherence(&spectrum, &Band { low_hz: 2000.0, high_hz: 4000.0 })?;
//! let bin = (107.0 / c.axis.bin_width_hz()).round() as usize;
//! // At most the effective number of lines; noise exceeds 12 in a bin with probability e^-12.
//! assert!(c.amplitude[bin].powi(2) > 12.0, "{}", c.amplitude[bin].powi(2));
//! # Ok::<(), bearing_signal::SignalError>(())
//! ```

use crate::band_envelope::RecordSpectrum;
use crate::envelope::Band;
use crate::error::Result;
use crate::spectrum::{AmplitudeSpectrum, FrequencyAxis, SpectrumAnalyzer};
use crate::window::Window;
use crate::Complex64;

impl SpectrumAnalyzer {
    /// `√(|S(m)|² / W(m))` of the module docs for the band `band` of the record of `spectrum`,
    /// for every lag m from 0 to the band's width (0 where no bins are m apart), on a frequency
    /// axis of the record's bin width.
    ///
    /// # Errors
    /// A band outside the record's range or holding no DFT bin.
    pub fn band_envelope_coherence(
        &mut self,
        spectrum: &RecordSpectrum,
        band: &Band,
    ) -> Result<AmplitudeSpectrum> {
        let n = spectrum.samples;
        let fs = spectrum.sample_rate_hz;
        let (lo, hi) = self.band_bins(n, fs, band)?;
        let band_bins = &spectrum.bins[lo..=hi];
        // Lags 0..width fit without wrapping on L ≥ 2·(width + 1) points.
        let len = crate::band_envelope::next_fast_len(2 * band_bins.len());
        let s = self.lag_products(band_bins.iter().copied(), len)?;
        let w = self.lag_products(band_bins.iter().map(|z| z.norm_sqr().into()), len)?;
        let amplitude: Vec<f64> = s
            .iter()
            .zip(&w)
            .enumerate()
            .map(|(m, (s, w))| {
                let w = w.re;
                if m == 0 || m >= band_bins.len() || w.is_nan() || w <= 0.0 {
                    0.0
                } else {
                    (s.norm_sqr() / w).sqrt()
                }
            })
            .collect();
        Ok(AmplitudeSpectrum {
            axis: FrequencyAxis {
                sample_rate_hz: fs * len as f64 / n as f64,
                n_fft: len,
            },
            n_signal: len,
            window: Window::Rectangular,
            amplitude,
        })
    }

    /// `Σ_k a_{k+m} ā_k` for m = 0..=len/2 (the sequence `a` zero beyond its end; `len` at
    /// least twice its length, so nothing wraps): the DFT of `|ifft_len(a)|²` over len.
    pub(crate) fn lag_products(
        &mut self,
        a: impl Iterator<Item = Complex64>,
        len: usize,
    ) -> Result<Vec<Complex64>> {
        let mut z = std::mem::take(&mut self.complex_buf);
        z.clear();
        z.extend(a);
        z.resize(len, Complex64::new(0.0, 0.0));
        self.complex_inverse_in_place(&mut z);
        let mut power = std::mem::take(&mut self.real_buf);
        power.clear();
        power.extend(z.iter().map(|c| c.norm_sqr() / len as f64));
        self.complex_buf = z;
        self.forward_of(&mut power)?;
        self.real_buf = power;
        Ok(self.spec_buf.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bearing_testkit::lcg_uniform;
    use std::f64::consts::PI;

    fn gaussian(seed: &mut u64) -> f64 {
        // Box–Muller.
        let (u, v) = (lcg_uniform(seed).max(1e-300), lcg_uniform(seed));
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }

    fn coherence(x: &[f64], fs: f64, band: Band) -> AmplitudeSpectrum {
        let mut a = SpectrumAnalyzer::new();
        let spectrum = a.record_spectrum(x, fs).unwrap();
        a.band_envelope_coherence(&spectrum, &band).unwrap()
    }

    /// The FFT form against the O(N²) sums of the module docs.
    #[test]
    fn lag_products_match_the_direct_sums() {
        let mut seed = 3;
        let x: Vec<f64> = (0..1000).map(|_| gaussian(&mut seed)).collect();
        let fs = 1000.0;
        let band = Band {
            low_hz: 100.0,
            high_hz: 180.0,
        };
        let c = coherence(&x, fs, band);
        let mut a = SpectrumAnalyzer::new();
        let spectrum = a.record_spectrum(&x, fs).unwrap();
        let z = &spectrum.bins[100..=180];
        for m in [1, 2, 17, 80] {
            let s: Complex64 = (0..z.len() - m).map(|k| z[k + m] * z[k].conj()).sum();
            let w: f64 = (0..z.len() - m)
                .map(|k| z[k + m].norm_sqr() * z[k].norm_sqr())
                .sum();
            let want = (s.norm_sqr() / w).sqrt();
            assert!((c.amplitude[m] - want).abs() < 1e-9 * want, "m {m}");
        }
        assert!((c.axis.bin_width_hz() - 1.0).abs() < 1e-12);
        assert_eq!(c.amplitude[0], 0.0);
        assert_eq!(c.amplitude[81], 0.0);
    }

    /// Under noise the statistic is a standard exponential: mean 1, P(c > 4) = e^-4.
    #[test]
    fn noise_gives_a_standard_exponential() {
        let (fs, n) = (8000.0, 40_000);
        let (mut sum, mut over, mut count) = (0.0, 0usize, 0usize);
        for trial in 0..4 {
            let mut seed = 11 + trial;
            let x: Vec<f64> = (0..n).map(|_| gaussian(&mut seed)).collect();
            let c = coherence(
                &x,
                fs,
                Band {
                    low_hz: 1000.0,
                    high_hz: 2000.0,
                },
            );
            // Lags up to a fifth of the band: thousands of products each.
            for a in &c.amplitude[1..c.amplitude.len() / 4] {
                let v = a * a;
                sum += v;
                over += usize::from(v > 4.0);
                count += 1;
            }
        }
        let mean = sum / count as f64;
        let tail = over as f64 / count as f64;
        // Standard errors: 1/√count of the mean, √(e^4/count) relative of the tail.
        assert!((mean - 1.0).abs() < 0.04, "mean {mean} over {count}");
        assert!((tail / (-4.0f64).exp() - 1.0).abs() < 0.25, "tail {tail}");
    }

    /// Tones 107 Hz apart with unrelated phases beat at 107 Hz: the plain squared envelope
    /// spectrum shows the line 10× over its floor, the coherence does not; the same tones
    /// phase-locked (an impulse train's harmonics) stand out in both.
    #[test]
    fn unlocked_tones_do_not_raise_it_locked_ones_do() {
        let (fs, n, f0) = (12_000.0, 24_000, 107.0);
        let band = Band {
            low_hz: 2000.0,
            high_hz: 3500.0,
        };
        let record = |locked: bool, seed: &mut u64| -> Vec<f64> {
            let phases: Vec<f64> = (19..33)
                .map(|_| {
                    if locked {
                        0.0
                    } else {
                        2.0 * PI * lcg_uniform(seed)
                    }
                })
                .collect();
            (0..n)
                .map(|i| {
                    let t = i as f64 / fs;
                    let tones: f64 = (19..33)
                        .zip(&phases)
                        .map(|(k, p)| 30.0 * (2.0 * PI * k as f64 * f0 * t + p).cos())
                        .sum();
                    tones + gaussian(seed)
                })
                .collect()
        };
        let bin = (f0 * n as f64 / fs).round() as usize;
        let mut unlocked_max = 0.0f64;
        for trial in 0..5 {
            let mut seed = 100 + trial;
            let x = record(false, &mut seed);
            let c = coherence(&x, fs, band);
            unlocked_max = unlocked_max.max(c.amplitude[bin].powi(2));
            let ses = SpectrumAnalyzer::new()
                .envelope_spectrum(
                    &x,
                    fs,
                    &crate::EnvelopeOptions {
                        band: Some(band),
                        squared: true,
                        ..Default::default()
                    },
                )
                .unwrap()
                .spectrum;
            let floor = {
                let mut v: Vec<f64> = ses.amplitude[bin - 60..bin - 10].to_vec();
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            assert!(
                ses.amplitude[bin] > 10.0 * floor,
                "plain SES line {} floor {floor} bin width {}",
                ses.amplitude[bin],
                ses.axis.bin_width_hz()
            );
        }
        // Five draws of a standard exponential stay below 12 with probability 1 - 3e-5.
        assert!(unlocked_max < 12.0, "{unlocked_max}");
        let mut seed = 1;
        let c = coherence(&record(true, &mut seed), fs, band);
        assert!(
            c.amplitude[bin].powi(2) > 10.0,
            "{}",
            c.amplitude[bin].powi(2)
        );
    }
}
