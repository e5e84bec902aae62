//! The project's one plotting layer (SVG over `plotters`, no system fonts), used by the report and
//! by `bearing analyze --plot`, so a CLI plot and a report figure look alike.
//!
//! A [`Figure`] is plain data: a [`LineChart`] (several series, markers, optional log axes,
//! vertical marker lines for characteristic frequencies), a stack of line-chart panels sharing
//! the x axis, or a [`HeatMap`] (areal map, kurtogram, θ₀ sweep). [`Figure::to_svg`] renders it;
//! [`Figure::to_csv`] writes the data behind it, so every figure can be re-plotted or checked by
//! other tools. [`spectrum`] builds the envelope-spectrum charts of the report and the CLI.
//!
//! # Style (one for every figure)
//!
//! * Canvas 900 px wide; the caption on top (wrapped when long); below it a band with the labels
//!   of the marker lines; the plot; the legend below the plot, outside the data.
//! * Marker-line labels never overlap and no marker line runs through a label: the labels sit
//!   in rows above the plot, each joined to its line by a vertical leader, stacked by
//!   `layout::stack_labels` so that a label never covers another line's leader. Lines at the
//!   same frequency share one label (`"BPFO = FVC"`).
//! * Ten distinct series colours (Tableau 10); characteristic lines dashed grey, sideband
//!   families dotted in a series colour.
//! * A series may be broken where consecutive points lie farther apart than
//!   [`Series::max_gap`], so no line is drawn across a range without data.
//!
//! Text is emitted as SVG `<text>` elements (plotters' naive font layout), so no font files are
//! needed at render time; the browser lays the text out. Widths of labels are estimated from
//! their character count (`style::text_width`), with room to spare for common sans-serif fonts.
//!
//! # Example
//!
//! ```
//! use bearing_plot::{Figure, LineChart, Series, VLine};
//!
//! let f: Vec<f64> = (0..200).map(|k| k as f64).collect();
//! let a: Vec<f64> = f.iter().map(|x| 1.0 + (x / 10.0).sin().abs()).collect();
//! let chart = LineChart::new("frequency (Hz)", "amplitude (m/s²)")
//!     .with(Series::line("spectrum", f, a))
//!     .with_vlines(vec![VLine::new(50.0, "BPFO"), VLine::new(50.0, "FVC")]);
//! let svg = Figure::line("demo", "A demo spectrum", chart).to_svg()?;
//! assert!(svg.contains("BPFO = FVC"));
//! # Ok::<(), bearing_plot::PlotError>(())
//! ```

/// Rendering a figure failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend (plotters' SVG backend) refused a drawing operation.
    #[error("cannot draw the figure: {backend_message}")]
    Render {
        /// What the backend said (its error type carries only a debug description).
        backend_message: String,
    },
}

mod heat;
mod layout;
mod line;
pub mod spectrum;
mod style;

use bearing_io::csv_field;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

pub use style::{colormap, series_colour, PALETTE};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SeriesStyle {
    /// A polyline through the points.
    Line,
    /// Circles at the points, no line.
    Markers,
    /// Polyline plus circles.
    LineMarkers,
    /// Vertical stems from the bottom of the axis to each point (line spectra).
    Stems,
}

/// One data series of a line chart.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Series {
    /// Legend text (empty: not in the legend).
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: SeriesStyle,
    /// Consecutive points farther apart than this in x (data units) are not joined by a line;
    /// `None` joins every pair. Non-finite points always break the line.
    #[serde(default)]
    pub max_gap: Option<f64>,
    /// Palette index of the colour; `None` = the series' position in the chart.
    #[serde(default)]
    pub colour: Option<usize>,
}

impl Series {
    fn styled(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: SeriesStyle) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style,
            max_gap: None,
            colour: None,
        }
    }
    /// A polyline series.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::styled(name, x, y, SeriesStyle::Line)
    }
    /// A marker-only series.
    pub fn markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::styled(name, x, y, SeriesStyle::Markers)
    }
    /// A polyline-with-markers series.
    pub fn line_markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::styled(name, x, y, SeriesStyle::LineMarkers)
    }
    /// A stem series (a line spectrum).
    pub fn stems(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::styled(name, x, y, SeriesStyle::Stems)
    }
    /// Draws the series in palette colour `index` (builder style), e.g. to keep one colour per
    /// quantity across the panels of a figure.
    pub fn colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }
    /// Breaks the polyline where consecutive points are more than `dx` apart (builder style).
    pub fn max_gap(mut self, dx: f64) -> Self {
        self.max_gap = Some(dx);
        self
    }
}

/// How a marker line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum MarkStyle {
    /// A characteristic line: dashed grey.
    #[default]
    Line,
    /// A member of sideband family `n`: dotted, in series colour `n + 1` (colour 0 is the
    /// first series, usually the spectrum).
    Sideband(u8),
}

/// A labelled vertical line (a characteristic frequency on a spectrum).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VLine {
    /// Abscissa of the line.
    pub x: f64,
    /// Label drawn above the plot (empty: the line is drawn without a label).
    pub label: String,
    /// How the line is drawn.
    #[serde(default)]
    pub style: MarkStyle,
}

impl VLine {
    /// A characteristic line at `x` labelled `label`.
    pub fn new(x: f64, label: impl Into<String>) -> Self {
        Self {
            x,
            label: label.into(),
            style: MarkStyle::Line,
        }
    }
    /// An unlabelled member of sideband family `family` at `x`.
    pub fn sideband(x: f64, family: u8) -> Self {
        Self {
            x,
            label: String::new(),
            style: MarkStyle::Sideband(family),
        }
    }
}

/// A 2-D chart of one or more series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LineChart {
    /// Axis label of x, with unit, e.g. "frequency (Hz)".
    pub x_label: String,
    /// Axis label of y, with unit.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Vertical marker lines.
    pub vlines: Vec<VLine>,
    /// Legend entries for kinds of marker lines (e.g. "sidebands BPFI ± k·f_r").
    #[serde(default)]
    pub mark_legend: Vec<(MarkStyle, String)>,
    /// Logarithmic y axis (values ≤ 0 are dropped from the drawing, kept in the CSV).
    pub log_y: bool,
    /// Logarithmic x axis (values ≤ 0 are dropped from the drawing, kept in the CSV).
    #[serde(default)]
    pub log_x: bool,
    /// Fixed x range; `None` = data range.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` = data range (in data units, also for log-y).
    pub y_range: Option<(f64, f64)>,
}

impl LineChart {
    /// An empty chart with the given axis labels.
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            vlines: Vec::new(),
            mark_legend: Vec::new(),
            log_y: false,
            log_x: false,
            x_range: None,
            y_range: None,
        }
    }
    /// Adds a series (builder style).
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Adds marker lines (builder style).
    pub fn with_vlines(mut self, v: Vec<VLine>) -> Self {
        self.vlines.extend(v);
        self
    }
    /// Adds a legend entry for marker lines of `style` (builder style).
    pub fn with_mark_legend(mut self, style: MarkStyle, text: impl Into<String>) -> Self {
        self.mark_legend.push((style, text.into()));
        self
    }
    /// Sets log-y (builder style).
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }
    /// Sets log-x (builder style).
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }
    /// Sets the x range (builder style).
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
    /// Sets the y range (builder style).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A heat map on a regular grid: `z[iy][ix]` at cell centres `(x[ix], y[iy])`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HeatMap {
    /// Axis label of x, with unit.
    pub x_label: String,
    /// Axis label of y, with unit.
    pub y_label: String,
    /// Label of the colour scale, with unit.
    pub z_label: String,
    /// Cell centres along x (increasing).
    pub x: Vec<f64>,
    /// Cell centres along y (increasing).
    pub y: Vec<f64>,
    /// Values, one row per y.
    pub z: Vec<Vec<f64>>,
    /// Colour by log10(z) (z ≤ 0 drawn as the lowest colour).
    pub log_z: bool,
    /// Tick labels of the y axis at given y values (e.g. the level of each kurtogram row at
    /// the row centre); empty = numeric ticks.
    #[serde(default)]
    pub y_ticks: Vec<(f64, String)>,
    /// A cell range outlined on the map, `[x_lo, x_hi, y_lo, y_hi]` (e.g. the chosen band).
    #[serde(default)]
    pub highlight: Option<[f64; 4]>,
}

/// What a figure draws.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum FigureKind {
    /// Lines / markers.
    Line(LineChart),
    /// Line charts stacked top to bottom, sharing the x axis (range and label).
    Panels(Vec<LineChart>),
    /// A heat map.
    Heat(HeatMap),
}

/// A figure: identifier (file stem), caption and content.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Figure {
    /// File stem, unique within the run, e.g. `fig09_envelope`.
    pub id: String,
    /// Caption (title drawn on the figure and shown in the report).
    pub caption: String,
    /// Content.
    pub kind: FigureKind,
}

pub(crate) fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Render {
        backend_message: format!("{e:?}"),
    }
}

impl Figure {
    /// A line-chart figure.
    pub fn line(id: impl Into<String>, caption: impl Into<String>, chart: LineChart) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            kind: FigureKind::Line(chart),
        }
    }
    /// A figure of line-chart panels stacked top to bottom with a shared x axis.
    pub fn panels(
        id: impl Into<String>,
        caption: impl Into<String>,
        charts: Vec<LineChart>,
    ) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            kind: FigureKind::Panels(charts),
        }
    }
    /// A heat-map figure.
    pub fn heat(id: impl Into<String>, caption: impl Into<String>, map: HeatMap) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            kind: FigureKind::Heat(map),
        }
    }

    /// Renders the figure as a standalone SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        match &self.kind {
            FigureKind::Line(c) => line::render(&self.caption, std::slice::from_ref(c)),
            FigureKind::Panels(cs) => line::render(&self.caption, cs),
            FigureKind::Heat(h) => heat::render(&self.caption, h),
        }
    }

    /// The data behind the figure as CSV (long format for line charts: `series,x,y`, for
    /// panels the series named `panel <k>: <name>`; for heat maps: `x,y,z`). Marker lines are
    /// listed as `marker:<label>` rows.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        match &self.kind {
            FigureKind::Line(c) => line_csv(&mut out, c, ""),
            FigureKind::Panels(cs) => {
                for (k, c) in cs.iter().enumerate() {
                    line_csv(&mut out, c, &format!("panel {}: ", k + 1));
                }
            }
            FigureKind::Heat(h) => {
                let _ = writeln!(
                    out,
                    "{},{},{}",
                    csv_field(&h.x_label),
                    csv_field(&h.y_label),
                    csv_field(&h.z_label)
                );
                for (iy, row) in h.z.iter().enumerate() {
                    for (ix, z) in row.iter().enumerate() {
                        let _ = writeln!(out, "{:e},{:e},{:e}", h.x[ix], h.y[iy], z);
                    }
                }
            }
        }
        out
    }
}

fn line_csv(out: &mut String, c: &LineChart, prefix: &str) {
    let _ = writeln!(
        out,
        "series,{},{}",
        csv_field(&c.x_label),
        csv_field(&c.y_label)
    );
    for s in &c.series {
        let name = csv_field(&format!("{prefix}{}", s.name));
        for (x, y) in s.x.iter().zip(&s.y) {
            let _ = writeln!(out, "{name},{x:e},{y:e}");
        }
    }
    for v in &c.vlines {
        let label = match v.style {
            MarkStyle::Line => v.label.clone(),
            MarkStyle::Sideband(g) => format!("sideband family {g}{}", v.label),
        };
        let _ = writeln!(
            out,
            "{},{:e},",
            csv_field(&format!("{prefix}marker:{label}")),
            v.x
        );
    }
}

#[cfg(test)]
mod tests;
