//! The one style of every figure: sizes, fonts, colours, tick labels, text widths.

use plotters::style::RGBColor;

/// Canvas width (px).
pub(crate) const WIDTH: u32 = 900;
/// Height of the plot body of a single line chart or a heat map (axes, ticks, axis titles), px.
pub(crate) const BODY_H: u32 = 430;
/// Height of the plot body of one panel of a stacked figure, px.
pub(crate) const PANEL_BODY_H: u32 = 300;
/// Outer margin of a plot body, px.
pub(crate) const MARGIN: u32 = 12;
/// Height of the x tick/title area, px.
pub(crate) const X_AREA: u32 = 44;
/// Width of the y tick/title area, px.
pub(crate) const Y_AREA: u32 = 76;
/// Font family of all text.
pub(crate) const FONT: &str = "sans-serif";
/// Caption font size (plotters units; the SVG font-size is this / 1.24).
pub(crate) const CAPTION_SIZE: f64 = 18.0;
/// Tick-label font size.
pub(crate) const TICK_SIZE: f64 = 13.0;
/// Axis-title font size.
pub(crate) const AXIS_SIZE: f64 = 15.0;
/// Marker-label and legend font size.
pub(crate) const LABEL_SIZE: f64 = 13.0;
/// Height of one row of marker labels or legend entries, px.
pub(crate) const ROW_H: f64 = 16.0;
/// Maximum points per drawn polyline; longer series are min/max-decimated for drawing only.
pub(crate) const MAX_DRAWN_POINTS: usize = 4000;

/// Series colours: Tableau 10, ten distinct hues, in this order.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];
/// Characteristic marker lines.
pub(crate) const MARK_GREY: RGBColor = RGBColor(110, 110, 110);
/// Marker-line labels and leaders.
pub(crate) const LABEL_GREY: RGBColor = RGBColor(60, 60, 60);
/// Light mesh lines.
pub(crate) const MESH_GREY: RGBColor = RGBColor(235, 235, 235);

/// Colour of series `i` (wraps after ten series).
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Estimated rendered width (px) of `s` at plotters font size `size`: the SVG font-size is
/// `size / 1.24`, and 0.64 em per character covers the average advance of DejaVu Sans / Arial /
/// Liberation Sans for mixed text, so labels laid out with it do not touch.
pub(crate) fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * 0.64 * size / 1.24
}

/// Splits `text` into lines of at most `max_px` estimated width at font `size` (at word
/// boundaries; a single long word stays whole).
pub(crate) fn wrap(text: &str, size: f64, max_px: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for w in text.split_whitespace() {
        let cand = if cur.is_empty() {
            w.to_string()
        } else {
            format!("{cur} {w}")
        };
        if !cur.is_empty() && text_width(&cand, size) > max_px {
            lines.push(std::mem::take(&mut cur));
            cur = w.to_string();
        } else {
            cur = cand;
        }
    }
    if !cur.is_empty() || lines.is_empty() {
        lines.push(cur);
    }
    lines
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

/// Label of a tick on a log axis at log10 value `lv`: the tick sits at 10^lv, which plotters
/// chooses as a round number of log10 units (e.g. 10^0.5 = 3.16), so three significant digits
/// are printed to label the position truthfully.
pub(crate) fn log_tick(lv: f64) -> String {
    let v = 10f64.powf(lv);
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let d = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
        trim_zeros(format!("{v:.d$}"))
    } else {
        format!("{v:.2e}")
    }
}

fn trim_zeros(t: String) -> String {
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// Label of a tick on a linear axis.
pub(crate) fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        trim_zeros(format!("{v:.2}"))
    } else {
        trim_zeros(format!("{v:.4}"))
    }
}

/// Tick label of `v` on an axis spanning `span` (log axes: `v` is log10 of the value).
pub(crate) fn axis_tick(v: f64, log: bool, span: f64) -> String {
    if log {
        log_tick(v)
    } else if v.abs() < 1e-9 * span {
        "0".into()
    } else {
        fmt_tick(v)
    }
}
