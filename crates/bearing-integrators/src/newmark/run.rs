//! The loop of [`Newmark::integrate`](super::Newmark::integrate): the grid t0 + k·dt, the
//! breakpoints that split its intervals, the restarts after them and the observer; and the
//! copies of the loop per dimension (a stack copy for each dimension ≤ 4 with the dimension a
//! constant, a heap copy with faer's LU), each compiled twice by [`simd::dispatch`].

use crate::breakpoints::{next_breakpoint_after, snap_tol};
use crate::error::IntegrationError;
use crate::linalg::{Dense, LinearSolve, Small};
use crate::observer::{SecondOrderObserver, STOP_POLL_STEPS};
use crate::problem::SecondOrderSystem;
use crate::simd::{self, Kernel};

use super::bufs::{Bufs, NMAT, NVEC};
use super::settings::NewmarkSettings;
use super::NewmarkStats;

/// The initial state and the end of a run.
#[derive(Clone, Copy)]
pub(super) struct Args<'a> {
    pub(super) t0: f64,
    pub(super) x0: &'a [f64],
    pub(super) v0: &'a [f64],
    pub(super) t_end: f64,
}

/// Where a run leaves its final time and state (x, v, a).
pub(super) struct Last<'a> {
    pub(super) t: &'a mut f64,
    pub(super) state: &'a mut Vec<f64>,
}

/// One `integrate` call, besides the system, the observer and the scratch: the stack path when
/// `dense` is `None`, else the heap path with that solver.
pub(super) struct Run<'a, S, O> {
    pub(super) settings: &'a NewmarkSettings,
    pub(super) args: Args<'a>,
    pub(super) last: Last<'a>,
    pub(super) dense: Option<&'a mut Dense>,
    pub(super) types: std::marker::PhantomData<fn(&mut S, &mut O)>,
}

/// The stack path of [`Run`] with the dimension `N` fixed at compile time.
pub(super) struct Stack<'a, const N: usize, S, O>(pub(super) Run<'a, S, O>);

impl<S: SecondOrderSystem, O: SecondOrderObserver, const N: usize> Kernel for Stack<'_, N, S, O> {
    type System = S;
    type Observer = O;
    type Output = Result<NewmarkStats, IntegrationError>;
    #[inline(always)]
    fn run(self, system: &mut S, observer: &mut O, _: &mut [f64]) -> Self::Output {
        let Run {
            settings,
            args,
            last,
            ..
        } = self.0;
        run_stack::<N, S, O>(settings, system, args, observer, last)
    }
}

/// The heap path of [`Run`]: buffers in the scratch, faer's LU.
struct Heap<'a, S, O>(Run<'a, S, O>, &'a mut Dense);

impl<S: SecondOrderSystem, O: SecondOrderObserver> Kernel for Heap<'_, S, O> {
    type System = S;
    type Observer = O;
    type Output = Result<NewmarkStats, IntegrationError>;
    #[inline(always)]
    fn run(self, system: &mut S, observer: &mut O, scratch: &mut [f64]) -> Self::Output {
        let Heap(run, dense) = self;
        let n = system.dim();
        let mut core = Core::<_, 0> {
            s: run.settings,
            n,
            b: Bufs::split(scratch, n),
            lin: dense,
            hist: 0,
            have_kp: false,
            kp_age: 0,
        };
        core.run(system, run.args, observer, run.last)
    }
}

impl<'a, S: SecondOrderSystem, O: SecondOrderObserver> Run<'a, S, O> {
    /// Runs in the copy for the dimension, as compiled for the CPU (see [`simd::dispatch`]).
    pub(super) fn dispatch(
        mut self,
        system: &mut S,
        observer: &mut O,
        scratch: &mut [f64],
    ) -> Result<NewmarkStats, IntegrationError> {
        let (s, o, w) = (system, observer, scratch);
        if let Some(dense) = self.dense.take() {
            return simd::dispatch(Heap::<S, O>(self, dense), s, o, w);
        }
        match s.dim() {
            1 => simd::dispatch(Stack::<1, S, O>(self), s, o, w),
            2 => simd::dispatch(Stack::<2, S, O>(self), s, o, w),
            3 => simd::dispatch(Stack::<3, S, O>(self), s, o, w),
            _ => simd::dispatch(Stack::<4, S, O>(self), s, o, w),
        }
    }
}

/// The stack path for dimension N: one local array per buffer (not one block), so that once
/// everything is inlined the compiler can keep them in registers; the observer gets copies (see
/// [`Core::observe`]).
#[inline(always)]
fn run_stack<const N: usize, S: SecondOrderSystem, O: SecondOrderObserver>(
    settings: &NewmarkSettings,
    system: &mut S,
    args: Args<'_>,
    observer: &mut O,
    last: Last<'_>,
) -> Result<NewmarkStats, IntegrationError> {
    let [mut v0, mut v1, mut v2, mut v3, mut v4, mut v5, mut v6] = [[0.0f64; N]; 7];
    let [mut v7, mut v8, mut v9, mut v10, mut v11, mut v12, mut v13] = [[0.0f64; N]; 7];
    let [mut m0, mut m1, mut m2, mut m3, mut m4, mut m5, mut m6] = [[[0.0f64; N]; N]; NMAT];
    let vecs: [&mut [f64]; NVEC] = [
        &mut v0, &mut v1, &mut v2, &mut v3, &mut v4, &mut v5, &mut v6, &mut v7, &mut v8, &mut v9,
        &mut v10, &mut v11, &mut v12, &mut v13,
    ];
    let mats = [
        &mut m0, &mut m1, &mut m2, &mut m3, &mut m4, &mut m5, &mut m6,
    ];
    let mut core = Core::<_, N> {
        s: settings,
        n: N,
        b: Bufs::new(vecs, mats.map(|m| m.as_flattened_mut())),
        lin: &mut Small::<N>,
        hist: 0,
        have_kp: false,
        kp_age: 0,
    };
    core.run(system, args, observer, last)
}

/// The Newmark loop over [`Bufs`]; `N > 0` fixes the dimension at compile time (the stack
/// path), `N = 0` takes it from `n` (the heap path).
pub(super) struct Core<'a, L: LinearSolve, const N: usize> {
    pub(super) s: &'a NewmarkSettings,
    pub(super) n: usize,
    pub(super) b: Bufs<'a>,
    pub(super) lin: &'a mut L,
    /// Consecutive full grid steps since the last restart or partial step (predictor history).
    pub(super) hist: usize,
    /// Whether `b.kp` holds a tangent of the current segment.
    pub(super) have_kp: bool,
    /// Steps accepted since `b.kp` was evaluated.
    pub(super) kp_age: usize,
}

/// The grid of a run: t0 + k·dt for k ≤ `k_last`, then a partial step to t_end if it is off
/// the grid.
struct Grid {
    t0: f64,
    dt: f64,
    t_end: f64,
    tol: f64,
    k_last: usize,
    partial_end: bool,
}

impl Grid {
    fn new(t0: f64, t_end: f64, dt: f64) -> Self {
        let tol = snap_tol(t0, t_end, dt);
        // Last k with t0 + k dt ≤ t_end (within tolerance).
        let span = t_end - t0;
        let mut k_last = (span / dt).floor() as usize;
        while t0 + (k_last + 1) as f64 * dt <= t_end + tol {
            k_last += 1;
        }
        while k_last > 0 && t0 + k_last as f64 * dt > t_end + tol {
            k_last -= 1;
        }
        let t_grid_last = t0 + k_last as f64 * dt;
        Self {
            t0,
            dt,
            t_end,
            tol,
            k_last,
            partial_end: t_end - t_grid_last > tol,
        }
    }
}

/// The breakpoint bookkeeping of a run: the next breakpoint, and whether a restart is owed.
struct Segments {
    bp: Option<f64>,
    pending_restart: bool,
}

impl<L: LinearSolve, const N: usize> Core<'_, L, N> {
    /// The dimension (a compile-time constant on the stack path).
    #[inline(always)]
    pub(super) fn dim(&self) -> usize {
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
        self.b.x.copy_from_slice(x0);
        self.b.v.copy_from_slice(v0);
        self.set_matrices(system, t0)?;
        let grid = Grid::new(t0, t_end, self.s.dt);
        let mut seg = Segments {
            bp: next_bp(system, t0, &grid)?,
            pending_restart: false,
        };
        system.enter_segment(t0, seg.bp.unwrap_or(t_end));
        self.solve_acceleration(system, t0)?;
        self.observe(observer, t0);
        let stride = self.s.stride;
        let mut until_observe = stride;
        let k_total = grid.k_last + usize::from(grid.partial_end);
        // Half-open ranges: `RangeInclusive` iteration costs more in this hot loop.
        for k in 1..k_total + 1 {
            if (k as u64).is_multiple_of(STOP_POLL_STEPS) && observer.stop_requested() {
                return Err(IntegrationError::Cancelled { t: *t });
            }
            self.interval(system, &grid, k, &mut seg, t, stats)?;
            if k <= grid.k_last {
                until_observe -= 1;
                if until_observe == 0 {
                    until_observe = stride;
                    self.observe(observer, *t);
                }
            }
            if seg.pending_restart {
                seg.pending_restart = false;
                system.enter_segment(*t, seg.bp.unwrap_or(t_end));
                self.solve_acceleration(system, *t)?;
            }
        }
        Ok(())
    }

    /// M, C and the linear part M + γ dt C of the Newton matrix of a grid step.
    #[inline(always)]
    fn set_matrices<S: SecondOrderSystem>(
        &mut self,
        system: &S,
        t0: f64,
    ) -> Result<(), IntegrationError> {
        let b = &mut self.b;
        system.mass(b.m);
        system.damping(b.c);
        if !b.m.iter().chain(b.c.iter()).all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: t0 });
        }
        let c1 = self.s.gamma * self.s.dt;
        for ((k, m), c) in b.klin.iter_mut().zip(b.m.iter()).zip(b.c.iter()) {
            *k = m + c1 * c;
        }
        Ok(())
    }

    /// The grid interval k, in one step or in substeps that land on the breakpoints inside it.
    /// A breakpoint inside the interval is restarted from at once; one on its end is left to
    /// the caller (`seg.pending_restart`), which observes the left limit first.
    #[inline(always)]
    fn interval<S: SecondOrderSystem>(
        &mut self,
        system: &mut S,
        grid: &Grid,
        k: usize,
        seg: &mut Segments,
        t: &mut f64,
        stats: &mut NewmarkStats,
    ) -> Result<(), IntegrationError> {
        let tol = grid.tol;
        let on_grid = k <= grid.k_last;
        let t_target = if on_grid {
            grid.t0 + k as f64 * grid.dt
        } else {
            grid.t_end
        };
        let mut at_grid_start = true;
        loop {
            let (stop, hits_bp) = match seg.bp {
                Some(b) if b < t_target - tol => (b, true),
                Some(b) if b <= t_target + tol => (t_target, true),
                _ => (t_target, false),
            };
            let full = at_grid_start && on_grid && stop == t_target;
            let h = if full { grid.dt } else { stop - *t };
            let iters = self.step(system, stop, h, full)?;
            stats.steps += 1;
            stats.substeps += usize::from(!full);
            stats.newton_iterations += iters;
            stats.max_newton_iterations = stats.max_newton_iterations.max(iters);
            *t = stop;
            at_grid_start = false;
            if hits_bp {
                stats.breakpoints_crossed += 1;
                seg.bp = next_bp(system, stop, grid)?;
                if stop == t_target {
                    seg.pending_restart = true;
                } else {
                    system.enter_segment(stop, seg.bp.unwrap_or(grid.t_end));
                    self.solve_acceleration(system, stop)?;
                }
            }
            if stop == t_target {
                return Ok(());
            }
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
}

/// The first breakpoint after `t` before the end of the run, as the integrator sees it.
#[inline(always)]
fn next_bp<S: SecondOrderSystem>(
    system: &S,
    t: f64,
    grid: &Grid,
) -> Result<Option<f64>, IntegrationError> {
    next_breakpoint_after(|q| system.next_breakpoint(q), t, grid.t_end, grid.tol)
}
