//! Benchmarks: wall time per simulated second of the paper's f_ce = 100 N fault case
//! (`fixtures/scenarios/light_load_fce_100.ron`), with Newmark at dt = 1 µs and with RK45 at
//! rtol 1e-8 (atol 1e-16) plus dense output at 1 MHz, the sample's acceleration either evaluated
//! from the model (`DenseDerivative::Evaluate`, one extra evaluation per sample) or taken from
//! the derivative of the continuous extension (`Interpolate`; agrees with Newmark to the same
//! 7e-4 of rms(ẍ), see the dynamics tests).
//!
//! Targets on one core: Newmark ≤ 60 ms and RK45 ≤ 25 ms per simulated second. Each iteration
//! simulates 0.05 s (no transient, started at the static equilibrium) and streams the samples to
//! a sink that only folds ẍ (so the figure is the model + integrator, not storage); the full
//! `simulate` (seven stored channels) is measured too.
use std::hint::black_box;
use std::time::{Duration, Instant};

use bearing_dynamics::{simulate, simulate_with_sink, Integrator, Sample, Scenario};
use bearing_integrators::{DenseDerivative, NewmarkSettings, Rk45Settings};
use criterion::{criterion_group, criterion_main, Criterion};

const SIMULATED_S: f64 = 0.05;

fn scenario(integrator: Integrator) -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/scenarios/light_load_fce_100.ron"
    );
    let mut s = match Scenario::from_ron_file(path) {
        Ok(s) => s,
        Err(e) => panic!("fixture: {e}"),
    };
    s.transient_s = 0.0;
    s.duration_s = SIMULATED_S;
    s.output_rate_hz = 1e6;
    s.integrator = integrator;
    s
}

fn newmark() -> Integrator {
    Integrator::Newmark(NewmarkSettings {
        dt: 1e-6,
        ..Default::default()
    })
}

fn rk45(derivative: DenseDerivative) -> Integrator {
    Integrator::Rk45(Rk45Settings {
        rtol: 1e-8,
        atol: 1e-16,
        derivative,
        ..Default::default()
    })
}

fn run_sink(s: &Scenario) -> f64 {
    let mut acc = 0.0;
    let mut sink = |x: &Sample<'_>| acc += x.a_m_s2[0];
    match simulate_with_sink(s, &mut sink) {
        Ok(_) => acc,
        Err(e) => panic!("simulate: {e}"),
    }
}

/// Best of `reps` wall times, in ms per simulated second (best-of, because the machine is
/// shared and noisy).
fn ms_per_simulated_second(reps: usize, f: impl Fn() -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        black_box(f());
        best = best.min(t.elapsed().as_secs_f64());
    }
    best * 1e3 / SIMULATED_S
}

fn report(name: &str, s: &Scenario, target_ms: f64) {
    let sink = ms_per_simulated_second(7, || run_sink(s));
    let full = ms_per_simulated_second(3, || match simulate(s) {
        Ok(r) => r.ax_m_s2[r.ax_m_s2.len() - 1],
        Err(e) => panic!("simulate: {e}"),
    });
    let stats = match simulate(s) {
        Ok(r) => r.stats,
        Err(e) => panic!("simulate: {e}"),
    };
    println!(
        "{name}: {sink:.1} ms per simulated second streamed ({:.1} simulated s per wall s); \
         {full:.1} ms with simulate() storing 7 channels; target <= {target_ms} ms; \
         {} steps, {} evaluations per {SIMULATED_S} s",
        1e3 / sink,
        stats.steps,
        stats.evaluations
    );
}

fn bench_dynamics(c: &mut Criterion) {
    let nm = scenario(newmark());
    let rk = scenario(rk45(DenseDerivative::Evaluate));
    let rki = scenario(rk45(DenseDerivative::Interpolate));
    report("newmark dt=1us, f_ce=100 N", &nm, 60.0);
    report(
        "rk45 rtol=1e-8 dense 1 MHz (acceleration evaluated per sample), f_ce=100 N",
        &rk,
        25.0,
    );
    report(
        "rk45 rtol=1e-8 dense 1 MHz (acceleration from the interpolant), f_ce=100 N",
        &rki,
        25.0,
    );
    let mut g = c.benchmark_group("dynamics_fce100_0.05s");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(3));
    g.bench_function("newmark_1us", |b| b.iter(|| run_sink(black_box(&nm))));
    g.bench_function("rk45_rtol1e-8_dense_1MHz", |b| {
        b.iter(|| run_sink(black_box(&rk)))
    });
    g.bench_function("rk45_rtol1e-8_dense_1MHz_interpolated_derivative", |b| {
        b.iter(|| run_sink(black_box(&rki)))
    });
    g.finish();
}

criterion_group!(benches, bench_dynamics);
criterion_main!(benches);
