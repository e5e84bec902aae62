//! Line charts and stacked panels: axes, marker lines with their label rows, series, legend.
//!
//! Each chart is planned before anything is drawn ([`Plan`]): the axis ranges, the merged
//! marker labels and their rows (which fix the height of the label band above the plot), and
//! the legend rows below the plot. The canvas height is the sum, so the plot itself keeps its
//! size however many labels or legend entries a chart has.

use super::layout::{flow, rows_used, stack_labels, Placed, MIN_SEPARATION};
use super::style::{
    axis_tick, series_colour, text_width, wrap, AXIS_SIZE, BODY_H, CAPTION_SIZE, FONT, LABEL_GREY,
    LABEL_SIZE, MARGIN, MARK_GREY, MAX_DRAWN_POINTS, MESH_GREY, PANEL_BODY_H, ROW_H, TICK_SIZE,
    WIDTH, X_AREA, Y_AREA,
};
use super::{draw_err, LineChart, MarkStyle, Series, SeriesStyle};
use crate::PlotError;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

type Root<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Left edge of the plotting area (px).
const PLOT_LEFT: f64 = (MARGIN + Y_AREA) as f64;
/// Width of the plotting area (px).
const PLOT_W: f64 = (WIDTH - 2 * MARGIN - Y_AREA) as f64;
/// Gap between the plot's top edge and the first label row (px).
const LEADER_GAP: f64 = 6.0;
/// Width of a legend swatch (px).
const SWATCH_W: f64 = 22.0;

/// The axis transforms (log10 or identity) and the drawn ranges, in transformed units.
#[derive(Debug, Clone, Copy)]
struct Axes {
    log_x: bool,
    log_y: bool,
    xr: (f64, f64),
    yr: (f64, f64),
}

fn tr(log: bool, v: f64) -> f64 {
    match (log, v > 0.0) {
        (false, _) => v,
        (true, true) => v.log10(),
        (true, false) => f64::NAN,
    }
}

fn valid(r: (f64, f64)) -> (f64, f64) {
    if r.0.is_finite() && r.1.is_finite() && r.1 > r.0 {
        r
    } else {
        (0.0, 1.0)
    }
}

fn finite_range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
        return Some((lo - pad, hi + pad));
    }
    Some((lo, hi))
}

impl Axes {
    fn tx(&self, x: f64) -> f64 {
        tr(self.log_x, x)
    }
    fn ty(&self, y: f64) -> f64 {
        tr(self.log_y, y)
    }
    fn in_x(&self, x: f64) -> bool {
        let t = self.tx(x);
        t >= self.xr.0 && t <= self.xr.1
    }

    /// The x range of `c` alone (transformed units).
    fn x_range_of(c: &LineChart) -> (f64, f64) {
        let xr = match c.x_range {
            Some((a, b)) => (tr(c.log_x, a), tr(c.log_x, b)),
            None => finite_range(
                c.series
                    .iter()
                    .flat_map(|s| s.x.iter().map(|&x| tr(c.log_x, x))),
            )
            .unwrap_or((0.0, 1.0)),
        };
        let pad = if c.log_x { 0.03 * (xr.1 - xr.0) } else { 0.0 };
        valid((xr.0 - pad, xr.1 + pad))
    }

    fn new(c: &LineChart, shared_x: Option<(f64, f64)>) -> Self {
        let mut a = Axes {
            log_x: c.log_x,
            log_y: c.log_y,
            xr: shared_x.unwrap_or_else(|| Self::x_range_of(c)),
            yr: (0.0, 1.0),
        };
        let yr = match c.y_range {
            Some((lo, hi)) => (a.ty(lo), a.ty(hi)),
            None => {
                let r = finite_range(c.series.iter().flat_map(|s| {
                    s.x.iter()
                        .zip(&s.y)
                        .filter(|(x, _)| a.in_x(**x))
                        .map(|(_, &y)| a.ty(y))
                }))
                .unwrap_or((0.0, 1.0));
                let pad = 0.05 * (r.1 - r.0);
                let stems = c.series.iter().any(|s| s.style == SeriesStyle::Stems);
                if !c.log_y && r.0 >= 0.0 && stems {
                    (0.0, r.1 + pad)
                } else {
                    (r.0 - pad, r.1 + pad)
                }
            }
        };
        a.yr = valid(yr);
        a
    }

    /// Predicted pixel column of data abscissa `x` (plotters maps the plotting area linearly).
    fn px(&self, x: f64) -> f64 {
        PLOT_LEFT + (self.tx(x) - self.xr.0) / (self.xr.1 - self.xr.0) * PLOT_W
    }
}

/// One label above the plot: the text of one or more coincident marker lines.
#[derive(Debug, Clone)]
struct Label {
    /// Data abscissa of the (first) line.
    x: f64,
    text: String,
    width: f64,
    placed: Placed,
}

fn same_x(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

/// Labels of the marker lines inside the x range: lines at the same abscissa share one label
/// ("A = B"); lines closer than the layout can separate (< [`MIN_SEPARATION`] px) share one
/// label "A / B". Then the labels are stacked in rows.
fn plan_labels(c: &LineChart, axes: &Axes) -> Vec<Label> {
    let mut marks: Vec<(f64, &str)> = c
        .vlines
        .iter()
        .filter(|v| v.x.is_finite() && axes.in_x(v.x) && !v.label.is_empty())
        .map(|v| (v.x, v.label.as_str()))
        .collect();
    marks.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut groups: Vec<(f64, f64, String, Vec<&str>)> = Vec::new();
    for (x, label) in marks {
        match groups.last_mut() {
            Some((x0, xl, text, names)) if axes.px(x) - axes.px(*x0) < MIN_SEPARATION => {
                if !names.contains(&label) {
                    text.push_str(if same_x(*xl, x) { " = " } else { " / " });
                    text.push_str(label);
                    names.push(label);
                }
                *xl = x;
            }
            _ => groups.push((x, x, label.to_string(), vec![label])),
        }
    }
    let xs: Vec<f64> = groups.iter().map(|g| axes.px(g.0)).collect();
    let widths: Vec<f64> = groups
        .iter()
        .map(|g| text_width(&g.2, LABEL_SIZE) + 4.0)
        .collect();
    let placed = stack_labels(&xs, &widths, 4.0, WIDTH as f64 - 4.0);
    groups
        .into_iter()
        .zip(widths)
        .zip(placed)
        .map(|(((x, _, text, _), width), placed)| Label {
            x,
            text,
            width,
            placed,
        })
        .collect()
}

/// What a legend entry shows before its text.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Series(SeriesStyle, RGBColor),
    Mark(MarkStyle),
}

#[derive(Debug, Clone)]
struct LegendItem {
    swatch: Swatch,
    text: String,
    row: usize,
    left: f64,
}

fn plan_legend(c: &LineChart) -> Vec<LegendItem> {
    let mut items: Vec<(Swatch, String)> = c
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .map(|(i, s)| {
            (
                Swatch::Series(s.style, series_colour(s.colour.unwrap_or(i))),
                s.name.clone(),
            )
        })
        .collect();
    items.extend(
        c.mark_legend
            .iter()
            .map(|(m, t)| (Swatch::Mark(*m), t.clone())),
    );
    let widths: Vec<f64> = items
        .iter()
        .map(|(_, t)| SWATCH_W + 6.0 + text_width(t, LABEL_SIZE))
        .collect();
    let placed = flow(&widths, PLOT_W, 18.0);
    items
        .into_iter()
        .zip(placed)
        .map(|((swatch, text), (row, left))| LegendItem {
            swatch,
            text,
            row,
            left,
        })
        .collect()
}

/// A chart planned for drawing.
struct Plan<'c> {
    chart: &'c LineChart,
    axes: Axes,
    labels: Vec<Label>,
    legend: Vec<LegendItem>,
    body_h: u32,
    /// Draw the x-axis title (panels: only the bottom one).
    x_title: bool,
}

impl<'c> Plan<'c> {
    fn new(chart: &'c LineChart, shared_x: Option<(f64, f64)>, body_h: u32, x_title: bool) -> Self {
        let axes = Axes::new(chart, shared_x);
        Self {
            chart,
            labels: plan_labels(chart, &axes),
            legend: plan_legend(chart),
            axes,
            body_h,
            x_title,
        }
    }
    fn label_rows(&self) -> usize {
        rows_used(&self.labels.iter().map(|l| l.placed).collect::<Vec<_>>())
    }
    fn header_h(&self) -> u32 {
        match self.label_rows() {
            0 => 0,
            r => (r as f64 * ROW_H + LEADER_GAP) as u32,
        }
    }
    fn legend_h(&self) -> u32 {
        match self.legend.iter().map(|l| l.row + 1).max() {
            None => 0,
            Some(r) => (r as f64 * ROW_H + 8.0) as u32,
        }
    }
    fn height(&self) -> u32 {
        self.header_h() + self.body_h + self.legend_h()
    }

    /// Draws the chart with its top edge at canvas row `y0`.
    fn draw(&self, root: &Root<'_>, y0: u32) -> Result<(), PlotError> {
        let body = root
            .clone()
            .shrink((0, y0 + self.header_h()), (WIDTH, self.body_h));
        let (xr, yr) = (self.axes.xr, self.axes.yr);
        // A panel without the x-axis title needs room for the tick labels only.
        let x_area = if self.x_title { X_AREA } else { X_AREA - 18 };
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(x_area)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(draw_err)?;
        self.draw_mesh(&mut chart)?;
        self.draw_marks(&mut chart)?;
        for (i, s) in self.chart.series.iter().enumerate() {
            draw_series(
                &mut chart,
                &self.axes,
                series_colour(s.colour.unwrap_or(i)),
                s,
            )?;
        }
        self.draw_labels(root, &chart)?;
        let legend_top = (y0 + self.header_h() + self.body_h) as f64;
        draw_legend(root, &self.legend, legend_top)
    }

    fn draw_mesh(&self, chart: &mut Chart<'_, '_>) -> Result<(), PlotError> {
        let a = self.axes;
        let xfmt = |v: &f64| axis_tick(*v, a.log_x, a.xr.1 - a.xr.0);
        let yfmt = |v: &f64| axis_tick(*v, a.log_y, a.yr.1 - a.yr.0);
        chart
            .configure_mesh()
            .x_desc(if self.x_title {
                self.chart.x_label.as_str()
            } else {
                ""
            })
            .y_desc(self.chart.y_label.as_str())
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(MESH_GREY)
            .draw()
            .map_err(draw_err)
    }

    /// The marker lines across the plot (drawn first, so the data lies over them).
    fn draw_marks(&self, chart: &mut Chart<'_, '_>) -> Result<(), PlotError> {
        let a = self.axes;
        for v in self
            .chart
            .vlines
            .iter()
            .filter(|v| v.x.is_finite() && a.in_x(v.x))
        {
            let x = a.tx(v.x);
            let (size, gap, col) = match v.style {
                MarkStyle::Line => (4, 3, MARK_GREY),
                MarkStyle::Sideband(g) => (2, 3, series_colour(g as usize + 1)),
            };
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x, a.yr.0), (x, a.yr.1)],
                    size,
                    gap,
                    ShapeStyle::from(&col).stroke_width(1),
                ))
                .map_err(draw_err)?;
        }
        Ok(())
    }

    /// Labels in their rows above the plot, each with a vertical leader from the plot's top
    /// edge (where its marker line ends) to the label.
    fn draw_labels(&self, root: &Root<'_>, chart: &Chart<'_, '_>) -> Result<(), PlotError> {
        let a = self.axes;
        let leader = ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1);
        let font = (FONT, LABEL_SIZE).into_font().color(&LABEL_GREY);
        for l in &self.labels {
            let (px, top) = chart.backend_coord(&(a.tx(l.x), a.yr.1));
            let centre = top as f64 - LEADER_GAP - (l.placed.row as f64 + 0.5) * ROW_H;
            let end = (centre + 0.5 * ROW_H - 2.0).round() as i32;
            root.draw(&PathElement::new(vec![(px, top), (px, end)], leader))
                .map_err(draw_err)?;
            // The estimated width is generous: a label pushed to one side of its leader is
            // anchored at that side, so the text starts (or ends) right at the leader.
            let (left, w) = (l.placed.left, l.width);
            let at = (a.px(l.x) - left) / w;
            let (h, tx) = if at < 0.3 {
                (HPos::Left, left + 1.0)
            } else if at > 0.7 {
                (HPos::Right, left + w - 1.0)
            } else {
                (HPos::Center, left + 0.5 * w)
            };
            let style = font.clone().pos(Pos::new(h, VPos::Center));
            root.draw(&Text::new(
                l.text.clone(),
                (tx.round() as i32, centre.round() as i32),
                style,
            ))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}

/// Splits the points of `s` into the runs drawn as one polyline each: a run ends at a point
/// outside the x range or not finite (after the axis transforms), and between points farther
/// apart than `s.max_gap`.
fn runs(s: &Series, a: &Axes) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut last_x = f64::NAN;
    for (&x, &y) in s.x.iter().zip(&s.y) {
        let p = (a.tx(x), a.ty(y));
        let ok = a.in_x(x) && p.0.is_finite() && p.1.is_finite();
        let jump = s.max_gap.is_some_and(|g| (x - last_x).abs() > g);
        if (!ok || jump) && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        if ok {
            cur.push(p);
            last_x = x;
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn draw_series(
    chart: &mut Chart<'_, '_>,
    a: &Axes,
    col: RGBColor,
    s: &Series,
) -> Result<(), PlotError> {
    let runs = runs(s, a);
    match s.style {
        SeriesStyle::Line | SeriesStyle::LineMarkers => {
            let width = if s.style == SeriesStyle::Line { 1 } else { 2 };
            for run in &runs {
                chart
                    .draw_series(LineSeries::new(
                        decimate_for_drawing(run),
                        ShapeStyle::from(&col).stroke_width(width),
                    ))
                    .map_err(draw_err)?;
            }
        }
        SeriesStyle::Stems => {
            let base = a.yr.0;
            chart
                .draw_series(runs.iter().flatten().map(|&(x, y)| {
                    PathElement::new(
                        vec![(x, base), (x, y)],
                        ShapeStyle::from(&col).stroke_width(1),
                    )
                }))
                .map_err(draw_err)?;
        }
        SeriesStyle::Markers => {}
    }
    if matches!(s.style, SeriesStyle::Markers | SeriesStyle::LineMarkers) {
        chart
            .draw_series(
                runs.iter()
                    .flatten()
                    .map(|&p| Circle::new(p, 3, ShapeStyle::from(&col).filled())),
            )
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The legend below the plot, aligned with the plot's left edge, starting at canvas row `top`.
fn draw_legend(root: &Root<'_>, items: &[LegendItem], top: f64) -> Result<(), PlotError> {
    let font = (FONT, LABEL_SIZE)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for it in items {
        let x0 = (PLOT_LEFT + it.left) as i32;
        let yc = (top + (it.row as f64 + 0.5) * ROW_H) as i32;
        draw_swatch(root, it.swatch, x0, yc)?;
        root.draw(&Text::new(
            it.text.clone(),
            (x0 + SWATCH_W as i32 + 6, yc),
            font.clone(),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_swatch(root: &Root<'_>, sw: Swatch, x0: i32, yc: i32) -> Result<(), PlotError> {
    let w = SWATCH_W as i32;
    match sw {
        Swatch::Series(style, col) => {
            let line = ShapeStyle::from(&col).stroke_width(2);
            if style == SeriesStyle::Stems {
                root.draw(&PathElement::new(
                    vec![(x0 + w / 2, yc + 6), (x0 + w / 2, yc - 6)],
                    line,
                ))
                .map_err(draw_err)?;
            }
            if matches!(style, SeriesStyle::Line | SeriesStyle::LineMarkers) {
                root.draw(&PathElement::new(vec![(x0, yc), (x0 + w, yc)], line))
                    .map_err(draw_err)?;
            }
            if matches!(style, SeriesStyle::Markers | SeriesStyle::LineMarkers) {
                root.draw(&Circle::new(
                    (x0 + w / 2, yc),
                    3,
                    ShapeStyle::from(&col).filled(),
                ))
                .map_err(draw_err)?;
            }
        }
        Swatch::Mark(m) => {
            let (seg, gap, col) = match m {
                MarkStyle::Line => (4, 3, MARK_GREY),
                MarkStyle::Sideband(g) => (2, 3, series_colour(g as usize + 1)),
            };
            let mut x = x0;
            while x < x0 + w {
                let e = (x + seg).min(x0 + w);
                root.draw(&PathElement::new(
                    vec![(x, yc), (e, yc)],
                    ShapeStyle::from(&col).stroke_width(2),
                ))
                .map_err(draw_err)?;
                x += seg + gap;
            }
        }
    }
    Ok(())
}

/// Min/max decimation of a polyline for drawing: keeps the visual envelope of dense waveforms.
pub(crate) fn decimate_for_drawing(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = p.len();
    if n <= MAX_DRAWN_POINTS {
        return p.to_vec();
    }
    let buckets = MAX_DRAWN_POINTS / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1).min(n);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if p[i].1 < p[imin].1 {
                imin = i;
            }
            if p[i].1 > p[imax].1 {
                imax = i;
            }
        }
        let (first, second) = (imin.min(imax), imin.max(imax));
        out.push(p[first]);
        if second != first {
            out.push(p[second]);
        }
    }
    out
}

/// The x range shared by all panels (transformed units), `None` for a single chart.
fn shared_x(charts: &[LineChart]) -> Option<(f64, f64)> {
    if charts.len() < 2 {
        return None;
    }
    charts
        .iter()
        .map(Axes::x_range_of)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// Caption lines (wrapped to the canvas) and the height they take.
fn caption_lines(caption: &str) -> (Vec<String>, u32) {
    let lines = wrap(caption, CAPTION_SIZE, WIDTH as f64 - 40.0);
    let h = 12 + 22 * lines.len() as u32;
    (lines, h)
}

/// Draws the caption centred at the top of `root`.
pub(crate) fn draw_caption(root: &Root<'_>, lines: &[String]) -> Result<(), PlotError> {
    let font = (FONT, CAPTION_SIZE)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (k, l) in lines.iter().enumerate() {
        root.draw(&Text::new(
            l.clone(),
            ((WIDTH / 2) as i32, 8 + 22 * k as i32),
            font.clone(),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Renders one chart (or panels sharing the x axis) under `caption` as an SVG document.
pub(crate) fn render(caption: &str, charts: &[LineChart]) -> Result<String, PlotError> {
    let shared = shared_x(charts);
    let body_h = if charts.len() > 1 {
        PANEL_BODY_H
    } else {
        BODY_H
    };
    let plans: Vec<Plan<'_>> = charts
        .iter()
        .enumerate()
        .map(|(k, c)| Plan::new(c, shared, body_h, k + 1 == charts.len()))
        .collect();
    let (cap, cap_h) = caption_lines(caption);
    let height = cap_h + plans.iter().map(Plan::height).sum::<u32>();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw_caption(&root, &cap)?;
        let mut y0 = cap_h;
        for p in &plans {
            p.draw(&root, y0)?;
            y0 += p.height();
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// Caption lines and height, for the heat map.
pub(crate) fn caption_block(caption: &str) -> (Vec<String>, u32) {
    caption_lines(caption)
}

#[cfg(test)]
pub(crate) fn runs_for_test(s: &Series, log_x: bool) -> usize {
    let c = LineChart::new("x", "y").with(s.clone()).log_x(log_x);
    runs(s, &Axes::new(&c, None)).len()
}
