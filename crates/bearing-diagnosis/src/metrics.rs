//! Metrics of one fault band in an envelope spectrum, as MATLAB's `faultBandMetrics` gives them
//! (peak amplitude and frequency, band power), plus the local noise floor, the SNR and the
//! false-alarm probability of the peak.
//!
//! **Noise model.** Away from discrete lines, the (squared) envelope spectrum of a stationary
//! random signal has bins whose power |A_k|² is exponentially distributed (a complex Gaussian
//! DFT bin; Antoni 2007, MSSP 21, 108–124, §3, and any text on periodograms). For such a bin,
//! P(|A_k|² > c · median|A|²) = 2^{−c} when the median is known, whatever the noise level. The
//! floor is the median power of the neighbourhood `[f − W, f + W]` (W = a quarter of the
//! fundamental, at least 25 bins) without the bins within one resolution of any known line: a
//! *sample* median of L bins, itself random. With X and the L floor bins independent
//! exponentials, the median is their order statistic r = ⌊L/2⌋ + 1, which by Rényi's
//! representation is Σ_{i=1}^{r} E_i/(L − i + 1) (E_i standard exponentials), so exactly
//! P(X > c · median) = E[e^{−c · median}] = Π_{i=1}^{r} (L − i + 1)/(L − i + 1 + c)
//! ([`bin_exceedance`]; → 2^{−c} as L → ∞; for L = 40 and c = 16.6, 7e-5 instead of 1e-5).
//! A band of M bins holds about M / ENBW independent bins (Hann: ENBW = 1.5), so the
//! probability that noise alone puts a peak as large as the one found anywhere in the band is
//! `p = 1 − (1 − p_bin)^{M/ENBW}` ([`band_false_alarm_of`]).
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
    /// Bins of the neighbourhood the noise floor is the median of (L of the module docs).
    #[serde(default)]
    pub floor_bins: usize,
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
    let floor_bins = scratch.len();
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
            floor_bins,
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
        false_alarm_probability: band_false_alarm_of(bin_exceedance(c, floor_bins), independent),
        bins,
        floor_bins,
    })
}

/// `1 − (1 − 2^{−c})^m`, computed without cancellation: [`band_false_alarm_of`] with the median
/// known exactly (an infinite floor neighbourhood).
pub fn band_false_alarm(power_ratio: f64, independent_bins: f64) -> f64 {
    band_false_alarm_of(
        (-power_ratio * std::f64::consts::LN_2).exp(),
        independent_bins,
    )
}

/// `1 − (1 − p_bin)^m`, computed without cancellation.
pub fn band_false_alarm_of(p_bin: f64, independent_bins: f64) -> f64 {
    if p_bin >= 1.0 {
        return 1.0;
    }
    (-(independent_bins * (-p_bin).ln_1p()).exp_m1()).clamp(0.0, 1.0)
}

/// P(X > c · m̂) for X and the `floor_bins` = L bins of the floor independent exponentials and m̂
/// their sample median (the order statistic r = ⌊L/2⌋ + 1, as the floor takes it): exactly
/// Π_{i=1}^{r} (L − i + 1)/(L − i + 1 + c) (Rényi's representation of exponential order
/// statistics; H. A. David, H. N. Nagaraja, *Order Statistics*, 3rd ed., §2.5). Summed in logs.
pub fn bin_exceedance(power_ratio: f64, floor_bins: usize) -> f64 {
    if power_ratio.is_nan() || power_ratio <= 0.0 || floor_bins == 0 {
        return 1.0;
    }
    let r = floor_bins / 2 + 1;
    let log_p: f64 = (0..r)
        .map(|i| -(power_ratio / (floor_bins - i) as f64).ln_1p())
        .sum();
    log_p.exp()
}

/// Marcum's Q-function Q₁(a, b) = P(|a + Z| > b) for Z complex Gaussian with E|Z|² = 2: the
/// probability that a line of amplitude a in noise of unit variance per component exceeds b
/// (J. I. Marcum, IRE Trans. Inf. Theory 6 (1960) 59–267). Summed as the Poisson mixture of
/// the noncentral χ² law with two degrees of freedom,
/// `Q₁(a, b) = Σ_k Pois(k; a²/2) · P(Pois(b²/2) ≤ k)`, in logs (no underflow for large a, b).
pub fn marcum_q1(a: f64, b: f64) -> f64 {
    if !(a.is_finite() && b.is_finite()) || b <= 0.0 {
        return 1.0;
    }
    let (lambda, mu) = (0.5 * a * a, 0.5 * b * b);
    let k_max = (lambda + 12.0 * lambda.sqrt() + 40.0).ceil() as usize;
    // Poisson terms by their recurrence t_k = t_{k−1} · mean / k from t_0 = e^{−mean}; past
    // e^{−700} (near the smallest normal f64) each term is taken in logs instead.
    let term = |mean: f64, k: usize, prev: f64, log_fact: f64| {
        if mean > 700.0 {
            (-mean + k as f64 * mean.ln() - log_fact).exp()
        } else if k == 0 {
            (-mean).exp()
        } else {
            prev * mean / k as f64
        }
    };
    let (mut log_fact, mut p, mut r, mut cdf_mu, mut q) = (0.0f64, 0.0, 0.0, 0.0f64, 0.0f64);
    for k in 0..=k_max {
        if k > 0 && (lambda > 700.0 || mu > 700.0) {
            log_fact += (k as f64).ln();
        }
        p = term(lambda, k, p, log_fact);
        r = term(mu, k, r, log_fact);
        cdf_mu += r;
        q += p * cdf_mu.min(1.0);
    }
    q.clamp(0.0, 1.0)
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

#[cfg(test)]
mod tests {
    use super::*;
    use bearing_kinematics::random::uniform_open;

    /// Monte Carlo of the noise model: a bin X and L = 40 floor bins, all standard exponentials
    /// (−ln U), the floor their order statistic ⌊L/2⌋ + 1 as `noise_floor_power` takes it. The
    /// fraction of 200 000 trials with X > c · floor matches `bin_exceedance` within 5 standard
    /// errors at c = 2 and c = 6, and is far from the known-median 2^{−c} at c = 6.
    #[test]
    fn bin_exceedance_is_the_exceedance_of_a_sample_median_floor() {
        let (l, trials) = (40usize, 200_000u64);
        let mut floor = vec![0.0; l];
        let (mut hits2, mut hits6) = (0u64, 0u64);
        for t in 0..trials {
            for (i, f) in floor.iter_mut().enumerate() {
                *f = -uniform_open(9, t, i as u64 + 1).ln();
            }
            let x = -uniform_open(9, t, 0).ln();
            let mid = l / 2;
            let (_, m, _) = floor.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
            hits2 += u64::from(x > 2.0 * *m);
            hits6 += u64::from(x > 6.0 * *m);
        }
        for (c, hits) in [(2.0, hits2), (6.0, hits6)] {
            let p = bin_exceedance(c, l);
            let se = (p * (1.0 - p) / trials as f64).sqrt();
            let obs = hits as f64 / trials as f64;
            assert!(
                (obs - p).abs() < 5.0 * se,
                "c {c}: observed {obs}, stated {p}"
            );
        }
        // The median treated as exact would state 2^-6 = 0.0156; the sample median gives more.
        assert!(bin_exceedance(6.0, l) > 1.2 * 2f64.powi(-6));
    }

    /// Q₁(0, b) is the Rayleigh tail e^{−b²/2} exactly; Q₁(a, b) against a Monte Carlo of
    /// |a + Z| (200 000 trials, within 5 standard errors) on both sides of the median, and
    /// Q₁(b, b) slightly above 1/2.
    #[test]
    fn marcum_q_is_the_tail_of_a_line_in_noise() {
        for b in [0.5, 2.0, 5.0] {
            let q = marcum_q1(0.0, b);
            assert!((q / (-0.5 * b * b).exp() - 1.0).abs() < 1e-12, "{b}: {q}");
        }
        let trials = 200_000u64;
        for (a, b) in [(3.0, 4.0), (5.0, 4.0), (6.0, 7.5)] {
            let hits = (0..trials)
                .filter(|&t| {
                    let (u, v) = (uniform_open(5, t, 0), uniform_open(5, t, 1));
                    let r = (-2.0 * u.ln()).sqrt();
                    let (x, y) = (
                        a + r * (std::f64::consts::TAU * v).cos(),
                        r * (std::f64::consts::TAU * v).sin(),
                    );
                    x.hypot(y) > b
                })
                .count();
            let p = marcum_q1(a, b);
            let obs = hits as f64 / trials as f64;
            let se = (p * (1.0 - p) / trials as f64).sqrt();
            assert!(
                (obs - p).abs() < 5.0 * se,
                "Q({a}, {b}) = {p}, observed {obs}"
            );
        }
        let half = marcum_q1(6.0, 6.0);
        assert!(half > 0.5 && half < 0.6, "{half}");
        let far = marcum_q1(40.0, 30.0);
        assert!(far > 1.0 - 1e-9, "{far}");
    }

    #[test]
    fn bin_exceedance_tends_to_the_known_median_law() {
        let p = bin_exceedance(10.0, 1_000_000);
        assert!((p / 2f64.powi(-10) - 1.0).abs() < 1e-3, "{p}");
        assert_eq!(bin_exceedance(0.0, 40), 1.0);
        assert_eq!(bin_exceedance(f64::NAN, 40), 1.0);
    }
}
