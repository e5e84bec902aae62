//! Readings of the paper where it is ambiguous (model.md §3, §5.2, §8): the light-load sideband
//! claim (Figs. 8–9: R_L > 1 and R_U > 1 at f_ce = 100 N) under
//! * a sweep of θ_0 (10° … 340° in 30° steps; includes model.md's 100° = π − μ and 280°, which is
//!   the paper's printed δ sign at θ_0 = 100°),
//! * the paper's printed δ sign at θ_0 = π − μ (checked to equal the outer-race sign at θ_0 + π),
//! * φ = 5 rad instead of 5°,
//! * the horizontal channel ÿ instead of the paper's vertical ẍ.

use super::common::fmt_ratios;
use super::fce_sweep::{CORR_RHO, SWEEP_FCE};
use super::load_case::light;
use super::scenarios::{reading, set_phi};
use crate::analysis::{envelope_analysis, readout, SidebandReadout, LSQ_NAME};
use crate::claims::{monotonicity, nums, spearman};
use crate::claims::{num, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::plot::{Figure, HeatMap, LineChart, Series};
use crate::simulation::Simulation;
use bearing_dynamics::bearing_faults::Angle;
use bearing_dynamics::{Scenario, SignConvention, Theta0};
use rayon::prelude::*;

/// The readings experiment.
pub struct Readings;

/// f_ce of the light-load claim (N).
pub const F_CE: f64 = 100.0;

/// The number φ of Table 1 (5, read in degrees by default).
const PHI_PRINTED: f64 = 5.0;

/// θ_0 values of the sweep (deg).
pub fn theta0_sweep_deg() -> Vec<f64> {
    (0..12).map(|k| 10.0 + 30.0 * k as f64).collect()
}

/// The light-load case at `f_ce` under the reading `apply` makes, labelled by that reading; the
/// default case itself (label and all, so the simulation is shared) when `apply` changes nothing.
fn read_as(cfg: &Config, f_ce: f64, apply: impl Fn(&mut Scenario)) -> Simulation {
    let default = light(cfg, f_ce);
    let mut sim = default.clone();
    apply(&mut sim.scenario);
    if sim == default {
        return default;
    }
    sim.scenario.name = format!("light f_ce={f_ce} N, {}", reading(&sim.scenario));
    sim
}

fn sweep_req(cfg: &Config, deg: f64) -> Simulation {
    // 100° is the default θ_0 = π − μ: use the default reading so the simulation is shared.
    if (deg - 100.0).abs() < 1e-9 {
        light(cfg, F_CE)
    } else {
        read_as(cfg, F_CE, |sc| {
            sc.theta0 = Theta0::Explicit(Angle::Deg(deg))
        })
    }
}

/// The default light-load case at f_ce = 100 N, keeping ÿ as well.
fn channel_y_req(cfg: &Config) -> Simulation {
    let mut s = light(cfg, F_CE);
    s.keep_accel_y = true;
    s.scenario.name = format!("{} (with ÿ)", s.scenario.name);
    s
}

/// The paper's printed δ sign.
fn printed_sign(sc: &mut Scenario) {
    sc.sign_convention = SignConvention::Printed;
}

/// φ = 5 rad instead of 5°.
fn phi_radians(sc: &mut Scenario) {
    set_phi(sc, Angle::Rad(PHI_PRINTED));
}

/// model.md's reading, unchanged.
fn model_md(_: &mut Scenario) {}

/// The light-load case at `f_ce` under the printed δ sign.
fn printed_fce(cfg: &Config, f_ce: f64) -> Simulation {
    read_as(cfg, f_ce, printed_sign)
}

/// A named reading: its claim-id suffix, its description, and what it changes in the scenario.
type NamedReading = (&'static str, &'static str, fn(&mut Scenario));

fn named_readings() -> [NamedReading; 3] {
    [
        (
            "default",
            "model.md default: outer-race δ sign, θ₀ = π − μ = 100°, φ = 5°",
            model_md,
        ),
        (
            "printed_sign",
            "paper's printed δ sign, θ₀ = π − μ = 100°, φ = 5°",
            printed_sign,
        ),
        (
            "phi_radians",
            "outer-race δ sign, θ₀ = 100°, φ = 5 rad",
            phi_radians,
        ),
    ]
}

impl Experiment for Readings {
    fn id(&self) -> &'static str {
        "readings"
    }
    fn title(&self) -> &'static str {
        "Readings of the paper: θ₀, the sign of δ, the unit of φ"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 8–9 under other readings"
    }
    fn paper_shows(&self) -> &'static str {
        "The paper does not fix everything the light-load result depends on: it prints a contact deflection whose sign \
         describes a moving inner race, places the out-of-balance force 'opposite the fault balls' through θ₀ without \
         a number, and gives φ = 5 without a unit. This section shows the light-load sideband claim (second-order \
         above first-order sidebands at f_ce = 100 N) under each reading, so the reader sees which readings reproduce it."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        let mut v: Vec<Simulation> = theta0_sweep_deg()
            .into_iter()
            .map(|d| sweep_req(cfg, d))
            .collect();
        v.extend(
            named_readings()
                .into_iter()
                .map(|(_, _, apply)| read_as(cfg, F_CE, apply)),
        );
        v.extend(SWEEP_FCE.iter().map(|&f| printed_fce(cfg, f)));
        v.push(channel_y_req(cfg));
        v
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let th = theta0_sweep_deg();
        let sweep = theta0_sweep(cfg, &th, &mut out)?;
        let mut table = crate::table::Table::new(
            "readings",
            "Light-load sideband claim under each reading (f_ce = 100 N, least squares)",
            &["reading", "R_L", "R_U", "2nd-order above 1st"],
        );
        let mut printed = None;
        for (id, name, apply) in named_readings() {
            let s = read(cfg, &read_as(cfg, F_CE, apply))?;
            push_reading(&format!("readings.{id}"), name, &s, &mut table, &mut out);
            if id == "printed_sign" {
                printed = Some(s);
            }
        }
        // Channel reading: the horizontal acceleration ÿ of the default simulation (no new run).
        {
            let r = cfg.cache.get(&channel_y_req(cfg))?;
            let ea = envelope_analysis(&r.accel_y, r.fs_hz)?;
            let s = readout(&ea, r.ball_spin_hz, r.cage_hz)?;
            let name = "model.md default, but the horizontal channel ÿ instead of ẍ";
            push_reading("readings.channel_y", name, &s, &mut table, &mut out);
        }
        out.tables.push(table);
        out.notes.push(
            "The printed δ sign is the outer-race sign with every ball angle shifted by 180°: with θ₀ = π − μ it places the \
             fault balls on the unloaded side of the rotating out-of-balance force, so their stiffness pulses barely reach \
             the response (sideband amplitudes ~1e-4 m/s² instead of ~0.1–1 m/s²). The θ₀ sweep shows how the light-load \
             claim depends on where the force points relative to the fault balls."
                .into(),
        );
        // Consistency: the printed sign at θ₀ = 100° is the outer-race sign at θ₀ = 280°.
        if let (Some(p), Some(i)) = (printed, th.iter().position(|d| (*d - 280.0).abs() < 1e-9)) {
            out.claims.push(printed_equals_shift_claim(&p, &sweep[i]));
        }
        printed_sign_fce_sweep(cfg, &mut out)?;
        for (d, s) in th.iter().zip(&sweep) {
            out.golden.scalar(format!("θ0={d} R_L"), s.lsq.r_l);
            out.golden.scalar(format!("θ0={d} R_U"), s.lsq.r_u);
        }
        Ok(out)
    }
}

/// The sideband read-out of one simulation's ẍ.
fn read(cfg: &Config, sim: &Simulation) -> Result<SidebandReadout, ValidationError> {
    let r = cfg.cache.get(sim)?;
    let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
    readout(&ea, r.ball_spin_hz, r.cage_hz)
}

/// The θ₀ sweep at f_ce = 100 N: its two figures and its claim; returns the read-outs.
fn theta0_sweep(
    cfg: &Config,
    th: &[f64],
    out: &mut ExperimentOutput,
) -> Result<Vec<SidebandReadout>, ValidationError> {
    let sweep: Vec<SidebandReadout> = th
        .par_iter()
        .map(|&d| read(cfg, &sweep_req(cfg, d)))
        .collect::<Result<_, _>>()?;
    let rl: Vec<f64> = sweep.iter().map(|s| s.lsq.r_l).collect();
    let ru: Vec<f64> = sweep.iter().map(|s| s.lsq.r_u).collect();
    out.figures.push(Figure::line(
        "theta0_sweep_ratios",
        "Sideband ratios R_L, R_U at f_ce = 100 N vs θ₀ (outer-race δ sign; printed sign = θ₀ + 180°)",
        LineChart::new("θ₀ (deg)", "sideband ratio (-)")
            .with(Series::line_markers("R_L (least squares)", th.to_vec(), rl))
            .with(Series::line_markers("R_U (least squares)", th.to_vec(), ru))
            .with(Series::line("ratio = 1", vec![0.0, 360.0], vec![1.0, 1.0]))
            .with_vlines(vec![
                crate::plot::VLine::new(100.0, "model.md θ₀ = π − μ"),
                crate::plot::VLine::new(280.0, "printed δ sign at π − μ"),
            ])
            .log_y(true)
            .x_range(0.0, 360.0),
    ));
    out.figures.push(family_heat_map(th, &sweep));
    let holds_at: Vec<f64> = th
        .iter()
        .zip(&sweep)
        .filter(|(_, s)| s.lsq.r_l > 1.0 && s.lsq.r_u > 1.0)
        .map(|(d, _)| *d)
        .collect();
    let resolved = sweep.iter().all(|s| s.lsq.resolved);
    out.claims.push(Claim::new(
        "readings.theta0_all",
        "Light load (f_ce = 100 N): 2nd-order sidebands above 1st for every θ₀",
        "θ₀ swept 10°…340° (outer-race δ sign, φ = 5°)",
        "R_L > 1 and R_U > 1 at all 12 θ₀",
        LSQ_NAME,
        format!(
            "holds at θ₀ = {:?}° ({} of {})",
            holds_at,
            holds_at.len(),
            th.len()
        ),
        if resolved {
            Verdict::from_bool(holds_at.len() == th.len())
        } else {
            Verdict::NotEvaluated("not resolved".into())
        },
    ));
    Ok(sweep)
}

/// The 1× f_b sideband family amplitudes over the θ₀ sweep, as a heat map.
fn family_heat_map(th: &[f64], sweep: &[SidebandReadout]) -> Figure {
    let names = ["f_b−2f_c", "f_b−f_c", "f_b", "f_b+f_c", "f_b+2f_c"];
    Figure::heat(
        "theta0_sweep_family",
        "1× f_b sideband family amplitudes (log10, m/s²) vs θ₀ at f_ce = 100 N; rows: f_b−2f_c … f_b+2f_c",
        HeatMap {
            x_label: "θ₀ (deg)".into(),
            y_label: "line f_b + k f_c".into(),
            z_label: "amplitude (m/s², log)".into(),
            x: th.to_vec(),
            y: vec![-2.0, -1.0, 0.0, 1.0, 2.0],
            z: (0..5)
                .map(|k| {
                    sweep
                        .iter()
                        .map(|s| [s.lsq.lower[1], s.lsq.lower[0], s.lsq.carrier, s.lsq.upper[0], s.lsq.upper[1]][k])
                        .collect()
                })
                .collect(),
            log_z: true,
            y_ticks: names
                .iter()
                .enumerate()
                .map(|(k, n)| (k as f64 - 2.0, n.to_string()))
                .collect(),
            highlight: None,
        },
    )
}

/// One reading's row of the table, its claim and its golden numbers.
fn push_reading(
    id: &str,
    name: &str,
    s: &SidebandReadout,
    table: &mut crate::table::Table,
    out: &mut ExperimentOutput,
) {
    let ok = s.lsq.r_l > 1.0 && s.lsq.r_u > 1.0;
    table.push(vec![
        name.into(),
        num(s.lsq.r_l),
        num(s.lsq.r_u),
        if ok { "yes" } else { "no" }.into(),
    ]);
    out.claims.push(Claim::new(
        id,
        "Light load (f_ce = 100 N): 2nd-order sidebands above 1st",
        name,
        "R_L > 1 and R_U > 1",
        LSQ_NAME,
        fmt_ratios(&s.lsq),
        if s.lsq.resolved {
            Verdict::from_bool(ok)
        } else {
            Verdict::NotEvaluated("not resolved".into())
        },
    ));
    out.golden.scalar(format!("{name}: R_L"), s.lsq.r_l);
    out.golden.scalar(format!("{name}: R_U"), s.lsq.r_u);
}

/// The printed sign at θ₀ = 100° (`p`) against the outer-race sign at 280° (`o`).
fn printed_equals_shift_claim(p: &SidebandReadout, o: &SidebandReadout) -> Claim {
    let rel = ((p.lsq.r_l - o.lsq.r_l) / o.lsq.r_l)
        .abs()
        .max(((p.lsq.r_u - o.lsq.r_u) / o.lsq.r_u).abs());
    Claim::new(
        "readings.printed_equals_shift",
        "Consistency: the printed δ sign equals the outer-race sign with θ₀ shifted by 180° (model.md §3)",
        "printed sign at 100° vs outer-race sign at 280°",
        "R_L and R_U agree to 1e-6 relative",
        LSQ_NAME,
        format!("printed: R_L = {}, R_U = {}; shifted: R_L = {}, R_U = {}; max rel. diff {:.1e}", num(p.lsq.r_l), num(p.lsq.r_u), num(o.lsq.r_l), num(o.lsq.r_u), rel),
        Verdict::from_bool(rel <= 1e-6),
    )
}

/// The f_ce sweep of Figs. 33–34 under the printed sign, beside the default reading: its figure,
/// claims and golden numbers.
fn printed_sign_fce_sweep(cfg: &Config, out: &mut ExperimentOutput) -> Result<(), ValidationError> {
    let printed: Vec<SidebandReadout> = SWEEP_FCE
        .par_iter()
        .map(|&f| read(cfg, &printed_fce(cfg, f)))
        .collect::<Result<_, _>>()?;
    let default: Vec<SidebandReadout> = SWEEP_FCE
        .par_iter()
        .map(|&f| read(cfg, &light(cfg, f)))
        .collect::<Result<_, _>>()?;
    let x = SWEEP_FCE.to_vec();
    let col = |v: &[SidebandReadout], lower: bool| -> Vec<f64> {
        v.iter()
            .map(|s| if lower { s.lsq.r_l } else { s.lsq.r_u })
            .collect()
    };
    out.figures.push(Figure::line(
        "fce_sweep_by_sign",
        "R_L and R_U vs f_ce under model.md's δ sign and the paper's printed sign (θ₀ = π − μ, least squares)",
        LineChart::new("out-of-balance amplitude f_ce (N, log scale)", "sideband ratio (-)")
            .log_x(true)
            .log_y(true)
            .with(Series::line_markers("R_L, outer-race sign", x.clone(), col(&default, true)))
            .with(Series::line_markers("R_U, outer-race sign", x.clone(), col(&default, false)))
            .with(Series::line_markers("R_L, printed sign", x.clone(), col(&printed, true)))
            .with(Series::line_markers("R_U, printed sign", x.clone(), col(&printed, false)))
            .with(Series::line("ratio = 1", vec![1.0, 100.0], vec![1.0, 1.0])),
    ));
    let resolved = printed.iter().all(|s| s.lsq.resolved);
    for (lower, sym) in [(true, "R_L"), (false, "R_U")] {
        let v = col(&printed, lower);
        let rho = spearman(&x, &v).unwrap_or(f64::NAN);
        let (up, down) = monotonicity(&v);
        out.claims.push(Claim::new(
            format!("readings.printed_sign.{sym}_rises"),
            format!("{sym} rises with f_ce (Figs. 33–34)"),
            "paper's printed δ sign, θ₀ = π − μ = 100°, φ = 5°",
            format!("Spearman ρ(f_ce, {sym}) ≥ {CORR_RHO}"),
            LSQ_NAME,
            format!(
                "ρ = {rho:.3}; {up} rises / {down} falls; {sym} = {} at f_ce = {} N",
                nums(&v),
                nums(&x)
            ),
            if resolved {
                Verdict::from_bool(rho >= CORR_RHO)
            } else {
                Verdict::NotEvaluated("not resolved".into())
            },
        ));
        for (f, r) in x.iter().zip(&v) {
            out.golden
                .scalar(format!("printed sign f_ce={f} {sym}"), *r);
        }
    }
    Ok(())
}
