//! Work planned and bounded before it starts: integration steps, samples, bytes on disk and a
//! time estimate, checked against limits (`--max-steps`, `--max-bytes`) whose defaults a laptop
//! survives.

use anyhow::{bail, Result};
use bearing_dynamics::{Integrator, Plan, Scenario};

/// Default limit of integration steps of one command: 10^10 (about 9 minutes of Newmark at
/// ~52 ns per step; a 2000 s record at dt = 1 µs needs 2·10^9).
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000_000;

/// Default limit of bytes written by one command: 8 GB (a 2000 s record of 3 channels at 50 kHz
/// is 2.4 GB as .npy).
pub const DEFAULT_MAX_BYTES: u64 = 8_000_000_000;

/// Cost model of the time estimate, ns per Newmark step: a fixed part and a part per ball.
/// Measured on the development VM (README, "Benchmarks": 41–69 ms per simulated second at
/// dt = 1 µs with 9 balls, about 52 ns per step).
const NS_PER_STEP: f64 = 30.0;
const NS_PER_BALL_STEP: f64 = 2.5;

/// Bytes per value of a CSV output (the shortest round-trip form of a float, about 22
/// characters, plus the separator).
pub const CSV_BYTES_PER_VALUE: u64 = 24;

/// The limits of one command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest number of integration steps.
    pub max_steps: u64,
    /// Largest number of bytes written.
    pub max_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_steps: DEFAULT_MAX_STEPS,
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }
}

/// Parses a count such as `20000000000` or `2e10` (clap value parser).
pub fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim().replace('_', "");
    if let Ok(n) = t.parse::<u64>() {
        return Ok(n);
    }
    match t.parse::<f64>() {
        Ok(x) if (0.0..1.8e19).contains(&x) && x.fract() == 0.0 => Ok(x as u64),
        _ => Err(format!(
            "{s:?} is not a non-negative whole number (e.g. 20000000000 or 2e10)"
        )),
    }
}

/// What one simulation will cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Integration steps (Newmark: planned; RK45: the attempted-step limit).
    pub steps: u64,
    /// Whether `steps` is exact (Newmark) or an upper bound (RK45).
    pub steps_exact: bool,
    /// Output samples.
    pub samples: u64,
    /// Estimated wall time, s (Newmark only; RK45 adapts its steps).
    pub seconds: Option<f64>,
}

/// The cost of `scenario` with its `plan`.
pub fn cost(scenario: &Scenario, plan: &Plan) -> Cost {
    let n_balls = scenario.geometry.n_balls() as f64;
    let newmark = matches!(scenario.integrator, Integrator::Newmark(_));
    Cost {
        steps: plan.steps,
        steps_exact: newmark,
        samples: plan.samples as u64,
        seconds: newmark
            .then_some(plan.steps as f64 * (NS_PER_STEP + NS_PER_BALL_STEP * n_balls) * 1e-9),
    }
}

/// A duration for people: `42 s`, `3.5 min`, `2.1 h`, `4.0 days`, `3.1e3 years`.
pub fn human_seconds(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s < 3.0e7 {
        format!("{:.1} days", s / 86_400.0)
    } else {
        format!("{:.1e} years", s / 3.156e7)
    }
}

/// Refuses work beyond the limits, with the estimate and the way to raise the limit. `what`
/// names the work ("the simulation", "this shard of the sweep").
pub fn check(
    what: &str,
    steps: u64,
    steps_exact: bool,
    seconds: Option<f64>,
    bytes: u64,
    limits: &Limits,
) -> Result<()> {
    let time = seconds
        .map(|s| format!(", about {} at ~52 ns per step", human_seconds(s)))
        .unwrap_or_default();
    if steps > limits.max_steps {
        let kind = if steps_exact {
            "integration steps"
        } else {
            "attempted RK45 steps at most (integrator.max_steps)"
        };
        bail!(
            "{what} needs {steps:.3e} {kind}{time}, above the limit of {:.3e}; shorten \
             duration_s or transient_s, enlarge integrator.dt, or raise the limit with \
             --max-steps {}",
            limits.max_steps as f64,
            steps,
            steps = steps as f64,
        );
    }
    if bytes > limits.max_bytes {
        bail!(
            "{what} would write {} ({bytes} bytes){time}, above the limit of {}; lower \
             output_rate_hz, choose fewer channels or a shorter duration, or raise the limit \
             with --max-bytes {bytes}",
            human_bytes(bytes),
            human_bytes(limits.max_bytes)
        );
    }
    Ok(())
}

/// Bytes for people (decimal units).
pub fn human_bytes(b: u64) -> String {
    let x = b as f64;
    if x < 1e3 {
        format!("{b} B")
    } else if x < 1e6 {
        format!("{:.1} kB", x / 1e3)
    } else if x < 1e9 {
        format!("{:.1} MB", x / 1e6)
    } else if x < 1e12 {
        format!("{:.1} GB", x / 1e9)
    } else {
        format!("{:.1} TB", x / 1e12)
    }
}

/// Bytes of a signal file of `samples` × `channels` (checked: saturates at u64::MAX, which any
/// limit refuses).
pub fn signal_bytes(samples: u64, channels: u64, csv: bool) -> u64 {
    let per = if csv { CSV_BYTES_PER_VALUE } else { 8 };
    samples
        .saturating_mul(channels)
        .saturating_mul(per)
        .saturating_add(128)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse_in_both_notations() {
        assert_eq!(parse_count("2e10"), Ok(20_000_000_000));
        assert_eq!(parse_count("1_000"), Ok(1000));
        assert_eq!(parse_count("18446744073709551615"), Ok(u64::MAX));
        assert!(parse_count("-1").is_err());
        assert!(parse_count("1.5").is_err());
        assert!(parse_count("1e300").is_err());
    }

    #[test]
    fn dt_1e_15_is_refused_with_an_estimate_and_the_flag() {
        let s = Scenario::from_ron_str("(integrator: Newmark(dt: 1e-15))").unwrap();
        let plan = s.plan().unwrap();
        let c = cost(&s, &plan);
        assert_eq!(c.steps, 1_200_000_000_000_000);
        let e = check(
            "the simulation",
            c.steps,
            true,
            c.seconds,
            0,
            &Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("1.200e15") && e.contains("--max-steps") && e.contains("years"),
            "{e}"
        );
        // The default scenario passes, with an estimate of 1.2e6 * 52.5 ns = 63 ms.
        let s = Scenario::default();
        let c = cost(&s, &s.plan().unwrap());
        assert!((c.seconds.unwrap() - 0.063).abs() < 1e-9, "{c:?}");
        check("x", c.steps, true, c.seconds, 1000, &Limits::default()).unwrap();
    }

    #[test]
    fn bytes_are_checked() {
        assert_eq!(signal_bytes(u64::MAX, 3, false), u64::MAX);
        let e = check("x", 1, true, None, u64::MAX, &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("--max-bytes"), "{e}");
    }
}
