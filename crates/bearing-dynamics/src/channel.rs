//! Named output channels (`t`, `x`, …, `q1`…`qN`) and [`simulate_channels`], which keeps only
//! the chosen ones.
//!
//! The names are those of `bearing simulate --channels` and of the Python package's
//! `simulate(channels=…)`: one owner for what a channel is called, its unit and its meaning.

use crate::error::SimulationError;
use crate::scenario::Scenario;
use crate::simulate::{simulate_with_sink, simulate_with_sink_cancellable, RunSummary, Sample};
use std::sync::atomic::AtomicBool;

/// One output channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Time since the start of the simulation, s.
    T,
    /// Displacement x (vertical, along gravity), m.
    X,
    /// Displacement y, m.
    Y,
    /// Velocity ẋ, m/s.
    Vx,
    /// Velocity ẏ, m/s.
    Vy,
    /// Acceleration ẍ, m/s².
    Ax,
    /// Acceleration ÿ, m/s².
    Ay,
    /// Contact force of ball j (1-based), N.
    Q(usize),
}

/// A channel list is invalid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChannelError {
    /// A name that is not a channel of the scenario.
    #[error(
        "unknown channel {name:?}; known: t, x, y, vx, vy, ax, ay, q1..q{n_balls} \
         (contact force of ball j)"
    )]
    Unknown {
        /// The name given.
        name: String,
        /// Number of balls of the scenario (range of `qJ`).
        n_balls: usize,
    },
    /// A channel appears twice.
    #[error("channel {name:?} is listed twice")]
    Duplicate {
        /// Its canonical name.
        name: String,
    },
    /// The list is empty.
    #[error("no channels chosen")]
    Empty,
}

impl Channel {
    /// The kinematic channels, in their canonical order: t, x, y, vx, vy, ax, ay.
    pub const KINEMATIC: [Channel; 7] = [
        Channel::T,
        Channel::X,
        Channel::Y,
        Channel::Vx,
        Channel::Vy,
        Channel::Ax,
        Channel::Ay,
    ];

    /// The default choice of `bearing simulate` and the Python package: t, ax, ay.
    pub const DEFAULT: [Channel; 3] = [Channel::T, Channel::Ax, Channel::Ay];

    /// Parses a channel name (surrounding white space ignored) for a bearing of `n_balls` balls.
    pub fn parse(name: &str, n_balls: usize) -> Result<Channel, ChannelError> {
        let c = match name.trim() {
            "t" => Channel::T,
            "x" => Channel::X,
            "y" => Channel::Y,
            "vx" => Channel::Vx,
            "vy" => Channel::Vy,
            "ax" => Channel::Ax,
            "ay" => Channel::Ay,
            other => match other
                .strip_prefix('q')
                .and_then(|j| j.parse::<usize>().ok())
            {
                Some(j) if (1..=n_balls).contains(&j) => Channel::Q(j),
                _ => {
                    return Err(ChannelError::Unknown {
                        name: other.to_owned(),
                        n_balls,
                    })
                }
            },
        };
        Ok(c)
    }

    /// Parses a channel list for `scenario` (non-empty, no repeats) and turns on its ball-force
    /// recording if a `qJ` is asked for.
    pub fn parse_list<S: AsRef<str>>(
        names: &[S],
        scenario: &mut Scenario,
    ) -> Result<Vec<Channel>, ChannelError> {
        if names.is_empty() {
            return Err(ChannelError::Empty);
        }
        let n_balls = scenario.geometry.n_balls();
        let mut out = Vec::with_capacity(names.len());
        for n in names {
            let c = Channel::parse(n.as_ref(), n_balls)?;
            if out.contains(&c) {
                return Err(ChannelError::Duplicate { name: c.name() });
            }
            if matches!(c, Channel::Q(_)) {
                scenario.record.ball_forces = true;
            }
            out.push(c);
        }
        Ok(out)
    }

    /// Canonical name.
    pub fn name(&self) -> String {
        match self {
            Channel::T => "t".into(),
            Channel::X => "x".into(),
            Channel::Y => "y".into(),
            Channel::Vx => "vx".into(),
            Channel::Vy => "vy".into(),
            Channel::Ax => "ax".into(),
            Channel::Ay => "ay".into(),
            Channel::Q(j) => format!("q{j}"),
        }
    }

    /// SI unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Channel::T => "s",
            Channel::X | Channel::Y => "m",
            Channel::Vx | Channel::Vy => "m/s",
            Channel::Ax | Channel::Ay => "m/s^2",
            Channel::Q(_) => "N",
        }
    }

    /// What it is.
    pub fn description(&self) -> String {
        match self {
            Channel::T => "time since the start of the simulation".into(),
            Channel::X => "outer-race displacement x (vertical, along gravity)".into(),
            Channel::Y => "outer-race displacement y (horizontal)".into(),
            Channel::Vx => "velocity dx/dt".into(),
            Channel::Vy => "velocity dy/dt".into(),
            Channel::Ax => "acceleration d2x/dt2 (the paper's vertical acceleration)".into(),
            Channel::Ay => "acceleration d2y/dt2".into(),
            Channel::Q(j) => format!("Hertzian contact force of ball {j}"),
        }
    }

    /// The channel's value in one sample (NaN for a `qJ` when the run records no ball forces).
    pub fn value(&self, s: &Sample<'_>) -> f64 {
        match self {
            Channel::T => s.t_s,
            Channel::X => s.x_m[0],
            Channel::Y => s.x_m[1],
            Channel::Vx => s.v_m_s[0],
            Channel::Vy => s.v_m_s[1],
            Channel::Ax => s.a_m_s2[0],
            Channel::Ay => s.a_m_s2[1],
            Channel::Q(j) => s.ball_forces_n.get(j - 1).copied().unwrap_or(f64::NAN),
        }
    }
}

/// The chosen channels of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelRecord {
    /// The channels, in the order asked for.
    pub channels: Vec<Channel>,
    /// One column per channel, each `summary.stats.samples` long.
    pub columns: Vec<Vec<f64>>,
    /// Counters, frequencies, initial state and time plan of the run.
    pub summary: RunSummary,
}

impl ChannelRecord {
    /// The first non-finite value as `(channel, sample index, value)`, if any (a diverged run).
    pub fn first_non_finite(&self) -> Option<(Channel, usize, f64)> {
        self.channels
            .iter()
            .zip(&self.columns)
            .find_map(|(c, col)| {
                col.iter()
                    .enumerate()
                    .find(|(_, v)| !v.is_finite())
                    .map(|(i, v)| (*c, i, *v))
            })
    }
}

/// Runs `scenario` and keeps only `channels` (columns preallocated once from the time plan).
/// `on_sample` is called with each sample's index (for progress display). A `qJ` channel needs
/// `scenario.record.ball_forces` (set by [`Channel::parse_list`]); without it the column is NaN.
pub fn simulate_channels(
    scenario: &Scenario,
    channels: &[Channel],
    on_sample: impl FnMut(usize),
) -> Result<ChannelRecord, SimulationError> {
    channels_run(scenario, channels, on_sample, None)
}

/// [`simulate_channels`] that stops early when `cancel` becomes true (see
/// [`simulate_with_sink_cancellable`]); not cancelled, the record is the same bits.
pub fn simulate_channels_cancellable(
    scenario: &Scenario,
    channels: &[Channel],
    on_sample: impl FnMut(usize),
    cancel: &AtomicBool,
) -> Result<ChannelRecord, SimulationError> {
    channels_run(scenario, channels, on_sample, Some(cancel))
}

fn channels_run(
    scenario: &Scenario,
    channels: &[Channel],
    mut on_sample: impl FnMut(usize),
    cancel: Option<&AtomicBool>,
) -> Result<ChannelRecord, SimulationError> {
    let n = scenario.plan()?.samples;
    let mut columns: Vec<Vec<f64>> = channels.iter().map(|_| Vec::with_capacity(n)).collect();
    let mut sink = |s: &Sample<'_>| {
        for (col, ch) in columns.iter_mut().zip(channels) {
            col.push(ch.value(s));
        }
        on_sample(s.index);
    };
    let summary = match cancel {
        Some(c) => simulate_with_sink_cancellable(scenario, &mut sink, c)?,
        None => simulate_with_sink(scenario, &mut sink)?,
    };
    Ok(ChannelRecord {
        channels: channels.to_vec(),
        columns,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_errors_name_the_channel() {
        let mut s = Scenario::default();
        let names = ["t", "x", "y", "vx", "vy", "ax", "ay", " q9 "];
        let ch = Channel::parse_list(&names, &mut s).unwrap();
        assert!(s.record.ball_forces);
        let back: Vec<String> = ch.iter().map(Channel::name).collect();
        assert_eq!(back, ["t", "x", "y", "vx", "vy", "ax", "ay", "q9"]);
        assert_eq!(&ch[..7], &Channel::KINEMATIC);
        let e = Channel::parse("q10", 9).unwrap_err();
        assert!(e.to_string().contains("\"q10\"") && e.to_string().contains("q1..q9"));
        let e = Channel::parse_list(&["ax", "ax"], &mut s).unwrap_err();
        assert_eq!(e, ChannelError::Duplicate { name: "ax".into() });
        let none: [&str; 0] = [];
        assert_eq!(Channel::parse_list(&none, &mut s), Err(ChannelError::Empty));
    }

    #[test]
    fn simulate_channels_equals_the_full_response() {
        let mut s = Scenario::from_ron_str(
            "(transient_s: 0.0, duration_s: 0.002, output_rate_hz: 1e5, \
             faults: [ConstantLoad(fx_n: 5.0, fy_n: 0.0)])",
        )
        .unwrap();
        let ch = Channel::parse_list(&["ax", "t", "q3"], &mut s).unwrap();
        let mut calls = 0;
        let rec = simulate_channels(&s, &ch, |_| calls += 1).unwrap();
        let full = crate::simulate(&s).unwrap();
        assert_eq!(calls, 200);
        assert_eq!(rec.columns[0], full.ax_m_s2);
        assert_eq!(rec.columns[1], full.time_s);
        assert_eq!(&rec.columns[2], &full.ball_forces_n.unwrap()[2]);
        assert_eq!(rec.first_non_finite(), None);
    }

    #[test]
    fn a_cancellable_run_is_the_same_bits_and_stops_when_asked() {
        use bearing_integrators::IntegrationError;
        for integrator in ["Newmark()", "Rk45()"] {
            let mut s = Scenario::from_ron_str(&format!(
                "(transient_s: 0.0, duration_s: 1.0, output_rate_hz: 1e3, \
                 integrator: {integrator})"
            ))
            .unwrap();
            let ch = Channel::parse_list(&["t", "ax", "q1"], &mut s).unwrap();
            let plain = simulate_channels(&s, &ch, |_| {}).unwrap();
            let flag = AtomicBool::new(false);
            let rec = simulate_channels_cancellable(&s, &ch, |_| {}, &flag).unwrap();
            assert_eq!(rec.columns, plain.columns);
            flag.store(true, std::sync::atomic::Ordering::Relaxed);
            let Err(e) = simulate_channels_cancellable(&s, &ch, |_| {}, &flag) else {
                panic!("{integrator}: not cancelled");
            };
            assert!(
                matches!(
                    e,
                    SimulationError::Integration(IntegrationError::Cancelled { .. })
                ),
                "{e}"
            );
        }
    }
}
