//! Times the generation of a few cases of the default synthetic set and prints the integrator's
//! counters (a probe for developers): `cargo run --release -p bearing-datasets --example
//! time_synthetic -- 0 2000 2200`.
use bearing_datasets::synthetic::SyntheticSpec;
use std::time::Instant;

fn main() {
    let spec = SyntheticSpec::default();
    for i in std::env::args()
        .skip(1)
        .filter_map(|a| a.parse::<usize>().ok())
    {
        let case = spec.case(i).expect("case");
        let t = Instant::now();
        let m = bearing_dynamics::simulate_measured(&case.scenario).expect("simulation");
        let s = m.summary.stats;
        println!(
            "case {i} {}: {:.1} ms, {} steps, {} rejected, {} evaluations, {} breakpoints",
            case.entry.id,
            t.elapsed().as_secs_f64() * 1e3,
            s.steps,
            s.rejected_steps,
            s.evaluations,
            s.breakpoints
        );
    }
}
