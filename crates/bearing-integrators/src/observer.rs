//! Observers: what receives the solution while it is being computed.
//!
//! Any `FnMut(t, x, v, a)` closure is a [`SecondOrderObserver`] and any `FnMut(t, y, dydt)` closure
//! is a [`FirstOrderObserver`]. [`NullObserver`] discards everything. The recorders
//! ([`SecondOrderRecorder`], [`FirstOrderRecorder`]) append into `Vec`s the caller can preallocate
//! with [`with_capacity`](FirstOrderRecorder::with_capacity), so a million-sample run allocates
//! once; [`SliceRecorder`] writes one chosen component into caller-owned slices and never
//! allocates.

/// Steps between two calls of an observer's `stop_requested` (a power of two: the integrators
/// test `k % STOP_POLL_STEPS == 0`, one AND and a predictable branch per step). At ~50 ns per
/// Newmark step this is a poll every ~0.2 ms.
pub const STOP_POLL_STEPS: u64 = 4096;

/// Receives the state of a second-order system at the output times.
pub trait SecondOrderObserver {
    /// Called with time `t`, displacement `x`, velocity `v` and acceleration `a`.
    fn observe(&mut self, t: f64, x: &[f64], v: &[f64], a: &[f64]);

    /// Whether the run should stop now (cancellation, e.g. Ctrl-C in an interactive caller).
    /// Polled every [`STOP_POLL_STEPS`] steps; `true` ends `integrate` with
    /// [`IntegrationError::Cancelled`](crate::IntegrationError::Cancelled). The default never
    /// stops (and compiles to nothing). Polling reads no state, so the results are unchanged.
    #[inline(always)]
    fn stop_requested(&mut self) -> bool {
        false
    }
}

/// Receives the state of a first-order system at the output times.
pub trait FirstOrderObserver {
    /// Called with time `t`, state `y` and its derivative `dydt`.
    fn observe(&mut self, t: f64, y: &[f64], dydt: &[f64]);

    /// Whether the run should stop now, polled every [`STOP_POLL_STEPS`] accepted steps; see
    /// [`SecondOrderObserver::stop_requested`].
    #[inline(always)]
    fn stop_requested(&mut self) -> bool {
        false
    }
}

impl<F: FnMut(f64, &[f64], &[f64], &[f64])> SecondOrderObserver for F {
    #[inline]
    fn observe(&mut self, t: f64, x: &[f64], v: &[f64], a: &[f64]) {
        self(t, x, v, a);
    }
}

impl<F: FnMut(f64, &[f64], &[f64])> FirstOrderObserver for F {
    #[inline]
    fn observe(&mut self, t: f64, y: &[f64], dydt: &[f64]) {
        self(t, y, dydt);
    }
}

/// An observer that discards everything (for benchmarks or when only the final state matters).
#[derive(Debug, Clone, Copy, Default)]
pub struct NullObserver;

impl SecondOrderObserver for NullObserver {
    #[inline]
    fn observe(&mut self, _t: f64, _x: &[f64], _v: &[f64], _a: &[f64]) {}
}

impl FirstOrderObserver for NullObserver {
    #[inline]
    fn observe(&mut self, _t: f64, _y: &[f64], _dydt: &[f64]) {}
}

/// Records every observed sample of a second-order system into flat `Vec`s.
///
/// Sample `i` of the state is `x[i * dim..(i + 1) * dim]` (likewise `v`, `a`). Preallocate with
/// [`with_capacity`](Self::with_capacity) and [`clear`](Self::clear) between runs: pushing within
/// capacity never allocates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SecondOrderRecorder {
    /// Sample times.
    pub t: Vec<f64>,
    /// Displacements, `dim` per sample.
    pub x: Vec<f64>,
    /// Velocities, `dim` per sample.
    pub v: Vec<f64>,
    /// Accelerations, `dim` per sample.
    pub a: Vec<f64>,
}

impl SecondOrderRecorder {
    /// A recorder with room for `samples` samples of a `dim`-DOF system.
    pub fn with_capacity(dim: usize, samples: usize) -> Self {
        let n = dim.saturating_mul(samples);
        Self {
            t: Vec::with_capacity(samples),
            x: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            a: Vec::with_capacity(n),
        }
    }

    /// Removes all samples, keeping the capacity.
    pub fn clear(&mut self) {
        self.t.clear();
        self.x.clear();
        self.v.clear();
        self.a.clear();
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample has been recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl SecondOrderObserver for SecondOrderRecorder {
    fn observe(&mut self, t: f64, x: &[f64], v: &[f64], a: &[f64]) {
        self.t.push(t);
        self.x.extend_from_slice(x);
        self.v.extend_from_slice(v);
        self.a.extend_from_slice(a);
    }
}

/// Records every observed sample of a first-order system into flat `Vec`s.
///
/// Sample `i` of the state is `y[i * dim..(i + 1) * dim]` (likewise `dydt`). Preallocate with
/// [`with_capacity`](Self::with_capacity): pushing within capacity never allocates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FirstOrderRecorder {
    /// Sample times.
    pub t: Vec<f64>,
    /// States, `dim` per sample.
    pub y: Vec<f64>,
    /// Derivatives, `dim` per sample.
    pub dydt: Vec<f64>,
}

impl FirstOrderRecorder {
    /// A recorder with room for `samples` samples of a `dim`-dimensional system.
    pub fn with_capacity(dim: usize, samples: usize) -> Self {
        let n = dim.saturating_mul(samples);
        Self {
            t: Vec::with_capacity(samples),
            y: Vec::with_capacity(n),
            dydt: Vec::with_capacity(n),
        }
    }

    /// Removes all samples, keeping the capacity.
    pub fn clear(&mut self) {
        self.t.clear();
        self.y.clear();
        self.dydt.clear();
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample has been recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl FirstOrderObserver for FirstOrderRecorder {
    fn observe(&mut self, t: f64, y: &[f64], dydt: &[f64]) {
        self.t.push(t);
        self.y.extend_from_slice(y);
        self.dydt.extend_from_slice(dydt);
    }
}

/// Which quantity a [`SliceRecorder`] stores.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Displacement `x[i]` (second order) or state `y[i]` (first order).
    State(usize),
    /// Velocity `v[i]` (second order) or derivative `dydt[i]` (first order).
    Rate(usize),
    /// Acceleration `a[i]` (second order only; first-order observers record NaN).
    Acceleration(usize),
}

/// Writes the time and one component per sample into caller-owned slices; never allocates.
///
/// Samples beyond the slices' length are counted in [`dropped`](Self::dropped) and discarded.
/// A component index beyond the state's length records NaN.
#[derive(Debug)]
pub struct SliceRecorder<'a> {
    times: &'a mut [f64],
    values: &'a mut [f64],
    channel: Channel,
    len: usize,
    dropped: usize,
}

impl<'a> SliceRecorder<'a> {
    /// Records `channel` into `values` and the sample times into `times`; capacity is the shorter
    /// of the two.
    pub fn new(times: &'a mut [f64], values: &'a mut [f64], channel: Channel) -> Self {
        Self {
            times,
            values,
            channel,
            len: 0,
            dropped: 0,
        }
    }

    /// Number of samples written.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no sample has been written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of samples that did not fit.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    fn push(&mut self, t: f64, value: f64) {
        let cap = self.times.len().min(self.values.len());
        if self.len < cap {
            self.times[self.len] = t;
            self.values[self.len] = value;
            self.len += 1;
        } else {
            self.dropped += 1;
        }
    }
}

fn component(s: &[f64], i: usize) -> f64 {
    s.get(i).copied().unwrap_or(f64::NAN)
}

impl SecondOrderObserver for SliceRecorder<'_> {
    fn observe(&mut self, t: f64, x: &[f64], v: &[f64], a: &[f64]) {
        let value = match self.channel {
            Channel::State(i) => component(x, i),
            Channel::Rate(i) => component(v, i),
            Channel::Acceleration(i) => component(a, i),
        };
        self.push(t, value);
    }
}

impl FirstOrderObserver for SliceRecorder<'_> {
    fn observe(&mut self, t: f64, y: &[f64], dydt: &[f64]) {
        let value = match self.channel {
            Channel::State(i) => component(y, i),
            Channel::Rate(i) => component(dydt, i),
            Channel::Acceleration(_) => f64::NAN,
        };
        self.push(t, value);
    }
}
