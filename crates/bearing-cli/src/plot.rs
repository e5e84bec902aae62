//! `--plot`: the envelope spectrum as an SVG figure of the project's one plotting layer
//! ([`bearing_plot`]), in the style of the report's figures: log amplitude, every
//! characteristic line and its second harmonic dashed and labelled (lines at one frequency share
//! a label, "BPFO = FVC"), the sideband families dotted, a legend below the plot, and an x axis
//! that reaches past the highest marked line.

use anyhow::{bail, Result};
use bearing_plot::{spectrum, Figure, VLine};
use bearing_signal::EnvelopeSpectrum;

/// Sideband orders drawn per family (the orders `bearing analyze` reads: k = 1, 2).
const SIDEBAND_ORDERS: u32 = 2;
/// Default upper end of the plot: this fraction above the highest marked line.
const X_MARGIN: f64 = 0.1;
/// The default upper end is at least this (Hz).
const MIN_PLOT_HZ: f64 = 50.0;

/// A sideband family to mark: orders ±1, ±2 of `spacing_hz` around `carrier_hz`.
#[derive(Debug, Clone, Copy)]
pub struct Family<'a> {
    /// Name in the legend.
    pub name: &'a str,
    /// Carrier, Hz.
    pub carrier_hz: f64,
    /// Spacing of the sidebands, Hz.
    pub spacing_hz: f64,
}

/// Renders the envelope spectrum up to `max_hz` (default: 10 % above the highest marked line,
/// at least 50 Hz, at most Nyquist) with the characteristic lines, their second harmonics and
/// the sideband families marked; `caption` is the figure's caption, `x_label` the title of its
/// axis (frequency in Hz, or orders of the shaft through a varying speed).
pub fn envelope_svg(
    es: &EnvelopeSpectrum,
    lines: &[impl LineLike],
    families: &[Family<'_>],
    caption: String,
    max_hz: Option<f64>,
    x_label: &str,
) -> Result<String> {
    let nyq = 0.5 * es.spectrum.axis.sample_rate_hz;
    let mut marks: Vec<VLine> = lines
        .iter()
        .map(|l| VLine::new(l.hz(), l.label()))
        .collect();
    marks.extend(
        lines
            .iter()
            .filter(|l| 2.0 * l.hz() < nyq)
            .map(|l| VLine::new(2.0 * l.hz(), format!("2×{}", l.label()))),
    );
    let mut legend = Vec::new();
    for (i, sb) in families.iter().enumerate() {
        // Nine series colours besides the spectrum's.
        let family = (i % 9) as u8;
        marks.extend(spectrum::sideband_marks(
            sb.carrier_hz,
            sb.spacing_hz,
            SIDEBAND_ORDERS,
            family,
        ));
        legend.push(spectrum::sideband_legend(sb.name, SIDEBAND_ORDERS, family));
    }
    let f_max = max_hz
        .unwrap_or_else(|| spectrum::covering_max_hz(&marks, X_MARGIN, MIN_PLOT_HZ, nyq))
        .min(nyq);
    if !(f_max.is_finite() && f_max > 0.0) {
        bail!("--plot-max must be a positive frequency");
    }
    let mut chart = spectrum::spectrum_chart(
        es.spectrum.axis.bin_width_hz(),
        &es.spectrum.amplitude,
        f_max,
        "envelope spectrum (Hann)",
        &spectrum::envelope_y_label("units of the signal"),
    )
    .with_vlines(marks);
    chart.x_label = x_label.to_owned();
    for (style, text) in legend {
        chart = chart.with_mark_legend(style, text);
    }
    Ok(Figure::line("envelope", caption, chart).to_svg()?)
}

/// A frequency with a label.
pub trait LineLike {
    /// Hz.
    fn hz(&self) -> f64;
    /// Label.
    fn label(&self) -> String;
}
