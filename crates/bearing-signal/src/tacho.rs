//! Tachometer channel → shaft angle and instantaneous speed, as MATLAB's `tachorpm` does.
//!
//! **Pulses.** A pulse is a rising crossing of the trigger level `L` by a Schmitt trigger of
//! width `h`: the signal must have fallen below `L − h/2` since the last pulse and rise above
//! `L + h/2`; the pulse time is the crossing of `L` itself, interpolated linearly between the
//! two samples that straddle it (sub-sample accurate for a steep edge). By default `L` is
//! midway between the record's smallest and largest sample and `h` a tenth of that range.
//!
//! **Angle.** Pulse k is at θ_k = k/P turns for P pulses per revolution. Intervals are checked
//! against the median of their neighbours (two on each side, `tachorpm`'s outlier removal works
//! on the same principle): an interval close to n ≥ 2 times the local median is n − 1 missing
//! pulses (θ advances by n/P); a pulse that makes an interval shorter than half of it is
//! spurious and dropped. The knot rates are the slopes of the parabolas through each three
//! consecutive pulses (second-order accurate on unequal spacing), and the angle between pulses
//! is the monotone cubic of [`ShaftAngle`]. Speed is the angle's derivative: 60 dθ/dt rpm.
//!
//! ```
//! use bearing_signal::tacho::{tacho_angle, TachoOptions};
//! // A 1-pulse/rev square wave of a shaft at 1500 rpm, sampled at 10 kHz.
//! let fs = 10_000.0;
//! let x: Vec<f64> = (0..20_000).map(|i| if (i as f64 / fs * 25.0).fract() < 0.3 { 5.0 } else { 0.0 }).collect();
//! let t = tacho_angle(&x, fs, &TachoOptions { pulses_per_rev: 1, ..TachoOptions::default() })?;
//! assert!((t.angle.speed_rpm_at(1.0) - 1500.0).abs() < 1e-6);
//! # Ok::<(), bearing_signal::SignalError>(())
//! ```

use crate::error::{check_sample_rate, check_signal, Result, SignalError};
use crate::orders::ShaftAngle;
use serde::{Deserialize, Serialize};

/// Options of [`tacho_angle`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TachoOptions {
    /// P, pulses per revolution (≥ 1; default 1).
    pub pulses_per_rev: u32,
    /// Trigger level L in the units of the channel; `None`: midway between its extremes.
    pub trigger_level: Option<f64>,
    /// Hysteresis h as a fraction of the channel's range (0..1; default 0.1).
    pub hysteresis_fraction: f64,
}

impl Default for TachoOptions {
    fn default() -> Self {
        Self {
            pulses_per_rev: 1,
            trigger_level: None,
            hysteresis_fraction: 0.1,
        }
    }
}

/// The angle read from a tachometer channel and what the reading found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TachoAngle {
    /// The shaft angle (θ = 0 at the first pulse).
    #[serde(skip)]
    pub angle: ShaftAngle,
    /// Pulses detected.
    pub pulses: usize,
    /// Pulses judged missing (filled in by the angle).
    pub missing_pulses: usize,
    /// Pulses judged spurious and dropped.
    pub rejected_pulses: usize,
    /// Lowest speed at a pulse, rpm.
    pub speed_min_rpm: f64,
    /// Highest speed at a pulse, rpm.
    pub speed_max_rpm: f64,
}

/// The pulse times (s, first sample at t = 0) of a tachometer channel (module docs).
///
/// # Errors
/// [`SignalError`] naming `tacho` (empty, not finite, constant) or `hysteresis_fraction`.
pub fn pulse_times(x: &[f64], fs_hz: f64, options: &TachoOptions) -> Result<Vec<f64>> {
    check_signal("tacho", x, 2)?;
    check_sample_rate(fs_hz)?;
    let h_frac = options.hysteresis_fraction;
    if !(0.0..1.0).contains(&h_frac) {
        return Err(SignalError::InvalidParameter {
            field: "hysteresis_fraction",
            value: h_frac,
            reason: "must lie in [0, 1)",
        });
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    crate::error::check_has_signal("tacho", x)?;
    let level = options.trigger_level.unwrap_or(0.5 * (lo + hi));
    if !level.is_finite() {
        return Err(SignalError::NonFinite {
            field: "trigger_level",
            index: 0,
            value: level,
        });
    }
    let half = 0.5 * h_frac * (hi - lo);
    let (arm, fire) = (level - half, level + half);
    let mut times = Vec::new();
    let mut armed = x[0] < arm;
    let mut crossing = None;
    for i in 1..x.len() {
        let (a, b) = (x[i - 1], x[i]);
        if a < level && b >= level {
            crossing = Some(i as f64 - 1.0 + (level - a) / (b - a));
        }
        if armed && b >= fire {
            if let Some(c) = crossing {
                times.push(c / fs_hz);
            }
            armed = false;
        } else if b < arm {
            armed = true;
        }
    }
    Ok(times)
}

/// The median of up to four intervals around interval `i` (not counting it).
fn local_median(dt: &[f64], i: usize) -> f64 {
    let mut v = [0.0; 4];
    let mut n = 0;
    let lo = i.saturating_sub(2);
    for (j, &d) in dt.iter().enumerate().take(i + 3).skip(lo) {
        if j != i {
            v[n] = d;
            n += 1;
        }
    }
    if n == 0 {
        return dt[i];
    }
    let v = &mut v[..n];
    v.sort_by(f64::total_cmp);
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Drops spurious pulses (an interval below half its local median: the later pulse goes) and
/// returns the kept times and the count dropped.
fn drop_spurious(times: &[f64]) -> (Vec<f64>, usize) {
    let mut kept: Vec<f64> = times.to_vec();
    let mut dropped = 0;
    loop {
        let dt: Vec<f64> = kept.windows(2).map(|w| w[1] - w[0]).collect();
        let bad = (0..dt.len()).find(|&i| dt[i] < 0.5 * local_median(&dt, i));
        match bad {
            Some(i) if kept.len() > 3 => {
                kept.remove(i + 1);
                dropped += 1;
            }
            _ => return (kept, dropped),
        }
    }
}

/// The shaft angle of pulse times: θ at each pulse in turns (missing pulses counted), and the
/// number of missing pulses.
fn pulse_turns(times: &[f64], ppr: f64) -> (Vec<f64>, usize) {
    let dt: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let mut turns = Vec::with_capacity(times.len());
    let mut missing = 0;
    let mut count = 0.0;
    turns.push(0.0);
    for i in 0..dt.len() {
        let r = dt[i] / local_median(&dt, i);
        let steps = if r >= 1.5 { r.round().max(2.0) } else { 1.0 };
        missing += (steps - 1.0) as usize;
        count += steps;
        turns.push(count / ppr);
    }
    (turns, missing)
}

/// The slope at the middle point of the parabola through three points (and at the ends, of the
/// parabola through the first or last three).
pub(crate) fn parabola_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n == 2 {
        let s = (y[1] - y[0]) / (t[1] - t[0]);
        return vec![s, s];
    }
    let slope3 = |i: usize, at: usize| {
        let (t0, t1, t2) = (t[i], t[i + 1], t[i + 2]);
        let (y0, y1, y2) = (y[i], y[i + 1], y[i + 2]);
        let x = t[at];
        // Derivative of the Lagrange parabola at x.
        y0 * ((x - t1) + (x - t2)) / ((t0 - t1) * (t0 - t2))
            + y1 * ((x - t0) + (x - t2)) / ((t1 - t0) * (t1 - t2))
            + y2 * ((x - t0) + (x - t1)) / ((t2 - t0) * (t2 - t1))
    };
    (0..n)
        .map(|k| {
            let i = k.saturating_sub(1).min(n - 3);
            slope3(i, k)
        })
        .collect()
}

/// Adds knots at `start` (before the first pulse) and `end` (after the last) on the parabolas
/// through the three pulses nearest each end.
fn extend_to(times: &mut Vec<f64>, turns: &mut Vec<f64>, start: f64, end: f64) {
    let at = |t: &[f64], y: &[f64], x: f64| {
        let l = |i: usize, j: usize, k: usize| {
            (x - t[j]) * (x - t[k]) / ((t[i] - t[j]) * (t[i] - t[k]))
        };
        y[0] * l(0, 1, 2) + y[1] * l(1, 0, 2) + y[2] * l(2, 0, 1)
    };
    let n = times.len();
    if end > times[n - 1] {
        let v = at(&times[n - 3..], &turns[n - 3..], end);
        if v > turns[n - 1] {
            times.push(end);
            turns.push(v);
        }
    }
    if start < times[0] {
        let v = at(&times[..3], &turns[..3], start);
        if v < turns[0] {
            times.insert(0, start);
            turns.insert(0, v);
        }
    }
}

/// Reads a tachometer channel: pulses, outliers, the angle and the speed (module docs).
///
/// # Errors
/// As [`pulse_times`]; [`SignalError::InvalidParameter`] naming `pulses_per_rev` (0) and
/// [`SignalError::TooShort`] naming `tacho_pulses` when fewer than 3 pulses are found.
pub fn tacho_angle(x: &[f64], fs_hz: f64, options: &TachoOptions) -> Result<TachoAngle> {
    if options.pulses_per_rev == 0 {
        return Err(SignalError::InvalidParameter {
            field: "pulses_per_rev",
            value: 0.0,
            reason: "must be >= 1",
        });
    }
    let raw = pulse_times(x, fs_hz, options)?;
    let span = (0.0, (x.len() - 1) as f64 / fs_hz);
    angle_of_pulses(&raw, f64::from(options.pulses_per_rev), Some(span))
}

/// The angle of given pulse times (s), `ppr` pulses per revolution; as [`tacho_angle`] after
/// the pulse detection. With `span` = (start, end) of the record, the angle before the first
/// pulse and after the last follows the parabola through the three pulses nearest that end
/// (exact on a ramp; a constant rate would be off by the acceleration times up to a period).
///
/// # Errors
/// [`SignalError::TooShort`] naming `tacho_pulses` for fewer than 3 pulses; as
/// [`ShaftAngle::from_knots`].
pub fn angle_of_pulses(raw: &[f64], ppr: f64, span: Option<(f64, f64)>) -> Result<TachoAngle> {
    if raw.len() < 3 {
        return Err(SignalError::TooShort {
            field: "tacho_pulses",
            len: raw.len(),
            min: 3,
        });
    }
    let (mut times, rejected) = drop_spurious(raw);
    let (mut turns, missing) = pulse_turns(&times, ppr);
    let pulses = times.len();
    if let Some((start, end)) = span {
        extend_to(&mut times, &mut turns, start, end);
    }
    let rates = parabola_slopes(&times, &turns);
    let (lo, hi) = rates
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let angle = ShaftAngle::from_knots(times, turns, rates)?;
    Ok(TachoAngle {
        angle,
        pulses,
        missing_pulses: missing,
        rejected_pulses: rejected,
        speed_min_rpm: 60.0 * lo,
        speed_max_rpm: 60.0 * hi,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use bearing_testkit::lcg_uniform as lcg;

    /// A pulse train of the truth angle `turns(t)`: pulse k at θ = k/P with jitter, the edge a
    /// linear rise over 2 samples, pulses of 0.3/P turns; pulse `drop` left out.
    fn pulses(turns: &dyn Fn(f64) -> f64, ppr: f64, fs: f64, n: usize, drop: usize) -> Vec<f64> {
        // Pulse times by bisection on the truth.
        let t_end = n as f64 / fs;
        let total = turns(t_end);
        let mut seed = 11u64;
        let mut edges = Vec::new();
        let mut k = 1.0;
        while k / ppr < total {
            let (mut a, mut b) = (0.0, t_end);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if turns(m) < k / ppr {
                    a = m;
                } else {
                    b = m;
                }
            }
            // 2 µs peak-to-peak jitter (uniform, σ ≈ 0.6 µs).
            edges.push(a + 2e-6 * lcg(&mut seed));
            k += 1.0;
        }
        let mut x = vec![0.0; n];
        let width = 0.3 / ppr;
        for (j, &te) in edges.iter().enumerate() {
            if j == drop {
                continue;
            }
            let i0 = (te * fs).floor() as usize;
            let mut i = i0;
            while i < n && turns(i as f64 / fs) < turns(te) + width {
                let rise = ((i as f64 / fs - te) * fs / 2.0).clamp(0.0, 1.0);
                x[i] = 5.0 * rise;
                i += 1;
            }
        }
        x
    }

    #[test]
    fn run_up_speed_within_0_1_percent_with_jitter_and_a_missing_pulse() {
        // 900 -> 1800 rpm over 4 s: θ = 15 t + 1.875 t² turns; 2 pulses/rev at 20 kHz.
        let fs = 20_000.0;
        let truth = |t: f64| 15.0 * t + 1.875 * t * t;
        let x = pulses(&truth, 2.0, fs, 80_000, 40);
        let o = TachoOptions {
            pulses_per_rev: 2,
            ..TachoOptions::default()
        };
        let r = tacho_angle(&x, fs, &o).unwrap();
        assert_eq!(r.missing_pulses, 1);
        assert_eq!(r.rejected_pulses, 0);
        let mut worst = 0.0f64;
        for i in 1..80 {
            let t = 0.05 * i as f64;
            let rpm = r.angle.speed_rpm_at(t);
            let truth_rpm = 60.0 * (15.0 + 3.75 * t);
            worst = worst.max((rpm / truth_rpm - 1.0).abs());
        }
        eprintln!("tacho 2:1 run-up: worst relative speed error {worst:.2e}");
        assert!(worst < 1e-3, "worst relative error {worst}");
        // The angle itself: θ(3 s) − θ(1 s) within 1e-3 turn.
        let e = (r.angle.turns_at(3.0) - r.angle.turns_at(1.0) - (truth(3.0) - truth(1.0))).abs();
        assert!(e < 1e-3, "{e}");
    }

    #[test]
    fn a_spurious_pulse_is_dropped() {
        let raw: Vec<f64> = (0..20).map(|k| k as f64 * 0.04).chain([0.405]).collect();
        let mut raw = raw;
        raw.sort_by(f64::total_cmp);
        let r = angle_of_pulses(&raw, 1.0, None).unwrap();
        assert_eq!(r.rejected_pulses, 1);
        assert!((r.angle.speed_rpm_at(0.3) - 1500.0).abs() < 1e-9);
    }

    #[test]
    fn refuses_dead_channels_and_no_pulses() {
        let o = TachoOptions::default();
        assert!(matches!(
            tacho_angle(&[1.0; 100], 1000.0, &o),
            Err(SignalError::NoSignal { .. })
        ));
        let one: Vec<f64> = (0..100).map(|i| f64::from(u8::from(i > 50))).collect();
        assert!(matches!(
            tacho_angle(&one, 1000.0, &o),
            Err(SignalError::TooShort {
                field: "tacho_pulses",
                ..
            })
        ));
    }
}
