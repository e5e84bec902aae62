//! # bearing-signal
//!
//! Vibration signal analysis for bearing diagnosis, independent of any bearing model:
//!
//! | module | what |
//! |---|---|
//! | [`window`] | Rectangular, Hann, FlatTop windows; coherent gain, ENBW, scalloping, kernels |
//! | [`spectrum`] | amplitude-correct single-sided spectra, Welch PSD (V²/Hz), [`FrequencyAxis`], the plan-caching [`SpectrumAnalyzer`] |
//! | [`envelope`] | analytic signal and Hilbert envelope by FFT (any length), envelope / squared-envelope spectra, demodulation [`Band`] |
//! | [`filter`] | Butterworth SOS (bilinear transform), zero-phase `filtfilt`, [`decimate`], one structural mode ([`SosFilter::sdof_transmissibility`]), causal streaming ([`SosStream`]) |
//! | [`stats`] | RMS, peak, crest factor, skewness, kurtosis (non-excess, Gaussian = 3) |
//! | [`integrate`] | band-limited RMS and integration in the frequency domain (acceleration → velocity in a band: [`band_rms`], [`band_limited`]) |
//! | [`lines`] | line amplitudes at known frequencies: [`Estimator::PeakSearch`] (interpolated, with a resolution guard), [`Estimator::LeastSquares`] and its window-weighted form [`Estimator::WeightedLeastSquares`] (no leakage from lines outside the model) |
//! | [`sidebands`] | sideband families `f ± k s` and the ratios R_L, R_U of Chen et al. (2022) |
//! | [`prewhiten`] | cepstrum pre-whitening (unit spectral magnitude, phase kept) |
//! | [`orders`] | computed order tracking: [`ShaftAngle`], resampling at uniform shaft angle, order spectrum, order envelope spectrum |
//! | [`tacho`] | tachometer channel → pulses, shaft angle, instantaneous speed (missing and spurious pulses handled) |
//! | [`speed_track`] | speed without a tachometer: an order's ridge in the STFT, refined by its phase, with its uncertainty |
//! | [`kurtogram`] | STFT spectral kurtosis and Antoni's fast kurtogram (best demodulation band) |
//! | [`error`] | [`SignalError`]: every error names its field |
//!
//! Units: seconds, hertz, radians; amplitudes in the units of the input signal. All results are
//! `serde`-serialisable. Functions that take an analyzer reuse its FFT plans and buffers; the free
//! functions of the same name create a temporary one.
//!
//! **Resolution trap** (model.md §7): lines 1.73 Hz apart are not separable in a 1 s record.
//! Every line estimate says which [`Estimator`] produced it and whether it is `resolved`; prefer
//! [`Estimator::LeastSquares`] with the full set of known lines as context.
//!
//! ```
//! use bearing_signal::{Estimator, EnvelopeOptions, SpectrumAnalyzer};
//! use std::f64::consts::PI;
//! // An amplitude-modulated carrier: 2 kHz carrier, 50 Hz modulation of depth 0.3, fs 10 kHz, 1 s.
//! let fs = 10_000.0;
//! let x: Vec<f64> = (0..10_000)
//!     .map(|i| {
//!         let t = i as f64 / fs;
//!         (1.0 + 0.3 * (2.0 * PI * 50.0 * t).cos()) * (2.0 * PI * 2000.0 * t).cos()
//!     })
//!     .collect();
//! let mut analyzer = SpectrumAnalyzer::new();
//! let es = analyzer.envelope_spectrum(&x, fs, &EnvelopeOptions::default())?;
//! let (f_peak, a_peak) = es.spectrum.peak_in(10.0, 500.0).unwrap();
//! assert!((f_peak - 50.0).abs() < 1e-9 && (a_peak - 0.3).abs() < 1e-9);
//!
//! // The same line by least squares, in the raw signal: the 2050 Hz sideband has amplitude 0.15.
//! let fit = analyzer.estimate_lines(&x, fs, &[2050.0], &[1950.0, 2000.0], &Estimator::LeastSquares)?;
//! assert!((fit.lines[0].amplitude - 0.15).abs() < 1e-9 && fit.all_resolved);
//! # Ok::<(), bearing_signal::SignalError>(())
//! ```
#![warn(missing_docs)]

pub mod band_envelope;
mod decimating_fir;
pub mod envelope;
pub mod envelope_coherence;
pub mod error;
pub mod filter;
pub mod integrate;
pub mod kurtogram;
pub mod lines;
pub mod orders;
pub mod plan_cache;
pub mod prewhiten;
pub mod sidebands;
pub mod spectrum;
pub mod speed_track;
pub mod stats;
pub mod tacho;
pub mod window;

pub use band_envelope::{next_fast_len, RecordSpectrum};
pub use envelope::{
    analytic_signal, envelope_spectrum, hilbert_envelope, Band, EnvelopeOptions, EnvelopeSpectrum,
};
pub use error::{
    check_has_signal, check_sample_rate_named, Result, SignalError, MAX_SAMPLE_RATE_HZ,
    NO_SIGNAL_RELATIVE_RANGE,
};
pub use filter::{bandpass_zero_phase, decimate, Biquad, Decimated, SosFilter, SosStream};
pub use integrate::{band_limited, band_rms, Integration};
pub use kurtogram::{
    fast_kurtogram, kurtogram_levels, BandKurtosis, Kurtogram, KurtogramBand, KurtogramOptions,
    SpectralKurtosis,
};
pub use lines::{
    estimate_lines, interpolated_peak, least_squares_lines, peak_search_lines, same_line,
    weighted_least_squares_lines, Estimator, LineEstimate, LineFit, LEAST_SQUARES_MIN_CYCLES,
};
pub use orders::{OrderOptions, OrderRecord, OrderSpectrum, ShaftAngle};
pub use prewhiten::cepstrum_prewhiten;
pub use realfft::num_complex::Complex64;
pub use sidebands::{
    sideband_family, sideband_family_in_spectrum, sideband_ratio, SidebandFamily, SidebandRatio,
    UnresolvedLine,
};
pub use spectrum::{
    amplitude_spectrum, release_thread_work_buffers, resolution_hz, welch_psd, AmplitudeSpectrum,
    FrequencyAxis, PowerSpectralDensity, SpectrumAnalyzer, SpectrumOptions, WelchOptions,
    MAX_RETAINED_WORK_BYTES,
};
pub use speed_track::{EnvelopeLock, EnvelopeOrders, TrackOptions, TrackedSpeed};
pub use stats::{crest_factor, kurtosis, peak, rms, skewness, statistics, Statistics};
pub use tacho::{tacho_angle, TachoAngle, TachoOptions};
pub use window::Window;

/// Version of this crate (`bearing-signal`), e.g. for provenance records and `bearing --version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
