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
//! solution to round-off; the tests measure both claims.

use serde::{Deserialize, Serialize};

use crate::breakpoints::{next_breakpoint_after, snap_tol};
use crate::error::IntegrationError;
use crate::inputs::{check_dim, check_len, check_span, check_state};
use crate::linalg::{Dense, LinearSolve, Small};
use crate::observer::SecondOrderObserver;
use crate::problem::SecondOrderSystem;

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
    /// Scratch for the general (faer) path: 12 vectors and 6 matrices.
    scratch: Vec<f64>,
    dense: Option<Dense>,
    /// Final state: t, then x, v, a.
    last_t: f64,
    last: Vec<f64>,
}

const NVEC: usize = 14;
/// Multiple of ε·max_i Σ_j (|M_ij a_j| + |C_ij v_j| + |K_ij x_j|) accepted as the residual's
/// round-off floor.
const ROUNDOFF: f64 = 64.0 * f64::EPSILON;
const NMAT: usize = 7;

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
        let settings = self.settings.clone();
        let last = Last {
            t: &mut self.last_t,
            state: &mut self.last,
        };
        let args = Args { t0, x0, v0, t_end };
        if use_small {
            match n {
                1 => run_small::<1, S, O>(&settings, system, args, observer, last),
                #[cfg(target_arch = "x86_64")]
                2 if crate::simd::avx2_available() => {
                    // SAFETY: `avx2_available` checked the CPU, the precondition of calling a
                    // function compiled with `target_feature(enable = "avx2")`.
                    #[allow(unsafe_code)]
                    unsafe {
                        run_small_avx2::<2, S, O>(&settings, system, args, observer, last)
                    }
                }
                2 => run_small::<2, S, O>(&settings, system, args, observer, last),
                3 => run_small::<3, S, O>(&settings, system, args, observer, last),
                _ => run_small::<4, S, O>(&settings, system, args, observer, last),
            }
        } else {
            let len = NVEC * n + NMAT * n * n;
            if self.scratch.len() != len {
                self.scratch.clear();
                self.scratch.resize(len, 0.0);
            }
            if self.dense.as_ref().map(Dense::dim) != Some(n) {
                self.dense = Some(Dense::new(n));
            }
            let Some(dense) = self.dense.as_mut() else {
                unreachable!("dense solver was just created")
            };
            let bufs = Bufs::split(&mut self.scratch, n);
            let mut core = Core::<_, 0> {
                s: &settings,
                n,
                b: bufs,
                lin: dense,
                hist: 0,
                have_kp: false,
                kp_age: 0,
            };
            core.run(system, args, observer, last)
        }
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

#[derive(Clone, Copy)]
pub(crate) struct Args<'a> {
    pub(crate) t0: f64,
    pub(crate) x0: &'a [f64],
    pub(crate) v0: &'a [f64],
    pub(crate) t_end: f64,
}

pub(crate) struct Last<'a> {
    pub(crate) t: &'a mut f64,
    pub(crate) state: &'a mut Vec<f64>,
}

struct Bufs<'a> {
    x: &'a mut [f64],
    v: &'a mut [f64],
    a: &'a mut [f64],
    /// Predictor part x_n + h v_n + h²(½ − β) a_n.
    xt: &'a mut [f64],
    /// Predictor part v_n + h (1 − γ) a_n.
    vt: &'a mut [f64],
    /// Newton iterate of x_{n+1}.
    xi: &'a mut [f64],
    fint: &'a mut [f64],
    fext: &'a mut [f64],
    r: &'a mut [f64],
    dx: &'a mut [f64],
    xp: &'a mut [f64],
    fp: &'a mut [f64],
    /// Accelerations at the previous two grid points (predictor history).
    a1: &'a mut [f64],
    a2: &'a mut [f64],
    m: &'a mut [f64],
    c: &'a mut [f64],
    klin: &'a mut [f64],
    kt: &'a mut [f64],
    keff: &'a mut [f64],
    /// Tangent of the previous force evaluation ([`NewtonMatrix::Lagged`]).
    kp: &'a mut [f64],
    mfac: &'a mut [f64],
}

impl<'a> Bufs<'a> {
    fn split(data: &'a mut [f64], n: usize) -> Self {
        let (vecs, mats) = data.split_at_mut(NVEC * n);
        let mut v = vecs.chunks_exact_mut(n);
        let mut m = mats.chunks_exact_mut(n * n);
        let mut nv = || v.next().unwrap_or_default();
        let (x, vv, a, xt, vt, xi, fint, fext, r, dx, xp, fp, a1, a2) = (
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
            nv(),
        );
        let mut nm = || m.next().unwrap_or_default();
        let (mm, c, klin, kt, keff, kp, mfac) = (nm(), nm(), nm(), nm(), nm(), nm(), nm());
        Self {
            x,
            v: vv,
            a,
            xt,
            vt,
            xi,
            fint,
            fext,
            r,
            dx,
            xp,
            fp,
            a1,
            a2,
            m: mm,
            c,
            klin,
            kt,
            keff,
            kp,
            mfac,
        }
    }
}

/// The stack path for dimension N (its own function per N).
#[inline(never)]
pub(crate) fn run_small<const N: usize, S: SecondOrderSystem, O: SecondOrderObserver>(
    settings: &NewmarkSettings,
    system: &mut S,
    args: Args<'_>,
    observer: &mut O,
    last: Last<'_>,
) -> Result<NewmarkStats, IntegrationError> {
    run_small_impl::<N, S, O>(settings, system, args, observer, last)
}

/// [`run_small`] compiled with AVX2 enabled, for the system's force evaluation inlined into it.
/// Separate multiplies and adds (no FMA): the same bits as [`run_small`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
pub(crate) fn run_small_avx2<const N: usize, S: SecondOrderSystem, O: SecondOrderObserver>(
    settings: &NewmarkSettings,
    system: &mut S,
    args: Args<'_>,
    observer: &mut O,
    last: Last<'_>,
) -> Result<NewmarkStats, IntegrationError> {
    run_small_impl::<N, S, O>(settings, system, args, observer, last)
}

#[inline(always)]
fn run_small_impl<const N: usize, S: SecondOrderSystem, O: SecondOrderObserver>(
    settings: &NewmarkSettings,
    system: &mut S,
    args: Args<'_>,
    observer: &mut O,
    last: Last<'_>,
) -> Result<NewmarkStats, IntegrationError> {
    // One local array per buffer (not one block), so that once everything is inlined the
    // compiler can keep them in registers; the observer gets copies (see `observe`).
    let z = [0.0f64; N];
    let (mut x, mut v, mut a, mut xt, mut vt, mut xi, mut fint) = (z, z, z, z, z, z, z);
    let (mut fext, mut r, mut dx, mut xp, mut fp, mut a1, mut a2) = (z, z, z, z, z, z, z);
    let zm = [[0.0f64; N]; N];
    let (mut m, mut c, mut klin, mut kt) = (zm, zm, zm, zm);
    let (mut keff, mut kp, mut mfac) = (zm, zm, zm);
    let (x, v, a, xt, vt, xi, fint) =
        (&mut x, &mut v, &mut a, &mut xt, &mut vt, &mut xi, &mut fint);
    let (fext, r, dx, xp, fp, a1, a2) = (
        &mut fext, &mut r, &mut dx, &mut xp, &mut fp, &mut a1, &mut a2,
    );
    let (m, c, klin, kt) = (&mut m, &mut c, &mut klin, &mut kt);
    let (keff, kp, mfac) = (&mut keff, &mut kp, &mut mfac);
    let b = Bufs {
        x,
        v,
        a,
        xt,
        vt,
        xi,
        fint,
        fext,
        r,
        dx,
        xp,
        fp,
        a1,
        a2,
        m: m.as_flattened_mut(),
        c: c.as_flattened_mut(),
        klin: klin.as_flattened_mut(),
        kt: kt.as_flattened_mut(),
        keff: keff.as_flattened_mut(),
        kp: kp.as_flattened_mut(),
        mfac: mfac.as_flattened_mut(),
    };
    let mut lin = Small::<N>;
    let mut core = Core::<_, N> {
        s: settings,
        n: N,
        b,
        lin: &mut lin,
        hist: 0,
        have_kp: false,
        kp_age: 0,
    };
    core.run(system, args, observer, last)
}

/// The Newmark loop over scratch buffers; `N > 0` fixes the dimension at compile time (the
/// stack path), `N = 0` takes it from `n` (the faer path).
struct Core<'a, L: LinearSolve, const N: usize> {
    s: &'a NewmarkSettings,
    n: usize,
    b: Bufs<'a>,
    lin: &'a mut L,
    /// Consecutive full grid steps since the last restart or partial step (predictor history).
    hist: usize,
    /// Whether `b.kp` holds a tangent of the current segment.
    have_kp: bool,
    /// Steps accepted since `b.kp` was evaluated.
    kp_age: usize,
}

/// max without NaN handling (compiles to one `maxsd`); NaNs are caught separately.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

#[inline(always)]
fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

impl<L: LinearSolve, const N: usize> Core<'_, L, N> {
    /// The dimension (a compile-time constant on the stack path).
    #[inline(always)]
    fn dim(&self) -> usize {
        if N > 0 {
            N
        } else {
            self.n
        }
    }

    #[inline(always)]
    fn run<S: SecondOrderSystem, O: SecondOrderObserver>(
        &mut self,
        system: &mut S,
        args: Args<'_>,
        observer: &mut O,
        last: Last<'_>,
    ) -> Result<NewmarkStats, IntegrationError> {
        let n = self.dim();
        let mut stats = NewmarkStats::default();
        let mut t = args.t0;
        let result = self.run_steps(system, args, observer, &mut t, &mut stats);
        *last.t = t;
        last.state[..n].copy_from_slice(self.b.x);
        last.state[n..2 * n].copy_from_slice(self.b.v);
        last.state[2 * n..3 * n].copy_from_slice(self.b.a);
        result.map(|()| stats)
    }

    /// The loop of [`run`](Self::run); `t` and `stats` stay valid after an error.
    #[inline(always)]
    fn run_steps<S: SecondOrderSystem, O: SecondOrderObserver>(
        &mut self,
        system: &mut S,
        args: Args<'_>,
        observer: &mut O,
        t: &mut f64,
        stats: &mut NewmarkStats,
    ) -> Result<(), IntegrationError> {
        let Args { t0, x0, v0, t_end } = args;
        let dt = self.s.dt;
        let stride = self.s.stride;
        {
            self.b.x.copy_from_slice(x0);
            self.b.v.copy_from_slice(v0);
            system.mass(self.b.m);
            system.damping(self.b.c);
            if !self
                .b
                .m
                .iter()
                .chain(self.b.c.iter())
                .all(|v| v.is_finite())
            {
                return Err(IntegrationError::NonFinite { t: t0 });
            }
            // Linear part M + γ dt C of the Newton matrix for the grid step.
            let c1 = self.s.gamma * dt;
            for ((k, m), c) in self
                .b
                .klin
                .iter_mut()
                .zip(self.b.m.iter())
                .zip(self.b.c.iter())
            {
                *k = m + c1 * c;
            }

            let tol = snap_tol(t0, t_end, dt);
            let next =
                |s: &S, t: f64| next_breakpoint_after(|q| s.next_breakpoint(q), t, t_end, tol);
            let mut bp = next(system, t0)?;
            system.enter_segment(t0, bp.unwrap_or(t_end));
            self.solve_acceleration(system, t0)?;
            self.observe(observer, t0);

            // Grid: last k with t0 + k dt ≤ t_end (within tolerance).
            let span = t_end - t0;
            let mut k_last = (span / dt).floor() as usize;
            while t0 + (k_last + 1) as f64 * dt <= t_end + tol {
                k_last += 1;
            }
            while k_last > 0 && t0 + k_last as f64 * dt > t_end + tol {
                k_last -= 1;
            }
            let t_grid_last = t0 + k_last as f64 * dt;
            let partial_end = t_end - t_grid_last > tol;
            let k_total = k_last + usize::from(partial_end);

            let mut until_observe = stride;
            // Half-open ranges: `RangeInclusive` iteration costs more in this hot loop.
            for k in 1..k_total + 1 {
                let on_grid = k <= k_last;
                let t_target = if on_grid { t0 + k as f64 * dt } else { t_end };
                let mut at_grid_start = true;
                let mut pending_restart = false;
                loop {
                    let (stop, hits_bp) = match bp {
                        Some(b) if b < t_target - tol => (b, true),
                        Some(b) if b <= t_target + tol => (t_target, true),
                        _ => (t_target, false),
                    };
                    let full = at_grid_start && on_grid && stop == t_target;
                    let h = if full { dt } else { stop - *t };
                    // The next grid time, announced to the system during this step.
                    let t_next = (full && k < k_last).then(|| t0 + (k + 1) as f64 * dt);
                    let iters = self.step(system, stop, h, full, t_next)?;
                    stats.steps += 1;
                    stats.substeps += usize::from(!full);
                    stats.newton_iterations += iters;
                    stats.max_newton_iterations = stats.max_newton_iterations.max(iters);
                    *t = stop;
                    at_grid_start = false;
                    if hits_bp {
                        stats.breakpoints_crossed += 1;
                        bp = next(system, stop)?;
                        if stop == t_target {
                            pending_restart = true;
                        } else {
                            system.enter_segment(stop, bp.unwrap_or(t_end));
                            self.solve_acceleration(system, stop)?;
                        }
                    }
                    if stop == t_target {
                        break;
                    }
                }
                if on_grid {
                    until_observe -= 1;
                    if until_observe == 0 {
                        until_observe = stride;
                        self.observe(observer, *t);
                    }
                }
                if pending_restart {
                    system.enter_segment(*t, bp.unwrap_or(t_end));
                    self.solve_acceleration(system, *t)?;
                }
            }
            Ok(())
        }
    }

    /// Hands (t, x, v, a) to the observer; on the stack path as copies, so the state itself
    /// never escapes into the (not inlined) observer and can stay in registers.
    #[inline(always)]
    fn observe<O: SecondOrderObserver>(&self, observer: &mut O, t: f64) {
        if N > 0 {
            let mut s = [[0.0f64; N]; 3];
            s[0].copy_from_slice(&self.b.x[..N]);
            s[1].copy_from_slice(&self.b.v[..N]);
            s[2].copy_from_slice(&self.b.a[..N]);
            observer.observe(t, &s[0], &s[1], &s[2]);
        } else {
            observer.observe(t, self.b.x, self.b.v, self.b.a);
        }
    }

    /// a = M⁻¹ (f_ext(t) − C v − f_int(t, x)).
    #[inline(always)]
    fn solve_acceleration<S: SecondOrderSystem>(
        &mut self,
        system: &S,
        t: f64,
    ) -> Result<(), IntegrationError> {
        let n = self.dim();
        self.hist = 0;
        self.have_kp = false;
        let b = &mut self.b;
        system.external_force(t, b.fext);
        system.internal_force(t, b.x, b.fint, None);
        for i in 0..n {
            let cv: f64 = (0..n).map(|j| b.c[i * n + j] * b.v[j]).sum();
            b.a[i] = b.fext[i] - cv - b.fint[i];
        }
        if !b.a.iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t });
        }
        b.mfac.copy_from_slice(b.m);
        if !self.lin.solve(n, b.mfac, b.a) {
            return Err(IntegrationError::SingularMatrix { matrix: "mass", t });
        }
        Ok(())
    }

    /// One Newmark step of size `h` ending at `t_new`; returns the Newton iteration count.
    /// `t_next` (the next grid time) is passed to the system's `prepare`.
    ///
    /// The unknown is a_{n+1} (x_{n+1} = x̃ + βh² a_{n+1}, v_{n+1} = ṽ + γh a_{n+1}), so no
    /// digits are lost forming a_{n+1} from nearly equal displacements when h is small; the
    /// Newton matrix is βh²·K_eff = M + γh C + βh² K_t.
    #[inline(always)]
    fn step<S: SecondOrderSystem>(
        &mut self,
        system: &S,
        t_new: f64,
        h: f64,
        grid_step: bool,
        t_next: Option<f64>,
    ) -> Result<usize, IntegrationError> {
        let n = self.dim();
        let nn = n * n;
        let st = self.s;
        let bh2 = st.beta * h * h;
        let gh = st.gamma * h;
        let p1 = h * h * (0.5 - st.beta);
        let p2 = h * (1.0 - st.gamma);
        // Predictor: extrapolation through the accelerations of the last grid points (only
        // over equal steps of the current segment).
        let order = if grid_step {
            self.hist.min(st.predictor_order)
        } else {
            0
        };
        let residual_test = st.convergence == Convergence::IncrementAndResidual;
        let fd = st.tangent == Tangent::FiniteDifference;
        let b = &mut self.b;
        // Views of length n (a constant on the small path: no bounds checks, unrolled loops).
        let (x, v, a) = (&mut b.x[..n], &mut b.v[..n], &mut b.a[..n]);
        let (a1, a2) = (&mut b.a1[..n], &mut b.a2[..n]);
        let (xt, vt, xi) = (&mut b.xt[..n], &mut b.vt[..n], &mut b.xi[..n]);
        // `ai`: the Newton iterate of a_{n+1}; `r`: the residual, then the increment.
        let (ai, r) = (&mut b.fp[..n], &mut b.r[..n]);
        let (fint, fext) = (&mut b.fint[..n], &mut b.fext[..n]);
        let (m, c, klin) = (&b.m[..nn], &b.c[..nn], &b.klin[..nn]);
        let (kt, keff, kp) = (&mut b.kt[..nn], &mut b.keff[..nn], &mut b.kp[..nn]);
        // Reused with refresh_steps = r: a tangent at most r − 1 steps old.
        let (lagged, max_age) = match st.newton_matrix {
            NewtonMatrix::Current => (false, 0),
            NewtonMatrix::Lagged => (true, 0),
            NewtonMatrix::Reused { refresh_steps } => (true, refresh_steps.saturating_sub(1)),
        };
        for i in 0..n {
            xt[i] = x[i] + h * v[i] + p1 * a[i];
            vt[i] = v[i] + p2 * a[i];
            ai[i] = match order {
                0 => a[i],
                1 => 2.0 * a[i] - a1[i],
                _ => 3.0 * (a[i] - a1[i]) + a2[i],
            };
        }
        system.external_force(t_new, fext);
        if let Some(tn) = t_next {
            system.prepare(tn);
        }
        let mut rnorm = f64::NAN;
        for iter in 1..st.max_iterations + 1 {
            // Newton matrix M + γh C + βh² K_t; with the lagged tangent it is known before the
            // evaluation, so its factorisation overlaps with it.
            let early = lagged && self.have_kp;
            if early {
                newton_matrix(grid_step, bh2, gh, m, c, klin, kp, keff);
            }
            for i in 0..n {
                xi[i] = xt[i] + bh2 * ai[i];
            }
            // Without a usable tangent in `kp`, past its age, or on a second iteration, this
            // evaluation also forms the tangent.
            let tangent_now = !early || iter > 1 || self.kp_age >= max_age;
            if fd {
                system.internal_force(t_new, xi, fint, None);
                if tangent_now {
                    fd_tangent(system, t_new, n, xi, fint, b.xp, b.dx, kt);
                }
            } else {
                system.internal_force(t_new, xi, fint, tangent_now.then_some(&mut *kt));
            }
            // Residual M a + C v + f_int − f_ext, and the force scale of the residual test.
            let mut scale = 0.0f64;
            let mut nan_check = 0.0f64;
            rnorm = 0.0;
            for i in 0..n {
                let mut ma = 0.0;
                let mut cv = 0.0;
                for j in 0..n {
                    ma += m[i * n + j] * ai[j];
                    cv += c[i * n + j] * (vt[j] + gh * ai[j]);
                }
                let ri = ma + cv + fint[i] - fext[i];
                r[i] = -ri;
                if residual_test {
                    scale = fmax(
                        fmax(scale, ma.abs()),
                        fmax(fmax(cv.abs(), fint[i].abs()), fext[i].abs()),
                    );
                }
                rnorm = fmax(rnorm, ri.abs());
                nan_check += ri;
            }
            if !nan_check.is_finite() {
                return Err(IntegrationError::NonFinite { t: t_new });
            }
            let mut res_ok = !residual_test || rnorm <= st.residual_tol * scale + st.residual_atol;
            if !res_ok && iter > 1 {
                // Round-off floor, only needed when forces nearly cancel.
                let mut floor = 0.0f64;
                for i in 0..n {
                    let mut fl = 0.0;
                    for j in 0..n {
                        fl += (m[i * n + j] * ai[j]).abs()
                            + (c[i * n + j] * (vt[j] + gh * ai[j])).abs()
                            + (kt[i * n + j] * xi[j]).abs();
                    }
                    floor = fmax(floor, fl);
                }
                res_ok = rnorm <= st.residual_tol * scale + st.residual_atol + ROUNDOFF * floor;
            }
            if !early {
                newton_matrix(grid_step, bh2, gh, m, c, klin, kt, keff);
            }
            if lagged && tangent_now {
                kp.copy_from_slice(kt);
                self.have_kp = true;
                self.kp_age = 0;
            }
            if !self.lin.solve(n, keff, r) {
                return Err(IntegrationError::SingularMatrix {
                    matrix: "effective stiffness",
                    t: t_new,
                });
            }
            let mut dnorm = 0.0f64;
            let mut xnorm = 0.0f64;
            let mut stepnorm = 0.0f64;
            for i in 0..n {
                ai[i] += r[i];
                let xn = xt[i] + bh2 * ai[i];
                dnorm = fmax(dnorm, (bh2 * r[i]).abs());
                xnorm = fmax(xnorm, xn.abs());
                stepnorm = fmax(stepnorm, (xn - x[i]).abs());
            }
            let inc_ok = dnorm <= st.increment_tol * fmax(xnorm, stepnorm) + st.increment_atol;
            if inc_ok && res_ok {
                self.hist = if grid_step { self.hist + 1 } else { 0 };
                self.kp_age = self.kp_age.saturating_add(1);
                for i in 0..n {
                    a2[i] = a1[i];
                    a1[i] = a[i];
                    a[i] = ai[i];
                    v[i] = vt[i] + gh * ai[i];
                    x[i] = xt[i] + bh2 * ai[i];
                }
                return Ok(iter);
            }
        }
        Err(IntegrationError::NewtonDiverged {
            t: t_new,
            iterations: st.max_iterations,
            residual: rnorm,
        })
    }
}

/// The Newton matrix M + γh C + βh² K into `keff` (`klin` = M + γ dt C for grid steps).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn newton_matrix(
    grid_step: bool,
    bh2: f64,
    gh: f64,
    m: &[f64],
    c: &[f64],
    klin: &[f64],
    k: &[f64],
    keff: &mut [f64],
) {
    let nn = keff.len();
    let (m, c, klin, k) = (&m[..nn], &c[..nn], &klin[..nn], &k[..nn]);
    if grid_step {
        for i in 0..nn {
            keff[i] = klin[i] + bh2 * k[i];
        }
    } else {
        for i in 0..nn {
            keff[i] = m[i] + gh * c[i] + bh2 * k[i];
        }
    }
}

/// Forward-difference tangent K[i][j] ≈ (f_i(x + h_j e_j) − f_i(x)) / h_j.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fd_tangent<S: SecondOrderSystem>(
    system: &S,
    t: f64,
    n: usize,
    x: &[f64],
    f0: &[f64],
    xp: &mut [f64],
    fp: &mut [f64],
    kt: &mut [f64],
) {
    let sqrt_eps = f64::EPSILON.sqrt();
    let xn = norm_inf(x);
    xp.copy_from_slice(x);
    for j in 0..n {
        let mut hj = sqrt_eps * x[j].abs().max(xn);
        if hj == 0.0 {
            hj = sqrt_eps;
        }
        xp[j] = x[j] + hj;
        let hj = xp[j] - x[j];
        system.internal_force(t, xp, fp, None);
        for i in 0..n {
            kt[i * n + j] = (fp[i] - f0[i]) / hj;
        }
        xp[j] = x[j];
    }
}
