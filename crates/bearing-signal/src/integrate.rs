//! Band-limited levels and integration in the frequency domain: the RMS of a record's content in a
//! band, of the record itself or of its time integral (acceleration → velocity), and the
//! band-limited integral as a signal.
//!
//! With the unnormalised DFT `X_k = Σ_n x_n e^{-j2πkn/N}` of the N-sample record (rectangular
//! window: a band level is a power, which the rectangular window keeps exactly by Parseval's
//! theorem), the mean square of the content in the band `[f_lo, f_hi]` is
//!
//! ```text
//! ms = (1/N²) Σ_{k: f_lo ≤ f_k ≤ f_hi} w_k |X_k|² / (2π f_k)^(2p),   f_k = k f_s / N,
//! ```
//!
//! with `w_k = 2` for 0 < k < N/2 (the two sides of the spectrum) and 1 at DC and at the Nyquist
//! bin, and `p = 1` when the record is integrated once (the integral of `e^{j2πft}` is
//! `e^{j2πft} / (j2πf)`), `p = 0` otherwise. The band-limited integral is the inverse DFT of
//! `X_k / (j2π f_k)` on the band's bins and 0 elsewhere (DC and the out-of-band content removed,
//! so it has no drift). This is the "FFT integration" of vibration practice (e.g. Brandt,
//! *Noise and Vibration Analysis*, Wiley 2011, §3.5 and §9.3); the band edges act as ideal
//! (brick-wall) filters, where a hardware meter has filters of finite slope, so lines within a
//! bin or two of an edge are counted whole or not at all.
//!
//! Leakage: a line between bins spreads over its neighbours; a band level gathers it back as
//! long as the line lies a few bins inside the band. Records should hold many periods of the
//! lowest frequency of interest.
//!
//! ```
//! use bearing_signal::{band_rms, Band, Integration};
//! use std::f64::consts::PI;
//! // 50 Hz acceleration of amplitude 1 m/s² plus 3 kHz outside the band: velocity amplitude
//! // 1/(2π·50) m/s, RMS that / √2.
//! let fs = 12_000.0;
//! let a: Vec<f64> = (0..12_000)
//!     .map(|i| {
//!         let t = i as f64 / fs;
//!         (2.0 * PI * 50.0 * t).sin() + 5.0 * (2.0 * PI * 3000.0 * t).sin()
//!     })
//!     .collect();
//! let v = band_rms(&a, fs, &Band::new(10.0, 1000.0)?, Integration::Once)?;
//! let expected = 1.0 / (2.0 * PI * 50.0) / 2f64.sqrt();
//! assert!((v - expected).abs() < 1e-12 * expected);
//! # Ok::<(), bearing_signal::SignalError>(())
//! ```

use crate::envelope::Band;
use crate::error::{check_positive, check_signal, Result, SignalError};
use crate::spectrum::SpectrumAnalyzer;
use crate::Complex64;

/// How a band level treats the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integration {
    /// The record as it is (a velocity record's velocity level).
    None,
    /// The record integrated once in time (an acceleration record's velocity level).
    Once,
}

/// The DFT bins of `band` in a record of `n` samples at `fs`: `f_lo ≤ k fs / n ≤ f_hi`.
fn band_bins(n: usize, fs: f64, band: &Band) -> std::ops::RangeInclusive<usize> {
    let df = fs / n as f64;
    let lo = (band.low_hz / df).ceil().max(0.0) as usize;
    let hi = ((band.high_hz / df).floor() as usize).min(n / 2);
    lo..=hi
}

/// Checks the record, the rate and the band, and that the band holds at least one bin.
fn check_band(x: &[f64], fs: f64, band: &Band, integration: Integration) -> Result<()> {
    check_signal("signal", x, 2)?;
    check_positive("sample_rate_hz", fs)?;
    band.check(fs)?;
    if integration == Integration::Once && band.low_hz <= 0.0 {
        return Err(SignalError::InvalidParameter {
            field: "band.low_hz",
            value: band.low_hz,
            reason: "must be > 0 Hz to integrate (the integral of DC is unbounded)",
        });
    }
    let bins = band_bins(x.len(), fs, band);
    if bins.is_empty() {
        return Err(SignalError::InvalidParameter {
            field: "band",
            value: band.high_hz - band.low_hz,
            reason: "holds no frequency bin of this record (the record is too short for the band)",
        });
    }
    Ok(())
}

/// The factor that turns bin `k` of the record into bin `k` of the result (1, or 1/(j2πf_k)).
fn factor(k: usize, df: f64, integration: Integration) -> Complex64 {
    match integration {
        Integration::None => Complex64::new(1.0, 0.0),
        Integration::Once => {
            Complex64::new(0.0, -1.0 / (2.0 * std::f64::consts::PI * k as f64 * df))
        }
    }
}

/// RMS of the content of `x` (sampled at `sample_rate_hz`) in `band`, of the record itself or of
/// its time integral (module docs: Parseval over the DFT bins of the band; units of the signal,
/// or of the signal times seconds when integrated). The sum runs in bin order, so the result is
/// the same bits on every run.
///
/// Errors: a record shorter than 2 samples or not finite, a rate that is not positive, a band
/// above Nyquist, a band holding no bin, or `Integration::Once` with a band starting at 0 Hz.
pub fn band_rms(
    x: &[f64],
    sample_rate_hz: f64,
    band: &Band,
    integration: Integration,
) -> Result<f64> {
    check_band(x, sample_rate_hz, band, integration)?;
    let n = x.len();
    let spec = crate::spectrum::with_thread_analyzer(|a| a.fft(x))?;
    let df = sample_rate_hz / n as f64;
    let mut sum = 0.0;
    for k in band_bins(n, sample_rate_hz, band) {
        let w = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
        sum += w * (spec[k] * factor(k, df, integration)).norm_sqr();
    }
    Ok(sum.sqrt() / n as f64)
}

/// The content of `x` in `band` as a signal of the same length: the record band-passed by an
/// ideal filter, or its band-limited time integral (an acceleration record's velocity), by the
/// DFT (module docs). Errors as [`band_rms`].
pub fn band_limited(
    x: &[f64],
    sample_rate_hz: f64,
    band: &Band,
    integration: Integration,
) -> Result<Vec<f64>> {
    check_band(x, sample_rate_hz, band, integration)?;
    let n = x.len();
    let mut analyzer = SpectrumAnalyzer::new();
    let spec = analyzer.fft(x)?;
    let df = sample_rate_hz / n as f64;
    let bins = band_bins(n, sample_rate_hz, band);
    let mut filtered: Vec<Complex64> = (0..=n / 2)
        .map(|k| {
            if bins.contains(&k) {
                spec[k] * factor(k, df, integration) / n as f64
            } else {
                Complex64::new(0.0, 0.0)
            }
        })
        .collect();
    let mut out = vec![0.0; n];
    analyzer.inverse_of(&mut filtered, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn tone(n: usize, fs: f64, f: f64, a: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| a * (2.0 * PI * f * i as f64 / fs + phase).cos())
            .collect()
    }

    /// The integral of a cos(2πft) is a sin(2πft)/(2πf): compared sample by sample, and its RMS
    /// with a/(2πf√2); content outside the band is gone.
    #[test]
    fn integrating_a_tone_gives_its_known_velocity() {
        let (n, fs) = (4800, 4800.0);
        let mut a = tone(n, fs, 40.0, 2.0, 0.3);
        for (x, y) in a.iter_mut().zip(tone(n, fs, 1500.0, 7.0, 0.0)) {
            *x += y + 0.25; // an offset and a line above the band
        }
        let band = Band::new(10.0, 1000.0).unwrap();
        let v = band_limited(&a, fs, &band, Integration::Once).unwrap();
        let w = 2.0 * PI * 40.0;
        for (i, vi) in v.iter().enumerate() {
            let t = i as f64 / fs;
            let truth = 2.0 / w * (w * t + 0.3).sin();
            assert!((vi - truth).abs() < 1e-12, "sample {i}: {vi} vs {truth}");
        }
        let rms = band_rms(&a, fs, &band, Integration::Once).unwrap();
        let truth = 2.0 / w / 2f64.sqrt();
        assert!((rms - truth).abs() < 1e-13, "{rms} vs {truth}");
        let direct = (v.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
        assert!((rms - direct).abs() < 1e-13);
    }

    /// Without integration the band RMS of two tones in the band is √(a²/2 + b²/2), and the
    /// Nyquist bin counts once.
    #[test]
    fn band_rms_of_tones_and_the_nyquist_bin() {
        let (n, fs) = (1000, 1000.0);
        let mut x = tone(n, fs, 100.0, 3.0, 0.0);
        for (xi, y) in x.iter_mut().zip(tone(n, fs, 200.0, 4.0, 1.0)) {
            *xi += y;
        }
        let b = Band::new(50.0, 250.0).unwrap();
        let r = band_rms(&x, fs, &b, Integration::None).unwrap();
        assert!((r - (4.5f64 + 8.0).sqrt()).abs() < 1e-12, "{r}");
        // Alternating ±1 is the Nyquist line: RMS 1.
        let alt: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let r = band_rms(
            &alt,
            fs,
            &Band::new(400.0, 500.0).unwrap(),
            Integration::None,
        )
        .unwrap();
        assert!((r - 1.0).abs() < 1e-12, "{r}");
    }

    #[test]
    fn bad_bands_are_refused_naming_the_field() {
        let x = tone(100, 1000.0, 100.0, 1.0, 0.0);
        let e = band_rms(
            &x,
            1000.0,
            &Band::new(0.0, 200.0).unwrap(),
            Integration::Once,
        );
        assert!(matches!(
            e,
            Err(SignalError::InvalidParameter {
                field: "band.low_hz",
                ..
            })
        ));
        let e = band_rms(&x, 1000.0, &Band::new(1.0, 5.0).unwrap(), Integration::None);
        assert!(matches!(
            e,
            Err(SignalError::InvalidParameter { field: "band", .. })
        ));
        let e = band_rms(
            &x,
            1000.0,
            &Band::new(10.0, 900.0).unwrap(),
            Integration::None,
        );
        assert!(matches!(e, Err(SignalError::AboveNyquist { .. })), "{e:?}");
    }
}
