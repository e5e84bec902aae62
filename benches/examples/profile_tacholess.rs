//! Runs `bearing_diagnosis::track_speed_by_faults` (what `bearing diagnose --speed auto` runs)
//! on the orders bench's 10 s, 48 kHz run-up a few times, for profilers (`perf record`,
//! `valgrind --tool=callgrind`), and prints the wall time of each run and what it found:
//!
//! ```text
//! cargo build --release -p bearing-benches --example profile_tacholess
//! perf record -g target/release/examples/profile_tacholess 3
//! ```
//!
//! Argument: the repetitions (default 3).
use bearing_benches::{runup_record, RUNUP_FS_HZ};
use bearing_diagnosis::{track_speed_by_faults, DiagnosisOptions, Machine};
use bearing_kinematics::Geometry;
use bearing_signal::TrackOptions;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let reps: usize = std::env::args().nth(1).map_or(Ok(3), |s| s.parse())?;
    let (x, _, truth) = runup_record();
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
    let track = TrackOptions {
        min_rpm: 600.0,
        max_rpm: 2400.0,
        ..TrackOptions::default()
    };
    let opts = DiagnosisOptions::default();
    for _ in 0..reps {
        let t0 = Instant::now();
        let t = track_speed_by_faults(&x, RUNUP_FS_HZ, &machine, &track, &opts)?;
        let worst = (0..=100)
            .map(|i| {
                let s = 10.0 * f64::from(i) / 100.0;
                (t.tracked.angle.speed_rpm_at(s) / truth.speed_rpm_at(s) - 1.0).abs()
            })
            .fold(0.0, f64::max);
        println!(
            "{:.1} ms: lock {:?}, worst speed error {:.3} %",
            t0.elapsed().as_secs_f64() * 1e3,
            t.lock
                .map(|l| (l.fault, l.search.statistic, l.search.false_alarm_log10)),
            100.0 * worst
        );
    }
    Ok(())
}
