//! Figs. 27–32 (waveforms and envelope spectra at f_ce = 1.2, 8, 60 N) and Figs. 33–34 (sideband
//! ratios R_L, R_U against f_ce from 1 to 100 N).

use super::common::{fmt_ratios, zoom_figure};
use super::load_case::light;
use crate::analysis::{
    self, envelope_analysis, golden_spectrum, readout, SidebandReadout, LSQ_NAME, PEAK_NAME,
};
use crate::claims::{monotonicity, nums, spearman, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::plot::{Figure, LineChart, Series};
use crate::simulation::Simulation;
use rayon::prelude::*;

/// Waveforms and envelopes at three f_ce.
pub struct Fig27_32;
/// Sideband ratios over f_ce.
pub struct Fig33_34;

/// f_ce of Figs. 27–32 (N).
pub const WAVEFORM_FCE: [f64; 3] = [1.2, 8.0, 60.0];
/// f_ce sweep of Figs. 33–34 (N).
pub const SWEEP_FCE: [f64; 9] = [1.0, 1.2, 2.0, 4.0, 8.0, 15.0, 30.0, 60.0, 100.0];
/// "Highly positively correlated": Spearman ρ(f_ce, R) at least this.
pub const CORR_RHO: f64 = 0.8;

impl Experiment for Fig27_32 {
    fn id(&self) -> &'static str {
        "fig27_32"
    }
    fn title(&self) -> &'static str {
        "Waveforms and envelope spectra at f_ce = 1.2, 8 and 60 N"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 27–32"
    }
    fn paper_shows(&self) -> &'static str {
        "As the out-of-balance force grows from 1.2 N through 8 N to 60 N, the second-order cage sidebands around the \
         ball-spin line become more and more dominant, which the paper links to the growing variation of the load \
         region."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        WAVEFORM_FCE.iter().map(|&f| light(cfg, f)).collect()
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let res: Vec<(f64, SidebandReadout)> = WAVEFORM_FCE
            .par_iter()
            .map(|&f| -> Result<_, ValidationError> {
                let r = cfg.cache.get(&light(cfg, f))?;
                let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
                Ok((f, readout(&ea, r.ball_spin_hz, r.cage_hz)?))
            })
            .collect::<Result<_, _>>()?;
        for (i, &f) in WAVEFORM_FCE.iter().enumerate() {
            let r = cfg.cache.get(&light(cfg, f))?;
            let (fb, fc, fvc) = (r.ball_spin_hz, r.cage_hz, r.vc_hz);
            let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
            let (fw, fe) = (27 + 2 * i, 28 + 2 * i);
            out.figures.push(Figure::line(
                format!("fig{fw}_waveform_fce{f}"),
                format!("Fig. {fw} — ẍ at f_ce = {f} N (first 0.1 s)"),
                analysis::waveform_chart(&r.accel_x, r.fs_hz, 0.1, "ẍ (m/s²)", "ẍ"),
            ));
            out.figures.push(Figure::line(
                format!("fig{fe}_envelope_fce{f}"),
                format!("Fig. {fe} — envelope spectrum of ẍ at f_ce = {f} N"),
                analysis::envelope_chart(
                    &ea,
                    600.0,
                    analysis::markers(fb, fc, fvc, true),
                    "envelope spectrum (Hann)",
                ),
            ));
            out.figures.push(zoom_figure(
                &format!("fig{fe}_zoom_fce{f}"),
                &format!("Fig. {fe} (zoom) — f_b ± k f_c at f_ce = {f} N"),
                &ea,
                fb,
                fc,
                &res[i].1,
            ));
            out.golden
                .spectra
                .push(golden_spectrum(&format!("f_ce={f}"), &ea, fb, fc, fvc)?);
        }
        let rl: Vec<f64> = res.iter().map(|r| r.1.lsq.r_l).collect();
        let ru: Vec<f64> = res.iter().map(|r| r.1.lsq.r_u).collect();
        let mono = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
        let resolved = res.iter().all(|r| r.1.lsq.resolved);
        let detail: Vec<String> = res
            .iter()
            .map(|(f, r)| format!("{f} N: {}", fmt_ratios(&r.lsq)))
            .collect();
        out.claims.push(Claim::new(
            "fig27_32.second_order_grows",
            "The 2nd-order sidebands become more prominent as f_ce grows (1.2 → 8 → 60 N)",
            "default (model.md)",
            "R_L and R_U both increase strictly from 1.2 to 8 to 60 N",
            LSQ_NAME,
            format!(
                "R_L = {}, R_U = {} at f_ce = {}; {}",
                nums(&rl),
                nums(&ru),
                nums(&WAVEFORM_FCE),
                detail.join(" | ")
            ),
            if resolved {
                Verdict::from_bool(mono(&rl) && mono(&ru))
            } else {
                Verdict::NotEvaluated("sidebands not resolved".into())
            },
        ));
        for (f, r) in &res {
            out.golden.scalar(format!("f_ce={f} R_L"), r.lsq.r_l);
            out.golden.scalar(format!("f_ce={f} R_U"), r.lsq.r_u);
        }
        Ok(out)
    }
}

impl Experiment for Fig33_34 {
    fn id(&self) -> &'static str {
        "fig33_34"
    }
    fn title(&self) -> &'static str {
        "Sideband ratios R_L and R_U against the out-of-balance force"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 33–34"
    }
    fn paper_shows(&self) -> &'static str {
        "The ratio of the second- to the first-order sideband around 1× f_b, lower (R_L) and upper (R_U), computed \
         for f_ce from 1 to 100 N, rises with f_ce: not linearly, but with a strong positive correlation, which the \
         paper proposes as an index of the severity of the cage friction fault."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        SWEEP_FCE.iter().map(|&f| light(cfg, f)).collect()
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let res: Vec<SidebandReadout> = SWEEP_FCE
            .par_iter()
            .map(|&f| -> Result<_, ValidationError> {
                let r = cfg.cache.get(&light(cfg, f))?;
                let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
                readout(&ea, r.ball_spin_hz, r.cage_hz)
            })
            .collect::<Result<_, _>>()?;
        let x = SWEEP_FCE.to_vec();
        for (side, fig) in [("lower", 33), ("upper", 34)] {
            let lower = side == "lower";
            let pick = |r: &analysis::Ratios| if lower { r.r_l } else { r.r_u };
            let sym = if lower { "R_L" } else { "R_U" };
            let lsq: Vec<f64> = res.iter().map(|r| pick(&r.lsq)).collect();
            let pk: Vec<f64> = res.iter().map(|r| pick(&r.peak)).collect();
            out.figures
                .push(sideband_figure(&res, &x, side, fig, &lsq, &pk));
            push_ratio_claims(&mut out, &res, &x, fig, sym, &lsq, &pk);
            for (f, v) in x.iter().zip(&lsq) {
                out.golden.scalar(format!("f_ce={f} {sym}"), *v);
            }
        }
        Ok(out)
    }
}

/// Figs. 33/34 for one side (`"lower"` or `"upper"`): the two sideband amplitudes (top panel)
/// and their ratio by both estimators (bottom panel) against f_ce.
fn sideband_figure(
    res: &[SidebandReadout],
    x: &[f64],
    side: &str,
    fig: u32,
    lsq: &[f64],
    pk: &[f64],
) -> Figure {
    let lower = side == "lower";
    let amp = |r: &analysis::Ratios, k: usize| if lower { r.lower[k] } else { r.upper[k] };
    let sym = if lower { "R_L" } else { "R_U" };
    let sgn = if lower { "−" } else { "+" };
    let x = x.to_vec();
    let lsq = lsq.to_vec();
    let pk = pk.to_vec();
    // As in the paper's Figs. 33/34: the two sidebands and their ratio in one figure,
    // here as two panels over a shared f_ce axis; one colour per quantity (the paper
    // draws the sidebands blue and the ratio red).
    let x_label = "out-of-balance amplitude f_ce (N, log scale)";
    let amplitudes = LineChart::new(x_label, "envelope line amplitude (m/s²)")
        .log_x(true)
        .log_y(true)
        .with(
            Series::line_markers(
                format!("A(f_b{sgn}f_c), least squares"),
                x.clone(),
                res.iter().map(|r| amp(&r.lsq, 0)).collect(),
            )
            .colour(0),
        )
        .with(
            Series::line_markers(
                format!("A(f_b{sgn}2f_c), least squares"),
                x.clone(),
                res.iter().map(|r| amp(&r.lsq, 1)).collect(),
            )
            .colour(7),
        );
    let ratio = LineChart::new(x_label, format!("{sym} (-)"))
        .log_x(true)
        .log_y(true)
        .with(
            Series::line_markers(format!("{sym}, least squares"), x.clone(), lsq.clone()).colour(1),
        )
        .with(
            Series::line_markers(format!("{sym}, peak search ±2 Hz"), x.clone(), pk.clone())
                .colour(3),
        );
    Figure::panels(
        format!("fig{fig}_{side}_sidebands"),
        format!(
            "Fig. {fig} — {side} sidebands around 1× f_b vs f_ce: A(f_b{sgn}f_c) and \
             A(f_b{sgn}2f_c) (top), {sym} = A(f_b{sgn}2f_c)/A(f_b{sgn}f_c) (bottom)"
        ),
        vec![amplitudes, ratio],
    )
}

/// The claims that `sym` rises with f_ce, by least squares and by the peak-search contrast.
fn push_ratio_claims(
    out: &mut ExperimentOutput,
    res: &[SidebandReadout],
    x: &[f64],
    fig: u32,
    sym: &str,
    lsq: &[f64],
    pk: &[f64],
) {
    let rho = spearman(x, lsq).unwrap_or(f64::NAN);
    let (up, down) = monotonicity(lsq);
    let rho_pk = spearman(x, pk).unwrap_or(f64::NAN);
    let resolved = res.iter().all(|r| r.lsq.resolved);
    out.claims.push(Claim::new(
        format!("fig{fig}.{sym}_rises"),
        format!("{sym} rises with f_ce (strong positive correlation, not necessarily linear)"),
        "default (model.md)",
        format!("Spearman ρ(f_ce, {sym}) ≥ {CORR_RHO}"),
        LSQ_NAME,
        format!(
            "ρ = {rho:.3}; {up} rises / {down} falls over {} steps; {sym} = {} at f_ce = {} N",
            lsq.len() - 1,
            nums(lsq),
            nums(x)
        ),
        if resolved {
            Verdict::from_bool(rho >= CORR_RHO)
        } else {
            Verdict::NotEvaluated("sidebands not resolved".into())
        },
    ));
    out.claims.push(Claim::new(
        format!("fig{fig}.{sym}_rises.peak_search"),
        format!("{sym} rises with f_ce — contrast estimator"),
        "default (model.md)",
        format!("Spearman ρ(f_ce, {sym}) ≥ {CORR_RHO}"),
        PEAK_NAME,
        format!("ρ = {rho_pk:.3}; {sym} = {}", nums(pk)),
        Verdict::from_bool(rho_pk >= CORR_RHO),
    ));
}
