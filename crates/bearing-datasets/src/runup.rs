//! Simulated run-ups (issue 25): the order-domain diagnosis scored on records whose speed
//! changes, with the truth attached.
//!
//! A [`RunupSpec`] takes the cases of a [`SyntheticSpec`] (the same machine, defects, sensor,
//! noise) and replaces each one's speed by a linear run-up from `top_rpm / ratio` to `top_rpm`
//! over the record, `ratio` cycled through [`RunupSpec::ratios`] (2 is the 2:1 run-up of the
//! issue). The shaft interference is fixed at the first two harmonics of
//! [`RUNUP_SHAFT_HARMONICS_M_S2`] (a rotor's residual unbalance; the constant-speed sets draw it
//! from 0, which would leave some records without any shaft line to track). Every record is
//! diagnosed three ways:
//!
//! * **constant speed**: [`bearing_diagnosis::diagnose`] at the record's mean speed, the
//!   analysis of every release before issue 25;
//! * **tachometer**: pulses at every revolution of the true shaft angle, each with a uniform
//!   jitter of ± [`TACHO_JITTER_S`], one pulse dropped, read by
//!   [`bearing_signal::tacho::angle_of_pulses`], then [`bearing_diagnosis::diagnose_in_orders`];
//! * **tacholess**: the speed tracked from the record, searched in 0.4–1.2 × `top_rpm`, by
//!   [`bearing_diagnosis::resolve_speed_for_machine`] (the impulse trains of the bearing's race
//!   faults in the envelope when one stands out after the union bound of its search, the shaft
//!   line otherwise: [`bearing_diagnosis::tacholess`]), then [`bearing_diagnosis::diagnose_varying`].
//!
//! The speed recovered both ways is compared with the truth (largest relative error over the
//! record).

use bearing_diagnosis::{
    diagnose, diagnose_in_orders, diagnose_varying, resolve_speed_for_machine, DiagnosisOptions,
    ResolvedSpeed, SpeedInput, Verdict,
};
use bearing_kinematics::SpeedProfile;
use bearing_signal::{ShaftAngle, TrackOptions};
use serde::{Deserialize, Serialize};

use crate::benchmark::machine_of;
use crate::closed_loop::{score_in_parallel, ScoredRecord};
use crate::manifest::RecordFault;
use crate::synthetic::{synthesize, SyntheticSpec};
use crate::{DatasetError, RecordProblem};

/// Shaft-harmonic amplitudes of every run-up record, m/s² (1×, 2×).
pub const RUNUP_SHAFT_HARMONICS_M_S2: [f64; 2] = [2.0, 0.5];

/// Peak jitter of the simulated tachometer's pulse times, s (uniform in ± this).
pub const TACHO_JITTER_S: f64 = 5e-6;

/// A set of simulated run-ups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunupSpec {
    /// The cases (faults, sizes, SNRs, healthy records, sensor, noise); its `speeds_rpm` is
    /// replaced by `top_rpm`.
    pub base: SyntheticSpec,
    /// Speed at the end of each run-up, rpm (default 1800).
    pub top_rpm: f64,
    /// Ratios top / start cycled through the records (default 1.25, 1.5, 1.75, 2).
    pub ratios: Vec<f64>,
}

impl Default for RunupSpec {
    fn default() -> Self {
        Self {
            base: SyntheticSpec {
                name: "runup".into(),
                faults: vec![RecordFault::OuterRace, RecordFault::InnerRace],
                defect_lengths_m: vec![0.014 * 0.0254],
                snr_db: vec![0.0, 5.0, 10.0],
                healthy_snr_db: vec![0.0, 5.0, 10.0, 20.0],
                healthy_records: 40,
                records_per_cell: 20,
                duration_s: 2.0,
                ..SyntheticSpec::default()
            },
            top_rpm: 1800.0,
            ratios: vec![1.25, 1.5, 1.75, 2.0],
        }
    }
}

impl RunupSpec {
    /// The quick configuration CI runs: 2:1 run-ups only, 12 faulted records at 0 and 10 dB and
    /// 4 healthy ones.
    #[must_use]
    pub fn quick() -> Self {
        let d = Self::default();
        Self {
            base: SyntheticSpec {
                name: "runupq".into(),
                snr_db: vec![0.0, 10.0],
                healthy_records: 4,
                records_per_cell: 3,
                ..d.base
            },
            ratios: vec![2.0],
            ..d
        }
    }

    /// Number of records.
    #[must_use]
    pub fn n_cases(&self) -> usize {
        self.base.n_cases()
    }

    /// The ratio of case `i`.
    #[must_use]
    pub fn ratio(&self, i: usize) -> f64 {
        self.ratios[i % self.ratios.len()]
    }
}

/// One scored run-up: the three diagnoses and the speed errors.
#[derive(Debug, Clone)]
pub struct ScoredRunup {
    /// Ratio of the run-up (top / start speed).
    pub ratio: f64,
    /// Diagnosed at the mean speed, in time.
    pub constant: ScoredRecord,
    /// Diagnosed in orders with the tachometer's angle.
    pub tacho: ScoredRecord,
    /// Diagnosed in orders with the tracked angle (`None` when the tracking failed).
    pub tacholess: Option<ScoredRecord>,
    /// Largest relative error of the tachometer's speed over the record.
    pub tacho_speed_error: f64,
    /// Largest relative error of the tracked speed (`None` when the tracking failed).
    pub tacholess_speed_error: Option<f64>,
    /// The fault family that set the tracked speed (`None`: the shaft line's speed).
    pub fault_lock: Option<bearing_diagnosis::FaultLock>,
    /// The envelope's family search, accepted or not (`None` when the tracking failed).
    pub search: Option<bearing_signal::EnvelopeLock>,
}

fn record_error(id: &str, e: bearing_diagnosis::DiagnosisError) -> DatasetError {
    DatasetError::Record {
        id: bearing_io::excerpt(id),
        problem: RecordProblem::Diagnosis(e),
    }
}

fn signal_error(id: &str, e: bearing_signal::SignalError) -> DatasetError {
    record_error(
        id,
        bearing_diagnosis::DiagnosisError::Signal {
            step: "run-up speed",
            source: e,
        },
    )
}

/// The largest relative speed error of `angle` against `truth` over `[0, duration_s]` (200
/// points).
pub fn worst_speed_error(angle: &ShaftAngle, truth: &ShaftAngle, duration_s: f64) -> f64 {
    (0..=200)
        .map(|k| {
            let t = duration_s * k as f64 / 200.0;
            (angle.speed_rpm_at(t) / truth.speed_rpm_at(t) - 1.0).abs()
        })
        .fold(0.0, f64::max)
}

/// The tachometer's pulse times: one per revolution of `truth` over `[0, duration_s]`, jittered
/// by ± [`TACHO_JITTER_S`] (deterministic in `seed`), pulse `drop` left out.
pub fn tacho_pulses(truth: &ShaftAngle, duration_s: f64, seed: u64, drop: usize) -> Vec<f64> {
    let revs = truth.turns_at(duration_s).floor() as usize;
    let mut out = Vec::with_capacity(revs);
    let mut t = 0.0;
    for k in 1..=revs {
        let target = k as f64;
        let (mut a, mut b) = (t, duration_s);
        for _ in 0..80 {
            let c = 0.5 * (a + b);
            if truth.turns_at(c) < target {
                a = c;
            } else {
                b = c;
            }
        }
        t = a;
        if k != drop {
            let j = bearing_kinematics::random::uniform_open(seed, k as u64, 0) - 0.5;
            out.push(t + 2.0 * TACHO_JITTER_S * j);
        }
    }
    out
}

/// Case `i` of `spec`: simulated, diagnosed three ways, scored.
pub fn score_runup(
    spec: &RunupSpec,
    i: usize,
    options: &DiagnosisOptions,
) -> Result<ScoredRunup, DatasetError> {
    let mut case = spec.base.case(i)?;
    let ratio = spec.ratio(i);
    let (top, start) = (spec.top_rpm, spec.top_rpm / ratio);
    let duration = spec.base.duration_s;
    let profile = SpeedProfile::Ramp {
        start_rpm: start,
        end_rpm: top,
        duration_s: duration,
    };
    case.scenario.speed.inner_rpm = top;
    case.scenario.speed_profile = profile.clone();
    if let Some(m) = case.scenario.measurement.as_mut() {
        m.interference.shaft_harmonics_m_s2 = RUNUP_SHAFT_HARMONICS_M_S2.to_vec();
    }
    case.entry.shaft_speed_rpm = 0.5 * (top + start);
    if let Some(t) = case.entry.truth.as_mut() {
        t.speed_profile = profile;
    }
    let id = case.entry.id.clone();
    let x = synthesize(&case)?;
    let fs = case.entry.sample_rate_hz;
    let machine = machine_of(&case.entry)?;
    let truth = ShaftAngle::from_speed_table(&[(0.0, start), (duration, top)])
        .map_err(|e| signal_error(&id, e))?;
    let scored = |verdicts: Vec<Verdict>| ScoredRecord {
        entry: case.entry.clone(),
        verdicts,
    };
    let constant = diagnose(&x, fs, &machine, options).map_err(|e| record_error(&id, e))?;
    let pulses = tacho_pulses(&truth, duration, spec.base.seed ^ i as u64, 7);
    let tacho = bearing_signal::tacho::angle_of_pulses(&pulses, 1.0, Some((0.0, duration)))
        .map_err(|e| signal_error(&id, e))?;
    let tacho_error = worst_speed_error(&tacho.angle, &truth, duration);
    let (in_tacho, _) = diagnose_in_orders(&x, fs, &machine, &tacho.angle, options, None)
        .map_err(|e| record_error(&id, e))?;
    let track = TrackOptions {
        min_rpm: 0.4 * top,
        max_rpm: 1.2 * top,
        ..TrackOptions::default()
    };
    let tracked =
        match resolve_speed_for_machine(&SpeedInput::Tracked(track), &x, fs, &machine, options) {
            Ok(ResolvedSpeed::Varying(v)) => Some(v),
            _ => None,
        };
    let tacholess = match &tracked {
        Some(v) => diagnose_varying(&x, fs, &machine, v, options, None)
            .ok()
            .map(|d| scored(d.diagnosis.verdicts)),
        None => None,
    };
    Ok(ScoredRunup {
        ratio,
        constant: scored(constant.verdicts),
        tacho: scored(in_tacho.verdicts),
        tacholess,
        tacho_speed_error: tacho_error,
        tacholess_speed_error: tracked
            .as_ref()
            .map(|t| worst_speed_error(&t.angle, &truth, duration)),
        fault_lock: tracked.as_ref().and_then(|t| t.fault_lock),
        search: tracked.and_then(|t| t.search),
    })
}

/// Scores every case of `spec` on `threads` threads; the result is in case order, the same
/// for any number of threads.
pub fn score_runups(
    spec: &RunupSpec,
    options: &DiagnosisOptions,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<ScoredRunup>, DatasetError> {
    if spec.ratios.is_empty() || spec.ratios.iter().any(|r| !(r.is_finite() && *r >= 1.0)) {
        return Err(DatasetError::Record {
            id: "run-up spec".into(),
            problem: RecordProblem::Spec {
                field: "ratios",
                message: "needs ratios >= 1".into(),
            },
        });
    }
    let n = spec.n_cases();
    spec.base.case(0)?;
    score_in_parallel(n, threads, progress, |i| score_runup(spec, i, options))
}

/// Detection counts of one method over a subset of records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MethodScore {
    /// Faulted records.
    pub faulted: usize,
    /// Of them, the true fault present.
    pub found: usize,
    /// Faulted records with a wrong class present.
    pub wrong_class: usize,
    /// Healthy records.
    pub healthy: usize,
    /// Healthy records with any fault present.
    pub false_alarms: usize,
    /// Records the method could not diagnose (tacholess tracking failed).
    pub failed: usize,
}

impl MethodScore {
    /// Adds one record (`None`: the method failed on it).
    pub fn add(&mut self, r: Option<&ScoredRecord>) {
        let Some(r) = r else {
            self.failed += 1;
            return;
        };
        if r.entry.fault == RecordFault::Healthy {
            self.healthy += 1;
            self.false_alarms += usize::from(!r.present().is_empty());
        } else {
            self.faulted += 1;
            self.found += usize::from(r.found());
            self.wrong_class += usize::from(r.wrong_class());
        }
    }

    /// Fraction of faulted records found (0 for none).
    #[must_use]
    pub fn detection(&self) -> f64 {
        if self.faulted == 0 {
            0.0
        } else {
            self.found as f64 / self.faulted as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tacho_pulses_sit_on_whole_revolutions() {
        let truth = ShaftAngle::from_speed_table(&[(0.0, 900.0), (1.0, 1800.0)]).unwrap();
        let p = tacho_pulses(&truth, 1.0, 1, 3);
        // 22.5 revolutions, pulse 3 dropped.
        assert_eq!(p.len(), 21);
        for (k, &t) in p.iter().enumerate() {
            let rev = if k < 2 { k + 1 } else { k + 2 };
            let e = truth.turns_at(t) - rev as f64;
            assert!(e.abs() < TACHO_JITTER_S * 30.0 + 1e-9, "{k} {e}");
        }
    }

    #[test]
    fn a_2_to_1_run_up_outer_race_record_is_found_with_a_tachometer() {
        let spec = RunupSpec::quick();
        // Case 4: the first faulted case, outer race at 0 dB.
        let r = score_runup(&spec, 4, &DiagnosisOptions::default()).unwrap();
        assert_eq!(r.tacho.entry.fault, RecordFault::OuterRace);
        assert!(r.tacho_speed_error < 1e-3, "{}", r.tacho_speed_error);
        assert!(r.tacho.found(), "{:?}", r.tacho.present());
    }
}
