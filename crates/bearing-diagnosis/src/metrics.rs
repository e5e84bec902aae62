//! Metrics of one fault band in an envelope spectrum, as MATLAB's `faultBandMetrics` gives them
//! (peak amplitude and frequency, band power), plus the local noise floor, the SNR and the
//! false-alarm probability of the peak.
//!
//! **Noise model.** Away from discrete lines, the (squared) envelope spectrum of a stationary
//! random signal has bins whose power |A_k|² is exponentially distributed (a complex Gaussian
//! DFT bin; Antoni 2007, MSSP 21, 108–124, §3, and any text on periodograms). For such a bin,
//! P(|A_k|² > c · median|A|²) = 2^{−c}, whatever the noise level. The floor is the median power
//! of the neighbourhood `[f − W, f + W]` (W = a quarter of the fundamental, at least 25 bins)
//! without the bins within one resolution of any known line. A band of M bins holds about
//! M / ENBW independent bins (Hann: ENBW = 1.5), so the probability that noise alone puts a peak
//! as large as the one found anywhere in the band is `p = 1 − (1 − 2^{−c})^{M/ENBW}`.
//! The peak must be a local maximum of the spectrum inside the band (not the skirt of a line
//! outside it); otherwise the band holds no peak.

use crate::bands::{FaultBand, KnownLine};
use bearing_signal::{interpolated_peak, AmplitudeSpectrum};
use serde::{Deserialize, Serialize};

/// What a fault band shows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BandMetrics {
    /// Interpolated frequency of the largest local maximum in the band, Hz (`None`: no local
    /// maximum inside the band).
    pub peak_hz: Option<f64>,
    /// Its amplitude (units of the envelope spectrum).
    pub peak_amplitude: f64,
    /// Band power: Σ A_k² / (2 · ENBW) over the band's bins (mean square of the band's content).
    pub band_power: f64,
    /// Local noise floor, amplitude (square root of the median bin power of the neighbourhood).
    pub noise_floor: f64,
    /// Peak-to-floor power ratio, dB.
    pub snr_db: f64,
    /// Probability that noise alone gives a peak as large in this band (see the module docs).
    pub false_alarm_probability: f64,
    /// Bins of the band.
    pub bins: usize,
}

/// Minimum number of neighbourhood bins for a noise floor.
const MIN_FLOOR_BINS: usize = 10;

/// Metrics of `band` in `spectrum`; `None` when the band holds fewer than 3 bins or no noise
/// floor can be formed (too few free bins around it).
pub fn band_metrics(
    spectrum: &AmplitudeSpectrum,
    band: &FaultBand,
    fundamental_hz: f64,
    known: &[KnownLine],
    scratch: &mut Vec<f64>,
) -> Option<BandMetrics> {
    let a = &spectrum.amplitude;
    let range = spectrum.bin_range(band.low_hz, band.high_hz);
    if range.len() < 3 {
        return None;
    }
    let enbw = spectrum.window.enbw_bins();
    let floor_power = noise_floor_power(spectrum, band, fundamental_hz, known, scratch)?;
    let band_power = range.clone().map(|k| a[k] * a[k]).sum::<f64>() / (2.0 * enbw);
    let bins = range.len();
    let local_max = range
        .clone()
        .filter(|&k| k > 0 && k + 1 < a.len() && a[k] > a[k - 1] && a[k] >= a[k + 1])
        .filter(|&k| k > range.start && k + 1 < range.end)
        .max_by(|&i, &j| a[i].total_cmp(&a[j]));
    let Some(k) = local_max else {
        return Some(BandMetrics {
            peak_hz: None,
            peak_amplitude: 0.0,
            band_power,
            noise_floor: floor_power.sqrt(),
            snr_db: f64::NEG_INFINITY,
            false_alarm_probability: 1.0,
            bins,
        });
    };
    let bin_hz = spectrum.axis.bin_width_hz();
    let (peak_hz, _) = interpolated_peak(spectrum, k as f64 * bin_hz, 0.0);
    let c = a[k] * a[k] / floor_power;
    let independent = (bins as f64 / enbw).max(1.0);
    Some(BandMetrics {
        peak_hz: Some(peak_hz),
        peak_amplitude: a[k],
        band_power,
        noise_floor: floor_power.sqrt(),
        snr_db: 10.0 * c.log10(),
        false_alarm_probability: band_false_alarm(c, independent),
        bins,
    })
}

/// `1 − (1 − 2^{−c})^m`, computed without cancellation.
pub fn band_false_alarm(power_ratio: f64, independent_bins: f64) -> f64 {
    let p_bin = (-power_ratio * std::f64::consts::LN_2).exp();
    if p_bin >= 1.0 {
        return 1.0;
    }
    (-(independent_bins * (-p_bin).ln_1p()).exp_m1()).clamp(0.0, 1.0)
}

fn noise_floor_power(
    spectrum: &AmplitudeSpectrum,
    band: &FaultBand,
    fundamental_hz: f64,
    known: &[KnownLine],
    scratch: &mut Vec<f64>,
) -> Option<f64> {
    let a = &spectrum.amplitude;
    let bin_hz = spectrum.axis.bin_width_hz();
    let guard = spectrum.resolution_hz();
    let half = (0.25 * fundamental_hz).max(25.0 * bin_hz);
    let range = spectrum.bin_range(band.nominal_hz - half, band.nominal_hz + half);
    scratch.clear();
    // Known lines are sorted: walk them alongside the bins.
    let mut next = known.partition_point(|l| l.hz < band.nominal_hz - half - guard);
    for k in range {
        let f = k as f64 * bin_hz;
        while next < known.len() && known[next].hz < f - guard {
            next += 1;
        }
        let near_known = known[next..]
            .iter()
            .take_while(|l| l.hz <= f + guard)
            .any(|l| (l.hz - f).abs() <= guard);
        let in_band = f >= band.low_hz - guard && f <= band.high_hz + guard;
        if !near_known && !in_band && k > 0 {
            scratch.push(a[k] * a[k]);
        }
    }
    if scratch.len() < MIN_FLOOR_BINS {
        return None;
    }
    let mid = scratch.len() / 2;
    let (_, m, _) = scratch.select_nth_unstable_by(mid, |x, y| x.total_cmp(y));
    let m = *m;
    (m > 0.0).then_some(m)
}
