//! One simulation an experiment asks for ([`Simulation`]: a `bearing_dynamics::Scenario` and the
//! outputs to keep), how it is run, and what it returns.
//!
//! The scenario is simulated with `bearing-dynamics` and its response streamed through a sink at
//! the integration rate (1 MHz); the accelerations are then decimated to [`ANALYSIS_RATE_HZ`] with
//! the zero-phase anti-alias filter of `bearing_signal::decimate` (model.md §6 allows either), and
//! ball forces/angles are sampled every [`FORCE_STRIDE`] steps. The experiments build their
//! scenarios in [`experiments::scenarios`](crate::experiments::scenarios).

use bearing_dynamics::{simulate_with_sink, Sample, Scenario, ScenarioError, SimulationError};
use bearing_signal::SignalError;
use std::time::Instant;

/// Integration / output rate of the simulator (Hz): dt = 1 µs.
pub const SIM_RATE_HZ: f64 = 1e6;
/// Rate of the accelerations handed to the analysis (Hz): 1 MHz / 20.
pub const ANALYSIS_RATE_HZ: f64 = 5e4;
/// Ball forces and angles are kept every this many integration samples (20 kHz).
pub const FORCE_STRIDE: usize = 50;

/// One simulation: a scenario and which of its outputs to keep. The ball forces and angles are
/// kept when the scenario records them (`scenario.record.ball_forces`).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The scenario. Its `name` labels the simulation in figures, logs and errors; it is not part
    /// of the [`key`](Self::key).
    pub scenario: Scenario,
    /// Also keep the horizontal acceleration ÿ (its anti-alias decimation costs as much as ẍ's).
    pub keep_accel_y: bool,
}

/// The identity of a simulation: the canonical RON text of its scenario (name left out) and the
/// outputs kept. Two simulations with equal keys give the same result bit for bit.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SimKey(String);

impl SimKey {
    /// The key's text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl Simulation {
    /// The simulation of `scenario`, keeping ẍ (and the ball forces when the scenario records
    /// them).
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scenario,
            keep_accel_y: false,
        }
    }

    /// The label: the scenario's name.
    pub fn label(&self) -> &str {
        &self.scenario.name
    }

    /// The cache key: every field that changes the result, not the label. Exact (the scenario's
    /// RON text, whose numbers round-trip), so distinct simulations never share a key.
    pub fn key(&self) -> Result<SimKey, SimError> {
        let unnamed = Scenario {
            name: String::new(),
            ..self.scenario.clone()
        };
        let text = unnamed.to_ron_string().map_err(|e| SimError::Key {
            scenario: self.label().to_string(),
            source: Box::new(e),
        })?;
        Ok(SimKey(format!(
            "{text}\nkeep_accel_y: {}",
            self.keep_accel_y
        )))
    }

    /// Simulated time: transient + record (s).
    pub fn simulated_s(&self) -> f64 {
        self.scenario.transient_s + self.scenario.duration_s
    }
}

/// A simulation that failed, and where. (The causes are boxed to keep the error small.)
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario could not be written as RON for its cache key.
    #[error("scenario `{scenario}`: no cache key: {source}")]
    Key {
        /// The scenario's label.
        scenario: String,
        /// What the serialiser said.
        source: Box<ScenarioError>,
    },
    /// The scenario is invalid (its time plan could not be made).
    #[error("scenario `{scenario}`: {source}")]
    Scenario {
        /// The scenario's label.
        scenario: String,
        /// Which field is invalid.
        source: Box<ScenarioError>,
    },
    /// The simulation itself failed.
    #[error("simulating scenario `{scenario}`: {source}")]
    Simulation {
        /// The scenario's label.
        scenario: String,
        /// What failed.
        source: Box<SimulationError>,
    },
    /// Decimating an acceleration to [`ANALYSIS_RATE_HZ`] failed.
    #[error("scenario `{scenario}`: decimating {channel}: {source}")]
    Decimation {
        /// The scenario's label.
        scenario: String,
        /// The channel (`ẍ` or `ÿ`).
        channel: &'static str,
        /// What the filter said.
        source: Box<SignalError>,
    },
}

/// Result of one simulation.
#[derive(Debug, Clone)]
pub struct SimResult {
    /// Sampling rate of the recorded channels (Hz).
    pub fs_hz: f64,
    /// Vertical acceleration ẍ (m/s²), after the transient.
    pub accel_x: Vec<f64>,
    /// Horizontal acceleration ÿ (m/s²), when requested (else empty).
    pub accel_y: Vec<f64>,
    /// Contact force of each ball (N), `forces[j-1][k]`, when requested (else empty).
    pub forces: Vec<Vec<f64>>,
    /// Sampling rate of `forces` (Hz).
    pub forces_fs_hz: f64,
    /// Angle of each ball (rad, wrapped to [0, 2π)) at the force samples, when forces are recorded.
    pub ball_angles: Vec<Vec<f64>>,
    /// Cage frequency (Hz) of the scenario.
    pub cage_hz: f64,
    /// Ball spin frequency (Hz).
    pub ball_spin_hz: f64,
    /// Varying-compliance frequency (Hz).
    pub vc_hz: f64,
    /// Wall time of the simulation (s) — informative only, never in goldens.
    pub wall_s: f64,
}

/// The channels kept at the integration rate while the scenario runs.
struct Recorder {
    accel_x: Vec<f64>,
    accel_y: Option<Vec<f64>>,
    forces: Vec<Vec<f64>>,
    angles: Vec<Vec<f64>>,
}

impl Recorder {
    /// Room for `samples` samples of the channels `sim` keeps.
    fn new(sim: &Simulation, samples: usize) -> Self {
        let balls = if sim.scenario.record.ball_forces {
            sim.scenario.geometry.n_balls()
        } else {
            0
        };
        let per_ball = || Vec::with_capacity(samples / FORCE_STRIDE + 1);
        Self {
            accel_x: Vec::with_capacity(samples),
            accel_y: sim.keep_accel_y.then(|| Vec::with_capacity(samples)),
            forces: (0..balls).map(|_| per_ball()).collect(),
            angles: (0..balls).map(|_| per_ball()).collect(),
        }
    }

    fn push(&mut self, s: &Sample<'_>) {
        self.accel_x.push(s.a_m_s2[0]);
        if let Some(ay) = &mut self.accel_y {
            ay.push(s.a_m_s2[1]);
        }
        if !self.forces.is_empty() && s.index.is_multiple_of(FORCE_STRIDE) {
            for (j, (f, a)) in self.forces.iter_mut().zip(&mut self.angles).enumerate() {
                f.push(s.ball_forces_n.get(j).copied().unwrap_or(0.0));
                a.push(s.model.ball_angle_rad(j, s.t_s));
            }
        }
    }
}

/// Decimates one acceleration channel to [`ANALYSIS_RATE_HZ`].
fn decimate(
    sim: &Simulation,
    channel: &'static str,
    x: &[f64],
) -> Result<bearing_signal::Decimated, SimError> {
    let factor = (SIM_RATE_HZ / ANALYSIS_RATE_HZ).round() as usize;
    bearing_signal::decimate(x, SIM_RATE_HZ, factor).map_err(|e| SimError::Decimation {
        scenario: sim.label().to_string(),
        channel,
        source: Box::new(e),
    })
}

/// Runs one simulation and reduces it to what the analyses need.
pub fn run(sim: &Simulation) -> Result<SimResult, SimError> {
    let t0 = Instant::now();
    let label = || sim.label().to_string();
    let plan = sim.scenario.plan().map_err(|e| SimError::Scenario {
        scenario: label(),
        source: Box::new(e),
    })?;
    let mut rec = Recorder::new(sim, plan.samples);
    let mut sink = |s: &Sample<'_>| rec.push(s);
    let summary =
        simulate_with_sink(&sim.scenario, &mut sink).map_err(|e| SimError::Simulation {
            scenario: label(),
            source: Box::new(e),
        })?;
    let Recorder {
        accel_x,
        accel_y,
        forces,
        angles,
    } = rec;
    let dx = decimate(sim, "ẍ", &accel_x)?;
    drop(accel_x);
    let accel_y = match accel_y {
        Some(ay) => decimate(sim, "ÿ", &ay)?.signal,
        None => Vec::new(),
    };
    let f = summary.frequencies;
    tracing::info!(label = %sim.label(), wall_s = t0.elapsed().as_secs_f64(), "simulated");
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

    #[test]
    fn errors_name_the_scenario_and_what_failed() {
        let sc = Scenario {
            name: "too short".into(),
            duration_s: -1.0,
            ..Scenario::default()
        };
        let e = run(&Simulation::new(sc)).unwrap_err();
        assert!(
            matches!(&e, SimError::Scenario { scenario, .. } if scenario == "too short"),
            "{e:?}"
        );
        assert!(e.to_string().contains("duration_s"), "{e}");
    }
}
