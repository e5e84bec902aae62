//! The assembled contact forces against a naive re-implementation (kinematics' ball angles,
//! bearing-contact's Hertz law, one ball at a time) and the tangent against finite differences.

use bearing_contact::HertzContact;
use bearing_dynamics::bearing_faults::{
    Angle, CageFriction, DefectLocation, Fault, LocalizedDefect,
};
use bearing_dynamics::{Scenario, SignConvention, Theta0};
use bearing_faults::SegmentState;
use proptest::prelude::*;

fn scenario(sign: SignConvention, theta0_deg: f64, exponent: f64) -> Scenario {
    let mut s = Scenario {
        sign_convention: sign,
        theta0: Theta0::Explicit(Angle::Deg(theta0_deg)),
        faults: vec![
            Fault::CageFriction(CageFriction::new(vec![2, 4], -0.12, 1e-3)),
            Fault::LocalizedDefect(LocalizedDefect {
                location: DefectLocation::OuterRace,
                depth_m: 3e-7,
                width: Angle::Deg(30.0),
                initial_angle: Angle::Deg(180.0),
            }),
        ],
        ..Scenario::default()
    };
    s.contact.exponent = exponent;
    s.geometry = bearing_kinematics::Geometry::new(9, 7.94e-3, 39.32e-3, 0.0, 1e-7).unwrap();
    s
}

/// Naive f_int = s Σ Q_j (cos θ_j, sin θ_j) with θ_j from bearing-kinematics and Q_j from
/// bearing-contact, and the fault state from the fault model at the instant t.
fn naive(s: &Scenario, t: f64, x: f64, y: f64) -> [f64; 2] {
    let m = s.model().unwrap();
    let mut st = SegmentState::new(9);
    m.faults().state_at(t, &mut st);
    let sg = m_sign(s.sign_convention);
    let mut f = [0.0; 2];
    for j in 1..=9 {
        let th = bearing_kinematics::ball_angle_rad(j, 9, m.cage_rad_s(), t, m.theta0_rad());
        let k = s.contact.load_deflection_factor * st.stiffness_factor[j - 1];
        let c =
            HertzContact::new(k, s.contact.exponent, 1e-7 + st.extra_clearance_m[j - 1]).unwrap();
        let (q, _) = c.force_and_stiffness(sg * (x * th.cos() + y * th.sin()));
        f[0] += sg * q * th.cos();
        f[1] += sg * q * th.sin();
    }
    f
}

fn m_sign(s: SignConvention) -> f64 {
    match s {
        SignConvention::OuterRace => -1.0,
        SignConvention::Printed => 1.0,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn internal_force_matches_naive_reference(
        printed in any::<bool>(), th0 in 0.0f64..360.0, roller in any::<bool>(),
        t in 0.0f64..0.05, x in -3e-6f64..3e-6, y in -3e-6f64..3e-6,
    ) {
        let sign = if printed { SignConvention::Printed } else { SignConvention::OuterRace };
        let s = scenario(sign, th0, if roller { 10.0 / 9.0 } else { 1.5 });
        let mut m = s.model().unwrap();
        m.set_state_at(t);
        let (f, k) = m.eval_internal(t, x, y, true);
        let r = naive(&s, t, x, y);
        let scale = r[0].hypot(r[1]).max(1e-6);
        prop_assert!((f[0] - r[0]).abs() <= 1e-12 * scale && (f[1] - r[1]).abs() <= 1e-12 * scale,
            "{f:?} vs {r:?}");
        // Tangent against central differences.
        let h = 1e-12;
        let (fxp, _) = m.eval_internal(t, x + h, y, false);
        let (fxm, _) = m.eval_internal(t, x - h, y, false);
        let (fyp, _) = m.eval_internal(t, x, y + h, false);
        let (fym, _) = m.eval_internal(t, x, y - h, false);
        let kn = [(fxp[0] - fxm[0]) / (2.0 * h), (fxp[1] - fxm[1]) / (2.0 * h),
                  (fyp[0] - fym[0]) / (2.0 * h), (fyp[1] - fym[1]) / (2.0 * h)];
        // FD error bound: relative 1e-3, plus K √h for a ball whose contact starts within ±h
        // (the tangent n K δ^{n−1} is only Hölder continuous there).
        let ks = k[0].abs().max(k[2].abs()) + 3.0 * s.contact.load_deflection_factor * h.sqrt() * 1e3;
        prop_assert!((kn[0] - k[0]).abs() <= 1e-3 * ks, "kxx {} vs {}", kn[0], k[0]);
        prop_assert!((kn[1] - k[1]).abs() <= 1e-3 * ks && (kn[2] - k[1]).abs() <= 1e-3 * ks);
        prop_assert!((kn[3] - k[2]).abs() <= 1e-3 * ks);
    }
}
