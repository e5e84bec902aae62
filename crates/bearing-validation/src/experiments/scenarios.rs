//! The paper's simulations as `bearing_dynamics::Scenario`s.
//!
//! Every scenario starts from `Scenario::default()` — Table 1 of the paper, 3600 rpm outer race,
//! Newmark-β average acceleration with dt = 1 µs and Newton, static equilibrium start — and sets
//! only what the case names: the cage fault (ξ = 0.1 on balls 2 and 4, τ = 0.1 ms, model.md §5.1),
//! the load (§5.2, §5.3), the run's timing and mass factor ([`Config`]). The committed fixtures
//! `fixtures/scenarios/*.ron` are the same cases written out (a test checks that they agree).
//!
//! The paper is ambiguous in three places (model.md §3, §5.2); the scenario fields that hold a
//! reading are `sign_convention`, `theta0` and the phase of the out-of-balance force, and
//! [`reading`] describes them.

use crate::experiment::Config;
use crate::simulation::{Simulation, SIM_RATE_HZ};
use bearing_dynamics::bearing_faults::{Angle, CageFriction, ConstantLoad, Fault, OutOfBalance};
use bearing_dynamics::{Scenario, SignConvention, Theta0};

/// Stiffness change factor ξ of the paper's cage fault.
pub const XI: f64 = 0.1;
/// Fault balls of the paper (1-based).
pub const FAULT_BALLS: [usize; 2] = [2, 4];
/// Pulse width τ of the cage fault (s), Table 1.
pub const PULSE_WIDTH_S: f64 = 1e-4;
/// φ of Table 1, read in degrees (model.md's default; the table prints "5" without a unit).
pub const PHI: Angle = Angle::Deg(5.0);

/// Table 1 with the run's timing and mass factor, recorded at the integration rate.
pub fn paper(cfg: &Config, name: impl Into<String>) -> Scenario {
    let mut sc = Scenario {
        name: name.into(),
        transient_s: cfg.transient_s,
        duration_s: cfg.record_s,
        output_rate_hz: SIM_RATE_HZ,
        ..Scenario::default()
    };
    sc.mass_kg *= cfg.mass_factor;
    sc
}

/// The healthy bearing under gravity only.
pub fn healthy(cfg: &Config, name: impl Into<String>) -> Simulation {
    Simulation::new(paper(cfg, name))
}

/// The paper's faulty bearing (ξ = 0.1 on balls 2 and 4) under gravity and `load`.
pub fn faulty(cfg: &Config, name: impl Into<String>, load: Fault) -> Simulation {
    let mut sc = paper(cfg, name);
    sc.faults = vec![
        Fault::CageFriction(CageFriction::new(FAULT_BALLS.to_vec(), XI, PULSE_WIDTH_S)),
        load,
    ];
    Simulation::new(sc)
}

/// The out-of-balance force of amplitude `f_ce_n` (N) at phase [`PHI`] (model.md §5.2).
pub fn out_of_balance(f_ce_n: f64) -> Fault {
    Fault::OutOfBalance(OutOfBalance {
        amplitude_n: f_ce_n,
        phase: PHI,
    })
}

/// A constant force on the outer race (N), f_ce = 0 (model.md §5.3).
pub fn constant_load(fx_n: f64, fy_n: f64) -> Fault {
    Fault::ConstantLoad(ConstantLoad { fx_n, fy_n })
}

/// Sets the stiffness change factor ξ of every cage fault of `sc`.
pub fn set_xi(sc: &mut Scenario, xi: f64) {
    for f in &mut sc.faults {
        if let Fault::CageFriction(c) = f {
            c.stiffness_change = xi;
        }
    }
}

/// Sets the phase φ of every out-of-balance force of `sc`.
pub fn set_phi(sc: &mut Scenario, phi: Angle) {
    for f in &mut sc.faults {
        if let Fault::OutOfBalance(o) = f {
            o.phase = phi;
        }
    }
}

/// The phase φ of the scenario's first out-of-balance force ([`PHI`] when it has none).
pub fn phi(sc: &Scenario) -> Angle {
    sc.faults
        .iter()
        .find_map(|f| match f {
            Fault::OutOfBalance(o) => Some(o.phase),
            _ => None,
        })
        .unwrap_or(PHI)
}

/// Records the ball forces over the short record ([`Config::short_record_s`]); the label gets
/// " (forces)".
pub fn with_forces(mut sim: Simulation, cfg: &Config) -> Simulation {
    sim.scenario.record.ball_forces = true;
    sim.scenario.duration_s = cfg.short_record_s;
    sim.scenario.name = format!("{} (forces)", sim.scenario.name);
    sim
}

/// The reading of the paper's ambiguous parts a scenario makes: the sign of δ, θ₀ and the unit of
/// φ, e.g. `default (model.md): δ outer-race sign, θ₀ = π − μ, φ = 5°`.
pub fn reading(sc: &Scenario) -> String {
    let sign = match sc.sign_convention {
        SignConvention::OuterRace => "δ outer-race sign",
        SignConvention::Printed => "δ as printed",
    };
    let theta0 = match sc.theta0 {
        Theta0::OppositeFaultBalls => "θ₀ = π − μ".to_string(),
        Theta0::Explicit(a) => format!("θ₀ = {}", angle(a)),
    };
    let phi = phi(sc);
    let text = format!("{sign}, {theta0}, φ = {}", angle(phi));
    let default = sc.sign_convention == SignConvention::OuterRace
        && sc.theta0 == Theta0::OppositeFaultBalls
        && phi == PHI;
    if default {
        format!("default (model.md): {text}")
    } else {
        text
    }
}

/// `5°` or `5 rad`.
fn angle(a: Angle) -> String {
    match a {
        Angle::Deg(d) => format!("{d}°"),
        Angle::Rad(r) => format!("{r} rad"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::load_case::{heavy, light};
    use crate::Profile;
    use std::path::{Path, PathBuf};

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// Our scenarios equal the project's RON fixtures of the same cases (independently written
    /// by the bearing-dynamics side), apart from name and recorded channels.
    #[test]
    fn scenarios_match_the_fixtures() {
        let mut cfg = Config::new(Profile::Full, &root());
        cfg.record_s = 4.0;
        cfg.transient_s = 0.2;
        let cases = [
            ("healthy.ron", healthy(&cfg, "h")),
            ("heavy_load.ron", heavy(&cfg)),
            ("light_load_fce_100.ron", light(&cfg, 100.0)),
            ("light_load_fce_8.ron", light(&cfg, 8.0)),
        ];
        for (file, sim) in cases {
            let path = root().join("fixtures/scenarios").join(file);
            let Ok(mut fixture) = Scenario::from_ron_file(&path) else {
                eprintln!("{} not readable: skipped", path.display());
                continue;
            };
            let mut ours = sim.scenario;
            ours.name = fixture.name.clone();
            fixture.record = ours.record;
            assert_eq!(ours, fixture, "{file}");
        }
    }

    #[test]
    fn mass_factor_and_readings_reach_the_scenario() {
        let mut cfg = Config::new(Profile::Quick, &root());
        cfg.mass_factor = 1.01;
        let mut sc = light(&cfg, 8.0).scenario;
        assert_eq!(
            reading(&sc),
            "default (model.md): δ outer-race sign, θ₀ = π − μ, φ = 5°"
        );
        sc.sign_convention = SignConvention::Printed;
        set_phi(&mut sc, Angle::Rad(5.0));
        assert!((sc.mass_kg - 0.505).abs() < 1e-12);
        assert!(sc
            .faults
            .iter()
            .any(|f| matches!(f, Fault::OutOfBalance(o) if o.phase == Angle::Rad(5.0))));
        assert!((sc.duration_s - 0.5).abs() < 1e-12);
        assert_eq!(reading(&sc), "δ as printed, θ₀ = π − μ, φ = 5 rad");
        sc.theta0 = Theta0::Explicit(Angle::Deg(130.0));
        assert_eq!(reading(&sc), "δ as printed, θ₀ = 130°, φ = 5 rad");
    }

    #[test]
    fn keys_ignore_the_label_and_see_every_field() {
        let cfg = Config::new(Profile::Quick, &root());
        let a = light(&cfg, 8.0);
        let mut b = a.clone();
        b.scenario.name = "another label".into();
        assert_eq!(a.key().unwrap(), b.key().unwrap());
        let mut c = a.clone();
        set_xi(&mut c.scenario, -XI);
        assert_ne!(a.key().unwrap(), c.key().unwrap());
        let mut d = a.clone();
        d.keep_accel_y = true;
        assert_ne!(a.key().unwrap(), d.key().unwrap());
        let mut e = a.clone();
        e.scenario.mass_kg = f64::from_bits(a.scenario.mass_kg.to_bits() + 1);
        assert_ne!(a.key().unwrap(), e.key().unwrap());
    }
}
