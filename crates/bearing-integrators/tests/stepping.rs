//! The stepping API against `integrate` (bit for bit) and against analytic solutions.
#![allow(clippy::needless_range_loop)]

mod common;

use bearing_integrators::{
    DenseDerivative, FirstOrderRecorder, FirstOrderSystem, IntegrationError, OutputGrid, Rk45,
    Rk45Settings,
};
use common::{order, sci, sdof_exact, Sdof};
use std::f64::consts::PI;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// y' = −λ y, y(0) = 1: y = e^{−λt}.
struct Decay(f64);

impl FirstOrderSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -self.0 * y[0];
    }
}

/// y' = −y with the rate switching to −3y on [0.4, 0.7) (breakpoints at 0.4 and 0.7).
struct Switching {
    rate: f64,
}

impl Switching {
    fn rate_at(t: f64) -> f64 {
        if (0.4..0.7).contains(&t) {
            3.0
        } else {
            1.0
        }
    }
    fn exact(t: f64) -> f64 {
        let rate_time = t.min(0.4) + 3.0 * (t.min(0.7) - 0.4).max(0.0) + (t - 0.7).max(0.0);
        (-rate_time).exp()
    }
}

impl FirstOrderSystem for Switching {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -self.rate * y[0];
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        [0.4, 0.7].into_iter().find(|&b| b > t)
    }
    fn enter_segment(&mut self, a: f64, b: f64) {
        self.rate = Self::rate_at(0.5 * (a + b));
    }
}

fn rk(rtol: f64) -> Rk45 {
    Rk45::new(Rk45Settings {
        rtol,
        atol: 1e-12,
        ..Default::default()
    })
    .unwrap()
}

/// Steps of the stepper to the end give the states `integrate` reports at its step ends, bit
/// for bit, with the same counters.
#[test]
fn rk45_stepping_to_the_end_equals_integrate_bit_for_bit() {
    let omega = 2.0 * PI;
    let y0 = [0.3, -1.1];
    let mut sys = Sdof::new(omega, 0.05, 3.0, 1.3 * omega);
    let mut rec = FirstOrderRecorder::default();
    let st = rk(1e-9)
        .integrate(&mut sys, 0.0, &y0, 3.0, &mut rec)
        .unwrap();
    let mut rk = rk(1e-9);
    let mut sys = Sdof::new(omega, 0.05, 3.0, 1.3 * omega);
    let mut stepper = rk.stepper(&mut sys, 0.0, &y0, 3.0).unwrap();
    let (mut t, mut y, mut d) = (
        vec![stepper.t()],
        stepper.y().to_vec(),
        stepper.dydt().to_vec(),
    );
    while stepper.t() < 3.0 {
        t.push(stepper.step().unwrap());
        y.extend_from_slice(stepper.y());
        d.extend_from_slice(stepper.dydt());
    }
    assert!(matches!(
        stepper.step(),
        Err(IntegrationError::StopTimeReached { t }) if t == 3.0
    ));
    let ss = stepper.stats();
    assert_eq!(
        (ss.accepted, ss.rejected, ss.evaluations),
        (st.accepted, st.rejected, st.evaluations)
    );
    assert!(st.accepted > 50, "{st:?}");
    assert_eq!(bits(&t), bits(&rec.t));
    assert_eq!(bits(&y), bits(&rec.y));
    assert_eq!(bits(&d), bits(&rec.dydt));
}

/// `interpolate` on the uniform grid gives `integrate`'s dense output bit for bit, across
/// breakpoints.
#[test]
fn rk45_interpolation_equals_the_dense_output_of_integrate() {
    let interval_s = 1e-3;
    let settings = Rk45Settings {
        rtol: 1e-8,
        atol: 1e-12,
        output: OutputGrid::Uniform {
            start_s: 0.0,
            interval_s,
        },
        derivative: DenseDerivative::Interpolate,
        ..Default::default()
    };
    let mut rec = FirstOrderRecorder::default();
    let mut sys = Switching { rate: 1.0 };
    let st = Rk45::new(settings.clone())
        .unwrap()
        .integrate(&mut sys, 0.0, &[1.0], 1.0, &mut rec)
        .unwrap();
    assert_eq!((st.breakpoints_crossed, rec.len()), (2, 1001));

    let mut rk = Rk45::new(settings).unwrap();
    let mut sys = Switching { rate: 1.0 };
    let mut stepper = rk.stepper(&mut sys, 0.0, &[1.0], 1.0).unwrap();
    let (mut k, mut y, mut d, mut worst) = (1usize, [0.0], [0.0], 0.0f64);
    while stepper.t() < 1.0 {
        let t_new = stepper.step().unwrap();
        // A sample within round-off of a step end belongs to that step (as in `integrate`).
        while k < 1001 && k as f64 * interval_s <= t_new + 1e-12 {
            let s = k as f64 * interval_s;
            stepper.interpolate(s, &mut y).unwrap();
            stepper.interpolate_dydt(s, &mut d).unwrap();
            worst = worst.max((y[0] - Switching::exact(s)).abs());
            assert_eq!(y[0].to_bits(), rec.y[k].to_bits(), "y at {s}");
            assert_eq!(d[0].to_bits(), rec.dydt[k].to_bits(), "dydt at {s}");
            k += 1;
        }
    }
    assert_eq!(k, 1001);
    assert_eq!(stepper.stats().breakpoints_crossed, 2);
    assert!(
        worst < 1e-7 && worst > 0.0,
        "dense output vs exact: {worst:e}"
    );
    assert!(matches!(
        stepper.interpolate(0.2, &mut y),
        Err(IntegrationError::OutsideLastStep { .. })
    ));
}

/// A stop time is landed on exactly, `step` then refuses to go on until the stop time is
/// moved, and the run continues from there (FSAL kept) to the exact solution.
#[test]
fn rk45_stop_times_are_landed_on_and_can_be_moved() {
    let mut rk = rk(1e-10);
    let mut sys = Switching { rate: 1.0 };
    let mut stepper = rk.stepper(&mut sys, 0.0, &[1.0], 0.55).unwrap();
    while stepper.t() < 0.55 {
        stepper.step().unwrap();
    }
    assert_eq!(stepper.t(), 0.55);
    assert!((stepper.y()[0] - Switching::exact(0.55)).abs() < 1e-9);
    assert!(matches!(
        stepper.step(),
        Err(IntegrationError::StopTimeReached { t }) if t == 0.55
    ));
    assert!(
        stepper.set_stop_time(0.5).is_err(),
        "a stop time in the past"
    );
    let evaluations = stepper.stats().evaluations;
    stepper.set_stop_time(1.0).unwrap();
    stepper.step().unwrap();
    // No restart at a stop time: the first step after it costs 6 evaluations (FSAL).
    assert_eq!(stepper.stats().evaluations, evaluations + 6);
    while stepper.t() < 1.0 {
        stepper.step().unwrap();
    }
    assert_eq!(stepper.t(), 1.0);
    assert_eq!(stepper.stats().breakpoints_crossed, 2);
    assert!((stepper.y()[0] - Switching::exact(1.0)).abs() < 1e-9);
}

/// The stepper lands exactly on the stop time and on breakpoints, and the continuous extension
/// inside each step follows the exact solutions of exponential decay and of the harmonic
/// oscillator.
#[test]
fn rk45_interpolate_matches_analytic_solutions() {
    let mut rk = rk(1e-10);
    let mut sys = Decay(2.0);
    let mut stepper = rk.stepper(&mut sys, 0.0, &[1.0], 1.5).unwrap();
    let (mut worst, mut y) = (0.0f64, [0.0]);
    while stepper.t() < 1.5 {
        let t0 = stepper.t();
        let t1 = stepper.step().unwrap();
        for q in [0.1, 0.37, 0.5, 0.83] {
            let s = t0 + q * (t1 - t0);
            stepper.interpolate(s, &mut y).unwrap();
            worst = worst.max(((y[0] - (-2.0 * s).exp()) / (-2.0 * s).exp()).abs());
        }
    }
    assert_eq!(stepper.t(), 1.5);
    eprintln!("decay: worst relative dense error {worst:e}");
    assert!(worst < 1e-8, "{worst:e}");

    let omega = 2.0 * PI;
    let mut sys = Sdof::new(omega, 0.0, 0.0, 0.0);
    let mut stepper = rk.stepper(&mut sys, 0.0, &[1.0, 0.0], 2.0).unwrap();
    let (mut worst, mut y) = (0.0f64, [0.0; 2]);
    while stepper.t() < 2.0 {
        let t0 = stepper.t();
        let t1 = stepper.step().unwrap();
        let s = 0.5 * (t0 + t1);
        stepper.interpolate(s, &mut y).unwrap();
        let (xe, ve) = sdof_exact(omega, 0.0, 0.0, 0.0, 1.0, 0.0, s);
        worst = worst.max((y[0] - xe).abs()).max((y[1] - ve).abs() / omega);
    }
    eprintln!("oscillator: worst dense error {worst:e}");
    assert!(worst < 1e-8 && worst > 1e-15, "{worst:e}");
}

/// With fixed steps h the stepper's end states converge at order 5, and so do its midpoint
/// samples: the continuous extension is of order 4, a local error O(h⁵) that does not
/// accumulate, on top of the global O(h⁵) of the steps.
#[test]
fn rk45_stepper_convergence_orders() {
    let t_end = 2.0;
    let ns = [10usize, 20, 40, 80];
    let (mut hs, mut end_errs, mut mid_errs) = (vec![], vec![], vec![]);
    for &n in &ns {
        let h = t_end / n as f64;
        let mut rk = Rk45::new(Rk45Settings {
            rtol: 1e12,
            atol: 1e12,
            h_init: Some(h),
            h_max: Some(h),
            ..Default::default()
        })
        .unwrap();
        let mut sys = Decay(1.0);
        let mut stepper = rk.stepper(&mut sys, 0.0, &[1.0], t_end).unwrap();
        let (mut mid, mut y) = (0.0f64, [0.0]);
        for _ in 0..n {
            let t0 = stepper.t();
            let t1 = stepper.step().unwrap();
            let s = 0.5 * (t0 + t1);
            stepper.interpolate(s, &mut y).unwrap();
            mid = mid.max((y[0] - (-s).exp()).abs());
        }
        assert_eq!(stepper.stats().accepted, n);
        hs.push(h);
        end_errs.push((stepper.y()[0] - (-t_end).exp()).abs());
        mid_errs.push(mid);
    }
    let (p_end, p_mid) = (order(&hs, &end_errs), order(&hs, &mid_errs));
    eprintln!(
        "rk45 stepper: end {} order {p_end:.2}; midpoints {} order {p_mid:.2}",
        sci(&end_errs),
        sci(&mid_errs)
    );
    assert!((p_end - 5.0).abs() < 0.3, "end order {p_end}");
    assert!((p_mid - 5.0).abs() < 0.4, "dense order {p_mid}");
    assert!(
        mid_errs.iter().zip(&end_errs).all(|(m, e)| m > e),
        "the midpoints carry the interpolation error"
    );
}
