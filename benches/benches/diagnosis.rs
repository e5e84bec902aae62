//! Benchmark of `bearing_diagnosis::diagnose` (issue 12, item 6): a 10 s record at 12 kHz and at
//! 48 kHz, default options (cepstrum pre-whitening, the restricted fast kurtogram, squared
//! envelope spectrum, fault bands, metrics, decision). Targets on one core: ≤ 50 ms at 12 kHz,
//! ≤ 150 ms at 48 kHz — also with the band search over the kurtogram's tree and the raw
//! envelope on (`_search` cases, issue 24: the same targets).
//!
//! Run: `cargo bench -p bearing-benches --bench diagnosis -- --warm-up-time 1 --measurement-time 3`.
//! Besides criterion's report, each case prints the median wall and thread-CPU time of 7 runs.
use bearing_benches::diagnosis_record;
use bearing_benches::timing::median_ms;
use bearing_diagnosis::{diagnose, DiagnosisOptions, FaultKind, Machine, Status};
use bearing_kinematics::Geometry;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench_rate(c: &mut Criterion, fs: f64, target_ms: f64, search: bool) {
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
    let x = diagnosis_record(&machine, fs);
    let opts = DiagnosisOptions {
        band_support: search,
        raw_envelope: search,
        ..DiagnosisOptions::default()
    };
    let tag = if search { "_search" } else { "" };
    let d = diagnose(&x, fs, &machine, &opts).expect("diagnosis");
    let outer = d.verdict(FaultKind::OuterRace).expect("outer-race verdict");
    assert_eq!(outer.status, Status::Present, "{}", outer.reason);
    let (wall, cpu) = median_ms(
        || {
            black_box(diagnose(black_box(&x), fs, &machine, &opts).ok());
        },
        7,
    );
    println!(
        "diagnose{tag}, 10 s at {:.0} kHz ({} samples, band {:.0}-{:.0} Hz, {} spectra): median \
         wall {wall:.1} ms, thread CPU {cpu:.0} ms (target <= {target_ms} ms on one core)",
        fs / 1e3,
        x.len(),
        d.band.low_hz,
        d.band.high_hz,
        d.spectra_searched,
    );
    let mut g = c.benchmark_group("diagnosis");
    g.sample_size(10);
    g.bench_function(format!("diagnose_10s_{:.0}kHz{tag}", fs / 1e3), |b| {
        b.iter(|| black_box(diagnose(black_box(&x), fs, &machine, &opts).ok()))
    });
    g.finish();
}

fn diagnose_12khz(c: &mut Criterion) {
    bench_rate(c, 12_000.0, 50.0, false);
    bench_rate(c, 12_000.0, 50.0, true);
}

fn diagnose_48khz(c: &mut Criterion) {
    bench_rate(c, 48_000.0, 150.0, false);
    bench_rate(c, 48_000.0, 150.0, true);
}

criterion_group!(benches, diagnose_12khz, diagnose_48khz);
criterion_main!(benches);
