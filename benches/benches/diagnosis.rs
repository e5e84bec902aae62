//! Benchmark of `bearing_diagnosis::diagnose` (issue 12, item 6): a 10 s record at 12 kHz and at
//! 48 kHz, default options (cepstrum pre-whitening, the restricted fast kurtogram, squared
//! envelope spectrum, fault bands, metrics, decision). Targets on one core: ≤ 50 ms at 12 kHz,
//! ≤ 150 ms at 48 kHz.
//!
//! Run: `cargo bench -p bearing-benches --bench diagnosis -- --warm-up-time 1 --measurement-time 3`.
//! Besides criterion's report, each case prints the median wall and thread-CPU time of 7 runs.
use bearing_diagnosis::{diagnose, DiagnosisOptions, FaultKind, Machine, Status};
use bearing_kinematics::Geometry;
use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

/// 10 s of an outer-race fault of the CWRU 6205 at 1797 rpm: a 3 kHz resonance struck at BPFO
/// (each impact up to ±0.5 % early or late, as slipping balls do) plus uniform noise.
fn record(machine: &Machine, fs: f64) -> Vec<f64> {
    let bpfo = machine.frequencies().expect("kinematics").bpfo_hz;
    let n = (10.0 * fs) as usize;
    let mut seed = 7u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut x: Vec<f64> = (0..n).map(|_| 0.3 * uniform()).collect();
    for k in 0..(10.0 * bpfo) as usize {
        let t0 = (k as f64 + 0.01 * uniform()) / bpfo;
        for i in (t0 * fs).ceil() as usize..((t0 + 0.008) * fs) as usize {
            let dt = i as f64 / fs - t0;
            if let Some(v) = x.get_mut(i) {
                *v += (-dt * 800.0).exp() * (2.0 * PI * 3000.0 * dt).sin();
            }
        }
    }
    x
}

/// CPU time of the calling thread (user + system), s, from `/proc/thread-self/stat` (Linux,
/// 100 Hz clock ticks: 10 ms resolution); `None` elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn bench_rate(c: &mut Criterion, fs: f64, target_ms: f64) {
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
    let x = record(&machine, fs);
    let opts = DiagnosisOptions::default();
    let d = diagnose(&x, fs, &machine, &opts).expect("diagnosis");
    let outer = d.verdict(FaultKind::OuterRace).expect("outer-race verdict");
    assert_eq!(outer.status, Status::Present, "{}", outer.reason);
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        let c0 = thread_cpu_s();
        let t = Instant::now();
        black_box(diagnose(black_box(&x), fs, &machine, &opts).ok());
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        if let (Some(a), Some(b)) = (c0, thread_cpu_s()) {
            cpu.push((b - a) * 1e3);
        }
    }
    let cpu = if cpu.len() == 7 {
        format!("{:.0} ms", median(cpu))
    } else {
        "n/a".into()
    };
    println!(
        "diagnose, 10 s at {:.0} kHz ({} samples, band {:.0}-{:.0} Hz): median wall {:.1} ms, \
         thread CPU {cpu} (target <= {target_ms} ms on one core)",
        fs / 1e3,
        x.len(),
        d.band.low_hz,
        d.band.high_hz,
        median(wall),
    );
    let mut g = c.benchmark_group("diagnosis");
    g.sample_size(10);
    g.bench_function(format!("diagnose_10s_{:.0}kHz", fs / 1e3), |b| {
        b.iter(|| black_box(diagnose(black_box(&x), fs, &machine, &opts).ok()))
    });
    g.finish();
}

fn diagnose_12khz(c: &mut Criterion) {
    bench_rate(c, 12_000.0, 50.0);
}

fn diagnose_48khz(c: &mut Criterion) {
    bench_rate(c, 48_000.0, 150.0);
}

criterion_group!(benches, diagnose_12khz, diagnose_48khz);
criterion_main!(benches);
