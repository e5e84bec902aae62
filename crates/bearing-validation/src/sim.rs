//! Simulation requests in the paper's terms, and a shared cache so a scenario used by several
//! experiments is simulated once.

use crate::error::ValidationError;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Sign convention of the contact deflection (model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignConvention {
    /// δ_j = −(x cos θ_j + y sin θ_j) − ε: moving outer race (model.md's default).
    OuterRace,
    /// δ_j = x cos θ_j + y sin θ_j − ε as printed in the paper (equivalent to θ_0 → θ_0 + π).
    AsPrinted,
}

/// Unit in which the printed φ = 5 of Table 1 is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PhiUnit {
    /// φ = 5° (model.md's default).
    Degrees,
    /// φ = 5 rad.
    Radians,
}

/// How θ_0 is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Theta0 {
    /// θ_0 = π − μ, μ the circular mean of the fault balls' base angles (model.md §5.2).
    OppositeFaultBalls,
    /// A fixed value in degrees (for the θ_0 sweep).
    Deg(f64),
}

/// A reading of the paper where it is ambiguous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Sign of δ.
    pub sign: SignConvention,
    /// θ_0.
    pub theta0: Theta0,
    /// Unit of φ.
    pub phi_unit: PhiUnit,
}

impl Default for Reading {
    fn default() -> Self {
        Self {
            sign: SignConvention::OuterRace,
            theta0: Theta0::OppositeFaultBalls,
            phi_unit: PhiUnit::Degrees,
        }
    }
}

impl Reading {
    /// Short human description.
    pub fn describe(&self) -> String {
        let s = match self.sign {
            SignConvention::OuterRace => "δ outer-race sign",
            SignConvention::AsPrinted => "δ as printed",
        };
        let t = match self.theta0 {
            Theta0::OppositeFaultBalls => "θ₀ = π − μ".to_string(),
            Theta0::Deg(d) => format!("θ₀ = {d}°"),
        };
        let p = match self.phi_unit {
            PhiUnit::Degrees => "φ = 5°",
            PhiUnit::Radians => "φ = 5 rad",
        };
        if *self == Reading::default() {
            format!("default (model.md): {s}, {t}, {p}")
        } else {
            format!("{s}, {t}, {p}")
        }
    }
}

/// Load case of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadCase {
    /// Gravity only.
    GravityOnly,
    /// Gravity + out-of-balance force of amplitude `f_ce_n` (model.md §5.2).
    Light {
        /// f_ce (N).
        f_ce_n: f64,
    },
    /// Gravity + constant force (N) in x and y, f_ce = 0 (model.md §5.3).
    Heavy {
        /// Constant force along x (N).
        fx_n: f64,
        /// Constant force along y (N).
        fy_n: f64,
    },
}

/// One simulation, in the paper's terms.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRequest {
    /// Label used in figures and errors.
    pub label: String,
    /// Load case.
    pub load: LoadCase,
    /// Stiffness change factor ξ of the fault balls; `None` = healthy bearing.
    pub xi: Option<f64>,
    /// Fault balls (1-based).
    pub fault_balls: Vec<usize>,
    /// Reading of the ambiguous parts of the paper.
    pub reading: Reading,
    /// Discarded transient (s).
    pub transient_s: f64,
    /// Recorded length (s).
    pub record_s: f64,
    /// Also record the contact forces of every ball (memory: N channels).
    pub record_forces: bool,
    /// Also keep the horizontal acceleration ÿ (its anti-alias decimation costs as much as ẍ's).
    pub record_accel_y: bool,
    /// Outer-race mass factor (1.0 = paper).
    pub mass_factor: f64,
}

impl SimRequest {
    /// The paper's faulty bearing (ξ = 0.1, balls 2 and 4) under `load`, default reading.
    pub fn faulty(label: impl Into<String>, load: LoadCase, cfg: &crate::Config) -> Self {
        Self {
            label: label.into(),
            load,
            xi: Some(0.1),
            fault_balls: vec![2, 4],
            reading: Reading::default(),
            transient_s: cfg.transient_s,
            record_s: cfg.record_s,
            record_forces: false,
            record_accel_y: false,
            mass_factor: cfg.mass_factor,
        }
    }
    /// The healthy bearing under gravity only.
    pub fn healthy(label: impl Into<String>, cfg: &crate::Config) -> Self {
        Self {
            xi: None,
            fault_balls: Vec::new(),
            ..Self::faulty(label, LoadCase::GravityOnly, cfg)
        }
    }
    /// Cache key: every field that changes the result (not the label).
    pub fn key(&self) -> String {
        format!(
            "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
            self.load,
            self.xi,
            self.fault_balls,
            self.reading,
            self.transient_s.to_bits(),
            self.record_s.to_bits(),
            self.record_forces,
            self.record_accel_y,
            self.mass_factor.to_bits()
        )
    }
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

type Slot = Arc<OnceLock<Result<Arc<SimResult>, String>>>;

/// Thread-safe memo of simulations keyed by [`SimRequest::key`].
#[derive(Debug, Clone, Default)]
pub struct SimCache {
    slots: Arc<Mutex<HashMap<String, Slot>>>,
}

impl SimCache {
    /// Returns the cached result or simulates (once, even under concurrent requests).
    pub fn get(&self, req: &SimRequest) -> Result<Arc<SimResult>, ValidationError> {
        let slot = {
            let mut m = self.slots.lock().unwrap_or_else(|p| p.into_inner());
            m.entry(req.key()).or_default().clone()
        };
        slot.get_or_init(|| {
            crate::simulate::run(req)
                .map(Arc::new)
                .map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|m| ValidationError::simulation(&req.label, m))
    }
    /// Number of distinct simulations held.
    pub fn len(&self) -> usize {
        self.slots.lock().map(|m| m.len()).unwrap_or(0)
    }
    /// True when nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Drops everything.
    pub fn clear(&self) {
        if let Ok(mut m) = self.slots.lock() {
            m.clear();
        }
    }
}
