//! Benchmarks of bearing-signal:
//! * envelope spectrum of a 4 s record at 1 MHz (4 000 000 samples), target ≤ 400 ms on one core;
//! * Antoni's fast kurtogram of 2^20 samples to level 6.
//!
//! Run: `cargo bench -p bearing-benches --bench signal`. Besides criterion's report, each bench
//! prints the median of a few timed single runs.
use bearing_benches::timing::median_ms;
use bearing_signal::{fast_kurtogram, EnvelopeOptions, KurtogramOptions, SpectrumAnalyzer};
use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

/// Impulsive test signal: a 3 kHz resonance excited at 142.5 Hz plus a 36 Hz modulation and a
/// deterministic pseudo-random noise floor.
fn test_signal(n: usize, fs: f64) -> Vec<f64> {
    let mut state = 0x1234_5678_9abc_def0_u64;
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let phase = (t * 142.5).fract() / 142.5;
            let ring = (-phase / 2e-4).exp() * (2.0 * PI * 3000.0 * phase).sin();
            (1.0 + 0.3 * (2.0 * PI * 36.0 * t).cos()) * ring + 0.2 * noise
        })
        .collect()
}

/// Prints the median wall and thread-CPU time of `runs` calls of `f` after `what`, then runs it
/// as the criterion benchmark `signal/name` (10 samples, 4 s).
fn measure_and_bench(c: &mut Criterion, name: &str, what: &str, runs: usize, mut f: impl FnMut()) {
    let (wall, cpu) = median_ms(&mut f, runs);
    println!("{what}: median wall {wall:.1} ms, thread CPU {cpu:.0} ms");
    let mut g = c.benchmark_group("signal");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    g.bench_function(name, |b| b.iter(&mut f));
    g.finish();
}

fn envelope_4s_1mhz(c: &mut Criterion) {
    let fs = 1.0e6;
    let x = test_signal(4_000_000, fs);
    let mut analyzer = SpectrumAnalyzer::new();
    let opts = EnvelopeOptions::default();
    // Warm the plan cache (plans are built once per length).
    let _ = analyzer.envelope_spectrum(&x, fs, &opts);
    measure_and_bench(
        c,
        "envelope_spectrum_4M",
        "envelope spectrum, 4 000 000 samples (4 s at 1 MHz) (target <= 400 ms on one core)",
        7,
        || {
            black_box(analyzer.envelope_spectrum(black_box(&x), fs, &opts).ok());
        },
    );
}

fn kurtogram_2p20_level6(c: &mut Criterion) {
    let fs = 20_000.0;
    let x = test_signal(1 << 20, fs);
    let opts = KurtogramOptions::new(6);
    measure_and_bench(
        c,
        "fast_kurtogram_2p20_l6",
        "fast kurtogram, 2^20 samples, level 6",
        5,
        || {
            black_box(fast_kurtogram(black_box(&x), fs, &opts).ok());
        },
    );
}

criterion_group!(benches, envelope_4s_1mhz, kurtogram_2p20_level6);
criterion_main!(benches);
