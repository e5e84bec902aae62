//! The orders bench's run-up record (issue 25), shared with `examples/profile_tacholess.rs`.
use bearing_signal::ShaftAngle;
use std::f64::consts::TAU;

/// Sample rate of [`runup_record`], Hz.
pub const RUNUP_FS_HZ: f64 = 48_000.0;

/// Samples of [`runup_record`] (10 s).
pub const RUNUP_SAMPLES: usize = 480_000;

/// A 2:1 run-up, 900 -> 1800 rpm over 10 s at 48 kHz: shaft lines 1× and 2×, impacts at order
/// 3.58 ringing at 3 kHz, uniform noise; and a 1-pulse/rev tachometer channel. Returns the
/// record, the tachometer and the true angle.
pub fn runup_record() -> (Vec<f64>, Vec<f64>, ShaftAngle) {
    let angle =
        ShaftAngle::from_speed_table(&[(0.0, 900.0), (10.0, 1800.0)]).expect("a valid speed table");
    let mut state = 0x1234_5678_9abc_def0_u64;
    let mut x = Vec::with_capacity(RUNUP_SAMPLES);
    let mut tacho = Vec::with_capacity(RUNUP_SAMPLES);
    for i in 0..RUNUP_SAMPLES {
        let t = i as f64 / RUNUP_FS_HZ;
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
