//! `--plot`: the envelope spectrum as SVG with the characteristic lines marked.

use anyhow::{anyhow, Result};
use bearing_signal::EnvelopeSpectrum;
use plotters::prelude::*;

use crate::analyze::AnalyzeReport;

/// Renders the envelope spectrum up to `max_hz` (default: 1.3 × the highest line, at least
/// 50 Hz) with a dashed vertical line and label per characteristic line.
pub fn envelope_svg(
    report: &AnalyzeReport,
    es: &EnvelopeSpectrum,
    lines: &[impl LineLike],
    max_hz: Option<f64>,
) -> Result<String> {
    let nyq = 0.5 * es.spectrum.axis.sample_rate_hz;
    let top_line = lines.iter().map(LineLike::hz).fold(0.0, f64::max);
    let f_max = max_hz.unwrap_or((1.3 * top_line).max(50.0)).min(nyq);
    if !(f_max.is_finite() && f_max > 0.0) {
        return Err(anyhow!("--plot-max must be a positive frequency"));
    }
    let df = es.spectrum.axis.bin_width_hz();
    let pts: Vec<(f64, f64)> = es
        .spectrum
        .amplitude
        .iter()
        .enumerate()
        .map(|(i, &a)| (i as f64 * df, a))
        .filter(|(f, _)| *f <= f_max)
        .collect();
    let y_max = pts
        .iter()
        .skip(1)
        .map(|p| p.1)
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE)
        * 1.15;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let caption = format!(
            "envelope spectrum of {} [{}], band {:.0}-{:.0} Hz ({})",
            report.signal,
            report.column,
            report.band.low_hz,
            report.band.high_hz,
            report.band.chosen_by
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..f_max, 0.0..y_max)
            .map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("envelope amplitude (units of the signal)")
            .draw()
            .map_err(|e| anyhow!("plot: {e}"))?;
        chart
            .draw_series(LineSeries::new(pts, &BLUE))
            .map_err(|e| anyhow!("plot: {e}"))?;
        for l in lines {
            let f = l.hz();
            if f > f_max {
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(f, 0.0), (f, y_max * 0.92)],
                    4,
                    4,
                    RED.stroke_width(1),
                ))
                .map_err(|e| anyhow!("plot: {e}"))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    l.label(),
                    (f, y_max * 0.97),
                    ("sans-serif", 12).into_font().color(&RED),
                )))
                .map_err(|e| anyhow!("plot: {e}"))?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    Ok(svg)
}

/// A frequency with a label.
pub trait LineLike {
    /// Hz.
    fn hz(&self) -> f64;
    /// Label.
    fn label(&self) -> String;
}
