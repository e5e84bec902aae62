//! Benchmarks of bearing-integrators: Newmark and RK45 steps per second on a 2-DOF Hertzian
//! oscillator and its 4-state ODE form, with `ode_solvers::Dopri5` on the same 4-state problem
//! (same tableau, tolerances and controller constants, sparse output) for comparison.
//!
//! Prints steps/s, ns/step and the RK45 : ode_solvers per-step speed ratio.

use bearing_benches::integrator_models::{hertz_equilibrium, HertzOde, HertzOscillator};
use bearing_integrators::{Newmark, NewmarkSettings, NullObserver, Rk45, Rk45Settings};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ode_solvers::{dop_shared::OutputType, Dopri5, System, Vector4};
use std::hint::black_box;
use std::time::{Duration, Instant};

const RTOL: f64 = 1e-8;
const ATOL: f64 = 1e-12;
const NEWMARK_T_END: f64 = 0.02; // 20 000 steps of 1 µs
const RK_T_END: f64 = 0.05;

struct OdeSolversAdapter(HertzOde);

impl System<f64, Vector4<f64>> for OdeSolversAdapter {
    fn system(&self, t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let d = self.0.eval(t, &[y[0], y[1], y[2], y[3]]);
        dy.copy_from_slice(&d);
    }
}

fn y0() -> [f64; 4] {
    let x = hertz_equilibrium(&HertzOscillator::default());
    [x[0], x[1], 0.0, 0.0]
}

fn run_newmark(nm: &mut Newmark, model: &mut HertzOscillator) -> usize {
    let x0 = hertz_equilibrium(model);
    let st = nm
        .integrate(
            model,
            0.0,
            &x0,
            &[0.0, 0.0],
            NEWMARK_T_END,
            &mut NullObserver,
        )
        .expect("newmark");
    st.steps
}

fn run_rk45(rk: &mut Rk45, model: &mut HertzOde) -> usize {
    let st = rk
        .integrate(model, 0.0, &y0(), RK_T_END, &mut NullObserver)
        .expect("rk45");
    st.accepted + st.rejected
}

fn run_ode_solvers() -> usize {
    let y = y0();
    let mut s = Dopri5::from_param(
        OdeSolversAdapter(HertzOde::default()),
        0.0,
        RK_T_END,
        0.0,
        Vector4::new(y[0], y[1], y[2], y[3]),
        RTOL,
        ATOL,
        0.9,
        0.04,
        0.2,
        10.0,
        RK_T_END,
        0.0,
        u32::MAX,
        u32::MAX,
        OutputType::Sparse,
    );
    let st = s.integrate().expect("ode_solvers");
    black_box(s.y_out().len());
    (st.accepted_steps + st.rejected_steps) as usize
}

fn rk_settings() -> Rk45Settings {
    Rk45Settings {
        rtol: RTOL,
        atol: ATOL,
        ..Default::default()
    }
}

/// Best-of-N wall time per call.
fn time_it(mut f: impl FnMut() -> usize) -> (usize, f64) {
    let mut best = f64::INFINITY;
    let mut steps = 0;
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(1500) {
        let t = Instant::now();
        steps = black_box(f());
        best = best.min(t.elapsed().as_secs_f64());
    }
    (steps, best)
}

fn report() {
    let mut nm = Newmark::new(NewmarkSettings::default()).expect("settings");
    let mut model = HertzOscillator::default();
    let (n_nm, t_nm) = time_it(|| run_newmark(&mut nm, &mut model));
    let mut pulsed = HertzOscillator::with_pulses(1.0 / 107.0, 2e-4, 0.5);
    let (n_nmp, t_nmp) = time_it(|| run_newmark(&mut nm, &mut pulsed));
    // RK45 and ode_solvers alternate inside one window so both see the same machine load.
    let mut rk = Rk45::new(rk_settings()).expect("settings");
    let mut ode = HertzOde::default();
    let (mut n_rk, mut t_rk, mut n_os, mut t_os) = (0, f64::INFINITY, 0, f64::INFINITY);
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(3) {
        let t = Instant::now();
        n_rk = black_box(run_rk45(&mut rk, &mut ode));
        t_rk = t_rk.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        n_os = black_box(run_ode_solvers());
        t_os = t_os.min(t.elapsed().as_secs_f64());
    }
    let per = |n: usize, t: f64| (n as f64 / t, t / n as f64 * 1e9);
    let (s_nm, ns_nm) = per(n_nm, t_nm);
    let (s_nmp, ns_nmp) = per(n_nmp, t_nmp);
    let (s_rk, ns_rk) = per(n_rk, t_rk);
    let (s_os, ns_os) = per(n_os, t_os);
    eprintln!("== integrators (best of repeated runs) ==");
    eprintln!("newmark 2-DOF Hertz, dt 1 µs:        {n_nm} steps, {s_nm:.3e} steps/s, {ns_nm:.1} ns/step (target ≤ 60 ns)");
    eprintln!("newmark 2-DOF Hertz + pulses:        {n_nmp} steps, {s_nmp:.3e} steps/s, {ns_nmp:.1} ns/step");
    eprintln!("rk45 4-state Hertz ODE (rtol {RTOL:e}):  {n_rk} steps, {s_rk:.3e} steps/s, {ns_rk:.1} ns/step");
    eprintln!(
        "ode_solvers Dopri5 same problem:     {n_os} steps, {s_os:.3e} steps/s, {ns_os:.1} ns/step"
    );
    eprintln!(
        "ratio rk45 / ode_solvers steps per second: {:.2}",
        s_rk / s_os
    );
}

fn benches(c: &mut Criterion) {
    report();
    let mut g = c.benchmark_group("integrators");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(10);

    let mut nm = Newmark::new(NewmarkSettings::default()).expect("settings");
    let mut model = HertzOscillator::default();
    let steps = run_newmark(&mut nm, &mut model);
    g.throughput(Throughput::Elements(steps as u64));
    g.bench_function(BenchmarkId::new("newmark_hertz_2dof", steps), |b| {
        b.iter(|| run_newmark(&mut nm, &mut model))
    });

    let mut pulsed = HertzOscillator::with_pulses(1.0 / 107.0, 2e-4, 0.5);
    let steps = run_newmark(&mut nm, &mut pulsed);
    g.throughput(Throughput::Elements(steps as u64));
    g.bench_function(BenchmarkId::new("newmark_hertz_2dof_pulses", steps), |b| {
        b.iter(|| run_newmark(&mut nm, &mut pulsed))
    });

    let mut rk = Rk45::new(rk_settings()).expect("settings");
    let mut ode = HertzOde::default();
    let steps = run_rk45(&mut rk, &mut ode);
    g.throughput(Throughput::Elements(steps as u64));
    g.bench_function(BenchmarkId::new("rk45_hertz_4state", steps), |b| {
        b.iter(|| run_rk45(&mut rk, &mut ode))
    });

    let steps = run_ode_solvers();
    g.throughput(Throughput::Elements(steps as u64));
    g.bench_function(
        BenchmarkId::new("ode_solvers_dopri5_hertz_4state", steps),
        |b| b.iter(run_ode_solvers),
    );
    g.finish();
}

criterion_group!(integrators, benches);
criterion_main!(integrators);
