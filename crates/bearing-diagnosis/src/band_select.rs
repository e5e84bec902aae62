//! The demodulation band: the fast kurtogram restricted to bands that can hold the fault lines,
//! or a band given by the user.
//!
//! A band of width B carries envelope (modulation) frequencies up to about B, and one narrower
//! than the lines it is searched for cannot show them; the lowest band of every level holds DC
//! and the shaft harmonics and the highest the anti-alias roll-off. The kurtogram therefore picks
//! among bands of width ≥ `min_band_multiple × (highest fundamental + its largest sideband
//! offset)` that contain neither DC nor the Nyquist frequency.

use crate::error::{DiagnosisError, Result};
use crate::machine::FaultFamily;
use crate::options::{BandChoice, DiagnosisOptions};
use bearing_signal::{fast_kurtogram, Band, Kurtogram, KurtogramOptions};
use serde::{Deserialize, Serialize};

/// The demodulation band used, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandReport {
    /// Lower edge, Hz.
    pub low_hz: f64,
    /// Upper edge, Hz.
    pub high_hz: f64,
    /// `"kurtogram"` or `"fixed"`.
    pub chosen_by: String,
    /// Kurtogram level of the band (`None` for a fixed band).
    pub level: Option<f64>,
    /// Spectral kurtosis of the band (`None` for a fixed band).
    pub kurtosis: Option<f64>,
    /// The narrowest band width allowed, Hz.
    pub min_bandwidth_hz: f64,
    /// Why this band.
    pub reason: String,
}

impl BandReport {
    /// The band as a bearing-signal [`Band`].
    pub fn band(&self) -> Band {
        Band {
            low_hz: self.low_hz,
            high_hz: self.high_hz,
        }
    }
}

/// The narrowest demodulation band that shows every fault family's fundamental with its
/// sidebands: `multiple × max(f_0 + K·f_m)`.
pub fn min_bandwidth_hz(families: &[FaultFamily], sidebands: u32, multiple: f64) -> f64 {
    let widest = families
        .iter()
        .map(|f| f.fundamental_hz + f64::from(sidebands) * f.modulation_hz.unwrap_or(0.0))
        .fold(0.0, f64::max);
    multiple * widest
}

/// Chooses the demodulation band of `x` (already pre-processed) per `options.band`.
pub fn select_band(
    x: &[f64],
    fs_hz: f64,
    families: &[FaultFamily],
    options: &DiagnosisOptions,
) -> Result<BandReport> {
    select_band_with_kurtogram(x, fs_hz, families, options).map(|(b, _)| b)
}

/// [`select_band`], also returning the kurtogram it read (`None` for a fixed band).
pub fn select_band_with_kurtogram(
    x: &[f64],
    fs_hz: f64,
    families: &[FaultFamily],
    options: &DiagnosisOptions,
) -> Result<(BandReport, Option<Kurtogram>)> {
    let min_bw = min_bandwidth_hz(families, options.sidebands, options.min_band_multiple);
    let nyquist = 0.5 * fs_hz;
    match options.band {
        BandChoice::Fixed { low_hz, high_hz } => {
            fixed_band(low_hz, high_hz, nyquist, families, options).map(|b| (b, None))
        }
        BandChoice::Kurtogram => {
            if min_bw >= nyquist {
                return Err(DiagnosisError::Band {
                    low_hz: 0.0,
                    high_hz: nyquist,
                    reason: format!(
                        "the record's whole band (Nyquist {nyquist:.1} Hz) is narrower than the \
                         {min_bw:.1} Hz the fault lines need; sample faster"
                    ),
                });
            }
            kurtogram_band(x, fs_hz, min_bw, options)
        }
    }
}

fn fixed_band(
    low_hz: f64,
    high_hz: f64,
    nyquist: f64,
    families: &[FaultFamily],
    options: &DiagnosisOptions,
) -> Result<BandReport> {
    let bad = |reason: String| DiagnosisError::Band {
        low_hz,
        high_hz,
        reason,
    };
    if !(low_hz >= 0.0 && high_hz > low_hz) {
        return Err(bad("needs 0 <= low < high".into()));
    }
    if high_hz > nyquist {
        return Err(bad(format!("above the Nyquist frequency {nyquist} Hz")));
    }
    // A band narrower than the highest fundamental with its sidebands cannot show that family.
    let need = min_bandwidth_hz(families, options.sidebands, 1.0);
    if high_hz - low_hz < need {
        return Err(bad(format!(
            "{:.1} Hz wide, narrower than the {need:.1} Hz of the highest fault line with its sidebands",
            high_hz - low_hz
        )));
    }
    Ok(BandReport {
        low_hz,
        high_hz,
        chosen_by: "fixed".into(),
        level: None,
        kurtosis: None,
        min_bandwidth_hz: need,
        reason: "given by the user".into(),
    })
}

fn kurtogram_band(
    x: &[f64],
    fs_hz: f64,
    min_bw: f64,
    options: &DiagnosisOptions,
) -> Result<(BandReport, Option<Kurtogram>)> {
    let n = x.len();
    let by_length = ((n as f64).log2().floor() as usize).saturating_sub(7);
    // Deepest level whose bands (fs / 2^{level+1}) are still at least min_bw wide.
    let by_width = ((fs_hz / min_bw).log2() - 1.0).floor().max(0.0) as usize;
    let max_level = options
        .kurtogram_max_level
        .min(by_length)
        .min(by_width.max(1));
    if max_level < 1 || by_length < 1 {
        return Err(DiagnosisError::Record(
            bearing_signal::SignalError::TooShort {
                field: "record",
                len: n,
                min: 256,
            },
        ));
    }
    let mut ko = KurtogramOptions::new(max_level);
    ko.min_level = 1.0;
    ko.exclude_lowest_band = true;
    let kg = fast_kurtogram(x, fs_hz, &ko).map_err(DiagnosisError::signal("fast kurtogram"))?;
    let mut best = None;
    for (row, bands) in kg.kurtosis.iter().enumerate() {
        for b in 1..bands.len().saturating_sub(1) {
            let Some(cell) = kg.cell(row, b) else {
                continue;
            };
            if cell.level < 1.0 || cell.bandwidth_hz < min_bw * (1.0 - 1e-9) {
                continue;
            }
            if best.is_none_or(|c: bearing_signal::KurtogramBand| cell.kurtosis > c.kurtosis) {
                best = Some(cell);
            }
        }
    }
    let Some(cell) = best else {
        return Err(DiagnosisError::Band {
            low_hz: 0.0,
            high_hz: 0.5 * fs_hz,
            reason: format!(
                "no kurtogram band is {min_bw:.1} Hz wide without touching DC or Nyquist; give --band"
            ),
        });
    };
    let band = cell.band();
    let report = BandReport {
        low_hz: band.low_hz,
        high_hz: band.high_hz,
        chosen_by: "kurtogram".into(),
        level: Some(cell.level),
        kurtosis: Some(cell.kurtosis),
        min_bandwidth_hz: min_bw,
        reason: format!(
            "largest spectral kurtosis ({:.2}) among the bands at levels 1..={max_level} at least \
             {min_bw:.0} Hz wide that hold neither DC nor Nyquist",
            cell.kurtosis
        ),
    };
    Ok((report, Some(kg)))
}
