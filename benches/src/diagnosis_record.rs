//! The synthetic record of the diagnosis bench (issue 12, item 6).
use bearing_diagnosis::Machine;
use std::f64::consts::PI;

/// 10 s of an outer-race fault of `machine` sampled at `fs_hz`: a 3 kHz resonance struck at
/// BPFO (each impact up to ±0.5 % early or late, as slipping balls do) plus uniform noise of
/// amplitude ±0.15. Deterministic (a fixed linear congruential generator).
///
/// # Panics
/// If the machine's kinematics fail (the bench's machines are valid).
pub fn diagnosis_record(machine: &Machine, fs_hz: f64) -> Vec<f64> {
    let bpfo = machine.frequencies().expect("kinematics").bpfo_hz;
    let n = (10.0 * fs_hz) as usize;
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
        for i in (t0 * fs_hz).ceil() as usize..((t0 + 0.008) * fs_hz) as usize {
            let dt = i as f64 / fs_hz - t0;
            if let Some(v) = x.get_mut(i) {
                *v += (-dt * 800.0).exp() * (2.0 * PI * 3000.0 * dt).sin();
            }
        }
    }
    x
}
