//! Pieces shared by the experiments: sideband read-outs, their claims, and spectrum figures.

use crate::analysis::{self, EnvelopeAnalysis, Ratios, SidebandReadout, LSQ_NAME, PEAK_NAME};
use crate::claims::{num, Claim, Verdict};
use crate::plot::{Figure, LineChart, Series};

/// Formats a ratio read-out: amplitudes and R_L, R_U.
pub fn fmt_ratios(r: &Ratios) -> String {
    format!(
        "A(f_b−2f_c) = {}, A(f_b−f_c) = {}, A(f_b+f_c) = {}, A(f_b+2f_c) = {} m/s²; R_L = {}, R_U = {}{}",
        num(r.lower[1]),
        num(r.lower[0]),
        num(r.upper[0]),
        num(r.upper[1]),
        num(r.r_l),
        num(r.r_u),
        if r.resolved { "" } else { " (NOT resolved)" }
    )
}

/// Verdict of a predicate on a read-out that must be resolved to mean anything.
pub fn resolved_verdict(r: &Ratios, pred: bool) -> Verdict {
    if r.resolved {
        Verdict::from_bool(pred)
    } else {
        Verdict::NotEvaluated(
            "sidebands not resolved from their neighbours in this record length".into(),
        )
    }
}

/// Claims "2nd-order sidebands above 1st" (`second_above = true`) or the opposite, by the primary
/// estimator, plus the contrast estimator's numbers as a separate row.
pub fn sideband_order_claims(
    id: &str,
    statement: &str,
    reading: &str,
    ro: &SidebandReadout,
    second_above: bool,
) -> Vec<Claim> {
    let pred_text = if second_above {
        "R_L > 1 and R_U > 1 (around 1× f_b)"
    } else {
        "R_L < 1 and R_U < 1 (around 1× f_b)"
    };
    let p = |r: &Ratios| {
        if second_above {
            r.r_l > 1.0 && r.r_u > 1.0
        } else {
            r.r_l < 1.0 && r.r_u < 1.0
        }
    };
    vec![
        Claim::new(
            id,
            statement,
            reading,
            pred_text,
            LSQ_NAME,
            fmt_ratios(&ro.lsq),
            resolved_verdict(&ro.lsq, p(&ro.lsq)),
        ),
        Claim::new(
            format!("{id}.peak_search"),
            format!("{statement} — contrast estimator"),
            reading,
            pred_text,
            PEAK_NAME,
            fmt_ratios(&ro.peak),
            Verdict::from_bool(p(&ro.peak)),
        ),
    ]
}

/// Zoom on the 1× f_b family: envelope spectrum (linear) with the LSQ and peak-search amplitudes.
pub fn zoom_figure(
    id: &str,
    caption: &str,
    ea: &EnvelopeAnalysis,
    fb: f64,
    fc: f64,
    ro: &SidebandReadout,
) -> Figure {
    let lo = fb - 3.0 * fc;
    let hi = fb + 3.0 * fc;
    let df = ea.spectrum.axis.bin_width_hz();
    let k0 = (lo / df).floor().max(0.0) as usize;
    let k1 = ((hi / df).ceil() as usize).min(ea.spectrum.amplitude.len().saturating_sub(1));
    let f: Vec<f64> = (k0..=k1).map(|k| k as f64 * df).collect();
    let a: Vec<f64> = ea.spectrum.amplitude[k0..=k1].to_vec();
    let sb = vec![fb - 2.0 * fc, fb - fc, fb, fb + fc, fb + 2.0 * fc];
    let lsq = ro.lsq.amplitudes_in_order().to_vec();
    let pk = ro.peak.amplitudes_in_order().to_vec();
    let mut marks = analysis::markers(fb, fc, 9.0 * fc, true);
    marks.retain(|v| v.x >= lo && v.x <= hi);
    Figure::line(
        id,
        caption,
        LineChart::new("frequency (Hz)", "envelope amplitude (m/s²)")
            .with(Series::line("envelope spectrum (Hann)", f, a))
            .with(Series::markers("least squares", sb.clone(), lsq))
            .with(Series::markers("peak search ±2 Hz", sb, pk))
            .with_vlines(marks)
            .x_range(lo, hi),
    )
}
