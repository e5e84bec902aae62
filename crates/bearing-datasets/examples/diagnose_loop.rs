//! Diagnoses one 1 s record of the default synthetic set N times (a profiling probe:
//! `perf record target/release/examples/diagnose_loop 200`).
use bearing_datasets::benchmark::machine_of;
use bearing_datasets::synthetic::{synthesize, SyntheticSpec};
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let case = SyntheticSpec::default().case(2000).expect("case");
    let x = synthesize(&case).expect("record");
    let m = machine_of(&case.entry).expect("machine");
    let o = bearing_diagnosis::DiagnosisOptions::default();
    let t = Instant::now();
    for _ in 0..n {
        std::hint::black_box(bearing_diagnosis::diagnose(&x, 12_000.0, &m, &o).ok());
    }
    println!(
        "{:.2} ms per diagnosis",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
