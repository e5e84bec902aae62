//! Work planned and bounded before it starts: integration steps, samples, bytes and a time
//! estimate of a [`Scenario`], checked against [`Limits`] whose defaults a laptop survives.
//!
//! The one owner of the limits of the command line (`--max-steps`, `--max-bytes`) and of the
//! Python package (`max_steps=`, `max_bytes=`): [`cost`] is the cost model, [`check`] the
//! refusal, a [`LimitError`] its typed error. The caller says what its bytes are (a file
//! written, arrays returned) and how its knobs are spelled ([`Spelling`]).
//!
//! ```
//! use bearing_dynamics::limits::{check, cost, Limits, Spelling, Work};
//! use bearing_dynamics::Scenario;
//!
//! let s = Scenario::from_ron_str("(integrator: Newmark(dt: 1e-6), duration_s: 1.0)")?;
//! let c = cost(&s, &s.plan()?);
//! let work = Work::new("the simulation", &c, 0);
//! let limits = Limits { max_steps: c.steps - 1, ..Limits::default() };
//! let e = check(&work, &limits, &Spelling::PYTHON).unwrap_err();
//! assert!(e.to_string().contains("max_steps="), "{e}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::scenario::{Integrator, Plan, Scenario};

/// Default limit of integration steps of one command or call: 10^10 (about 9 minutes of
/// Newmark at ~52 ns per step; a 2000 s record at dt = 1 µs needs 2·10^9).
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000_000;

/// Default limit of bytes of one command or call: 8 GB (a 2000 s record of 3 channels at
/// 50 kHz is 2.4 GB as float64).
pub const DEFAULT_MAX_BYTES: u64 = 8_000_000_000;

/// Cost model of the time estimate, ns per Newmark step: a fixed part and a part per ball.
/// Measured on the development VM (README, "Benchmarks": 41–69 ms per simulated second at
/// dt = 1 µs with 9 balls, about 52 ns per step).
const NS_PER_STEP: f64 = 30.0;
const NS_PER_BALL_STEP: f64 = 2.5;

/// Bytes of one float64 value in memory.
const F64_BYTES: u64 = 8;

/// The limits of one command or call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest number of integration steps.
    pub max_steps: u64,
    /// Largest number of bytes (written, or held in memory: the caller says which).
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

/// Bytes of `channels` float64 arrays of `samples` values each in memory (saturates at
/// `u64::MAX`, which any limit refuses).
pub fn array_bytes(samples: u64, channels: u64) -> u64 {
    samples.saturating_mul(channels).saturating_mul(F64_BYTES)
}

/// The work a [`check`] looks at: one simulation or the sum of several.
#[derive(Debug, Clone, PartialEq)]
pub struct Work {
    /// What the work is, for the message ("the simulation", "this shard of the sweep").
    pub what: String,
    /// Integration steps.
    pub steps: u64,
    /// Whether `steps` is exact (all Newmark) or an upper bound (some RK45).
    pub steps_exact: bool,
    /// Estimated wall time, s, if known.
    pub seconds: Option<f64>,
    /// Bytes, as the caller counts them (see [`Spelling::bytes_verb`]).
    pub bytes: u64,
}

impl Work {
    /// The work of one simulation of cost `cost` with `bytes` bytes.
    pub fn new(what: &str, cost: &Cost, bytes: u64) -> Self {
        Self {
            what: what.to_string(),
            steps: cost.steps,
            steps_exact: cost.steps_exact,
            seconds: cost.seconds,
            bytes,
        }
    }
}

/// How the caller's interface spells the limits and its bytes, for the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Spelling {
    /// Prefix of the step limit with its value: `--max-steps ` (CLI), `max_steps=` (Python).
    pub max_steps: &'static str,
    /// Prefix of the byte limit with its value: `--max-bytes `, `max_bytes=`.
    pub max_bytes: &'static str,
    /// What the bytes are, after "would": `write` (files), `return arrays of` (memory).
    pub bytes_verb: &'static str,
}

impl Spelling {
    /// The keyword arguments of the Python package; the bytes are those of the returned arrays.
    pub const PYTHON: Spelling = Spelling {
        max_steps: "max_steps=",
        max_bytes: "max_bytes=",
        bytes_verb: "return arrays of",
    };
}

/// Which limit a [`LimitError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exceeded {
    /// [`Limits::max_steps`].
    Steps,
    /// [`Limits::max_bytes`].
    Bytes,
}

/// Work refused by [`check`]: the estimate, the limit and the way to raise it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.message())]
pub struct LimitError {
    /// Which limit.
    pub exceeded: Exceeded,
    /// The work refused (boxed: the error stays small).
    pub work: Box<Work>,
    /// The limits checked.
    pub limits: Limits,
    /// The spelling of the knobs in the message.
    pub spelling: Spelling,
}

impl LimitError {
    fn message(&self) -> String {
        let w = &self.work;
        let time = w
            .seconds
            .map(|s| format!(", about {} at ~52 ns per step", human_seconds(s)))
            .unwrap_or_default();
        match self.exceeded {
            Exceeded::Steps => {
                let kind = if w.steps_exact {
                    "integration steps"
                } else {
                    "attempted RK45 steps at most (integrator.max_steps)"
                };
                let (need, limit) = distinct_counts(w.steps, self.limits.max_steps);
                format!(
                    "{} needs {need} {kind}{time}, above the limit of {limit}; shorten \
                     duration_s or transient_s, enlarge integrator.dt, or raise the limit with \
                     {}{}",
                    w.what, self.spelling.max_steps, w.steps
                )
            }
            Exceeded::Bytes => {
                let mut limit = human_bytes(self.limits.max_bytes);
                if limit == human_bytes(w.bytes) {
                    limit = format!("{limit} ({} bytes)", self.limits.max_bytes);
                }
                format!(
                    "{} would {} {} ({} bytes){time}, above the limit of {limit}; lower \
                     output_rate_hz, choose fewer channels or a shorter duration, or raise the \
                     limit with {}{}",
                    w.what,
                    self.spelling.bytes_verb,
                    human_bytes(w.bytes),
                    w.bytes,
                    self.spelling.max_bytes,
                    w.bytes
                )
            }
        }
    }
}

/// Refuses work beyond the limits (steps first, then bytes).
pub fn check(work: &Work, limits: &Limits, spelling: &Spelling) -> Result<(), LimitError> {
    let exceeded = if work.steps > limits.max_steps {
        Exceeded::Steps
    } else if work.bytes > limits.max_bytes {
        Exceeded::Bytes
    } else {
        return Ok(());
    };
    Err(LimitError {
        exceeded,
        work: Box::new(work.clone()),
        limits: *limits,
        spelling: *spelling,
    })
}

/// `need` and `limit` (need > limit) in scientific notation with 3 decimals, or as many more as
/// it takes for the two to read differently (2.5000e4 and 2.4997e4, not 2.500e4 twice); exact
/// integers where even 17 significant digits do not separate them.
fn distinct_counts(need: u64, limit: u64) -> (String, String) {
    for p in 3..17 {
        let (a, b) = (
            format!("{:.p$e}", need as f64),
            format!("{:.p$e}", limit as f64),
        );
        if a != b {
            return (a, b);
        }
    }
    (need.to_string(), limit.to_string())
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

#[cfg(test)]
mod tests {
    use super::*;

    const CLI: Spelling = Spelling {
        max_steps: "--max-steps ",
        max_bytes: "--max-bytes ",
        bytes_verb: "write",
    };

    fn planned(ron: &str) -> (Scenario, Cost) {
        let s = Scenario::from_ron_str(ron).unwrap();
        let c = cost(&s, &s.plan().unwrap());
        (s, c)
    }

    #[test]
    fn a_planned_case_has_its_exact_steps_samples_and_estimate() {
        // Table 1 defaults: transient 0.2 s + 1 s at 1 MHz, dt = 1 µs: stride 1.
        let (_, c) = planned("()");
        assert_eq!(c.samples, 1_000_000);
        assert_eq!(c.steps, 1_200_000);
        assert!(c.steps_exact);
        // 1.2e6 * (30 + 2.5 * 9) ns = 63 ms.
        assert!((c.seconds.unwrap() - 0.063).abs() < 1e-9, "{c:?}");
        assert_eq!(array_bytes(c.samples, 3), 24_000_000);
        // 40000 s at 100 kHz: stride 10, (0.2 s + 40000 s) * 1e5 samples * 10 steps.
        let (_, c) = planned("(duration_s: 40000.0, output_rate_hz: 1e5)");
        assert_eq!(c.samples, 4_000_000_000);
        assert_eq!(c.steps, 40_000_200_000);
        assert_eq!(array_bytes(c.samples, 3), 96_000_000_000);
        let (_, c) = planned("(integrator: Rk45())");
        assert!(!c.steps_exact && c.seconds.is_none());
    }

    #[test]
    fn the_refusal_boundary_is_the_limit_itself() {
        let (_, c) = planned("()");
        let w = Work::new("the simulation", &c, 1_200_000);
        let at = Limits {
            max_steps: c.steps,
            max_bytes: 1_200_000,
        };
        check(&w, &at, &CLI).unwrap();
        let below = Limits {
            max_steps: c.steps - 1,
            ..at
        };
        let e = check(&w, &below, &CLI).unwrap_err();
        assert_eq!(e.exceeded, Exceeded::Steps);
        let e = check(
            &w,
            &Limits {
                max_bytes: 1_199_999,
                ..at
            },
            &CLI,
        )
        .unwrap_err();
        assert_eq!(e.exceeded, Exceeded::Bytes);
        assert!(
            e.to_string()
                .contains("above the limit of 1.2 MB (1199999 bytes)"),
            "{e}"
        );
    }

    #[test]
    fn counts_in_the_message_differ() {
        let w = Work {
            what: "the simulation".into(),
            steps: 25_000,
            steps_exact: true,
            seconds: None,
            bytes: 0,
        };
        let limits = Limits {
            max_steps: 24_997,
            ..Limits::default()
        };
        let e = check(&w, &limits, &CLI).unwrap_err().to_string();
        assert_eq!(
            e,
            "the simulation needs 2.5000e4 integration steps, above the limit of 2.4997e4; \
             shorten duration_s or transient_s, enlarge integrator.dt, or raise the limit with \
             --max-steps 25000"
        );
        assert_eq!(
            distinct_counts(u64::MAX, u64::MAX - 1),
            (u64::MAX.to_string(), (u64::MAX - 1).to_string())
        );
        assert_eq!(
            distinct_counts(1_200_000_000_000_000, DEFAULT_MAX_STEPS).0,
            "1.200e15"
        );
    }

    #[test]
    fn dt_1e_15_is_refused_with_an_estimate_and_the_knob() {
        let (_, c) = planned("(integrator: Newmark(dt: 1e-15))");
        assert_eq!(c.steps, 1_200_000_000_000_000);
        let w = Work::new("the simulation", &c, 0);
        let e = check(&w, &Limits::default(), &Spelling::PYTHON)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1.200e15 integration steps")
                && e.contains("max_steps=1200000000000000")
                && e.contains("years"),
            "{e}"
        );
    }

    #[test]
    fn bytes_are_checked() {
        assert_eq!(array_bytes(u64::MAX, 3), u64::MAX);
        let (_, c) = planned("(duration_s: 40000.0, output_rate_hz: 1e5)");
        let w = Work::new("the simulation", &c, array_bytes(c.samples, 3));
        let limits = Limits {
            max_steps: u64::MAX,
            ..Limits::default()
        };
        let e = check(&w, &limits, &Spelling::PYTHON)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("would return arrays of 96.0 GB (96000000000 bytes)")
                && e.contains("max_bytes=96000000000"),
            "{e}"
        );
    }
}
