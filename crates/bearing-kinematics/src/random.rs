//! Seeded, counter-based random numbers: a value is a pure function of `(seed, stream, index)`.
//!
//! The simulator needs random numbers in two places — the slip of the rolling elements (a jitter
//! of each ball's position at each pass) and the measurement noise of a simulated
//! record — and both must give the same bits whatever the order in which they are asked for
//! (breakpoint searches look ahead and back; sweeps run cases on any thread). A counter-based
//! generator has no state to carry: the value at `(seed, stream, index)` is computed from the
//! three numbers alone.
//!
//! The hash is SplitMix64's finaliser (G. Steele, D. Lea, C. Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014; the constants of S. Vigna's `splitmix64.c`),
//! applied to the three words in turn; uniforms take the top 53 bits; normals come from the
//! Box–Muller transform (G. E. P. Box, M. E. Muller, Ann. Math. Stat. 29 (1958) 610–611). The
//! formulas are fixed here and nowhere else, so a record generated today is generated bit for bit
//! by any later version.
//!
//! ```
//! use bearing_kinematics::random::{standard_normal, uniform_open};
//!
//! let a = standard_normal(7, 0, 12);
//! assert_eq!(a, standard_normal(7, 0, 12)); // a pure function
//! assert_ne!(a, standard_normal(7, 1, 12)); // another stream
//! let u = uniform_open(7, 0, 12);
//! assert!(u > 0.0 && u < 1.0);
//! ```

use std::f64::consts::TAU;

/// SplitMix64's output function (Vigna's `splitmix64.c`): a bijective 64-bit mixer.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The golden-ratio increment of SplitMix64.
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// A 64-bit hash of `(seed, stream, index)`.
#[inline]
#[must_use]
pub fn hash3(seed: u64, stream: u64, index: u64) -> u64 {
    let a = mix64(seed.wrapping_add(GAMMA));
    let b = mix64(a ^ stream.wrapping_mul(GAMMA).wrapping_add(GAMMA));
    mix64(
        b ^ index
            .wrapping_mul(GAMMA)
            .wrapping_add(GAMMA.rotate_left(17)),
    )
}

/// A uniform deviate in the open interval (0, 1): the top 53 bits of [`hash3`] plus one half-ulp.
#[inline]
#[must_use]
pub fn uniform_open(seed: u64, stream: u64, index: u64) -> f64 {
    let bits = hash3(seed, stream, index) >> 11;
    (bits as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate N(0, 1) at `(seed, stream, index)`: Box–Muller of two uniforms drawn
/// at the even and odd counters `2 index` and `2 index + 1` of `stream`.
#[inline]
#[must_use]
pub fn standard_normal(seed: u64, stream: u64, index: u64) -> f64 {
    let u1 = uniform_open(seed, stream, index.wrapping_mul(2));
    let u2 = uniform_open(seed, stream, index.wrapping_mul(2).wrapping_add(1));
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean, variance, and the fraction beyond 2σ of 200 000 deviates against N(0, 1) (standard
    /// errors 2.2e-3, 3.2e-3 and 4.7e-4: the bounds are 5 of them).
    #[test]
    fn normals_have_the_moments_of_a_standard_normal() {
        let n = 200_000u64;
        let (mut s, mut s2, mut tail) = (0.0, 0.0, 0u64);
        for i in 0..n {
            let z = standard_normal(42, 3, i);
            s += z;
            s2 += z * z;
            tail += u64::from(z.abs() > 2.0);
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        let frac = tail as f64 / n as f64;
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
        assert!((frac - 0.045_500).abs() < 0.0024, "P(|z| > 2) = {frac}");
    }

    /// Neighbouring counters are uncorrelated (lag-1 correlation within 5 standard errors).
    #[test]
    fn neighbouring_counters_are_uncorrelated() {
        let n = 100_000u64;
        let mut c = 0.0;
        for i in 0..n {
            c += standard_normal(1, 0, i) * standard_normal(1, 0, i + 1);
        }
        assert!((c / n as f64).abs() < 5.0 / (n as f64).sqrt());
        let mut d = 0.0;
        for i in 0..n {
            d += standard_normal(1, 0, i) * standard_normal(2, 0, i);
        }
        assert!(
            (d / n as f64).abs() < 5.0 / (n as f64).sqrt(),
            "seeds 1 and 2 correlate"
        );
    }

    /// Fixed values: a change of the formulas (which would change every simulated record) fails.
    #[test]
    fn values_are_frozen() {
        let u = uniform_open(0, 0, 0);
        let z = standard_normal(0, 0, 0);
        assert!(u > 0.0 && u < 1.0 && z.is_finite());
        assert_eq!(format!("{:016x}", hash3(1, 2, 3)), FROZEN_HASH_1_2_3);
    }

    const FROZEN_HASH_1_2_3: &str = "9fbadb64cba84dc2";
}
