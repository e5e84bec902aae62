//! Synthetic data sets: simulated records that look measured, with the truth attached.
//!
//! A [`SyntheticSpec`] names a bearing, the speeds, fault types, defect sizes and noise levels;
//! [`SyntheticSpec::cases`] expands it into [`SyntheticCase`]s — each a complete
//! [`Scenario`] (the 2-DOF Hertzian model with a [`LocalizedDefect::spall`] of the stated
//! size, a speed fluctuation, slip, and a measurement chain: sensor resonance, shaft
//! interference, noise at the stated SNR, DAQ sampling) and the manifest entry that describes
//! it in the format of `../shared/data/bearing-benchmark/`. [`synthesize`] simulates one case;
//! [`write_set`] writes a whole set as `.npy` records plus `manifest.ron`, one record in memory
//! at a time, so that `cargo xtask diagnose-benchmark --dir` scores it as it scores the
//! measured sets.
//!
//! Every random choice (the fluctuation's amplitude, frequency and phase, the slip, the sensor
//! resonance, the interference levels, the noise) is drawn from
//! [`bearing_kinematics::random`] at `(spec.seed, case index, k)`: case i is the same record
//! whatever else is generated, in whichever order, on however many threads.
//!
//! The machine model is chosen from the physics, not fitted to any record (see
//! [`BaseMachine`]): the drive-end bearing of the CWRU test rig (SKF 6205 in a housing of
//! about 1 kg under a few hundred newtons of radial load), whose first contact resonance falls
//! near 1.3 kHz, seen through a sensor/housing mode of 2.5–4 kHz (Smith & Randall, MSSP 64–65
//! (2015) 100–131, report the CWRU drive-end kurtogram bands near 3 kHz).
//!
//! ```
//! use bearing_datasets::synthetic::SyntheticSpec;
//!
//! let spec = SyntheticSpec::quick();
//! let cases = spec.cases()?;
//! assert_eq!(cases.len(), spec.n_cases());
//! assert!(cases.iter().any(|c| c.entry.fault == bearing_datasets::RecordFault::Healthy));
//! // The truth travels with each record.
//! let t = cases[0].entry.truth.as_ref().unwrap();
//! assert_eq!(t.seed, spec.seed);
//! # Ok::<(), bearing_datasets::DatasetError>(())
//! ```

use std::path::Path;

use bearing_dynamics::bearing_faults::{
    Angle, ConstantLoad, DefectLocation, Fault, LocalizedDefect,
};
use bearing_dynamics::measurement::{Interference, Measurement, Mode, Noise};
use bearing_dynamics::{Integrator, Scenario};
use bearing_kinematics::random::uniform_open;
use bearing_kinematics::{Geometry, RotatingRace, Slip, SpeedProfile};
use serde::{Deserialize, Serialize};

use crate::manifest::{PublishedMultipliers, RecordBearing, RecordEntry, RecordFault};
use crate::{DatasetError, RecordProblem};

/// Standard gravity, m/s² (records are written in g, as the measured sets are).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// One inch, m.
const INCH_M: f64 = 0.0254;

/// Largest number of records one spec may expand into.
pub const MAX_SYNTHETIC_CASES: usize = 1_000_000;

/// What made a simulated record: stored in its manifest entry (`truth`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticTruth {
    /// Circumferential length of the spall, m (0 for a healthy bearing).
    pub defect_length_m: f64,
    /// Extra clearance the model applied, m (the ball's sagitta over the spall, at most the pit).
    pub defect_depth_m: f64,
    /// Stated SNR, dB: record power (bearing + interference) over noise power.
    pub snr_db: f64,
    /// The speed profile of the driven race.
    pub speed_profile: SpeedProfile,
    /// Slip of the rolling elements.
    pub slip_fraction: f64,
    /// The sensor/housing resonance, Hz.
    pub resonance_hz: f64,
    /// Seed of the set (with the case index it determines every random draw).
    pub seed: u64,
    /// Index of the case in its set.
    pub case: usize,
}

/// The machine every synthetic record is simulated on: a bearing in a housing of `mass_kg`
/// with viscous damping, under a constant radial load, the inner race turning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseMachine {
    /// The bearing (default: the CWRU drive-end SKF 6205-2RS).
    pub bearing: RecordBearing,
    /// Effective mass of the housing, kg (default 1.0).
    pub mass_kg: f64,
    /// Damping, N s/m (default 1000: about 6 % of critical at the contact resonance).
    pub damping_n_s_per_m: f64,
    /// Radial load along x, N (default 500).
    pub radial_load_n: f64,
    /// Depth of the machined pit, m (default 0.28 mm, CWRU's 0.011 in EDM depth); the model
    /// applies the ball's sagitta over the spall when it is smaller.
    pub pit_depth_m: f64,
}

impl Default for BaseMachine {
    fn default() -> Self {
        let g = Geometry::cwru_6205();
        Self {
            bearing: RecordBearing {
                name: "SKF 6205-2RS JEM (CWRU drive end), simulated".into(),
                n_balls: g.n_balls(),
                ball_diameter_m: g.ball_diameter_m(),
                pitch_diameter_m: g.pitch_diameter_m(),
                contact_angle_deg: 0.0,
            },
            mass_kg: 1.0,
            damping_n_s_per_m: 1000.0,
            radial_load_n: 500.0,
            pit_depth_m: 0.011 * INCH_M,
        }
    }
}

/// Ranges the records are drawn from (uniform in each range, per record).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Variation {
    /// Largest amplitude of the sinusoidal speed fluctuation, fraction (default 0.01).
    pub speed_fluctuation_max: f64,
    /// Range of the fluctuation's frequency, Hz (default 0.5–5).
    pub fluctuation_hz: (f64, f64),
    /// Range of the slip `jitter_fraction` (default 0.01–0.02).
    pub slip_fraction: (f64, f64),
    /// Range of the sensor resonance, Hz (default 2500–4000).
    pub resonance_hz: (f64, f64),
    /// Range of the resonance's damping ratio (default 0.03–0.08).
    pub damping_ratio: (f64, f64),
    /// Largest amplitude of each of the first three shaft harmonics, m/s² (default 0.5).
    pub shaft_harmonic_max_m_s2: f64,
}

impl Default for Variation {
    fn default() -> Self {
        Self {
            speed_fluctuation_max: 0.01,
            fluctuation_hz: (0.5, 5.0),
            slip_fraction: (0.01, 0.02),
            resonance_hz: (2500.0, 4000.0),
            damping_ratio: (0.03, 0.08),
            shaft_harmonic_max_m_s2: 0.5,
        }
    }
}

/// A synthetic data set: `healthy_records` healthy records, and `records_per_cell` records for
/// each (fault type, defect length, SNR), at speeds cycled through `speeds_rpm`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SyntheticSpec {
    /// Name (prefix of the record ids).
    pub name: String,
    /// The machine.
    pub machine: BaseMachine,
    /// Shaft speeds, rpm (default CWRU's 1797, 1772, 1750, 1730).
    pub speeds_rpm: Vec<f64>,
    /// Fault types of the faulted records (default outer race, inner race, ball).
    pub faults: Vec<RecordFault>,
    /// Spall lengths, m (default CWRU's 0.007, 0.014, 0.021 in).
    pub defect_lengths_m: Vec<f64>,
    /// SNRs of the faulted records, dB (default −10, −5, 0, 5, 10).
    pub snr_db: Vec<f64>,
    /// SNRs the healthy records cycle through, dB (default −5, 0, 5, 10, 20).
    pub healthy_snr_db: Vec<f64>,
    /// Number of healthy records (default 2000).
    pub healthy_records: usize,
    /// Records per (fault, length, SNR) cell (default 8).
    pub records_per_cell: usize,
    /// Length of each record, s (default 1).
    pub duration_s: f64,
    /// DAQ rate, Hz (default 12 000).
    pub sample_rate_hz: f64,
    /// Simulation (source) rate as a multiple of the DAQ rate (default 4).
    pub oversampling: usize,
    /// Ranges of the per-record random draws.
    pub variation: Variation,
    /// Seed of the set (default 1).
    pub seed: u64,
}

impl Default for SyntheticSpec {
    fn default() -> Self {
        Self {
            name: "syn".into(),
            machine: BaseMachine::default(),
            speeds_rpm: vec![1797.0, 1772.0, 1750.0, 1730.0],
            faults: vec![
                RecordFault::OuterRace,
                RecordFault::InnerRace,
                RecordFault::Ball,
            ],
            defect_lengths_m: vec![0.007 * INCH_M, 0.014 * INCH_M, 0.021 * INCH_M],
            snr_db: vec![-10.0, -5.0, 0.0, 5.0, 10.0],
            healthy_snr_db: vec![-5.0, 0.0, 5.0, 10.0, 20.0],
            healthy_records: 2000,
            records_per_cell: 8,
            duration_s: 1.0,
            sample_rate_hz: 12_000.0,
            oversampling: 4,
            variation: Variation::default(),
            seed: 1,
        }
    }
}

/// One record to generate: its scenario and its manifest entry.
#[derive(Debug, Clone)]
pub struct SyntheticCase {
    /// The complete scenario (with its measurement chain).
    pub scenario: Scenario,
    /// The manifest entry (truth included).
    pub entry: RecordEntry,
}

/// The random draws of one case.
struct Draws {
    profile: SpeedProfile,
    slip: Slip,
    mode: Mode,
    shaft_m_s2: Vec<f64>,
}

/// The cell of a case: fault, length, SNR.
#[derive(Debug, Clone, Copy)]
struct Cell {
    fault: RecordFault,
    length_m: f64,
    snr_db: f64,
}

fn spec_error(field: &'static str, message: String) -> DatasetError {
    DatasetError::Record {
        id: "synthetic spec".into(),
        problem: RecordProblem::Spec { field, message },
    }
}

impl SyntheticSpec {
    /// The quick configuration CI runs: 200 healthy records and 2 per cell over 3 faults ×
    /// 3 sizes × 4 SNRs (72), 1 s each.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            name: "synq".into(),
            healthy_records: 200,
            records_per_cell: 2,
            snr_db: vec![-10.0, -5.0, 0.0, 10.0],
            ..Self::default()
        }
    }

    /// Number of records of the set.
    #[must_use]
    pub fn n_cases(&self) -> usize {
        let cells = self.faults.len() * self.defect_lengths_m.len() * self.snr_db.len();
        self.healthy_records
            .saturating_add(cells.saturating_mul(self.records_per_cell))
    }

    fn validate(&self) -> Result<(), DatasetError> {
        let n = self.n_cases();
        if n == 0 || n > MAX_SYNTHETIC_CASES {
            return Err(spec_error(
                "healthy_records",
                format!("the set has {n} records; it must have 1 to {MAX_SYNTHETIC_CASES}"),
            ));
        }
        if self.speeds_rpm.is_empty()
            || self.speeds_rpm.iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(spec_error("speeds_rpm", "needs speeds > 0 rpm".into()));
        }
        if self.healthy_records > 0 && self.healthy_snr_db.is_empty() {
            return Err(spec_error(
                "healthy_snr_db",
                "needs at least one SNR".into(),
            ));
        }
        if self.faults.contains(&RecordFault::Healthy) {
            return Err(spec_error(
                "faults",
                "lists fault types only; healthy records are `healthy_records`".into(),
            ));
        }
        if !(1..=64).contains(&self.oversampling) {
            return Err(spec_error("oversampling", "must lie in 1..=64".into()));
        }
        Ok(())
    }

    /// The cell of case `i`: healthy cases first, then the faulted cells in (fault, length,
    /// SNR) order, `records_per_cell` each.
    fn cell(&self, i: usize) -> Cell {
        if i < self.healthy_records {
            let snr = self.healthy_snr_db[i % self.healthy_snr_db.len()];
            return Cell {
                fault: RecordFault::Healthy,
                length_m: 0.0,
                snr_db: snr,
            };
        }
        let k = (i - self.healthy_records) / self.records_per_cell.max(1);
        let n_snr = self.snr_db.len();
        let n_len = self.defect_lengths_m.len();
        Cell {
            fault: self.faults[k / (n_snr * n_len)],
            length_m: self.defect_lengths_m[(k / n_snr) % n_len],
            snr_db: self.snr_db[k % n_snr],
        }
    }

    /// Every case of the set, in order (see [`SyntheticSpec::case`]).
    pub fn cases(&self) -> Result<Vec<SyntheticCase>, DatasetError> {
        self.validate()?;
        (0..self.n_cases()).map(|i| self.case(i)).collect()
    }

    /// Case `i` of the set: its scenario and manifest entry.
    pub fn case(&self, i: usize) -> Result<SyntheticCase, DatasetError> {
        self.validate()?;
        let cell = self.cell(i);
        let rpm = self.speeds_rpm[i % self.speeds_rpm.len()];
        let draws = self.draws(i);
        let geometry = self.machine.bearing.geometry()?;
        let defect = self.defect(cell, &geometry, i)?;
        let truth = SyntheticTruth {
            defect_length_m: cell.length_m,
            defect_depth_m: defect.as_ref().map_or(0.0, |d| d.depth_m),
            snr_db: cell.snr_db,
            speed_profile: draws.profile.clone(),
            slip_fraction: draws.slip.jitter_fraction,
            resonance_hz: draws.mode.natural_hz,
            seed: self.seed,
            case: i,
        };
        let scenario = self.scenario(i, rpm, &geometry, defect, cell, draws)?;
        let entry = self.entry(i, rpm, cell, truth);
        Ok(SyntheticCase { scenario, entry })
    }

    /// The random draws of case `i`: uniform deviates at `(seed, i, k)`, k = 0..9.
    fn draws(&self, i: usize) -> Draws {
        let draw = |k: u64| uniform_open(self.seed, i as u64, k);
        let within = |k: u64, (lo, hi): (f64, f64)| lo + (hi - lo) * draw(k);
        let v = &self.variation;
        Draws {
            profile: SpeedProfile::Sinusoidal {
                amplitude_fraction: v.speed_fluctuation_max * draw(0),
                frequency_hz: within(1, v.fluctuation_hz),
                phase_rad: std::f64::consts::TAU * draw(2),
            },
            slip: Slip {
                jitter_fraction: within(3, v.slip_fraction),
                seed: self.seed ^ (i as u64).rotate_left(32),
            },
            mode: Mode {
                natural_hz: within(4, v.resonance_hz),
                damping_ratio: within(5, v.damping_ratio),
                gain: 1.0,
            },
            shaft_m_s2: (6..9)
                .map(|k| v.shaft_harmonic_max_m_s2 * draw(k))
                .collect(),
        }
    }

    /// The measurement chain of case `i`.
    fn measurement(&self, i: usize, cell: Cell, draws: &Draws) -> Measurement {
        Measurement {
            transmission: vec![draws.mode],
            interference: Interference {
                shaft_harmonics_m_s2: draws.shaft_m_s2.clone(),
                ..Interference::default()
            },
            noise: Some(Noise {
                snr_db: cell.snr_db,
                seed: self.seed.wrapping_mul(0x9e37_79b9).wrapping_add(i as u64),
            }),
            sample_rate_hz: Some(self.sample_rate_hz),
            ..Measurement::default()
        }
    }

    fn defect(
        &self,
        cell: Cell,
        geometry: &Geometry,
        i: usize,
    ) -> Result<Option<LocalizedDefect>, DatasetError> {
        let location = match cell.fault {
            RecordFault::Healthy => return Ok(None),
            RecordFault::OuterRace => DefectLocation::OuterRace,
            RecordFault::InnerRace => DefectLocation::InnerRace,
            RecordFault::Ball => DefectLocation::Ball { ball: 1 },
        };
        let mut d =
            LocalizedDefect::spall(location, cell.length_m, self.machine.pit_depth_m, geometry)
                .map_err(|e| spec_error("defect_lengths_m", e.to_string()))?;
        // The outer-race spall sits at the centre of the load zone (CWRU's 6 o'clock): the load
        // pushes the housing along +x, so the balls at θ = 180° of the model's frame carry it
        // (δ_j = −(x cos θ_j + y sin θ_j) − ε). Defects on rotating bodies start at a random
        // angle.
        d.initial_angle = match location {
            DefectLocation::OuterRace => Angle::Deg(180.0),
            _ => Angle::Rad(std::f64::consts::TAU * uniform_open(self.seed, i as u64, 9)),
        };
        Ok(Some(d))
    }

    fn scenario(
        &self,
        i: usize,
        rpm: f64,
        geometry: &Geometry,
        defect: Option<LocalizedDefect>,
        cell: Cell,
        draws: Draws,
    ) -> Result<Scenario, DatasetError> {
        let measurement = self.measurement(i, cell, &draws);
        let k = bearing_contact::load_deflection_factor(
            geometry,
            bearing_contact::Conformity::typical(),
            bearing_contact::Material::bearing_steel(),
            bearing_contact::HertzMethod::Exact,
        )
        .map_err(|e| spec_error("machine.bearing", e.to_string()))?
        .total_n_per_m15;
        let mut faults = vec![Fault::ConstantLoad(ConstantLoad {
            fx_n: self.machine.radial_load_n,
            fy_n: 0.0,
        })];
        faults.extend(defect.map(Fault::LocalizedDefect));
        let mut s = Scenario {
            name: format!("{}_{i:06}", self.name),
            geometry: *geometry,
            speed: bearing_dynamics::Speed {
                outer_rpm: 0.0,
                inner_rpm: rpm,
            },
            speed_profile: draws.profile,
            slip: draws.slip,
            mass_kg: self.machine.mass_kg,
            damping_n_s_per_m: self.machine.damping_n_s_per_m,
            faults,
            integrator: Integrator::Rk45(bearing_integrators::Rk45Settings {
                rtol: 1e-6,
                atol: 1e-14,
                ..Default::default()
            }),
            transient_s: 0.05,
            duration_s: self.duration_s,
            output_rate_hz: self.sample_rate_hz * self.oversampling as f64,
            measurement: Some(measurement),
            ..Scenario::default()
        };
        s.contact.load_deflection_factor = k;
        s.validate()
            .map_err(|e| spec_error("machine", e.to_string()))?;
        Ok(s)
    }

    fn entry(&self, i: usize, rpm: f64, cell: Cell, truth: SyntheticTruth) -> RecordEntry {
        let tag = match cell.fault {
            RecordFault::Healthy => "healthy".to_string(),
            f => format!(
                "{}{:03}",
                fault_tag(f),
                (cell.length_m / INCH_M * 1000.0).round()
            ),
        };
        let id = format!("{}_{i:06}_{tag}_snr{}", self.name, cell.snr_db);
        let samples = (self.duration_s * self.sample_rate_hz).round() as usize;
        RecordEntry {
            file: format!("{id}.npy"),
            id,
            source: format!(
                "bearing-dynamics {} synthetic set `{}`, case {i}",
                env!("CARGO_PKG_VERSION"),
                self.name
            ),
            units: "g".into(),
            sample_rate_hz: self.sample_rate_hz,
            shaft_speed_rpm: rpm,
            rotating_race: RotatingRace::Inner,
            load: format!("{} N radial", self.machine.radial_load_n),
            fault: cell.fault,
            fault_size: if cell.length_m > 0.0 {
                format!("{:.3} in", cell.length_m / INCH_M)
            } else {
                "none".into()
            },
            bearing: self.machine.bearing.clone(),
            published_multipliers: None::<PublishedMultipliers>,
            samples,
            truth: Some(truth),
        }
    }
}

fn fault_tag(f: RecordFault) -> &'static str {
    match f {
        RecordFault::Healthy => "healthy",
        RecordFault::OuterRace => "or",
        RecordFault::InnerRace => "ir",
        RecordFault::Ball => "b",
    }
}

/// Simulates one case: the measured record in g (the manifest's unit), exactly
/// `entry.samples` long.
pub fn synthesize(case: &SyntheticCase) -> Result<Vec<f64>, DatasetError> {
    let m =
        bearing_dynamics::simulate_measured(&case.scenario).map_err(|e| DatasetError::Record {
            id: bearing_io::excerpt(&case.entry.id),
            problem: RecordProblem::Simulation(Box::new(e)),
        })?;
    let mut x: Vec<f64> = m
        .record
        .signal
        .iter()
        .map(|v| v / STANDARD_GRAVITY_M_S2)
        .collect();
    x.truncate(case.entry.samples);
    if x.len() != case.entry.samples {
        return Err(DatasetError::Record {
            id: bearing_io::excerpt(&case.entry.id),
            problem: RecordProblem::Samples(x.len()),
        });
    }
    Ok(x)
}

/// Writes every case of `spec` into `dir` (`<id>.npy` per record, then `manifest.ron`), one
/// record in memory at a time; `progress` is called after each record. Files are committed
/// atomically; the manifest is written last, so a set is complete when it has one.
pub fn write_set(
    spec: &SyntheticSpec,
    dir: &Path,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<RecordEntry>, DatasetError> {
    let n = spec.n_cases();
    let mut entries = Vec::with_capacity(n);
    for i in 0..n {
        let case = spec.case(i)?;
        let x = synthesize(&case)?;
        let path = dir.join(&case.entry.file);
        bearing_io::npy_vector_bytes(&x)
            .and_then(|b| bearing_io::write_atomic_creating_dirs(&path, &b))
            .map_err(|e| DatasetError::Record {
                id: bearing_io::excerpt(&case.entry.id),
                problem: RecordProblem::Write(e),
            })?;
        entries.push(case.entry);
        progress(i + 1, n);
    }
    write_manifest(dir, &entries)?;
    Ok(entries)
}

/// Writes `manifest.ron` for `entries` into `dir` (atomically), in the format
/// [`read_manifest`](crate::read_manifest) reads.
pub fn write_manifest(dir: &Path, entries: &[RecordEntry]) -> Result<(), DatasetError> {
    write_manifest_file(&dir.join("manifest.ron"), entries)
}

/// The text of a manifest of `entries`: the bytes [`write_manifest`] writes.
pub fn manifest_text(entries: &[RecordEntry]) -> Result<String, DatasetError> {
    let pretty = ron::ser::PrettyConfig::new().depth_limit(2);
    let text = ron::ser::to_string_pretty(entries, pretty).map_err(|e| DatasetError::Record {
        id: "manifest".into(),
        problem: RecordProblem::Serialize(e),
    })?;
    Ok(format!(
        "// Synthetic set written by bearing-dynamics {}: one accelerometer channel per record,\n\
         // float64 .npy, units of g; `truth` says what made each record.\n{text}\n",
        env!("CARGO_PKG_VERSION")
    ))
}

/// Writes the manifest of `entries` to `path` (atomically, creating its directory): a part of
/// a set, such as the manifest of one shard of a sweep, that is joined later.
pub fn write_manifest_file(path: &Path, entries: &[RecordEntry]) -> Result<(), DatasetError> {
    let text = manifest_text(entries)?;
    bearing_io::write_atomic_creating_dirs(path, text.as_bytes()).map_err(|e| {
        DatasetError::Record {
            id: "manifest".into(),
            problem: RecordProblem::Write(e),
        }
    })
}
