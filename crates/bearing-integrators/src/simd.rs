//! The one place that knows about CPU features: run-time detection, the copy of the
//! integration loops compiled for AVX2, and [`each`], the component-wise loop the compiler
//! vectorises.
//!
//! An integration loop is written once, as a [`Kernel`]; [`dispatch`] runs it either as compiled
//! for the baseline target or, on x86-64 CPUs with AVX2, as compiled with
//! `target_feature(enable = "avx2")`, where the compiler turns the loops over the components
//! (and whatever of the system's code is inlined into them) into 256-bit operations. Both copies
//! perform the same IEEE-754 operations in the same order (Rust never fuses a multiply and an
//! add into an FMA on its own, and the copy enables AVX2 only, not FMA), so the choice changes
//! the speed, never the bits; the tests of `newmark` and `rk45` check that on nonlinear problems.
//! The crate has no intrinsics: the one `unsafe` is the call of the AVX2 copy after the check.

use std::sync::OnceLock;

/// A loop to be run by [`dispatch`]. `run` must be `#[inline(always)]` so that its body is
/// compiled into each copy. The system, the observer and the
/// scratch are separate arguments (not fields of the kernel) so that the compiler knows they do
/// not overlap each other (a `&mut` argument is `noalias`, a `&mut` field is not), which lets it
/// keep the system's constants in registers and vectorise the loops over the scratch.
pub(crate) trait Kernel {
    /// The system being integrated.
    type System;
    /// What receives the samples.
    type Observer;
    /// What the loop returns.
    type Output;
    /// Runs the loop.
    fn run(
        self,
        system: &mut Self::System,
        observer: &mut Self::Observer,
        scratch: &mut [f64],
    ) -> Self::Output;
}

/// Whether this CPU has AVX2 (detected on the first call, then remembered).
#[inline]
pub(crate) fn avx2_available() -> bool {
    static AVX2: OnceLock<bool> = OnceLock::new();
    *AVX2.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// Runs `kernel` in the AVX2 copy when the CPU has AVX2, else in the portable copy.
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(
    kernel: K,
    system: &mut K::System,
    observer: &mut K::Observer,
    scratch: &mut [f64],
) -> K::Output {
    match run_in(true, kernel, system, observer, scratch) {
        Ok(out) => out,
        Err(kernel) => run_portable(kernel, system, observer, scratch),
    }
}

/// Runs `kernel` in the AVX2 copy if `avx2` (and the CPU has it), else in the portable copy;
/// hands the kernel back if AVX2 was asked for but is not available (the tests' entry point).
#[inline(always)]
pub(crate) fn run_in<K: Kernel>(
    avx2: bool,
    kernel: K,
    system: &mut K::System,
    observer: &mut K::Observer,
    scratch: &mut [f64],
) -> Result<K::Output, K> {
    if !avx2 {
        return Ok(run_portable(kernel, system, observer, scratch));
    }
    #[cfg(target_arch = "x86_64")]
    if avx2_available() {
        // SAFETY: the CPU has AVX2 (checked on the line above), the only precondition of
        // calling a function compiled with `target_feature(enable = "avx2")`.
        #[allow(unsafe_code)]
        return Ok(unsafe { run_avx2(kernel, system, observer, scratch) });
    }
    let _ = (system, observer, scratch);
    Err(kernel)
}

/// The portable copy (its own function, like the AVX2 one).
#[inline(never)]
fn run_portable<K: Kernel>(
    kernel: K,
    system: &mut K::System,
    observer: &mut K::Observer,
    scratch: &mut [f64],
) -> K::Output {
    kernel.run(system, observer, scratch)
}

/// The AVX2 copy.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn run_avx2<K: Kernel>(
    kernel: K,
    system: &mut K::System,
    observer: &mut K::Observer,
    scratch: &mut [f64],
) -> K::Output {
    kernel.run(system, observer, scratch)
}

/// `outs[p][i] = f(ins[0][i], …, ins[M−1][i])[p]` for every component i < `outs[0].len()`.
///
/// With `N > 0` (the dimension as a constant) the inputs are first copied into local arrays
/// and the results stored after all are computed: every load then precedes every store, so the
/// compiler may turn the N lanes into vector operations without proving that the outputs
/// (carved out of one scratch buffer, with pointers swapped from step to step) overlap none of
/// the inputs; in the AVX2 copy four lanes become one 256-bit operation. With `N = 0` it is the
/// plain loop. The same operations on each component either way, so the same bits.
#[inline(always)]
pub(crate) fn each<const N: usize, const M: usize, const P: usize>(
    ins: [&[f64]; M],
    outs: [&mut [f64]; P],
    f: impl Fn([f64; M]) -> [f64; P],
) {
    if N > 0 {
        let x: [[f64; N]; M] = ins.map(|v| {
            let mut a = [0.0; N];
            a.copy_from_slice(&v[..N]);
            a
        });
        let mut y = [[0.0; N]; P];
        for i in 0..N {
            let r = f(x.map(|v| v[i]));
            for p in 0..P {
                y[p][i] = r[p];
            }
        }
        for (out, y) in outs.into_iter().zip(y) {
            out[..N].copy_from_slice(&y);
        }
    } else {
        let n = outs.first().map_or(0, |v| v.len());
        let ins = ins.map(|v| &v[..n]);
        let outs = outs.map(|v| &mut v[..n]);
        for i in 0..n {
            let r = f(ins.map(|v| v[i]));
            for p in 0..P {
                outs[p][i] = r[p];
            }
        }
    }
}
