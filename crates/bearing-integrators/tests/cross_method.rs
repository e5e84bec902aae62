//! Second-method checks: Newmark vs RK45 on the Duffing oscillator, and proptest on random
//! stable linear mass–spring–damper systems against the exact solution exp(A t) z0.
#![allow(clippy::needless_range_loop)]

mod common;

use bearing_integrators::{
    FirstOrderSystem, Newmark, NewmarkSettings, NullObserver, Rk45, Rk45Settings, SecondOrderSystem,
};
use common::{expm, matvec, Linear};
use proptest::prelude::*;

/// x'' + δ x' + α x + β x³ = γ cos(ω t) (Duffing 1918; parameters of the classic chaotic-free
/// hardening regime).
struct Duffing {
    delta: f64,
    alpha: f64,
    beta: f64,
    gamma: f64,
    omega: f64,
}

const DUFFING: Duffing = Duffing {
    delta: 0.2,
    alpha: 1.0,
    beta: 5.0,
    gamma: 2.0,
    omega: 1.4,
};

impl SecondOrderSystem for Duffing {
    fn dim(&self) -> usize {
        1
    }
    fn mass(&self, m: &mut [f64]) {
        m[0] = 1.0;
    }
    fn damping(&self, c: &mut [f64]) {
        c[0] = self.delta;
    }
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        f[0] = self.alpha * x[0] + self.beta * x[0].powi(3);
        if let Some(k) = k {
            k[0] = self.alpha + 3.0 * self.beta * x[0] * x[0];
        }
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f[0] = self.gamma * (self.omega * t).cos();
    }
}

impl FirstOrderSystem for Duffing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = self.gamma * (self.omega * t).cos()
            - self.delta * y[1]
            - self.alpha * y[0]
            - self.beta * y[0].powi(3);
    }
}

#[test]
fn duffing_newmark_and_rk45_agree() {
    let t_end = 20.0;
    let mut rk = Rk45::new(Rk45Settings {
        rtol: 1e-12,
        atol: 1e-12,
        ..Default::default()
    })
    .unwrap();
    let mut sys = DUFFING;
    rk.integrate(&mut sys, 0.0, &[0.5, 0.0], t_end, &mut NullObserver)
        .unwrap();
    let reference = rk.last_y().to_vec();
    let mut errs = Vec::new();
    let hs = [2e-3, 1e-3, 5e-4];
    for &dt in &hs {
        let mut nm = Newmark::new(NewmarkSettings {
            dt,
            ..Default::default()
        })
        .unwrap();
        let st = nm
            .integrate(&mut sys, 0.0, &[0.5], &[0.0], t_end, &mut NullObserver)
            .unwrap();
        assert!(st.max_newton_iterations <= 4, "{st:?}");
        errs.push(
            (nm.last_x()[0] - reference[0])
                .abs()
                .max((nm.last_v()[0] - reference[1]).abs()),
        );
    }
    let p = common::order(&hs, &errs);
    eprintln!(
        "duffing |newmark - rk45| {} order {p:.3}; reference {reference:?}",
        common::sci(&errs)
    );
    // Agreement improving at Newmark's second order proves both converge to the same solution.
    assert!(errs[2] < 1e-4, "{}", errs[2]);
    assert!((p - 2.0).abs() < 0.1, "order {p}");
}

/// Random stable 2–4 DOF chain: diagonal masses, springs to neighbours and ground, Rayleigh-plus
/// damping (positive definite), so every mode decays.
fn random_system() -> impl Strategy<Value = (Linear, Vec<f64>, Vec<f64>)> {
    (2usize..=4).prop_flat_map(|n| {
        (
            prop::collection::vec(0.5f64..2.0, n),
            prop::collection::vec(5.0f64..50.0, n + 1),
            0.0f64..0.5,
            0.0f64..0.01,
            prop::collection::vec(-1.0f64..1.0, n),
            prop::collection::vec(-3.0f64..3.0, n),
        )
            .prop_map(move |(masses, springs, a, b, x0, v0)| {
                let mut m = vec![0.0; n * n];
                let mut k = vec![0.0; n * n];
                for i in 0..n {
                    m[i * n + i] = masses[i];
                    // spring i connects i-1 (ground for i = 0) and i; spring n connects n-1 to ground
                    k[i * n + i] += springs[i] + springs[i + 1];
                    if i + 1 < n {
                        k[i * n + i + 1] -= springs[i + 1];
                        k[(i + 1) * n + i] -= springs[i + 1];
                    }
                }
                let c: Vec<f64> = m.iter().zip(&k).map(|(mm, kk)| a * mm + b * kk).collect();
                (Linear::new(n, m, c, k), x0, v0)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_linear_systems_match_matrix_exponential((sys, x0, v0) in random_system()) {
        let n = sys.n;
        let t_end = 1.0;
        let a = sys.state_matrix();
        let z0: Vec<f64> = x0.iter().chain(&v0).copied().collect();
        let exact = matvec(2 * n, &expm(2 * n, &a, t_end), &z0);
        let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(
            z0.iter().fold(0.0f64, |m, v| m.max(v.abs())));

        // RK45 at rtol 1e-10.
        let mut rk = Rk45::new(Rk45Settings { rtol: 1e-10, atol: 1e-12, ..Default::default() }).unwrap();
        let mut s1 = sys.clone();
        rk.integrate(&mut s1, 0.0, &z0, t_end, &mut NullObserver).unwrap();
        let e_rk = rk.last_y().iter().zip(&exact).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        prop_assert!(e_rk < 1e-8 * scale, "rk45 error {} (scale {})", e_rk, scale);

        // Newmark: ω_max ≤ sqrt(‖M⁻¹K‖∞); with ω_max h = 0.01 the average-acceleration error over
        // ω_max·t radians is ≈ (ω h)²/12 · ω t of the amplitude.
        let mut w2: f64 = 0.0;
        for i in 0..n {
            w2 = w2.max((0..n).map(|j| (a[(n + i) * 2 * n + j]).abs()).sum());
        }
        let w = w2.sqrt();
        let newmark_error = |dt: f64| {
            let mut nm = Newmark::new(NewmarkSettings { dt, ..Default::default() }).unwrap();
            let mut s2 = sys.clone();
            nm.integrate(&mut s2, 0.0, &x0, &v0, t_end, &mut NullObserver).unwrap();
            let e_x = nm.last_x().iter().zip(&exact[..n]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            let e_v = nm.last_v().iter().zip(&exact[n..]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            e_x.max(e_v / w)
        };
        let dt = 0.01 / w;
        let (e1, e2) = (newmark_error(dt), newmark_error(dt / 2.0));
        // Phase error of average acceleration ≈ (ω h)²/12 per radian (Hughes 2000, §9.3):
        // over ω_max·t radians at ω_max h = 0.01 that is < 1e-4/12 · ω_max t of the amplitude;
        // the amplitude in the x-or-v/ω norm is at most ~2·scale.
        let bound = 1e-4 / 12.0 * w * t_end * 2.0 * scale;
        prop_assert!(e1 < bound, "newmark error {} bound {}", e1, bound);
        // and it is second order on every random system: halving dt quarters the error.
        let ratio = e1 / e2;
        prop_assert!((3.6..4.4).contains(&ratio), "error ratio {} (errors {} {})", ratio, e1, e2);
    }
}
