//! The one place with intrinsics: the n = 3/2 chunk sums of [`super::BallSet::resultant`] with
//! AVX2, the four lanes of a chunk in one register — the same operations in the same order as
//! the portable [`super::Lanes`] path (separate multiplies and adds, no FMA), so the same bits.
//!
//! Kept because the compiler's vectorisation of the portable lanes is partial and fragile: on the
//! f_ce = 100 N dynamics case the portable path costs 58 % (Newmark) and 42 % (RK45) more
//! instructions (callgrind; see the crate README). The CPU is checked once per [`Avx2`] token
//! (`is_x86_feature_detected!`, itself cached by the standard library), and the token is the
//! only way to call the kernel, so [`Avx2::ball_sums`] is safe.

#![allow(unsafe_code)]

use super::LANES;

/// Proof that this CPU has AVX2: only [`Avx2::detect`] makes one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Avx2(());

impl Avx2 {
    /// `Some` if this CPU has AVX2.
    pub(super) fn detect() -> Option<Self> {
        std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
    }

    /// The five sums [Σ Q u_x, Σ Q u_y, Σ dQ u_x², Σ dQ u_x u_y, Σ dQ u_y²] (the last three 0
    /// without `TANGENT`) of the padded per-ball arrays, as in [`super::BallSet::resultant`].
    /// Inlined into callers compiled for AVX2 (the integrators' AVX2 loops); from any other
    /// caller one call to code compiled for AVX2.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn ball_sums<const TANGENT: bool>(
        self,
        bc: &[f64],
        bs: &[f64],
        ks: &[f64],
        gs: &[f64],
        [c0, s0]: [f64; 2],
        x: f64,
        y: f64,
    ) -> [f64; 5] {
        // SAFETY: an `Avx2` exists only when `is_x86_feature_detected!("avx2")` said so.
        unsafe { sums_avx2::<TANGENT>(bc, bs, ks, gs, c0, s0, x, y) }
    }
}

/// The kernel, compiled for AVX2 (the intrinsics become single instructions); inlined into
/// callers compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
#[inline]
unsafe fn sums_avx2<const TANGENT: bool>(
    bc: &[f64],
    bs: &[f64],
    ks: &[f64],
    gs: &[f64],
    c0: f64,
    s0: f64,
    xs: f64,
    ys: f64,
) -> [f64; 5] {
    // SAFETY: the caller guarantees AVX2 (see above).
    unsafe {
        use std::arch::x86_64::*;
        // Macros, not helper functions: they expand inside this unsafe block.
        macro_rules! load {
            // Lane l = v[j + l]: one `vmovupd` from a bounds-checked sub-slice of 4.
            ($v:expr, $j:expr) => {
                _mm256_loadu_pd($v[$j..$j + LANES].as_ptr())
            };
        }
        macro_rules! hsum {
            // (l0 + l1) + (l2 + l3), as in the portable path.
            ($v:expr) => {{
                let lo = _mm256_castpd256_pd128($v);
                let hi = _mm256_extractf128_pd::<1>($v);
                let s01 = _mm_add_sd(lo, _mm_unpackhi_pd(lo, lo));
                let s23 = _mm_add_sd(hi, _mm_unpackhi_pd(hi, hi));
                _mm_cvtsd_f64(_mm_add_pd(s01, s23))
            }};
        }
        let (c0v, s0v) = (_mm256_set1_pd(c0), _mm256_set1_pd(s0));
        let (xsv, ysv) = (_mm256_set1_pd(xs), _mm256_set1_pd(ys));
        let (zero, three_halves) = (_mm256_setzero_pd(), _mm256_set1_pd(1.5));
        let n = bc.len() / LANES * LANES;
        let (bc, bs, ks, gs) = (&bc[..n], &bs[..n], &ks[..n], &gs[..n]);
        // The terms of the four balls from j, as in the portable `chunk_terms`.
        macro_rules! terms {
            ($j:expr) => {{
                let j = $j;
                let (bc, bs, ks, gs) = (load!(bc, j), load!(bs, j), load!(ks, j), load!(gs, j));
                let c = _mm256_sub_pd(_mm256_mul_pd(bc, c0v), _mm256_mul_pd(bs, s0v));
                let sn = _mm256_add_pd(_mm256_mul_pd(bs, c0v), _mm256_mul_pd(bc, s0v));
                let p = _mm256_add_pd(_mm256_mul_pd(xsv, c), _mm256_mul_pd(ysv, sn));
                let d = _mm256_max_pd(_mm256_sub_pd(p, gs), zero);
                let r = _mm256_sqrt_pd(d);
                let q = _mm256_mul_pd(_mm256_mul_pd(ks, d), r);
                if TANGENT {
                    let dq = _mm256_mul_pd(three_halves, _mm256_mul_pd(ks, r));
                    let dqc = _mm256_mul_pd(dq, c);
                    [
                        _mm256_mul_pd(q, c),
                        _mm256_mul_pd(q, sn),
                        _mm256_mul_pd(dqc, c),
                        _mm256_mul_pd(dqc, sn),
                        _mm256_mul_pd(_mm256_mul_pd(dq, sn), sn),
                    ]
                } else {
                    [_mm256_mul_pd(q, c), _mm256_mul_pd(q, sn), zero, zero, zero]
                }
            }};
        }
        // Without the tangent only the two force sums are formed (the other three stay 0).
        let sums = if TANGENT { 5 } else { 2 };
        let mut acc = if n > 0 { terms!(0) } else { [zero; 5] };
        let mut j = LANES;
        while j < n {
            let t = terms!(j);
            for i in 0..sums {
                acc[i] = _mm256_add_pd(acc[i], t[i]);
            }
            j += LANES;
        }
        let mut out = [0.0; 5];
        for (o, a) in out.iter_mut().zip(&acc).take(sums) {
            *o = hsum!(*a);
        }
        out
    }
}
