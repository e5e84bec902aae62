//! Manifest entries derived from a scenario: the truth of a simulated record read off the
//! [`Scenario`] that made it, so that any simulation (a sweep case, a hand-written scenario)
//! can be written as a labelled set that `cargo xtask diagnose-benchmark --dir` scores.
//!
//! [`entry_for_scenario`] is the inverse of what [`synthetic`](crate::synthetic) does: the
//! fault type and the defect's length and depth come from the scenario's first
//! [`Fault::LocalizedDefect`] (length = angular width × the radius of the surface carrying it,
//! the inverse of [`LocalizedDefect::spall`]), the SNR, resonance and DAQ rate from its
//! [`measurement`](Scenario::measurement), the speed, speed profile and slip from its own
//! fields.
//!
//! ```
//! use bearing_datasets::{entry_for_scenario, RecordFault};
//! use bearing_datasets::synthetic::SyntheticSpec;
//!
//! let case = SyntheticSpec::quick().case(250)?;
//! let entry = entry_for_scenario("r", "r.npy", &case.scenario, 12_000)?;
//! assert_eq!(entry.fault, case.entry.fault);
//! assert_eq!(entry.sample_rate_hz, 12_000.0);
//! # Ok::<(), bearing_datasets::DatasetError>(())
//! ```

use bearing_dynamics::bearing_faults::{DefectLocation, Fault, LocalizedDefect};
use bearing_dynamics::Scenario;
use bearing_kinematics::RotatingRace;

use crate::manifest::{RecordBearing, RecordEntry, RecordFault};
use crate::synthetic::SyntheticTruth;
use crate::{DatasetError, RecordProblem};

/// One inch, m (the unit of `fault_size`, as in the measured sets).
const INCH_M: f64 = 0.0254;

/// The manifest entry of a record of `samples` samples simulated from `scenario` and written
/// as `file` (relative to the manifest), in g:
///
/// * `fault`, `fault_size` and `truth.defect_length_m` / `defect_depth_m` from the first
///   [`Fault::LocalizedDefect`] of positive depth (outer race, inner race, ball; none:
///   `Healthy`, length 0 — a defect of depth 0 adds no clearance, so a sweep axis over
///   `faults.K.depth_m` with a 0 gives healthy records);
///   the length is the angular width times the radius of the surface carrying the defect —
///   (D + D_b)/2 for the outer raceway, (D − D_b)/2 for the inner, D_b/2 for a ball;
/// * `truth.snr_db` and `truth.seed` from `measurement.noise` (without noise: SNR `inf` and
///   seed 0); `truth.resonance_hz` is the first transmission mode's natural frequency (0 when
///   there is none); `truth.speed_profile` and `truth.slip_fraction` from the scenario;
///   `truth.case` is 0 (a caller numbering its records sets it);
/// * `shaft_speed_rpm` and `rotating_race` from `speed`: the driven race is the one of larger
///   |rpm| (the inner race when both are equal);
/// * `sample_rate_hz`: the DAQ rate `measurement.sample_rate_hz` when set, else
///   `output_rate_hz`; `units` "g"; `load` from the scenario's constant loads; the bearing
///   geometry (contact angle in degrees).
///
/// # Errors
/// [`DatasetError::Record`] naming `id`: [`RecordProblem::Scenario`] when the scenario does
/// not validate, otherwise what [`RecordEntry::validate`] refuses (a speed of 0 rpm, say).
pub fn entry_for_scenario(
    id: &str,
    file: &str,
    scenario: &Scenario,
    samples: usize,
) -> Result<RecordEntry, DatasetError> {
    scenario.validate().map_err(|e| DatasetError::Record {
        id: bearing_io::excerpt(id),
        problem: RecordProblem::Scenario(Box::new(e)),
    })?;
    let g = &scenario.geometry;
    let defect = first_defect(scenario);
    let (fault, length_m, depth_m) = match defect {
        Some(d) => (record_fault(d.location), defect_length_m(d, g), d.depth_m),
        None => (RecordFault::Healthy, 0.0, 0.0),
    };
    let m = scenario.measurement.as_ref();
    let noise = m.and_then(|m| m.noise.as_ref());
    let truth = SyntheticTruth {
        defect_length_m: length_m,
        defect_depth_m: depth_m,
        snr_db: noise.map_or(f64::INFINITY, |n| n.snr_db),
        speed_profile: scenario.speed_profile.clone(),
        slip_fraction: scenario.slip.jitter_fraction,
        resonance_hz: m
            .and_then(|m| m.transmission.first())
            .map_or(0.0, |mode| mode.natural_hz),
        seed: noise.map_or(0, |n| n.seed),
        case: 0,
    };
    let rotating_race = if scenario.speed.outer_rpm.abs() > scenario.speed.inner_rpm.abs() {
        RotatingRace::Outer
    } else {
        RotatingRace::Inner
    };
    let entry = RecordEntry {
        id: id.to_owned(),
        file: file.to_owned(),
        source: format!(
            "bearing-dynamics {} scenario `{}`",
            env!("CARGO_PKG_VERSION"),
            bearing_io::excerpt(&scenario.name)
        ),
        units: "g".into(),
        sample_rate_hz: m
            .and_then(|m| m.sample_rate_hz)
            .unwrap_or(scenario.output_rate_hz),
        shaft_speed_rpm: scenario.driven_race_rpm(),
        rotating_race,
        load: load_text(&scenario.faults),
        fault,
        fault_size: fault_size_text(length_m),
        bearing: RecordBearing {
            name: format!(
                "{} balls, ball diameter {} m, pitch diameter {} m",
                g.n_balls(),
                g.ball_diameter_m(),
                g.pitch_diameter_m()
            ),
            n_balls: g.n_balls(),
            ball_diameter_m: g.ball_diameter_m(),
            pitch_diameter_m: g.pitch_diameter_m(),
            contact_angle_deg: g.contact_angle_rad().to_degrees(),
        },
        published_multipliers: None,
        samples,
        truth: Some(truth),
    };
    entry.validate()?;
    Ok(entry)
}

/// The scenario's first localized defect of positive depth, if any (one of depth 0 adds no
/// clearance: the bearing is healthy).
fn first_defect(scenario: &Scenario) -> Option<&LocalizedDefect> {
    scenario.faults.iter().find_map(|f| match f {
        Fault::LocalizedDefect(d) if d.depth_m > 0.0 => Some(d),
        _ => None,
    })
}

/// The manifest's fault type of a defect location.
#[must_use]
pub fn record_fault(location: DefectLocation) -> RecordFault {
    match location {
        DefectLocation::OuterRace => RecordFault::OuterRace,
        DefectLocation::InnerRace => RecordFault::InnerRace,
        DefectLocation::Ball { .. } => RecordFault::Ball,
    }
}

/// Circumferential length of a defect, m: its angular width times the radius of the surface
/// carrying it (the inverse of [`LocalizedDefect::spall`]).
#[must_use]
pub fn defect_length_m(d: &LocalizedDefect, g: &bearing_kinematics::Geometry) -> f64 {
    let (d_p, d_b) = (g.pitch_diameter_m(), g.ball_diameter_m());
    let radius = match d.location {
        DefectLocation::OuterRace => 0.5 * (d_p + d_b),
        DefectLocation::InnerRace => 0.5 * (d_p - d_b),
        DefectLocation::Ball { .. } => 0.5 * d_b,
    };
    d.width.to_rad() * radius
}

/// `fault_size` as the measured sets write it: the length in inches, 3 decimals, or "none".
fn fault_size_text(length_m: f64) -> String {
    if length_m > 0.0 {
        format!("{:.3} in", length_m / INCH_M)
    } else {
        "none".into()
    }
}

/// `load`: the sum of the constant loads, "F N radial" along x alone (as the synthetic sets
/// write it), else both components; "none" without a constant load.
fn load_text(faults: &[Fault]) -> String {
    let loads: Vec<(f64, f64)> = faults
        .iter()
        .filter_map(|f| match f {
            Fault::ConstantLoad(c) => Some((c.fx_n, c.fy_n)),
            _ => None,
        })
        .collect();
    if loads.is_empty() {
        return "none".into();
    }
    let (fx, fy) = loads
        .iter()
        .fold((0.0, 0.0), |(x, y), (a, b)| (x + a, y + b));
    if fy == 0.0 {
        format!("{fx} N radial")
    } else {
        format!("fx {fx} N, fy {fy} N")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SyntheticSpec;

    /// Every truth field of the synthetic generator's own entry is recovered from its scenario,
    /// for healthy records and every fault type; `seed` is the noise seed (the generator's
    /// truth holds the set's seed, from which it drew the noise seed) and `case` is the
    /// caller's.
    #[test]
    fn the_entry_of_a_synthetic_scenario_is_the_generators_entry() {
        let spec = SyntheticSpec::quick();
        let n_faulted = spec.n_cases() - spec.healthy_records;
        let per_fault = n_faulted / spec.faults.len();
        let picks = [
            0,
            1,
            spec.healthy_records,
            spec.healthy_records + per_fault + 3,
            spec.healthy_records + 2 * per_fault + 5,
            spec.n_cases() - 1,
        ];
        let mut faults = Vec::new();
        for i in picks {
            let case = spec.case(i).unwrap();
            let want = &case.entry;
            let got =
                entry_for_scenario(&want.id, &want.file, &case.scenario, want.samples).unwrap();
            let (t, w) = (got.truth.clone().unwrap(), want.truth.clone().unwrap());
            let rel = (t.defect_length_m - w.defect_length_m).abs() / w.defect_length_m.max(1e-300);
            assert!(
                rel <= 1e-12 || t.defect_length_m == w.defect_length_m,
                "{i}: {rel}"
            );
            assert_eq!(t.defect_depth_m, w.defect_depth_m, "{i}");
            assert_eq!(t.snr_db, w.snr_db, "{i}");
            assert_eq!(t.speed_profile, w.speed_profile, "{i}");
            assert_eq!(t.slip_fraction, w.slip_fraction, "{i}");
            assert_eq!(t.resonance_hz, w.resonance_hz, "{i}");
            let noise_seed = spec.seed.wrapping_mul(0x9e37_79b9).wrapping_add(i as u64);
            assert_eq!((t.seed, t.case), (noise_seed, 0), "{i}");
            // Every other field but the free texts (source, bearing name).
            let mut same = got.clone();
            same.source.clone_from(&want.source);
            same.bearing.name.clone_from(&want.bearing.name);
            same.truth = Some(SyntheticTruth {
                defect_length_m: w.defect_length_m,
                seed: w.seed,
                case: w.case,
                ..t
            });
            assert_eq!(&same, want, "{i}");
            faults.push(got.fault);
        }
        use RecordFault::*;
        assert_eq!(faults, [Healthy, Healthy, OuterRace, InnerRace, Ball, Ball]);
    }

    #[test]
    fn a_bare_scenario_is_healthy_at_its_output_rate_and_driven_race() {
        let s = Scenario {
            speed: bearing_dynamics::Speed {
                outer_rpm: -3600.0,
                inner_rpm: 600.0,
            },
            faults: vec![],
            ..Scenario::default()
        };
        let e = entry_for_scenario("a", "a.npy", &s, 10).unwrap();
        assert_eq!(e.fault, RecordFault::Healthy);
        assert_eq!(e.fault_size, "none");
        assert_eq!(e.load, "none");
        assert_eq!(e.sample_rate_hz, s.output_rate_hz);
        assert_eq!(
            (e.shaft_speed_rpm, e.rotating_race),
            (3600.0, RotatingRace::Outer)
        );
        let t = e.truth.unwrap();
        assert_eq!((t.snr_db, t.seed, t.resonance_hz), (f64::INFINITY, 0, 0.0));
        // The manifest text of an SNR of inf reads back.
        let text =
            ron::to_string(&vec![entry_for_scenario("a", "a.npy", &s, 10).unwrap()]).unwrap();
        let back = crate::parse_manifest(&text, std::path::Path::new("m")).unwrap();
        assert_eq!(back[0].truth.as_ref().unwrap().snr_db, f64::INFINITY);
        // A defect of depth 0 is no defect; the next one is the record's.
        let defect = |location, depth_m| {
            Fault::LocalizedDefect(LocalizedDefect {
                location,
                depth_m,
                width: bearing_dynamics::bearing_faults::Angle::Deg(2.0),
                initial_angle: bearing_dynamics::bearing_faults::Angle::Deg(0.0),
            })
        };
        let mut two = s.clone();
        two.faults = vec![defect(DefectLocation::OuterRace, 0.0)];
        let e = entry_for_scenario("a", "a.npy", &two, 10).unwrap();
        assert_eq!(
            (e.fault, e.truth.unwrap().defect_length_m),
            (RecordFault::Healthy, 0.0)
        );
        two.faults.push(defect(DefectLocation::InnerRace, 1e-5));
        let e = entry_for_scenario("a", "a.npy", &two, 10).unwrap();
        let g = &two.geometry;
        let inner = 2f64.to_radians() * 0.5 * (g.pitch_diameter_m() - g.ball_diameter_m());
        let t = e.truth.unwrap();
        assert_eq!((e.fault, t.defect_depth_m), (RecordFault::InnerRace, 1e-5));
        assert!(
            (t.defect_length_m - inner).abs() <= 1e-12 * inner,
            "{}",
            t.defect_length_m
        );
    }

    #[test]
    fn refusals_name_the_record_and_the_field() {
        let still = Scenario {
            speed: bearing_dynamics::Speed {
                outer_rpm: 0.0,
                inner_rpm: 0.0,
            },
            ..Scenario::default()
        };
        let e = entry_for_scenario("still", "s.npy", &still, 10)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`still`") && e.contains("shaft_speed_rpm = 0"),
            "{e}"
        );
        let e = entry_for_scenario("x", "../x.npy", &Scenario::default(), 10).unwrap_err();
        assert!(e.to_string().contains("relative .npy path"), "{e}");
        let bad = Scenario {
            duration_s: -1.0,
            ..Scenario::default()
        };
        let e = entry_for_scenario("b", "b.npy", &bad, 10).unwrap_err();
        assert!(
            matches!(
                &e,
                DatasetError::Record {
                    problem: RecordProblem::Scenario(_),
                    ..
                }
            ) && e.to_string().contains("duration_s"),
            "{e}"
        );
    }
}
