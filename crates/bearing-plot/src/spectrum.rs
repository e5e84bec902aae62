//! Envelope-spectrum charts, built the same way for the report and for `bearing analyze --plot`.

use super::{LineChart, MarkStyle, Series, VLine};

/// Y-axis title of envelope spectra in the units `units` (e.g. "m/s²", "g").
pub fn envelope_y_label(units: &str) -> String {
    format!("envelope amplitude ({units})")
}

/// A single-sided amplitude spectrum with bins `k · bin_width_hz` from 0 up to `max_hz` (bins
/// beyond the data are not invented), log-y, x axis fixed to `[0, max_hz]`, series `name`.
pub fn spectrum_chart(
    bin_width_hz: f64,
    amplitude: &[f64],
    max_hz: f64,
    name: &str,
    y_label: &str,
) -> LineChart {
    let n = if bin_width_hz > 0.0 && max_hz.is_finite() && max_hz > 0.0 {
        ((max_hz / bin_width_hz) as usize)
            .saturating_add(1)
            .min(amplitude.len())
    } else {
        0
    };
    let f: Vec<f64> = (0..n).map(|k| k as f64 * bin_width_hz).collect();
    LineChart::new("frequency (Hz)", y_label)
        .with(Series::line(name, f, amplitude[..n].to_vec()))
        .log_y(true)
        .x_range(0.0, max_hz)
}

/// Upper end of a spectrum plot that shows every marker line with a margin:
/// `(1 + margin) ×` the highest finite line, at least `floor_hz`, at most `ceiling_hz`.
pub fn covering_max_hz(marks: &[VLine], margin: f64, floor_hz: f64, ceiling_hz: f64) -> f64 {
    let top = marks
        .iter()
        .map(|v| v.x)
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    ((1.0 + margin) * top).max(floor_hz).min(ceiling_hz)
}

/// The unlabelled sideband lines `carrier ± k·spacing`, k = 1..=orders, of family `family`
/// (lines at or below 0 Hz are left out).
pub fn sideband_marks(carrier_hz: f64, spacing_hz: f64, orders: u32, family: u8) -> Vec<VLine> {
    (1..=orders)
        .flat_map(|k| {
            let d = f64::from(k) * spacing_hz;
            [carrier_hz - d, carrier_hz + d]
        })
        .filter(|&f| f > 0.0)
        .map(|f| VLine::sideband(f, family))
        .collect()
}

/// The legend text of sideband family `name` with orders 1..=orders, e.g.
/// `"sidebands BPFI±SHAFT (k = 1…2)"`, as a legend entry for [`LineChart::with_mark_legend`].
pub fn sideband_legend(name: &str, orders: u32, family: u8) -> (MarkStyle, String) {
    let ks = if orders <= 1 {
        "k = 1".to_string()
    } else {
        format!("k = 1…{orders}")
    };
    (
        MarkStyle::Sideband(family),
        format!("sidebands {name} ({ks})"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spectrum_chart_stops_at_max_hz_and_data() {
        let a = vec![1.0; 100];
        let c = spectrum_chart(0.5, &a, 10.0, "s", "y");
        assert_eq!(c.series[0].x.len(), 21);
        assert_eq!(c.series[0].x[20], 10.0);
        let c = spectrum_chart(0.5, &a, 1e6, "s", "y");
        assert_eq!(c.series[0].x.len(), 100);
        assert_eq!(spectrum_chart(0.0, &a, 10.0, "s", "y").series[0].x.len(), 0);
    }

    #[test]
    fn covering_range_and_sidebands() {
        let m = vec![VLine::new(162.2, "BPFI"), VLine::new(324.4, "2×BPFI")];
        assert!((covering_max_hz(&m, 0.1, 50.0, 6000.0) - 356.84).abs() < 1e-9);
        assert_eq!(covering_max_hz(&m, 0.1, 50.0, 300.0), 300.0);
        assert_eq!(covering_max_hz(&[], 0.1, 50.0, 300.0), 50.0);
        let s = sideband_marks(162.0, 30.0, 2, 1);
        let xs: Vec<f64> = s.iter().map(|v| v.x).collect();
        assert_eq!(xs, vec![132.0, 192.0, 102.0, 222.0]);
        assert!(s
            .iter()
            .all(|v| v.style == MarkStyle::Sideband(1) && v.label.is_empty()));
        assert_eq!(sideband_marks(10.0, 6.0, 2, 0).len(), 3);
        assert_eq!(
            sideband_legend("BPFI±SHAFT", 2, 1).1,
            "sidebands BPFI±SHAFT (k = 1…2)"
        );
    }
}
