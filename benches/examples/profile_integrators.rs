//! Runs the cases of the integrators bench once (the 2-DOF Hertz oscillator with Newmark, with and
//! without stiffness pulses, and its 4-state ODE form with RK45), for instruction counts:
//!
//! ```text
//! cargo build --release -p bearing-benches --example profile_integrators
//! valgrind --tool=callgrind target/release/examples/profile_integrators newmark
//! ```
//!
//! Arguments: `newmark` | `newmark-pulses` | `rk45` | `rk45-dense`, then the number of repeats
//! (default 1). `rk45-dense` samples the continuous extension at 1 MHz with interpolated
//! derivatives (the dense-output kernels).
use bearing_benches::integrator_models::{hertz_equilibrium, HertzOde, HertzOscillator};
use bearing_integrators::{
    DenseDerivative, Newmark, NewmarkSettings, OutputGrid, Rk45, Rk45Settings,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "newmark".into());
    let repeats: usize = args.next().map_or(Ok(1), |s| s.parse())?;
    let mut checksum = 0.0;
    let mut steps = 0;
    for _ in 0..repeats {
        match which.as_str() {
            "newmark" | "newmark-pulses" => {
                let mut model = if which == "newmark" {
                    HertzOscillator::default()
                } else {
                    HertzOscillator::with_pulses(1.0 / 107.0, 2e-4, 0.5)
                };
                let x0 = hertz_equilibrium(&model);
                let mut nm = Newmark::new(NewmarkSettings::default())?;
                let st = nm.integrate(
                    &mut model,
                    0.0,
                    &x0,
                    &[0.0, 0.0],
                    0.02,
                    &mut |_t: f64, x: &[f64], _v: &[f64], a: &[f64]| checksum += x[0] + a[1],
                )?;
                steps += st.steps;
            }
            "rk45" | "rk45-dense" => {
                let model0 = HertzOscillator::default();
                let x = hertz_equilibrium(&model0);
                let output = if which == "rk45" {
                    OutputGrid::Steps
                } else {
                    OutputGrid::Uniform {
                        start_s: 0.0,
                        interval_s: 1e-6,
                    }
                };
                let mut rk = Rk45::new(Rk45Settings {
                    rtol: 1e-8,
                    atol: 1e-12,
                    output,
                    derivative: DenseDerivative::Interpolate,
                    ..Default::default()
                })?;
                let st = rk.integrate(
                    &mut HertzOde::default(),
                    0.0,
                    &[x[0], x[1], 0.0, 0.0],
                    0.05,
                    &mut |_t: f64, y: &[f64], dy: &[f64]| checksum += y[0] + dy[3],
                )?;
                steps += st.accepted + st.rejected;
            }
            other => return Err(format!("unknown case {other}").into()),
        }
    }
    eprintln!("{which}: {steps} steps; checksum {checksum:.15e}");
    Ok(())
}
