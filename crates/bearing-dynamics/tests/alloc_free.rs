//! Proof that the step loop of `simulate_with_sink` allocates nothing: a counting global
//! allocator (`bearing_testkit::counting_alloc`) shows the same number of
//! allocations for a run of 0.01 s and one of 0.05 s (five times the steps, breakpoints,
//! segment changes and samples); set-up (model, faults, equilibrium, integrator) is all that
//! allocates. Both integrators, with ball forces recorded, and with a spall (its entries and
//! exits are breakpoints too).
mod common;

use bearing_testkit::counting_alloc::{count, CountingAlloc};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;
use bearing_dynamics::bearing_faults::{Angle, DefectLocation, Fault, LocalizedDefect};
use bearing_dynamics::{simulate_with_sink, Integrator, Record, Sample, Scenario};
use bearing_integrators::{DenseDerivative, Rk45Settings};

/// Allocations of one streamed run of `duration_s`, and its sample count.
fn allocations_of_run(s: &Scenario, duration_s: f64) -> (usize, usize) {
    let mut s = s.clone();
    s.duration_s = duration_s;
    let mut acc = 0.0;
    let mut samples = 0usize;
    let mut sink = |x: &Sample<'_>| {
        acc += x.a_m_s2[0] + x.ball_forces_n.iter().sum::<f64>();
        samples += 1;
    };
    let (summary, n) = count(|| simulate_with_sink(&s, &mut sink));
    let summary = summary.expect("runs");
    assert!(acc.is_finite());
    assert_eq!(summary.stats.samples, samples);
    (n, samples)
}

fn cases() -> Vec<(&'static str, Scenario)> {
    let base = common::short("light_load_fce_100.ron", 0.002, 0.01, 1e5);
    let mut rk = base.clone();
    rk.integrator = Integrator::Rk45(Rk45Settings {
        rtol: 1e-8,
        atol: 1e-16,
        ..Default::default()
    });
    let mut rk_interp = rk.clone();
    rk_interp.integrator = Integrator::Rk45(Rk45Settings {
        rtol: 1e-8,
        atol: 1e-16,
        derivative: DenseDerivative::Interpolate,
        ..Default::default()
    });
    let mut forces = base.clone();
    forces.record = Record {
        ball_forces: true,
        load_region: true,
    };
    let mut spall = base.clone();
    spall.faults.push(Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::OuterRace,
        depth_m: 1e-6,
        width: Angle::Deg(2.0),
        initial_angle: Angle::Deg(0.0),
    }));
    let mut spall_rk = spall.clone();
    spall_rk.integrator = rk.integrator.clone();
    vec![
        ("newmark", base),
        ("rk45", rk),
        ("rk45 interpolated derivative", rk_interp),
        ("newmark, ball forces and load region", forces),
        ("newmark, outer-race spall", spall),
        ("rk45, outer-race spall", spall_rk),
    ]
}

#[test]
fn step_loop_allocates_nothing() {
    for (name, s) in cases() {
        // Warm-up: one-time lazy initialisation (thread-locals, tracing callsites).
        allocations_of_run(&s, 0.01);
        let (short, n_short) = allocations_of_run(&s, 0.01);
        let (long, n_long) = allocations_of_run(&s, 0.05);
        eprintln!("{name}: {short} allocations for {n_short} samples, {long} for {n_long}");
        assert_eq!(n_long, 5 * n_short, "{name}");
        assert!(short > 0, "{name}: the counter must see set-up");
        assert_eq!(short, long, "{name}: the step loop allocates");
    }
}
