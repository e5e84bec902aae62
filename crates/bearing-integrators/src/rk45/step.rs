//! One Dormand–Prince step: the stages, the error estimate, the controller's verdict, and the
//! bookkeeping of breakpoints and the stop time. [`Core`] holds everything but the vectors,
//! which live in [`Bufs`]; [`Rk45::integrate`](super::Rk45::integrate) and the public
//! [`Rk45Stepper`](super::Rk45Stepper) both drive [`Core::step`].

use crate::breakpoints::{next_breakpoint_after, snap_tol};
use crate::error::IntegrationError;
use crate::problem::FirstOrderSystem;

use crate::simd::each;

use super::controller::{atol_i, initial_guess, initial_step, Controller, Verdict};
use super::dense;
use super::settings::Rk45Settings;
use super::tableau::{A, C, E};
use super::Rk45Stats;

/// The vectors of a run, each of the system's dimension, carved out of one scratch slice.
pub(crate) struct Bufs<'a> {
    /// The stages k1..k7: `k[0]` = f(t, y) at the step start, `k[6]` = f(t + h, y1) (FSAL: the
    /// next step's k1; the two trade places after each accepted step).
    pub(crate) k: [&'a mut [f64]; 7],
    /// The state at the start of the step.
    pub(crate) y: &'a mut [f64],
    /// The 5th-order solution at the end of the step.
    pub(crate) y1: &'a mut [f64],
    /// The argument of the stage being evaluated.
    pub(crate) yt: &'a mut [f64],
    /// Power-basis coefficients b1..b4 of the continuous extension (see [`dense`]).
    pub(crate) b: [&'a mut [f64]; 4],
    /// Coefficients d2..d4 of the derivative of the continuous extension.
    pub(crate) d: [&'a mut [f64]; 3],
    /// A dense-output sample.
    pub(crate) ys: &'a mut [f64],
    /// The derivative at a dense-output sample.
    pub(crate) dys: &'a mut [f64],
}

impl<'a> Bufs<'a> {
    /// Number of vectors: the length of the scratch is `COUNT` times the dimension.
    pub(crate) const COUNT: usize = 7 + 3 + 4 + 3 + 2;

    /// Splits `scratch` (at least `COUNT * n` long) into the vectors.
    #[inline(always)]
    pub(crate) fn split(scratch: &'a mut [f64], n: usize) -> Self {
        let mut chunks = scratch.chunks_exact_mut(n.max(1));
        let mut next = || chunks.next().unwrap_or_default();
        let k = [(); 7].map(|()| next());
        let (y, y1, yt) = (next(), next(), next());
        let b = [(); 4].map(|()| next());
        let d = [(); 3].map(|()| next());
        let (ys, dys) = (next(), next());
        Self {
            k,
            y,
            y1,
            yt,
            b,
            d,
            ys,
            dys,
        }
    }
}

/// What the last accepted step left to do before the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pending {
    /// Nothing: `y`, `k[0]` hold the state at `t`.
    None,
    /// `y1`, `k[6]` hold the state at `t`; they become `y`, `k[0]` before the next step.
    Advance,
    /// As `Advance`, and `t` is a breakpoint: the next segment is entered and f re-evaluated.
    Restart,
}

/// The scalar state of a Dormand–Prince run.
#[derive(Debug, Clone)]
pub(crate) struct Core {
    t0: f64,
    t_stop: f64,
    /// Times closer than this count as equal.
    pub(crate) tol: f64,
    h_max: f64,
    /// Time of the last accepted state.
    pub(crate) t: f64,
    /// The next step size the controller proposes (NaN until the initial step is chosen).
    h: f64,
    /// Start and size of the last accepted step.
    pub(crate) t_prev: f64,
    pub(crate) h_step: f64,
    /// What `last_step_size` reports: the step size at the end of a run or where it failed.
    pub(crate) last_h: f64,
    bp: Option<f64>,
    seg_end: f64,
    ctrl: Controller,
    pending: Pending,
    /// The last step ended on the stop time (not a breakpoint).
    reached_stop: bool,
    /// Whether the dense coefficients of the last step are in the buffers.
    dense_ready: bool,
    pub(crate) stats: Rk45Stats,
}

/// The next breakpoint after `t` that lies before `t_stop`, as the integrator sees it.
fn next_bp<S: FirstOrderSystem>(
    system: &S,
    t: f64,
    t_stop: f64,
    tol: f64,
) -> Result<Option<f64>, IntegrationError> {
    next_breakpoint_after(|q| system.next_breakpoint(q), t, t_stop, tol)
}

impl Core {
    /// Starts a run at `(t0, y0)` with the stop time `t_stop`: enters the first segment and
    /// evaluates f(t0, y0) into `k[0]`. `y0` has been checked.
    #[inline(always)]
    pub(crate) fn start<S: FirstOrderSystem>(
        st: &Rk45Settings,
        b: &mut Bufs<'_>,
        system: &mut S,
        t0: f64,
        y0: &[f64],
        t_stop: f64,
    ) -> Result<Self, IntegrationError> {
        let mut core = Self {
            t0,
            t_stop,
            tol: 0.0,
            h_max: 0.0,
            t: t0,
            h: f64::NAN,
            t_prev: t0,
            h_step: 0.0,
            last_h: f64::NAN,
            bp: None,
            seg_end: t_stop,
            ctrl: Controller::new(st),
            pending: Pending::None,
            reached_stop: false,
            dense_ready: false,
            stats: Rk45Stats::default(),
        };
        core.set_horizon(st, t_stop);
        b.y.copy_from_slice(y0);
        core.bp = next_bp(system, t0, t_stop, core.tol)?;
        core.seg_end = core.bp.unwrap_or(t_stop);
        system.enter_segment(t0, core.seg_end);
        system.rhs(t0, b.y, b.k[0]);
        core.stats.evaluations += 1;
        if !b.k[0].iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: t0 });
        }
        core.reached_stop = t_stop - t0 <= core.tol;
        Ok(core)
    }

    /// The stop time and what depends on it: the time tolerance and the largest step.
    #[inline(always)]
    fn set_horizon(&mut self, st: &Rk45Settings, t_stop: f64) {
        let span = t_stop - self.t0;
        self.t_stop = t_stop;
        self.tol = snap_tol(self.t0, t_stop, span);
        self.h_max = st
            .h_max
            .unwrap_or(f64::INFINITY)
            .min(span.max(f64::MIN_POSITIVE));
    }

    /// Moves the stop time to `t_stop` (> t) and looks up the breakpoints again.
    pub(crate) fn set_stop_time<S: FirstOrderSystem>(
        &mut self,
        st: &Rk45Settings,
        system: &S,
        t_stop: f64,
    ) -> Result<(), IntegrationError> {
        if !(t_stop.is_finite() && t_stop > self.t) {
            return Err(IntegrationError::InvalidInput {
                field: "t_stop",
                reason: format!("must be finite and after t = {}, got {t_stop}", self.t),
            });
        }
        self.set_horizon(st, t_stop);
        self.reached_stop = t_stop - self.t <= self.tol;
        if self.pending != Pending::Restart {
            // After a restart the lookup happens when the next segment is entered.
            self.bp = next_bp(system, self.t, t_stop, self.tol)?;
            self.seg_end = self.bp.unwrap_or(t_stop);
        }
        Ok(())
    }

    /// The stop time.
    #[inline(always)]
    pub(crate) fn stop_time(&self) -> f64 {
        self.t_stop
    }

    /// Whether the run has reached its stop time.
    #[inline(always)]
    pub(crate) fn finished(&self) -> bool {
        self.reached_stop
    }

    /// The state at `t` and its derivative: (y, f(t, y)).
    #[inline(always)]
    pub(crate) fn state<'b>(&self, b: &'b Bufs<'_>) -> (&'b [f64], &'b [f64]) {
        if self.pending == Pending::None {
            (&*b.y, &*b.k[0])
        } else {
            (&*b.y1, &*b.k[6])
        }
    }

    /// Whether the buffers hold a step to interpolate in (none before the first step, and none
    /// after a failed one).
    #[inline(always)]
    pub(crate) fn has_step(&self) -> bool {
        self.pending != Pending::None
    }

    /// Makes the state at `t` the start of the next step (and enters the next segment after a
    /// breakpoint).
    #[inline(always)]
    fn advance<const N: usize, S: FirstOrderSystem>(
        &mut self,
        b: &mut Bufs<'_>,
        system: &mut S,
    ) -> Result<(), IntegrationError> {
        if self.pending == Pending::None {
            return Ok(());
        }
        let n = if N > 0 { N } else { b.y.len() };
        b.y[..n].copy_from_slice(&b.y1[..n]);
        b.k.swap(0, 6);
        let restart = self.pending == Pending::Restart;
        self.pending = Pending::None;
        self.dense_ready = false;
        if restart {
            let t = self.t;
            self.stats.breakpoints_crossed += 1;
            self.bp = next_bp(system, t, self.t_stop, self.tol)?;
            self.seg_end = self.bp.unwrap_or(self.t_stop);
            system.enter_segment(t, self.seg_end);
            system.rhs(t, &b.y[..n], &mut b.k[0][..n]);
            self.stats.evaluations += 1;
            if !b.k[0][..n].iter().all(|v| v.is_finite()) {
                return Err(IntegrationError::NonFinite { t });
            }
        }
        Ok(())
    }

    /// The initial step: `h_init`, or Hairer's selection (one evaluation of f).
    #[inline(always)]
    fn choose_initial_step<S: FirstOrderSystem>(
        &mut self,
        st: &Rk45Settings,
        b: &mut Bufs<'_>,
        system: &mut S,
    ) {
        let t0 = self.t;
        let mut h = match st.h_init {
            Some(h) => h.min(self.h_max),
            None => {
                let guess = initial_guess(st, b.y, b.k[0], self.h_max.min(self.seg_end - t0));
                let h0 = guess.0;
                for ((yt, y), k1) in b.yt.iter_mut().zip(b.y.iter()).zip(b.k[0].iter()) {
                    *yt = y + h0 * k1;
                }
                system.rhs(t0 + h0, b.yt, b.k[1]);
                self.stats.evaluations += 1;
                initial_step(st, b.y, b.k[0], b.k[1], guess, self.h_max)
            }
        };
        if !(h > 0.0 && h.is_finite()) {
            h = (self.seg_end - t0).min(self.h_max);
        }
        self.h = h;
    }

    /// One accepted step (rejected attempts are retried inside); returns its end time. Lands
    /// exactly on the next breakpoint or the stop time if it would cross it. `N > 0` is the
    /// dimension as a constant (the small-dimension copies), `N = 0` takes it from the buffers.
    #[inline(always)]
    pub(crate) fn step<const N: usize, S: FirstOrderSystem>(
        &mut self,
        st: &Rk45Settings,
        b: &mut Bufs<'_>,
        system: &mut S,
    ) -> Result<f64, IntegrationError> {
        self.advance::<N, S>(b, system)?;
        if self.reached_stop {
            return Err(IntegrationError::StopTimeReached { t: self.t });
        }
        if self.h.is_nan() {
            self.choose_initial_step(st, b, system);
        }
        let n = if N > 0 { N } else { b.y.len() };
        let inv_n = 1.0 / n as f64;
        loop {
            let t = self.t;
            if self.stats.accepted + self.stats.rejected >= st.max_steps {
                self.last_h = self.h;
                return Err(IntegrationError::MaxSteps {
                    t,
                    max_steps: st.max_steps,
                });
            }
            let mut h_try = self.h.min(self.h_max);
            let lands = t + 1.01 * h_try >= self.seg_end;
            if lands {
                h_try = self.seg_end - t;
            }
            if !lands && (h_try < st.h_min || 0.1 * h_try <= t.abs() * f64::EPSILON) {
                self.last_h = h_try;
                return Err(if self.ctrl.last_nonfinite {
                    IntegrationError::NonFinite { t }
                } else {
                    IntegrationError::StepSizeUnderflow { t, h: h_try }
                });
            }
            let t_new = if lands { self.seg_end } else { t + h_try };
            stages::<N, S>(b, system, n, t, h_try, t_new);
            self.stats.evaluations += 6;
            let err2 = error_norm2(st, b, n, h_try) * inv_n;
            match self.ctrl.judge(h_try, err2) {
                Verdict::Accept(h_new) => {
                    self.stats.accepted += 1;
                    self.t_prev = t;
                    self.h_step = h_try;
                    self.t = t_new;
                    self.h = h_new;
                    self.dense_ready = false;
                    self.pending = match (lands, self.bp) {
                        (true, Some(_)) => Pending::Restart,
                        (true, None) => {
                            self.reached_stop = true;
                            self.last_h = h_new;
                            Pending::Advance
                        }
                        (false, _) => Pending::Advance,
                    };
                    return Ok(t_new);
                }
                Verdict::Reject(h_new) => {
                    self.stats.rejected += 1;
                    self.h = h_new;
                }
            }
        }
    }

    /// Computes the dense coefficients of the last step into the buffers (once per step).
    #[inline(always)]
    pub(crate) fn prepare_dense<const N: usize>(&mut self, b: &mut Bufs<'_>) {
        if self.dense_ready {
            return;
        }
        debug_assert!(self.pending != Pending::None, "no step to interpolate");
        let n = if N > 0 { N } else { b.y.len() };
        let [k1, _, k3, k4, k5, k6, k7] = &b.k;
        let k = [k1, k3, k4, k5, k6, k7].map(|v| &v[..n]);
        let [b1, b2, b3, b4] = &mut b.b;
        let [d2, d3, d4] = &mut b.d;
        let bs = [&mut b1[..n], &mut b2[..n], &mut b3[..n], &mut b4[..n]];
        let ds = [&mut d2[..n], &mut d3[..n], &mut d4[..n]];
        let h = self.h_step;
        dense::coefficients::<N>(h, 1.0 / h, &b.y[..n], &b.y1[..n], k, bs, ds);
        self.dense_ready = true;
    }
}

/// The six new stages of a step from (t, y) of size h (FSAL: k1 = f(t, y) is known), the last
/// one at the 5th-order solution y1. The newest stage enters each combination last, as
/// (h a_ij) k_j, so the sum of the older terms is ready while it is evaluated.
#[inline(always)]
fn stages<const N: usize, S: FirstOrderSystem>(
    b: &mut Bufs<'_>,
    system: &mut S,
    n: usize,
    t: f64,
    h: f64,
    t_new: f64,
) {
    let [k1, k2, k3, k4, k5, k6, k7] = &mut b.k;
    let (k1, k2, k3, k4) = (&k1[..n], &mut k2[..n], &mut k3[..n], &mut k4[..n]);
    let (k5, k6, k7) = (&mut k5[..n], &mut k6[..n], &mut k7[..n]);
    let (y, yt, y1) = (&b.y[..n], &mut b.yt[..n], &mut b.y1[..n]);
    stage::<N, 2>([y, k1], h, &[], A[1][0], yt);
    system.rhs(t + C[1] * h, yt, k2);
    stage::<N, 3>([y, k1, k2], h, &A[2][..1], A[2][1], yt);
    system.rhs(t + C[2] * h, yt, k3);
    stage::<N, 4>([y, k1, k2, k3], h, &A[3][..2], A[3][2], yt);
    system.rhs(t + C[3] * h, yt, k4);
    stage::<N, 5>([y, k1, k2, k3, k4], h, &A[4][..3], A[4][3], yt);
    system.rhs(t + C[4] * h, yt, k5);
    stage::<N, 6>([y, k1, k2, k3, k4, k5], h, &A[5][..4], A[5][4], yt);
    system.rhs(t_new, yt, k6);
    // The 5th-order solution (a_72 = 0: k2 does not enter).
    let a7 = [A[6][0], A[6][2], A[6][3], A[6][4]];
    stage::<N, 6>([y, k1, k3, k4, k5, k6], h, &a7, A[6][5], y1);
    system.rhs(t_new, y1, k7);
}

/// The squared RMS error norm times n: Σ_i (h Σ_j e_j k_ji / sk_i)² with
/// sk_i = atol_i + rtol·max(|y_i|, |y1_i|) (Hairer's norm). k7 (the FSAL evaluation) arrives
/// last: it enters last, and the weights 1/sk are formed before it.
#[inline(always)]
fn error_norm2(st: &Rk45Settings, b: &Bufs<'_>, n: usize, h: f64) -> f64 {
    let per = st.atol_per_component.as_deref();
    let (atol, rtol) = (st.atol, st.rtol);
    let [k1, _, k3, k4, k5, k6, k7] = &b.k;
    let (k1, k3, k4, k5, k6, k7) = (&k1[..n], &k3[..n], &k4[..n], &k5[..n], &k6[..n], &k7[..n]);
    let (y, y1) = (&b.y[..n], &b.y1[..n]);
    let mut err = 0.0;
    for i in 0..n {
        let sk = atol_i(atol, per, i) + rtol * y[i].abs().max(y1[i].abs());
        let inv_sk = 1.0 / sk.max(f64::MIN_POSITIVE);
        let e = h * (E[0] * k1[i] + E[2] * k3[i] + E[3] * k4[i] + E[4] * k5[i] + E[5] * k6[i])
            + (h * E[6]) * k7[i];
        let q = e * inv_sk;
        err += q * q;
    }
    err
}

/// One stage input: with `v = [y, k_1, …, k_K, k_last]` (M = K + 2),
/// `out = (y + h Σ_j a_j k_j) + (h a_last) k_last` (just `y + (h a_last) k_last` when K = 0), the
/// sum taken left to right. The newest stage `k_last` enters last, so the rest is ready while
/// it is evaluated.
#[inline(always)]
fn stage<const N: usize, const M: usize>(
    v: [&[f64]; M],
    h: f64,
    a: &[f64],
    a_last: f64,
    out: &mut [f64],
) {
    let hl = h * a_last;
    each::<N, M, 1>(v, [out], |x| {
        let y = if M == 2 {
            x[0]
        } else {
            let mut s = a[0] * x[1];
            for j in 1..M - 2 {
                s += a[j] * x[1 + j];
            }
            x[0] + h * s
        };
        [y + hl * x[M - 1]]
    });
}
