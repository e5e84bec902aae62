//! Newmark-β against analytic solutions, measured convergence order (also across stiffness jumps),
//! energy conservation, solver-path equivalence and input validation.
#![allow(clippy::needless_range_loop)]

mod common;

use bearing_integrators::{
    Convergence, IntegrationError, LinearSolver, Newmark, NewmarkSettings, NewtonMatrix,
    NullObserver, SecondOrderObserver, SecondOrderRecorder, SecondOrderSystem, Tangent,
};
use common::{order, sdof_exact, Linear, Sdof};
use std::f64::consts::PI;

fn newmark(dt: f64) -> Newmark {
    Newmark::new(NewmarkSettings {
        dt,
        ..Default::default()
    })
    .unwrap()
}

/// Max error of x and v against the SDOF exact solution over all observed samples.
fn sdof_max_error(omega: f64, zeta: f64, force: f64, big_omega: f64, dt: f64, t_end: f64) -> f64 {
    let mut sys = Sdof::new(omega, zeta, force, big_omega);
    let (x0, v0) = (0.3, -1.1);
    let mut err = 0.0f64;
    newmark(dt)
        .integrate(
            &mut sys,
            0.0,
            &[x0],
            &[v0],
            t_end,
            &mut |t: f64, x: &[f64], v: &[f64], _a: &[f64]| {
                let (xe, ve) = sdof_exact(omega, zeta, force, big_omega, x0, v0, t);
                err = err.max((x[0] - xe).abs()).max((v[0] - ve).abs() / omega);
            },
        )
        .unwrap();
    err
}

#[test]
fn undamped_damped_forced_match_analytic_at_second_order() {
    let omega = 2.0 * PI;
    for (zeta, force, big_omega, name) in [
        (0.0, 0.0, 0.0, "undamped"),
        (0.1, 0.0, 0.0, "damped"),
        (0.05, 3.0, 1.3 * omega, "forced"),
    ] {
        let hs = [1e-2, 5e-3, 2.5e-3, 1.25e-3];
        let errs: Vec<f64> = hs
            .iter()
            .map(|&dt| sdof_max_error(omega, zeta, force, big_omega, dt, 2.0))
            .collect();
        let p = order(&hs, &errs);
        eprintln!(
            "newmark {name}: errors {}, order {p:.3}",
            common::sci(&errs)
        );
        assert!((p - 2.0).abs() < 0.1, "{name}: order {p}");
        // Average acceleration: phase error ≈ (ωh)²/12 per radian → at dt = 1.25e-3 over 2 s
        // the error is ~ 2π·2·(ω h)²/12 · |x| ≈ 4e-4 of the amplitude; require it below 1e-3.
        assert!(errs[3] < 1e-3, "{name}: error {}", errs[3]);
    }
}

/// 1-DOF oscillator whose stiffness jumps at breakpoints; `honour` reports them and freezes the
/// stiffness per segment, otherwise the stiffness is read from the clock and no breakpoints are
/// reported.
struct Jumping {
    breakpoints: Vec<f64>,
    k_values: [f64; 2],
    honour: bool,
    k_segment: f64,
}

impl Jumping {
    fn new(honour: bool) -> Self {
        Self {
            // A third of the coarsest grid step past a grid point: never on any refined grid
            // (h0/2^k), and the offset within the step alternates between 1/3 and 2/3, so the
            // O(h) error of stepping across a jump has a constant magnitude under refinement.
            breakpoints: [30.0, 64.0, 99.0, 143.0, 177.0]
                .iter()
                .map(|j| (j + 1.0 / 3.0) * (1.6 / 200.0))
                .collect(),
            k_values: [(2.0 * PI).powi(2), (2.0 * PI * 1.7).powi(2)],
            honour,
            k_segment: f64::NAN,
        }
    }
    fn k_at(&self, t: f64) -> f64 {
        let idx = self.breakpoints.iter().filter(|&&b| b <= t).count();
        self.k_values[idx % 2]
    }
    fn k(&self, t: f64) -> f64 {
        if self.honour {
            self.k_segment
        } else {
            self.k_at(t)
        }
    }
    /// Exact solution at t_end by propagating segment by segment.
    fn exact(&self, x0: f64, v0: f64, t_end: f64) -> (f64, f64) {
        let (mut x, mut v, mut t) = (x0, v0, 0.0);
        let mut edges: Vec<f64> = self
            .breakpoints
            .iter()
            .copied()
            .filter(|&b| b < t_end)
            .collect();
        edges.push(t_end);
        for e in edges {
            let w = self.k_at(0.5 * (t + e)).sqrt();
            let d = e - t;
            let (c, s) = ((w * d).cos(), (w * d).sin());
            (x, v) = (x * c + v / w * s, -x * w * s + v * c);
            t = e;
        }
        (x, v)
    }
}

impl SecondOrderSystem for Jumping {
    fn dim(&self) -> usize {
        1
    }
    fn mass(&self, m: &mut [f64]) {
        m[0] = 1.0;
    }
    fn damping(&self, c: &mut [f64]) {
        c[0] = 0.0;
    }
    fn internal_force(&self, t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let kk = self.k(t);
        f[0] = kk * x[0];
        if let Some(k) = k {
            k[0] = kk;
        }
    }
    fn external_force(&self, _t: f64, f: &mut [f64]) {
        f[0] = 0.0;
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        if self.honour {
            self.breakpoints.iter().copied().find(|&b| b > t)
        } else {
            None
        }
    }
    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.k_segment = self.k_at(0.5 * (t_start + t_end));
    }
}

#[test]
fn breakpoints_keep_second_order_ignoring_them_drops_to_first() {
    let t_end = 1.6;
    let ns = [200usize, 400, 800, 1600, 3200];
    let hs: Vec<f64> = ns.iter().map(|&n| t_end / n as f64).collect();
    let mut errs_honoured = Vec::new();
    let mut errs_ignored = Vec::new();
    for &dt in &hs {
        for honour in [true, false] {
            let mut sys = Jumping::new(honour);
            let (xe, ve) = sys.exact(1.0, 0.0, t_end);
            let mut nm = newmark(dt);
            let stats = nm
                .integrate(&mut sys, 0.0, &[1.0], &[0.0], t_end, &mut NullObserver)
                .unwrap();
            assert!((nm.last_time() - t_end).abs() < 1e-12);
            let err = (nm.last_x()[0] - xe)
                .abs()
                .max((nm.last_v()[0] - ve).abs() / (2.0 * PI));
            if honour {
                assert_eq!(stats.breakpoints_crossed, 5);
                assert_eq!(
                    stats.substeps, 10,
                    "each breakpoint splits one grid interval in two"
                );
                errs_honoured.push(err);
            } else {
                assert_eq!(stats.breakpoints_crossed, 0);
                errs_ignored.push(err);
            }
        }
    }
    let p_h = order(&hs, &errs_honoured);
    let p_i = order(&hs, &errs_ignored);
    eprintln!(
        "jump honoured: {} order {p_h:.3}",
        common::sci(&errs_honoured)
    );
    eprintln!(
        "jump ignored:  {} order {p_i:.3}",
        common::sci(&errs_ignored)
    );
    assert!((p_h - 2.0).abs() < 0.1, "honoured order {p_h}");
    assert!((p_i - 1.0).abs() < 0.15, "ignored order {p_i}");
}

#[test]
fn observer_sees_grid_points_only_and_breakpoint_left_limit() {
    let mut sys = Jumping::new(true);
    let dt = 0.01;
    let mut rec = SecondOrderRecorder::default();
    let mut nm = Newmark::new(NewmarkSettings {
        dt,
        stride: 3,
        ..Default::default()
    })
    .unwrap();
    // t_end off the grid: last observed grid point 1.59, then a partial step to 1.595.
    let stats = nm
        .integrate(&mut sys, 0.0, &[1.0], &[0.0], 1.595, &mut rec)
        .unwrap();
    assert_eq!(rec.t[0], 0.0);
    for (k, &t) in rec.t.iter().enumerate() {
        assert_eq!(t, (3 * k) as f64 * dt, "sample {k}");
    }
    assert_eq!(rec.len(), 159 / 3 + 1);
    assert_eq!(stats.steps, 159 + 5 + 1);
    assert_eq!(stats.substeps, 11);
    assert!((nm.last_time() - 1.595).abs() < 1e-15);

    // A breakpoint exactly on a grid point: observed acceleration is the left limit, the state
    // after it the right one.
    struct OnGrid(f64);
    impl SecondOrderSystem for OnGrid {
        fn dim(&self) -> usize {
            1
        }
        fn mass(&self, m: &mut [f64]) {
            m[0] = 1.0;
        }
        fn damping(&self, c: &mut [f64]) {
            c[0] = 0.0;
        }
        fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
            f[0] = self.0 * x[0];
            if let Some(k) = k {
                k[0] = self.0;
            }
        }
        fn external_force(&self, _t: f64, f: &mut [f64]) {
            f[0] = 0.0;
        }
        fn next_breakpoint(&self, t: f64) -> Option<f64> {
            (t < 0.5).then_some(0.5)
        }
        fn enter_segment(&mut self, t_start: f64, _t_end: f64) {
            self.0 = if t_start < 0.25 { 1.0 } else { 4.0 };
        }
    }
    let mut sys = OnGrid(0.0);
    let mut rec = SecondOrderRecorder::default();
    let stats = newmark(0.1)
        .integrate(&mut sys, 0.0, &[1.0], &[0.0], 1.0, &mut rec)
        .unwrap();
    assert_eq!(stats.breakpoints_crossed, 1);
    assert_eq!(stats.substeps, 0);
    let i = rec.t.iter().position(|&t| (t - 0.5).abs() < 1e-12).unwrap();
    // left limit: a = -1·x
    assert!(
        (rec.a[i] + rec.x[i]).abs() < 1e-9,
        "a {} x {}",
        rec.a[i],
        rec.x[i]
    );
}

#[test]
fn average_acceleration_conserves_energy_to_round_off() {
    let sys_m = vec![1.0, 0.0, 0.0, 2.0];
    let sys_k = vec![300.0, -100.0, -100.0, 100.0];
    let mut sys = Linear::new(2, sys_m, vec![0.0; 4], sys_k);
    let e0 = sys.energy(&[0.01, -0.02], &[0.5, 0.1]);
    let mut worst = 0.0f64;
    let energy = sys.clone();
    let stats = newmark(1e-3)
        .integrate(
            &mut sys,
            0.0,
            &[0.01, -0.02],
            &[0.5, 0.1],
            10.0,
            &mut |_t: f64, x: &[f64], v: &[f64], _a: &[f64]| {
                worst = worst.max(((energy.energy(x, v) - e0) / e0).abs());
            },
        )
        .unwrap();
    eprintln!("energy drift over {} steps: {worst:.3e}", stats.steps);
    assert_eq!(stats.steps, 10_000);
    assert!(worst < 1e-12, "relative energy drift {worst}");
    // Control: γ = 0.6 (numerical damping) must lose energy, so the check can fail.
    let mut sys2 = sys.clone();
    let mut last_e = e0;
    Newmark::new(NewmarkSettings {
        dt: 1e-3,
        gamma: 0.6,
        beta: 0.3025,
        ..Default::default()
    })
    .unwrap()
    .integrate(
        &mut sys2,
        0.0,
        &[0.01, -0.02],
        &[0.5, 0.1],
        10.0,
        &mut |_t: f64, x: &[f64], v: &[f64], _a: &[f64]| {
            last_e = energy.energy(x, v);
        },
    )
    .unwrap();
    assert!(
        (e0 - last_e) / e0 > 1e-3,
        "damped scheme lost only {}",
        (e0 - last_e) / e0
    );
}

/// Chain of `n` masses with linear + cubic springs to the neighbours and to the ground, damped,
/// forced on the first mass.
#[derive(Clone)]
struct CubicChain {
    n: usize,
}

impl SecondOrderSystem for CubicChain {
    fn dim(&self) -> usize {
        self.n
    }
    fn mass(&self, m: &mut [f64]) {
        m.fill(0.0);
        for i in 0..self.n {
            m[i * self.n + i] = 1.0 + 0.3 * i as f64;
        }
    }
    fn damping(&self, c: &mut [f64]) {
        let n = self.n;
        c.fill(0.0);
        for i in 0..n {
            c[i * n + i] = 0.4;
            if i + 1 < n {
                c[i * n + i + 1] = -0.1;
                c[(i + 1) * n + i] = -0.1;
            }
        }
    }
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let n = self.n;
        f.fill(0.0);
        let mut kt = [0.0f64; 64];
        // spring between i-1 and i (ground for i = 0): force k d + q d³ on the pair
        for i in 0..n {
            let (d, has_left) = if i == 0 {
                (x[0], false)
            } else {
                (x[i] - x[i - 1], true)
            };
            let (kl, q) = (50.0 + 10.0 * i as f64, 400.0);
            let s = kl * d + q * d * d * d;
            let ds = kl + 3.0 * q * d * d;
            f[i] += s;
            kt[i * n + i] += ds;
            if has_left {
                f[i - 1] -= s;
                kt[(i - 1) * n + i - 1] += ds;
                kt[i * n + i - 1] -= ds;
                kt[(i - 1) * n + i] -= ds;
            }
        }
        if let Some(k) = k {
            k.copy_from_slice(&kt[..n * n]);
        }
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f.fill(0.0);
        f[0] = 20.0 * (7.0 * t).sin();
    }
}

fn run_chain(n: usize, settings: NewmarkSettings) -> SecondOrderRecorder {
    let mut sys = CubicChain { n };
    let x0: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 + 1.0).sin()).collect();
    let v0: Vec<f64> = (0..n).map(|i| 0.2 * (i as f64 * 0.7).cos()).collect();
    let mut rec = SecondOrderRecorder::with_capacity(n, 1001);
    Newmark::new(settings)
        .unwrap()
        .integrate(&mut sys, 0.0, &x0, &v0, 2.0, &mut rec)
        .unwrap();
    rec
}

#[test]
fn faer_path_equals_small_path_and_fd_tangent_equals_analytic() {
    for n in 1..=4 {
        let base = NewmarkSettings {
            dt: 2e-3,
            ..Default::default()
        };
        let small = run_chain(n, base.clone());
        let faer = run_chain(
            n,
            NewmarkSettings {
                linear_solver: LinearSolver::Faer,
                ..base.clone()
            },
        );
        let fd = run_chain(
            n,
            NewmarkSettings {
                tangent: Tangent::FiniteDifference,
                ..base.clone()
            },
        );
        assert_eq!(small.len(), 1001);
        let scale = small.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d_faer = small
            .x
            .iter()
            .zip(&faer.x)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let d_fd = small
            .x
            .iter()
            .zip(&fd.x)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("dim {n}: |small - faer| = {d_faer:.2e}, |analytic - fd| = {d_fd:.2e} (scale {scale:.2e})");
        assert!(d_faer <= 1e-12 * scale, "dim {n}: faer vs small {d_faer}");
        // Both converge to the same Newton tolerance (1e-10 relative).
        assert!(d_fd <= 1e-8 * scale, "dim {n}: fd vs analytic {d_fd}");
    }
}

#[test]
fn general_dimension_uses_faer_and_converges_at_second_order() {
    // dim 6 goes through faer; check the order of the end state against a fine reference.
    let n = 6;
    let end = |dt: f64| {
        let mut sys = CubicChain { n };
        let x0 = vec![0.05; n];
        let v0 = vec![0.0; n];
        let mut nm = newmark(dt);
        nm.integrate(&mut sys, 0.0, &x0, &v0, 1.0, &mut NullObserver)
            .unwrap();
        nm.last_x().to_vec()
    };
    let reference = end(1.25e-4);
    let hs = [4e-3, 2e-3, 1e-3];
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| {
            end(h)
                .iter()
                .zip(&reference)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        })
        .collect();
    let p = order(&hs, &errs);
    eprintln!("dim 6 (faer) errors {} order {p:.3}", common::sci(&errs));
    assert!((p - 2.0).abs() < 0.15, "order {p}");
}

#[test]
fn bad_settings_and_inputs_are_errors() {
    let field = |s: NewmarkSettings| match Newmark::new(s) {
        Err(IntegrationError::InvalidSetting { field, .. }) => field,
        other => panic!("expected InvalidSetting, got {other:?}"),
    };
    let d = NewmarkSettings::default();
    assert_eq!(
        field(NewmarkSettings {
            dt: 0.0,
            ..d.clone()
        }),
        "dt"
    );
    assert_eq!(
        field(NewmarkSettings {
            dt: -1e-6,
            ..d.clone()
        }),
        "dt"
    );
    assert_eq!(
        field(NewmarkSettings {
            dt: f64::NAN,
            ..d.clone()
        }),
        "dt"
    );
    assert_eq!(
        field(NewmarkSettings {
            beta: 0.0,
            ..d.clone()
        }),
        "beta"
    );
    assert_eq!(
        field(NewmarkSettings {
            beta: f64::NAN,
            ..d.clone()
        }),
        "beta"
    );
    assert_eq!(
        field(NewmarkSettings {
            gamma: 0.3,
            ..d.clone()
        }),
        "gamma"
    );
    assert_eq!(
        field(NewmarkSettings {
            stride: 0,
            ..d.clone()
        }),
        "stride"
    );
    assert_eq!(
        field(NewmarkSettings {
            max_iterations: 0,
            ..d.clone()
        }),
        "max_iterations"
    );
    assert_eq!(
        field(NewmarkSettings {
            residual_tol: -1.0,
            ..d.clone()
        }),
        "residual_tol"
    );
    assert_eq!(
        field(NewmarkSettings {
            predictor_order: 3,
            ..d.clone()
        }),
        "predictor_order"
    );

    let mut sys = Sdof::new(1.0, 0.0, 0.0, 0.0);
    let mut nm = newmark(1e-3);
    let r = nm.integrate(&mut sys, 0.0, &[f64::NAN], &[0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(r, Err(IntegrationError::InvalidInput { field: "x0", .. })),
        "{r:?}"
    );
    let r = nm.integrate(
        &mut sys,
        0.0,
        &[0.0],
        &[f64::INFINITY],
        1.0,
        &mut NullObserver,
    );
    assert!(
        matches!(r, Err(IntegrationError::InvalidInput { field: "v0", .. })),
        "{r:?}"
    );
    let r = nm.integrate(&mut sys, 0.0, &[0.0, 1.0], &[0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(
            r,
            Err(IntegrationError::DimensionMismatch {
                field: "x0",
                expected: 1,
                actual: 2
            })
        ),
        "{r:?}"
    );
    let r = nm.integrate(&mut sys, 1.0, &[0.0], &[0.0], 0.5, &mut NullObserver);
    assert!(
        matches!(
            r,
            Err(IntegrationError::InvalidInput { field: "t_end", .. })
        ),
        "{r:?}"
    );

    // One Newton iteration cannot certify convergence on a nonlinear problem: error names t.
    let mut nm = Newmark::new(NewmarkSettings {
        dt: 1e-2,
        max_iterations: 1,
        ..Default::default()
    })
    .unwrap();
    let mut chain = CubicChain { n: 2 };
    match nm.integrate(
        &mut chain,
        0.0,
        &[0.1, 0.0],
        &[0.0, 0.0],
        1.0,
        &mut NullObserver,
    ) {
        Err(IntegrationError::NewtonDiverged {
            t,
            iterations,
            residual,
        }) => {
            assert!((t - 1e-2).abs() < 1e-15);
            assert_eq!(iterations, 1);
            assert!(residual > 0.0);
        }
        other => panic!("expected NewtonDiverged, got {other:?}"),
    }
    // Singular mass matrix.
    let mut zero_mass = Linear::new(1, vec![1.0], vec![0.0], vec![1.0]);
    zero_mass.m[0] = 0.0;
    let r = newmark(1e-3).integrate(&mut zero_mass, 0.0, &[1.0], &[0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(
            r,
            Err(IntegrationError::SingularMatrix { matrix: "mass", .. })
        ),
        "{r:?}"
    );
}

#[test]
fn defaults_are_the_documented_values() {
    let d = NewmarkSettings::default();
    assert_eq!((d.beta, d.gamma, d.dt, d.stride), (0.25, 0.5, 1e-6, 1));
    assert_eq!(
        (d.increment_tol, d.residual_tol, d.max_iterations),
        (1e-10, 1e-10, 20)
    );
    assert_eq!(
        (d.tangent, d.linear_solver),
        (Tangent::Analytic, LinearSolver::Auto)
    );
    assert_eq!(
        (d.convergence, d.predictor_order, d.newton_matrix),
        (
            Convergence::Increment,
            2,
            NewtonMatrix::Reused { refresh_steps: 20 }
        )
    );
    assert!(d.validate().is_ok());
}

/// Observer that counts calls, to show the trait is usable with user types.
struct Counter(usize);
impl SecondOrderObserver for Counter {
    fn observe(&mut self, _t: f64, _x: &[f64], _v: &[f64], _a: &[f64]) {
        self.0 += 1;
    }
}

#[test]
fn initial_acceleration_solves_equation_of_motion() {
    let mut sys = Sdof::new(3.0, 0.1, 2.0, 1.0);
    let mut first_a = f64::NAN;
    let mut count = Counter(0);
    newmark(0.01)
        .integrate(&mut sys, 0.0, &[0.5], &[1.0], 0.1, &mut count)
        .unwrap();
    assert_eq!(count.0, 11);
    newmark(0.01)
        .integrate(
            &mut sys,
            0.0,
            &[0.5],
            &[1.0],
            0.0,
            &mut |_t: f64, _x: &[f64], _v: &[f64], a: &[f64]| first_a = a[0],
        )
        .unwrap();
    let expected = 2.0 - sys.c * 1.0 - sys.k * 0.5;
    assert!((first_a - expected).abs() < 1e-14);
}

/// Newton iterations per step of the cubic chain (dim 3) under `settings`, and its record.
fn chain_iterations(settings: NewmarkSettings) -> (f64, usize, SecondOrderRecorder) {
    let n = 3;
    let mut sys = CubicChain { n };
    let x0: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 + 1.0).sin()).collect();
    let v0: Vec<f64> = (0..n).map(|i| 0.2 * (i as f64 * 0.7).cos()).collect();
    let mut rec = SecondOrderRecorder::with_capacity(n, 2001);
    let st = Newmark::new(settings)
        .unwrap()
        .integrate(&mut sys, 0.0, &x0, &v0, 2.0, &mut rec)
        .unwrap();
    (
        st.newton_iterations as f64 / st.steps as f64,
        st.max_newton_iterations,
        rec,
    )
}

/// The convergence test and the predictor change how many Newton iterations a step takes, not
/// where it converges: every combination lands on the same solution of the nonlinear chain to
/// far below the 1e-10 increment tolerance, and the extrapolating predictor with the increment
/// test needs one iteration on most steps.
#[test]
fn convergence_test_and_predictor_change_iterations_not_the_solution() {
    let base = NewmarkSettings {
        dt: 1e-3,
        ..Default::default()
    };
    let reference = NewmarkSettings {
        convergence: Convergence::IncrementAndResidual,
        newton_matrix: NewtonMatrix::Current,
        predictor_order: 0,
        increment_tol: 1e-14,
        residual_tol: 1e-14,
        ..base.clone()
    };
    let (it_ref, _, rec_ref) = chain_iterations(reference);
    let scale = rec_ref.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut per_step = Vec::new();
    for newton_matrix in [
        NewtonMatrix::Current,
        NewtonMatrix::Lagged,
        NewtonMatrix::Reused { refresh_steps: 20 },
    ] {
        for convergence in [Convergence::Increment, Convergence::IncrementAndResidual] {
            for predictor_order in 0..=2 {
                let (it, max_it, rec) = chain_iterations(NewmarkSettings {
                    convergence,
                    predictor_order,
                    newton_matrix,
                    ..base.clone()
                });
                let d = rec
                    .x
                    .iter()
                    .zip(&rec_ref.x)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                eprintln!(
                    "{newton_matrix:?}, {convergence:?}, predictor order {predictor_order}: \
                     {it:.3} iterations per step (max {max_it}), max |x - reference| = {d:.2e} \
                     (scale {scale:.2e})"
                );
                // Newton with the current tangent converges quadratically: round-off. The
                // lagged tangent converges linearly; what it leaves is bounded by the
                // increment tolerance (1e-10 relative).
                let bound = match newton_matrix {
                    NewtonMatrix::Current => 1e-14,
                    NewtonMatrix::Lagged | NewtonMatrix::Reused { .. } => 1e-10,
                };
                assert!(
                    d <= bound * scale,
                    "{newton_matrix:?} {convergence:?} {predictor_order}: {d:e}"
                );
                if newton_matrix == NewtonMatrix::Current {
                    per_step.push((convergence, predictor_order, it));
                }
            }
        }
    }
    eprintln!("reference (both tests at 1e-14, order 0): {it_ref:.3} iterations per step");
    let get = |c, p| per_step.iter().find(|x| x.0 == c && x.1 == p).map(|x| x.2);
    let one = get(Convergence::Increment, 2).unwrap();
    // Mostly one iteration with the default; the residual test forces at least two.
    assert!(one <= 1.15, "default: {one} iterations per step");
    assert!(get(Convergence::IncrementAndResidual, 2).unwrap() >= 2.0);
    // Extrapolation helps: order 2 needs fewer iterations than taking a_n.
    assert!(one < get(Convergence::Increment, 0).unwrap());
}

/// [`CubicChain`] counting the evaluations that form the tangent.
struct TangentCounter {
    inner: CubicChain,
    forces: std::cell::Cell<usize>,
    tangents: std::cell::Cell<usize>,
}

impl SecondOrderSystem for TangentCounter {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn mass(&self, m: &mut [f64]) {
        self.inner.mass(m);
    }
    fn damping(&self, c: &mut [f64]) {
        self.inner.damping(c);
    }
    fn internal_force(&self, t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        self.forces.set(self.forces.get() + 1);
        if k.is_some() {
            self.tangents.set(self.tangents.get() + 1);
        }
        self.inner.internal_force(t, x, f, k);
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        self.inner.external_force(t, f);
    }
}

/// `Reused { refresh_steps: r }` forms the tangent on the first evaluation, every r steps and
/// on every second iteration of a step, and no more often; `Lagged` forms it on every
/// evaluation. Both land on the same solution (to the increment tolerance).
#[test]
fn reused_tangent_is_formed_every_refresh_steps() {
    let run = |newton_matrix| {
        let mut sys = TangentCounter {
            inner: CubicChain { n: 3 },
            forces: std::cell::Cell::new(0),
            tangents: std::cell::Cell::new(0),
        };
        let x0 = [0.1, 0.05, -0.02];
        let mut rec = SecondOrderRecorder::with_capacity(3, 2001);
        let settings = NewmarkSettings {
            dt: 1e-3,
            newton_matrix,
            ..Default::default()
        };
        let st = Newmark::new(settings)
            .unwrap()
            .integrate(&mut sys, 0.0, &x0, &[0.0; 3], 2.0, &mut rec)
            .unwrap();
        (st, sys.forces.get(), sys.tangents.get(), rec)
    };
    let (st_l, f_l, t_l, rec_l) = run(NewmarkSettings::default().newton_matrix);
    let (st_lag, f_lag, t_lag, rec_lag) = run(NewtonMatrix::Lagged);
    // The default is Reused { refresh_steps: 20 }.
    let second_iterations = st_l.newton_iterations - st_l.steps;
    eprintln!(
        "reused: {} steps, {f_l} forces, {t_l} tangents ({second_iterations} second iterations); \
         lagged: {f_lag} forces, {t_lag} tangents",
        st_l.steps
    );
    // Lagged forms the tangent at every evaluation but the initial acceleration's.
    assert_eq!(t_lag + 1, f_lag);
    assert!(t_l >= st_l.steps / 20, "{t_l}");
    assert!(t_l <= st_l.steps / 20 + second_iterations + 2, "{t_l}");
    assert!(t_l * 5 < t_lag, "{t_l} vs {t_lag}");
    assert_eq!(st_l.newton_iterations, st_lag.newton_iterations);
    let scale = rec_lag.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = rec_l
        .x
        .iter()
        .zip(&rec_lag.x)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(d <= 1e-10 * scale, "{d:e}");
    assert!(NewmarkSettings {
        newton_matrix: NewtonMatrix::Reused { refresh_steps: 0 },
        ..Default::default()
    }
    .validate()
    .is_err_and(|e| e.to_string().contains("refresh_steps")));
}
