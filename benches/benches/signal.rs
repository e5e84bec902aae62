//! Benchmarks of bearing-signal:
//! * envelope spectrum of a 4 s record at 1 MHz (4 000 000 samples), target ≤ 400 ms on one core;
//! * Antoni's fast kurtogram of 2^20 samples to level 6.
//!
//! Run: `cargo bench -p bearing-benches --bench signal`. Besides criterion's report, each bench
//! prints the median of a few timed single runs.
use bearing_signal::{fast_kurtogram, EnvelopeOptions, KurtogramOptions, SpectrumAnalyzer};
use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::{Duration, Instant};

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

/// CPU time consumed by the calling thread (user + system), seconds, from
/// `/proc/thread-self/stat` (Linux; clock ticks assumed to be 100 Hz, resolution 10 ms).
/// `None` where that file does not exist.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Median wall time and median thread CPU time (ms) of `runs` calls. On a shared, loaded
/// machine the CPU time is the better estimate of the one-core cost.
fn median_ms(mut f: impl FnMut(), runs: usize) -> (f64, Option<f64>) {
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..runs {
        let c0 = thread_cpu_s();
        let t = Instant::now();
        f();
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        if let (Some(a), Some(b)) = (c0, thread_cpu_s()) {
            cpu.push((b - a) * 1e3);
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    let c = if cpu.len() == runs {
        Some(med(&mut cpu))
    } else {
        None
    };
    (med(&mut wall), c)
}

fn fmt_cpu(c: Option<f64>) -> String {
    c.map_or_else(|| "n/a".to_string(), |v| format!("{v:.0} ms"))
}

fn envelope_4s_1mhz(c: &mut Criterion) {
    let fs = 1.0e6;
    let x = test_signal(4_000_000, fs);
    let mut analyzer = SpectrumAnalyzer::new();
    let opts = EnvelopeOptions::default();
    // Warm the plan cache (plans are built once per length).
    let _ = analyzer.envelope_spectrum(&x, fs, &opts);
    let ms = median_ms(
        || {
            black_box(analyzer.envelope_spectrum(black_box(&x), fs, &opts).ok());
        },
        7,
    );
    println!(
        "envelope spectrum, 4 000 000 samples (4 s at 1 MHz): median wall {:.1} ms, thread CPU {} (target <= 400 ms on one core)",
        ms.0,
        fmt_cpu(ms.1)
    );
    let mut g = c.benchmark_group("signal");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    g.bench_function("envelope_spectrum_4M", |b| {
        b.iter(|| black_box(analyzer.envelope_spectrum(black_box(&x), fs, &opts).ok()))
    });
    g.finish();
}

fn kurtogram_2p20_level6(c: &mut Criterion) {
    let fs = 20_000.0;
    let x = test_signal(1 << 20, fs);
    let opts = KurtogramOptions::new(6);
    let ms = median_ms(
        || {
            black_box(fast_kurtogram(black_box(&x), fs, &opts).ok());
        },
        5,
    );
    println!(
        "fast kurtogram, 2^20 samples, level 6: median wall {:.1} ms, thread CPU {}",
        ms.0,
        fmt_cpu(ms.1)
    );
    let mut g = c.benchmark_group("signal");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    g.bench_function("fast_kurtogram_2p20_l6", |b| {
        b.iter(|| black_box(fast_kurtogram(black_box(&x), fs, &opts).ok()))
    });
    g.finish();
}

criterion_group!(benches, envelope_4s_1mhz, kurtogram_2p20_level6);
criterion_main!(benches);
