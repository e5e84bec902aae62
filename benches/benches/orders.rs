//! Benchmarks of order tracking (issue 25), on a 10 s record at 48 kHz (480 000 samples) of a
//! 2:1 run-up (900 -> 1800 rpm): targets
//! * angular resampling (S = 256, anti-alias low-pass included) ≤ 30 ms;
//! * tacholess speed estimation ≤ 100 ms (the shaft line; with the race fault trains of the
//!   envelope, `track_speed_by_faults`, timed and printed: 91.1 ms on the machine of the last
//!   measurement);
//! * `diagnose` with a tachometer (pulses read, angle, diagnosis in orders) within 2× the
//!   constant-speed diagnosis of the same record.
//!
//! Run: `cargo bench -p bearing-benches --bench orders`. Besides criterion's report, each bench
//! prints the median of a few timed single runs, wall and thread CPU time (the measure on a
//! shared machine).
use bearing_benches::timing::median_ms;
use bearing_benches::{runup_record, RUNUP_FS_HZ};
use bearing_diagnosis::{
    diagnose, diagnose_in_orders, track_speed_by_faults, DiagnosisOptions, Machine,
};
use bearing_kinematics::Geometry;
use bearing_signal::{tacho_angle, OrderOptions, SpectrumAnalyzer, TachoOptions, TrackOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;

const FS: f64 = RUNUP_FS_HZ;

fn bench(c: &mut Criterion) {
    let (x, tacho, angle) = runup_record();
    let mut an = SpectrumAnalyzer::new();
    let mut out = Vec::new();
    let o = OrderOptions::default();
    let mut resample = || {
        an.order_resample_into(black_box(&x), FS, 0.0, &angle, &o, &mut out)
            .unwrap();
    };
    let (wall, cpu) = median_ms(&mut resample, 11);
    println!(
        "angular resampling, 10 s at 48 kHz: median {wall:.1} ms wall, {cpu:.1} ms CPU (target 30)"
    );
    let mut g = c.benchmark_group("orders");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("order_resample_10s_48k", |b| b.iter(&mut resample));
    let track = TrackOptions {
        min_rpm: 600.0,
        max_rpm: 2400.0,
        ..TrackOptions::default()
    };
    let mut an2 = SpectrumAnalyzer::new();
    let mut tracked = || {
        black_box(an2.track_speed(black_box(&x), FS, &track).unwrap());
    };
    let (wall, cpu) = median_ms(&mut tracked, 7);
    println!(
        "tacholess speed, 10 s at 48 kHz: median {wall:.1} ms wall, {cpu:.1} ms CPU (target 100)"
    );
    g.bench_function("track_speed_10s_48k", |b| b.iter(&mut tracked));
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
    let opts = DiagnosisOptions::default();
    let constant = || {
        black_box(diagnose(black_box(&x), FS, &machine, &opts).unwrap());
    };
    let with_tacho = || {
        let t = tacho_angle(&tacho, FS, &TachoOptions::default()).unwrap();
        black_box(diagnose_in_orders(black_box(&x), FS, &machine, &t.angle, &opts, None).unwrap());
    };
    let tc = median_ms(constant, 5).1;
    let tt = median_ms(with_tacho, 5).1;
    println!("diagnose 10 s at 48 kHz (CPU): constant speed {tc:.1} ms, with a tachometer {tt:.1} ms ({:.2}x; target <= 2x)", tt / tc);
    // With the race fault trains of the envelope (what `--speed auto` runs with a bearing): a
    // few single runs, not a criterion group (it is far slower than the shaft line alone).
    let by_faults = || {
        black_box(track_speed_by_faults(black_box(&x), FS, &machine, &track, &opts).unwrap());
    };
    let (wall, cpu) = median_ms(by_faults, 3);
    println!(
        "tacholess speed with the race fault trains, 10 s at 48 kHz: median {wall:.1} ms wall, {cpu:.1} ms CPU (target 100)"
    );
    g.bench_function("diagnose_constant_10s_48k", |b| b.iter(constant));
    g.bench_function("diagnose_tacho_10s_48k", |b| b.iter(with_tacho));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
