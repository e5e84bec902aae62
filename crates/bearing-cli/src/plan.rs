//! Work planned and bounded before it starts: integration steps, samples, bytes on disk and a
//! time estimate, checked against limits (`--max-steps`, `--max-bytes`) whose defaults a laptop
//! survives. The limits, their defaults, the cost model and the check are those of
//! [`bearing_dynamics::limits`] (shared with the Python package); this module adds what belongs
//! to the command line: the flags' parser, their spelling and the bytes of the files written.

use anyhow::Result;
pub use bearing_dynamics::limits::{
    cost, human_bytes, human_seconds, Cost, Limits, DEFAULT_MAX_BYTES, DEFAULT_MAX_STEPS,
};
use bearing_dynamics::limits::{Spelling, Work};

/// Bytes per value of a CSV output (the shortest round-trip form of a float, about 22
/// characters, plus the separator).
pub const CSV_BYTES_PER_VALUE: u64 = 24;

/// The command line's spelling of the limits; its bytes are those of the files written.
pub const CLI: Spelling = Spelling {
    max_steps: "--max-steps ",
    max_bytes: "--max-bytes ",
    bytes_verb: "write",
};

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

/// Refuses work beyond the limits, with the estimate and the way to raise the limit. `what`
/// names the work ("the simulation", "this shard of the sweep"); the check and its message are
/// [`bearing_dynamics::limits::check`]'s.
pub fn check(
    what: &str,
    steps: u64,
    steps_exact: bool,
    seconds: Option<f64>,
    bytes: u64,
    limits: &Limits,
) -> Result<()> {
    let work = Work {
        what: what.to_string(),
        steps,
        steps_exact,
        seconds,
        bytes,
    };
    bearing_dynamics::limits::check(&work, limits, &CLI)?;
    Ok(())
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
    use bearing_dynamics::Scenario;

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
            e.contains("1.200e15")
                && e.contains("--max-steps 1200000000000000")
                && e.contains("years"),
            "{e}"
        );
        // Limits just below the need: the two counts read differently.
        let below = Limits {
            max_steps: 24_997,
            ..Limits::default()
        };
        let e = check("x", 25_000, true, None, 0, &below)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("needs 2.5000e4 ") && e.contains("limit of 2.4997e4;"),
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
