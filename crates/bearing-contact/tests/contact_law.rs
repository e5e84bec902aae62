//! The contact law Q = K δ^n H(δ): tangent, clearance, exponents, validation and serde.

use bearing_contact::{ContactExponent, HertzContact};
use proptest::prelude::*;

proptest! {
    /// dQ/dδ equals a central finite difference (error O(h²)).
    #[test]
    fn tangent_matches_central_difference(k in 1e8f64..1e11, eps in 0.0f64..1e-5, d in 1e-8f64..1e-4, roller in any::<bool>()) {
        let n = if roller { ContactExponent::ROLLER } else { ContactExponent::BALL };
        let c = HertzContact::new(k, n, eps).unwrap();
        let x = eps + d;
        let h = 1e-4 * d;
        let (q, dq) = c.force_and_stiffness(x);
        let fd = (c.force(x + h) - c.force(x - h)) / (2.0 * h);
        prop_assert!(((dq - fd) / dq).abs() < 1e-6, "tangent {dq} vs FD {fd}");
        prop_assert!((q - k * d.powf(n)).abs() <= 1e-12 * q, "Q {q} vs {}", k * d.powf(n));
    }

    #[test]
    fn no_force_at_or_below_clearance(k in 1e8f64..1e11, eps in 0.0f64..1e-5, below in 0.0f64..1e-3) {
        let c = HertzContact::new(k, ContactExponent::BALL, eps).unwrap();
        prop_assert_eq!(c.force_and_stiffness(eps - below), (0.0, 0.0));
    }

    /// The n = 3/2 fast path agrees with the general power law.
    #[test]
    fn ball_fast_path_equals_general_power(k in 1e8f64..1e11, d in 1e-9f64..1e-3) {
        let (q, dq) = HertzContact::ball(k).unwrap().force_and_stiffness(d);
        let n = 1.5f64;
        prop_assert!((q - k * d.powf(n)).abs() <= 4.0 * f64::EPSILON * q);
        prop_assert!((dq - n * k * d.powf(n - 1.0)).abs() <= 4.0 * f64::EPSILON * dq);
    }
}

#[test]
fn roller_exponent_and_scaling() {
    let c = HertzContact::roller(2.0e9).unwrap();
    assert_eq!(c.exponent(), 10.0 / 9.0);
    // Q(2δ)/Q(δ) = 2^n.
    let (q1, _) = c.force_and_stiffness(1e-6);
    let (q2, _) = c.force_and_stiffness(2e-6);
    assert!((q2 / q1 - 2f64.powf(10.0 / 9.0)).abs() < 1e-12);
    // Linear law n = 1: a spring of stiffness K.
    let lin = HertzContact::new(3.0e7, 1.0, 1e-6).unwrap();
    let (q, k) = lin.force_and_stiffness(3e-6);
    assert!(
        (q - 3.0e7 * 2e-6).abs() < 1e-12 * q && k == 3.0e7,
        "{q} {k}"
    );
    assert!(HertzContact::ball(1e10)
        .unwrap()
        .force_and_stiffness(f64::NAN)
        .0
        .is_nan());
}

#[test]
fn clearance_shifts_the_law() {
    let c = HertzContact::ball(9.39e9)
        .unwrap()
        .with_clearance(5e-6)
        .unwrap();
    assert_eq!(c.clearance_m(), 5e-6);
    assert_eq!(c.force_and_stiffness(5e-6), (0.0, 0.0));
    let (q, k) = c.force_and_stiffness(6e-6);
    let d = 6e-6 - 5e-6;
    assert!((q - 9.39e9 * d * f64::sqrt(d)).abs() < 1e-9 * q);
    assert!((k - 1.5 * 9.39e9 * f64::sqrt(d)).abs() < 1e-9 * k);
}

#[test]
fn invalid_parameters_name_the_field() {
    for (r, field) in [
        (HertzContact::ball(0.0), "load_deflection_factor"),
        (HertzContact::ball(f64::NAN), "load_deflection_factor"),
        (HertzContact::ball(-1.0), "load_deflection_factor"),
        (HertzContact::new(1e9, 0.9, 0.0), "exponent"),
        (HertzContact::new(1e9, f64::INFINITY, 0.0), "exponent"),
        (HertzContact::new(1e9, 1.5, -1e-9), "clearance_m"),
        (HertzContact::new(1e9, 1.5, f64::NAN), "clearance_m"),
    ] {
        let err = r.unwrap_err();
        assert_eq!(err.field(), field, "{err}");
        assert!(err.to_string().starts_with(field));
    }
    assert_eq!(
        HertzContact::ball(0.0).unwrap_err().to_string(),
        "load_deflection_factor = 0 must be positive"
    );
}

/// Deserialises a HertzContact from (field, value) pairs (serde's value deserialiser; no
/// format crate needed).
fn from_pairs(pairs: &[(&'static str, f64)]) -> Result<HertzContact, serde::de::value::Error> {
    use serde::de::{value::MapDeserializer, Deserialize};
    HertzContact::deserialize(MapDeserializer::new(pairs.iter().copied()))
}

#[test]
fn serde_defaults_and_validation() {
    let c = from_pairs(&[
        ("load_deflection_factor", 9.39e9),
        ("exponent", 1.5),
        ("clearance_m", 2e-6),
    ])
    .unwrap();
    assert_eq!(c, HertzContact::new(9.39e9, 1.5, 2e-6).unwrap());
    let defaults = from_pairs(&[("load_deflection_factor", 9.39e9)]).unwrap();
    assert_eq!(defaults, HertzContact::ball(9.39e9).unwrap());
    let err = from_pairs(&[("load_deflection_factor", 9.39e9), ("clearance_m", -1e-6)])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("clearance_m = -0.000001 must not be negative"),
        "{err}"
    );
    let err = from_pairs(&[("load_deflection_factor", 9.39e9), ("stiffness", 1.0)])
        .unwrap_err()
        .to_string();
    assert!(err.contains("stiffness"), "{err}");
}
