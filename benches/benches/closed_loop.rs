//! Throughput of the closed loop (issue "Closed loop"): one labelled synthetic record of 1 s at
//! 12 kHz generated (the 2-DOF model by RK45 at rtol 1e-6 with dense output at 48 kHz, the
//! sensor resonance, the anti-alias decimation to 12 kHz, interference and noise), and one such
//! record diagnosed with default options. Targets: ≥ 20 records generated per second of wall
//! time on the 2-core machine (≥ 10 per core), and ≥ 200 diagnosed per second per core
//! (≤ 5 ms each).
//!
//! Run: `cargo bench -p bearing-benches --bench closed_loop -- --warm-up-time 1 --measurement-time 5`.
use bearing_datasets::benchmark::machine_of;
use bearing_datasets::synthetic::{synthesize, SyntheticSpec};
use bearing_diagnosis::{diagnose, DiagnosisOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let spec = SyntheticSpec::default();
    // Case 2000 is the first outer-race record (0.007 in, −10 dB); 2 healthy cases beside it.
    let cases: Vec<_> = [0, 1, 2000]
        .iter()
        .map(|&i| spec.case(i).expect("case"))
        .collect();
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(20);
    g.bench_function("generate 1 s record at 12 kHz", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % cases.len();
            black_box(synthesize(black_box(&cases[k])).expect("record"))
        });
    });
    let records: Vec<(Vec<f64>, _)> = cases
        .iter()
        .map(|c| {
            (
                synthesize(c).expect("record"),
                machine_of(&c.entry).expect("machine"),
            )
        })
        .collect();
    let opts = DiagnosisOptions::default();
    g.bench_function("diagnose 1 s record at 12 kHz", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % records.len();
            let (x, m) = &records[k];
            black_box(diagnose(black_box(x), 12_000.0, m, &opts).ok())
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
