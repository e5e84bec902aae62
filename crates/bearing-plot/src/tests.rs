use super::line::{decimate_for_drawing, runs_for_test};
use super::style::{log_tick, text_width, LABEL_SIZE, MAX_DRAWN_POINTS};
use super::*;
use plotters::style::RGBColor;

/// (x, y, text) of every `<text>` element of an SVG written by plotters.
fn texts(svg: &str) -> Vec<(f64, f64, String)> {
    let mut out = Vec::new();
    for part in svg.split("<text").skip(1) {
        let attr = |name: &str| -> f64 {
            let key = format!(" {name}=\"");
            let i = part.find(&key).map(|i| i + key.len()).unwrap_or(0);
            part[i..]
                .split('"')
                .next()
                .unwrap_or("")
                .parse()
                .unwrap_or(f64::NAN)
        };
        let body = part.split('>').nth(1).unwrap_or("");
        let text = body.split("</text").next().unwrap_or("").trim().to_string();
        out.push((attr("x"), attr("y"), text));
    }
    out
}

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
fn coincident_lines_share_one_label_and_close_ones_get_their_own_rows() {
    let f: Vec<f64> = (0..600).map(|k| k as f64).collect();
    let a = vec![1.0; 600];
    // The report's envelope markers at f_b = 141.77, f_c = 35.01 Hz (2 f_c and f_b − 2 f_c are
    // 1.73 Hz apart), plus two lines at one frequency.
    let (fb, fc) = (141.77, 35.01);
    let marks = vec![
        VLine::new(fc, "f_c"),
        VLine::new(2.0 * fc, "2f_c"),
        VLine::new(fb - 2.0 * fc, "f_b−2f_c"),
        VLine::new(fb - fc, "f_b−f_c"),
        VLine::new(fb, "f_b"),
        VLine::new(fb + fc, "f_b+f_c"),
        VLine::new(fb + 2.0 * fc, "f_b+2f_c"),
        VLine::new(300.0, "BPFO"),
        VLine::new(300.0, "FVC"),
    ];
    let c = LineChart::new("frequency (Hz)", "a")
        .with(Series::line("s", f, a))
        .with_vlines(marks)
        .x_range(0.0, 600.0);
    let svg = Figure::line("t", "t", c).to_svg().unwrap();
    let t = texts(&svg);
    assert_eq!(t.iter().filter(|e| e.2 == "BPFO = FVC").count(), 1, "{t:?}");
    assert!(!t.iter().any(|e| e.2 == "BPFO" || e.2 == "FVC"));
    let labels: Vec<&(f64, f64, String)> = t
        .iter()
        .filter(|e| e.2.starts_with("f_") || e.2.starts_with("2f") || e.2.starts_with("BPFO"))
        .collect();
    assert_eq!(labels.len(), 8, "{labels:?}");
    // No two label boxes (estimated widths, centred at x; rows 16 px) overlap.
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            let (wa, wb) = (text_width(&a.2, LABEL_SIZE), text_width(&b.2, LABEL_SIZE));
            let dx = (a.0 - b.0).abs() < 0.5 * (wa + wb);
            let dy = (a.1 - b.1).abs() < 12.0;
            assert!(!(dx && dy), "{a:?} overlaps {b:?}");
        }
    }
    let row = |s: &str| labels.iter().find(|e| e.2 == s).unwrap().1;
    assert_ne!(row("2f_c"), row("f_b−2f_c"));
}

#[test]
fn marker_lines_end_below_the_labels() {
    let c = LineChart::new("f (Hz)", "a")
        .with(Series::line("s", vec![0.0, 100.0], vec![1.0, 2.0]))
        .with_vlines(vec![VLine::new(50.0, "mid")]);
    let svg = Figure::line("t", "t", c).to_svg().unwrap();
    let label_y = texts(&svg).iter().find(|e| e.2 == "mid").unwrap().1;
    // Every drawn path point lies below the label's centre + half a row.
    for part in svg.split("points=\"").skip(1) {
        let pts = part.split('"').next().unwrap();
        for p in pts.split_whitespace() {
            let y: f64 = p.split(',').nth(1).unwrap().parse().unwrap();
            assert!(
                y >= label_y + 5.0,
                "path point {p} reaches the label at y = {label_y}"
            );
        }
    }
}

#[test]
fn gaps_break_the_line() {
    let x = vec![-0.15, -0.1, -0.08, 0.08, 0.1, 0.15];
    let y = vec![1.0; 6];
    let s = Series::line_markers("a", x.clone(), y.clone());
    assert_eq!(runs_for_test(&s, false), 1);
    assert_eq!(runs_for_test(&s.clone().max_gap(0.05), false), 2);
    let mut y2 = y;
    y2[4] = f64::NAN;
    assert_eq!(runs_for_test(&Series::line("b", x.clone(), y2), false), 2);
    // Non-positive abscissae on a log axis are dropped and break the line.
    assert_eq!(runs_for_test(&Series::line("c", x, vec![1.0; 6]), true), 1);
}

#[test]
fn palette_has_ten_distinct_colours_and_the_legend_sits_below_the_plot() {
    let mut seen: Vec<RGBColor> = Vec::new();
    for i in 0..10 {
        assert!(!seen.contains(&series_colour(i)), "colour {i} repeats");
        seen.push(series_colour(i));
    }
    let mut c = LineChart::new("t (s)", "angle (deg)").y_range(0.0, 360.0);
    for j in 0..9 {
        c = c.with(Series::markers(
            format!("#{}", j + 1),
            vec![0.0, 1.0],
            vec![10.0, 350.0],
        ));
    }
    let svg = Figure::line("t", "t", c).to_svg().unwrap();
    let t = texts(&svg);
    let axis_title = t.iter().find(|e| e.2 == "t (s)").unwrap().1;
    for j in 1..=9 {
        let e = t.iter().find(|e| e.2 == format!("#{j}")).unwrap();
        assert!(
            e.1 > axis_title,
            "legend entry #{j} at y = {} above the axis title",
            e.1
        );
    }
}

#[test]
fn decimation_keeps_extremes() {
    let n = 100_000;
    let mut p: Vec<(f64, f64)> = (0..n).map(|i| (i as f64, 0.0)).collect();
    p[12_345].1 = 5.0;
    p[54_321].1 = -7.0;
    let d = decimate_for_drawing(&p);
    assert!(d.len() <= MAX_DRAWN_POINTS);
    assert!(d.iter().any(|q| q.1 == 5.0));
    assert!(d.iter().any(|q| q.1 == -7.0));
}

#[test]
fn heat_map_renders_with_custom_ticks() {
    let h = HeatMap {
        x_label: "t (s)".into(),
        y_label: "level".into(),
        z_label: "Q (N)".into(),
        x: vec![0.0, 1.0, 2.0],
        y: vec![0.0, 1.0],
        z: vec![vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0]],
        log_z: false,
        y_ticks: vec![(0.0, "0".into()), (1.0, "1.6".into())],
        highlight: Some([0.5, 1.5, 0.5, 1.5]),
    };
    let svg = Figure::heat("h", "map", h).to_svg().unwrap();
    let t = texts(&svg);
    assert!(t.iter().any(|e| e.2 == "1.6"));
    assert!(t.iter().any(|e| e.2 == "level"));
    assert!(colormap(0.0) == RGBColor(68, 1, 84));
    assert!(colormap(1.0) == RGBColor(253, 231, 37));
    assert_eq!(log_tick(0.5), "3.16");
    assert_eq!(log_tick(2.0), "100");
    assert_eq!(log_tick(-1.0), "0.1");
    assert_eq!(log_tick(-5.0), "1.00e-5");
}

#[test]
fn panels_share_the_x_range_and_list_their_series_in_the_csv() {
    let top = LineChart::new("f_ce (N)", "A")
        .log_x(true)
        .with(Series::line("a", vec![1.0, 10.0], vec![1.0, 2.0]));
    let bottom = LineChart::new("f_ce (N)", "R")
        .log_x(true)
        .with(Series::line("r", vec![2.0, 100.0], vec![1.0, 2.0]));
    let f = Figure::panels("p", "two panels", vec![top, bottom]);
    let svg = f.to_svg().unwrap();
    let t = texts(&svg);
    // Both panels end at 100 on x: the tick "100" appears twice.
    assert_eq!(t.iter().filter(|e| e.2 == "100").count(), 2, "{t:?}");
    let csv = f.to_csv();
    assert!(csv.contains("panel 1: a,1e0,1e0"));
    assert!(csv.contains("panel 2: r,1e2,2e0"));
}
