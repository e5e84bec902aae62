//! Newmark-β for M a + C v + f_int(t, x) = f_ext(t) with Newton iterations.
//!
//! The scheme (Newmark 1959, "A method of computation for structural dynamics", J. Eng. Mech.
//! Div. ASCE 85; notation of Hughes, *The Finite Element Method*, 2000, §9.1):
//!
//! ```text
//! x_{n+1} = x_n + h v_n + h² [(½ − β) a_n + β a_{n+1}]
//! v_{n+1} = v_n + h [(1 − γ) a_n + γ a_{n+1}]
//! ```
//!
//! Writing a_{n+1} and v_{n+1} as functions of x_{n+1}, the residual
//! r(x) = M a(x) + C v(x) + f_int(t_{n+1}, x) − f_ext(t_{n+1}) is driven to zero by Newton's
//! method, with a_{n+1} as the unknown and Newton matrix M + γh C + βh² ∂f_int/∂x (β h² times
//! the usual effective stiffness K_eff = M/(β h²) + γ C/(β h) + ∂f_int/∂x).
//! With β = ¼, γ = ½ (average acceleration, the default) the scheme is second order,
//! unconditionally stable and conserves the energy of undamped linear systems.
//!
//! Each step starts Newton from a polynomial extrapolation of the last accelerations
//! ([`NewmarkSettings::predictor_order`]), takes a tangent of an earlier evaluation in the
//! Newton matrix (re-formed every 20 steps by default, [`NewtonMatrix::Reused`]; or that of the
//! previous evaluation, [`NewtonMatrix::Lagged`]; or the current one, [`NewtonMatrix::Current`])
//! and stops when the increment is below its tolerance ([`Convergence`]). For small steps, where
//! βh²K_t ≪ M, nearly every step then costs one force evaluation and lands on the Newton
//! solution to round-off; the tests measure both claims.//!
//! Files: `settings` (the settings), `bufs` (the named vectors and matrices of a run), `run` (the
//! loop over the grid, breakpoints and restarts, and the copies per dimension), `step` (one step:
//! predictor and Newton iterations), `newton` (the pieces of an iteration: Newton matrix,
//! residual, finite-difference tangent, norms).

mod bufs;
mod newton;
mod run;
mod settings;
mod step;
#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

use crate::error::IntegrationError;
use crate::inputs::{check_dim, check_len, check_span, check_state};
use crate::linalg::Dense;
use crate::observer::SecondOrderObserver;
use crate::problem::SecondOrderSystem;

pub use settings::{Convergence, LinearSolver, NewmarkSettings, NewtonMatrix, Tangent};

/// Counters of one [`Newmark::integrate`] run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NewmarkStats {
    /// Newmark steps solved (full grid steps plus partial ones).
    pub steps: usize,
    /// How many of those were partial steps: pieces of a grid interval split by a breakpoint, or
    /// the last step to a `t_end` off the grid.
    pub substeps: usize,
    /// Newton iterations (linear solves of the effective system) over the run.
    pub newton_iterations: usize,
    /// Largest number of Newton iterations in one step.
    pub max_newton_iterations: usize,
    /// Breakpoints landed on.
    pub breakpoints_crossed: usize,
}

/// The Newmark-β integrator. Construct with [`Newmark::new`]; scratch buffers for a given
/// dimension are allocated on the first [`integrate`](Self::integrate) and reused afterwards.
#[derive(Debug)]
pub struct Newmark {
    settings: NewmarkSettings,
    /// Scratch of the general (faer) path: the vectors and matrices of [`bufs::Bufs`].
    scratch: Vec<f64>,
    dense: Option<Dense>,
    /// Final state: t, then x, v, a.
    last_t: f64,
    last: Vec<f64>,
}

impl Newmark {
    /// Validates `settings` (errors name the offending field).
    pub fn new(settings: NewmarkSettings) -> Result<Self, IntegrationError> {
        settings.validate()?;
        Ok(Self {
            settings,
            scratch: Vec::new(),
            dense: None,
            last_t: f64::NAN,
            last: Vec::new(),
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &NewmarkSettings {
        &self.settings
    }

    /// Time of the last state reached by `integrate` (NaN before the first run). After an error
    /// this is the last completed step.
    pub fn last_time(&self) -> f64 {
        self.last_t
    }

    /// Displacement at [`last_time`](Self::last_time).
    pub fn last_x(&self) -> &[f64] {
        let n = self.last.len() / 3;
        &self.last[..n]
    }

    /// Velocity at [`last_time`](Self::last_time).
    pub fn last_v(&self) -> &[f64] {
        let n = self.last.len() / 3;
        &self.last[n..2 * n]
    }

    /// Acceleration at [`last_time`](Self::last_time) (left limit if it is a breakpoint).
    pub fn last_a(&self) -> &[f64] {
        let n = self.last.len() / 3;
        &self.last[2 * n..]
    }

    /// Integrates from `(t0, x0, v0)` to `t_end` on the grid t0 + k·dt.
    ///
    /// The initial acceleration solves M a0 = f_ext(t0) − C v0 − f_int(t0, x0). A breakpoint
    /// inside a grid interval splits it into substeps that land exactly on the breakpoint; after
    /// the breakpoint the system's `enter_segment` is called and the acceleration is re-solved from
    /// the equation of motion (the restart). The observer is called at t0 and at every
    /// `stride`-th grid point with (t, x, v, a), never at substeps; at a grid point that is a
    /// breakpoint it sees the left limit. If `t_end` is off the grid the run ends with a partial
    /// step to `t_end` that is not observed; the final state is available from
    /// [`last_x`](Self::last_x) etc.
    ///
    /// After the first call for a given dimension this performs no heap allocation.
    pub fn integrate<S: SecondOrderSystem, O: SecondOrderObserver>(
        &mut self,
        system: &mut S,
        t0: f64,
        x0: &[f64],
        v0: &[f64],
        t_end: f64,
        observer: &mut O,
    ) -> Result<NewmarkStats, IntegrationError> {
        let n = system.dim();
        check_inputs(n, t0, x0, v0, t_end)?;
        if self.last.len() != 3 * n {
            self.last.resize(3 * n, 0.0);
        }
        let use_small = n <= 4 && self.settings.linear_solver == LinearSolver::Auto;
        let dense = if use_small {
            None
        } else {
            let len = bufs::scratch_len(n);
            if self.scratch.len() != len {
                self.scratch.clear();
                self.scratch.resize(len, 0.0);
            }
            if self.dense.as_ref().map(Dense::dim) != Some(n) {
                self.dense = Some(Dense::new(n));
            }
            self.dense.as_mut()
        };
        let settings = self.settings.clone();
        let run = run::Run {
            settings: &settings,
            args: run::Args { t0, x0, v0, t_end },
            last: run::Last {
                t: &mut self.last_t,
                state: &mut self.last,
            },
            dense,
            types: std::marker::PhantomData,
        };
        run.dispatch(system, observer, &mut self.scratch)
    }
}

fn check_inputs(
    n: usize,
    t0: f64,
    x0: &[f64],
    v0: &[f64],
    t_end: f64,
) -> Result<(), IntegrationError> {
    check_dim(n)?;
    check_len("x0", x0.len(), n)?;
    check_len("v0", v0.len(), n)?;
    check_span(t0, t_end)?;
    check_state("x0", x0, n)?;
    check_state("v0", v0, n)
}
