//! Figs. 16–21 (contact force of one ball; waterfall over f_ce) and Figs. 22–26 (load region over
//! time; areal map), from simulations that record every ball's contact force.
//!
//! Measures (our definitions, the paper gives none):
//! * the force of a ball is smoothed by a 1 ms moving average (this takes out the 0.1 ms stiffness
//!   pulses of the fault, which are not load distribution); its peaks are found by a hysteresis
//!   detector (a peak counts once the force has risen and fallen by 5 % of its maximum);
//!   *fluctuation* = (largest − smallest peak) / largest peak; *peaks per revolution* = peaks /
//!   cage revolutions in the record;
//! * the load region at a sample is the set of angles within ±180°/N of a ball with Q > 0;
//!   *instantaneous extent* = its size; *swept extent* = the angles covered at some time of the
//!   record; *centre* = the Q-weighted circular mean of the loaded balls' angles.

use super::load_case::{heavy, light};
use super::scenarios::with_forces;
use crate::claims::{num, nums, spearman, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::plot::{Figure, HeatMap, LineChart, Series};
use crate::simulation::{SimResult, Simulation};
use std::f64::consts::TAU;
use std::sync::Arc;

/// Contact forces (Figs. 16–21).
pub struct Fig16_21;
/// Load region (Figs. 22–26).
pub struct Fig22_26;

/// f_ce values of the waterfall / areal map (N).
pub const FCE: [f64; 9] = [1.0, 1.2, 2.0, 4.0, 8.0, 15.0, 30.0, 60.0, 100.0];
/// Smoothing window of the force (s).
pub const SMOOTH_S: f64 = 1e-3;
/// Hysteresis of the peak detector, fraction of the maximum force.
pub const PEAK_HYSTERESIS: f64 = 0.05;
/// "Constant peaks": fluctuation at most this.
pub const CONSTANT_FLUCT: f64 = 0.02;
/// Angle bins of the areal map.
pub const ANGLE_BINS: usize = 72;

fn cases(cfg: &Config) -> Vec<(String, Simulation)> {
    let mut v = vec![("heavy".to_string(), with_forces(heavy(cfg), cfg))];
    v.extend(
        FCE.iter()
            .map(|&f| (format!("f_ce={f} N"), with_forces(light(cfg, f), cfg))),
    );
    v
}

fn get(cfg: &Config, f: Option<f64>) -> Result<Arc<SimResult>, ValidationError> {
    let sim = match f {
        None => with_forces(heavy(cfg), cfg),
        Some(f) => with_forces(light(cfg, f), cfg),
    };
    Ok(cfg.cache.get(&sim)?)
}

/// The case of a figure: the heavy case `hv` already at hand (`f` = None), or a light case.
fn case_of(
    cfg: &Config,
    hv: &Arc<SimResult>,
    f: Option<f64>,
) -> Result<Arc<SimResult>, ValidationError> {
    match f {
        None => Ok(Arc::clone(hv)),
        Some(_) => get(cfg, f),
    }
}

/// Moving average over `w` samples (centred, shrinking at the ends).
pub fn smooth(x: &[f64], w: usize) -> Vec<f64> {
    let n = x.len();
    let h = w / 2;
    let mut c = vec![0.0; n + 1];
    for i in 0..n {
        c[i + 1] = c[i] + x[i];
    }
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(h);
            let b = (i + h + 1).min(n);
            (c[b] - c[a]) / (b - a) as f64
        })
        .collect()
}

/// Peak values by a hysteresis detector with threshold `h` (absolute): a peak is a maximum that
/// rose more than `h` above the preceding trough and then fell more than `h` below it. A partial
/// peak at the start (no trough before it) or at the end (no fall after it) is not counted.
pub fn hysteresis_peaks(x: &[f64], h: f64) -> Vec<f64> {
    let mut peaks = Vec::new();
    let Some(&first) = x.first() else {
        return peaks;
    };
    let mut seeking_peak = false;
    let (mut lo, mut hi) = (first, first);
    for &v in x {
        if seeking_peak {
            hi = hi.max(v);
            if hi - v > h {
                peaks.push(hi);
                seeking_peak = false;
                lo = v;
            }
        } else {
            lo = lo.min(v);
            if v - lo > h {
                seeking_peak = true;
                hi = v;
            }
        }
    }
    peaks
}

/// Peak statistics of one ball's force.
#[derive(Debug, Clone, Copy)]
pub struct PeakStats {
    /// Largest force (raw) (N).
    pub max_n: f64,
    /// (largest − smallest peak)/largest of the smoothed force; NaN with fewer than 2 peaks.
    pub fluctuation: f64,
    /// Peaks per cage revolution.
    pub per_revolution: f64,
}

/// Peak statistics of ball `j` (0-based).
pub fn peak_stats(r: &SimResult, j: usize) -> PeakStats {
    let q = &r.forces[j];
    let w = (SMOOTH_S * r.forces_fs_hz).round() as usize;
    let s = smooth(q, w.max(1));
    let max_s = s.iter().cloned().fold(0.0, f64::max);
    // Skip half a window at both ends (edge effects of the smoother).
    let cut = w.min(s.len() / 4);
    let peaks = hysteresis_peaks(&s[cut..s.len() - cut], PEAK_HYSTERESIS * max_s);
    let (hi, lo) = peaks
        .iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), &p| {
            (a.max(p), b.min(p))
        });
    let revs = (s.len() - 2 * cut) as f64 / r.forces_fs_hz * r.cage_hz;
    PeakStats {
        max_n: q.iter().cloned().fold(0.0, f64::max),
        fluctuation: if peaks.is_empty() {
            0.0
        } else {
            (hi - lo) / hi
        },
        per_revolution: peaks.len() as f64 / revs,
    }
}

fn force_chart(r: &SimResult, j: usize, periods: f64, name: &str) -> LineChart {
    let n = ((periods / r.cage_hz) * r.forces_fs_hz) as usize;
    let n = n.min(r.forces[j].len());
    let t: Vec<f64> = (0..n).map(|i| i as f64 / r.forces_fs_hz).collect();
    LineChart::new("time since start of record (s)", "contact force Q (N)").with(Series::line(
        name,
        t,
        r.forces[j][..n].to_vec(),
    ))
}

impl Experiment for Fig16_21 {
    fn id(&self) -> &'static str {
        "fig16_21"
    }
    fn title(&self) -> &'static str {
        "Ball–raceway contact forces under heavy and light load"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 16–21"
    }
    fn paper_shows(&self) -> &'static str {
        "Under the constant heavy load the contact force of a ball repeats with equal peaks. Under light load the \
         rotating out-of-balance force redistributes the load: the force peaks vary, grow with f_ce, and at large \
         f_ce a second peak per revolution appears. Waterfalls of balls #2 and #7 over f_ce show the force amplitude \
         growing with f_ce."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        cases(cfg).into_iter().map(|c| c.1).collect()
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        out.notes.push(
            "Definitions (ours; the paper gives none): the force is smoothed by a 1 ms moving average, which removes the \
             0.1 ms stiffness pulses; a peak is a maximum that rose and then fell by 5 % of the largest force; \
             fluctuation = (largest − smallest peak) / largest peak; peaks per revolution = peaks / cage revolutions."
                .into(),
        );
        let stats = force_figures(cfg, &mut out)?;
        peak_claims(&stats, &mut out);
        // Waterfalls of balls #2 and #7 over f_ce.
        let sweep: Vec<Arc<SimResult>> = FCE
            .iter()
            .map(|&f| get(cfg, Some(f)))
            .collect::<Result<_, _>>()?;
        for (ball, fig) in [(2usize, 20u32), (7, 21)] {
            waterfall(&sweep, ball, fig, &mut out);
        }
        for (l, s) in &stats {
            out.golden
                .scalar(format!("{l} Q2 fluctuation"), s.fluctuation);
        }
        Ok(out)
    }
}

/// The figure numbers of the heavy case (`first`) and the three light cases after it (f_ce =
/// 1.2, 8, 100 N), each with its f_ce (`None`: heavy).
const fn heavy_then_light(first: u32) -> [(u32, Option<f64>); 4] {
    [
        (first, None),
        (first + 1, Some(1.2)),
        (first + 2, Some(8.0)),
        (first + 3, Some(100.0)),
    ]
}

/// The heavy case and three light cases of Figs. 16 (heavy) and 17–19 (f_ce = 1.2, 8, 100 N).
const FORCE_FIGURES: [(u32, Option<f64>); 4] = heavy_then_light(16);

/// Figs. 16–19: the force of ball #2 in each case; returns each case's label and peak statistics.
fn force_figures(
    cfg: &Config,
    out: &mut ExperimentOutput,
) -> Result<Vec<(String, PeakStats)>, ValidationError> {
    let hv = get(cfg, None)?;
    let mut stats = Vec::new();
    for (fig, f) in FORCE_FIGURES {
        let r = case_of(cfg, &hv, f)?;
        let label = case_label(f);
        out.figures.push(Figure::line(
            format!("fig{fig}_force_ball2"),
            format!("Fig. {fig} — contact force of ball #2, {label} (three cage revolutions)"),
            force_chart(&r, 1, 3.0, "Q_2"),
        ));
        stats.push((label, peak_stats(&r, 1)));
    }
    Ok(stats)
}

/// The claims on the force peaks of Figs. 16–19 (`stats` in the order of [`FORCE_FIGURES`]).
fn peak_claims(stats: &[(String, PeakStats)], out: &mut ExperimentOutput) {
    let fl: Vec<String> = stats
        .iter()
        .map(|(l, s)| format!("{l}: {:.3}", s.fluctuation))
        .collect();
    let pr: Vec<String> = stats
        .iter()
        .map(|(l, s)| format!("{l}: {:.2}", s.per_revolution))
        .collect();
    let h = stats[0].1;
    out.claims.push(Claim::new(
        "fig16.heavy_constant_peaks",
        "Heavy load: the contact force of a ball repeats with constant peaks",
        "default (model.md)",
        format!("peak fluctuation of Q_2 (1 ms smoothed) ≤ {CONSTANT_FLUCT}"),
        "hysteresis peak detector on the smoothed force",
        format!("fluctuation {}", num(h.fluctuation)),
        if h.fluctuation.is_nan() {
            Verdict::NotEvaluated("fewer than 2 force peaks in the record".into())
        } else {
            Verdict::from_bool(h.fluctuation <= CONSTANT_FLUCT)
        },
    ));
    let light_fluct = stats[1..]
        .iter()
        .all(|(_, s)| s.fluctuation > CONSTANT_FLUCT);
    let light_nan = stats[1..].iter().any(|(_, s)| s.fluctuation.is_nan());
    out.claims.push(Claim::new(
        "fig17_19.light_peaks_fluctuate",
        "Light load: the force peaks fluctuate (f_ce = 1.2, 8, 100 N)",
        "default (model.md)",
        format!("peak fluctuation of Q_2 > {CONSTANT_FLUCT} at 1.2, 8 and 100 N"),
        "hysteresis peak detector on the smoothed force",
        fl.join("; "),
        if light_nan {
            Verdict::NotEvaluated("fewer than 2 force peaks in a record".into())
        } else {
            Verdict::from_bool(light_fluct)
        },
    ));
    let (p12, p100) = (stats[1].1.per_revolution, stats[3].1.per_revolution);
    out.claims.push(Claim::new(
        "fig19.second_peak",
        "At large f_ce a second force peak per revolution appears",
        "default (model.md)",
        "peaks per cage revolution of Q_2: ≥ 1.5 at 100 N and < 1.5 at 1.2 N",
        "hysteresis peak detector on the smoothed force",
        pr.join("; "),
        Verdict::from_bool(p100 >= 1.5 && p12 < 1.5),
    ));
}

/// Fig. 20 or 21: the waterfall of ball `ball`'s force over the f_ce sweep, its largest force
/// against f_ce, the claim that it grows, and the golden numbers.
fn waterfall(sweep: &[Arc<SimResult>], ball: usize, fig: u32, out: &mut ExperimentOutput) {
    let j = ball - 1;
    let periods = 3.0;
    let r0 = &sweep[0];
    let n = (((periods / r0.cage_hz) * r0.forces_fs_hz) as usize).min(r0.forces[j].len());
    let step = (n / 300).max(1);
    let idx: Vec<usize> = (0..n).step_by(step).collect();
    let x: Vec<f64> = idx.iter().map(|&i| i as f64 / r0.forces_fs_hz).collect();
    let y: Vec<f64> = FCE.iter().map(|f| f.log10()).collect();
    let z: Vec<Vec<f64>> = sweep
        .iter()
        .map(|r| idx.iter().map(|&i| r.forces[j][i]).collect())
        .collect();
    out.figures.push(Figure::heat(
        format!("fig{fig}_waterfall_ball{ball}"),
        format!("Fig. {fig} — waterfall of the contact force of ball #{ball} over f_ce (three cage revolutions)"),
        HeatMap {
            x_label: "time since start of record (s)".into(),
            y_label: "log10 of f_ce in N".into(),
            z_label: format!("Q_{ball} (N, log scale; 0 = lowest colour)"),
            x,
            y,
            z,
            log_z: true,
            y_ticks: Vec::new(),
            highlight: None,
        },
    ));
    let maxes: Vec<f64> = sweep.iter().map(|r| peak_stats(r, j).max_n).collect();
    out.figures.push(Figure::line(
        format!("fig{fig}_max_force_ball{ball}"),
        format!("Fig. {fig} (summary) — largest contact force of ball #{ball} vs f_ce"),
        LineChart::new("out-of-balance amplitude f_ce (N, log scale)", "max Q (N)")
            .log_x(true)
            .with(Series::line_markers(
                format!("ball #{ball}"),
                FCE.to_vec(),
                maxes.clone(),
            )),
    ));
    let rho = spearman(&FCE, &maxes).unwrap_or(f64::NAN);
    out.claims.push(Claim::new(
        format!("fig{fig}.force_grows_ball{ball}"),
        format!("The contact force amplitude of ball #{ball} grows with f_ce"),
        "default (model.md)",
        "Spearman ρ(f_ce, max Q) ≥ 0.9",
        "maximum of the recorded force",
        format!(
            "ρ = {rho:.3}; max Q = {} N at f_ce = {} N",
            nums(&maxes),
            nums(&FCE)
        ),
        Verdict::from_bool(rho >= 0.9),
    ));
    for (f, m) in FCE.iter().zip(&maxes) {
        out.golden.scalar(format!("ball{ball} f_ce={f} max Q"), *m);
    }
}

/// Load-region measures of one simulation.
#[derive(Debug, Clone)]
pub struct LoadRegionStats {
    /// Occupancy of each angle bin (fraction of samples inside the load region).
    pub occupancy: Vec<f64>,
    /// Mean instantaneous extent (deg).
    pub mean_extent_deg: f64,
    /// Swept extent (deg).
    pub swept_extent_deg: f64,
    /// Circular standard deviation of the load-zone centre (deg).
    pub centre_std_deg: f64,
}

/// Load-region measures from the recorded forces and angles.
pub fn load_region(r: &SimResult) -> LoadRegionStats {
    let nb = r.forces.len();
    let ns = r.forces.first().map(|v| v.len()).unwrap_or(0);
    let bin = TAU / ANGLE_BINS as f64;
    let half = std::f64::consts::PI / nb.max(1) as f64;
    let mut occ = vec![0usize; ANGLE_BINS];
    let mut ext_sum = 0.0;
    let (mut cs, mut ss) = (0.0, 0.0);
    let mut mark = vec![false; ANGLE_BINS];
    for i in 0..ns {
        mark.iter_mut().for_each(|m| *m = false);
        let (mut c, mut s) = (0.0, 0.0);
        for j in 0..nb {
            let q = r.forces[j][i];
            if q > 0.0 {
                let a = r.ball_angles[j][i];
                c += q * a.cos();
                s += q * a.sin();
                for (b, m) in mark.iter_mut().enumerate() {
                    let centre = (b as f64 + 0.5) * bin;
                    let d =
                        (centre - a + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
                    if d.abs() < half {
                        *m = true;
                    }
                }
            }
        }
        let cnt = mark.iter().filter(|m| **m).count();
        ext_sum += cnt as f64 * 360.0 / ANGLE_BINS as f64;
        for (o, m) in occ.iter_mut().zip(&mark) {
            if *m {
                *o += 1;
            }
        }
        let norm = (c * c + s * s).sqrt();
        if norm > 0.0 {
            cs += c / norm;
            ss += s / norm;
        }
    }
    let nsf = ns.max(1) as f64;
    let rbar = ((cs / nsf).powi(2) + (ss / nsf).powi(2)).sqrt().min(1.0);
    LoadRegionStats {
        occupancy: occ.iter().map(|&o| o as f64 / nsf).collect(),
        mean_extent_deg: ext_sum / nsf,
        swept_extent_deg: occ.iter().filter(|&&o| o > 0).count() as f64 * 360.0 / ANGLE_BINS as f64,
        centre_std_deg: if rbar > 0.0 {
            (-2.0 * rbar.ln()).sqrt().to_degrees()
        } else {
            f64::INFINITY
        },
    }
}

fn region_chart(r: &SimResult, periods: f64) -> LineChart {
    let n = (((periods / r.cage_hz) * r.forces_fs_hz) as usize)
        .min(r.forces.first().map(|v| v.len()).unwrap_or(0));
    let step = (n / 400).max(1);
    let mut chart = LineChart::new(
        "time since start of record (s)",
        "angle of a loaded ball θ_j (deg)",
    )
    .y_range(0.0, 360.0);
    for j in 0..r.forces.len() {
        let (mut t, mut a) = (Vec::new(), Vec::new());
        for i in (0..n).step_by(step) {
            if r.forces[j][i] > 0.0 {
                t.push(i as f64 / r.forces_fs_hz);
                a.push(r.ball_angles[j][i].to_degrees());
            }
        }
        chart = chart.with(Series::markers(format!("#{}", j + 1), t, a));
    }
    chart
}

impl Experiment for Fig22_26 {
    fn id(&self) -> &'static str {
        "fig22_26"
    }
    fn title(&self) -> &'static str {
        "Load region over time and its areal map"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 22–26"
    }
    fn paper_shows(&self) -> &'static str {
        "The load region (the angles of balls with a positive contact force) stays put under the heavy constant \
         load; under light load it moves periodically with time, more so as f_ce grows, and its extent widens \
         towards the full 360° when the out-of-balance force is large."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        cases(cfg).into_iter().map(|c| c.1).collect()
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        out.notes.push(
            "Definitions (ours): at each sample the load region is the set of angles within ±20° (half the ball spacing) \
             of a ball with Q > 0; instantaneous extent = its size; swept extent = the angles covered at some time of the \
             record; centre = the Q-weighted circular mean of the loaded balls' angles. With zero clearance a static \
             radial load always loads about half the balls, so the instantaneous extent stays near 180°; the region \
             widens towards 360° only by moving, which the swept extent measures."
                .into(),
        );
        let hv = get(cfg, None)?;
        let hs = load_region(&hv);
        let mut centre = Vec::new();
        for (fig, f) in REGION_FIGURES {
            let r = case_of(cfg, &hv, f)?;
            let label = case_label(f);
            out.figures.push(Figure::line(
                format!("fig{fig}_load_region"),
                format!("Fig. {fig} — load region over time (angles of balls with Q > 0), {label}"),
                region_chart(&r, 3.0),
            ));
            centre.push((label, load_region(&r).centre_std_deg));
        }
        let sweep: Vec<LoadRegionStats> = FCE
            .iter()
            .map(|&f| get(cfg, Some(f)).map(|r| load_region(&r)))
            .collect::<Result<_, _>>()?;
        out.figures.push(areal_map(&sweep));
        let swept: Vec<f64> = sweep.iter().map(|s| s.swept_extent_deg).collect();
        let mean_ext: Vec<f64> = sweep.iter().map(|s| s.mean_extent_deg).collect();
        out.figures.push(extent_figure(&swept, &mean_ext));
        region_claims(&hs, &centre, &swept, &mean_ext, &mut out);
        for (f, s) in FCE.iter().zip(&sweep) {
            out.golden
                .scalar(format!("f_ce={f} swept extent deg"), s.swept_extent_deg);
            out.golden
                .scalar(format!("f_ce={f} mean extent deg"), s.mean_extent_deg);
            out.golden
                .scalar(format!("f_ce={f} centre std deg"), s.centre_std_deg);
        }
        Ok(out)
    }
}

/// The heavy case and three light cases of Figs. 22 (heavy) and 23–25 (f_ce = 1.2, 8, 100 N).
const REGION_FIGURES: [(u32, Option<f64>); 4] = heavy_then_light(22);

/// Fig. 26: the fraction of time each angle lies in the load region, over the f_ce sweep.
fn areal_map(sweep: &[LoadRegionStats]) -> Figure {
    let bin = 360.0 / ANGLE_BINS as f64;
    Figure::heat(
        "fig26_areal_map",
        "Fig. 26 — areal map of the load region: fraction of time each angle lies in the load region, vs f_ce",
        HeatMap {
            x_label: "log10 of f_ce in N".into(),
            y_label: "angle (deg)".into(),
            z_label: "time fraction in load region".into(),
            x: FCE.iter().map(|f| f.log10()).collect(),
            y: (0..ANGLE_BINS).map(|b| (b as f64 + 0.5) * bin).collect(),
            z: (0..ANGLE_BINS).map(|b| sweep.iter().map(|s| s.occupancy[b]).collect()).collect(),
            log_z: false,
            y_ticks: Vec::new(),
            highlight: None,
        },
    )
}

/// Fig. 26 (summary): the swept and the mean instantaneous extent against f_ce.
fn extent_figure(swept: &[f64], mean_ext: &[f64]) -> Figure {
    Figure::line(
        "fig26_extent",
        "Fig. 26 (summary) — extent of the load region vs f_ce",
        LineChart::new(
            "out-of-balance amplitude f_ce (N, log scale)",
            "extent (deg)",
        )
        .log_x(true)
        .with(Series::line_markers(
            "swept over the record",
            FCE.to_vec(),
            swept.to_vec(),
        ))
        .with(Series::line_markers(
            "instantaneous, time mean",
            FCE.to_vec(),
            mean_ext.to_vec(),
        ))
        .y_range(0.0, 380.0),
    )
}

/// The claims of Figs. 22–26: `hs` is the heavy case, `centre` the centre spread of each case of
/// [`REGION_FIGURES`], `swept` and `mean_ext` the extents over the f_ce sweep.
fn region_claims(
    hs: &LoadRegionStats,
    centre: &[(String, f64)],
    swept: &[f64],
    mean_ext: &[f64],
    out: &mut ExperimentOutput,
) {
    let cs: Vec<String> = centre
        .iter()
        .map(|(l, c)| format!("{l}: {c:.1}°"))
        .collect();
    out.claims.push(Claim::new(
        "fig22.heavy_constant",
        "Heavy load: the load region is constant",
        "default (model.md)",
        "circular std of the load-zone centre ≤ 10°",
        "Q-weighted circular mean of loaded-ball angles",
        format!(
            "heavy: {:.2}° (instantaneous extent {:.0}°, swept {:.0}°)",
            hs.centre_std_deg, hs.mean_extent_deg, hs.swept_extent_deg
        ),
        Verdict::from_bool(hs.centre_std_deg <= 10.0),
    ));
    let fluct = centre[1..].iter().all(|(_, c)| *c > hs.centre_std_deg);
    out.claims.push(Claim::new(
        "fig23_25.light_fluctuates",
        "Light load: the load region moves with time (f_ce = 1.2, 8, 100 N)",
        "default (model.md)",
        "circular std of the load-zone centre larger than under heavy load, at 1.2, 8 and 100 N",
        "Q-weighted circular mean of loaded-ball angles",
        cs.join("; "),
        Verdict::from_bool(fluct),
    ));
    let rho_sw = spearman(&FCE, swept).unwrap_or(f64::NAN);
    let last = *swept.last().unwrap_or(&0.0);
    out.claims.push(Claim::new(
        "fig26.extent_towards_360",
        "The extent of the load region grows towards 360° with f_ce (swept over the record)",
        "default (model.md)",
        "Spearman ρ(f_ce, swept extent) ≥ 0.9 and swept extent at 100 N ≥ 340°",
        "load-region bins of 5° over the record",
        format!(
            "ρ = {rho_sw:.3}; swept extent = {} ° at f_ce = {} N",
            nums(swept),
            nums(&FCE)
        ),
        Verdict::from_bool(rho_sw >= 0.9 && last >= 340.0),
    ));
    let rho_in = spearman(&FCE, mean_ext).unwrap_or(f64::NAN);
    out.claims.push(Claim::new(
        "fig26.instantaneous_extent_grows",
        "The instantaneous extent of the load region grows with f_ce",
        "default (model.md)",
        "Spearman ρ(f_ce, time-mean instantaneous extent) ≥ 0.9",
        "load-region bins of 5°",
        format!("ρ = {rho_in:.3}; mean extent = {} ° (zero clearance: a static radial load loads half the balls)", nums(mean_ext)),
        Verdict::from_bool(rho_in >= 0.9),
    ));
}

/// "f_ce = … N" for a light-load case, "heavy load" for the heavy-load one (`None`).
fn case_label(f_ce_n: Option<f64>) -> String {
    f_ce_n.map_or_else(|| "heavy load".into(), |v| format!("f_ce = {v} N"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis_detector_counts_two_peaks_per_period() {
        let x: Vec<f64> = (0..2000)
            .map(|i| (i as f64 * TAU / 1000.0 * 2.0).sin().abs())
            .collect();
        // |sin| at 2 cycles per 1000 samples: 4 humps per 1000 samples, 8 in total.
        let p = hysteresis_peaks(&x, 0.05);
        // Starts at a trough and ends near one: all 8 humps are complete.
        assert_eq!(p.len(), 8, "{p:?}");
        assert!(p.iter().all(|v| (v - 1.0).abs() < 1e-3));
        // Starting at a peak: the partial first hump is not counted.
        let c: Vec<f64> = (0..2000)
            .map(|i| (i as f64 * TAU / 1000.0 * 2.0).cos().abs())
            .collect();
        let q = hysteresis_peaks(&c, 0.05);
        assert_eq!(q.len(), 7, "{q:?}");
        assert!(hysteresis_peaks(&[1.0; 10], 0.05).is_empty());
    }

    #[test]
    fn smoothing_preserves_constants_and_averages() {
        let s = smooth(&[1.0, 1.0, 1.0, 4.0, 1.0, 1.0, 1.0], 3);
        assert_eq!(s[0], 1.0);
        assert_eq!(s[3], 2.0);
    }
}
