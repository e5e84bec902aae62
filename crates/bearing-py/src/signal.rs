//! Spectra, envelope spectra, Welch PSD, kurtogram and band-pass of bearing-signal.

use bearing_signal::{
    amplitude_spectrum, bandpass_zero_phase, envelope_spectrum as lib_envelope_spectrum,
    fast_kurtogram, welch_psd as lib_welch_psd, Band, EnvelopeOptions, KurtogramOptions,
    SpectrumOptions, WelchOptions, Window,
};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    array, core, finite, number, py_result, signal, size, size_opt, to_python, MAX_FFT_LEN,
};

/// Frequencies and values of a spectrum, as two numpy arrays.
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Deepest kurtogram level a `max_level` keyword may ask for (the library's own bound,
/// floor(log2(len(x))) − 7, is lower for any record that fits in memory).
const MAX_KURTOGRAM_LEVEL: usize = 56;

/// Largest Butterworth prototype order a keyword may ask for (the library's bound).
const MAX_ORDER: usize = 20;

/// Longest zero-padded DFT an `n_fft` keyword may ask for beyond the record's own next power of
/// two: 2^26 points (a spectrum of that length needs about 1.6 GB of buffers).
const MAX_PADDED_FFT_LEN: usize = 1 << 26;

/// The `n_fft` keyword: at most 2^26 or the next power of two of the record's length, whichever
/// is larger (`ValueError` naming `n_fft` beyond; `TypeError` for a bool or a float).
fn n_fft(v: Option<&Bound<'_, PyAny>>, len: usize) -> PyResult<Option<usize>> {
    let max = MAX_PADDED_FFT_LEN.max(len.checked_next_power_of_two().unwrap_or(len));
    size_opt(v, "n_fft", 1, max)
}

/// The window named `name` (case-insensitive spelling of a [`Window`] variant).
fn window(name: &str) -> PyResult<Window> {
    [Window::Rectangular, Window::Hann, Window::FlatTop]
        .into_iter()
        .find(|w| format!("{w:?}").eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown window {name:?}; known: rectangular, hann, flattop"
            ))
        })
}

/// An optional `(low_hz, high_hz)` band (numbers, not bools).
fn band(b: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Band>> {
    let Some(b) = b.filter(|b| !b.is_none()) else {
        return Ok(None);
    };
    let (lo, hi): (Bound<'_, PyAny>, Bound<'_, PyAny>) = b.extract()?;
    let (lo, hi) = (number(&lo, "band[0]")?, number(&hi, "band[1]")?);
    py_result(Band::new(lo, hi)).map(Some)
}

/// Single-sided amplitude spectrum (peak amplitude per bin, units of `x`).
///
/// Args:
///     x: the signal (1-D; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     window: "hann" (default), "rectangular" or "flattop".
///     n_fft: zero-pad to this DFT length (len(x) <= n_fft <= max(2^26, the next power of two
///         of len(x))); None: no padding.
///     remove_mean: subtract the mean before windowing.
///
/// Returns:
///     (frequencies_hz, amplitudes): bin k at k·fs/n_fft, amplitudes scaled so that a sine of
///     amplitude A centred on a bin reads A.
///
/// Raises:
///     ValueError: NaN/inf samples, an empty signal, fs <= 0, n_fft out of range.
///     TypeError: x does not hold real numbers, fs or n_fft is a bool, n_fft is not an int.
#[pyfunction]
#[pyo3(signature = (x, fs, *, window="hann", n_fft=None, remove_mean=false))]
pub fn spectrum<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    window: &str,
    n_fft: Option<&Bound<'py, PyAny>>,
    remove_mean: bool,
) -> PyResult<Pair<'py>> {
    let fs = number(fs, "fs")?;
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let n_fft = self::n_fft(n_fft, x.len())?;
    let options = SpectrumOptions {
        window: self::window(window)?,
        n_fft,
        remove_mean,
    };
    let (f, a) = py_result(core(py, || {
        amplitude_spectrum(x, fs, &options).map(|s| (s.frequencies_hz(), s.amplitude))
    }))?;
    Ok((array(py, f), array(py, a)))
}

/// Envelope spectrum (Hilbert envelope, optionally squared, of the optionally band-passed signal).
///
/// Follows model.md §7: a = x − mean(x); an ideal FFT-domain band-pass to `band` if given; the
/// analytic signal z; e = |z| (or |z|² with `squared`); the single-sided amplitude spectrum of
/// e − mean(e) under `window`. For (1 + m cos 2π f_m t) cos 2π f_c t it reads m at f_m (2m with
/// `squared`).
///
/// Args:
///     x: the signal (1-D; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     band: (low_hz, high_hz) demodulation band, high_hz <= fs/2; None: the full band.
///     squared: squared envelope |z|² instead of |z|.
///     window: "hann" (default), "rectangular" or "flattop".
///     n_fft: zero-pad the envelope to this DFT length (at most max(2^26, the next power of
///         two of len(x))); None: no padding.
///
/// Returns:
///     (frequencies_hz, amplitudes) of the envelope spectrum.
///
/// Raises:
///     ValueError: NaN/inf samples, fewer than 2 samples, fs <= 0, a band outside [0, fs/2],
///         n_fft out of range.
///     TypeError: x does not hold real numbers, a bool where a number is expected.
#[pyfunction]
#[pyo3(signature = (x, fs, band=None, squared=false, window="hann", *, n_fft=None))]
pub fn envelope_spectrum<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    band: Option<&Bound<'py, PyAny>>,
    squared: bool,
    window: &str,
    n_fft: Option<&Bound<'py, PyAny>>,
) -> PyResult<Pair<'py>> {
    let fs = number(fs, "fs")?;
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let n_fft = self::n_fft(n_fft, x.len())?;
    let options = EnvelopeOptions {
        band: self::band(band)?,
        squared,
        window: self::window(window)?,
        n_fft,
    };
    let (f, a) = py_result(core(py, || {
        lib_envelope_spectrum(x, fs, &options)
            .map(|s| (s.spectrum.frequencies_hz(), s.spectrum.amplitude))
    }))?;
    Ok((array(py, f), array(py, a)))
}

/// Welch power spectral density (one-sided, units²/Hz).
///
/// Segments of `segment_len` samples (also the DFT length), `overlap` samples shared between
/// neighbours (default half a segment), each windowed and (by default) mean-removed; the
/// density is scaled so that sum(psd) · fs / segment_len is the mean square (Parseval).
///
/// Args:
///     x: the signal (1-D; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     segment_len: samples per segment (>= 2, <= len(x)).
///     overlap: samples of overlap (< segment_len); None: segment_len // 2.
///     window: "hann" (default), "rectangular" or "flattop".
///     detrend: subtract each segment's mean (scipy's detrend="constant").
///
/// Returns:
///     (frequencies_hz, psd).
///
/// Raises:
///     ValueError: NaN/inf samples, fs <= 0, segment_len < 2 or > len(x), overlap >= segment_len.
///     TypeError: a bool where a number is expected, a float segment_len or overlap.
#[pyfunction]
#[pyo3(
    signature = (x, fs, segment_len=None, *, overlap=None, window="hann", detrend=true),
    text_signature = "(x, fs, segment_len=1024, *, overlap=None, window='hann', detrend=True)"
)]
pub fn welch_psd<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    segment_len: Option<&Bound<'py, PyAny>>,
    overlap: Option<&Bound<'py, PyAny>>,
    window: &str,
    detrend: bool,
) -> PyResult<Pair<'py>> {
    let fs = number(fs, "fs")?;
    let segment_len = size_opt(segment_len, "segment_len", 2, MAX_FFT_LEN)?.unwrap_or(1024);
    let overlap = size_opt(overlap, "overlap", 0, MAX_FFT_LEN)?;
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let mut options = WelchOptions::hann(segment_len);
    options.window = self::window(window)?;
    options.detrend_mean = detrend;
    if let Some(o) = overlap {
        options.overlap = o;
    }
    let (f, p) = py_result(core(py, || {
        lib_welch_psd(x, fs, &options).map(|p| (p.frequencies_hz(), p.psd))
    }))?;
    Ok((array(py, f), array(py, p)))
}

/// Antoni's fast kurtogram: spectral kurtosis of a 1/3-binary tree of bands, and the best band.
///
/// Args:
///     x: the signal (1-D, >= 256 samples; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     max_level: deepest level L, 1 <= L <= floor(log2(len(x))) − 7.
///     min_level: levels below this are not eligible as the best band (1.0 excludes level 0).
///     exclude_lowest_band: the lowest band of every level (DC, shaft lines) is not eligible.
///
/// Returns:
///     dict with "levels" (array, one per row), "kurtosis" (list of arrays: row r has the bands
///     of level levels[r], lowest first), "matrix" (2-D array, rows × 3·2^L equal frequency
///     cells, for plotting), "sample_rate_hz", and "best": the eligible band with the largest
///     kurtosis as a dict (level, row, band_index, centre_hz, bandwidth_hz, kurtosis, low_hz,
///     high_hz).
///
/// Raises:
///     ValueError: NaN/inf samples, fewer than 256 samples, fs <= 0, max_level out of range,
///         a non-finite min_level.
///     TypeError: a bool where a number is expected, a float max_level.
#[pyfunction]
#[pyo3(
    signature = (x, fs, max_level, *, min_level=None, exclude_lowest_band=false),
    text_signature = "(x, fs, max_level, *, min_level=0.0, exclude_lowest_band=False)"
)]
pub fn kurtogram<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    max_level: &Bound<'py, PyAny>,
    min_level: Option<&Bound<'py, PyAny>>,
    exclude_lowest_band: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let fs = number(fs, "fs")?;
    let max_level = size(max_level, "max_level", 1, MAX_KURTOGRAM_LEVEL)?;
    let min_level = match min_level.filter(|v| !v.is_none()) {
        Some(v) => finite(v, "min_level")?,
        None => 0.0,
    };
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let options = KurtogramOptions {
        max_level,
        min_level,
        exclude_lowest_band,
    };
    let (k, matrix) = py_result(core(py, || {
        fast_kurtogram(x, fs, &options).map(|k| {
            let m = k.matrix();
            (k, m)
        })
    }))?;
    let out = PyDict::new(py);
    out.set_item("sample_rate_hz", k.sample_rate_hz)?;
    out.set_item("levels", array(py, k.levels.clone()))?;
    out.set_item("matrix", PyArray2::from_vec2(py, &matrix)?)?;
    let best = to_python(py, &k.best)?;
    let b = k.best.band();
    best.set_item("low_hz", b.low_hz)?;
    best.set_item("high_hz", b.high_hz)?;
    out.set_item("best", best)?;
    let rows: Vec<_> = k.kurtosis.into_iter().map(|r| array(py, r)).collect();
    out.set_item("kurtosis", rows)?;
    Ok(out)
}

/// Zero-phase Butterworth band-pass (second-order sections, forward and backward).
///
/// Args:
///     x: the signal (1-D; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     lo, hi: band edges, Hz (0 < lo < hi < fs/2).
///     order: Butterworth prototype order (filter order 2·order); forward and backward, the
///         magnitude response is |H|²: −6 dB at the band edges.
///
/// Returns:
///     The filtered signal (same length as x).
///
/// Raises:
///     ValueError: NaN/inf samples, fs <= 0, band edges out of range, order not in 1..=20.
///     TypeError: a bool where a number is expected, a float order.
#[pyfunction]
#[pyo3(
    signature = (x, fs, lo, hi, order=None),
    text_signature = "(x, fs, lo, hi, order=4)"
)]
pub fn bandpass<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    lo: &Bound<'py, PyAny>,
    hi: &Bound<'py, PyAny>,
    order: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let fs = number(fs, "fs")?;
    let (lo, hi) = (number(lo, "lo")?, number(hi, "hi")?);
    let order = size_opt(order, "order", 1, MAX_ORDER)?.unwrap_or(4);
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let b = py_result(Band::new(lo, hi))?;
    let y = py_result(core(py, || bandpass_zero_phase(x, fs, &b, order)))?;
    Ok(array(py, y))
}
