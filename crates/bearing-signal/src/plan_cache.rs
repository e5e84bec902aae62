//! One process-wide, bounded cache of planned state: FFT plans and spectral windows, shared
//! by every [`SpectrumAnalyzer`] (the library's free functions, the diagnosis, the command line
//! and the Python package all plan through it), so that the first and the hundredth transform
//! of a length cost the same.
//!
//! A plan is a pure function of its length and direction (realfft/rustfft pick the algorithm
//! and the twiddle factors from the length alone), and a window a pure function of its kind and
//! length ([`Window::coefficients`]), so a cached entry gives the same bits as a fresh one. The
//! cache holds at most [`PLAN_CACHE_BYTES`]: a real FFT plan of length n holds about 12 n bytes
//! (n/2 complex twiddles of the inner complex FFT and n/4 of realfft's post-processing, measured
//! 12.0 n with rustfft 6.4), a complex one about 16 n, a window 8 n. An entry larger than
//! [`MAX_ENTRY_BYTES`] (a quarter of the budget: real plans up to 5.5 M points, windows up to
//! 8.3 M) is made afresh each time and not kept, so a 4 M-point envelope spectrum (forward and
//! inverse plans and its window, 128 MB) stays cached. When an insertion would exceed the budget
//! the cache is emptied first: simple, bounded, and a steady workload refills it with what it
//! uses; [`clear_plan_cache`] empties it on demand. The lock is held only to look up or insert
//! an `Arc`; transforms run outside it.
//!
//! [`SpectrumAnalyzer`]: crate::SpectrumAnalyzer

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

use crate::Window;

/// Largest total size of the cached plans and windows, bytes (256 MiB).
pub const PLAN_CACHE_BYTES: usize = 256 << 20;

/// Largest cached entry, bytes (a quarter of [`PLAN_CACHE_BYTES`]).
pub const MAX_ENTRY_BYTES: usize = PLAN_CACHE_BYTES / 4;

/// Estimated bytes of one real FFT plan of length `n`.
fn real_plan_bytes(n: usize) -> usize {
    n.saturating_mul(12)
}

/// Estimated bytes of one complex FFT plan of length `n`.
fn complex_plan_bytes(n: usize) -> usize {
    n.saturating_mul(16)
}

/// Bytes of a window of length `n`.
fn window_bytes(n: usize) -> usize {
    n.saturating_mul(8)
}

/// The cached entries and their bytes, within `limit` in total.
struct Cache {
    limit: usize,
    forward: HashMap<usize, Arc<dyn RealToComplex<f64>>>,
    inverse: HashMap<usize, Arc<dyn ComplexToReal<f64>>>,
    complex_inverse: HashMap<usize, Arc<dyn Fft<f64>>>,
    complex_forward: HashMap<usize, Arc<dyn Fft<f64>>>,
    windows: HashMap<(Window, usize), Arc<[f64]>>,
    bytes: usize,
}

impl Cache {
    fn with_limit(limit: usize) -> Self {
        Self {
            limit,
            forward: HashMap::new(),
            inverse: HashMap::new(),
            complex_inverse: HashMap::new(),
            complex_forward: HashMap::new(),
            windows: HashMap::new(),
            bytes: 0,
        }
    }

    /// Empties the cache.
    fn clear(&mut self) {
        self.forward.clear();
        self.inverse.clear();
        self.complex_inverse.clear();
        self.complex_forward.clear();
        self.windows.clear();
        self.bytes = 0;
    }

    /// Makes room for `bytes` more, emptying the cache when they would not fit.
    fn reserve(&mut self, bytes: usize) {
        if self.bytes.saturating_add(bytes) > self.limit {
            self.clear();
        }
        self.bytes += bytes;
    }

    /// Whether an entry of `bytes` is kept (at most a quarter of the limit).
    fn keeps(&self, bytes: usize) -> bool {
        bytes <= self.limit / 4
    }
}

fn cache() -> &'static Mutex<Cache> {
    static CACHE: OnceLock<Mutex<Cache>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(Cache::with_limit(PLAN_CACHE_BYTES)))
}

/// The entry `key` of `bytes` in the map `pick` of `cache` selects: from the cache, else made by
/// `make` (and kept when it is small enough).
fn cached_in<K: std::hash::Hash + Eq + Copy, T: ?Sized>(
    cache: &Mutex<Cache>,
    key: K,
    bytes: usize,
    pick: fn(&mut Cache) -> &mut HashMap<K, Arc<T>>,
    make: impl FnOnce() -> Arc<T>,
) -> Arc<T> {
    let Ok(mut c) = cache.lock() else {
        return make();
    };
    if !c.keeps(bytes) {
        drop(c);
        return make();
    }
    if let Some(p) = pick(&mut c).get(&key) {
        return Arc::clone(p);
    }
    drop(c);
    let entry = make();
    if let Ok(mut c) = cache.lock() {
        if !pick(&mut c).contains_key(&key) {
            c.reserve(bytes);
            pick(&mut c).insert(key, Arc::clone(&entry));
        }
    }
    entry
}

/// The forward plan of length `n`: from the cache, else made by `planner` (and cached when it
/// is small enough).
pub(crate) fn forward(planner: &mut RealFftPlanner<f64>, n: usize) -> Arc<dyn RealToComplex<f64>> {
    let make = || planner.plan_fft_forward(n);
    cached_in(cache(), n, real_plan_bytes(n), |c| &mut c.forward, make)
}

/// The inverse plan of length `n` (see [`forward`]).
pub(crate) fn inverse(planner: &mut RealFftPlanner<f64>, n: usize) -> Arc<dyn ComplexToReal<f64>> {
    let make = || planner.plan_fft_inverse(n);
    cached_in(cache(), n, real_plan_bytes(n), |c| &mut c.inverse, make)
}

/// The inverse complex FFT plan of length `n` (`z_u = Σ_k Z_k e^{+j2πku/n}`, unnormalised; see
/// [`forward`]).
pub(crate) fn complex_inverse(planner: &mut FftPlanner<f64>, n: usize) -> Arc<dyn Fft<f64>> {
    let make = || planner.plan_fft_inverse(n);
    cached_in(
        cache(),
        n,
        complex_plan_bytes(n),
        |c| &mut c.complex_inverse,
        make,
    )
}

/// The forward complex FFT plan of length `n` (`Z_k = Σ_u z_u e^{−j2πku/n}`, unnormalised;
/// see [`forward`]).
pub(crate) fn complex_forward(planner: &mut FftPlanner<f64>, n: usize) -> Arc<dyn Fft<f64>> {
    let make = || planner.plan_fft_forward(n);
    cached_in(
        cache(),
        n,
        complex_plan_bytes(n),
        |c| &mut c.complex_forward,
        make,
    )
}

/// The periodic `window` of length `n` ([`Window::coefficients`], the same bits) when it is small
/// enough to be cached ([`MAX_ENTRY_BYTES`]): from the cache, else computed and kept. `None` for
/// a longer window, which the caller computes as it applies it.
pub(crate) fn window(window: Window, n: usize) -> Option<Arc<[f64]>> {
    let bytes = window_bytes(n);
    if bytes > MAX_ENTRY_BYTES {
        return None;
    }
    let make = || Arc::from(window.coefficients(n));
    Some(cached_in(
        cache(),
        (window, n),
        bytes,
        |c| &mut c.windows,
        make,
    ))
}

/// Bytes of plans and windows the cache holds now (for tests and diagnostics).
pub fn cached_plan_bytes() -> usize {
    cache().lock().map_or(0, |c| c.bytes)
}

/// Empties the process-wide cache (its memory is freed once no transform in flight holds an
/// entry); later calls plan again and refill it.
pub fn clear_plan_cache() {
    if let Ok(mut c) = cache().lock() {
        c.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cached plan is the same object the second time and gives the same bits as a fresh plan.
    #[test]
    fn cached_plans_are_reused_and_exact() {
        let mut planner = RealFftPlanner::<f64>::new();
        let a = forward(&mut planner, 1000);
        let b = forward(&mut RealFftPlanner::new(), 1000);
        assert!(Arc::ptr_eq(&a, &b));
        let x: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.37).sin()).collect();
        let run = |p: &Arc<dyn RealToComplex<f64>>| {
            let mut input = x.clone();
            let mut out = p.make_output_vec();
            p.process(&mut input, &mut out).unwrap();
            out
        };
        let fresh = RealFftPlanner::<f64>::new().plan_fft_forward(1000);
        assert_eq!(run(&a), run(&fresh));
        let w = window(Window::Hann, 1000).unwrap();
        assert!(Arc::ptr_eq(&w, &window(Window::Hann, 1000).unwrap()));
        assert_eq!(&w[..], &Window::Hann.coefficients(1000)[..]);
        assert!(!Arc::ptr_eq(&w, &window(Window::FlatTop, 1000).unwrap()));
        // A 4 M-point envelope spectrum's plans and window are kept; 8.4 M-point windows are not.
        assert!(real_plan_bytes(4_000_000) <= MAX_ENTRY_BYTES);
        assert!(complex_plan_bytes(4_000_000) <= MAX_ENTRY_BYTES);
        assert!(window(Window::Hann, MAX_ENTRY_BYTES / 8 + 1).is_none());
    }

    /// The cache never holds more than its limit, whatever lengths are asked for, and an entry
    /// above a quarter of the limit is made but not kept (on a private cache of 4 MiB).
    #[test]
    fn the_cache_stays_within_its_limit() {
        let limit = 4 << 20;
        let c = Mutex::new(Cache::with_limit(limit));
        let bytes = |c: &Mutex<Cache>| c.lock().unwrap().bytes;
        let mut planner = RealFftPlanner::<f64>::new();
        let (mut emptied, mut last) = (0, 0);
        for n in (1..200).map(|k| 5_000 + 97 * k) {
            let f = || planner.plan_fft_forward(n);
            let _ = cached_in(&c, n, real_plan_bytes(n), |c| &mut c.forward, f);
            let w = || Arc::from(Window::Hann.coefficients(n));
            let _ = cached_in(
                &c,
                (Window::Hann, n),
                window_bytes(n),
                |c| &mut c.windows,
                w,
            );
            assert!(bytes(&c) <= limit);
            emptied += usize::from(bytes(&c) < last);
            last = bytes(&c);
        }
        // 199 lengths of about 0.5 MB of entries each overflow 4 MiB many times.
        assert!(emptied >= 10, "{emptied}");
        let before = bytes(&c);
        let n = limit / 4 / 12 + 1;
        let p = cached_in(
            &c,
            n,
            real_plan_bytes(n),
            |c| &mut c.forward,
            || planner.plan_fft_forward(n),
        );
        assert_eq!(p.len(), n);
        assert_eq!(bytes(&c), before);
        assert!(!c.lock().unwrap().forward.contains_key(&n));
        c.lock().unwrap().clear();
        assert_eq!(bytes(&c), 0);
    }
}
