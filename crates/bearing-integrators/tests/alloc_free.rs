//! Proof that `integrate` allocates nothing after set-up: a counting global allocator (per
//! thread, so parallel tests do not interfere) around warmed-up runs of both integrators, on the
//! small-dimension path, the faer path, breakpoints and dense output.
#![allow(clippy::needless_range_loop)]

mod common;

use bearing_integrators::{
    FirstOrderRecorder, LinearSolver, Newmark, NewmarkSettings, NullObserver, OutputGrid, Rk45,
    Rk45Settings, SecondOrderRecorder, SecondOrderSystem,
};
use bearing_testkit::counting_alloc::{count, CountingAlloc};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;
/// 2-DOF oscillator with a Hertzian δ^{3/2} contact and stiffness-modulating breakpoints.
struct Hertz {
    factor: f64,
}

impl SecondOrderSystem for Hertz {
    fn dim(&self) -> usize {
        2
    }
    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&[1.0, 0.0, 0.0, 0.5]);
    }
    fn damping(&self, c: &mut [f64]) {
        c.copy_from_slice(&[20.0, -5.0, -5.0, 10.0]);
    }
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let kh = 1e6 * self.factor;
        let d = (x[0] - x[1] + 1e-3).max(0.0);
        let fc = kh * d * d.sqrt();
        let dk = 1.5 * kh * d.sqrt();
        f[0] = fc;
        f[1] = -fc + 1e4 * x[1];
        if let Some(k) = k {
            k.copy_from_slice(&[dk, -dk, -dk, dk + 1e4]);
        }
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f[0] = 30.0 + 5.0 * (300.0 * t).sin();
        f[1] = 0.0;
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let period = 0.013_713;
        Some(((t / period).floor() + 1.0) * period)
    }
    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        let mid = 0.5 * (t_start + t_end);
        self.factor = if (mid / 0.013_713).floor() as i64 % 2 == 0 {
            1.0
        } else {
            0.8
        };
    }
}

#[test]
fn newmark_integrate_allocates_nothing_after_warm_up() {
    for solver in [LinearSolver::Auto, LinearSolver::Faer] {
        let mut nm = Newmark::new(NewmarkSettings {
            dt: 1e-5,
            linear_solver: solver,
            ..Default::default()
        })
        .unwrap();
        let mut sys = Hertz { factor: 1.0 };
        let mut rec = SecondOrderRecorder::with_capacity(2, 20_001);
        nm.integrate(&mut sys, 0.0, &[0.0, 0.0], &[0.0, 0.0], 0.01, &mut rec)
            .unwrap();
        rec.clear();
        let (stats, allocs) = count(|| {
            nm.integrate(&mut sys, 0.0, &[0.0, 0.0], &[0.0, 0.0], 0.2, &mut rec)
                .unwrap()
        });
        eprintln!("newmark {solver:?}: {allocs} allocations over {stats:?}");
        assert_eq!(rec.len(), 20_001);
        assert!(stats.breakpoints_crossed > 10);
        assert_eq!(allocs, 0, "{solver:?}");
        let (_, allocs) = count(|| {
            nm.integrate(
                &mut sys,
                0.0,
                &[0.0, 0.0],
                &[0.0, 0.0],
                0.05,
                &mut NullObserver,
            )
            .unwrap()
        });
        assert_eq!(allocs, 0);
    }
    // The counter works: a fresh integrator allocates its scratch on first use (faer path).
    let mut nm = Newmark::new(NewmarkSettings {
        linear_solver: LinearSolver::Faer,
        dt: 1e-4,
        ..Default::default()
    })
    .unwrap();
    let mut sys = Hertz { factor: 1.0 };
    let (_, allocs) = count(|| {
        nm.integrate(
            &mut sys,
            0.0,
            &[0.0, 0.0],
            &[0.0, 0.0],
            0.01,
            &mut NullObserver,
        )
        .unwrap()
    });
    assert!(allocs > 0);
}

/// y' = −k y + sin t with k switching at periodic breakpoints.
struct Switching {
    k: f64,
}

impl bearing_integrators::FirstOrderSystem for Switching {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -self.k * y[0] + t.sin();
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Some(((t / 0.37).floor() + 1.0) * 0.37)
    }
    fn enter_segment(&mut self, a: f64, b: f64) {
        self.k = if ((0.5 * (a + b)) / 0.37).floor() as i64 % 2 == 0 {
            1.0
        } else {
            5.0
        };
    }
}

#[test]
fn rk45_with_breakpoints_allocates_nothing_after_warm_up() {
    let mut sys = Switching { k: 1.0 };
    let mut rk = Rk45::new(Rk45Settings {
        output: OutputGrid::Uniform {
            start_s: 0.0,
            interval_s: 0.01,
        },
        ..Default::default()
    })
    .unwrap();
    let mut rec = FirstOrderRecorder::with_capacity(1, 1001);
    rk.integrate(&mut sys, 0.0, &[1.0], 1.0, &mut rec).unwrap();
    rec.clear();
    let (stats, allocs) = count(|| rk.integrate(&mut sys, 0.0, &[1.0], 10.0, &mut rec).unwrap());
    eprintln!("rk45 with breakpoints: {allocs} allocations over {stats:?}");
    assert_eq!(stats.breakpoints_crossed, 27);
    assert_eq!(rec.len(), 1001);
    assert_eq!(allocs, 0);
}

#[test]
fn rk45_integrate_allocates_nothing_after_warm_up() {
    let mut sys = common::Sdof::new(20.0, 0.05, 1.0, 13.0);
    for output in [
        OutputGrid::Steps,
        OutputGrid::Uniform {
            start_s: 0.0,
            interval_s: 1e-3,
        },
    ] {
        let mut rk = Rk45::new(Rk45Settings {
            rtol: 1e-9,
            atol: 1e-12,
            output,
            ..Default::default()
        })
        .unwrap();
        let mut rec = FirstOrderRecorder::with_capacity(2, 20_000);
        rk.integrate(&mut sys, 0.0, &[1.0, 0.0], 0.1, &mut rec)
            .unwrap();
        rec.clear();
        let (stats, allocs) = count(|| {
            rk.integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, &mut rec)
                .unwrap()
        });
        eprintln!("rk45 {output:?}: {allocs} allocations over {stats:?}");
        assert!(stats.accepted > 1000);
        assert_eq!(allocs, 0, "{output:?}");
    }
}
