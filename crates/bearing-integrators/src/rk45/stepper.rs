//! The stepping API: the caller owns the loop (modelled on diffsol's `OdeSolverMethod`).

use crate::error::IntegrationError;
use crate::inputs::check_len;
use crate::problem::FirstOrderSystem;

use super::dense;
use super::settings::Rk45Settings;
use super::step::{Bufs, Core};
use super::Rk45Stats;

/// A Dormand–Prince run whose caller takes the steps; made by [`Rk45::stepper`](super::Rk45::stepper).
///
/// [`step`](Self::step) takes one accepted step (rejected attempts are retried inside) and
/// returns its end time; the step lands exactly on the next breakpoint of the system (then
/// `enter_segment` is called before the following step) and on the stop time, after which
/// `step` returns [`IntegrationError::StopTimeReached`] until
/// [`set_stop_time`](Self::set_stop_time) moves it. [`interpolate`](Self::interpolate) evaluates
/// the 4th-order continuous extension inside the last step. The numbers are those of
/// [`Rk45::integrate`](super::Rk45::integrate) with the same settings, bit for bit: both run the
/// same step code (`integrate` in a copy compiled for the CPU's vector unit, the stepper in the
/// portable one, which performs the same operations).
///
/// ```
/// use bearing_integrators::{FirstOrderSystem, Rk45, Rk45Settings};
///
/// /// y' = −y.
/// struct Decay;
/// impl FirstOrderSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) { dydt[0] = -y[0]; }
/// }
///
/// let mut rk = Rk45::new(Rk45Settings { rtol: 1e-9, atol: 1e-12, ..Default::default() })?;
/// let mut system = Decay;
/// let mut stepper = rk.stepper(&mut system, 0.0, &[1.0], 2.0)?;
/// let mut y = [0.0];
/// while stepper.t() < 2.0 {
///     let t_start = stepper.t();
///     let t = stepper.step()?;
///     // The middle of the step, from the continuous extension.
///     let t_mid = 0.5 * (t_start + t);
///     stepper.interpolate(t_mid, &mut y)?;
///     assert!((y[0] - (-t_mid).exp()).abs() < 1e-7);
/// }
/// assert_eq!(stepper.t(), 2.0);
/// assert!((stepper.y()[0] - (-2.0f64).exp()).abs() < 1e-9);
/// # Ok::<(), bearing_integrators::IntegrationError>(())
/// ```
pub struct Rk45Stepper<'a, S: FirstOrderSystem> {
    settings: &'a Rk45Settings,
    bufs: Bufs<'a>,
    n: usize,
    system: &'a mut S,
    core: Core,
}

impl<S: FirstOrderSystem> std::fmt::Debug for Rk45Stepper<'_, S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rk45Stepper")
            .field("t", &self.core.t)
            .field("stop_time", &self.core.stop_time())
            .field("stats", &self.core.stats)
            .finish_non_exhaustive()
    }
}

impl<'a, S: FirstOrderSystem> Rk45Stepper<'a, S> {
    pub(crate) fn new(
        settings: &'a Rk45Settings,
        scratch: &'a mut [f64],
        n: usize,
        system: &'a mut S,
        t0: f64,
        y0: &[f64],
        t_stop: f64,
    ) -> Result<Self, IntegrationError> {
        let mut bufs = Bufs::split(scratch, n);
        let core = Core::start(settings, &mut bufs, system, t0, y0, t_stop)?;
        Ok(Self {
            settings,
            bufs,
            n,
            system,
            core,
        })
    }

    /// Takes one accepted step and returns its end time (= [`t`](Self::t)).
    pub fn step(&mut self) -> Result<f64, IntegrationError> {
        let (st, system, b) = (self.settings, &mut *self.system, &mut self.bufs);
        let core = &mut self.core;
        match self.n {
            1 => core.step::<1, S>(st, b, system),
            2 => core.step::<2, S>(st, b, system),
            3 => core.step::<3, S>(st, b, system),
            4 => core.step::<4, S>(st, b, system),
            _ => core.step::<0, S>(st, b, system),
        }
    }

    /// Time of the current state (the end of the last step).
    pub fn t(&self) -> f64 {
        self.core.t
    }

    /// Start of the last step (t0 before the first).
    pub fn step_start(&self) -> f64 {
        self.core.t_prev
    }

    /// The current state y(t).
    pub fn y(&self) -> &[f64] {
        self.core.state(&self.bufs).0
    }

    /// f(t, y) at the current state (the FSAL stage).
    pub fn dydt(&self) -> &[f64] {
        self.core.state(&self.bufs).1
    }

    /// The stop time.
    pub fn stop_time(&self) -> f64 {
        self.core.stop_time()
    }

    /// Moves the stop time to `t_stop`, which must lie after [`t`](Self::t); the breakpoints
    /// are looked up again.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), IntegrationError> {
        self.core.set_stop_time(self.settings, self.system, t_stop)
    }

    /// The counters so far (`samples` stays 0: the caller samples).
    pub fn stats(&self) -> Rk45Stats {
        self.core.stats
    }

    /// The system being integrated (for example to evaluate f at an interpolated state).
    pub fn system(&self) -> &S {
        self.system
    }

    /// y(t) for t inside the last step [[`step_start`](Self::step_start), [`t`](Self::t)] from
    /// the continuous extension (4th order), written into `y`. Within the time tolerance of the
    /// step's end it returns the step's own values, as `integrate`'s output grid does.
    pub fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), IntegrationError> {
        self.dense(t, y, false)
    }

    /// dy/dt(t) inside the last step from the time derivative of the continuous extension
    /// (3rd order; f(t, y) itself at the step's end), written into `dydt`.
    pub fn interpolate_dydt(&mut self, t: f64, dydt: &mut [f64]) -> Result<(), IntegrationError> {
        self.dense(t, dydt, true)
    }

    fn dense(&mut self, t: f64, out: &mut [f64], derivative: bool) -> Result<(), IntegrationError> {
        check_len(if derivative { "dydt" } else { "y" }, out.len(), self.n)?;
        let core = &mut self.core;
        let (t_start, t_end, tol) = (core.t_prev, core.t, core.tol);
        let has_step = core.has_step();
        if !(t.is_finite() && t >= t_start - tol && t <= t_end + tol) || (!has_step && t != t_end) {
            return Err(IntegrationError::OutsideLastStep { t, t_start, t_end });
        }
        if !has_step || t >= t_end - tol {
            let (y, dydt) = core.state(&self.bufs);
            out.copy_from_slice(if derivative { dydt } else { y });
            return Ok(());
        }
        let b = &mut self.bufs;
        core.prepare_dense::<0>(b);
        let theta = (t - t_start) * (1.0 / core.h_step);
        let bc = [&*b.b[0], &*b.b[1], &*b.b[2], &*b.b[3]];
        if derivative {
            let dc = [&*b.k[0], &*b.d[0], &*b.d[1], &*b.d[2]];
            dense::sample::<0>(theta, b.y, bc, b.ys, Some((dc, out)));
        } else {
            dense::sample::<0>(theta, b.y, bc, out, None);
        }
        Ok(())
    }
}
