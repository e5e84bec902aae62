//! Time integrators for smooth-by-segments ODEs: Newmark-β with Newton iterations (full or
//! modified Newton) for second-order systems and adaptive Dormand–Prince 5(4) with dense output
//! for first-order systems. The crate knows nothing of bearings.
//!
//! # Guide
//!
//! * Implement [`SecondOrderSystem`] (M a + C v + f_int(t, x) = f_ext(t)) and integrate it with
//!   [`Newmark`] on a fixed grid, or implement [`FirstOrderSystem`] (y' = f(t, y)) and integrate
//!   it with [`Rk45`].
//! * Both honour *breakpoints*: times where the right-hand side jumps, reported by
//!   `next_breakpoint(t)`. Integrators land exactly on them and call `enter_segment` before each
//!   smooth segment, so the order of the method is kept across jumps.
//! * Results go to an observer: any closure `|t, x, v, a|` / `|t, y, dydt|`, a preallocated
//!   recorder ([`SecondOrderRecorder`], [`FirstOrderRecorder`], [`SliceRecorder`]) or
//!   [`NullObserver`].
//! * Settings structs are serde-(de)serialisable with defaults for every field; constructors
//!   validate them and every failure is an [`IntegrationError`] naming the field or time.
//! * After set-up (the first call per dimension) `integrate` does not allocate.
//! * RK45 can also be driven one step at a time: [`Rk45::stepper`] returns an [`Rk45Stepper`]
//!   with `step`, `interpolate` and a movable stop time (modelled on diffsol's
//!   `OdeSolverMethod`); it gives the numbers of `integrate`, bit for bit.
//! * Small dimensions (Newmark ≤ 4, RK45 ≤ 4) run in copies with the dimension fixed at compile
//!   time; on x86-64 CPUs with AVX2 every copy runs as compiled for AVX2, chosen once at run
//!   time. The code is written once, without intrinsics: the copies perform the same IEEE-754
//!   operations in the same order (no fused multiply-add), so the results are bit-identical
//!   whichever runs.
//!
//! # Example
//!
//! A damped oscillator x'' + 2ζω x' + ω² x = 0, x(0) = 1, v(0) = 0 integrated with Newmark and
//! compared with its analytic solution:
//!
//! ```
//! use bearing_integrators::{Newmark, NewmarkSettings, SecondOrderSystem};
//!
//! struct Oscillator { omega: f64, zeta: f64 }
//! impl SecondOrderSystem for Oscillator {
//!     fn dim(&self) -> usize { 1 }
//!     fn mass(&self, m: &mut [f64]) { m[0] = 1.0; }
//!     fn damping(&self, c: &mut [f64]) { c[0] = 2.0 * self.zeta * self.omega; }
//!     fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
//!         f[0] = self.omega * self.omega * x[0];
//!         if let Some(k) = k { k[0] = self.omega * self.omega; }
//!     }
//!     fn external_force(&self, _t: f64, f: &mut [f64]) { f[0] = 0.0; }
//! }
//!
//! let (omega, zeta) = (2.0 * std::f64::consts::PI, 0.05);
//! let mut system = Oscillator { omega, zeta };
//! let mut newmark = Newmark::new(NewmarkSettings { dt: 1e-4, ..Default::default() })?;
//! let mut max_err = 0.0f64;
//! let wd = omega * (1.0 - zeta * zeta).sqrt();
//! newmark.integrate(&mut system, 0.0, &[1.0], &[0.0], 2.0, &mut |t: f64, x: &[f64], _v: &[f64], _a: &[f64]| {
//!     let exact = (-zeta * omega * t).exp()
//!         * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin());
//!     max_err = max_err.max((x[0] - exact).abs());
//! })?;
//! assert!(max_err < 1e-6, "error {max_err}");
//! # Ok::<(), bearing_integrators::IntegrationError>(())
//! ```
#![warn(missing_docs)]

mod breakpoints;
pub mod error;
pub(crate) mod fastmath;
mod inputs;
mod linalg;
pub mod newmark;
pub mod observer;
pub mod problem;
pub mod rk45;
mod simd;
#[cfg(test)]
mod test_systems;

pub use error::IntegrationError;
pub use newmark::{
    Convergence, LinearSolver, Newmark, NewmarkSettings, NewmarkStats, NewtonMatrix, Tangent,
};
pub use observer::{
    Channel, FirstOrderObserver, FirstOrderRecorder, NullObserver, SecondOrderObserver,
    SecondOrderRecorder, SliceRecorder, STOP_POLL_STEPS,
};
pub use problem::{FirstOrderSystem, SecondOrderSystem};
pub use rk45::{DenseDerivative, OutputGrid, Rk45, Rk45Settings, Rk45Stats, Rk45Stepper};

/// Version of this crate (`bearing-integrators`), e.g. for provenance records and `bearing --version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
