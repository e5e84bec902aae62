//! The loop of [`Rk45::integrate`](super::Rk45::integrate): steps of [`Core::step`] until the
//! stop time, and after each step the samples it owes the observer (at step ends, or on the
//! uniform grid from the continuous extension).

use crate::error::IntegrationError;
use crate::observer::{FirstOrderObserver, STOP_POLL_STEPS};
use crate::problem::FirstOrderSystem;
use crate::simd::{self, Kernel};

use super::dense;
use super::settings::{DenseDerivative, OutputGrid, Rk45Settings};
use super::step::{Bufs, Core};
use super::Rk45Stats;

/// Where a run leaves its final time and step size.
pub(crate) struct Last {
    pub(crate) t: f64,
    pub(crate) h: f64,
}

/// What one `integrate` call works with, besides the system, the observer and the scratch.
pub(crate) struct Run<'a, S, O> {
    pub(crate) st: &'a Rk45Settings,
    pub(crate) n: usize,
    pub(crate) t0: f64,
    pub(crate) y0: &'a [f64],
    pub(crate) t_end: f64,
    pub(crate) last: &'a mut Last,
    /// Receives the final state.
    pub(crate) last_y: &'a mut [f64],
    pub(crate) types: std::marker::PhantomData<fn(&mut S, &mut O)>,
}

/// [`Run`] with the dimension `N` fixed at compile time (0: taken at run time).
pub(crate) struct Fixed<'a, const N: usize, S, O>(pub(crate) Run<'a, S, O>);

impl<S: FirstOrderSystem, O: FirstOrderObserver, const N: usize> Kernel for Fixed<'_, N, S, O> {
    type System = S;
    type Observer = O;
    type Output = Result<Rk45Stats, IntegrationError>;
    #[inline(always)]
    fn run(self, system: &mut S, observer: &mut O, scratch: &mut [f64]) -> Self::Output {
        self.0.go::<N>(system, observer, scratch)
    }
}

impl<'a, S: FirstOrderSystem, O: FirstOrderObserver> Run<'a, S, O> {
    /// Runs in a copy for the dimension (small dimensions get their own, with unrolled loops
    /// and no bounds checks; the arithmetic is the same, so are the results).
    pub(crate) fn dispatch(
        self,
        system: &mut S,
        observer: &mut O,
        scratch: &mut [f64],
    ) -> Result<Rk45Stats, IntegrationError> {
        let (s, o, w) = (system, observer, scratch);
        match self.n {
            1 => simd::dispatch(Fixed::<1, S, O>(self), s, o, w),
            2 => simd::dispatch(Fixed::<2, S, O>(self), s, o, w),
            3 => simd::dispatch(Fixed::<3, S, O>(self), s, o, w),
            4 => simd::dispatch(Fixed::<4, S, O>(self), s, o, w),
            _ => simd::dispatch(Fixed::<0, S, O>(self), s, o, w),
        }
    }

    #[inline(always)]
    fn go<const N: usize>(
        self,
        system: &mut S,
        observer: &mut O,
        scratch: &mut [f64],
    ) -> Result<Rk45Stats, IntegrationError> {
        let Run {
            st,
            n,
            t0,
            y0,
            t_end,
            last,
            last_y,
            ..
        } = self;
        // Small dimensions work in a stack array: the compiler then knows that the vectors
        // overlap neither each other nor the system, keeps the system's constants in registers
        // and vectorises the loops over the components.
        let mut stack = [[0.0f64; N]; Bufs::COUNT];
        let scratch = if N > 0 {
            stack.as_flattened_mut()
        } else {
            scratch
        };
        let mut b = Bufs::split(scratch, if N > 0 { N } else { n });
        let mut core = match Core::start(st, &mut b, system, t0, y0, t_end) {
            Ok(core) => core,
            Err(e) => {
                last_y.copy_from_slice(y0);
                return Err(e);
            }
        };
        let mut grid = Grid::new(st, t0, core.tol);
        let result = drive::<N, S, O>(&mut core, st, &mut b, system, observer, &mut grid);
        last.t = core.t;
        last.h = core.last_h;
        last_y.copy_from_slice(core.state(&b).0);
        result.map(|()| core.stats)
    }
}

/// Steps until the stop time, sampling after each.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn drive<const N: usize, S: FirstOrderSystem, O: FirstOrderObserver>(
    core: &mut Core,
    st: &Rk45Settings,
    b: &mut Bufs<'_>,
    system: &mut S,
    observer: &mut O,
    grid: &mut Option<Grid>,
) -> Result<(), IntegrationError> {
    let n = if N > 0 { N } else { b.y.len() };
    match grid {
        Some(g) => g.initial(core, b, observer),
        None => {
            let (y, dydt) = core.state(b);
            observer.observe(core.t, &y[..n], &dydt[..n]);
            core.stats.samples += 1;
        }
    }
    let mut steps = 0u64;
    while !core.finished() {
        steps += 1;
        if steps.is_multiple_of(STOP_POLL_STEPS) && observer.stop_requested() {
            return Err(IntegrationError::Cancelled { t: core.t });
        }
        let t_new = core.step::<N, S>(st, b, system)?;
        match grid {
            Some(g) => g.in_step::<N, S, O>(core, b, system, observer),
            None => {
                let (y, dydt) = core.state(b);
                observer.observe(t_new, &y[..n], &dydt[..n]);
                core.stats.samples += 1;
            }
        }
    }
    Ok(())
}

/// The uniform output grid `start_s + k·interval_s` and the next k.
struct Grid {
    start_s: f64,
    interval_s: f64,
    /// Index of the next sample (a float: the times are formed by multiplication).
    ks: f64,
    derivative: DenseDerivative,
}

impl Grid {
    /// The grid of [`OutputGrid::Uniform`], starting at the first sample not before t0 − tol.
    fn new(st: &Rk45Settings, t0: f64, tol: f64) -> Option<Self> {
        let OutputGrid::Uniform {
            start_s,
            interval_s,
        } = st.output
        else {
            return None;
        };
        let mut ks = ((t0 - start_s) / interval_s).ceil().max(0.0);
        // Step back if the previous grid time is within tolerance of t0.
        while ks > 0.0 && start_s + (ks - 1.0) * interval_s >= t0 - tol {
            ks -= 1.0;
        }
        Some(Self {
            start_s,
            interval_s,
            ks,
            derivative: st.derivative,
        })
    }

    #[inline(always)]
    fn time(&self) -> f64 {
        self.start_s + self.ks * self.interval_s
    }

    /// The sample at t0, if the grid has one there.
    #[inline(always)]
    fn initial<O: FirstOrderObserver>(&mut self, core: &mut Core, b: &Bufs<'_>, observer: &mut O) {
        let s = self.time();
        if (s - core.t).abs() <= core.tol && s <= core.stop_time() + core.tol {
            let (y, dydt) = core.state(b);
            observer.observe(s, y, dydt);
            core.stats.samples += 1;
            self.ks += 1.0;
        }
    }

    /// The samples of the last step: those inside it from the continuous extension, then any
    /// within `tol` of its end from the step's values.
    #[inline(always)]
    fn in_step<const N: usize, S: FirstOrderSystem, O: FirstOrderObserver>(
        &mut self,
        core: &mut Core,
        b: &mut Bufs<'_>,
        system: &mut S,
        observer: &mut O,
    ) {
        let (t, t_new, tol) = (core.t_prev, core.t, core.tol);
        let inv_h = 1.0 / core.h_step;
        // s > t_new + tol || s > t_end + tol, as one comparison.
        let s_stop = (t_new + tol).min(core.stop_time() + tol);
        let s_snap = t_new - tol;
        let mut s = self.time();
        if s <= s_stop && s < s_snap {
            core.prepare_dense::<N>(b);
        }
        let Bufs {
            k,
            y,
            y1,
            b: bc,
            d,
            ys,
            dys,
            ..
        } = b;
        // Length-n views (a compile-time length when N > 0).
        let n = if N > 0 { N } else { y.len() };
        let (y, y1, ys, dys) = (&y[..n], &y1[..n], &mut ys[..n], &mut dys[..n]);
        let (k1, k7) = (&k[0][..n], &k[6][..n]);
        let bc = [&bc[0][..n], &bc[1][..n], &bc[2][..n], &bc[3][..n]];
        let dc = [k1, &d[0][..n], &d[1][..n], &d[2][..n]];
        if self.derivative == DenseDerivative::Interpolate {
            while s <= s_stop && s < s_snap {
                let theta = (s - t) * inv_h;
                dense::sample::<N>(theta, y, bc, ys, Some((dc, &mut *dys)));
                observer.observe(s, ys, dys);
                core.stats.samples += 1;
                self.ks += 1.0;
                s = self.time();
            }
        } else {
            while s <= s_stop && s < s_snap {
                let theta = (s - t) * inv_h;
                dense::sample::<N>(theta, y, bc, ys, None);
                system.rhs(s, ys, dys);
                core.stats.evaluations += 1;
                observer.observe(s, ys, dys);
                core.stats.samples += 1;
                self.ks += 1.0;
                s = self.time();
            }
        }
        while s <= s_stop {
            observer.observe(s, y1, k7);
            core.stats.samples += 1;
            self.ks += 1.0;
            s = self.time();
        }
    }
}
