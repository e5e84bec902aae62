//! Hertzian contact law of a rolling element and its load-deflection factor.
//!
//! # Guide
//!
//! * [`HertzContact`] is the contact law Q = K δ^n H(δ) with δ = approach − clearance
//!   (model.md §3): [`HertzContact::force_and_stiffness`] returns Q and the tangent dQ/dδ,
//!   allocation-free, with a fast path for balls (n = 3/2).
//! * [`load_deflection_factor`] computes K of a ball bearing from its [`Geometry`], the raceway
//!   [`Conformity`] and the [`Material`] by Hertz theory, either exactly ([`HertzMethod::Exact`]:
//!   ellipticity from the transcendental Hertz equation, complete elliptic integrals by the
//!   arithmetic–geometric mean) or with the Brewe–Hamrock (1977) closed forms
//!   ([`HertzMethod::BreweHamrock`]). The inner and outer contacts act in series.
//! * [`point_contact`] is the same theory for any two bodies given their effective radii.
//! * [`BallSet`] (module [`resultant`]) is the batched kernel of a ball set on a ring: the
//!   resultant Σ Q_j u_j of N ball contacts, its tangent, the per-ball forces and the stored
//!   energy, written once over fixed-width lanes the compiler vectorises. [`contact_law`] is
//!   the one place Q = K δ^n and dQ/dδ are written.
//!
//! # Formulas
//!
//! For two bodies with effective radii R_x ≤ R_y (1/R_x, 1/R_y: sums of the principal
//! curvatures of both bodies in the two principal planes), 1/R = 1/R_x + 1/R_y, and
//! E' = 2 E* with 1/E* = (1 − ν_1²)/E_1 + (1 − ν_2²)/E_2 (Harris & Kotzalas, *Essential Concepts
//! of Bearing Technology*, 5th ed., 2007, ch. 6; Hamrock & Dowson, *Ball Bearing Lubrication*,
//! 1981, ch. 3):
//!
//! * curvature difference F(ρ) = (1/R_x − 1/R_y) / (1/R_x + 1/R_y);
//! * ellipticity κ = a/b ≥ 1 solves F(ρ) = [(κ² + 1) 𝓔(m) − 2 𝒦(m)] / [(κ² − 1) 𝓔(m)],
//!   m = 1 − 1/κ², with 𝒦, 𝓔 the complete elliptic integrals of the first and second kind;
//! * approach δ = 𝒦 [ (9 / (2 𝓔 R)) (Q / (π κ E'))² ]^{1/3}, hence Q = K δ^{3/2} with
//!   K = π κ E' √(2 𝓔 R / 9) / 𝒦^{3/2}.
//!
//! For a circle (κ = 1, 𝒦 = 𝓔 = π/2) this is K = (4/3) E* √R (Hertz). For a ball (diameter D_b,
//! γ = D_b cos α / D, conformity f = r_groove / D_b): inner contact R_x = D_b (1 − γ)/2, outer
//! contact R_x = D_b (1 + γ)/2, both R_y = f D_b / (2f − 1). Inner and outer contacts carry
//! the same load and their approaches add: K = [K_i^{−2/3} + K_o^{−2/3}]^{−3/2} (Harris & Kotzalas).
//!
//! # The paper's bearing
//!
//! For the MB-ER-16K geometry ([`Geometry::paper_mb_er_16k`]), conformities 0.52 / 0.52 and
//! [`Material::bearing_steel`] (E = 207.5 GPa, ν = 0.3) this crate gives
//!
//! | method | K_inner (N/m^1.5) | K_outer (N/m^1.5) | K total (N/m^1.5) |
//! |---|---|---|---|
//! | exact | 2.5516e10 | 2.7028e10 | 9.2821e9 |
//! | Brewe–Hamrock | 2.5939e10 | 2.7188e10 | 9.3873e9 |
//!
//! against the paper's K = 9.39e9 N/m^1.5 (Table 1, which gives neither conformities nor
//! material). The Brewe–Hamrock value matches the paper's to 3 digits (−0.03 %); the exact
//! solution is 1.15 % lower. K is far more sensitive to the (unpublished) conformity than to
//! the method: with the exact method, f = 0.51 gives 1.188e10, 0.53 gives 8.09e9 N/m^1.5
//! (+28 % / −13 %), and E = 208 GPa instead of 207.5 GPa gives 9.304e9. The test
//! `paper_bearing_load_deflection_factor` pins these numbers.
//!
//! # Example
//!
//! ```
//! use bearing_contact::{HertzContact, ContactExponent};
//!
//! let contact = HertzContact::ball(9.39e9)?;
//! assert_eq!(contact.exponent(), ContactExponent::BALL);
//! let (q, k) = contact.force_and_stiffness(1.0e-6); // 1 µm approach
//! assert!((q - 9.39e9 * 1.0e-9).abs() < 1e-9);      // K δ^1.5 = 9.39 N
//! assert!((k - 1.5 * 9.39e9 * 1.0e-3).abs() < 1e-3); // 1.5 K δ^0.5
//! assert_eq!(contact.force_and_stiffness(-1.0e-6), (0.0, 0.0));
//! # Ok::<(), bearing_contact::ContactError>(())
//! ```
#![warn(missing_docs)]

pub mod resultant;

pub use resultant::{contact_law, BallSet, Resultant};

use bearing_kinematics::Geometry;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Error for invalid contact parameters or an unsolvable Hertz problem. Names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// A parameter has a value outside its admissible range.
    #[error("{field} = {value} {reason}")]
    Invalid {
        /// Name of the parameter.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
}

impl ContactError {
    /// Name of the parameter the error is about.
    pub fn field(&self) -> &'static str {
        match self {
            ContactError::Invalid { field, .. } => field,
        }
    }
}

fn invalid(field: &'static str, value: f64, reason: &'static str) -> ContactError {
    ContactError::Invalid {
        field,
        value,
        reason,
    }
}

fn positive_finite(field: &'static str, value: f64) -> Result<f64, ContactError> {
    if !value.is_finite() {
        Err(invalid(field, value, "must be finite"))
    } else if value <= 0.0 {
        Err(invalid(field, value, "must be positive"))
    } else {
        Ok(value)
    }
}

/// Load-deflection exponents n of Q = K δ^n.
#[derive(Debug, Clone, Copy)]
pub struct ContactExponent;

impl ContactExponent {
    /// Point contact (ball): n = 3/2 (Hertz).
    pub const BALL: f64 = 1.5;
    /// Line contact (roller): n = 10/9 (Palmgren; Harris & Kotzalas).
    pub const ROLLER: f64 = 10.0 / 9.0;
}

/// Serde form of [`HertzContact`] (validated on conversion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HertzContactSpec {
    /// Load-deflection factor K, N/m^n.
    pub load_deflection_factor: f64,
    /// Exponent n (default 1.5).
    #[serde(default = "default_exponent")]
    pub exponent: f64,
    /// Clearance subtracted from the approach, m (default 0).
    #[serde(default)]
    pub clearance_m: f64,
}

fn default_exponent() -> f64 {
    ContactExponent::BALL
}

/// Hertzian contact law Q = K δ^n H(δ), δ = approach − clearance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HertzContactSpec", into = "HertzContactSpec")]
pub struct HertzContact {
    load_deflection_factor: f64,
    exponent: f64,
    clearance_m: f64,
}

impl TryFrom<HertzContactSpec> for HertzContact {
    type Error = ContactError;
    fn try_from(s: HertzContactSpec) -> Result<HertzContact, ContactError> {
        HertzContact::new(s.load_deflection_factor, s.exponent, s.clearance_m)
    }
}

impl From<HertzContact> for HertzContactSpec {
    fn from(c: HertzContact) -> HertzContactSpec {
        HertzContactSpec {
            load_deflection_factor: c.load_deflection_factor,
            exponent: c.exponent,
            clearance_m: c.clearance_m,
        }
    }
}

impl HertzContact {
    /// General contact law.
    ///
    /// # Errors
    /// [`ContactError::Invalid`] naming `load_deflection_factor` (must be positive, finite),
    /// `exponent` (finite, ≥ 1) or `clearance_m` (finite, ≥ 0).
    pub fn new(
        load_deflection_factor: f64,
        exponent: f64,
        clearance_m: f64,
    ) -> Result<HertzContact, ContactError> {
        positive_finite("load_deflection_factor", load_deflection_factor)?;
        if !exponent.is_finite() {
            return Err(invalid("exponent", exponent, "must be finite"));
        }
        if exponent < 1.0 {
            return Err(invalid("exponent", exponent, "must be at least 1"));
        }
        if !clearance_m.is_finite() {
            return Err(invalid("clearance_m", clearance_m, "must be finite"));
        }
        if clearance_m < 0.0 {
            return Err(invalid("clearance_m", clearance_m, "must not be negative"));
        }
        Ok(HertzContact {
            load_deflection_factor,
            exponent,
            clearance_m,
        })
    }

    /// Ball contact: n = 3/2, no clearance.
    ///
    /// # Errors
    /// As [`HertzContact::new`].
    pub fn ball(load_deflection_factor: f64) -> Result<HertzContact, ContactError> {
        Self::new(load_deflection_factor, ContactExponent::BALL, 0.0)
    }

    /// Roller (line) contact: n = 10/9, no clearance.
    ///
    /// # Errors
    /// As [`HertzContact::new`].
    pub fn roller(load_deflection_factor: f64) -> Result<HertzContact, ContactError> {
        Self::new(load_deflection_factor, ContactExponent::ROLLER, 0.0)
    }

    /// The same law with another clearance.
    ///
    /// # Errors
    /// As [`HertzContact::new`] for `clearance_m`.
    pub fn with_clearance(self, clearance_m: f64) -> Result<HertzContact, ContactError> {
        Self::new(self.load_deflection_factor, self.exponent, clearance_m)
    }

    /// Load-deflection factor K, N/m^n.
    pub fn load_deflection_factor(&self) -> f64 {
        self.load_deflection_factor
    }

    /// Exponent n.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// Clearance, m.
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// Contact force Q = K δ^n H(δ), N, with δ = approach − clearance.
    #[inline]
    pub fn force(&self, approach_m: f64) -> f64 {
        self.force_and_stiffness(approach_m).0
    }

    /// Contact force Q = K δ^n H(δ) (N) and tangent stiffness dQ/dδ = n K δ^{n−1} H(δ) (N/m),
    /// δ = approach − clearance. Both are 0 for δ ≤ 0; a NaN approach gives NaN.
    #[inline]
    pub fn force_and_stiffness(&self, approach_m: f64) -> (f64, f64) {
        let delta = approach_m - self.clearance_m;
        if delta <= 0.0 {
            return (0.0, 0.0);
        }
        contact_law(self.load_deflection_factor, self.exponent, delta)
    }
}

/// Isotropic elastic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub elastic_modulus_pa: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
}

impl Material {
    /// Through-hardened bearing steel (AISI 52100): E = 207.5 GPa, ν = 0.3, the values behind
    /// the steel-on-steel coefficients of Harris & Kotzalas (Essential Concepts, ch. 6:
    /// E = 2.075e5 N/mm², ξ = 0.3).
    pub fn bearing_steel() -> Material {
        Material {
            elastic_modulus_pa: 207.5e9,
            poisson_ratio: 0.3,
        }
    }

    fn validate(&self) -> Result<(), ContactError> {
        positive_finite("elastic_modulus_pa", self.elastic_modulus_pa)?;
        let nu = self.poisson_ratio;
        if !nu.is_finite() || !(-1.0..0.5).contains(&nu) {
            return Err(invalid("poisson_ratio", nu, "must lie in [-1, 0.5)"));
        }
        Ok(())
    }

    /// (1 − ν²) / E, 1/Pa.
    fn compliance(&self) -> f64 {
        (1.0 - self.poisson_ratio * self.poisson_ratio) / self.elastic_modulus_pa
    }
}

/// Effective contact modulus E* of two bodies: 1/E* = (1 − ν_a²)/E_a + (1 − ν_b²)/E_b, Pa.
///
/// # Errors
/// [`ContactError::Invalid`] for E ≤ 0, non-finite values or ν outside [−1, 0.5).
pub fn effective_modulus_pa(a: &Material, b: &Material) -> Result<f64, ContactError> {
    a.validate()?;
    b.validate()?;
    Ok(1.0 / (a.compliance() + b.compliance()))
}

/// Raceway groove conformities f = r_groove / D_b (> 0.5; typically 0.52).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conformity {
    /// Inner-race conformity f_i.
    pub inner: f64,
    /// Outer-race conformity f_o.
    pub outer: f64,
}

impl Conformity {
    /// f_i = f_o = 0.52, a typical deep-groove value (Harris & Kotzalas).
    pub fn typical() -> Conformity {
        Conformity {
            inner: 0.52,
            outer: 0.52,
        }
    }
}

/// How the Hertz point-contact problem is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum HertzMethod {
    /// Ellipticity from the transcendental Hertz equation, elliptic integrals by the AGM.
    Exact,
    /// Closed forms of Brewe & Hamrock, "Simplified solution for elliptical-contact deformation
    /// between two elastic solids", J. Lubr. Technol. 99(4), 485–487, 1977:
    /// κ ≈ 1.0339 (R_y/R_x)^0.636, 𝓔 ≈ 1.0003 + 0.5968 R_x/R_y, 𝒦 ≈ 1.5277 + 0.6023 ln(R_y/R_x).
    /// Measured against [`HertzMethod::Exact`] (test `brewe_hamrock_against_exact`): for
    /// 1 ≤ R_y/R_x ≤ 40 κ within 3.4 %, 𝒦 2.8 %, 𝓔 1.7 %, K within 8.7 % (worst for the circle)
    /// and 2.3 % for 2.5 ≤ R_y/R_x ≤ 40; beyond 40 the κ fit drifts (6.3 % at 100).
    BreweHamrock,
}

/// Result of a Hertz point-contact calculation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointContact {
    /// Load-deflection factor K of Q = K δ^{3/2}, N/m^1.5.
    pub load_deflection_n_per_m15: f64,
    /// Ellipticity κ = a/b ≥ 1 (semi-axis across / along the smaller effective radius).
    pub ellipticity: f64,
    /// Complete elliptic integral of the first kind 𝒦 used.
    pub elliptic_k: f64,
    /// Complete elliptic integral of the second kind 𝓔 used.
    pub elliptic_e: f64,
    /// Curvature sum Σρ = 1/R_x + 1/R_y, 1/m.
    pub curvature_sum_per_m: f64,
    /// Curvature difference F(ρ) = (1/R_x − 1/R_y)/Σρ, in [0, 1).
    pub curvature_difference: f64,
}

/// Load-deflection factors of a ball bearing's contacts, N/m^1.5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoadDeflection {
    /// Ball–inner race contact K_i.
    pub inner_n_per_m15: f64,
    /// Ball–outer race contact K_o.
    pub outer_n_per_m15: f64,
    /// Both contacts in series, K = [K_i^{−2/3} + K_o^{−2/3}]^{−3/2}: the K of Q = K δ^{3/2}
    /// with δ the total radial approach of the races at the ball.
    pub total_n_per_m15: f64,
}

/// Complete elliptic integrals (𝒦(m), 𝓔(m)) of parameter m = k² ∈ [0, 1), by the
/// arithmetic–geometric mean (Abramowitz & Stegun 17.6): 𝒦 = π / (2 a_∞),
/// 𝓔 = 𝒦 (1 − Σ_{n≥0} 2^{n−1} c_n²). Converges quadratically to machine precision.
///
/// # Errors
/// [`ContactError::Invalid`] naming `m` if m is not in [0, 1).
pub fn complete_elliptic_integrals(m: f64) -> Result<(f64, f64), ContactError> {
    if !m.is_finite() || !(0.0..1.0).contains(&m) {
        return Err(invalid("m", m, "must lie in [0, 1)"));
    }
    Ok(agm_elliptic(m))
}

fn agm_elliptic(m: f64) -> (f64, f64) {
    let mut a = 1.0_f64;
    let mut b = (1.0 - m).sqrt();
    // c_n² = a_n² − b_n²; the recurrence c_{n+1} = c_n² / (4 a_{n+1}) avoids the cancellation
    // of (a_n − b_n)/2 once a_n ≈ b_n.
    let mut c = m.sqrt();
    let mut sum = 0.5 * m;
    let mut weight = 0.5;
    for _ in 0..64 {
        if c <= f64::EPSILON * a {
            break;
        }
        let a_next = 0.5 * (a + b);
        c = c * c / (4.0 * a_next);
        b = (a * b).sqrt();
        a = a_next;
        weight *= 2.0;
        sum += weight * c * c;
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Hertz's curvature-difference function F(κ) = [(κ² + 1) 𝓔 − 2 𝒦]/[(κ² − 1) 𝓔], m = 1 − 1/κ².
fn curvature_difference_of(kappa: f64) -> f64 {
    let k2 = kappa * kappa;
    let m = 1.0 - 1.0 / k2;
    let (kk, ee) = agm_elliptic(m);
    ((k2 + 1.0) * ee - 2.0 * kk) / ((k2 - 1.0) * ee)
}

/// Largest ellipticity the exact solver searches (F(ρ) ≈ 1 − 2e-11 there).
const KAPPA_MAX: f64 = 1.0e5;

/// Ellipticity κ ≥ 1 that solves Hertz's equation F(κ) = `curvature_difference`, by bisection
/// on ln κ (F is increasing in κ) to machine precision.
///
/// # Errors
/// [`ContactError::Invalid`] naming `curvature_difference` if it is not in [0, F(1e5)].
pub fn ellipticity_from_curvature_difference(
    curvature_difference: f64,
) -> Result<f64, ContactError> {
    let f = curvature_difference;
    if !f.is_finite() || !(0.0..1.0).contains(&f) {
        return Err(invalid("curvature_difference", f, "must lie in [0, 1)"));
    }
    if f == 0.0 {
        return Ok(1.0);
    }
    if f > curvature_difference_of(KAPPA_MAX) {
        return Err(invalid(
            "curvature_difference",
            f,
            "is too close to 1 (ellipticity above 1e5)",
        ));
    }
    let (mut lo, mut hi) = (0.0_f64, KAPPA_MAX.ln());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if curvature_difference_of(mid.exp()) < f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}

/// Hertz point contact of two bodies with effective radii `rx_m`, `ry_m` (1/R = sum of both
/// bodies' principal curvatures in that plane; order does not matter) and effective modulus
/// `effective_modulus_pa` = E* (see [`effective_modulus_pa`]).
///
/// # Errors
/// [`ContactError::Invalid`] for non-positive or non-finite inputs or an ellipticity above 1e5.
pub fn point_contact(
    rx_m: f64,
    ry_m: f64,
    effective_modulus_pa: f64,
    method: HertzMethod,
) -> Result<PointContact, ContactError> {
    positive_finite("rx_m", rx_m)?;
    positive_finite("ry_m", ry_m)?;
    positive_finite("effective_modulus_pa", effective_modulus_pa)?;
    let (rx, ry) = if rx_m <= ry_m {
        (rx_m, ry_m)
    } else {
        (ry_m, rx_m)
    };
    let sum = 1.0 / rx + 1.0 / ry;
    let diff = (1.0 / rx - 1.0 / ry) / sum;
    let (kappa, kk, ee) = match method {
        HertzMethod::Exact => {
            let kappa = ellipticity_from_curvature_difference(diff)?;
            let (kk, ee) = agm_elliptic(1.0 - 1.0 / (kappa * kappa));
            (kappa, kk, ee)
        }
        HertzMethod::BreweHamrock => {
            let ratio = ry / rx;
            (
                1.0339 * ratio.powf(0.636),
                1.5277 + 0.6023 * ratio.ln(),
                1.0003 + 0.5968 / ratio,
            )
        }
    };
    let r = 1.0 / sum;
    let e_prime = 2.0 * effective_modulus_pa;
    let k = PI * kappa * e_prime * (2.0 * ee * r / 9.0).sqrt() / kk.powf(1.5);
    Ok(PointContact {
        load_deflection_n_per_m15: k,
        ellipticity: kappa,
        elliptic_k: kk,
        elliptic_e: ee,
        curvature_sum_per_m: sum,
        curvature_difference: diff,
    })
}

/// Two contacts in series carrying the same load, each Q = K_j δ_j^n: the combined factor
/// K = [K_1^{−1/n} + K_2^{−1/n}]^{−n} (n = 3/2: Harris & Kotzalas).
#[inline]
pub fn series_load_deflection(k1: f64, k2: f64, exponent: f64) -> f64 {
    let p = -1.0 / exponent;
    (k1.powf(p) + k2.powf(p)).powf(-exponent)
}

/// Load-deflection factors of the ball–inner race and ball–outer race contacts of a ball
/// bearing and their series combination, by Hertz theory (see the crate docs for the formulas).
///
/// # Errors
/// [`ContactError::Invalid`] naming `conformity.inner` / `conformity.outer` (must be finite
/// and > 0.5), `elastic_modulus_pa` or `poisson_ratio`.
pub fn load_deflection_factor(
    geometry: &Geometry,
    conformity: Conformity,
    material: Material,
    method: HertzMethod,
) -> Result<LoadDeflection, ContactError> {
    for (field, f) in [
        ("conformity.inner", conformity.inner),
        ("conformity.outer", conformity.outer),
    ] {
        if !f.is_finite() || f <= 0.5 {
            return Err(invalid(field, f, "must be finite and greater than 0.5"));
        }
    }
    let e_star = effective_modulus_pa(&material, &material)?;
    let db = geometry.ball_diameter_m();
    let g = geometry.gamma();
    let transverse = |f: f64| f * db / (2.0 * f - 1.0);
    let inner = point_contact(
        0.5 * db * (1.0 - g),
        transverse(conformity.inner),
        e_star,
        method,
    )?;
    let outer = point_contact(
        0.5 * db * (1.0 + g),
        transverse(conformity.outer),
        e_star,
        method,
    )?;
    let ki = inner.load_deflection_n_per_m15;
    let ko = outer.load_deflection_n_per_m15;
    Ok(LoadDeflection {
        inner_n_per_m15: ki,
        outer_n_per_m15: ko,
        total_n_per_m15: series_load_deflection(ki, ko, ContactExponent::BALL),
    })
}

/// Version of this crate (`bearing-contact`), e.g. for provenance records and `bearing --version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
