//! Adaptive Dormand–Prince 5(4) with PI step-size control, breakpoints and dense output.
//!
//! Tableau, error estimator, dense-output coefficients, initial step selection and the PI
//! controller follow Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., Springer 1993, §II.4–II.6 and their code `DOPRI5` (Dormand & Prince, J. Comput.
//! Appl. Math. 6 (1980) 19–26; dense output of Shampine, Math. Comp. 46 (1986) 135–150).
//! The method is 5th order with a 4th-order embedded estimate, FSAL (the last stage is
//! f(t_{n+1}, y_{n+1}), reused as the first stage of the next step) and a 4th-order continuous
//! extension.

use serde::{Deserialize, Serialize};

use crate::breakpoints::{next_breakpoint_after, snap_tol};
use crate::error::IntegrationError;
use crate::fastmath;
use crate::inputs::{check_dim, check_len, check_span, check_state};
use crate::observer::FirstOrderObserver;
use crate::problem::FirstOrderSystem;

// Dormand–Prince 5(4) coefficients (Hairer, Nørsett & Wanner, Table II.5.2; DOPRI5 `CDOPRI`).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (DOPRI5 `CDOPRI`, D1..D7).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Where the observer is called.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum OutputGrid {
    /// At t0 and at the end of every accepted step (the default).
    #[default]
    Steps,
    /// At the times `start_s + k·interval_s` (k = 0, 1, …, computed by multiplication, not
    /// accumulation) that lie in [t0, t_end], from the 4th-order continuous extension.
    Uniform {
        /// First sample time.
        start_s: f64,
        /// Sampling interval (> 0).
        interval_s: f64,
    },
}

/// How `dydt` is obtained at interpolated output points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DenseDerivative {
    /// Evaluate f(t, y) at the interpolated point (exact for the model; one evaluation per
    /// sample, counted in [`Rk45Stats::evaluations`]). The default.
    #[default]
    Evaluate,
    /// The time derivative of the continuous extension (3rd-order accurate, free).
    Interpolate,
}

/// Settings of [`Rk45`]. Every field has a default (see [`Default`]); unknown fields are rejected
/// when deserialising.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rk45Settings {
    /// Relative tolerance (> 0, default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance (≥ 0, default 1e-9), used for all components unless
    /// `atol_per_component` is given. The error of component i is measured against
    /// `atol_i + rtol·max(|y_i(t)|, |y_i(t + h)|)` (Hairer's norm, RMS over components).
    pub atol: f64,
    /// Per-component absolute tolerances (length `dim`, each ≥ 0; default `None`).
    pub atol_per_component: Option<Vec<f64>>,
    /// Initial step; `None` (default) selects it with Hairer's algorithm (one extra evaluation).
    pub h_init: Option<f64>,
    /// Smallest allowed step (default 0: only round-off limits it, 0.1·h ≤ ε·|t|).
    pub h_min: f64,
    /// Largest allowed step (default `None`: unlimited).
    pub h_max: Option<f64>,
    /// Maximum number of attempted steps (default 100 000 000).
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in (0, 1) (default 0.9).
    pub safety: f64,
    /// PI controller exponent α on the current error (default 0.17 = 1/5 − 0.75·β, Hairer).
    pub pi_alpha: f64,
    /// PI controller exponent β on the previous error (default 0.04, Hairer; 0 gives the classic
    /// I controller).
    pub pi_beta: f64,
    /// Smallest step-size ratio h_new/h (default 0.2).
    pub factor_min: f64,
    /// Largest step-size ratio h_new/h (default 10).
    pub factor_max: f64,
    /// Output times (default [`OutputGrid::Steps`]).
    pub output: OutputGrid,
    /// Derivative at interpolated output points (default [`DenseDerivative::Evaluate`]).
    pub derivative: DenseDerivative,
}

impl Default for Rk45Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            atol_per_component: None,
            h_init: None,
            h_min: 0.0,
            h_max: None,
            max_steps: 100_000_000,
            safety: 0.9,
            pi_alpha: 0.17,
            pi_beta: 0.04,
            factor_min: 0.2,
            factor_max: 10.0,
            output: OutputGrid::Steps,
            derivative: DenseDerivative::Evaluate,
        }
    }
}

impl Rk45Settings {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        fn bad(field: &'static str, reason: String) -> Result<(), IntegrationError> {
            Err(IntegrationError::InvalidSetting { field, reason })
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", format!("must be finite and > 0, got {}", self.rtol));
        }
        if !(self.atol.is_finite() && self.atol >= 0.0) {
            return bad(
                "atol",
                format!("must be finite and >= 0, got {}", self.atol),
            );
        }
        if let Some(a) = &self.atol_per_component {
            if let Some(i) = a.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return bad(
                    "atol_per_component",
                    format!("component {i} must be finite and >= 0, got {}", a[i]),
                );
            }
        }
        if let Some(h) = self.h_init {
            if !(h.is_finite() && h > 0.0) {
                return bad("h_init", format!("must be finite and > 0, got {h}"));
            }
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad(
                "h_min",
                format!("must be finite and >= 0, got {}", self.h_min),
            );
        }
        if let Some(h) = self.h_max {
            if !(h > 0.0 && h >= self.h_min) || h.is_nan() {
                return bad("h_max", format!("must be > 0 and >= h_min, got {h}"));
            }
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1".into());
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", format!("must be in (0, 1), got {}", self.safety));
        }
        if !(self.pi_alpha.is_finite() && self.pi_alpha > 0.0 && self.pi_alpha <= 1.0) {
            return bad(
                "pi_alpha",
                format!("must be in (0, 1], got {}", self.pi_alpha),
            );
        }
        if !(self.pi_beta.is_finite() && self.pi_beta >= 0.0 && self.pi_beta < self.pi_alpha) {
            return bad(
                "pi_beta",
                format!("must be in [0, pi_alpha), got {}", self.pi_beta),
            );
        }
        if !(self.factor_min > 0.0 && self.factor_min < 1.0) {
            return bad(
                "factor_min",
                format!("must be in (0, 1), got {}", self.factor_min),
            );
        }
        if !(self.factor_max.is_finite() && self.factor_max > 1.0) {
            return bad(
                "factor_max",
                format!("must be finite and > 1, got {}", self.factor_max),
            );
        }
        if let OutputGrid::Uniform {
            start_s,
            interval_s,
        } = self.output
        {
            if !start_s.is_finite() {
                return bad("output.start_s", format!("must be finite, got {start_s}"));
            }
            if !(interval_s.is_finite() && interval_s > 0.0) {
                return bad(
                    "output.interval_s",
                    format!("must be finite and > 0, got {interval_s}"),
                );
            }
        }
        Ok(())
    }
}

/// Counters of one [`Rk45::integrate`] run.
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
}

pub(crate) const NBUF: usize = 19;

impl Rk45 {
    /// Validates `settings` (errors name the offending field).
    pub fn new(settings: Rk45Settings) -> Result<Self, IntegrationError> {
        settings.validate()?;
        Ok(Self {
            settings,
            scratch: Vec::new(),
            last_t: f64::NAN,
            last_h: f64::NAN,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Rk45Settings {
        &self.settings
    }

    /// Time of the last accepted state (NaN before the first run).
    pub fn last_time(&self) -> f64 {
        self.last_t
    }

    /// The last accepted state (at [`last_time`](Self::last_time)).
    pub fn last_y(&self) -> &[f64] {
        let n = self.scratch.len() / NBUF;
        &self.scratch[7 * n..8 * n]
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
        let n = system.dim();
        check_dim(n)?;
        check_len("y0", y0.len(), n)?;
        if let Some(a) = &self.settings.atol_per_component {
            check_len("atol_per_component", a.len(), n)?;
        }
        check_span(t0, t_end)?;
        check_state("y0", y0, n)?;
        if self.scratch.len() != NBUF * n {
            self.scratch.clear();
            self.scratch.resize(NBUF * n, 0.0);
        }
        let mut last_t = t0;
        let mut last_h = f64::NAN;
        let (st, scratch) = (&self.settings, &mut self.scratch[..]);
        let (lt, lh) = (&mut last_t, &mut last_h);
        // Small dimensions get their own copy with the dimension a constant (unrolled loops,
        // no bounds checks); the arithmetic is the same, so are the results.
        let simd = crate::simd::avx2_available();
        let result = match (n, simd) {
            (1, _) => run::<1, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh),
            (2, _) => run::<2, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh),
            (3, _) => run::<3, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh),
            #[cfg(target_arch = "x86_64")]
            (4, true) => {
                // SAFETY: `avx2_available` checked the CPU, the precondition of calling a
                // function compiled with `target_feature(enable = "avx2")`.
                #[allow(unsafe_code)]
                unsafe {
                    run_avx2::<4, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh)
                }
            }
            (4, _) => run::<4, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh),
            _ => run::<0, S, O>(st, scratch, n, system, t0, y0, t_end, observer, lt, lh),
        };
        self.last_t = last_t;
        self.last_h = last_h;
        result
    }
}

#[inline(always)]
fn atol_i(atol: f64, per: Option<&[f64]>, i: usize) -> f64 {
    match per {
        Some(a) => a[i],
        None => atol,
    }
}

/// ln(1e-4): Hairer's lower bound on the previous error in the PI controller.
const LN_1E_4: f64 = -9.210_340_371_976_184;

/// Position of the `y` buffer in the scratch: [k1..k7, y, y1, ytmp, b1..b4, ys, dys, d2..d4].
const Y_SLOT: usize = 7;

/// [`run_impl`] as its own function (one copy per dimension).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run<const N: usize, S: FirstOrderSystem, O: FirstOrderObserver>(
    st: &Rk45Settings,
    scratch: &mut [f64],
    n_runtime: usize,
    system: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    observer: &mut O,
    last_t: &mut f64,
    last_h: &mut f64,
) -> Result<Rk45Stats, IntegrationError> {
    run_impl::<N, false, S, O>(
        st, scratch, n_runtime, system, t0, y0, t_end, observer, last_t, last_h,
    )
}

/// [`run_impl`] compiled with AVX2 enabled: the state loops (4 components) become single
/// vector operations, and whatever the system inlines into them too. Separate multiplies and
/// adds (no FMA), so the results are bit-identical to [`run`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_avx2<const N: usize, S: FirstOrderSystem, O: FirstOrderObserver>(
    st: &Rk45Settings,
    scratch: &mut [f64],
    n_runtime: usize,
    system: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    observer: &mut O,
    last_t: &mut f64,
    last_h: &mut f64,
) -> Result<Rk45Stats, IntegrationError> {
    run_impl::<N, true, S, O>(
        st, scratch, n_runtime, system, t0, y0, t_end, observer, last_t, last_h,
    )
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
#[allow(clippy::too_many_lines)]
fn run_impl<const N: usize, const AVX2: bool, S: FirstOrderSystem, O: FirstOrderObserver>(
    st: &Rk45Settings,
    scratch: &mut [f64],
    n_runtime: usize,
    system: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    observer: &mut O,
    last_t: &mut f64,
    last_h: &mut f64,
) -> Result<Rk45Stats, IntegrationError> {
    // N > 0: the dimension is the constant N (== n_runtime); N = 0: taken at run time.
    let n = if N > 0 { N } else { n_runtime };
    let mut stats = Rk45Stats::default();
    let mut bufs = scratch.chunks_exact_mut(n);
    let mut next_buf = || bufs.next().unwrap_or_default();
    let mut k1 = next_buf();
    let k2 = next_buf();
    let k3 = next_buf();
    let k4 = next_buf();
    let k5 = next_buf();
    let k6 = next_buf();
    let mut k7 = next_buf();
    // The y buffer must stay at Y_SLOT so `last_y` finds it: swap contents, not slices.
    let y = next_buf();
    let y1 = next_buf();
    let yt = next_buf();
    let b1 = next_buf();
    let b2 = next_buf();
    let b3 = next_buf();
    let b4 = next_buf();
    let ys = next_buf();
    let dys = next_buf();
    let d2 = next_buf();
    let d3 = next_buf();
    let d4 = next_buf();
    debug_assert_eq!(Y_SLOT, 7);
    // Length-n views (a compile-time length when N > 0).
    let (y, y1, yt) = (&mut y[..n], &mut y1[..n], &mut yt[..n]);
    let (b1, b2, b3, b4) = (&mut b1[..n], &mut b2[..n], &mut b3[..n], &mut b4[..n]);
    let (d2, d3, d4) = (&mut d2[..n], &mut d3[..n], &mut d4[..n]);
    let (ys, dys) = (&mut ys[..n], &mut dys[..n]);

    let per = st.atol_per_component.as_deref();
    let atol = st.atol;
    let rtol = st.rtol;
    let span = t_end - t0;
    let tol = snap_tol(t0, t_end, span);
    let h_max = st
        .h_max
        .unwrap_or(f64::INFINITY)
        .min(span.max(f64::MIN_POSITIVE));
    let next = |s: &S, t: f64| next_breakpoint_after(|q| s.next_breakpoint(q), t, t_end, tol);

    y.copy_from_slice(y0);
    let mut t = t0;
    let mut bp = next(system, t0)?;
    let mut seg_end = bp.unwrap_or(t_end);
    system.enter_segment(t0, seg_end);
    system.rhs(t0, y, k1);
    stats.evaluations += 1;
    if !k1.iter().all(|v| v.is_finite()) {
        return Err(IntegrationError::NonFinite { t: t0 });
    }

    // Output grid bookkeeping.
    let (grid, start_s, interval_s) = match st.output {
        OutputGrid::Steps => (false, 0.0, 0.0),
        OutputGrid::Uniform {
            start_s,
            interval_s,
        } => (true, start_s, interval_s),
    };
    let mut ks: f64 = if grid {
        ((t0 - start_s) / interval_s).ceil().max(0.0)
    } else {
        0.0
    };
    if grid {
        // Step back if the previous grid time is within tolerance of t0.
        while ks > 0.0 && start_s + (ks - 1.0) * interval_s >= t0 - tol {
            ks -= 1.0;
        }
        let s = start_s + ks * interval_s;
        if (s - t0).abs() <= tol && s <= t_end + tol {
            observer.observe(s, y, k1);
            stats.samples += 1;
            ks += 1.0;
        }
    } else {
        observer.observe(t0, y, k1);
        stats.samples += 1;
    }
    if span <= tol {
        *last_t = t0;
        return Ok(stats);
    }

    // Initial step (Hairer's HINIT for DOPRI5, order 5).
    let mut h = match st.h_init {
        Some(h) => h.min(h_max),
        None => {
            let mut dnf = 0.0;
            let mut dny = 0.0;
            for i in 0..n {
                let sk = atol_i(atol, per, i) + rtol * y[i].abs();
                dnf += (k1[i] / sk).powi(2);
                dny += (y[i] / sk).powi(2);
            }
            let mut h0 = if dnf <= 1e-10 || dny <= 1e-10 {
                1e-6
            } else {
                (dny / dnf).sqrt() * 0.01
            };
            h0 = h0.min(h_max).min(seg_end - t0);
            for i in 0..n {
                yt[i] = y[i] + h0 * k1[i];
            }
            system.rhs(t0 + h0, yt, k2);
            stats.evaluations += 1;
            let mut der2 = 0.0;
            for i in 0..n {
                let sk = atol_i(atol, per, i) + rtol * y[i].abs();
                der2 += ((k2[i] - k1[i]) / sk).powi(2);
            }
            let der2 = der2.sqrt() / h0;
            let der12 = der2.abs().max(dnf.sqrt());
            let h1 = if der12 <= 1e-15 || !der12.is_finite() {
                (h0 * 1e-3).max(1e-6)
            } else {
                (0.01 / der12).powf(0.2)
            };
            (100.0 * h0).min(h1).min(h_max)
        }
    };
    if !(h > 0.0 && h.is_finite()) {
        h = (seg_end - t0).min(h_max);
    }

    let inv_n = 1.0 / n as f64;
    let mut ln_facold: f64 = LN_1E_4;
    let mut last_rejected = false;
    let mut last_nonfinite = false;
    let expo1 = st.pi_alpha;
    let beta = st.pi_beta;
    let (factor_min, factor_max) = (st.factor_min, st.factor_max);
    let safe = st.safety;

    loop {
        if stats.accepted + stats.rejected >= st.max_steps {
            *last_h = h;
            return Err(IntegrationError::MaxSteps {
                t,
                max_steps: st.max_steps,
            });
        }
        let mut h_try = h.min(h_max);
        let lands = t + 1.01 * h_try >= seg_end;
        if lands {
            h_try = seg_end - t;
        }
        if !lands && (h_try < st.h_min || 0.1 * h_try <= t.abs() * f64::EPSILON) {
            *last_h = h_try;
            return Err(if last_nonfinite {
                IntegrationError::NonFinite { t }
            } else {
                IntegrationError::StepSizeUnderflow { t, h: h_try }
            });
        }
        let t_new = if lands { seg_end } else { t + h_try };

        // Stages (FSAL: k1 = f(t, y) is known). The newest stage enters each combination last,
        // as (h a_ij) k_j, so the sum of the older terms is ready while it is evaluated.
        let (kk1, kk2, kk3, kk4, kk5, kk6) = (
            &k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
        );
        let yy = &y[..n];
        let yt = &mut yt[..n];
        stage::<N, AVX2, 0>(yy, h_try, [], [], A21, kk1, yt);
        system.rhs(t + C2 * h_try, yt, kk2);
        system.prepare(t + C3 * h_try);
        stage::<N, AVX2, 1>(yy, h_try, [A31], [kk1], A32, kk2, yt);
        system.rhs(t + C3 * h_try, yt, kk3);
        system.prepare(t + C4 * h_try);
        stage::<N, AVX2, 2>(yy, h_try, [A41, A42], [kk1, kk2], A43, kk3, yt);
        system.rhs(t + C4 * h_try, yt, kk4);
        system.prepare(t + C5 * h_try);
        let (a5, k5s) = ([A51, A52, A53], [kk1, &*kk2, &*kk3]);
        stage::<N, AVX2, 3>(yy, h_try, a5, k5s, A54, kk4, yt);
        system.rhs(t + C5 * h_try, yt, kk5);
        system.prepare(t_new);
        let (a6, k6s) = ([A61, A62, A63, A64], [kk1, &*kk2, &*kk3, &*kk4]);
        stage::<N, AVX2, 4>(yy, h_try, a6, k6s, A65, kk5, yt);
        system.rhs(t_new, yt, kk6);
        let yy1 = &mut y1[..n];
        let (a7, k7s) = ([A71, A73, A74, A75], [kk1, &*kk3, &*kk4, &*kk5]);
        stage::<N, AVX2, 4>(yy, h_try, a7, k7s, A76, kk6, yy1);
        let kk7 = &mut k7[..n];
        system.rhs(t_new, yy1, kk7);
        stats.evaluations += 6;

        // Error estimate (Hairer's RMS norm). k7 (the FSAL evaluation) arrives last: it enters
        // last, and the weights 1/sk are formed before it.
        let mut err = 0.0;
        for i in 0..n {
            let sk = atol_i(atol, per, i) + rtol * yy[i].abs().max(yy1[i].abs());
            let inv_sk = 1.0 / sk.max(f64::MIN_POSITIVE);
            let e = h_try * (E1 * kk1[i] + E3 * kk3[i] + E4 * kk4[i] + E5 * kk5[i] + E6 * kk6[i])
                + (h_try * E7) * kk7[i];
            let q = e * inv_sk;
            err += q * q;
        }
        // The squared norm: ln err = ½ ln err², no square root on the way to the next step.
        let err2 = err * inv_n;
        if !err2.is_finite() {
            // NaN/inf in a stage: shrink hard and retry.
            last_nonfinite = true;
            last_rejected = true;
            stats.rejected += 1;
            h = h_try * st.factor_min;
            continue;
        }
        last_nonfinite = false;
        // PI controller (Hairer: fac = err^α / err_old^β), in logarithms: one ln and one exp
        // per accepted step.
        let ln_err = 0.5 * fastmath::ln(err2);
        if err2 <= 1.0 {
            // h_new / h = safe / fac, formed without a division (the next step waits for it).
            let ratio = (safe * fastmath::exp(beta * ln_facold - expo1 * ln_err))
                .clamp(factor_min, factor_max);
            let mut h_new = h_try * ratio;
            ln_facold = ln_err.max(LN_1E_4);
            if last_rejected {
                h_new = h_new.min(h_try);
            }
            last_rejected = false;
            stats.accepted += 1;

            // Dense output onto the uniform grid: the samples inside the step from the
            // continuous extension, then any within `tol` of its end from the step's values.
            if grid {
                let inv_h = 1.0 / h_try;
                // s > t_new + tol || s > t_end + tol, as one comparison.
                let s_stop = (t_new + tol).min(t_end + tol);
                let s_snap = t_new - tol;
                let mut s = start_s + ks * interval_s;
                if s <= s_stop && s < s_snap {
                    let b = [&mut *b1, &mut *b2, &mut *b3, &mut *b4];
                    let d = [&mut *d2, &mut *d3, &mut *d4];
                    let k = [kk1, kk3, kk4, kk5, kk6, kk7];
                    dense_coefficients::<N, AVX2>(h_try, inv_h, yy, yy1, k, b, d);
                }
                let b = [&*b1, &*b2, &*b3, &*b4];
                if st.derivative == DenseDerivative::Interpolate {
                    while s <= s_stop && s < s_snap {
                        let theta = (s - t) * inv_h;
                        let d = Some(([kk1, &*d2, &*d3, &*d4], &mut *dys));
                        dense_sample_at::<N, AVX2>(theta, yy, b, ys, d);
                        observer.observe(s, ys, dys);
                        stats.samples += 1;
                        ks += 1.0;
                        s = start_s + ks * interval_s;
                    }
                } else {
                    while s <= s_stop && s < s_snap {
                        let theta = (s - t) * inv_h;
                        dense_sample_at::<N, AVX2>(theta, yy, b, ys, None);
                        system.rhs(s, ys, dys);
                        system.prepare(start_s + (ks + 1.0) * interval_s);
                        stats.evaluations += 1;
                        observer.observe(s, ys, dys);
                        stats.samples += 1;
                        ks += 1.0;
                        s = start_s + ks * interval_s;
                    }
                }
                while s <= s_stop {
                    observer.observe(s, yy1, kk7);
                    stats.samples += 1;
                    ks += 1.0;
                    s = start_s + ks * interval_s;
                }
            }

            t = t_new;
            y.copy_from_slice(y1);
            std::mem::swap(&mut k1, &mut k7);
            if !grid {
                observer.observe(t, y, k1);
                stats.samples += 1;
            }
            h = h_new;
            if lands {
                if bp.is_none() {
                    *last_t = t;
                    *last_h = h;
                    return Ok(stats);
                }
                stats.breakpoints_crossed += 1;
                bp = next(system, t)?;
                seg_end = bp.unwrap_or(t_end);
                system.enter_segment(t, seg_end);
                system.rhs(t, y, k1);
                stats.evaluations += 1;
                if !k1.iter().all(|v| v.is_finite()) {
                    *last_t = t;
                    return Err(IntegrationError::NonFinite { t });
                }
            }
            *last_t = t;
        } else {
            h = h_try * (safe * fastmath::exp(-expo1 * ln_err)).max(factor_min);
            last_rejected = true;
            stats.rejected += 1;
        }
    }
}

/// One stage input: `out = (y + h Σ_j a_j k_j) + (h a_last) k_last` (just `y + (h a_last) k_last`
/// when K = 0), the sum taken left to right. The newest stage `k_last` enters last, so the rest
/// is ready while it is evaluated.
///
/// In the AVX2 copy with 4 components the two halves (positions, velocities, for a second-order
/// system written as a first-order one) are formed in separate 128-bit operations: the first
/// half then waits only for the first half of `k_last` (the velocities, known before the
/// evaluation finishes), not for the accelerations, so consecutive stages overlap. The same
/// operations in the same order: the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stage<const N: usize, const AVX2: bool, const K: usize>(
    y: &[f64],
    h: f64,
    a: [f64; K],
    k: [&[f64]; K],
    a_last: f64,
    k_last: &[f64],
    out: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if AVX2 && N == 4 {
        // SAFETY: AVX2 (which implies SSE2) was detected before the AVX2 copy was entered, and
        // every slice of the loop has length N = 4.
        #[allow(unsafe_code)]
        unsafe {
            stage_halves(y, h, a, k, a_last, k_last, out);
        }
        return;
    }
    let n = out.len();
    let (y, k_last) = (&y[..n], &k_last[..n]);
    let hl = h * a_last;
    for i in 0..n {
        let v = if K == 0 {
            y[i]
        } else {
            let mut s = a[0] * k[0][i];
            for j in 1..K {
                s += a[j] * k[j][i];
            }
            y[i] + h * s
        };
        out[i] = v + hl * k_last[i];
    }
}

/// [`stage`] for 4 components as two 128-bit halves.
///
/// # Safety
/// Every slice must have at least 4 elements (SSE2 is part of x86-64).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
unsafe fn stage_halves<const K: usize>(
    y: &[f64],
    h: f64,
    a: [f64; K],
    k: [&[f64]; K],
    a_last: f64,
    k_last: &[f64],
    out: &mut [f64],
) {
    use std::arch::x86_64::{_mm_add_pd, _mm_loadu_pd, _mm_mul_pd, _mm_set1_pd, _mm_storeu_pd};
    debug_assert!(y.len() >= 4 && out.len() >= 4 && k_last.len() >= 4);
    debug_assert!(k.iter().all(|v| v.len() >= 4));
    // SAFETY: the caller guarantees 4 elements in every slice; offsets 0 and 2 read 2 each.
    unsafe {
        let hv = _mm_set1_pd(h);
        let hl = _mm_set1_pd(h * a_last);
        for half in [0usize, 2] {
            let ld = |v: &[f64]| _mm_loadu_pd(v.as_ptr().add(half));
            let mut v = ld(y);
            if K > 0 {
                let mut s = _mm_mul_pd(_mm_set1_pd(a[0]), ld(k[0]));
                for j in 1..K {
                    s = _mm_add_pd(s, _mm_mul_pd(_mm_set1_pd(a[j]), ld(k[j])));
                }
                v = _mm_add_pd(v, _mm_mul_pd(hv, s));
            }
            v = _mm_add_pd(v, _mm_mul_pd(hl, ld(k_last)));
            _mm_storeu_pd(out.as_mut_ptr().add(half), v);
        }
    }
}

/// The continuous extension at θ in the power basis, y(t + θh) = y + θ(b1 + θ(b2 + θ(b3 + θ b4)))
/// into `ys`, and, if given, its time derivative d1 + θ(d2 + θ(d3 + θ d4)) into the slice paired
/// with the d coefficients (see [`dense_coefficients`]).
#[inline(always)]
fn dense_sample(theta: f64, y: &[f64], b: [&[f64]; 4], ys: &mut [f64], d: Derivative<'_>) {
    let n = ys.len();
    let (y, [b1, b2, b3, b4]) = (&y[..n], b.map(|v| &v[..n]));
    for i in 0..n {
        ys[i] = y[i] + theta * (b1[i] + theta * (b2[i] + theta * (b3[i] + theta * b4[i])));
    }
    if let Some(([d1, d2, d3, d4], dys)) = d {
        let (d1, d2, d3, d4, dys) = (&d1[..n], &d2[..n], &d3[..n], &d4[..n], &mut dys[..n]);
        for i in 0..n {
            dys[i] = d1[i] + theta * (d2[i] + theta * (d3[i] + theta * d4[i]));
        }
    }
}

/// The derivative coefficients d1..d4 of the continuous extension and the slice its value goes
/// to, if it is wanted.
type Derivative<'a> = Option<([&'a [f64]; 4], &'a mut [f64])>;

/// [`dense_sample`], or [`dense_sample_avx2`] in the AVX2 copy of the loop (`AVX2`, which
/// [`run_avx2`] sets after `avx2_available`) for 4 components.
#[inline(always)]
fn dense_sample_at<const N: usize, const AVX2: bool>(
    theta: f64,
    y: &[f64],
    b: [&[f64]; 4],
    ys: &mut [f64],
    d: Derivative<'_>,
) {
    #[cfg(target_arch = "x86_64")]
    if AVX2 && N == 4 {
        // SAFETY: AVX2 was detected before the AVX2 copy was entered, and every slice of the
        // loop has length N = 4.
        #[allow(unsafe_code)]
        unsafe {
            dense_sample_avx2(theta, y, b, ys, d);
        }
        return;
    }
    dense_sample(theta, y, b, ys, d);
}

/// [`dense_sample`] for 4 components in one AVX2 register each: the same operations in the same
/// order, so the same bits.
///
/// # Safety
/// The CPU must support AVX2 and every slice must have at least 4 elements.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[inline(always)]
unsafe fn dense_sample_avx2(
    theta: f64,
    y: &[f64],
    b: [&[f64]; 4],
    ys: &mut [f64],
    d: Derivative<'_>,
) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd,
    };
    debug_assert!(y.len() >= 4 && ys.len() >= 4 && b.iter().all(|v| v.len() >= 4));
    // SAFETY: the caller guarantees AVX2 and 4 elements in every slice.
    unsafe {
        let th = _mm256_set1_pd(theta);
        // c1 + θ(c2 + θ(c3 + θ c4)), innermost first as in the portable path.
        let horner = |[c1, c2, c3, c4]: [__m256d; 4]| {
            let v = _mm256_add_pd(c3, _mm256_mul_pd(th, c4));
            let v = _mm256_add_pd(c2, _mm256_mul_pd(th, v));
            _mm256_add_pd(c1, _mm256_mul_pd(th, v))
        };
        let inner = horner(b.map(|v| _mm256_loadu_pd(v.as_ptr())));
        let out = _mm256_add_pd(_mm256_loadu_pd(y.as_ptr()), _mm256_mul_pd(th, inner));
        _mm256_storeu_pd(ys.as_mut_ptr(), out);
        if let Some((dc, dys)) = d {
            debug_assert!(dys.len() >= 4 && dc.iter().all(|v| v.len() >= 4));
            let dv = horner(dc.map(|v| _mm256_loadu_pd(v.as_ptr())));
            _mm256_storeu_pd(dys.as_mut_ptr(), dv);
        }
    }
}

/// Coefficients of the continuous extension of DOPRI5 (`CONTD5`), Hairer's
/// y + θ(r2 + (1−θ)(r3 + θ(r4 + (1−θ) r5))) with r2 = Δy, r3 = h k1 − Δy,
/// r4 = Δy − h k7 − r3, r5 = h Σ d_j k_j, rewritten in powers of θ:
/// b1 = h k1, b2 = r4 + r5 − r3, b3 = −(r4 + 2 r5), b4 = r5. The derivative with respect to t
/// is d1 + θ(d2 + θ(d3 + θ d4)) with d1 = k1 (not stored), d2 = 2 b2/h, d3 = 3 b3/h, d4 = 4 b4/h.
///
/// In the AVX2 copy with 4 components each coefficient is one 256-bit store, so the 256-bit
/// loads of the samples that follow are forwarded from the store buffer (four scalar stores
/// cannot be); the same operations in the same order, so the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dense_coefficients<const N: usize, const AVX2: bool>(
    h: f64,
    inv_h: f64,
    y: &[f64],
    y1: &[f64],
    [k1, k3, k4, k5, k6, k7]: [&[f64]; 6],
    [b1, b2, b3, b4]: [&mut [f64]; 4],
    [d2, d3, d4]: [&mut [f64]; 3],
) {
    #[cfg(target_arch = "x86_64")]
    if AVX2 && N == 4 {
        // SAFETY: AVX2 was detected before the AVX2 copy was entered, and every slice of the
        // loop has length N = 4.
        #[allow(unsafe_code)]
        unsafe {
            use std::arch::x86_64::{
                _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd,
                _mm256_sub_pd, _mm256_xor_pd,
            };
            let ld = |v: &[f64]| _mm256_loadu_pd(v[..4].as_ptr());
            let c = _mm256_set1_pd;
            let (hv, ih) = (c(h), c(inv_h));
            let (k1, k7) = (ld(k1), ld(k7));
            let ydiff = _mm256_sub_pd(ld(y1), ld(y));
            let r3 = _mm256_sub_pd(_mm256_mul_pd(hv, k1), ydiff);
            let r4 = _mm256_sub_pd(_mm256_sub_pd(ydiff, _mm256_mul_pd(hv, k7)), r3);
            let mut sum = _mm256_mul_pd(c(D1), k1);
            for (dj, kj) in [(D3, k3), (D4, k4), (D5, k5), (D6, k6)] {
                sum = _mm256_add_pd(sum, _mm256_mul_pd(c(dj), ld(kj)));
            }
            sum = _mm256_add_pd(sum, _mm256_mul_pd(c(D7), k7));
            let r5 = _mm256_mul_pd(hv, sum);
            let v2 = _mm256_sub_pd(_mm256_add_pd(r4, r5), r3);
            let v3 = _mm256_add_pd(r4, _mm256_mul_pd(c(2.0), r5));
            let v3 = _mm256_xor_pd(v3, c(-0.0));
            let st = |out: &mut [f64], v| _mm256_storeu_pd(out[..4].as_mut_ptr(), v);
            st(b1, _mm256_mul_pd(hv, k1));
            st(b2, v2);
            st(b3, v3);
            st(b4, r5);
            st(d2, _mm256_mul_pd(_mm256_mul_pd(c(2.0), v2), ih));
            st(d3, _mm256_mul_pd(_mm256_mul_pd(c(3.0), v3), ih));
            st(d4, _mm256_mul_pd(_mm256_mul_pd(c(4.0), r5), ih));
        }
        return;
    }
    for i in 0..y.len() {
        let ydiff = y1[i] - y[i];
        let r3 = h * k1[i] - ydiff;
        let r4 = ydiff - h * k7[i] - r3;
        let r5 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        b1[i] = h * k1[i];
        b2[i] = (r4 + r5) - r3;
        b3[i] = -(r4 + 2.0 * r5);
        b4[i] = r5;
        d2[i] = (2.0 * b2[i]) * inv_h;
        d3[i] = (3.0 * b3[i]) * inv_h;
        d4[i] = (4.0 * b4[i]) * inv_h;
    }
}
