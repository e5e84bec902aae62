//! A small plotting layer over `plotters` (SVG backend only, no system fonts).
//!
//! A [`Figure`] is plain data: a [`LineChart`] (several series, markers, optional log-y, vertical
//! marker lines for characteristic frequencies) or a [`HeatMap`] (areal map, kurtogram, θ₀ sweep).
//! [`Figure::to_svg`] renders it; [`Figure::to_csv`] writes the data behind it, so every figure in
//! the report can be re-plotted or checked by other tools.
//!
//! Text is emitted as SVG `<text>` elements (plotters' naive font layout), so no font files are
//! needed at render time; the browser lays the text out.

use crate::error::ValidationError;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: SeriesStyle,
}

impl Series {
    /// A polyline series.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style: SeriesStyle::Line,
        }
    }
    /// A marker-only series.
    pub fn markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style: SeriesStyle::Markers,
        }
    }
    /// A polyline-with-markers series.
    pub fn line_markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style: SeriesStyle::LineMarkers,
        }
    }
}

/// A labelled vertical line (a characteristic frequency on a spectrum).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VLine {
    /// Abscissa of the line.
    pub x: f64,
    /// Label drawn at the top of the line.
    pub label: String,
}

impl VLine {
    /// A marker line at `x` labelled `label`.
    pub fn new(x: f64, label: impl Into<String>) -> Self {
        Self {
            x,
            label: label.into(),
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
}

/// What a figure draws.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum FigureKind {
    /// Lines / markers.
    Line(LineChart),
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

const WIDTH: u32 = 900;
const HEIGHT: u32 = 480;
/// Maximum points per drawn polyline; longer series are min/max-decimated for drawing only.
const MAX_DRAWN_POINTS: usize = 4000;

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn draw_err<E: std::fmt::Debug>(e: E) -> ValidationError {
    ValidationError::Plot(format!("{e:?}"))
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
    /// A heat-map figure.
    pub fn heat(id: impl Into<String>, caption: impl Into<String>, map: HeatMap) -> Self {
        Self {
            id: id.into(),
            caption: caption.into(),
            kind: FigureKind::Heat(map),
        }
    }

    /// Renders the figure as a standalone SVG document.
    pub fn to_svg(&self) -> Result<String, ValidationError> {
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            match &self.kind {
                FigureKind::Line(c) => draw_line_chart(&root, &self.caption, c)?,
                FigureKind::Heat(h) => draw_heat_map(&root, &self.caption, h)?,
            }
            root.present().map_err(draw_err)?;
        }
        Ok(buf)
    }

    /// The data behind the figure as CSV (long format for line charts:
    /// `series,x,y`; for heat maps: `x,y,z`). Marker lines are listed as `marker:<label>` rows.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        match &self.kind {
            FigureKind::Line(c) => {
                let _ = writeln!(
                    out,
                    "series,{},{}",
                    csv_field(&c.x_label),
                    csv_field(&c.y_label)
                );
                for s in &c.series {
                    let name = csv_field(&s.name);
                    for (x, y) in s.x.iter().zip(&s.y) {
                        let _ = writeln!(out, "{name},{x:e},{y:e}");
                    }
                }
                for v in &c.vlines {
                    let _ = writeln!(
                        out,
                        "{},{:e},",
                        csv_field(&format!("marker:{}", v.label)),
                        v.x
                    );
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

/// Quotes a CSV field when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') || s.contains('\n') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Min/max decimation of a polyline for drawing: keeps the visual envelope of dense waveforms.
fn decimate_for_drawing(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= MAX_DRAWN_POINTS {
        return x.iter().zip(y).map(|(&a, &b)| (a, b)).collect();
    }
    let buckets = MAX_DRAWN_POINTS / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1).min(n);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b2) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if b2 != a {
            out.push((x[b2], y[b2]));
        }
    }
    out
}

fn finite_range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in vals {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo.is_finite() {
        if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
            let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
            Some((lo - pad, hi + pad))
        } else {
            Some((lo, hi))
        }
    } else {
        None
    }
}

/// Label of a tick on a log axis at log10 value `lv`: the tick sits at 10^lv, which plotters
/// chooses as a round number of log10 units (e.g. 10^0.5 = 3.16), so three significant digits
/// are printed to label the position truthfully.
fn log_tick(lv: f64) -> String {
    let v = 10f64.powf(lv);
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let d = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let t = format!("{v:.d$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        format!("{v:.2e}")
    }
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw_line_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    c: &LineChart,
) -> Result<(), ValidationError>
where
    DB::ErrorType: 'static,
{
    let tr = |y: f64| -> f64 {
        if c.log_y {
            if y > 0.0 {
                y.log10()
            } else {
                f64::NAN
            }
        } else {
            y
        }
    };
    let tx = |x: f64| -> f64 {
        if c.log_x {
            if x > 0.0 {
                x.log10()
            } else {
                f64::NAN
            }
        } else {
            x
        }
    };
    let xr = match c.x_range {
        Some((a, b)) => (tx(a), tx(b)),
        None => finite_range(c.series.iter().flat_map(|s| s.x.iter().map(|&x| tx(x))))
            .unwrap_or((0.0, 1.0)),
    };
    let xr = if c.log_x {
        let pad = 0.03 * (xr.1 - xr.0);
        (xr.0 - pad, xr.1 + pad)
    } else {
        xr
    };
    let xr = if xr.0.is_finite() && xr.1.is_finite() && xr.1 > xr.0 {
        xr
    } else {
        (0.0, 1.0)
    };
    let in_x = |x: f64| {
        let x = tx(x);
        x >= xr.0 && x <= xr.1
    };
    let yr = match c.y_range {
        Some((a, b)) => (tr(a), tr(b)),
        None => {
            let r = finite_range(c.series.iter().flat_map(|s| {
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, _)| in_x(**x))
                    .map(|(_, y)| tr(*y))
            }))
            .unwrap_or((0.0, 1.0));
            let pad = 0.05 * (r.1 - r.0);
            if c.log_y {
                (r.0 - pad, r.1 + pad)
            } else if r.0 >= 0.0 && c.series.iter().any(|s| s.style == SeriesStyle::Stems) {
                (0.0, r.1 + pad)
            } else {
                (r.0 - pad, r.1 + pad)
            }
        }
    };
    let yr = if yr.0.is_finite() && yr.1.is_finite() && yr.1 > yr.0 {
        yr
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(draw_err)?;
    let yfmt = |v: &f64| -> String {
        if c.log_y {
            log_tick(*v)
        } else if v.abs() < 1e-9 * (yr.1 - yr.0) {
            "0".into()
        } else {
            fmt_tick(*v)
        }
    };
    let xfmt = |v: &f64| {
        if c.log_x {
            log_tick(*v)
        } else if v.abs() < 1e-9 * (xr.1 - xr.0) {
            "0".into()
        } else {
            fmt_tick(*v)
        }
    };
    chart
        .configure_mesh()
        .x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;

    // Marker lines first so the data is drawn over them.
    for (i, v) in c.vlines.iter().enumerate() {
        if !in_x(v.x) {
            continue;
        }
        let col = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(tx(v.x), yr.0), (tx(v.x), yr.1)],
                4,
                3,
                ShapeStyle::from(&col).stroke_width(1),
            ))
            .map_err(draw_err)?;
        // Stagger labels vertically so neighbouring markers stay readable.
        let frac = 0.97 - 0.045 * (i % 4) as f64;
        let ylab = yr.0 + frac * (yr.1 - yr.0);
        chart
            .draw_series(std::iter::once(Text::new(
                v.label.clone(),
                (tx(v.x), ylab),
                ("sans-serif", 11).into_font().color(&RGBColor(80, 80, 80)),
            )))
            .map_err(draw_err)?;
    }

    for (i, s) in c.series.iter().enumerate() {
        let col = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, _)| in_x(**x))
                .map(|(&x, &y)| (tx(x), tr(y)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
        let (px, py): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let name = s.name.clone();
        let legend = move |a: &mut plotters::chart::SeriesAnno<'_, DB>| {
            if !name.is_empty() {
                a.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 18, y)],
                        ShapeStyle::from(&col).stroke_width(2),
                    )
                });
            }
        };
        let mut labelled = false;
        match s.style {
            SeriesStyle::Line | SeriesStyle::LineMarkers => {
                let drawn = decimate_for_drawing(&px, &py);
                let a = chart
                    .draw_series(LineSeries::new(
                        drawn,
                        ShapeStyle::from(&col).stroke_width(1),
                    ))
                    .map_err(draw_err)?;
                legend(a);
                labelled = true;
            }
            SeriesStyle::Stems => {
                let base = yr.0;
                let a = chart
                    .draw_series(pts.iter().map(|&(x, y)| {
                        PathElement::new(
                            vec![(x, base), (x, y)],
                            ShapeStyle::from(&col).stroke_width(1),
                        )
                    }))
                    .map_err(draw_err)?;
                legend(a);
                labelled = true;
            }
            SeriesStyle::Markers => {}
        }
        if matches!(s.style, SeriesStyle::Markers | SeriesStyle::LineMarkers) {
            let a = chart
                .draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, 3, ShapeStyle::from(&col).filled())),
                )
                .map_err(draw_err)?;
            if !labelled {
                legend(a);
            }
        }
    }
    if c.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 12))
            .position(if c.log_y && !c.vlines.is_empty() {
                SeriesLabelPosition::LowerRight
            } else if c.vlines.is_empty() {
                SeriesLabelPosition::UpperLeft
            } else {
                SeriesLabelPosition::MiddleRight
            })
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Viridis-like colour map, t in [0, 1].
pub fn colormap(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (65.0, 68.0, 135.0),
        (42.0, 120.0, 142.0),
        (34.0, 168.0, 132.0),
        (122.0, 209.0, 81.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (ANCHORS.len() - 1) as f64;
    let i = (s.floor() as usize).min(ANCHORS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let l = |p: f64, q: f64| (p + f * (q - p)).round().clamp(0.0, 255.0) as u8;
    RGBColor(l(a.0, b.0), l(a.1, b.1), l(a.2, b.2))
}

fn cell_edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 0 {
        return vec![0.0, 1.0];
    }
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for i in 0..n - 1 {
        e.push(0.5 * (c[i] + c[i + 1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

fn draw_heat_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    h: &HeatMap,
) -> Result<(), ValidationError>
where
    DB::ErrorType: 'static,
{
    let (main, bar) = root.split_horizontally(WIDTH - 110);
    let xe = cell_edges(&h.x);
    let ye = cell_edges(&h.y);
    let val = |z: f64| {
        if h.log_z {
            if z > 0.0 {
                z.log10()
            } else {
                f64::NAN
            }
        } else {
            z
        }
    };
    let zr = finite_range(h.z.iter().flat_map(|r| r.iter().map(|&z| val(z)))).unwrap_or((0.0, 1.0));
    let norm = |z: f64| {
        let v = val(z);
        if v.is_finite() {
            (v - zr.0) / (zr.1 - zr.0)
        } else {
            0.0
        }
    };
    let mut chart = ChartBuilder::on(&main)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(draw_err)?;
    let xfmt = |v: &f64| fmt_tick(*v);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc(h.y_label.as_str())
        .x_label_formatter(&xfmt)
        .y_label_formatter(&xfmt)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(draw_err)?;
    let mut rects = Vec::new();
    for (iy, row) in h.z.iter().enumerate() {
        for (ix, &z) in row.iter().enumerate() {
            if ix + 1 >= xe.len() || iy + 1 >= ye.len() {
                continue;
            }
            rects.push(Rectangle::new(
                [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                colormap(norm(z)).filled(),
            ));
        }
    }
    chart.draw_series(rects).map_err(draw_err)?;

    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(56)
        .margin_right(8)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..1.0, zr.0..zr.1)
        .map_err(draw_err)?;
    let zfmt = |v: &f64| {
        if h.log_z {
            log_tick(*v)
        } else {
            fmt_tick(*v)
        }
    };
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(h.z_label.as_str())
        .y_label_formatter(&zfmt)
        .label_style(("sans-serif", 11))
        .axis_desc_style(("sans-serif", 12))
        .draw()
        .map_err(draw_err)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|i| {
        let a = zr.0 + (zr.1 - zr.0) * i as f64 / steps as f64;
        let b = zr.0 + (zr.1 - zr.0) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colormap((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_chart_renders_text_markers_and_csv() {
        let x: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 1.0 + v * v).collect();
        let f = Figure::line(
            "t",
            "Test spectrum",
            LineChart::new("frequency (Hz)", "amplitude (m/s²)")
                .with(Series::line("a", x.clone(), y.clone()))
                .with_vlines(vec![VLine::new(36.0, "f_c")])
                .log_y(true),
        );
        let svg = f.to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("frequency (Hz)"));
        assert!(svg.contains("f_c"));
        assert!(svg.contains("Test spectrum"));
        let csv = f.to_csv();
        assert_eq!(csv.lines().count(), 1 + 100 + 1);
        assert!(csv.contains("marker:f_c,3.6e1,"));
    }

    #[test]
    fn decimation_keeps_extremes() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y = vec![0.0; n];
        y[12_345] = 5.0;
        y[54_321] = -7.0;
        let d = decimate_for_drawing(&x, &y);
        assert!(d.len() <= MAX_DRAWN_POINTS);
        assert!(d.iter().any(|p| p.1 == 5.0));
        assert!(d.iter().any(|p| p.1 == -7.0));
    }

    #[test]
    fn heat_map_renders() {
        let h = HeatMap {
            x_label: "t (s)".into(),
            y_label: "angle (deg)".into(),
            z_label: "Q (N)".into(),
            x: vec![0.0, 1.0, 2.0],
            y: vec![0.0, 10.0],
            z: vec![vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0]],
            log_z: false,
        };
        let svg = Figure::heat("h", "map", HeatMap { ..h }).to_svg().unwrap();
        assert!(svg.contains("angle (deg)"));
        assert!(colormap(0.0) == RGBColor(68, 1, 84));
        assert_eq!(log_tick(0.5), "3.16");
        assert_eq!(log_tick(2.0), "100");
        assert_eq!(log_tick(-1.0), "0.1");
        assert_eq!(log_tick(-5.0), "1.00e-5");
        assert!(colormap(1.0) == RGBColor(253, 231, 37));
    }
}
