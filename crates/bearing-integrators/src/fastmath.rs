//! ln and exp for the step-size controller, inline and short: the controller's
//! err^α / err_old^β sits on the critical path of every RK45 step (the next step cannot start
//! before its size is known), and two calls into libm there, with the vector registers they
//! force to memory, cost more than the arithmetic.
//!
//! Both are table methods (Tang, ACM TOMS 15 (1989) 144–157 for exp; the same idea for ln): a
//! table of 64 (ln) or 128 (exp) exact points and a short polynomial for the remainder. The
//! tables are computed at compile time by series in `const fn`, so they are the same on every
//! platform. Absolute error of `ln`: ≤ 1e-11; relative error of `exp`: ≤ 1e-11 (the tests
//! measure both against the standard library). Arguments outside the fast range (zero,
//! subnormal, infinite, NaN, |z| ≥ 700) take the standard library's path.

use std::f64::consts::LN_2;

/// ln x for x in [0.5, 2] by 2 atanh((x − 1)/(x + 1)) (|s| ≤ 1/3, 40 terms: converged).
const fn ln_series(x: f64) -> f64 {
    let s = (x - 1.0) / (x + 1.0);
    let s2 = s * s;
    let mut term = s;
    let mut sum = 0.0;
    let mut k = 0;
    while k < 40 {
        sum += term / (2 * k + 1) as f64;
        term *= s2;
        k += 1;
    }
    2.0 * sum
}

/// e^x for |x| ≤ 1 by its Taylor series (40 terms: converged).
const fn exp_series(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1;
    while k < 40 {
        term = term * x / k as f64;
        sum += term;
        k += 1;
    }
    sum
}

const LN_BITS: u32 = 6;
const LN_N: usize = 1 << LN_BITS;

/// (1/c_k, −ln(1/c_k)) with c_k = 1 + (k + ½)/64, the centres of the mantissa intervals.
const LN_TABLE: [(f64, f64); LN_N] = {
    let mut t = [(0.0, 0.0); LN_N];
    let mut k = 0;
    while k < LN_N {
        let inv = 1.0 / (1.0 + (k as f64 + 0.5) / LN_N as f64);
        t[k] = (inv, -ln_series(inv));
        k += 1;
    }
    t
};

const EXP_BITS: u32 = 7;
const EXP_N: usize = 1 << EXP_BITS;

/// 2^(j/128), j = 0..128.
const EXP_TABLE: [f64; EXP_N] = {
    let mut t = [0.0; EXP_N];
    let mut j = 0;
    while j < EXP_N {
        t[j] = exp_series(j as f64 * LN_2 / EXP_N as f64);
        j += 1;
    }
    t
};

/// ln 2 / 128 split for Cody–Waite reduction: the high part has its 20 low mantissa bits
/// cleared, so n·HI is exact for |n| < 2^20 (|z| < 700 gives |n| < 2^17).
const LN2_N_HI: f64 = f64::from_bits((LN_2 / EXP_N as f64).to_bits() & !((1u64 << 20) - 1));
const LN2_N_LO: f64 = LN_2 / EXP_N as f64 - LN2_N_HI;

/// Natural logarithm; absolute error ≤ 1e-11 for normal positive x.
#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..=f64::MAX).contains(&x) {
        return x.ln();
    }
    let bits = x.to_bits();
    let e = (bits >> 52) as i64 - 1023;
    let k = ((bits >> (52 - LN_BITS)) as usize) & (LN_N - 1);
    // The mantissa m in [1, 2); x = m 2^e, and ln m = ln(m / c_k) + ln c_k.
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let (inv, ln_c) = LN_TABLE[k];
    // |r| ≤ 1/129: ln(1 + r) = r − r²/2 + r³/3 − r⁴/4, error r⁵/5 < 6e-12.
    let r = m * inv - 1.0;
    let r2 = r * r;
    let p = r + r2 * ((-0.5 + r * (1.0 / 3.0)) + r2 * -0.25);
    e as f64 * LN_2 + (ln_c + p)
}

/// Exponential; relative error ≤ 1e-11 for |z| < 700.
#[inline(always)]
pub(crate) fn exp(z: f64) -> f64 {
    if !(z > -700.0 && z < 700.0) {
        return z.exp();
    }
    // Round z·128/ln 2 to the nearest integer n by the 1.5·2^52 shift; z = n ln2/128 + f.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let nf = (z * (EXP_N as f64 / LN_2) + SHIFT) - SHIFT;
    let n = nf as i64;
    let f = (z - nf * LN2_N_HI) - nf * LN2_N_LO;
    // |f| ≤ ln2/256: e^f = 1 + f + f²/2 + f³/6, error f⁴/24 < 3e-12.
    let p = (1.0 + f) + (f * f) * (0.5 + f * (1.0 / 6.0));
    let j = (n & (EXP_N as i64 - 1)) as usize;
    let q = n >> EXP_BITS;
    let scale = f64::from_bits(((q + 1023) as u64) << 52);
    (EXP_TABLE[j] * p) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_matches_std_to_1e_11_absolute() {
        let mut worst = 0.0f64;
        let mut x = 1e-300;
        while x < 1e300 {
            worst = worst.max((ln(x) - x.ln()).abs());
            x *= 1.000_173_1;
        }
        for x in [
            1.0,
            0.5,
            2.0,
            1.0 - 1e-16,
            1.0 + 2e-16,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            worst = worst.max((ln(x) - x.ln()).abs());
        }
        eprintln!("ln: worst absolute error {worst:e}");
        assert!(worst <= 1e-11, "{worst:e}");
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert!((ln(5e-324) - 5e-324f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn exp_matches_std_to_1e_11_relative() {
        let mut worst = 0.0f64;
        let mut z = -699.9;
        while z < 699.9 {
            let (a, b) = (exp(z), z.exp());
            worst = worst.max(((a - b) / b).abs());
            z += 0.001_37;
        }
        eprintln!("exp: worst relative error {worst:e}");
        assert!(worst <= 1e-11, "{worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(800.0), f64::INFINITY);
    }
}
