//! Settings of [`Newmark`](super::Newmark): the scheme's β and γ, the step, Newton's options.

use serde::{Deserialize, Serialize};

use crate::error::IntegrationError;

/// How the tangent stiffness ∂f_int/∂x is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Tangent {
    /// From `internal_force(.., Some(tangent))` (the default).
    #[default]
    Analytic,
    /// Forward differences of `internal_force` with perturbation √ε·max(|x_j|, ‖x‖∞) (√ε if
    /// that is zero); costs `dim` extra force evaluations per iteration.
    FiniteDifference,
}

/// Which linear solver factorises the effective stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LinearSolver {
    /// Stack-array fast path (closed form for dimension 1 and 2, Gaussian elimination with
    /// partial pivoting for 3 and 4) when `dim ≤ 4`, faer's LU otherwise (the default).
    #[default]
    Auto,
    /// Always faer's LU with partial pivoting.
    Faer,
}

/// When a Newton iteration counts as converged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Convergence {
    /// The increment test alone (the default): the iterate after an update whose increment
    /// passes the test is accepted. The error left after that update is the next increment:
    /// of the order of the squared increment for Newton ([`NewtonMatrix::Current`]), and the
    /// increment times the contraction rate for modified Newton ([`NewtonMatrix::Lagged`],
    /// [`NewtonMatrix::Reused`]); either way below the increment tolerance. With a good
    /// predictor (see [`NewmarkSettings::predictor_order`]) most steps of a smooth problem need
    /// one iteration, that is one force evaluation.
    #[default]
    Increment,
    /// The increment test and the residual test, both on the same iteration: the residual is
    /// that at the start of the iteration, so a step needs at least two iterations unless the
    /// predictor already satisfies the equation of motion.
    IncrementAndResidual,
}

/// Which tangent stiffness enters the Newton matrix M + γh C + βh² K_t.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NewtonMatrix {
    /// The tangent of the previous force evaluation (the previous iteration, or the end of the
    /// previous step): "modified Newton" (the chord method). It converges linearly
    /// with the rate ‖(M + γhC + βh²K_t)⁻¹ βh² ΔK_t‖, where ΔK_t is the change of the tangent
    /// since that evaluation; when βh²K_t is small against M, as for small steps, that rate is
    /// tiny and one iteration is as good as Newton's. The factorisation no longer waits for the
    /// current evaluation, which shortens each step. After a restart (t0, a breakpoint) the first
    /// iteration uses the current tangent.
    Lagged,
    /// The tangent at the current iterate: Newton–Raphson with quadratic convergence.
    Current,
    /// Modified Newton with the tangent kept over several steps, as stiff solvers keep their
    /// Jacobian (CVODE re-forms its Newton matrix at most every 20 steps: Hindmarsh et al.,
    /// ACM TOMS 31 (2005) 363–396). The tangent is evaluated (with the force) at the first
    /// iteration after a restart (t0, a breakpoint), at every iteration after the first of a
    /// step (a second iteration is the sign of a stale matrix), and once `refresh_steps` steps
    /// have passed since the last one; the other evaluations compute the force alone.
    /// `refresh_steps = 1` is [`Lagged`](Self::Lagged). The default, with 20 steps: at
    /// dt = 1 µs on the bearing βh²K_t/M is about 1e-5, so the age of the tangent changes no
    /// iteration count, and most evaluations skip the tangent's five sums per ball.
    Reused {
        /// Steps after which the tangent is evaluated again (≥ 1).
        refresh_steps: usize,
    },
}

impl Default for NewtonMatrix {
    /// [`NewtonMatrix::Reused`] with `refresh_steps = 20`.
    fn default() -> Self {
        NewtonMatrix::Reused { refresh_steps: 20 }
    }
}

/// Settings of [`Newmark`]. Every field has a default (see [`Default`]); unknown fields are
/// rejected when deserialising.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NewmarkSettings {
    /// Newmark β, 0 < β ≤ 1 (default ¼). Unconditional stability needs 2β ≥ γ ≥ ½.
    pub beta: f64,
    /// Newmark γ, ½ ≤ γ ≤ 1 (default ½; γ > ½ adds numerical damping and drops to first order).
    pub gamma: f64,
    /// Step size in units of `t` (default 1e-6).
    pub dt: f64,
    /// Maximum Newton iterations per step (default 20).
    pub max_iterations: usize,
    /// Relative increment tolerance (default 1e-10): converged when
    /// ‖Δx‖∞ ≤ `increment_tol`·max(‖x_{n+1}‖∞, ‖x_{n+1} − x_n‖∞) + `increment_atol`.
    pub increment_tol: f64,
    /// Absolute increment tolerance in units of `x` (default 0).
    pub increment_atol: f64,
    /// Convergence test (default [`Convergence::Increment`]).
    pub convergence: Convergence,
    /// Tangent in the Newton matrix (default [`NewtonMatrix::Reused`] every 20 steps).
    pub newton_matrix: NewtonMatrix,
    /// Order of the polynomial extrapolation of the accelerations at the previous grid points
    /// that gives the first Newton iterate of a_{n+1}: 0 takes a_n, 1 takes 2a_n − a_{n−1}, 2
    /// (the default) takes 3a_n − 3a_{n−1} + a_{n−2} (Newton–Gregory backward differences). The
    /// order drops to what the history since the last restart (t0, a breakpoint) or partial step
    /// allows. Only the starting point of Newton changes, not the converged solution.
    pub predictor_order: usize,
    /// Relative residual tolerance (default 1e-10), used by
    /// [`Convergence::IncrementAndResidual`]: converged when
    /// ‖r‖∞ ≤ `residual_tol`·max(‖M a‖∞, ‖C v‖∞, ‖f_int‖∞, ‖f_ext‖∞) + `residual_atol`.
    /// `r` is the residual at the start of the final iteration; Newton's quadratic convergence
    /// makes the residual after the final update smaller still. A residual below the round-off
    /// floor 64·ε·max_i Σ_j (|M_ij a_j| + |C_ij v_j| + |K_ij x_j|) is also accepted (with
    /// `K` the tangent stiffness): it matters when forces nearly cancel.
    pub residual_tol: f64,
    /// Absolute residual tolerance in force units (default 0).
    pub residual_atol: f64,
    /// Tangent stiffness source (default [`Tangent::Analytic`]).
    pub tangent: Tangent,
    /// The observer is called at t0 and at every `stride`-th grid point (default 1, ≥ 1).
    pub stride: usize,
    /// Linear solver (default [`LinearSolver::Auto`]).
    pub linear_solver: LinearSolver,
}

impl Default for NewmarkSettings {
    fn default() -> Self {
        Self {
            beta: 0.25,
            gamma: 0.5,
            dt: 1e-6,
            max_iterations: 20,
            increment_tol: 1e-10,
            increment_atol: 0.0,
            residual_tol: 1e-10,
            residual_atol: 0.0,
            convergence: Convergence::Increment,
            newton_matrix: NewtonMatrix::default(),
            predictor_order: 2,
            tangent: Tangent::Analytic,
            stride: 1,
            linear_solver: LinearSolver::Auto,
        }
    }
}

impl NewmarkSettings {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        fn bad(field: &'static str, reason: String) -> Result<(), IntegrationError> {
            Err(IntegrationError::InvalidSetting { field, reason })
        }
        if !(self.beta.is_finite() && self.beta > 0.0 && self.beta <= 1.0) {
            return bad("beta", format!("must be in (0, 1], got {}", self.beta));
        }
        if !(self.gamma.is_finite() && (0.5..=1.0).contains(&self.gamma)) {
            return bad("gamma", format!("must be in [0.5, 1], got {}", self.gamma));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", format!("must be finite and > 0, got {}", self.dt));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        for (field, v) in [
            ("increment_tol", self.increment_tol),
            ("increment_atol", self.increment_atol),
            ("residual_tol", self.residual_tol),
            ("residual_atol", self.residual_atol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be finite and >= 0, got {v}"));
            }
        }
        if self.increment_tol == 0.0 && self.increment_atol == 0.0 {
            return bad(
                "increment_tol",
                "increment_tol and increment_atol cannot both be 0".into(),
            );
        }
        if self.residual_tol == 0.0 && self.residual_atol == 0.0 {
            return bad(
                "residual_tol",
                "residual_tol and residual_atol cannot both be 0".into(),
            );
        }
        if self.stride == 0 {
            return bad("stride", "must be at least 1".into());
        }
        if self.predictor_order > 2 {
            return bad(
                "predictor_order",
                format!("must be 0, 1 or 2, got {}", self.predictor_order),
            );
        }
        if self.newton_matrix == (NewtonMatrix::Reused { refresh_steps: 0 }) {
            return bad(
                "newton_matrix.refresh_steps",
                "must be at least 1, got 0".into(),
            );
        }
        Ok(())
    }
}
