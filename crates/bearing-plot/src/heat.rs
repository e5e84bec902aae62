//! Heat maps with a colour bar, optional custom y tick labels and an outlined cell range.

use super::line::{caption_block, draw_caption};
use super::style::{
    axis_tick, colormap, fmt_tick, log_tick, AXIS_SIZE, BODY_H, FONT, MARGIN, TICK_SIZE, WIDTH,
    X_AREA, Y_AREA,
};
use super::{draw_err, HeatMap};
use crate::PlotError;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Width of the colour-bar column (px).
const BAR_W: u32 = 110;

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

/// The colour scale: value transform (log10 or identity) and its finite range.
#[derive(Debug, Clone, Copy)]
struct Scale {
    log: bool,
    lo: f64,
    hi: f64,
}

impl Scale {
    fn new(h: &HeatMap) -> Self {
        let mut s = Scale {
            log: h.log_z,
            lo: 0.0,
            hi: 1.0,
        };
        let (lo, hi) =
            h.z.iter()
                .flatten()
                .map(|&z| s.val(z))
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
        if lo.is_finite() {
            let pad = if hi > lo { 0.0 } else { 0.5 };
            (s.lo, s.hi) = (lo - pad, hi + pad);
        }
        s
    }
    fn val(&self, z: f64) -> f64 {
        match (self.log, z > 0.0) {
            (false, _) => z,
            (true, true) => z.log10(),
            (true, false) => f64::NAN,
        }
    }
    fn norm(&self, z: f64) -> f64 {
        let v = self.val(z);
        if v.is_finite() {
            (v - self.lo) / (self.hi - self.lo)
        } else {
            0.0
        }
    }
}

/// Renders a heat map under `caption` as an SVG document.
pub(crate) fn render(caption: &str, h: &HeatMap) -> Result<String, PlotError> {
    let (cap, cap_h) = caption_block(caption);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, cap_h + BODY_H)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw_caption(&root, &cap)?;
        let body = root.clone().shrink((0, cap_h), (WIDTH, BODY_H));
        let (main, bar) = body.split_horizontally(WIDTH - BAR_W);
        let scale = Scale::new(h);
        draw_cells(&root, &main, h, &scale)?;
        draw_colour_bar(&bar, h, &scale)?;
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

fn draw_cells(
    root: &Area<'_>,
    main: &Area<'_>,
    h: &HeatMap,
    scale: &Scale,
) -> Result<(), PlotError> {
    let xe = cell_edges(&h.x);
    let ye = cell_edges(&h.y);
    let mut chart = ChartBuilder::on(main)
        .margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(draw_err)?;
    let (xspan, yspan) = (xe[xe.len() - 1] - xe[0], ye[ye.len() - 1] - ye[0]);
    let xfmt = |v: &f64| axis_tick(*v, false, xspan);
    let yfmt = |v: &f64| axis_tick(*v, false, yspan);
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc(h.y_label.as_str())
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, AXIS_SIZE));
    if !h.y_ticks.is_empty() {
        mesh.y_labels(0);
    }
    mesh.draw().map_err(draw_err)?;
    let mut rects = Vec::new();
    for (iy, row) in h.z.iter().enumerate().take(ye.len() - 1) {
        for (ix, &z) in row.iter().enumerate().take(xe.len() - 1) {
            rects.push(Rectangle::new(
                [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
                colormap(scale.norm(z)).filled(),
            ));
        }
    }
    chart.draw_series(rects).map_err(draw_err)?;
    if let Some([x0, x1, y0, y1]) = h.highlight {
        for (col, w) in [(WHITE, 3), (RED, 1)] {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    ShapeStyle::from(&col).stroke_width(w),
                )))
                .map_err(draw_err)?;
        }
    }
    draw_y_ticks(root, &chart, h, xe[0])
}

/// Custom y tick labels (right-aligned left of the axis) with short tick marks.
fn draw_y_ticks(
    root: &Area<'_>,
    chart: &Chart<'_, '_>,
    h: &HeatMap,
    x_left: f64,
) -> Result<(), PlotError> {
    let font = (FONT, TICK_SIZE)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Right, VPos::Center));
    for (y, text) in &h.y_ticks {
        let (px, py) = chart.backend_coord(&(x_left, *y));
        root.draw(&PathElement::new(vec![(px - 5, py), (px, py)], BLACK))
            .map_err(draw_err)?;
        root.draw(&Text::new(text.clone(), (px - 8, py), font.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_colour_bar(bar: &Area<'_>, h: &HeatMap, s: &Scale) -> Result<(), PlotError> {
    let mut cb = ChartBuilder::on(bar)
        .margin_top(MARGIN)
        .margin_bottom(MARGIN + X_AREA)
        .margin_right(8)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..1.0, s.lo..s.hi)
        .map_err(draw_err)?;
    let zfmt = |v: &f64| if s.log { log_tick(*v) } else { fmt_tick(*v) };
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(h.z_label.as_str())
        .y_label_formatter(&zfmt)
        .label_style((FONT, 11))
        .axis_desc_style((FONT, 12))
        .draw()
        .map_err(draw_err)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|i| {
        let a = s.lo + (s.hi - s.lo) * i as f64 / steps as f64;
        let b = s.lo + (s.hi - s.lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colormap((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(draw_err)?;
    Ok(())
}
