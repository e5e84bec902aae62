//! Runs `bearing_diagnosis::diagnose` on the diagnosis bench's synthetic 10 s outer-race record
//! (and, separately, its fast kurtogram) a few times, for profilers that count instructions
//! (`valgrind --tool=callgrind`) or sample (`perf record`), and prints the wall time of each part:
//!
//! ```text
//! cargo build --release -p bearing-benches --example profile_diagnosis
//! valgrind --tool=callgrind target/release/examples/profile_diagnosis 48000 1
//! ```
//!
//! Arguments: the sample rate in Hz (default 48000), then the repetitions (default 5), then
//! `kurtogram` to run the fast kurtogram alone (the level the diagnosis computes), or `search`
//! to diagnose with the band search and the raw envelope (`--band-search --raw-envelope`).
use bearing_benches::diagnosis_record;
use bearing_diagnosis::{diagnose, DiagnosisOptions, Machine};
use bearing_kinematics::Geometry;
use bearing_signal::{fast_kurtogram, KurtogramOptions};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let fs: f64 = args.next().map_or(Ok(48_000.0), |s| s.parse())?;
    let reps: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
    let x = diagnosis_record(&machine, fs);
    let mode = args.next();
    let search = mode.as_deref() == Some("search");
    let opts = DiagnosisOptions {
        band_support: search,
        raw_envelope: search,
        ..DiagnosisOptions::default()
    };
    if mode.as_deref() == Some("kurtogram") {
        let d = diagnose(&x, fs, &machine, &opts)?;
        let level = ((fs / d.band.min_bandwidth_hz).log2() - 1.0)
            .floor()
            .clamp(1.0, 6.0) as usize;
        let t = Instant::now();
        for _ in 0..reps {
            std::hint::black_box(fast_kurtogram(&x, fs, &KurtogramOptions::new(level))?);
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / reps as f64;
        println!("fast kurtogram (level {level}): {ms:.1} ms wall per run");
        return Ok(());
    }
    for _ in 0..reps {
        let t = Instant::now();
        let d = diagnose(&x, fs, &machine, &opts)?;
        let diag_ms = t.elapsed().as_secs_f64() * 1e3;
        // The deepest level the diagnosis computes (bands at least min_bandwidth_hz wide).
        let level = ((fs / d.band.min_bandwidth_hz).log2() - 1.0)
            .floor()
            .clamp(1.0, 6.0) as usize;
        let t = Instant::now();
        let ko = KurtogramOptions::new(level);
        let kg = fast_kurtogram(&x, fs, &ko)?;
        let kg_ms = t.elapsed().as_secs_f64() * 1e3;
        // A digest of every kurtosis value's bits, to check that a faster kurtogram is the same.
        let digest = kg
            .kurtosis
            .iter()
            .flatten()
            .fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
                (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
            });
        println!(
            "diagnose {diag_ms:.1} ms; fast kurtogram alone (level {level}) {kg_ms:.1} ms, \
             digest {digest:016x}; band {:.1}-{:.1} Hz",
            d.band.low_hz, d.band.high_hz
        );
    }
    Ok(())
}
