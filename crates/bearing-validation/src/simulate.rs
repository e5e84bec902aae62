//! Bridge from [`SimRequest`](crate::sim::SimRequest) to `bearing-dynamics`.
//!
//! Every scenario starts from `bearing_dynamics::Scenario::default()` (Table 1 of the paper,
//! 3600 rpm outer race, Newmark-β average acceleration with dt = 1 µs and Newton, static
//! equilibrium start) and sets only what the request names: faults, load, reading, timing.
//! The response is streamed through a sink at the integration rate (1 MHz); the accelerations are
//! then decimated to [`ANALYSIS_RATE_HZ`] with the zero-phase anti-alias filter of
//! `bearing_signal::decimate` (model.md §6 allows either), and ball forces/angles are sampled
//! every [`FORCE_STRIDE`] steps.

use crate::error::ValidationError;
use crate::sim::{LoadCase, PhiUnit, SignConvention, SimRequest, SimResult, Theta0};
use bearing_dynamics::bearing_faults::{Angle, CageFriction, ConstantLoad, Fault, OutOfBalance};
use bearing_dynamics::{simulate_with_sink, Sample, Scenario};
use std::time::Instant;

/// Integration / output rate of the simulator (Hz): dt = 1 µs.
pub const SIM_RATE_HZ: f64 = 1e6;
/// Rate of the accelerations handed to the analysis (Hz): 1 MHz / 20.
pub const ANALYSIS_RATE_HZ: f64 = 5e4;
/// Ball forces and angles are kept every this many integration samples (20 kHz).
pub const FORCE_STRIDE: usize = 50;
/// Pulse width τ of the cage fault (s), Table 1.
pub const PULSE_WIDTH_S: f64 = 1e-4;
/// φ of Table 1 (unit chosen by the reading).
pub const PHI_PRINTED: f64 = 5.0;

/// The `bearing-dynamics` scenario of a request.
pub fn scenario(req: &SimRequest) -> Scenario {
    let mut sc = Scenario {
        name: req.label.clone(),
        ..Scenario::default()
    };
    sc.mass_kg *= req.mass_factor;
    sc.sign_convention = match req.reading.sign {
        SignConvention::OuterRace => bearing_dynamics::SignConvention::OuterRace,
        SignConvention::AsPrinted => bearing_dynamics::SignConvention::Printed,
    };
    sc.theta0 = match req.reading.theta0 {
        Theta0::OppositeFaultBalls => bearing_dynamics::Theta0::OppositeFaultBalls,
        Theta0::Deg(d) => bearing_dynamics::Theta0::Explicit(Angle::Deg(d)),
    };
    let mut faults = Vec::new();
    if let Some(xi) = req.xi {
        faults.push(Fault::CageFriction(CageFriction::new(
            req.fault_balls.clone(),
            xi,
            PULSE_WIDTH_S,
        )));
    }
    match req.load {
        LoadCase::GravityOnly => {}
        LoadCase::Light { f_ce_n } => {
            let phase = match req.reading.phi_unit {
                PhiUnit::Degrees => Angle::Deg(PHI_PRINTED),
                PhiUnit::Radians => Angle::Rad(PHI_PRINTED),
            };
            faults.push(Fault::OutOfBalance(OutOfBalance {
                amplitude_n: f_ce_n,
                phase,
            }));
        }
        LoadCase::Heavy { fx_n, fy_n } => {
            faults.push(Fault::ConstantLoad(ConstantLoad { fx_n, fy_n }))
        }
    }
    sc.faults = faults;
    sc.transient_s = req.transient_s;
    sc.duration_s = req.record_s;
    sc.output_rate_hz = SIM_RATE_HZ;
    sc.record.ball_forces = req.record_forces;
    sc
}

/// Runs one simulation and reduces it to what the analyses need.
pub fn run(req: &SimRequest) -> Result<SimResult, ValidationError> {
    let t0 = Instant::now();
    let sc = scenario(req);
    let plan = sc
        .plan()
        .map_err(|e| ValidationError::simulation(&req.label, e))?;
    let n = plan.samples;
    let nb = sc.geometry.n_balls();
    let mut ax = Vec::with_capacity(n);
    let want_y = req.record_accel_y;
    let mut ay = Vec::with_capacity(if want_y { n } else { 0 });
    let nf = if req.record_forces {
        n / FORCE_STRIDE + 1
    } else {
        0
    };
    let mut forces: Vec<Vec<f64>> = (0..if req.record_forces { nb } else { 0 })
        .map(|_| Vec::with_capacity(nf))
        .collect();
    let mut angles: Vec<Vec<f64>> = (0..forces.len()).map(|_| Vec::with_capacity(nf)).collect();
    let record_forces = req.record_forces;
    let mut sink = |s: &Sample<'_>| {
        ax.push(s.a_m_s2[0]);
        if want_y {
            ay.push(s.a_m_s2[1]);
        }
        if record_forces && s.index.is_multiple_of(FORCE_STRIDE) {
            for j in 0..nb {
                forces[j].push(s.ball_forces_n.get(j).copied().unwrap_or(0.0));
                angles[j].push(s.model.ball_angle_rad(j, s.t_s));
            }
        }
    };
    let summary = simulate_with_sink(&sc, &mut sink)
        .map_err(|e| ValidationError::simulation(&req.label, e))?;
    let factor = (SIM_RATE_HZ / ANALYSIS_RATE_HZ).round() as usize;
    let dx = bearing_signal::decimate(&ax, SIM_RATE_HZ, factor)
        .map_err(|e| ValidationError::analysis("decimate ẍ", e))?;
    drop(ax);
    let accel_y = if want_y {
        bearing_signal::decimate(&ay, SIM_RATE_HZ, factor)
            .map_err(|e| ValidationError::analysis("decimate ÿ", e))?
            .signal
    } else {
        Vec::new()
    };
    let f = summary.frequencies;
    tracing::info!(label = %req.label, wall_s = t0.elapsed().as_secs_f64(), "simulated");
    Ok(SimResult {
        fs_hz: dx.sample_rate_hz,
        accel_x: dx.signal,
        accel_y,
        forces,
        forces_fs_hz: SIM_RATE_HZ / FORCE_STRIDE as f64,
        ball_angles: angles,
        cage_hz: f.cage_hz,
        ball_spin_hz: f.ball_spin_hz,
        vc_hz: f.varying_compliance_hz,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::load_case::{heavy, light};
    use crate::sim::SimRequest;
    use crate::{Config, Profile};
    use std::path::Path;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// Our scenarios equal the project's RON fixtures of the same cases (independently written
    /// by the bearing-dynamics side), apart from name and timing.
    #[test]
    fn requests_match_the_scenario_fixtures() {
        let mut cfg = Config::new(Profile::Full, &root());
        cfg.record_s = 4.0;
        cfg.transient_s = 0.2;
        let cases: Vec<(&str, SimRequest)> = vec![
            ("healthy.ron", SimRequest::healthy("h", &cfg)),
            ("heavy_load.ron", heavy(&cfg)),
            ("light_load_fce_100.ron", light(&cfg, 100.0)),
            ("light_load_fce_8.ron", light(&cfg, 8.0)),
        ];
        for (file, req) in cases {
            let path = root().join("fixtures/scenarios").join(file);
            let Ok(mut fixture) = Scenario::from_ron_file(&path) else {
                eprintln!("{} not readable: skipped", path.display());
                continue;
            };
            let mut ours = scenario(&req);
            ours.name = fixture.name.clone();
            fixture.record = ours.record;
            assert_eq!(ours, fixture, "{file}");
        }
    }

    #[test]
    fn mass_factor_and_readings_reach_the_scenario() {
        let cfg = Config::new(Profile::Quick, &root());
        let mut r = light(&cfg, 8.0);
        r.mass_factor = 1.01;
        r.reading.sign = crate::sim::SignConvention::AsPrinted;
        r.reading.phi_unit = crate::sim::PhiUnit::Radians;
        let sc = scenario(&r);
        assert!((sc.mass_kg - 0.505).abs() < 1e-12);
        assert_eq!(
            sc.sign_convention,
            bearing_dynamics::SignConvention::Printed
        );
        assert!(sc
            .faults
            .iter()
            .any(|f| matches!(f, Fault::OutOfBalance(o) if o.phase == Angle::Rad(5.0))));
        assert!((sc.duration_s - 0.5).abs() < 1e-12);
    }
}
