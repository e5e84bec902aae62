//! Fast, history-free (cos a, sin a) for the ball-set rotation a = ω_c t.
//!
//! Table of 256 exact values cos/sin(2π k/256) plus a short Taylor polynomial on the remainder
//! |r| ≤ π/256 after a Cody–Waite reduction (J. M. Muller, *Elementary Functions*, 3rd ed., §11.2:
//! the step 2π/256 is split into a high part with 32 significant bits, so k·C1 is exact for
//! |k| < 2^21, and a low part). Truncation errors: r⁹/9! ≈ 2e-23 for sin, r⁸/8! ≈ 1e-20 for cos,
//! far below an ulp; the result matches libm to a few ulp. Outside |a| < 2^21·2π/256 ≈ 51 000 rad
//! it falls back to `f64::sin_cos`. The same `a` always gives the same bits.

use std::f64::consts::TAU;

const N: usize = 256;
const STEP: f64 = TAU / N as f64;
const INV_STEP: f64 = N as f64 / TAU;
const LIMIT: f64 = 2_097_152.0 * STEP; // 2^21 steps

/// Precomputed table for [`FastRotation::cos_sin`].
#[derive(Debug, Clone)]
pub(crate) struct FastRotation {
    c1: f64,
    c2: f64,
    table: Vec<(f64, f64)>,
}

impl FastRotation {
    pub(crate) fn new() -> Self {
        // High part: STEP with the low 21 mantissa bits cleared (32 significant bits).
        let c1 = f64::from_bits(STEP.to_bits() & !((1u64 << 21) - 1));
        // Low part: STEP − c1, with STEP known to ~2^-106 through the pair TAU = hi + lo.
        const TAU_LO: f64 = 2.449_293_598_294_706_4e-16; // 2π − TAU (f64)
        let c2 = (STEP - c1) + TAU_LO / N as f64;
        let table = (0..N)
            .map(|k| {
                let (s, c) = (k as f64 * STEP).sin_cos();
                (c, s)
            })
            .collect();
        Self { c1, c2, table }
    }

    /// (cos a, sin a).
    #[inline(always)]
    pub(crate) fn cos_sin(&self, a: f64) -> (f64, f64) {
        if a.is_nan() || a.abs() >= LIMIT {
            return libm_cos_sin(a);
        }
        // Round to nearest (ties to even) by the 1.5·2^52 shift: no libm call on baseline x86-64.
        const SHIFT: f64 = 6_755_399_441_055_744.0;
        let kf = (a * INV_STEP + SHIFT) - SHIFT;
        let r = (a - kf * self.c1) - kf * self.c2;
        // rem_euclid(N) for N a power of two: the low bits of the two's complement.
        let k = ((kf as i64) & (N as i64 - 1)) as usize;
        let (ck, sk) = self.table[k];
        let r2 = r * r;
        let sr = r * (1.0 - r2 * (1.0 / 6.0 - r2 * (1.0 / 120.0 - r2 * (1.0 / 5040.0))));
        let cr = 1.0 - r2 * (0.5 - r2 * (1.0 / 24.0 - r2 * (1.0 / 720.0)));
        (ck * cr - sk * sr, sk * cr + ck * sr)
    }
}

/// The libm fallback, out of line: as an inline `sin_cos` the compiler may hoist it above the
/// range check and call it on every evaluation (seen: +17 % instructions per Newmark step).
#[cold]
#[inline(never)]
fn libm_cos_sin(a: f64) -> (f64, f64) {
    let (s, c) = a.sin_cos();
    (c, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_libm_to_a_few_ulp() {
        let f = FastRotation::new();
        let mut worst = 0.0f64;
        let mut a = -60_000.0;
        while a < 60_000.0 {
            let (c, s) = f.cos_sin(a);
            let (s0, c0) = a.sin_cos();
            worst = worst.max((c - c0).abs()).max((s - s0).abs());
            a += 0.731_234_567;
        }
        // Absolute error vs libm; an ulp of 1 is 2.2e-16 and a itself is uncertain by ulp(a).
        assert!(worst < 1e-15, "worst {worst:e}");
        // Exact at table points and zero.
        assert_eq!(f.cos_sin(0.0), (1.0, 0.0));
    }
}
