//! Dormand–Prince 5(4): analytic solutions, measured order, dense output, Arenstorf orbit,
//! breakpoints and input validation.
#![allow(clippy::needless_range_loop)]

mod common;

use bearing_integrators::{
    DenseDerivative, FirstOrderRecorder, FirstOrderSystem, IntegrationError, NullObserver,
    OutputGrid, Rk45, Rk45Settings,
};
use common::{order, sci, sdof_exact, Sdof};
use std::f64::consts::PI;

/// Settings that make every step accepted with size exactly `h` (fixed-step DOPRI5).
fn fixed(h: f64) -> Rk45Settings {
    Rk45Settings {
        rtol: 1e12,
        atol: 1e12,
        h_init: Some(h),
        h_max: Some(h),
        ..Default::default()
    }
}

#[test]
fn analytic_oscillators_within_tolerance() {
    let omega = 2.0 * PI;
    for (zeta, force, big_omega, name) in [
        (0.0, 0.0, 0.0, "undamped"),
        (0.1, 0.0, 0.0, "damped"),
        (0.05, 3.0, 1.3 * omega, "forced"),
    ] {
        let mut sys = Sdof::new(omega, zeta, force, big_omega);
        let (x0, v0) = (0.3, -1.1);
        let mut rk = Rk45::new(Rk45Settings {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        })
        .unwrap();
        let mut err = 0.0f64;
        let stats = rk
            .integrate(
                &mut sys,
                0.0,
                &[x0, v0],
                5.0,
                &mut |t: f64, y: &[f64], _d: &[f64]| {
                    let (xe, ve) = sdof_exact(omega, zeta, force, big_omega, x0, v0, t);
                    err = err.max((y[0] - xe).abs()).max((y[1] - ve).abs() / omega);
                },
            )
            .unwrap();
        eprintln!("rk45 {name}: max error {err:.3e}, {stats:?}");
        // Global error of a 5(4) pair at rtol 1e-10 over 5 periods: a few 1e-9 of amplitude ~1.
        assert!(err < 1e-8, "{name}: {err}");
        assert!(err > 1e-14, "{name}: suspiciously exact");
        assert_eq!(stats.evaluations, 6 * (stats.accepted + stats.rejected) + 2);
    }
}

#[test]
fn fixed_step_order_is_five() {
    let omega = 2.0 * PI;
    let mut sys = Sdof::new(omega, 0.05, 3.0, 1.3 * omega);
    let (x0, v0) = (0.3, -1.1);
    let t_end = 2.0;
    let (xe, ve) = sdof_exact(omega, 0.05, 3.0, 1.3 * omega, x0, v0, t_end);
    let ns = [40usize, 80, 160, 320];
    let hs: Vec<f64> = ns.iter().map(|&n| t_end / n as f64).collect();
    let mut errs = Vec::new();
    for (&n, &h) in ns.iter().zip(&hs) {
        let mut rk = Rk45::new(fixed(h)).unwrap();
        let stats = rk
            .integrate(&mut sys, 0.0, &[x0, v0], t_end, &mut NullObserver)
            .unwrap();
        assert_eq!(stats.accepted, n);
        assert_eq!(stats.rejected, 0);
        let y = rk.last_y();
        errs.push((y[0] - xe).abs().max((y[1] - ve).abs() / omega));
    }
    let p = order(&hs, &errs);
    eprintln!("rk45 fixed-step errors {} order {p:.3}", sci(&errs));
    assert!((p - 5.0).abs() < 0.3, "order {p}");
}

#[test]
fn tolerance_sweep_error_follows_tolerance() {
    // Error vs rtol: for a 5(4) pair with local extrapolation the global error scales like
    // tol^(5/5)=tol^1 to first approximation (Hairer §II.4): measure the slope.
    let omega = 2.0 * PI;
    let mut sys = Sdof::new(omega, 0.05, 0.0, 0.0);
    let (x0, v0) = (1.0, 0.0);
    let (xe, ve) = sdof_exact(omega, 0.05, 0.0, 0.0, x0, v0, 3.0);
    let tols = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let mut errs = Vec::new();
    let mut steps = Vec::new();
    for &tol in &tols {
        let mut rk = Rk45::new(Rk45Settings {
            rtol: tol,
            atol: tol,
            ..Default::default()
        })
        .unwrap();
        let st = rk
            .integrate(&mut sys, 0.0, &[x0, v0], 3.0, &mut NullObserver)
            .unwrap();
        let y = rk.last_y();
        errs.push((y[0] - xe).abs().max((y[1] - ve).abs() / omega));
        steps.push(st.accepted as f64);
    }
    let slope = order(&tols, &errs);
    // error vs work: err ∝ N^-5 for a 5th-order method
    let p = -order(&steps, &errs);
    eprintln!(
        "rk45 tolerance sweep errors {} slope vs tol {slope:.3}, order vs steps {p:.3}",
        sci(&errs)
    );
    assert!(slope > 0.8 && slope < 1.2, "slope {slope}");
    assert!(p > 4.0, "order from tolerance sweep {p}");
}

/// Restricted three-body problem (Arenstorf orbit), Hairer, Nørsett & Wanner I, eq. (0.1) of
/// §II.0, with the initial values of their Fig. 0.1.
struct Arenstorf;
const MU: f64 = 0.012277471;
#[allow(clippy::excessive_precision)] // digits as published by Hairer et al.
const ARENSTORF_T: f64 = 17.065_216_560_157_962_558_891_720_624_9;
#[allow(clippy::excessive_precision)]
const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_24];

impl FirstOrderSystem for Arenstorf {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        let mup = 1.0 - MU;
        let d1 = ((y[0] + MU).powi(2) + y[1].powi(2)).powf(1.5);
        let d2 = ((y[0] - mup).powi(2) + y[1].powi(2)).powf(1.5);
        d[0] = y[2];
        d[1] = y[3];
        d[2] = y[0] + 2.0 * y[3] - mup * (y[0] + MU) / d1 - MU * (y[0] - mup) / d2;
        d[3] = y[1] - 2.0 * y[2] - mup * y[1] / d1 - MU * y[1] / d2;
    }
}

#[test]
fn arenstorf_orbit_closes_after_one_period() {
    let mut errs = Vec::new();
    for rtol in [1e-8, 1e-10] {
        let mut rk = Rk45::new(Rk45Settings {
            rtol,
            atol: rtol,
            ..Default::default()
        })
        .unwrap();
        let st = rk
            .integrate(
                &mut Arenstorf,
                0.0,
                &ARENSTORF_Y0,
                ARENSTORF_T,
                &mut NullObserver,
            )
            .unwrap();
        let y = rk.last_y();
        let err = ((y[0] - ARENSTORF_Y0[0]).powi(2) + (y[1] - ARENSTORF_Y0[1]).powi(2)).sqrt();
        eprintln!("arenstorf rtol {rtol:e}: position error {err:.3e}, {st:?}");
        errs.push((err, st));
    }
    // The orbit passes close to the moon; errors are amplified ~1e3–1e4 over one period.
    // Measured: see the log; rtol 1e-10 must close the orbit to 1e-5 and improve on 1e-8.
    let (e10, st10) = errs[1];
    assert!(e10 < 1e-5, "rtol 1e-10 error {e10}");
    assert!(e10 < errs[0].0 / 10.0);
    // Hairer reports ~ 1e3 steps for DOPRI5 at tol 1e-10 (order of magnitude).
    assert!(st10.accepted > 300 && st10.accepted < 3000, "{st10:?}");
}

#[test]
fn dense_output_equals_step_values_and_is_fourth_order() {
    let omega = 2.0 * PI;
    let mut sys = Sdof::new(omega, 0.05, 3.0, 1.3 * omega);
    let (x0, v0) = (0.3, -1.1);
    // One step of size h from the exact initial value; samples at θ = 0, 0.3, 0.6, (0.9) and the
    // step end. The interpolation error at interior points must scale like h^5 (a 4th-order
    // continuous extension); the step value like h^6 (5th-order local error).
    let hs = [0.04, 0.02, 0.01, 0.005];
    let mut e_dense = Vec::new();
    let mut e_end = Vec::new();
    let mut e_deriv = Vec::new();
    for &h in &hs {
        for derivative in [DenseDerivative::Evaluate, DenseDerivative::Interpolate] {
            let mut rk = Rk45::new(Rk45Settings {
                output: OutputGrid::Uniform {
                    start_s: 0.0,
                    interval_s: 0.3 * h,
                },
                derivative,
                ..fixed(h)
            })
            .unwrap();
            let mut rec = FirstOrderRecorder::with_capacity(2, 8);
            rk.integrate(&mut sys, 0.0, &[x0, v0], h, &mut rec).unwrap();
            assert_eq!(rec.len(), 4, "samples at 0, 0.3h, 0.6h, 0.9h");
            let mut ed = 0.0f64;
            let mut edd = 0.0f64;
            for (i, &t) in rec.t.iter().enumerate().skip(1) {
                let (xe, ve) = sdof_exact(omega, 0.05, 3.0, 1.3 * omega, x0, v0, t);
                ed = ed.max((rec.y[2 * i] - xe).abs());
                edd = edd.max((rec.dydt[2 * i] - ve).abs());
            }
            if derivative == DenseDerivative::Evaluate {
                e_dense.push(ed);
                let (xe, _) = sdof_exact(omega, 0.05, 3.0, 1.3 * omega, x0, v0, h);
                e_end.push((rk.last_y()[0] - xe).abs());
            } else {
                e_deriv.push(edd);
            }
        }
    }
    let p_dense = order(&hs, &e_dense);
    let p_end = order(&hs, &e_end);
    let p_deriv = order(&hs, &e_deriv);
    eprintln!(
        "dense interior error {} slope {p_dense:.3} (order {:.2})",
        sci(&e_dense),
        p_dense - 1.0
    );
    eprintln!("step end error {} slope {p_end:.3}", sci(&e_end));
    eprintln!(
        "interpolated derivative error {} slope {p_deriv:.3}",
        sci(&e_deriv)
    );
    assert!((p_dense - 5.0).abs() < 0.3, "dense slope {p_dense}");
    assert!((p_end - 6.0).abs() < 0.4, "end slope {p_end}");
    assert!(p_deriv > 3.7, "derivative slope {p_deriv}");

    // Samples landing on step points equal the step values bit for bit.
    let h = 0.05;
    let mut steps = FirstOrderRecorder::default();
    Rk45::new(fixed(h))
        .unwrap()
        .integrate(&mut sys, 0.0, &[x0, v0], 1.0, &mut steps)
        .unwrap();
    let mut grid = FirstOrderRecorder::default();
    Rk45::new(Rk45Settings {
        output: OutputGrid::Uniform {
            start_s: 0.0,
            interval_s: h / 4.0,
        },
        ..fixed(h)
    })
    .unwrap()
    .integrate(&mut sys, 0.0, &[x0, v0], 1.0, &mut grid)
    .unwrap();
    assert_eq!(grid.len(), 81);
    for (i, &t) in steps.t.iter().enumerate() {
        let j = 4 * i;
        assert!((grid.t[j] - t).abs() < 1e-15, "{} vs {t}", grid.t[j]);
        assert_eq!(
            grid.y[2 * j..2 * j + 2],
            steps.y[2 * i..2 * i + 2],
            "t = {t}"
        );
        assert_eq!(
            grid.dydt[2 * j..2 * j + 2],
            steps.dydt[2 * i..2 * i + 2],
            "t = {t}"
        );
    }
    // Grid times by multiplication, not accumulation.
    for (k, &t) in grid.t.iter().enumerate() {
        assert_eq!(t, k as f64 * (h / 4.0));
    }
}

/// y' = −k(t) y with k jumping at breakpoints; the exact solution is piecewise exponential.
struct Decay {
    bps: Vec<f64>,
    honour: bool,
    k: f64,
    segments: Vec<(f64, f64)>,
}

impl Decay {
    fn k_at(&self, t: f64) -> f64 {
        if self.bps.iter().filter(|&&b| b <= t).count() % 2 == 0 {
            1.0
        } else {
            30.0
        }
    }
}

impl FirstOrderSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        let k = if self.honour { self.k } else { self.k_at(t) };
        d[0] = -k * y[0];
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        if self.honour {
            self.bps.iter().copied().find(|&b| b > t)
        } else {
            None
        }
    }
    fn enter_segment(&mut self, a: f64, b: f64) {
        self.segments.push((a, b));
        self.k = self.k_at(0.5 * (a + b));
    }
}

#[test]
fn breakpoints_are_landed_on_and_restart_the_method() {
    let bps = vec![0.1234, 0.3, 0.55555, 0.8];
    let exact = |t_end: f64| {
        let mut y = 1.0f64;
        let mut t = 0.0;
        let sys = Decay {
            bps: bps.clone(),
            honour: false,
            k: 0.0,
            segments: vec![],
        };
        for e in bps.iter().copied().filter(|&b| b < t_end).chain([t_end]) {
            y *= (-sys.k_at(0.5 * (t + e)) * (e - t)).exp();
            t = e;
        }
        y
    };
    let mut sys = Decay {
        bps: bps.clone(),
        honour: true,
        k: 0.0,
        segments: vec![],
    };
    let mut rec = FirstOrderRecorder::default();
    let mut rk = Rk45::new(Rk45Settings {
        rtol: 1e-10,
        atol: 1e-14,
        ..Default::default()
    })
    .unwrap();
    let st = rk.integrate(&mut sys, 0.0, &[1.0], 1.0, &mut rec).unwrap();
    assert_eq!(st.breakpoints_crossed, 4);
    for &b in &bps {
        assert!(rec.t.contains(&b), "breakpoint {b} not landed on exactly");
        // The sample at a breakpoint is the left limit: dydt = −k_left·y.
        let i = rec.t.iter().position(|&t| t == b).unwrap();
        let k_left = sys.k_at(b - 1e-9);
        assert!((rec.dydt[i] + k_left * rec.y[i]).abs() < 1e-12 * rec.y[i].abs());
    }
    let segs: Vec<(f64, f64)> = sys.segments.clone();
    assert_eq!(
        segs,
        vec![
            (0.0, 0.1234),
            (0.1234, 0.3),
            (0.3, 0.55555),
            (0.55555, 0.8),
            (0.8, 1.0)
        ]
    );
    let err_h = (rk.last_y()[0] - exact(1.0)).abs() / exact(1.0);
    // Re-evaluation at each breakpoint: one extra evaluation per breakpoint.
    assert_eq!(st.evaluations, 6 * (st.accepted + st.rejected) + 2 + 4);

    // Same problem without declared breakpoints: the controller has to find the jumps itself.
    let mut blind = Decay {
        bps: bps.clone(),
        honour: false,
        k: 0.0,
        segments: vec![],
    };
    let st_b = rk
        .integrate(&mut blind, 0.0, &[1.0], 1.0, &mut NullObserver)
        .unwrap();
    let err_b = (rk.last_y()[0] - exact(1.0)).abs() / exact(1.0);
    eprintln!("decay with breakpoints: rel error {err_h:.2e}, {st:?}");
    eprintln!("decay blind:            rel error {err_b:.2e}, {st_b:?}");
    assert!(err_h < 1e-9, "{err_h}");
    assert!(
        st_b.rejected > st.rejected,
        "blind run should reject steps at the jumps"
    );
}

#[test]
fn uniform_grid_ends_at_t_end_and_dense_matches_exact() {
    let omega = 2.0 * PI;
    let mut sys = Sdof::new(omega, 0.05, 0.0, 0.0);
    let mut rk = Rk45::new(Rk45Settings {
        rtol: 1e-9,
        atol: 1e-12,
        output: OutputGrid::Uniform {
            start_s: 0.0,
            interval_s: 0.001,
        },
        ..Default::default()
    })
    .unwrap();
    let mut rec = FirstOrderRecorder::with_capacity(2, 1001);
    let st = rk
        .integrate(&mut sys, 0.0, &[1.0, 0.0], 1.0, &mut rec)
        .unwrap();
    assert_eq!(rec.len(), 1001);
    assert_eq!(*rec.t.last().unwrap(), 1000.0 * 0.001);
    let mut e = 0.0f64;
    let mut ed = 0.0f64;
    for (i, &t) in rec.t.iter().enumerate() {
        let (xe, ve) = sdof_exact(omega, 0.05, 0.0, 0.0, 1.0, 0.0, t);
        e = e.max((rec.y[2 * i] - xe).abs());
        // Evaluate mode: dydt[0] = f(t, y)[0] = y[1] exactly
        ed = ed.max((rec.dydt[2 * i] - rec.y[2 * i + 1]).abs());
        let _ = ve;
    }
    eprintln!(
        "dense grid max error {e:.3e} ({} steps for 1001 samples)",
        st.accepted
    );
    assert!(e < 1e-7);
    assert_eq!(ed, 0.0);
    assert!(st.accepted < 200);
}

#[test]
fn bad_settings_and_inputs_are_errors() {
    let field = |s: Rk45Settings| match Rk45::new(s) {
        Err(IntegrationError::InvalidSetting { field, .. }) => field,
        other => panic!("expected InvalidSetting, got {other:?}"),
    };
    let d = Rk45Settings::default();
    assert_eq!(
        field(Rk45Settings {
            rtol: 0.0,
            ..d.clone()
        }),
        "rtol"
    );
    assert_eq!(
        field(Rk45Settings {
            rtol: -1e-6,
            ..d.clone()
        }),
        "rtol"
    );
    assert_eq!(
        field(Rk45Settings {
            rtol: f64::NAN,
            ..d.clone()
        }),
        "rtol"
    );
    assert_eq!(
        field(Rk45Settings {
            atol: -1.0,
            ..d.clone()
        }),
        "atol"
    );
    assert_eq!(
        field(Rk45Settings {
            atol: f64::NAN,
            ..d.clone()
        }),
        "atol"
    );
    assert_eq!(
        field(Rk45Settings {
            h_init: Some(0.0),
            ..d.clone()
        }),
        "h_init"
    );
    assert_eq!(
        field(Rk45Settings {
            safety: 1.5,
            ..d.clone()
        }),
        "safety"
    );
    assert_eq!(
        field(Rk45Settings {
            atol_per_component: Some(vec![1e-6, f64::NAN]),
            ..d.clone()
        }),
        "atol_per_component"
    );
    assert_eq!(
        field(Rk45Settings {
            output: OutputGrid::Uniform {
                start_s: 0.0,
                interval_s: 0.0
            },
            ..d.clone()
        }),
        "output.interval_s"
    );

    let mut rk = Rk45::new(d.clone()).unwrap();
    let mut sys = Sdof::new(1.0, 0.0, 0.0, 0.0);
    let r = rk.integrate(&mut sys, 0.0, &[f64::NAN, 0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(r, Err(IntegrationError::InvalidInput { field: "y0", .. })),
        "{r:?}"
    );
    let r = rk.integrate(&mut sys, 0.0, &[0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(
            r,
            Err(IntegrationError::DimensionMismatch { field: "y0", .. })
        ),
        "{r:?}"
    );
    let mut rk = Rk45::new(Rk45Settings {
        atol_per_component: Some(vec![1.0; 3]),
        ..d.clone()
    })
    .unwrap();
    let r = rk.integrate(&mut sys, 0.0, &[0.0, 0.0], 1.0, &mut NullObserver);
    assert!(
        matches!(
            r,
            Err(IntegrationError::DimensionMismatch {
                field: "atol_per_component",
                ..
            })
        ),
        "{r:?}"
    );

    // Finite-time blow-up y' = y², y(0) = 1 at t = 1: step size underflow or non-finite, at t < 1.
    struct Blow;
    impl FirstOrderSystem for Blow {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[0] * y[0];
        }
    }
    let mut rk = Rk45::new(d.clone()).unwrap();
    match rk.integrate(&mut Blow, 0.0, &[1.0], 2.0, &mut NullObserver) {
        Err(IntegrationError::StepSizeUnderflow { t, .. })
        | Err(IntegrationError::NonFinite { t }) => {
            // the numerical solution blows up within the tolerance of the exact t = 1
            assert!((t - 1.0).abs() < 1e-3, "t = {t}");
        }
        other => panic!("expected underflow, got {other:?}"),
    }
    let mut rk = Rk45::new(Rk45Settings {
        max_steps: 10,
        ..d.clone()
    })
    .unwrap();
    let r = rk.integrate(&mut sys, 0.0, &[1.0, 0.0], 100.0, &mut NullObserver);
    assert!(
        matches!(r, Err(IntegrationError::MaxSteps { max_steps: 10, .. })),
        "{r:?}"
    );
    // h_min larger than what the problem needs.
    let mut rk = Rk45::new(Rk45Settings {
        h_min: 0.5,
        h_init: Some(0.5),
        rtol: 1e-10,
        atol: 1e-12,
        ..d
    })
    .unwrap();
    let r = rk.integrate(
        &mut Sdof::new(2.0 * PI, 0.0, 0.0, 0.0),
        0.0,
        &[1.0, 0.0],
        10.0,
        &mut NullObserver,
    );
    assert!(
        matches!(r, Err(IntegrationError::StepSizeUnderflow { .. })),
        "{r:?}"
    );
}
