//! The measurement chain's loops allocate nothing per sample: a counting global allocator
//! (`bearing_testkit::counting_alloc`) shows the same number of allocations for a record and one
//! five times longer, through every stage (two modes, decimation, shaft, gear and mains lines,
//! noise). Only the output and per-stage record buffers (O(N) each) and the per-chain set-up
//! allocate.

use bearing_dynamics::measurement::{
    measure, GearMesh, Interference, Mains, Measurement, Mode, Noise,
};
use bearing_testkit::counting_alloc::{count, CountingAlloc};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn allocations_do_not_grow_with_the_record() {
    let m = Measurement {
        transmission: vec![
            Mode::default(),
            Mode {
                natural_hz: 6000.0,
                damping_ratio: 0.02,
                gain: 0.5,
            },
        ],
        interference: Interference {
            shaft_harmonics_m_s2: vec![0.1, 0.05],
            gear_mesh: Some(GearMesh {
                teeth: 20,
                amplitude_m_s2: 0.02,
                harmonics: 3,
            }),
            mains: Some(Mains {
                frequency_hz: 50.0,
                amplitudes_m_s2: vec![0.01],
            }),
        },
        noise: Some(Noise {
            snr_db: 10.0,
            seed: 1,
        }),
        sample_rate_hz: Some(12_000.0),
        ..Measurement::default()
    };
    let fs = 120_000.0;
    let run = |n: usize| {
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.1).sin()).collect();
        let (r, allocations) = count(|| measure(&x, fs, 0.0, &|t| 29.0 * t, &m));
        assert_eq!(r.unwrap().signal.len(), n / 10);
        allocations
    };
    let (short, long) = (run(12_000), run(60_000));
    assert_eq!(short, long);
    assert!(short < 40, "{short}");
}
