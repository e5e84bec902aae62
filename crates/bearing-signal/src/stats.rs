//! Time-domain statistics of a signal.
//!
//! Moments are population (biased, 1/n) moments about the mean: skewness `m3 / m2^{3/2}`,
//! kurtosis `m4 / m2²` — **non-excess**: a Gaussian signal has kurtosis 3, a sine 1.5,
//! a train of sparse impulses a large value. RMS and peak are about zero (not the mean):
//! `rms = √(Σx²/n)`, `peak = max |x|`, crest factor `peak / rms` (√2 for a sine).

use crate::error::{check_signal, Result, SignalError};
use serde::{Deserialize, Serialize};

/// Summary statistics of a signal (see the module docs for definitions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    /// Number of samples.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Root mean square about zero.
    pub rms: f64,
    /// Standard deviation (population, 1/n).
    pub std_dev: f64,
    /// Largest absolute value.
    pub peak: f64,
    /// Maximum minus minimum.
    pub peak_to_peak: f64,
    /// `peak / rms`; `None` for an all-zero signal.
    pub crest_factor: Option<f64>,
    /// Skewness `m3/m2^{3/2}`; `None` for zero variance.
    pub skewness: Option<f64>,
    /// Non-excess kurtosis `m4/m2²` (Gaussian = 3); `None` for zero variance.
    pub kurtosis: Option<f64>,
}

/// Mean of `x`.
pub fn mean(x: &[f64]) -> Result<f64> {
    check_signal("signal", x, 1)?;
    Ok(x.iter().sum::<f64>() / x.len() as f64)
}

/// Root mean square about zero.
pub fn rms(x: &[f64]) -> Result<f64> {
    check_signal("signal", x, 1)?;
    Ok((x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt())
}

/// Largest absolute value.
pub fn peak(x: &[f64]) -> Result<f64> {
    check_signal("signal", x, 1)?;
    Ok(x.iter().fold(0.0_f64, |m, v| m.max(v.abs())))
}

/// Crest factor `peak / rms`.
pub fn crest_factor(x: &[f64]) -> Result<f64> {
    let r = rms(x)?;
    if r == 0.0 {
        return Err(SignalError::ZeroVariance {
            field: "signal",
            statistic: "crest factor (rms = 0)",
        });
    }
    Ok(peak(x)? / r)
}

fn central_moments(x: &[f64]) -> (f64, f64, f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for v in x {
        let d = v - m;
        let d2 = d * d;
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
    }
    (m, m2 / n, m3 / n, m4 / n)
}

/// Skewness `m3/m2^{3/2}` (population moments).
pub fn skewness(x: &[f64]) -> Result<f64> {
    check_signal("signal", x, 1)?;
    let (_, m2, m3, _) = central_moments(x);
    if m2 <= 0.0 {
        return Err(SignalError::ZeroVariance {
            field: "signal",
            statistic: "skewness",
        });
    }
    Ok(m3 / m2.powf(1.5))
}

/// Non-excess kurtosis `m4/m2²` (Gaussian = 3).
pub fn kurtosis(x: &[f64]) -> Result<f64> {
    check_signal("signal", x, 1)?;
    let (_, m2, _, m4) = central_moments(x);
    if m2 <= 0.0 {
        return Err(SignalError::ZeroVariance {
            field: "signal",
            statistic: "kurtosis",
        });
    }
    Ok(m4 / (m2 * m2))
}

/// All statistics in one pass over the moments.
pub fn statistics(x: &[f64]) -> Result<Statistics> {
    check_signal("signal", x, 1)?;
    let (mean, m2, m3, m4) = central_moments(x);
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let peak = lo.abs().max(hi.abs());
    let var_ok = m2 > 0.0;
    Ok(Statistics {
        n: x.len(),
        mean,
        rms,
        std_dev: m2.sqrt(),
        peak,
        peak_to_peak: hi - lo,
        crest_factor: (rms > 0.0).then(|| peak / rms),
        skewness: var_ok.then(|| m3 / m2.powf(1.5)),
        kurtosis: var_ok.then(|| m4 / (m2 * m2)),
    })
}
