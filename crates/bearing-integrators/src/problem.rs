//! The problem traits: what a user implements to be integrated.
//!
//! Both traits share the breakpoint protocol: a system may declare times where its right-hand side
//! jumps (for the bearing model: the edges of the fault's stiffness pulses). Integrators never step
//! across a breakpoint: they land exactly on it, and before integrating each smooth segment
//! `[t_start, t_end]` (consecutive breakpoints or the ends of the run) they call
//! [`enter_segment`](FirstOrderSystem::enter_segment), so a system whose discontinuous part is
//! constant between breakpoints can freeze it there (for example evaluate its pulse train at the
//! segment midpoint) and the integrator never sees the jump.

/// A first-order system y' = f(t, y).
pub trait FirstOrderSystem {
    /// Number of state components.
    fn dim(&self) -> usize;

    /// Writes f(t, y) into `dydt` (`y.len() == dydt.len() == self.dim()`). Must not allocate.
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);

    /// The first breakpoint strictly after `t`, if any. Default: none.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Called by the integrator before it integrates the smooth segment `[t_start, t_end]`.
    /// Default: nothing.
    fn enter_segment(&mut self, _t_start: f64, _t_end: f64) {}
}

/// A second-order system M a + C v + f_int(t, x) = f_ext(t) with constant mass and damping.
///
/// Matrices are dense, row-major, `dim × dim`.
pub trait SecondOrderSystem {
    /// Number of degrees of freedom.
    fn dim(&self) -> usize;

    /// Writes the mass matrix M (row-major) into `m`.
    fn mass(&self, m: &mut [f64]);

    /// Writes the viscous damping matrix C (row-major) into `c`.
    fn damping(&self, c: &mut [f64]);

    /// Writes the internal (restoring) force f_int(t, x) into `force` and, when `tangent` is
    /// given, its tangent stiffness ∂f_int/∂x (row-major) into it, from one pass. Must not allocate.
    fn internal_force(&self, t: f64, x: &[f64], force: &mut [f64], tangent: Option<&mut [f64]>);

    /// Writes the external force f_ext(t) into `force`.
    fn external_force(&self, t: f64, force: &mut [f64]);

    /// The first breakpoint strictly after `t`, if any. Default: none.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Called by the integrator before it integrates the smooth segment `[t_start, t_end]`.
    /// Default: nothing.
    fn enter_segment(&mut self, _t_start: f64, _t_end: f64) {}
}
