//! Equations of motion of a 2-DOF rolling bearing with faults, RON scenarios and [`simulate`].
//!
//! # Guide
//!
//! The model is that of Chen, Deng, Wang, He, "Simulation of Friction Fault of Lightly Loaded
//! Flywheel Bearing Cage and Its Fault Characteristics", Sensors 2022, 22, 8346, §2 (written out in
//! the repository's `docs/model.md`, cited as "model.md §N"): the inner race is fixed, the outer
//! race turns at ω_n and translates by (x, y), x vertical along gravity; ball j sits at
//! θ_j(t) = 2π (j−1)/N + ω_c t + θ_0 and pushes with the Hertzian force Q_j = K_j δ_j^{3/2} H(δ_j):
//!
//! ```text
//! m ẍ + c ẋ − Σ_j Q_j cos θ_j = m g + F_x(t)
//! m ÿ + c ẏ − Σ_j Q_j sin θ_j =       F_y(t)      δ_j = −(x cos θ_j + y sin θ_j) − ε
//! ```
//!
//! - [`Scenario`] holds one case (geometry, contact, mass, damping, gravity, speed, faults from
//!   [`bearing_faults`], integrator and its settings, timing, initial state, optional channels) with
//!   Table 1 of the paper as defaults. Load it with [`Scenario::from_ron_str`] /
//!   [`Scenario::from_ron_file`]; errors carry line and column, the unknown field's name or the
//!   invalid field's path. The paper's cases are in `fixtures/scenarios/*.ron`.
//! - [`simulate`] runs it and returns a [`Response`] (time, displacement, velocity and acceleration
//!   of both axes after the transient, characteristic frequencies, run counters, and on request
//!   each ball's contact force and the load region). [`simulate_with_sink`] streams the samples to
//!   a [`SampleSink`] instead of storing them.
//! - [`BearingModel`] is the assembled system: a `SecondOrderSystem` (dim 2, for Newmark) and a
//!   `FirstOrderSystem` (dim 4, for RK45) of `bearing-integrators`. The stiffness pulses of the
//!   cage fault and the spall windows are breakpoints; the fault state is frozen per segment.
//! - [`Channel`] names the output channels (`t`, `x`, `y`, `vx`, `vy`, `ax`, `ay`, `q1`…`qN`) with
//!   their units; [`simulate_channels`] keeps only the chosen ones (the CLI and the Python package).
//! - [`limits`] plans the cost of a run (steps, samples, bytes, time) and refuses work beyond
//!   [`limits::Limits`] (the CLI's `--max-steps` / `--max-bytes`, Python's `max_steps` /
//!   `max_bytes`) with a typed [`limits::LimitError`].
//! - [`simulate_with_sink_cancellable`] / [`simulate_channels_cancellable`] stop early when a
//!   flag is set from another thread (Ctrl-C), polled every few thousand steps.
//! - [`static_equilibrium`] solves f_int(0, x) = m g e_x + F(0) (Newton on the 2×2 system).
//! - [`measurement`] makes a simulated record look measured, as a pure post-processing stage:
//!   [`measure`] runs the source channel ([`SensorAxis`]) through a transmission path of
//!   structural [`Mode`]s (base-excited SDOF transmissibilities, causal), decimates it to a DAQ
//!   rate (zero-phase anti-alias filter), adds interference lines (shaft and gear-mesh orders
//!   that follow the caller's shaft angle `t ↦ φ(t)`, mains lines) and white Gaussian [`Noise`]
//!   at a stated SNR (seeded, counter-based). [`Measurement`] is its RON form; the default
//!   returns the source unchanged.
//! - [`SignConvention::Printed`] switches to the paper's printed δ_j = x cos θ_j + y sin θ_j − ε
//!   (same system with θ_0 shifted by π).
//!
//! # Example
//!
//! ```
//! use bearing_dynamics::{simulate, Scenario};
//!
//! // Healthy bearing under gravity (Table 1 defaults), 10 ms at 100 kHz output, no transient.
//! let scenario = Scenario::from_ron_str(
//!     "(name: \"healthy\", transient_s: 0.0, duration_s: 0.01, output_rate_hz: 1e5)",
//! )?;
//! let r = simulate(&scenario)?;
//! assert_eq!(r.time_s.len(), 1000);
//! // Started at the static equilibrium, close to Stribeck's estimate of the deflection
//! // δ = (4.37 m g / (N K))^{2/3} ≈ 0.40 µm; the varying compliance makes it ripple by nm only.
//! let stribeck = (4.37 * 0.5 * 9.81 / (9.0 * 9.39e9f64)).powf(2.0 / 3.0);
//! assert!((r.initial_x_m[0] / stribeck - 1.0).abs() < 0.05);
//! assert!(r.x_m.iter().all(|&x| (x - r.initial_x_m[0]).abs() < 1e-8));
//! assert!((r.frequencies.varying_compliance_hz - 324.52).abs() < 0.01);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod channel;
pub mod equilibrium;
pub mod error;
pub mod limits;
mod measured;
pub mod measurement;
pub mod model;
pub mod scenario;
pub mod simulate;
mod trig;

pub use bearing_faults;
pub use channel::{
    simulate_channels, simulate_channels_cancellable, Channel, ChannelError, ChannelRecord,
};
pub use equilibrium::{static_equilibrium, Equilibrium, EquilibriumError};
pub use error::{ScenarioError, SimulationError};
pub use measured::{simulate_measured, MeasuredResponse};
pub use measurement::{
    measure, measure_response, GearMesh, Interference, Mains, MeasuredRecord, Measurement,
    MeasurementError, Mode, Noise, SensorAxis,
};
pub use model::{BearingModel, ModelParams, SignConvention};
pub use scenario::{Contact, InitialState, Integrator, Plan, Record, Scenario, Speed, Theta0};
pub use simulate::{
    simulate, simulate_with_sink, simulate_with_sink_cancellable, IntegratorKind, LoadRegion,
    Response, RunStats, RunSummary, Sample, SampleSink,
};

/// Version of this crate (`bearing-dynamics`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Name and version of this crate and of the model crates it is built on, lowest first.
pub fn crate_versions() -> [(&'static str, &'static str); 5] {
    [
        ("bearing-kinematics", bearing_kinematics::VERSION),
        ("bearing-contact", bearing_contact::VERSION),
        ("bearing-integrators", bearing_integrators::VERSION),
        ("bearing-faults", bearing_faults::VERSION),
        ("bearing-dynamics", VERSION),
    ]
}

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
