//! Hertz point-contact theory against independent truth: closed forms for spheres, a direct
//! quadrature of Hertz's potential integrals, the Legendre relation of the elliptic integrals,
//! the series combination by bisection, and Harris & Kotzalas' steel coefficient.

use bearing_contact::{
    complete_elliptic_integrals, effective_modulus_pa, ellipticity_from_curvature_difference,
    load_deflection_factor, point_contact, series_load_deflection, Conformity, ContactExponent,
    HertzMethod, Material,
};
use bearing_kinematics::Geometry;
use std::f64::consts::{FRAC_PI_2, PI};

use bearing_testkit::rel;

/// ∫_0^∞ h(s) ds by s = c tan φ and the midpoint rule on φ ∈ (0, π/2); exponentially
/// convergent for the smooth, even integrands used here.
fn integral_0_inf(h: impl Fn(f64) -> f64, c: f64) -> f64 {
    let n = 4000;
    let dphi = FRAC_PI_2 / n as f64;
    (0..n)
        .map(|i| {
            let phi = (i as f64 + 0.5) * dphi;
            let sec = 1.0 / phi.cos();
            h(c * phi.tan()) * c * sec * sec
        })
        .sum::<f64>()
        * dphi
}

#[test]
fn elliptic_integrals_known_values_and_legendre_relation() {
    let (k0, e0) = complete_elliptic_integrals(0.0).unwrap();
    assert_eq!((k0, e0), (FRAC_PI_2, FRAC_PI_2));
    // K(1/2), E(1/2) (Abramowitz & Stegun table 17.1; DLMF 19.6).
    let (k, e) = complete_elliptic_integrals(0.5).unwrap();
    assert!(rel(k, 1.854_074_677_301_372) < 1e-15, "K(0.5) = {k}");
    assert!(rel(e, 1.350_643_881_047_675_5) < 1e-15, "E(0.5) = {e}");
    // Legendre's relation E K' + E' K − K K' = π/2 (DLMF 19.7.1) over m ∈ (0, 1).
    for i in 1..100 {
        let m = i as f64 / 100.0;
        let (k, e) = complete_elliptic_integrals(m).unwrap();
        let (kp, ep) = complete_elliptic_integrals(1.0 - m).unwrap();
        let legendre = e * kp + ep * k - k * kp;
        assert!((legendre - FRAC_PI_2).abs() < 1e-14, "m = {m}: {legendre}");
    }
    // Against direct quadrature of the defining integrals, up to m = 1 − 1e-8.
    for m in [0.1, 0.9, 0.999, 1.0 - 1e-8] {
        let (k, e) = complete_elliptic_integrals(m).unwrap();
        let n = 200_000;
        let h = FRAC_PI_2 / n as f64;
        let (mut kq, mut eq) = (0.0, 0.0);
        for i in 0..n {
            let s = ((i as f64 + 0.5) * h).sin();
            let w = 1.0 - m * s * s;
            kq += h / w.sqrt();
            eq += h * w.sqrt();
        }
        // The midpoint rule converges slowly near m = 1 (integrand peaked): tolerance by m.
        let tol = if m < 0.99 { 1e-12 } else { 1e-6 };
        assert!(rel(k, kq) < tol, "K({m}) {k} vs {kq}");
        assert!(rel(e, eq) < tol, "E({m}) {e} vs {eq}");
    }
    assert_eq!(complete_elliptic_integrals(1.0).unwrap_err().field(), "m");
    assert!(complete_elliptic_integrals(-0.1).is_err());
    assert!(complete_elliptic_integrals(f64::NAN).is_err());
}

#[test]
fn sphere_on_flat_plane_matches_hertz_closed_form() {
    // Q = (4/3) E* R^{1/2} δ^{3/2} (Johnson, Contact Mechanics, eq. 4.23).
    let steel = Material::bearing_steel();
    let e_star = effective_modulus_pa(&steel, &steel).unwrap();
    assert!(rel(e_star, 207.5e9 / (2.0 * 0.91)) < 1e-15);
    for r in [1e-3, 3.97e-3, 0.05] {
        let c = point_contact(r, r, e_star, HertzMethod::Exact).unwrap();
        assert_eq!(c.ellipticity, 1.0);
        let expected = 4.0 / 3.0 * e_star * r.sqrt();
        assert!(
            rel(c.load_deflection_n_per_m15, expected) < 1e-14,
            "R = {r}: {} vs {expected}",
            c.load_deflection_n_per_m15
        );
        // Slightly non-circular contact: K is continuous at κ = 1 (within 1e-6 here).
        let near = point_contact(r, r * (1.0 + 1e-6), e_star, HertzMethod::Exact).unwrap();
        assert!(rel(near.load_deflection_n_per_m15, expected) < 1e-6);
    }
    // Two unequal spheres: effective radius R = R1 R2/(R1 + R2), steel on glass (E*).
    let glass = Material {
        elastic_modulus_pa: 70e9,
        poisson_ratio: 0.22,
    };
    let e_star = effective_modulus_pa(&steel, &glass).unwrap();
    let expected_e_star = 1.0 / ((1.0 - 0.09) / 207.5e9 + (1.0 - 0.0484) / 70e9);
    assert!(rel(e_star, expected_e_star) < 1e-15);
    let (r1, r2) = (2e-3, 5e-3);
    let r = r1 * r2 / (r1 + r2);
    let c = point_contact(r, r, e_star, HertzMethod::Exact).unwrap();
    assert!(rel(c.load_deflection_n_per_m15, 4.0 / 3.0 * e_star * r.sqrt()) < 1e-14);
}

/// Hertz's elliptical contact from the potential integrals (Johnson, Contact Mechanics, §3.5):
/// for p = p0 √(1 − x²/a² − y²/b²) the gap h = A x² + B y² is closed with
/// A = (p0 a b / 2E*) ∫ dw / ((a²+w) Δ), B = (p0 a b / 2E*) ∫ dw / ((b²+w) Δ),
/// δ = (p0 a b / 2E*) ∫ dw / Δ, Δ = √((a²+w)(b²+w)w), and P = (2/3) π a b p0.
/// Quadrature of these integrals is independent of the AGM, of the transcendental equation and
/// of the closed-form prefactor in `point_contact`.
#[test]
fn exact_method_matches_quadrature_of_hertz_integrals() {
    let e_star = 1.0e11;
    for kappa in [1.0, 1.3, 2.0, 4.5, 9.33, 18.0, 40.0] {
        let (a, b) = (kappa * 1e-4, 1e-4);
        let p0 = 1.0e9;
        let scale = p0 * a * b / (2.0 * e_star);
        // w = s²: dw / √w = 2 ds.
        let root = |s: f64| ((a * a + s * s) * (b * b + s * s)).sqrt();
        let i_delta = integral_0_inf(|s| 2.0 / root(s), b);
        let i_a = integral_0_inf(|s| 2.0 / ((a * a + s * s) * root(s)), b);
        let i_b = integral_0_inf(|s| 2.0 / ((b * b + s * s) * root(s)), b);
        let (delta, coef_a, coef_b) = (scale * i_delta, scale * i_a, scale * i_b);
        let load = 2.0 / 3.0 * PI * a * b * p0;
        let (r_large, r_small) = (0.5 / coef_a, 0.5 / coef_b);
        let c = point_contact(r_small, r_large, e_star, HertzMethod::Exact).unwrap();
        assert!(
            rel(c.ellipticity, kappa) < 1e-9,
            "kappa {kappa}: solved {}",
            c.ellipticity
        );
        let k_ref = load / delta.powf(1.5);
        assert!(
            rel(c.load_deflection_n_per_m15, k_ref) < 1e-9,
            "kappa {kappa}: K {} vs quadrature {k_ref}",
            c.load_deflection_n_per_m15
        );
    }
}

#[test]
fn ellipticity_solver_inverts_hertz_equation() {
    assert_eq!(ellipticity_from_curvature_difference(0.0).unwrap(), 1.0);
    let mut last = 1.0;
    for i in 1..100 {
        let f = 0.01 * i as f64 * 0.9999;
        let kappa = ellipticity_from_curvature_difference(f).unwrap();
        assert!(kappa > last, "not increasing at F = {f}");
        last = kappa;
        let m = 1.0 - 1.0 / (kappa * kappa);
        let (k, e) = complete_elliptic_integrals(m).unwrap();
        let back = ((kappa * kappa + 1.0) * e - 2.0 * k) / ((kappa * kappa - 1.0) * e);
        assert!((back - f).abs() < 1e-12, "F = {f}: residual {}", back - f);
    }
    for bad in [-0.1, 1.0, f64::NAN, 1.0 - 1e-15] {
        let err = ellipticity_from_curvature_difference(bad).unwrap_err();
        assert_eq!(err.field(), "curvature_difference");
    }
}

/// Brewe & Hamrock's (1977) curve fits against the exact solution. The bounds below are the
/// errors measured here, not the paper's accuracy statement (which this offline build could not
/// check); at R_y/R_x = 1 they are analytic (κ = 1.0339 vs 1, 𝒦 = 1.5277 and 𝓔 = 1.5971 vs π/2).
/// Measured: for 1 ≤ R_y/R_x ≤ 40 (1 ≤ κ ≤ 10) κ within 3.4 %, 𝒦 2.8 %, 𝓔 1.7 %; K within
/// 8.7 % (at the circle), 2.3 % for 2.5 ≤ R_y/R_x ≤ 40; beyond 40 the κ fit drifts (6.3 % at 100).
#[test]
fn brewe_hamrock_against_exact() {
    let e_star = 1.14e11;
    let c = point_contact(1.0, 1.0, e_star, HertzMethod::BreweHamrock).unwrap();
    assert_eq!(c.ellipticity, 1.0339);
    assert_eq!(c.elliptic_k, 1.5277);
    assert_eq!(c.elliptic_e, 1.0003 + 0.5968);
    let mut worst_fit_range = [0.0f64; 4];
    let mut worst_beyond = [0.0f64; 4];
    for i in 0..=40 {
        let ratio = 10f64.powf(i as f64 / 20.0); // 1 ..= 100
        let ex = point_contact(1e-3, ratio * 1e-3, e_star, HertzMethod::Exact).unwrap();
        let bh = point_contact(1e-3, ratio * 1e-3, e_star, HertzMethod::BreweHamrock).unwrap();
        let errs = [
            rel(bh.ellipticity, ex.ellipticity),
            rel(bh.elliptic_k, ex.elliptic_k),
            rel(bh.elliptic_e, ex.elliptic_e),
            rel(bh.load_deflection_n_per_m15, ex.load_deflection_n_per_m15),
        ];
        let worst = if ratio <= 40.0 {
            &mut worst_fit_range
        } else {
            &mut worst_beyond
        };
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        if (2.5..=40.0).contains(&ratio) {
            assert!(errs[3] < 0.023, "ratio {ratio}: K error {:.4}", errs[3]);
        }
    }
    let [kappa, k, e, kfac] = worst_fit_range;
    assert!(
        kappa < 0.034 && k < 0.028 && e < 0.017 && kfac < 0.087,
        "{worst_fit_range:?}"
    );
    assert!(
        worst_beyond[0] > 0.06 && worst_beyond[0] < 0.064,
        "{worst_beyond:?}"
    );
}

/// Harris & Kotzalas (Essential Concepts, ch. 6) for steel: δ = 2.79e-4 δ* Q^{2/3} (Σρ)^{1/3}
/// (δ in mm, Q in N, Σρ in 1/mm), δ* = (2𝒦/π)(π/(2κ²𝓔))^{1/3}.
#[test]
fn harris_steel_deflection_coefficient() {
    let g = Geometry::paper_mb_er_16k();
    let steel = Material::bearing_steel();
    let e_star = effective_modulus_pa(&steel, &steel).unwrap();
    let db = g.ball_diameter_m();
    let rx = 0.5 * db * (1.0 - g.gamma());
    let ry = 0.52 * db / 0.04;
    let c = point_contact(rx, ry, e_star, HertzMethod::Exact).unwrap();
    let (kappa, k, e) = (c.ellipticity, c.elliptic_k, c.elliptic_e);
    let delta_star = 2.0 * k / PI * (PI / (2.0 * kappa * kappa * e)).cbrt();
    let q: f64 = 50.0;
    let sum_rho_per_mm = c.curvature_sum_per_m * 1e-3;
    let delta_harris_m = 1e-3 * 2.79e-4 * delta_star * q.powf(2.0 / 3.0) * sum_rho_per_mm.cbrt();
    let delta_ours = (q / c.load_deflection_n_per_m15).powf(2.0 / 3.0);
    // Harris' coefficient has 3 digits: agreement to 0.2 %.
    assert!(
        rel(delta_ours, delta_harris_m) < 2e-3,
        "{delta_ours} vs {delta_harris_m}"
    );
    // F(ρ) for the inner contact by Harris' expression in γ and f.
    let f = 0.52;
    let gm = g.gamma();
    let f_rho = (1.0 / f + 2.0 * gm / (1.0 - gm)) / (4.0 - 1.0 / f + 2.0 * gm / (1.0 - gm));
    assert!((c.curvature_difference - f_rho).abs() < 1e-14);
    assert!(
        rel(
            c.curvature_sum_per_m,
            (4.0 - 1.0 / f + 2.0 * gm / (1.0 - gm)) / db
        ) < 1e-14
    );
}

/// Bisection on the split δ = δ_i + δ_o with K_i δ_i^{3/2} = K_o δ_o^{3/2}.
#[test]
fn series_combination_against_equal_force_split() {
    for (ki, ko, delta) in [
        (2.55e10, 2.70e10, 1e-6),
        (1e9, 5e10, 3e-5),
        (7e9, 7e9, 2e-7),
    ] {
        let (mut lo, mut hi) = (0.0, delta);
        for _ in 0..200 {
            let di = 0.5 * (lo + hi);
            let qi = ki * f64::powf(di, 1.5);
            let qo = ko * f64::powf(delta - di, 1.5);
            if qi < qo {
                lo = di;
            } else {
                hi = di;
            }
        }
        let di = 0.5 * (lo + hi);
        let q = ki * di.powf(1.5);
        let k_series = series_load_deflection(ki, ko, ContactExponent::BALL);
        assert!(rel(k_series * delta.powf(1.5), q) < 1e-12, "{ki} {ko}");
    }
    // Roller exponent: same construction with n = 10/9.
    let n = ContactExponent::ROLLER;
    let (ki, ko, delta): (f64, f64, f64) = (3e9, 1e9, 1e-5);
    let (mut lo, mut hi) = (0.0, delta);
    for _ in 0..200 {
        let di = 0.5 * (lo + hi);
        if ki * f64::powf(di, n) < ko * f64::powf(delta - di, n) {
            lo = di;
        } else {
            hi = di;
        }
    }
    let q = ki * (0.5 * (lo + hi)).powf(n);
    assert!(rel(series_load_deflection(ki, ko, n) * delta.powf(n), q) < 1e-12);
}

#[test]
fn paper_bearing_load_deflection_factor() {
    // The numbers written in the crate docs; the paper's Table 1 gives K = 9.39e9 N/m^1.5.
    let g = Geometry::paper_mb_er_16k();
    let steel = Material::bearing_steel();
    let exact =
        load_deflection_factor(&g, Conformity::typical(), steel, HertzMethod::Exact).unwrap();
    let bh = load_deflection_factor(&g, Conformity::typical(), steel, HertzMethod::BreweHamrock)
        .unwrap();
    for (name, got, want) in [
        ("exact inner", exact.inner_n_per_m15, 2.5516e10),
        ("exact outer", exact.outer_n_per_m15, 2.7028e10),
        ("exact total", exact.total_n_per_m15, 9.2821e9),
        ("BH inner", bh.inner_n_per_m15, 2.5939e10),
        ("BH outer", bh.outer_n_per_m15, 2.7188e10),
        ("BH total", bh.total_n_per_m15, 9.3873e9),
    ] {
        assert!(rel(got, want) < 1e-4, "{name}: {got:.5e} vs {want:.4e}");
    }
    assert!(
        rel(bh.total_n_per_m15, 9.39e9) < 5e-4,
        "BH vs paper: {:.4e}",
        bh.total_n_per_m15
    );
    assert!(
        rel(exact.total_n_per_m15, 9.39e9) > 0.01,
        "exact is 1.2 % below the paper's"
    );
    // Consistency: total is the series combination; the inner contact (more curved) is softer.
    assert!(
        rel(
            exact.total_n_per_m15,
            series_load_deflection(exact.inner_n_per_m15, exact.outer_n_per_m15, 1.5)
        ) < 1e-15
    );
    assert!(exact.inner_n_per_m15 < exact.outer_n_per_m15);
    // Tighter conformity (closer to 0.5) makes the contact stiffer.
    let tight = Conformity {
        inner: 0.51,
        outer: 0.51,
    };
    let stiffer = load_deflection_factor(&g, tight, steel, HertzMethod::Exact).unwrap();
    assert!(
        rel(stiffer.total_n_per_m15, 1.1881e10) < 1e-4,
        "{:.5e}",
        stiffer.total_n_per_m15
    );
    let loose = Conformity {
        inner: 0.53,
        outer: 0.53,
    };
    let softer = load_deflection_factor(&g, loose, steel, HertzMethod::Exact).unwrap();
    assert!(
        rel(softer.total_n_per_m15, 8.0923e9) < 1e-4,
        "{:.5e}",
        softer.total_n_per_m15
    );
    let e208 = Material {
        elastic_modulus_pa: 208e9,
        poisson_ratio: 0.3,
    };
    let k208 = load_deflection_factor(&g, Conformity::typical(), e208, HertzMethod::Exact).unwrap();
    // K ∝ E*: exactly the ratio of the moduli.
    assert!(rel(k208.total_n_per_m15 / exact.total_n_per_m15, 208.0 / 207.5) < 1e-14);
}

#[test]
fn load_deflection_inputs_are_validated() {
    let g = Geometry::paper_mb_er_16k();
    let steel = Material::bearing_steel();
    let m = HertzMethod::Exact;
    let bad_inner = Conformity {
        inner: 0.5,
        outer: 0.52,
    };
    assert_eq!(
        load_deflection_factor(&g, bad_inner, steel, m)
            .unwrap_err()
            .field(),
        "conformity.inner"
    );
    let bad_outer = Conformity {
        inner: 0.52,
        outer: f64::NAN,
    };
    assert_eq!(
        load_deflection_factor(&g, bad_outer, steel, m)
            .unwrap_err()
            .field(),
        "conformity.outer"
    );
    let soft = Material {
        elastic_modulus_pa: -1.0,
        poisson_ratio: 0.3,
    };
    assert_eq!(
        load_deflection_factor(&g, Conformity::typical(), soft, m)
            .unwrap_err()
            .field(),
        "elastic_modulus_pa"
    );
    let odd = Material {
        elastic_modulus_pa: 2e11,
        poisson_ratio: 0.5,
    };
    let err = load_deflection_factor(&g, Conformity::typical(), odd, m).unwrap_err();
    assert_eq!(err.field(), "poisson_ratio");
    assert_eq!(err.to_string(), "poisson_ratio = 0.5 must lie in [-1, 0.5)");
    assert_eq!(
        point_contact(0.0, 1.0, 1e11, m).unwrap_err().field(),
        "rx_m"
    );
    assert_eq!(
        point_contact(1.0, f64::INFINITY, 1e11, m)
            .unwrap_err()
            .field(),
        "ry_m"
    );
    assert_eq!(
        point_contact(1.0, 1.0, -1.0, m).unwrap_err().field(),
        "effective_modulus_pa"
    );
}
