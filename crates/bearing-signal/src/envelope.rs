//! Analytic signal, Hilbert envelope and envelope spectra.
//!
//! The analytic signal is computed by FFT for any length n (Marple 1999, "Computing the
//! discrete-time analytic signal via FFT", IEEE Trans. Signal Process. 47(9); the same convention
//! as `scipy.signal.hilbert`): `Z_k = X_k · h_k` with h_0 = 1, h_k = 2 for 0 < k < n/2,
//! h_{n/2} = 1 (even n), h_k = 0 for negative frequencies. It is evaluated with two real inverse
//! FFTs: Re z = x (or the band-passed x) and Im z = H{x}, whose spectrum is `−j·sgn(k)·X_k`
//! (zero at DC and Nyquist).
//!
//! Demodulation band: an optional [`Band`] applies an ideal, zero-phase FFT-domain band-pass
//! before the Hilbert transform (bins with `low_hz ≤ f ≤ high_hz` kept with gain 1, all others
//! set to 0). Its response is a brick wall on the record's own DFT grid: exactly 1 in the band,
//! exactly 0 outside, no phase shift; the price is time-domain ringing (Gibbs) at the record
//! edges, which the Hann window of the envelope spectrum suppresses.
//!
//! Envelope spectrum (model.md §7): a = x − mean(x); e = |z| (or e = |z|² for the squared
//! envelope); e − mean(e); single-sided amplitude spectrum of e (window and zero padding as
//! configured, scaling of [`crate::spectrum`]). For an AM signal
//! `(1 + m cos 2πf_m t) cos 2πf_c t` the envelope spectrum shows `m` at f_m; the squared-envelope
//! spectrum shows `2m` at f_m and `m²/2` at 2f_m.

use crate::error::{
    check_frequency, check_sample_rate, check_signal, dft_length, Result, SignalError,
};
use crate::spectrum::{with_thread_analyzer, AmplitudeSpectrum, FrequencyAxis, SpectrumAnalyzer};
use crate::window::Window;
use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A frequency band `[low_hz, high_hz]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Lower edge, Hz (≥ 0).
    pub low_hz: f64,
    /// Upper edge, Hz (> low_hz, ≤ Nyquist of the record it is applied to).
    pub high_hz: f64,
}

impl Band {
    /// A band from its edges; errors unless `0 ≤ low_hz < high_hz` and both finite.
    pub fn new(low_hz: f64, high_hz: f64) -> Result<Self> {
        for (field, v) in [("band.low_hz", low_hz), ("band.high_hz", high_hz)] {
            if !v.is_finite() {
                return Err(SignalError::NonFinite {
                    field,
                    index: 0,
                    value: v,
                });
            }
        }
        if low_hz < 0.0 {
            return Err(SignalError::InvalidParameter {
                field: "band.low_hz",
                value: low_hz,
                reason: "must be >= 0 Hz",
            });
        }
        if high_hz <= low_hz {
            return Err(SignalError::InvalidParameter {
                field: "band.high_hz",
                value: high_hz,
                reason: "must be > band.low_hz",
            });
        }
        Ok(Self { low_hz, high_hz })
    }
    /// A band from its centre and width.
    pub fn centred(centre_hz: f64, bandwidth_hz: f64) -> Result<Self> {
        Self::new(
            centre_hz - 0.5 * bandwidth_hz,
            centre_hz + 0.5 * bandwidth_hz,
        )
    }
    /// Centre frequency, Hz.
    pub fn centre_hz(&self) -> f64 {
        0.5 * (self.low_hz + self.high_hz)
    }
    /// Width, Hz.
    pub fn bandwidth_hz(&self) -> f64 {
        self.high_hz - self.low_hz
    }
    /// Validates the band against a sample rate (edges ordered, high edge ≤ Nyquist).
    pub fn check(&self, sample_rate_hz: f64) -> Result<()> {
        Band::new(self.low_hz, self.high_hz)?;
        check_frequency("band.low_hz", self.low_hz, sample_rate_hz)?;
        check_frequency("band.high_hz", self.high_hz, sample_rate_hz)
    }
}

/// Options of [`SpectrumAnalyzer::envelope_spectrum`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeOptions {
    /// Demodulation band (ideal FFT-domain band-pass before the Hilbert transform); `None`: full band.
    pub band: Option<Band>,
    /// Squared envelope `|z|²` instead of `|z|`.
    pub squared: bool,
    /// Window of the envelope spectrum.
    pub window: Window,
    /// Zero-pad the envelope to this DFT length (≥ signal length); `None`: no padding.
    pub n_fft: Option<usize>,
}

impl Default for EnvelopeOptions {
    fn default() -> Self {
        Self {
            band: None,
            squared: false,
            window: Window::Hann,
            n_fft: None,
        }
    }
}

/// Envelope spectrum and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeSpectrum {
    /// Single-sided amplitude spectrum of the mean-removed envelope.
    pub spectrum: AmplitudeSpectrum,
    /// Options used.
    pub options: EnvelopeOptions,
    /// Mean of the envelope that was removed (units of the signal, squared if `squared`).
    pub envelope_mean: f64,
}

impl SpectrumAnalyzer {
    /// Computes `Im z` into `self.real_buf` and, when band-limited or `need_real`, `Re z` into
    /// `self.real_buf2` (both length n) from the signal `x`. With `remove_mean` the DC bin is
    /// zeroed, which is the same as subtracting the mean first. Without a band and without
    /// `need_real`, `Re z` is `x` (minus its mean) and is left to the caller.
    fn analytic_parts(
        &mut self,
        x: &[f64],
        remove_mean: bool,
        band_bins: Option<(usize, usize)>,
        need_real: bool,
    ) -> Result<()> {
        let n = x.len();
        self.real_buf.clear();
        self.real_buf.extend_from_slice(x);
        self.forward_in_place(n)?;
        let zero = Complex64::new(0.0, 0.0);
        if remove_mean {
            self.spec_buf[0] = zero;
        }
        let nb = n / 2 + 1;
        let inv_n = 1.0 / n as f64;
        let (lo, hi) = band_bins.unwrap_or((0, nb - 1));
        let in_band = |k: usize| k >= lo && k <= hi;
        // Real part.
        let mut re = std::mem::take(&mut self.real_buf2);
        if band_bins.is_some() {
            re.resize(n, 0.0);
            self.spec_buf2.clear();
            self.spec_buf2
                .extend(self.spec_buf[..nb].iter().enumerate().map(|(k, &c)| {
                    if in_band(k) {
                        c * inv_n
                    } else {
                        zero
                    }
                }));
            self.inverse_from_buf2(n, &mut re)?;
        } else if need_real {
            let mean = if remove_mean {
                x.iter().sum::<f64>() / n as f64
            } else {
                0.0
            };
            re.clear();
            re.extend(x.iter().map(|v| v - mean));
        }
        // Imaginary part: spectrum −j X_k for 0 < k < n/2, 0 at DC and Nyquist.
        self.spec_buf2.clear();
        self.spec_buf2
            .extend(self.spec_buf[..nb].iter().enumerate().map(|(k, &c)| {
                let nyq = n.is_multiple_of(2) && k == n / 2;
                if k == 0 || nyq || !in_band(k) {
                    zero
                } else {
                    Complex64::new(c.im, -c.re) * inv_n
                }
            }));
        let mut im = std::mem::take(&mut self.real_buf);
        im.resize(n, 0.0);
        let r = self.inverse_from_buf2(n, &mut im);
        self.real_buf = im;
        self.real_buf2 = re;
        r
    }

    pub(crate) fn band_bins(
        &self,
        n: usize,
        sample_rate_hz: f64,
        band: &Band,
    ) -> Result<(usize, usize)> {
        band.check(sample_rate_hz)?;
        let axis = FrequencyAxis {
            sample_rate_hz,
            n_fft: n,
        };
        let lo = axis.bin_of_hz(band.low_hz).ceil() as usize;
        let hi = (axis.bin_of_hz(band.high_hz).floor() as usize).min(n / 2);
        if hi < lo {
            return Err(SignalError::InvalidParameter {
                field: "band",
                value: band.bandwidth_hz(),
                reason: "the band contains no DFT bin of this record (too narrow)",
            });
        }
        Ok((lo, hi))
    }

    /// Analytic signal `z = x + j H{x}` of any length (no mean removal; full band).
    pub fn analytic_signal(&mut self, x: &[f64]) -> Result<Vec<Complex64>> {
        check_signal("signal", x, 1)?;
        self.analytic_parts(x, false, None, true)?;
        Ok(self.analytic_from_parts())
    }

    /// `z = Re z + j Im z` from the parts [`Self::analytic_parts`] left in `real_buf2` and
    /// `real_buf`.
    fn analytic_from_parts(&self) -> Vec<Complex64> {
        self.real_buf2
            .iter()
            .zip(&self.real_buf)
            .map(|(&r, &i)| Complex64::new(r, i))
            .collect()
    }

    /// Analytic signal of `x` band-limited to `band` by the ideal FFT-domain band-pass.
    pub fn analytic_signal_in_band(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        band: &Band,
    ) -> Result<Vec<Complex64>> {
        check_signal("signal", x, 1)?;
        check_sample_rate(sample_rate_hz)?;
        let bins = self.band_bins(x.len(), sample_rate_hz, band)?;
        self.analytic_parts(x, false, Some(bins), true)?;
        Ok(self.analytic_from_parts())
    }

    /// Hilbert envelope `|z|` of `x` (no mean removal), optionally in a demodulation band.
    pub fn envelope(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        band: Option<&Band>,
    ) -> Result<Vec<f64>> {
        check_signal("signal", x, 1)?;
        check_sample_rate(sample_rate_hz)?;
        let bins = match band {
            Some(b) => Some(self.band_bins(x.len(), sample_rate_hz, b)?),
            None => None,
        };
        self.analytic_parts(x, false, bins, true)?;
        Ok(self
            .real_buf2
            .iter()
            .zip(&self.real_buf)
            .map(|(&r, &i)| r.hypot(i))
            .collect())
    }

    /// Envelope spectrum following model.md §7 (see the module docs).
    ///
    /// A squared envelope in a band with no zero padding is computed at the band's own rate
    /// ([`crate::band_envelope`]: one FFT of `x`, then two of about 2n·B/f_s points instead of
    /// three of n; the full-rate numbers to round-off, the bins above that rate's Nyquist
    /// frequency exactly 0). Otherwise memory besides `x`: a copy of it, its spectrum and a
    /// second spectrum, `Re z`, `Im z` and the window (from the process-wide cache), kept for
    /// reuse; [`Self::envelope_spectrum_of`] needs a third of that.
    pub fn envelope_spectrum(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        options: &EnvelopeOptions,
    ) -> Result<EnvelopeSpectrum> {
        check_signal("signal", x, 2)?;
        check_sample_rate(sample_rate_hz)?;
        let n = x.len();
        let n_fft = dft_length(options.n_fft, n)?;
        let bins = match &options.band {
            Some(b) => Some(self.band_bins(n, sample_rate_hz, b)?),
            None => None,
        };
        if let Some(b) = bins.filter(|&b| at_band_rate(options, n, b)) {
            self.real_buf.clear();
            self.real_buf.extend_from_slice(x);
            self.forward_in_place(n)?;
            return self.band_rate_envelope_spectrum(n, sample_rate_hz, b, options);
        }
        let banded = bins.is_some();
        self.analytic_parts(x, true, bins, false)?;
        // Envelope into real_buf (overwriting Im z), then its mean.
        let squared = options.squared;
        let mut env = std::mem::take(&mut self.real_buf);
        let finish = |e: &mut f64, r: f64| {
            let p = r * r + *e * *e;
            *e = if squared { p } else { p.sqrt() };
        };
        if banded {
            for (e, &r) in env.iter_mut().zip(&self.real_buf2) {
                finish(e, r);
            }
        } else {
            let mean = x.iter().sum::<f64>() / n as f64;
            for (e, &v) in env.iter_mut().zip(x) {
                finish(e, v - mean);
            }
        }
        let env_mean = env.iter().sum::<f64>() / n as f64;
        let w = crate::spectrum::window_coefficients(options.window, n);
        let win_sum: f64 = w.iter().sum();
        for (e, wi) in env.iter_mut().zip(w.iter()) {
            *e = (*e - env_mean) * wi;
        }
        env.resize(n_fft, 0.0);
        self.real_buf = env;
        self.forward_in_place(n_fft)?;
        Ok(EnvelopeSpectrum {
            spectrum: self.amplitude_of_spec_buf(sample_rate_hz, n, n_fft, options.window, win_sum),
            options: *options,
            envelope_mean: env_mean,
        })
    }
}

impl SpectrumAnalyzer {
    /// The envelope spectrum of the full-rate envelope `env` (its buffer the work space): its
    /// mean removed, windowed and zero-padded to `n_fft` as `options` say.
    fn spectrum_of_envelope(
        &mut self,
        env: Vec<f64>,
        sample_rate_hz: f64,
        n_fft: usize,
        options: EnvelopeOptions,
    ) -> Result<EnvelopeSpectrum> {
        let env_mean = env.iter().sum::<f64>() / env.len() as f64;
        Ok(EnvelopeSpectrum {
            spectrum: self.windowed_amplitude_of(
                env,
                sample_rate_hz,
                n_fft,
                options.window,
                env_mean,
            )?,
            options,
            envelope_mean: env_mean,
        })
    }
}

impl SpectrumAnalyzer {
    /// The squared envelope spectrum of the band bins `b` with `options` at the band's rate,
    /// from the spectrum of the record of `n` samples that `spec_buf` holds.
    fn band_rate_envelope_spectrum(
        &mut self,
        n: usize,
        sample_rate_hz: f64,
        b: (usize, usize),
        options: &EnvelopeOptions,
    ) -> Result<EnvelopeSpectrum> {
        // The band's analytic signal read from the record's spectrum, whose buffer (and the
        // record's) the decimated transforms then reuse.
        let spec = std::mem::take(&mut self.spec_buf);
        self.band_baseband(&spec, n, b, options.window);
        self.spec_buf = spec;
        let dec = self.squared_envelope_of_baseband(n, sample_rate_hz, options.window)?;
        let (spectrum, envelope_mean) =
            Self::on_record_axis(dec.0, n, sample_rate_hz, options.window, dec.1);
        Ok(EnvelopeSpectrum {
            spectrum,
            options: *options,
            envelope_mean,
        })
    }
}

impl SpectrumAnalyzer {
    /// [`Self::envelope_spectrum`] of the signal `x`, whose buffer it takes as work space: the
    /// same bits, in memory of at most three buffers of `x`'s size at any time, counting `x`
    /// (the signal's spectrum, `Re z` and `Im z` in a band; the window is computed as it is
    /// applied), besides the FFT plans ([`Self::without_plan_cache`]). A full-band envelope
    /// needs `x` itself as `Re z` and is [`Self::envelope_spectrum`] of it.
    pub fn envelope_spectrum_of(
        &mut self,
        mut x: Vec<f64>,
        sample_rate_hz: f64,
        options: &EnvelopeOptions,
    ) -> Result<EnvelopeSpectrum> {
        check_signal("signal", &x, 2)?;
        check_sample_rate(sample_rate_hz)?;
        let Some(band) = &options.band else {
            return self.envelope_spectrum(&x, sample_rate_hz, options);
        };
        let n = x.len();
        let n_fft = dft_length(options.n_fft, n)?;
        let (lo, hi) = self.band_bins(n, sample_rate_hz, band)?;
        // The spectrum of x, DC removed (the mean); x's buffer becomes Re z.
        self.forward_of(&mut x)?;
        if at_band_rate(options, n, (lo, hi)) {
            self.real_buf = x;
            return self.band_rate_envelope_spectrum(n, sample_rate_hz, (lo, hi), options);
        }
        let mut spec = std::mem::take(&mut self.spec_buf);
        let mut band_spec = std::mem::take(&mut self.spec_buf2);
        band_spectrum_into(&spec, &mut band_spec, n, (lo, hi), Complex64::new(0.0, 0.0));
        self.inverse_of(&mut band_spec, &mut x)?;
        drop(band_spec);
        // Im z: spectrum −j X_k for 0 < k < n/2 in the band, 0 at DC and Nyquist, built in place.
        hilbert_spectrum_in_place(&mut spec, n, lo, hi);
        let mut env = vec![0.0; n];
        self.inverse_of(&mut spec, &mut env)?;
        self.spec_buf = spec;
        // Envelope into env (overwriting Im z), then its mean.
        let squared = options.squared;
        for (e, &r) in env.iter_mut().zip(&x) {
            let p = r * r + *e * *e;
            *e = if squared { p } else { p.sqrt() };
        }
        drop(x);
        self.spectrum_of_envelope(env, sample_rate_hz, n_fft, *options)
    }
}

impl SpectrumAnalyzer {
    /// The Hilbert envelope `|z|` of `x` in `band` (as [`Self::envelope`]) and the envelope
    /// spectrum of `x` in `band` with `options` (as [`Self::envelope_spectrum`] with
    /// `options.band = Some(band)`), both from one FFT of `x`, whose buffer they take as work
    /// space. The same bits as the two calls, in memory of at most three buffers of `x`'s size
    /// at any time, counting `x` and the envelope returned (one more when the band holds DC,
    /// where the two differ: the envelope spectrum removes the mean first), besides the FFT
    /// plans ([`Self::without_plan_cache`]). The window is computed as it is applied.
    pub fn envelope_and_spectrum_of(
        &mut self,
        mut x: Vec<f64>,
        sample_rate_hz: f64,
        band: &Band,
        options: &EnvelopeOptions,
    ) -> Result<(Vec<f64>, EnvelopeSpectrum)> {
        check_signal("signal", &x, 2)?;
        check_sample_rate(sample_rate_hz)?;
        let n = x.len();
        let n_fft = dft_length(options.n_fft, n)?;
        let (lo, hi) = self.band_bins(n, sample_rate_hz, band)?;
        self.forward_of(&mut x)?;
        let mut spec = std::mem::take(&mut self.spec_buf);
        // The squared envelope spectrum at the band's rate, when that is shorter.
        let banded_options = EnvelopeOptions {
            band: Some(*band),
            ..*options
        };
        let at_rate = if at_band_rate(&banded_options, n, (lo, hi)) {
            let b = (lo, hi);
            Some(self.squared_envelope_at_band_rate(&spec, n, sample_rate_hz, b, options.window)?)
        } else {
            None
        };
        // Re z of the envelope (DC kept) into x's buffer.
        let mut band_spec = std::mem::take(&mut self.spec_buf2);
        band_spectrum_into(&spec, &mut band_spec, n, (lo, hi), spec[0]);
        self.inverse_of(&mut band_spec, &mut x)?;
        // Re z of the envelope spectrum (DC removed first): the same unless the band holds DC.
        let re_without_dc = if lo == 0 && at_rate.is_none() {
            band_spectrum_into(&spec, &mut band_spec, n, (lo, hi), Complex64::new(0.0, 0.0));
            let mut r = vec![0.0; n];
            self.inverse_of(&mut band_spec, &mut r)?;
            Some(r)
        } else {
            None
        };
        drop(band_spec);
        // Im z (the same for both: zero at DC), its spectrum built in place.
        hilbert_spectrum_in_place(&mut spec, n, lo, hi);
        let mut env = vec![0.0; n];
        self.inverse_of(&mut spec, &mut env)?;
        self.spec_buf = spec;
        // |z| into x's buffer; the envelope of the spectrum into env (overwriting Im z).
        if let Some((spectrum, envelope_mean)) = at_rate {
            for (r, im) in x.iter_mut().zip(&env) {
                *r = r.hypot(*im);
            }
            let spectrum = EnvelopeSpectrum {
                spectrum,
                options: banded_options,
                envelope_mean,
            };
            return Ok((x, spectrum));
        }
        let squared = options.squared;
        for (i, (r, e)) in x.iter_mut().zip(env.iter_mut()).enumerate() {
            let im = *e;
            let re = re_without_dc.as_ref().map_or(*r, |v| v[i]);
            let p = re * re + im * im;
            *e = if squared { p } else { p.sqrt() };
            *r = r.hypot(im);
        }
        drop(re_without_dc);
        let spectrum = self.spectrum_of_envelope(env, sample_rate_hz, n_fft, banded_options)?;
        Ok((x, spectrum))
    }
}

/// Whether the envelope spectrum of `options` over the band bins `b` of a record of `n` samples
/// is computed at the band's rate ([`crate::band_envelope`]): a squared envelope, no zero
/// padding, and fewer points than the record's.
fn at_band_rate(options: &EnvelopeOptions, n: usize, b: (usize, usize)) -> bool {
    options.squared
        && options.n_fft.is_none()
        && crate::band_envelope::decimation_shortens(n, b, options.window)
}

/// The spectrum of `Re z` of the band `lo..=hi` of the spectrum `spec` of a length-`n` signal,
/// into `out`: `X_k / n` in the band (`dc` in place of `X_0`), zero outside.
fn band_spectrum_into(
    spec: &[Complex64],
    out: &mut Vec<Complex64>,
    n: usize,
    (lo, hi): (usize, usize),
    dc: Complex64,
) {
    let inv_n = 1.0 / n as f64;
    out.clear();
    out.reserve_exact(spec.len());
    out.extend(spec.iter().enumerate().map(|(k, &c)| {
        let c = if k == 0 { dc } else { c };
        if k >= lo && k <= hi {
            c * inv_n
        } else {
            Complex64::new(0.0, 0.0)
        }
    }));
}

/// The spectrum of `Im z` over the spectrum `spec` of a length-`n` signal, in place: `−j X_k / n`
/// for the bins `lo..=hi` of the band with 0 < k < n/2, zero elsewhere (DC, Nyquist, outside).
fn hilbert_spectrum_in_place(spec: &mut [Complex64], n: usize, lo: usize, hi: usize) {
    let inv_n = 1.0 / n as f64;
    for (k, c) in spec.iter_mut().enumerate() {
        let nyq = n.is_multiple_of(2) && k == n / 2;
        *c = if k == 0 || nyq || k < lo || k > hi {
            Complex64::new(0.0, 0.0)
        } else {
            Complex64::new(c.im, -c.re) * inv_n
        };
    }
}

/// Analytic signal with this thread's reusable [`SpectrumAnalyzer`].
pub fn analytic_signal(x: &[f64]) -> Result<Vec<Complex64>> {
    with_thread_analyzer(|a| a.analytic_signal(x))
}

/// Hilbert envelope `|x + jH{x}|` (full band) with this thread's reusable [`SpectrumAnalyzer`].
pub fn hilbert_envelope(x: &[f64]) -> Result<Vec<f64>> {
    with_thread_analyzer(|a| a.envelope(x, 1.0, None))
}

/// Envelope spectrum with this thread's reusable [`SpectrumAnalyzer`].
pub fn envelope_spectrum(
    x: &[f64],
    sample_rate_hz: f64,
    options: &EnvelopeOptions,
) -> Result<EnvelopeSpectrum> {
    with_thread_analyzer(|a| a.envelope_spectrum(x, sample_rate_hz, options))
}
