//! The one error type of the crate.

/// Everything that can go wrong when setting up or running an integrator.
///
/// Every variant names what is wrong: a setting's field, the offending time, the iteration count.
/// Library code returns these instead of panicking on user input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegrationError {
    /// A setting is out of its valid range (for example `dt <= 0`, `rtol <= 0`, NaN).
    #[error("invalid setting `{field}`: {reason}")]
    InvalidSetting {
        /// The settings field, spelled as in the settings struct.
        field: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// An argument of `integrate` is invalid (for example a NaN initial state, `t_end < t0`).
    #[error("invalid input `{field}`: {reason}")]
    InvalidInput {
        /// The argument, spelled as in the `integrate` signature.
        field: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// A slice does not have the length the system's `dim()` asks for.
    #[error("dimension mismatch for `{field}`: expected length {expected}, got {actual}")]
    DimensionMismatch {
        /// The argument or setting whose length is wrong.
        field: &'static str,
        /// The length the system's dimension requires.
        expected: usize,
        /// The length that was given.
        actual: usize,
    },
    /// Newton–Raphson on the Newmark effective system did not converge within
    /// `max_iterations` at the step ending at time `t`.
    #[error(
        "Newton-Raphson did not converge at t = {t} after {iterations} iterations \
         (residual infinity-norm {residual:e})"
    )]
    NewtonDiverged {
        /// End time of the step that failed.
        t: f64,
        /// Iterations performed.
        iterations: usize,
        /// Infinity-norm of the last residual (force units of the system).
        residual: f64,
    },
    /// A matrix that has to be inverted (mass matrix or Newmark effective stiffness) is singular.
    #[error("singular {matrix} matrix at t = {t}")]
    SingularMatrix {
        /// Which matrix: `"mass"` or `"effective stiffness"`.
        matrix: &'static str,
        /// Time at which it was factorised.
        t: f64,
    },
    /// The adaptive step size fell below `h_min` or below round-off relative to `t`.
    #[error("step size underflow at t = {t}: h = {h:e}")]
    StepSizeUnderflow {
        /// Time at which the step failed.
        t: f64,
        /// The rejected step size.
        h: f64,
    },
    /// The state or its derivative became NaN or infinite.
    #[error("non-finite state or derivative at t = {t}")]
    NonFinite {
        /// Time at which the non-finite value appeared.
        t: f64,
    },
    /// The adaptive integrator needed more than `max_steps` steps.
    #[error("maximum number of steps ({max_steps}) reached at t = {t}")]
    MaxSteps {
        /// Time reached.
        t: f64,
        /// The limit from the settings.
        max_steps: usize,
    },
    /// A stepper was asked for a step, but it has reached its stop time (move it with
    /// `set_stop_time`).
    #[error("the stop time t = {t} has been reached; set a later stop time to continue")]
    StopTimeReached {
        /// The stop time.
        t: f64,
    },
    /// A stepper was asked to interpolate at a time outside its last step.
    #[error("t = {t} is outside the last step [{t_start}, {t_end}]")]
    OutsideLastStep {
        /// The requested time.
        t: f64,
        /// Start of the last step.
        t_start: f64,
        /// End of the last step.
        t_end: f64,
    },
    /// A system's `next_breakpoint(t)` returned a value that is not strictly after `t` or not
    /// finite.
    #[error(
        "next_breakpoint({t}) returned {breakpoint}, which is not a finite time strictly after t"
    )]
    InvalidBreakpoint {
        /// The argument given to `next_breakpoint`.
        t: f64,
        /// The value it returned.
        breakpoint: f64,
    },
    /// The observer asked the run to stop (`stop_requested`, e.g. on Ctrl-C).
    #[error("cancelled at t = {t}")]
    Cancelled {
        /// Time reached.
        t: f64,
    },
}
