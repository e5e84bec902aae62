//! Slip of the rolling elements: the random jitter of their positions that makes a real
//! bearing's fault impacts not quite periodic.
//!
//! Rolling elements do not roll ideally: they slip by 1–2 % (Randall & Antoni, "Rolling element
//! bearing diagnostics — a tutorial", MSSP 25 (2011) 485–520, §2.1), so the impacts of a
//! localized fault arrive with a random spacing around the kinematic period. The generators of
//! bearing signals model it as a jitter of each impact time (J. Antoni, R. B. Randall, "A
//! stochastic model for simulation and diagnostics of rolling element bearings with localized
//! faults", J. Vib. Acoust. 125 (2003) 282–289; M. Buzzoni, G. D'Elia, M. Cocconcelli, "A tool
//! for validating and benchmarking signal processing techniques applied to machine diagnosis",
//! MSSP 139 (2020) 106618). Here each pass k of element j over a defect is displaced by
//!
//! δ_{j,k} = (σ / √2) z_{j,k} × (mean spacing),  z_{j,k} ~ N(0, 1) clipped to ± 3,
//!
//! independently per pass, so the spacing between successive impacts has standard deviation σ of
//! the mean spacing (`jitter_fraction`). z comes from [`crate::random::standard_normal`] at
//! `(seed, stream, k)`: a pure function, so the same seed gives the same record on any thread.
//!
//! ```
//! use bearing_kinematics::Slip;
//!
//! let slip = Slip { jitter_fraction: 0.015, seed: 3 };
//! slip.validate()?;
//! let d = slip.offset(0, 17);
//! assert!(d.abs() <= 3.0 * 0.015 / 2f64.sqrt());
//! assert_eq!(d, slip.offset(0, 17));
//! assert_eq!(Slip::default().offset(0, 17), 0.0);
//! # Ok::<(), bearing_kinematics::SlipError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::random::standard_normal;
use crate::Num;

/// Largest accepted `jitter_fraction` (10 % of the spacing: three standard deviations stay
/// within a quarter of the spacing, so successive passes never swap).
pub const MAX_JITTER_FRACTION: f64 = 0.1;

/// Random slip of the rolling elements (see the module guide). Default: none.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Slip {
    /// σ, the standard deviation of the spacing between successive impacts as a fraction of the
    /// mean spacing (0 = no slip, the default; 0.01–0.02 is typical of real bearings).
    pub jitter_fraction: f64,
    /// Seed of the jitter (default 0).
    pub seed: u64,
}

/// An invalid [`Slip`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`slip.{field}`: {message}")]
pub struct SlipError {
    /// The field (`jitter_fraction`).
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl Slip {
    /// Checks 0 ≤ `jitter_fraction` ≤ [`MAX_JITTER_FRACTION`].
    pub fn validate(&self) -> Result<(), SlipError> {
        let f = self.jitter_fraction;
        if f.is_finite() && (0.0..=MAX_JITTER_FRACTION).contains(&f) {
            Ok(())
        } else {
            Err(SlipError {
                field: "jitter_fraction",
                message: format!(
                    "must lie in [0, {MAX_JITTER_FRACTION}] (a fraction, 0.01 for 1 %), got {}",
                    Num(f)
                ),
            })
        }
    }

    /// True when there is no slip (`jitter_fraction` = 0).
    #[must_use]
    pub fn is_none(&self) -> bool {
        self.jitter_fraction == 0.0
    }

    /// δ of pass `pass` on `stream` (one stream per element and defect), in units of the mean
    /// spacing: (σ/√2) z, z clipped to ± 3. Exactly 0 without slip.
    #[must_use]
    pub fn offset(&self, stream: u64, pass: i64) -> f64 {
        if self.is_none() {
            return 0.0;
        }
        let z = standard_normal(self.seed, stream, pass as u64).clamp(-3.0, 3.0);
        self.jitter_fraction * std::f64::consts::FRAC_1_SQRT_2 * z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spacing of successive passes, (k+1 + δ_{k+1}) − (k + δ_k), has mean 1 and standard
    /// deviation σ (within 3 % on 100 000 passes; the clipping at 3σ removes 0.3 % of the mass).
    #[test]
    fn spacing_has_the_stated_standard_deviation() {
        let slip = Slip {
            jitter_fraction: 0.02,
            seed: 11,
        };
        let n = 100_000i64;
        let (mut s, mut s2) = (0.0, 0.0);
        for k in 0..n {
            let d = 1.0 + slip.offset(5, k + 1) - slip.offset(5, k);
            s += d;
            s2 += d * d;
        }
        let mean = s / n as f64;
        let sd = (s2 / n as f64 - mean * mean).sqrt();
        assert!((mean - 1.0).abs() < 1e-3, "mean {mean}");
        assert!((sd / 0.02 - 1.0).abs() < 0.03, "sd {sd}");
    }

    #[test]
    fn out_of_range_fraction_is_refused_by_name() {
        for f in [-0.01, 0.2, f64::NAN] {
            let e = Slip {
                jitter_fraction: f,
                seed: 0,
            }
            .validate()
            .unwrap_err();
            assert!(e.to_string().starts_with("`slip.jitter_fraction`"), "{e}");
        }
    }
}
