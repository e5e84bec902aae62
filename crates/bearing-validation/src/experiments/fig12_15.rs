//! Figs. 12–15: sweep of the stiffness change factor ξ (±0.8ξ … ±1.5ξ, ξ = 0.1) at f_ce = 100 N
//! and 1 N — acceleration RMS and the 1× f_b sideband family.

use super::load_case::light;
use crate::analysis::{self, envelope_analysis, readout, SidebandReadout, LSQ_NAME};
use crate::claims::{nums, spearman, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::plot::{Figure, LineChart, Series};
use crate::simulation::Simulation;
use rayon::prelude::*;

/// ξ sweep.
pub struct Fig12_15;

/// Multiples of the paper's ξ = 0.1 swept (each with both signs).
pub const MULTIPLES: [f64; 8] = [0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5];
/// The paper's ξ.
pub const XI: f64 = super::scenarios::XI;
/// "Grows": Spearman ρ(|ξ|, RMS) at least this, for each sign.
pub const GROWS_RHO: f64 = 0.9;
/// "Sign barely matters": |RMS(+ξ) − RMS(−ξ)| / RMS(+ξ) at most this.
pub const SIGN_REL: f64 = 0.10;
/// "Pattern unchanged": Spearman ρ of each ξ's 5 family amplitudes against ξ = +0.1, at least.
pub const PATTERN_RHO: f64 = 0.9;
/// The two out-of-balance amplitudes (N), Figs. 12/14 and 13/15.
pub const F_CE: [f64; 2] = [100.0, 1.0];

fn xis() -> Vec<f64> {
    let mut v: Vec<f64> = MULTIPLES.iter().rev().map(|m| -m * XI).collect();
    v.extend(MULTIPLES.iter().map(|m| m * XI));
    v
}

fn request(cfg: &Config, f_ce: f64, xi: f64) -> Simulation {
    let mut s = light(cfg, f_ce);
    super::scenarios::set_xi(&mut s.scenario, xi);
    s.scenario.name = format!("light f_ce={f_ce} N, ξ={xi:+.3}");
    s
}

struct Point {
    xi: f64,
    rms: f64,
    ro: SidebandReadout,
}

impl Experiment for Fig12_15 {
    fn id(&self) -> &'static str {
        "fig12_15"
    }
    fn title(&self) -> &'static str {
        "Stiffness change factor ξ: vibration energy and sideband pattern"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 12–15"
    }
    fn paper_shows(&self) -> &'static str {
        "Sweeping the stiffness change factor from ±0.8ξ to ±1.5ξ at f_ce = 100 N and 1 N: the acceleration RMS \
         grows with |ξ| (a stronger friction fault puts more energy into the bearing), positive and negative ξ give \
         nearly the same RMS, and the pattern of the sideband family around 1× f_b hardly changes with ξ."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        F_CE.iter()
            .flat_map(|&f| xis().into_iter().map(move |x| (f, x)))
            .map(|(f, x)| request(cfg, f, x))
            .collect()
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        for (fi, &f_ce) in F_CE.iter().enumerate() {
            let figs = if fi == 0 {
                ("fig12", "fig14")
            } else {
                ("fig13", "fig15")
            };
            let pts = points(cfg, f_ce)?;
            rms_figure_and_claims(&pts, f_ce, figs.0, &mut out);
            pattern_figure_and_claim(&pts, f_ce, figs.1, &mut out);
            for p in &pts {
                out.golden
                    .scalar(format!("f_ce={f_ce} ξ={:+.3} rms", p.xi), p.rms);
                for (k, n) in NAMES.iter().enumerate() {
                    out.golden
                        .scalar(format!("f_ce={f_ce} ξ={:+.3} A({n})", p.xi), pattern(p)[k]);
                }
            }
        }
        Ok(out)
    }
}

/// The lines of the 1× f_b sideband family, lowest first.
const NAMES: [&str; 5] = ["f_b−2f_c", "f_b−f_c", "f_b", "f_b+f_c", "f_b+2f_c"];

/// The amplitudes of the family [`NAMES`] at one ξ.
fn pattern(p: &Point) -> [f64; 5] {
    [
        p.ro.lsq.lower[1],
        p.ro.lsq.lower[0],
        p.ro.lsq.carrier,
        p.ro.lsq.upper[0],
        p.ro.lsq.upper[1],
    ]
}

/// RMS and sideband read-out at every ξ of the sweep, at `f_ce`.
fn points(cfg: &Config, f_ce: f64) -> Result<Vec<Point>, ValidationError> {
    xis()
        .par_iter()
        .map(|&xi| {
            let r = cfg.cache.get(&request(cfg, f_ce, xi))?;
            let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
            let ro = readout(&ea, r.ball_spin_hz, r.cage_hz)?;
            Ok(Point {
                xi,
                rms: analysis::rms(&r.accel_x),
                ro,
            })
        })
        .collect()
}

/// The claims' reading at `f_ce`.
fn reading(f_ce: f64) -> String {
    format!("default (model.md), f_ce = {f_ce} N")
}

/// Fig. 12 or 13 (`fig`): RMS against |ξ| for both signs, and its two claims.
fn rms_figure_and_claims(pts: &[Point], f_ce: f64, fig: &str, out: &mut ExperimentOutput) {
    let pos: Vec<&Point> = pts.iter().filter(|p| p.xi > 0.0).collect();
    let neg: Vec<&Point> = pts.iter().filter(|p| p.xi < 0.0).rev().collect();
    let mags: Vec<f64> = pos.iter().map(|p| p.xi).collect();
    let rms_pos: Vec<f64> = pos.iter().map(|p| p.rms).collect();
    let rms_neg: Vec<f64> = neg.iter().map(|p| p.rms).collect();
    out.figures.push(Figure::line(
        format!("{fig}_rms_fce{f_ce}"),
        format!("Fig. {} — RMS of ẍ vs |ξ|, f_ce = {f_ce} N", &fig[3..]),
        LineChart::new("|ξ| (-)", "RMS of ẍ (m/s²)")
            .with(Series::line_markers("+ξ", mags.clone(), rms_pos.clone()))
            .with(Series::line_markers("−ξ", mags.clone(), rms_neg.clone())),
    ));
    let reading = reading(f_ce);
    let rho_p = spearman(&mags, &rms_pos).unwrap_or(f64::NAN);
    let rho_n = spearman(&mags, &rms_neg).unwrap_or(f64::NAN);
    out.claims.push(Claim::new(
        format!("fig{}.rms_grows_fce{f_ce}", &fig[3..]),
        "Acceleration RMS grows with |ξ|",
        &reading,
        format!("Spearman ρ(|ξ|, RMS) ≥ {GROWS_RHO} for +ξ and for −ξ"),
        "RMS of ẍ (record decimated to 50 kHz)",
        format!(
            "ρ(+ξ) = {rho_p:.3}, ρ(−ξ) = {rho_n:.3}; RMS(+ξ) = {}, RMS(−ξ) = {} m/s²",
            nums(&rms_pos),
            nums(&rms_neg)
        ),
        Verdict::from_bool(rho_p >= GROWS_RHO && rho_n >= GROWS_RHO),
    ));
    let rel: Vec<f64> = rms_pos
        .iter()
        .zip(&rms_neg)
        .map(|(a, b)| (a - b).abs() / a)
        .collect();
    let worst = rel.iter().cloned().fold(0.0, f64::max);
    out.claims.push(Claim::new(
        format!("fig{}.sign_barely_matters_fce{f_ce}", &fig[3..]),
        "The sign of ξ barely changes the RMS",
        &reading,
        format!("max |RMS(+ξ) − RMS(−ξ)| / RMS(+ξ) ≤ {SIGN_REL}"),
        "RMS of ẍ",
        format!("relative differences {} (max {:.3})", nums(&rel), worst),
        Verdict::from_bool(worst <= SIGN_REL),
    ));
}

/// Fig. 14 or 15 (`fig`): the sideband family against ξ, and the claim that its pattern holds.
fn pattern_figure_and_claim(pts: &[Point], f_ce: f64, fig: &str, out: &mut ExperimentOutput) {
    let x: Vec<f64> = pts.iter().map(|p| p.xi).collect();
    let mut chart = LineChart::new("ξ (-)", "envelope line amplitude (m/s²)").log_y(true);
    // No ξ between −0.08 and +0.08 is simulated: the lines break there (steps are 0.01).
    for (k, n) in NAMES.iter().enumerate() {
        chart = chart.with(
            Series::line_markers(*n, x.clone(), pts.iter().map(|p| pattern(p)[k]).collect())
                .max_gap(0.5 * XI),
        );
    }
    out.figures.push(Figure::line(
        format!("{fig}_sidebands_fce{f_ce}"),
        format!(
            "Fig. {} — 1× f_b sideband family vs ξ (least squares), f_ce = {f_ce} N",
            &fig[3..]
        ),
        chart,
    ));
    let reference = pts
        .iter()
        .find(|p| (p.xi - XI).abs() < 1e-12)
        .map(pattern)
        .unwrap_or([f64::NAN; 5]);
    let rhos: Vec<f64> = pts
        .iter()
        .map(|p| spearman(&pattern(p), &reference).unwrap_or(f64::NAN))
        .collect();
    let min_rho = rhos.iter().cloned().fold(f64::INFINITY, f64::min);
    let resolved = pts.iter().all(|p| p.ro.lsq.resolved);
    out.claims.push(Claim::new(
        format!("fig{}.pattern_unchanged_fce{f_ce}", &fig[3..]),
        "The sideband pattern around 1× f_b is almost unchanged by ξ",
        reading(f_ce),
        format!("Spearman ρ(family(ξ), family(+0.1)) ≥ {PATTERN_RHO} for every ξ (5 lines f_b−2f_c … f_b+2f_c)"),
        LSQ_NAME,
        format!("ρ per ξ {} (min {min_rho:.3}); ξ = {}", nums(&rhos), nums(&x)),
        if resolved { Verdict::from_bool(min_rho >= PATTERN_RHO) } else { Verdict::NotEvaluated("sidebands not resolved".into()) },
    ));
}
