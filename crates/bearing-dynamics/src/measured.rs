//! [`simulate_measured`]: a scenario simulated and seen through its measurement chain.

use crate::error::SimulationError;
use crate::measurement::{measure, MeasuredRecord, SensorAxis};
use crate::scenario::Scenario;
use crate::simulate::{simulate_with_sink, RunSummary, Sample};

/// A simulated record as a sensor and a DAQ would give it.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredResponse {
    /// The measured channel, its rate, and the RMS of signal and noise.
    pub record: MeasuredRecord,
    /// Time of the first sample since the start of the simulation, s.
    pub t0_s: f64,
    /// The run's counters and kinematic frequencies.
    pub summary: RunSummary,
}

/// Simulates `scenario` and applies its [`measurement`](Scenario::measurement) chain
/// ([`measure`]) to the chosen acceleration; without a measurement the default chain (ẍ,
/// unchanged, at the output rate). Only the chosen channel is kept at the simulation rate; the
/// shaft angle handed to the interference is the driven race's, (rpm/60) τ(t), so shaft lines
/// follow the speed profile.
pub fn simulate_measured(scenario: &Scenario) -> Result<MeasuredResponse, SimulationError> {
    let chain = scenario.measurement.clone().unwrap_or_default();
    let plan = scenario.plan()?;
    let mut source = Vec::with_capacity(plan.samples);
    let axis = chain.channel;
    let mut sink = |s: &Sample<'_>| {
        source.push(match axis {
            SensorAxis::X => s.a_m_s2[0],
            SensorAxis::Y => s.a_m_s2[1],
        });
    };
    let summary = simulate_with_sink(scenario, &mut sink)?;
    let warp = scenario.time_warp()?;
    let shaft_hz = scenario.driven_race_rpm() / 60.0;
    let turns = |t: f64| shaft_hz * warp.as_ref().map_or(t, |w| w.warped(t));
    let t0_s = summary.plan.record_start_s;
    let record = measure(&source, scenario.output_rate_hz, t0_s, &turns, &chain)
        .map_err(|e| SimulationError::Measurement(Box::new(e)))?;
    Ok(MeasuredResponse {
        record,
        t0_s,
        summary,
    })
}
