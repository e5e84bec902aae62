//! Cepstrum pre-whitening: the signal with every spectral magnitude set to one.
//!
//! Cepstrum pre-whitening (CPW; Sawalhi & Randall 2011, "Signal pre-whitening using cepstrum
//! editing (liftering) to enhance fault detection in rolling element bearings", Proc. 24th
//! COMADEM; Borghesani, Pennacchi, Randall, Sawalhi, Ricci 2013, "Application of cepstrum
//! pre-whitening for the diagnosis of bearing faults under variable speed conditions", MSSP 36,
//! 370–384) sets the real cepstrum to zero at every quefrency but zero, which is the same as
//!
//! `x_w = IDFT( X_k / |X_k| )`,
//!
//! keeping the phase of every bin and discarding its magnitude. Discrete lines (shaft and gear
//! harmonics, mains) and the resonances of the transmission path are flattened alike, so that
//! the impulsive part of a bearing signal dominates the envelope. The result is dimensionless;
//! scaling `x` by any non-zero constant does not change it. DC (and Nyquist for even n) are set to
//! zero, so the result has zero mean; bins with `|X_k| = 0` stay zero.

use crate::error::{check_signal, Result};
use crate::spectrum::SpectrumAnalyzer;
use realfft::num_complex::Complex64;

impl SpectrumAnalyzer {
    /// The cepstrum-pre-whitened signal of `x` (see the module docs), same length as `x`,
    /// normalised to unit RMS over the kept bins.
    pub fn cepstrum_prewhiten(&mut self, x: &[f64]) -> Result<Vec<f64>> {
        check_signal("signal", x, 2)?;
        let mut out = x.to_vec();
        self.cepstrum_prewhiten_in_place(&mut out)?;
        Ok(out)
    }

    /// [`Self::cepstrum_prewhiten`] in place: `x` is replaced by its pre-whitened signal (the
    /// same bits). Memory besides `x`: its spectrum (n/2 + 1 complex, about the bytes of `x`),
    /// kept in the analyzer for reuse, and the FFT's scratch.
    pub fn cepstrum_prewhiten_in_place(&mut self, x: &mut [f64]) -> Result<()> {
        check_signal("signal", x, 2)?;
        let n = x.len();
        self.forward_of(x)?;
        let mut spec = std::mem::take(&mut self.spec_buf);
        let bins = n / 2 + 1;
        for c in spec.iter_mut() {
            *c = unit_phasor(*c);
        }
        spec[0] = Complex64::new(0.0, 0.0);
        if n.is_multiple_of(2) {
            spec[bins - 1] = Complex64::new(0.0, 0.0);
        }
        // Parseval: Σ|x|² = (1/n) Σ_full |X|²; with |X_k| = 1 on the kept bins the mean square is
        // 2·kept / n² (each single-sided bin stands for two), so scale to unit RMS.
        let kept = spec.iter().filter(|c| c.norm_sqr() > 0.0).count();
        let r = self.inverse_of(&mut spec, x);
        self.spec_buf = spec;
        r?;
        if kept > 0 {
            let scale = 1.0 / (2.0 * kept as f64).sqrt();
            x.iter_mut().for_each(|v| *v *= scale);
        }
        Ok(())
    }
}

fn unit_phasor(c: Complex64) -> Complex64 {
    let m = c.norm();
    if m > 0.0 && m.is_finite() {
        c / m
    } else {
        Complex64::new(0.0, 0.0)
    }
}

/// [`SpectrumAnalyzer::cepstrum_prewhiten`] with a temporary analyzer.
pub fn cepstrum_prewhiten(x: &[f64]) -> Result<Vec<f64>> {
    crate::spectrum::with_thread_analyzer(|a| a.cepstrum_prewhiten(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rms(x: &[f64]) -> f64 {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn flattens_the_magnitude_and_keeps_the_phase() {
        // Two tones 1000:1 in amplitude on exact bins: after CPW both have the same amplitude
        // and their phases are kept.
        let n = 1000;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                1000.0 * (2.0 * PI * 50.0 * t + 0.3).cos() + (2.0 * PI * 120.0 * t - 1.1).cos()
            })
            .collect();
        let w = cepstrum_prewhiten(&x).unwrap();
        let mut an = SpectrumAnalyzer::new();
        let spec = an.fft(&w).unwrap();
        let a50 = spec[50].norm();
        let a120 = spec[120].norm();
        assert!((a50 / a120 - 1.0).abs() < 1e-9, "{a50} {a120}");
        assert!((spec[50].arg() - 0.3).abs() < 1e-9);
        assert!((spec[120].arg() + 1.1).abs() < 1e-9);
        // Only two bins kept: unit RMS.
        assert!((rms(&w) - 1.0).abs() < 1e-9, "{}", rms(&w));
    }

    #[test]
    fn scale_invariant_and_unit_rms_for_noise() {
        let mut s = 12345u64;
        let x: Vec<f64> = (0..4097)
            .map(|_| bearing_testkit::lcg_uniform(&mut s))
            .collect();
        let a = cepstrum_prewhiten(&x).unwrap();
        let y: Vec<f64> = x.iter().map(|v| -37.5 * v).collect();
        let b = cepstrum_prewhiten(&y).unwrap();
        for (p, q) in a.iter().zip(&b) {
            assert!((p + q).abs() < 1e-12);
        }
        assert!((rms(&a) - 1.0).abs() < 1e-9);
    }
}
