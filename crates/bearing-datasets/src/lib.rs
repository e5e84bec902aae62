//! Sets of vibration records described by a `manifest.ron`, the lookup of the measured data
//! sets, and the diagnosis benchmark.
//!
//! # Guide
//!
//! * [`manifest`]: a set of records is a directory with `manifest.ron` — per record the `.npy`
//!   file, sample rate, shaft speed, rotating race, bearing geometry and the truth (`fault`,
//!   `fault_size`). [`read_manifest`] reads and checks every entry (a relative `.npy` path
//!   inside the directory, positive finite rates, a valid geometry); [`load_samples`] reads a
//!   record (one channel of exactly the stated samples, through `bearing_io`).
//! * [`lookup`]: where the measured sets are (`../shared/data/<name>`, `BEARING_RECORDINGS_DIR`,
//!   switched off by `BEARING_NO_SHARED`), as a [`DataDir`] that says why when absent.
//! * [`synthetic`]: simulated records that look measured (sensor resonance, speed fluctuation,
//!   slip, interference, noise at a stated SNR), with the truth in each manifest entry;
//!   [`synthetic::write_set`] writes a set the benchmark scores like a measured one.
//! * [`labelled`]: [`entry_for_scenario`], the manifest entry (truth included) of a record
//!   simulated from any scenario — how `bearing sweep` with `records: true` labels its records.
//! * [`benchmark`]: every record of one or more manifests through `bearing_diagnosis::diagnose`,
//!   scored against the truth (found, false alarms, a confusion table).
//!
//! Errors are [`DatasetError`]s naming the manifest, the record and what is wrong.
//!
//! # Example
//!
//! ```
//! use bearing_datasets::{read_manifest, RecordFault};
//!
//! let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/recordings");
//! let entries = read_manifest(&dir)?;
//! assert!(entries.iter().any(|e| e.fault == RecordFault::OuterRace));
//! assert!(entries.iter().all(|e| e.sample_rate_hz > 0.0));
//! # Ok::<(), bearing_datasets::DatasetError>(())
//! ```

pub mod benchmark;
pub mod closed_loop;
pub mod labelled;
pub mod lookup;
pub mod manifest;
pub mod runup;
pub mod synthetic;

use std::path::PathBuf;

pub use labelled::entry_for_scenario;
pub use lookup::{default_recordings_dir, DataDir};
pub use manifest::{
    load_samples, parse_manifest, read_manifest, read_record_npy, RecordBearing, RecordEntry,
    RecordFault,
};

/// What can go wrong with a set of records.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be read.
    #[error(transparent)]
    Read(#[from] bearing_io::ReadError),
    /// The manifest does not parse.
    #[error("parsing {}: {message}", .path.display())]
    Parse {
        /// The manifest.
        path: PathBuf,
        /// What the parser said (line, column and message).
        message: String,
    },
    /// A manifest entry or its record is not valid.
    #[error("recording `{id}`: {problem}")]
    Record {
        /// The record's id (an excerpt).
        id: String,
        /// What is wrong.
        problem: RecordProblem,
    },
}

/// What is wrong with one record of a manifest.
#[derive(Debug, thiserror::Error)]
pub enum RecordProblem {
    /// The file is not a relative `.npy` path inside the manifest's directory.
    #[error("file `{0}` must be a relative .npy path inside the manifest's directory")]
    File(String),
    /// A field that must be positive and finite.
    #[error("{field} = {value} must be positive and finite")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sample count is out of range.
    #[error("samples = {0} must lie in [1, {max}]", max = manifest::MAX_RECORD_SAMPLES)]
    Samples(usize),
    /// Too many balls.
    #[error("bearing.n_balls = {0} must be at most {max}", max = bearing_dynamics::scenario::MAX_BALLS)]
    TooManyBalls(usize),
    /// The bearing geometry is not valid.
    #[error(transparent)]
    Geometry(#[from] bearing_kinematics::GeometryError),
    /// The record's `.npy` does not match the entry.
    #[error("{0}")]
    Npy(String),
    /// The diagnosis refused the record.
    #[error(transparent)]
    Diagnosis(#[from] bearing_diagnosis::DiagnosisError),
    /// A signal-processing step of a check refused the record.
    #[error(transparent)]
    Signal(#[from] bearing_signal::SignalError),
    /// A field of a synthetic set's spec is not valid.
    #[error("`{field}`: {message}")]
    Spec {
        /// The field of [`synthetic::SyntheticSpec`].
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The scenario of a record does not validate
    /// ([`entry_for_scenario`]).
    #[error("invalid scenario: {0}")]
    Scenario(Box<bearing_dynamics::ScenarioError>),
    /// Simulating a synthetic record failed.
    #[error(transparent)]
    Simulation(Box<bearing_dynamics::SimulationError>),
    /// Writing a record or the manifest failed.
    #[error(transparent)]
    Write(bearing_io::OutputError),
    /// The manifest could not be serialised.
    #[error("serialising the manifest: {0}")]
    Serialize(ron::Error),
}
