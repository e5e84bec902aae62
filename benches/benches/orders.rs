//! Benchmarks of order tracking (issue 25), on a 10 s record at 48 kHz (480 000 samples) of a
//! 2:1 run-up (900 -> 1800 rpm): targets
//! * angular resampling (S = 256, anti-alias low-pass included) ≤ 30 ms;
//! * tacholess speed estimation ≤ 100 ms (the shaft line; with the race fault trains of the
//!   envelope, `track_speed_by_faults`, timed and printed, not a target it meets);
//! * `diagnose` with a tachometer (pulses read, angle, diagnosis in orders) within 2× the
//!   constant-speed diagnosis of the same record.
//!
//! Run: `cargo bench -p bearing-benches --bench orders`. Besides criterion's report, each bench
//! prints the median of a few timed single runs, wall and thread CPU time (the measure on a
//! shared machine).
use bearing_benches::timing::median_ms;
use bearing_diagnosis::{
    diagnose, diagnose_in_orders, track_speed_by_faults, DiagnosisOptions, Machine,
};
use bearing_kinematics::Geometry;
use bearing_signal::{
    tacho_angle, OrderOptions, ShaftAngle, SpectrumAnalyzer, TachoOptions, TrackOptions,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Duration;

const FS: f64 = 48_000.0;
const N: usize = 480_000;

/// The run-up: shaft lines 1× and 2×, impacts at order 3.58 ringing at 3 kHz, noise; and a
/// 1-pulse/rev tachometer channel.
fn record() -> (Vec<f64>, Vec<f64>, ShaftAngle) {
    let angle = ShaftAngle::from_speed_table(&[(0.0, 900.0), (10.0, 1800.0)]).unwrap();
    let mut state = 0x1234_5678_9abc_def0_u64;
    let mut x = Vec::with_capacity(N);
    let mut tacho = Vec::with_capacity(N);
    for i in 0..N {
        let t = i as f64 / FS;
        let th = angle.turns_at(t);
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let ph = (3.58 * th).fract();
        let ring = (-ph * 40.0).exp() * (TAU * 3000.0 * t).sin();
        x.push(0.5 * (TAU * th).cos() + 0.2 * (TAU * 2.0 * th).cos() + ring + noise);
        tacho.push(if th.fract() < 0.5 { 5.0 } else { 0.0 });
    }
    (x, tacho, angle)
}

fn bench(c: &mut Criterion) {
    let (x, tacho, angle) = record();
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
