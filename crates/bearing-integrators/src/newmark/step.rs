//! One Newmark step: the predictor, then Newton iterations on a_{n+1} until the increment (and,
//! if asked for, the residual) test passes.
//!
//! The unknown is a_{n+1} (x_{n+1} = x̃ + βh² a_{n+1}, v_{n+1} = ṽ + γh a_{n+1}), so no digits
//! are lost forming a_{n+1} from nearly equal displacements when h is small; the Newton matrix
//! is βh²·K_eff = M + γh C + βh² K_t.

use crate::error::IntegrationError;
use crate::linalg::LinearSolve;
use crate::problem::SecondOrderSystem;

use super::newton::{fd_tangent, fmax, newton_matrix, residual, roundoff_floor};
use super::run::Core;
use super::settings::{Convergence, NewtonMatrix, Tangent};

/// The constants of one step of size h.
struct Step {
    /// End of the step.
    t_new: f64,
    /// β h² and γ h.
    bh2: f64,
    gh: f64,
    /// A full grid step (its Newton matrix starts from `klin`).
    grid_step: bool,
    /// Whether the modified-Newton tangent of an earlier evaluation may be used, and how many
    /// steps old it may be.
    lagged: bool,
    max_age: usize,
    residual_test: bool,
    fd: bool,
}

impl<L: LinearSolve, const N: usize> Core<'_, L, N> {
    /// One Newmark step of size `h` ending at `t_new`; returns the Newton iteration count.
    #[inline(always)]
    pub(super) fn step<S: SecondOrderSystem>(
        &mut self,
        system: &S,
        t_new: f64,
        h: f64,
        grid_step: bool,
    ) -> Result<usize, IntegrationError> {
        let st = self.s;
        // Reused with refresh_steps = r: a tangent at most r − 1 steps old.
        let (lagged, max_age) = match st.newton_matrix {
            NewtonMatrix::Current => (false, 0),
            NewtonMatrix::Lagged => (true, 0),
            NewtonMatrix::Reused { refresh_steps } => (true, refresh_steps.saturating_sub(1)),
        };
        let k = Step {
            t_new,
            bh2: st.beta * h * h,
            gh: st.gamma * h,
            grid_step,
            lagged,
            max_age,
            residual_test: st.convergence == Convergence::IncrementAndResidual,
            fd: st.tangent == Tangent::FiniteDifference,
        };
        self.predict(h, grid_step);
        let n = self.dim();
        system.external_force(t_new, &mut self.b.fext[..n]);
        let mut rnorm = f64::NAN;
        for iter in 1..st.max_iterations + 1 {
            let converged;
            (converged, rnorm) = self.iterate(system, &k, iter)?;
            if converged {
                self.accept(&k);
                return Ok(iter);
            }
        }
        Err(IntegrationError::NewtonDiverged {
            t: t_new,
            iterations: st.max_iterations,
            residual: rnorm,
        })
    }

    /// The predictor parts x̃ = x + h v + h²(½ − β) a, ṽ = v + h(1 − γ) a and the first iterate
    /// of a_{n+1}: an extrapolation through the accelerations of the last grid points (only over
    /// equal steps of the current segment).
    #[inline(always)]
    fn predict(&mut self, h: f64, grid_step: bool) {
        let n = self.dim();
        let st = self.s;
        let p1 = h * h * (0.5 - st.beta);
        let p2 = h * (1.0 - st.gamma);
        let order = if grid_step {
            self.hist.min(st.predictor_order)
        } else {
            0
        };
        let b = &mut self.b;
        let (x, v, a) = (&b.x[..n], &b.v[..n], &b.a[..n]);
        let (a1, a2) = (&b.a1[..n], &b.a2[..n]);
        let (xt, vt, ai) = (&mut b.xt[..n], &mut b.vt[..n], &mut b.ai[..n]);
        for i in 0..n {
            xt[i] = x[i] + h * v[i] + p1 * a[i];
            vt[i] = v[i] + p2 * a[i];
            ai[i] = match order {
                0 => a[i],
                1 => 2.0 * a[i] - a1[i],
                _ => 3.0 * (a[i] - a1[i]) + a2[i],
            };
        }
    }

    /// Newton iteration `iter` (from 1): evaluates the forces at the iterate, solves for the
    /// increment and applies it. Returns whether the step has converged, and the residual norm.
    #[inline(always)]
    fn iterate<S: SecondOrderSystem>(
        &mut self,
        system: &S,
        k: &Step,
        iter: usize,
    ) -> Result<(bool, f64), IntegrationError> {
        let n = self.dim();
        let nn = n * n;
        let st = self.s;
        let t_new = k.t_new;
        let b = &mut self.b;
        let (m, c, klin) = (&b.m[..nn], &b.c[..nn], &b.klin[..nn]);
        let (kt, keff, kp) = (&mut b.kt[..nn], &mut b.keff[..nn], &mut b.kp[..nn]);
        let (xt, vt, xi, ai) = (&b.xt[..n], &b.vt[..n], &mut b.xi[..n], &b.ai[..n]);
        let (fint, r) = (&mut b.fint[..n], &mut b.r[..n]);
        // Newton matrix M + γh C + βh² K_t; with the lagged tangent it is known before the
        // evaluation, so its factorisation overlaps with it.
        let early = k.lagged && self.have_kp;
        if early {
            newton_matrix(k.grid_step, k.bh2, k.gh, m, c, klin, kp, keff);
        }
        for i in 0..n {
            xi[i] = xt[i] + k.bh2 * ai[i];
        }
        // Without a usable tangent in `kp`, past its age, or on a second iteration, this
        // evaluation also forms the tangent.
        let tangent_now = !early || iter > 1 || self.kp_age >= k.max_age;
        if k.fd {
            system.internal_force(t_new, xi, fint, None);
            if tangent_now {
                fd_tangent(system, t_new, n, xi, fint, b.xp, b.dx, kt);
            }
        } else {
            system.internal_force(t_new, xi, fint, tangent_now.then_some(&mut *kt));
        }
        let res = residual(
            n,
            m,
            c,
            vt,
            k.gh,
            ai,
            [fint, &b.fext[..n]],
            r,
            k.residual_test,
        );
        if !res.sum.is_finite() {
            return Err(IntegrationError::NonFinite { t: t_new });
        }
        let tol = st.residual_tol * res.scale + st.residual_atol;
        let mut res_ok = !k.residual_test || res.norm <= tol;
        if !res_ok && iter > 1 {
            res_ok = res.norm <= tol + roundoff_floor(n, [m, c, kt], vt, k.gh, ai, xi);
        }
        if !early {
            newton_matrix(k.grid_step, k.bh2, k.gh, m, c, klin, kt, keff);
        }
        if k.lagged && tangent_now {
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
        Ok((self.apply_increment(k) && res_ok, res.norm))
    }

    /// a_{n+1} += Δa (in `r`); returns whether the increment test passes:
    /// ‖βh² Δa‖∞ ≤ tol·max(‖x_{n+1}‖∞, ‖x_{n+1} − x_n‖∞) + atol.
    #[inline(always)]
    fn apply_increment(&mut self, k: &Step) -> bool {
        let n = self.dim();
        let st = self.s;
        let b = &mut self.b;
        let (x, xt, ai, r) = (&b.x[..n], &b.xt[..n], &mut b.ai[..n], &b.r[..n]);
        let mut dnorm = 0.0f64;
        let mut xnorm = 0.0f64;
        let mut stepnorm = 0.0f64;
        for i in 0..n {
            ai[i] += r[i];
            let xn = xt[i] + k.bh2 * ai[i];
            dnorm = fmax(dnorm, (k.bh2 * r[i]).abs());
            xnorm = fmax(xnorm, xn.abs());
            stepnorm = fmax(stepnorm, (xn - x[i]).abs());
        }
        dnorm <= st.increment_tol * fmax(xnorm, stepnorm) + st.increment_atol
    }

    /// The converged iterate becomes the state at t_new; the predictor history moves on.
    #[inline(always)]
    fn accept(&mut self, k: &Step) {
        self.hist = if k.grid_step { self.hist + 1 } else { 0 };
        self.kp_age = self.kp_age.saturating_add(1);
        let n = self.dim();
        let b = &mut self.b;
        let (x, v, a) = (&mut b.x[..n], &mut b.v[..n], &mut b.a[..n]);
        let (a1, a2) = (&mut b.a1[..n], &mut b.a2[..n]);
        let (xt, vt, ai) = (&b.xt[..n], &b.vt[..n], &b.ai[..n]);
        for i in 0..n {
            a2[i] = a1[i];
            a1[i] = a[i];
            a[i] = ai[i];
            v[i] = vt[i] + k.gh * ai[i];
            x[i] = xt[i] + k.bh2 * ai[i];
        }
    }
}
