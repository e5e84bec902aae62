//! Adaptive Dormand–Prince 5(4) with PI step-size control, breakpoints and dense output.
//!
//! Tableau, error estimator, dense-output coefficients, initial step selection and the PI
//! controller follow Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., Springer 1993, §II.4–II.6 and their code `DOPRI5` (Dormand & Prince, J. Comput.
//! Appl. Math. 6 (1980) 19–26; dense output of Shampine, Math. Comp. 46 (1986) 135–150).
//! The method is 5th order with a 4th-order embedded estimate, FSAL (the last stage is
//! f(t_{n+1}, y_{n+1}), reused as the first stage of the next step) and a 4th-order continuous
//! extension.
//!
//! Two ways to run it: [`Rk45::integrate`] runs from t0 to t_end and hands samples to an
//! observer; [`Rk45::stepper`] returns an [`Rk45Stepper`] whose caller takes one accepted step at
//! a time ([`step`](Rk45Stepper::step)), interpolates inside it
//! ([`interpolate`](Rk45Stepper::interpolate)) and moves the stop time
//! ([`set_stop_time`](Rk45Stepper::set_stop_time)). Both drive the same step code, so they
//! give the same numbers, bit for bit.
//!
//! Files: `settings` (the settings), `tableau` (the coefficients as data), `controller`
//! (initial step and PI controller), `step` (one step, breakpoints, stop time), `dense` (the
//! continuous extension), `run` (the loop of `integrate` and its output grid), `stepper` (the
//! public stepping API).

mod controller;
mod dense;
mod run;
mod settings;
mod step;
mod stepper;
mod tableau;

use serde::{Deserialize, Serialize};

use crate::error::IntegrationError;
use crate::inputs::{check_dim, check_len, check_span, check_state};
use crate::observer::FirstOrderObserver;
use crate::problem::FirstOrderSystem;

pub use settings::{DenseDerivative, OutputGrid, Rk45Settings};
pub use stepper::Rk45Stepper;

/// Counters of one [`Rk45::integrate`] run (or of an [`Rk45Stepper`] so far).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Rk45Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of f (stages, initial-step selection, restarts at breakpoints and
    /// [`DenseDerivative::Evaluate`] samples).
    pub evaluations: usize,
    /// Breakpoints landed on.
    pub breakpoints_crossed: usize,
    /// Observer calls.
    pub samples: usize,
}

/// The Dormand–Prince 5(4) integrator. Construct with [`Rk45::new`]; scratch buffers are
/// allocated on the first [`integrate`](Self::integrate) for a dimension and reused afterwards.
#[derive(Debug)]
pub struct Rk45 {
    settings: Rk45Settings,
    scratch: Vec<f64>,
    last_t: f64,
    last_h: f64,
    last_y: Vec<f64>,
}

impl Rk45 {
    /// Validates `settings` (errors name the offending field).
    pub fn new(settings: Rk45Settings) -> Result<Self, IntegrationError> {
        settings.validate()?;
        Ok(Self {
            settings,
            scratch: Vec::new(),
            last_t: f64::NAN,
            last_h: f64::NAN,
            last_y: Vec::new(),
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Rk45Settings {
        &self.settings
    }

    /// Time of the last accepted state of the last `integrate` (NaN before the first run).
    pub fn last_time(&self) -> f64 {
        self.last_t
    }

    /// The last accepted state (at [`last_time`](Self::last_time)).
    pub fn last_y(&self) -> &[f64] {
        &self.last_y
    }

    /// The step size the controller proposed last (useful as `h_init` of a continuation run).
    pub fn last_step_size(&self) -> f64 {
        self.last_h
    }

    /// Integrates y' = f(t, y) from `(t0, y0)` to `t_end` (≥ t0).
    ///
    /// Steps never cross a breakpoint: a step that would is shortened to land on it; there the
    /// system's `enter_segment` is called and f is re-evaluated (no FSAL reuse across the jump).
    /// The observer receives (t, y, dydt) at the times chosen by [`Rk45Settings::output`];
    /// samples that fall on a step end use the step's values (y_{n+1}, f(t_{n+1}, y_{n+1})), so a
    /// sample exactly on a breakpoint comes from the segment that ends there.
    ///
    /// After the first call for a given dimension this performs no heap allocation.
    pub fn integrate<S: FirstOrderSystem, O: FirstOrderObserver>(
        &mut self,
        system: &mut S,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        observer: &mut O,
    ) -> Result<Rk45Stats, IntegrationError> {
        let n = self.prepare_run(system, t0, y0, t_end)?;
        let mut last = run::Last { t: t0, h: f64::NAN };
        let result = run::Run {
            st: &self.settings,
            n,
            t0,
            y0,
            t_end,
            last: &mut last,
            last_y: &mut self.last_y,
            types: std::marker::PhantomData,
        }
        .dispatch(system, observer, &mut self.scratch);
        self.last_t = last.t;
        self.last_h = last.h;
        result
    }

    /// A stepper from `(t0, y0)` with stop time `t_stop` (≥ t0): the caller takes the steps.
    ///
    /// The stepper evaluates f(t0, y0) (after `enter_segment` of the first segment) here; the
    /// initial step size is chosen on the first [`step`](Rk45Stepper::step). The output grid of
    /// the settings is not used (the caller samples with
    /// [`interpolate`](Rk45Stepper::interpolate)). The stepper borrows this integrator's
    /// scratch; [`last_y`](Self::last_y) and friends describe `integrate` runs only.
    pub fn stepper<'a, S: FirstOrderSystem>(
        &'a mut self,
        system: &'a mut S,
        t0: f64,
        y0: &[f64],
        t_stop: f64,
    ) -> Result<Rk45Stepper<'a, S>, IntegrationError> {
        let n = self.prepare_run(system, t0, y0, t_stop)?;
        Rk45Stepper::new(&self.settings, &mut self.scratch, n, system, t0, y0, t_stop)
    }

    /// Checks the arguments of a run and sizes the scratch; returns the dimension.
    fn prepare_run<S: FirstOrderSystem>(
        &mut self,
        system: &S,
        t0: f64,
        y0: &[f64],
        t_end: f64,
    ) -> Result<usize, IntegrationError> {
        let n = system.dim();
        check_dim(n)?;
        check_len("y0", y0.len(), n)?;
        if let Some(a) = &self.settings.atol_per_component {
            check_len("atol_per_component", a.len(), n)?;
        }
        check_span(t0, t_end)?;
        check_state("y0", y0, n)?;
        let len =
            n.checked_mul(step::Bufs::COUNT)
                .ok_or_else(|| IntegrationError::InvalidInput {
                    field: "system",
                    reason: format!("dim() = {n} is too large"),
                })?;
        if self.scratch.len() != len {
            self.scratch.clear();
            self.scratch.resize(len, 0.0);
        }
        if self.last_y.len() != n {
            self.last_y.resize(n, 0.0);
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests;
