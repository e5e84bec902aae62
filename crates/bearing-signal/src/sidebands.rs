//! Sideband families `carrier ± k·spacing` (k = 1..K) and the sideband ratio of model.md §7:
//! lower `R_L = A(f − 2s)/A(f − s)`, upper `R_U = A(f + 2s)/A(f + s)` (Chen et al. 2022, §4).
//! Built on either [`Estimator`]; every result carries the estimator and whether each line used
//! is resolved from every other known line (the family's own lines and the caller's context lines,
//! e.g. the cage harmonics `k·f_c` that lie 1.73 Hz from `f_b ± k f_c` at 3600 rpm).

use crate::error::{Result, SignalError};
use crate::lines::{Estimator, LineEstimate, LineFit};
use crate::spectrum::SpectrumAnalyzer;
use serde::{Deserialize, Serialize};

/// A carrier and its sidebands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SidebandFamily {
    /// Carrier frequency f, Hz.
    pub carrier_hz: f64,
    /// Sideband spacing s, Hz.
    pub spacing_hz: f64,
    /// The carrier line.
    pub carrier: LineEstimate,
    /// Lower sidebands `f − k s`, k = 1..=orders (index 0 is order 1).
    pub lower: Vec<LineEstimate>,
    /// Upper sidebands `f + k s`, k = 1..=orders.
    pub upper: Vec<LineEstimate>,
    /// The estimator used.
    pub estimator: Estimator,
    /// Whether the carrier and every sideband are resolved.
    pub all_resolved: bool,
}

/// A line of a ratio that failed the resolution guard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnresolvedLine {
    /// The line, Hz.
    pub line_hz: f64,
    /// Its offending neighbour, Hz.
    pub neighbour_hz: f64,
    /// The resolution limit that the separation failed, Hz.
    pub resolution_limit_hz: f64,
}

/// The sideband ratio of a family.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SidebandRatio {
    /// Carrier frequency, Hz.
    pub carrier_hz: f64,
    /// Spacing, Hz.
    pub spacing_hz: f64,
    /// `R_L = A(f−2s)/A(f−s)`; `None` if `A(f−s) = 0`.
    pub lower: Option<f64>,
    /// `R_U = A(f+2s)/A(f+s)`; `None` if `A(f+s) = 0`.
    pub upper: Option<f64>,
    /// Amplitudes `[A(f−s), A(f−2s)]`.
    pub lower_amplitudes: [f64; 2],
    /// Amplitudes `[A(f+s), A(f+2s)]`.
    pub upper_amplitudes: [f64; 2],
    /// Whether both lines of R_L are resolved.
    pub lower_resolved: bool,
    /// Whether both lines of R_U are resolved.
    pub upper_resolved: bool,
    /// `lower_resolved && upper_resolved`.
    pub resolved: bool,
    /// The lines that failed the guard and their neighbours.
    pub unresolved: Vec<UnresolvedLine>,
    /// The estimator used.
    pub estimator: Estimator,
}

fn unresolved(l: &LineEstimate) -> Option<UnresolvedLine> {
    if l.resolved {
        return None;
    }
    l.nearest_neighbour_hz.map(|nb| UnresolvedLine {
        line_hz: l.nominal_hz,
        neighbour_hz: nb,
        resolution_limit_hz: l.resolution_limit_hz,
    })
}

impl SidebandFamily {
    /// The sideband ratio (needs orders ≥ 2).
    pub fn ratio(&self) -> Result<SidebandRatio> {
        if self.lower.len() < 2 || self.upper.len() < 2 {
            return Err(SignalError::InvalidParameter {
                field: "orders",
                value: self.lower.len() as f64,
                reason: "the sideband ratio needs orders >= 2",
            });
        }
        let (l1, l2, u1, u2) = (
            &self.lower[0],
            &self.lower[1],
            &self.upper[0],
            &self.upper[1],
        );
        let div = |a: f64, b: f64| (b != 0.0).then(|| a / b);
        let lower_resolved = l1.resolved && l2.resolved;
        let upper_resolved = u1.resolved && u2.resolved;
        Ok(SidebandRatio {
            carrier_hz: self.carrier_hz,
            spacing_hz: self.spacing_hz,
            lower: div(l2.amplitude, l1.amplitude),
            upper: div(u2.amplitude, u1.amplitude),
            lower_amplitudes: [l1.amplitude, l2.amplitude],
            upper_amplitudes: [u1.amplitude, u2.amplitude],
            lower_resolved,
            upper_resolved,
            resolved: lower_resolved && upper_resolved,
            unresolved: [l1, l2, u1, u2]
                .into_iter()
                .filter_map(unresolved)
                .collect(),
            estimator: self.estimator,
        })
    }
}

impl SpectrumAnalyzer {
    /// Estimates a sideband family `carrier_hz ± k·spacing_hz`, k = 1..=orders, in `x`.
    /// `context_hz`: other known lines of the signal (guard; least-squares model).
    #[allow(clippy::too_many_arguments)]
    pub fn sideband_family(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        carrier_hz: f64,
        spacing_hz: f64,
        orders: usize,
        context_hz: &[f64],
        estimator: &Estimator,
    ) -> Result<SidebandFamily> {
        family_from(carrier_hz, spacing_hz, orders, *estimator, |lines| {
            self.estimate_lines(x, sample_rate_hz, lines, context_hz, estimator)
        })
    }
}

/// [`SpectrumAnalyzer::sideband_family`] with a peak search (`search_half_width_hz`,
/// `resolution_factor`) in a precomputed amplitude spectrum of the signal (mean removed; the
/// window is the spectrum's), as [`peak_search_lines`](crate::peak_search_lines) reads it: the
/// same estimates without computing the spectrum again for every family.
pub fn sideband_family_in_spectrum(
    spectrum: &crate::AmplitudeSpectrum,
    carrier_hz: f64,
    spacing_hz: f64,
    orders: usize,
    context_hz: &[f64],
    search_half_width_hz: f64,
    resolution_factor: f64,
) -> Result<SidebandFamily> {
    let estimator = Estimator::PeakSearch {
        window: spectrum.window,
        search_half_width_hz,
        resolution_factor,
    };
    family_from(carrier_hz, spacing_hz, orders, estimator, |lines| {
        crate::peak_search_lines(
            spectrum,
            lines,
            context_hz,
            search_half_width_hz,
            resolution_factor,
        )
    })
}

/// The family `carrier_hz ± k·spacing_hz` from `fit` of its lines (carrier, lower, upper).
fn family_from(
    carrier_hz: f64,
    spacing_hz: f64,
    orders: usize,
    estimator: Estimator,
    fit: impl FnOnce(&[f64]) -> Result<LineFit>,
) -> Result<SidebandFamily> {
    if !(spacing_hz.is_finite() && spacing_hz > 0.0) {
        return Err(SignalError::InvalidParameter {
            field: "spacing_hz",
            value: spacing_hz,
            reason: "must be finite and > 0",
        });
    }
    if orders == 0 {
        return Err(SignalError::InvalidParameter {
            field: "orders",
            value: 0.0,
            reason: "must be >= 1",
        });
    }
    let lowest = carrier_hz - orders as f64 * spacing_hz;
    if lowest.is_nan() || lowest <= 0.0 {
        return Err(SignalError::InvalidParameter {
            field: "carrier_hz",
            value: carrier_hz,
            reason: "carrier − orders·spacing must be > 0 Hz",
        });
    }
    let lines = SidebandFamily::nominal_lines_hz(carrier_hz, spacing_hz, orders);
    let fit = fit(&lines)?;
    SidebandFamily::from_fit(carrier_hz, spacing_hz, orders, fit, estimator).ok_or(
        SignalError::TooShort {
            field: "lines_hz",
            len: 0,
            min: 1,
        },
    )
}

impl SidebandFamily {
    /// The nominal lines of the family `carrier ± k·spacing`, k = 1..=`orders`, in the order
    /// [`Self::from_fit`] reads a fit of them: the carrier, the lower sidebands (nearest first),
    /// then the upper ones.
    pub fn nominal_lines_hz(carrier_hz: f64, spacing_hz: f64, orders: usize) -> Vec<f64> {
        let mut lines = vec![carrier_hz];
        lines.extend((1..=orders).map(|k| carrier_hz - k as f64 * spacing_hz));
        lines.extend((1..=orders).map(|k| carrier_hz + k as f64 * spacing_hz));
        lines
    }

    /// The family read from `fit`, a fit of [`Self::nominal_lines_hz`] made with `estimator`;
    /// `None` when the fit holds no line.
    pub fn from_fit(
        carrier_hz: f64,
        spacing_hz: f64,
        orders: usize,
        fit: LineFit,
        estimator: Estimator,
    ) -> Option<SidebandFamily> {
        let mut it = fit.lines.into_iter();
        let carrier = it.next()?;
        let lower: Vec<LineEstimate> = it.by_ref().take(orders).collect();
        let upper: Vec<LineEstimate> = it.take(orders).collect();
        let all_resolved = carrier.resolved
            && lower.iter().all(|l| l.resolved)
            && upper.iter().all(|l| l.resolved);
        Some(SidebandFamily {
            carrier_hz,
            spacing_hz,
            carrier,
            lower,
            upper,
            estimator,
            all_resolved,
        })
    }
}

/// [`SpectrumAnalyzer::sideband_family`] with a temporary analyzer.
#[allow(clippy::too_many_arguments)]
pub fn sideband_family(
    x: &[f64],
    sample_rate_hz: f64,
    carrier_hz: f64,
    spacing_hz: f64,
    orders: usize,
    context_hz: &[f64],
    estimator: &Estimator,
) -> Result<SidebandFamily> {
    crate::spectrum::with_thread_analyzer(|a| {
        a.sideband_family(
            x,
            sample_rate_hz,
            carrier_hz,
            spacing_hz,
            orders,
            context_hz,
            estimator,
        )
    })
}

/// Sideband ratio (orders 1 and 2) with a temporary analyzer.
pub fn sideband_ratio(
    x: &[f64],
    sample_rate_hz: f64,
    carrier_hz: f64,
    spacing_hz: f64,
    context_hz: &[f64],
    estimator: &Estimator,
) -> Result<SidebandRatio> {
    sideband_family(
        x,
        sample_rate_hz,
        carrier_hz,
        spacing_hz,
        2,
        context_hz,
        estimator,
    )?
    .ratio()
}
