//! The tacholess speed with the bearing's own impulse trains (issue 25): the fault orders of
//! the bearing's races handed to [`bearing_signal::SpectrumAnalyzer::track_speed_with_envelope`].
//!
//! A race spall is struck at a fixed order of the shaft (BPFO / f_r for the outer race, BPFI /
//! f_r for the inner, from the bearing's kinematics): through a run-up its impacts are a chirp
//! in the squared envelope of the resonance band, at 0 dB much stronger than the shaft line. The
//! record is pre-processed as the diagnosis does it (`options.prewhiten`), the band is the one
//! the diagnosis would choose for the lines at the highest speed searched (`max_rpm`; the
//! kurtogram does not depend on the speed), and the squared envelope of that band is searched
//! for the two race families with `options.harmonics` harmonics (at most 8). Ball and cage
//! families are not searched: a ball's impacts come and go with the load zone at the cage rate,
//! and every family searched raises the union bound of all.
//!
//! **Statistical honesty.** A family sets the speed only when its union bound over every speed
//! hypothesis and family searched is at most `options.fault_false_alarm`; otherwise the shaft
//! line's speed is kept, a statistic independent of the envelope. When the family sets the
//! speed, the fault test of that family at that speed is biased toward "present" (the speed was
//! chosen to maximise its lines): [`diagnose_varying`](crate::diagnose_varying) states that
//! family's false-alarm probability as the larger of its own test's and the search's bound
//! (the event "present" implies the event "the search's cell exceeded its threshold"), and
//! says so in the reason. The order of a fault is known only to within its slip
//! (`options.slip`): the stated uncertainty of the speed includes it.

use crate::decision::format_probability;
use crate::error::{DiagnosisError, Result};
use crate::machine::{FaultKind, Machine};
use crate::options::DiagnosisOptions;
use crate::{preprocess_in_place, select_band_with_kurtogram, Diagnosis};
use bearing_signal::{EnvelopeLock, EnvelopeOrders, SpectrumAnalyzer, TrackOptions, TrackedSpeed};
use serde::Serialize;

/// The families searched, in the order of [`EnvelopeOrders::orders`].
const FAMILIES: [FaultKind; 2] = [FaultKind::OuterRace, FaultKind::InnerRace];

/// The speed set by a fault family's impulse train.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultLock {
    /// The family whose lines set the speed.
    pub fault: FaultKind,
    /// The search (statistic, cells, union bound).
    pub search: EnvelopeLock,
}

/// A tacholess speed and, when a fault family set it, which.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultTrackedSpeed {
    /// The speed.
    pub tracked: TrackedSpeed,
    /// The family that set it (`None`: the shaft line's speed).
    pub lock: Option<FaultLock>,
}

/// The fault orders of `machine`'s races (× shaft speed) and their modulation orders (the
/// sideband spacing of [`Machine::fault_families`]: the inner race's load-zone passes), in the
/// order of `FAMILIES`.
fn race_orders(machine: &Machine) -> Result<([f64; 2], [f64; 2])> {
    let per_hz = Machine {
        speed_rpm: 60.0,
        ..*machine
    };
    let fam = per_hz.fault_families()?;
    let of = |k: FaultKind| fam.iter().find(|f| f.fault == k);
    let mut orders = [0.0; 2];
    let mut modulation = [0.0; 2];
    for (i, k) in FAMILIES.iter().enumerate() {
        let f = of(*k).ok_or(DiagnosisError::InvalidParameter {
            field: "machine",
            value: 0.0,
            reason: "has no race fault family",
        })?;
        orders[i] = f.fundamental_hz;
        modulation[i] = f.modulation_hz.unwrap_or(0.0);
    }
    Ok((orders, modulation))
}

/// The squared envelope of the pre-processed record in the band the diagnosis chooses for the
/// lines at `max_rpm`, at the band's own rate
/// ([`SpectrumAnalyzer::band_squared_envelope`]: the full-rate squared envelope at its instants).
fn band_squared_envelope(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    max_rpm: f64,
    options: &DiagnosisOptions,
) -> Result<Vec<f64>> {
    let mut x = record.to_vec();
    let mut analyzer = SpectrumAnalyzer::without_plan_cache();
    preprocess_in_place(&mut x, options.prewhiten, &mut analyzer)?;
    let fastest = Machine {
        speed_rpm: max_rpm,
        ..*machine
    };
    let (band, _) = select_band_with_kurtogram(&x, fs_hz, &fastest.fault_families()?, options)?;
    let (env, _rate) = analyzer
        .band_squared_envelope(&x, fs_hz, &band.band())
        .map_err(DiagnosisError::signal("envelope"))?;
    Ok(env)
}

/// The speed of `record` without a tachometer, searched with `track` and the impulse trains of
/// `machine`'s race faults (module docs).
///
/// # Errors
/// [`DiagnosisError::InvalidParameter`] for options or a machine out of range,
/// [`DiagnosisError::Speed`] when neither a family nor the shaft line gives a speed.
pub fn track_speed_by_faults(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    track: &TrackOptions,
    options: &DiagnosisOptions,
) -> Result<FaultTrackedSpeed> {
    options.check()?;
    // The orders do not depend on the machine's speed (a tacholess caller may not have one).
    Machine {
        speed_rpm: 60.0,
        ..*machine
    }
    .check()?;
    crate::check_record(record, fs_hz)?;
    crate::error::check_positive("max_rpm", track.max_rpm)?;
    let env = band_squared_envelope(record, fs_hz, machine, track.max_rpm, options)?;
    let (orders, modulation) = race_orders(machine)?;
    let spec = EnvelopeOrders {
        envelope: &env,
        orders: &orders,
        harmonics: options.harmonics.min(8),
        false_alarm: options.fault_false_alarm,
        order_tolerance: options.slip.min(0.19),
        modulation: &modulation,
        sidebands: options.sidebands,
        shaft_false_alarm: options.line_false_alarm,
    };
    let tracked = SpectrumAnalyzer::new()
        .track_speed_with_envelope(record, fs_hz, track, &spec)
        .map_err(crate::orders::speed_error("tacholess speed"))?;
    let lock = tracked
        .envelope
        .filter(|l| l.accepted)
        .map(|search| FaultLock {
            fault: FAMILIES[search.family.min(FAMILIES.len() - 1)],
            search,
        });
    Ok(FaultTrackedSpeed { tracked, lock })
}

/// States the search in the verdict of the family that set the speed (module docs): its
/// false-alarm probability becomes the larger of its own and the search's bound, and a verdict
/// present above `options.fault_false_alarm` is no longer present.
pub fn account_for_search(diagnosis: &mut Diagnosis, lock: &FaultLock) {
    let alpha = diagnosis.options.fault_false_alarm;
    let Some(v) = diagnosis
        .verdicts
        .iter_mut()
        .find(|v| v.fault == lock.fault)
    else {
        return;
    };
    let bound = lock.search.false_alarm_log10;
    if bound > v.false_alarm_log10 {
        v.false_alarm_log10 = bound;
        v.false_alarm_probability = 10f64.powf(bound);
    }
    v.reason.push_str(&format!(
        "; the speed was set by this family's lines (searched over {:.0} cells, speed hypotheses \
         × {} families: false-alarm probability {} after the search)",
        lock.search.cells,
        FAMILIES.len(),
        format_probability(bound)
    ));
    if v.status == crate::Status::Present && v.false_alarm_probability > alpha {
        v.status = crate::Status::Inconclusive;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orders::{diagnose_varying, resolve_speed_for_machine, ResolvedSpeed, SpeedInput};
    use bearing_kinematics::Geometry;
    use bearing_testkit::lcg_uniform as uniform;
    use std::f64::consts::TAU;

    /// A 2:1 run-up, 900 -> 1800 rpm over 2 s at 12 kHz (θ = 15 t + 3.75 t² turns): a 1× line
    /// of amplitude `shaft`, impacts at the CWRU 6205's outer-race order of amplitude `impacts`
    /// ringing at 3 kHz (decaying at 800 /s), uniform noise of variance 0.03.
    fn run_up(shaft: f64, impacts: f64) -> (Vec<f64>, f64, Machine) {
        run_up_over(2.0, shaft, impacts)
    }

    /// [`run_up`] over `duration_s` (900 -> 1800 rpm, θ = 15 t + 3.75 t² · 2 / `duration_s`).
    fn run_up_over(duration_s: f64, shaft: f64, impacts: f64) -> (Vec<f64>, f64, Machine) {
        let fs = 12_000.0;
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
        let (orders, _) = race_orders(&machine).unwrap();
        let bpfo = orders[0];
        let mut seed = 9u64;
        let a = 7.5 / duration_s;
        let x = (0..(duration_s * fs) as usize)
            .map(|i| {
                let t = i as f64 / fs;
                let th = 15.0 * t + a * t * t;
                let dt = (bpfo * th).fract() / (bpfo * (15.0 + 2.0 * a * t));
                shaft * (TAU * th).cos()
                    + impacts * (-dt * 800.0).exp() * (TAU * 3000.0 * dt).sin()
                    + 0.6 * uniform(&mut seed)
            })
            .collect();
        (x, fs, machine)
    }

    fn track() -> SpeedInput<'static> {
        SpeedInput::Tracked(TrackOptions {
            min_rpm: 600.0,
            max_rpm: 2400.0,
            ..TrackOptions::default()
        })
    }

    fn varying(x: &[f64], fs: f64, m: &Machine) -> Box<crate::VaryingSpeed> {
        let o = DiagnosisOptions::default();
        match resolve_speed_for_machine(&track(), x, fs, m, &o).unwrap() {
            ResolvedSpeed::Varying(v) => v,
            ResolvedSpeed::Constant { .. } => panic!("a tracked speed is varying"),
        }
    }

    fn worst_error(v: &crate::VaryingSpeed) -> f64 {
        (0..=100)
            .map(|i| {
                let t = 2.0 * f64::from(i) / 100.0;
                (v.angle.speed_rpm_at(t) / (900.0 + 450.0 * t) - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_run_up_whose_shaft_line_is_buried_is_tracked_by_its_outer_race_train() {
        // The 1× line of amplitude 0.005 against noise of variance 0.03: over the record its
        // coherent power is 0.005² · 24 000 / (4 · 0.03) = 5 times a bin's noise, far below what
        // a search over ~1e4 speeds needs.
        let (x, fs, m) = run_up(0.005, 0.5);
        let v = varying(&x, fs, &m);
        let lock = v.fault_lock.expect("the outer race's train sets the speed");
        let err = worst_error(&v);
        eprintln!(
            "lock {lock:?}, worst error {err:.2e}, 1σ {:?}",
            v.uncertainty_rpm
        );
        assert_eq!(lock.fault, FaultKind::OuterRace);
        assert!(err < 0.01, "worst relative speed error {err}");
        // The stated uncertainty holds the slip's: 2 % / √3 of 1350 rpm = 15.6 rpm.
        let u = v.uncertainty_rpm.unwrap();
        assert!((15.5..20.0).contains(&u), "{u}");
        let o = DiagnosisOptions::default();
        let d = diagnose_varying(&x, fs, &m, &v, &o, None).unwrap();
        assert_eq!(d.diagnosis.present(), vec![FaultKind::OuterRace]);
        let verdict = d.diagnosis.verdict(FaultKind::OuterRace).unwrap();
        assert!(verdict.false_alarm_log10 >= lock.search.false_alarm_log10);
        assert!(verdict
            .reason
            .contains("the speed was set by this family's lines"));
        assert_eq!(d.speed.fault_lock, Some(lock));
    }

    #[test]
    fn a_four_second_run_up_is_searched_coarse_to_fine_and_tracked_by_its_train() {
        // Over 4 s the exhaustive scan would be 1.6e9 FFT operations, above its limit: the
        // coarse-to-fine search (bearing_signal's family_search) runs, and the outer race's
        // train still sets the speed, within 1 % over the whole run-up.
        let (x, fs, m) = run_up_over(4.0, 0.005, 0.3);
        let t = track_speed_by_faults(
            &x,
            fs,
            &m,
            &TrackOptions {
                min_rpm: 600.0,
                max_rpm: 2400.0,
                ..TrackOptions::default()
            },
            &DiagnosisOptions::default(),
        )
        .unwrap();
        let lock = t.lock.expect("the outer race's train sets the speed");
        assert_eq!(lock.fault, FaultKind::OuterRace);
        assert!(lock.search.coarse_segments >= 4, "{:?}", lock.search);
        assert!(lock.search.false_alarm_log10 < -10.0, "{:?}", lock.search);
        let worst = (0..=100)
            .map(|i| {
                let s = 4.0 * f64::from(i) / 100.0;
                (t.tracked.angle.speed_rpm_at(s) / (900.0 + 225.0 * s) - 1.0).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "worst relative speed error {worst}");
    }

    #[test]
    fn a_healthy_run_up_keeps_the_shaft_lines_speed() {
        let (x, fs, m) = run_up(0.5, 0.0);
        let v = varying(&x, fs, &m);
        assert!(v.fault_lock.is_none(), "{:?}", v.search);
        let s = v.search.unwrap();
        assert!(!s.accepted && s.false_alarm_log10 > -2.0, "{s:?}");
        assert!(worst_error(&v) < 0.01, "{}", worst_error(&v));
        let d = diagnose_varying(&x, fs, &m, &v, &DiagnosisOptions::default(), None).unwrap();
        assert!(
            d.diagnosis.present().is_empty(),
            "{:?}",
            d.diagnosis.present()
        );
    }
}
