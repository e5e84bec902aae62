//! Runs `bearing_diagnosis::diagnose_in_orders` with a tachometer on the orders bench's 10 s,
//! 48 kHz run-up a few times (for profilers) and prints each run's wall time.
//!
//! ```text
//! cargo build --release -p bearing-benches --example profile_orders
//! perf record -g target/release/examples/profile_orders 5
//! ```
use bearing_benches::{runup_record, RUNUP_FS_HZ};
use bearing_diagnosis::{diagnose_in_orders, DiagnosisOptions, Machine};
use bearing_kinematics::Geometry;
use bearing_signal::{tacho_angle, TachoOptions};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let reps: usize = std::env::args().nth(1).map_or(Ok(3), |s| s.parse())?;
    let (x, tacho, _) = runup_record();
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
    let opts = DiagnosisOptions::default();
    for _ in 0..reps {
        let t0 = Instant::now();
        let t = tacho_angle(&tacho, RUNUP_FS_HZ, &TachoOptions::default())?;
        let (d, _) = diagnose_in_orders(&x, RUNUP_FS_HZ, &machine, &t.angle, &opts, None)?;
        println!(
            "{:.1} ms: present {:?}",
            t0.elapsed().as_secs_f64() * 1e3,
            d.present()
        );
    }
    Ok(())
}
