//! Runs the f_ce = 100 N fault case of the dynamics bench once, for profilers that count
//! instructions (`valgrind --tool=callgrind`) or sample (`perf record`), where criterion's
//! repetitions only get in the way:
//!
//! ```text
//! cargo build --release -p bearing-benches --example profile_case
//! valgrind --tool=callgrind target/release/examples/profile_case newmark 0.02
//! ```
//!
//! Arguments: `newmark` | `rk45` | `rk45-interpolated`, then the simulated seconds (default 0.05),
//! then the output rate in Hz (default 1e6, the bench's; a low rate shows the cost of the steps
//! alone).
use bearing_dynamics::{simulate_with_sink, Integrator, Sample, Scenario};
use bearing_integrators::{DenseDerivative, NewmarkSettings, Rk45Settings};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "newmark".into());
    let seconds: f64 = args.next().map_or(Ok(0.05), |s| s.parse())?;
    let rate_hz: f64 = args.next().map_or(Ok(1e6), |s| s.parse())?;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/scenarios/light_load_fce_100.ron"
    );
    let mut s = Scenario::from_ron_file(path)?;
    s.transient_s = 0.0;
    s.duration_s = seconds;
    s.output_rate_hz = rate_hz;
    let rk45 = |derivative| {
        Integrator::Rk45(Rk45Settings {
            rtol: 1e-8,
            atol: 1e-16,
            derivative,
            ..Default::default()
        })
    };
    s.integrator = match which.as_str() {
        "newmark" => Integrator::Newmark(NewmarkSettings {
            dt: 1e-6,
            ..Default::default()
        }),
        "rk45" => rk45(DenseDerivative::Evaluate),
        "rk45-interpolated" => rk45(DenseDerivative::Interpolate),
        other => return Err(format!("unknown integrator {other}").into()),
    };
    let mut acc = 0.0;
    let t = std::time::Instant::now();
    let summary = simulate_with_sink(&s, &mut |x: &Sample<'_>| acc += x.a_m_s2[0])?;
    let wall = t.elapsed().as_secs_f64();
    eprintln!(
        "{which}: {:.1} ms per simulated second; checksum {acc:.12e}; {:?}",
        wall * 1e3 / seconds,
        summary.stats
    );
    Ok(())
}
