//! Labelled records of a sweep (`records: true` in SWEEP.ron): each case's **measured** record
//! as a `.npy` in g, and a `manifest.ron` in the format of the measured sets, with the truth of
//! every record (fault type, defect size, SNR, speed profile, slip, seed) derived from the
//! case's scenario by [`bearing_datasets::entry_for_scenario`] — a set that
//! `cargo xtask diagnose-benchmark --dir DIR` scores as it scores the measured ones.
//!
//! * Record of case i: `DIR/case-NNNNNN.npy` ([`record_file_name`]), a 1-D float64 array of the
//!   case's [`simulate_measured`] signal divided by standard gravity
//!   ([`STANDARD_GRAVITY_M_S2`], bearing-datasets' constant), at the DAQ rate
//!   `measurement.sample_rate_hz`. A scenario without `measurement` gives the raw ẍ at
//!   `output_rate_hz` (the default chain). Written atomically ([`write_record`]).
//! * Its entry ([`entry`]): id `case-NNNNNN`, `truth.case` = the case id, `truth.seed` = the
//!   noise seed, the sample count read back from the written file.
//! * `DIR/manifest.ron` ([`write_manifest`]): one entry per case, in case order, written last.
//!
//! The measured record is a second simulation of the case (the table's analysis is that of the
//! source channel, unchanged), so a sweep with records costs about twice as much.

use std::path::Path;

use bearing_datasets::synthetic::STANDARD_GRAVITY_M_S2;
use bearing_datasets::{DatasetError, RecordEntry};
use bearing_dynamics::{simulate_measured, SimulationError};

use super::error::{CaseCause, DefinitionError, Result, SweepError};
use super::grid::Case;

/// Name of the records directory inside a sweep's output directory (`OUT/records`).
pub const RECORDS_DIR: &str = "records";

/// File name of case `id`'s record: `case-NNNNNN.npy`.
#[must_use]
pub fn record_file_name(id: usize) -> String {
    format!("case-{id:06}.npy")
}

/// The manifest entry of `case`'s record of `samples` samples (see the module's guide).
///
/// # Errors
/// [`SweepError::Definition`] ([`DefinitionError::Records`]) naming the case and the entry's
/// field when the scenario cannot be labelled (a speed of 0 rpm, say).
pub fn entry(case: &Case, samples: usize) -> Result<RecordEntry> {
    let name = record_file_name(case.id);
    let id = name.trim_end_matches(".npy");
    let mut e = bearing_datasets::entry_for_scenario(id, &name, &case.scenario, samples)
        .map_err(|e| refused(case, &e))?;
    if let Some(t) = e.truth.as_mut() {
        t.case = case.id;
    }
    Ok(e)
}

fn refused(case: &Case, e: &DatasetError) -> SweepError {
    let params = case.describe();
    let at = if params.is_empty() {
        format!("case {}", case.id)
    } else {
        format!("case {} ({params})", case.id)
    };
    DefinitionError::Records {
        id: case.id,
        message: format!("records: {at} cannot be labelled: {e}"),
    }
    .into()
}

/// Checks that every case can be labelled (its manifest entry is valid), before any runs.
///
/// # Errors
/// The first case's refusal ([`entry`]).
pub fn check(cases: &[Case]) -> Result<()> {
    cases.iter().try_for_each(|c| entry(c, 1).map(drop))
}

/// Simulates `case` through its measurement chain: the record in g.
///
/// # Errors
/// [`SweepError::Case`]: [`CaseCause::Input`] when the scenario or the measurement is refused,
/// [`CaseCause::Numerical`] when the simulation fails or diverges.
pub fn measured_record(case: &Case) -> Result<Vec<f64>> {
    let fail = |cause, message| SweepError::Case {
        id: case.id,
        params: case.describe(),
        message,
        cause,
    };
    let m = simulate_measured(&case.scenario).map_err(|e| {
        let cause = match e {
            SimulationError::Scenario(_) | SimulationError::Measurement(_) => CaseCause::Input,
            SimulationError::Equilibrium(_) | SimulationError::Integration(_) => {
                CaseCause::Numerical
            }
        };
        fail(cause, format!("measured record: {e}"))
    })?;
    if let Some((i, v)) = m
        .record
        .signal
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(fail(
            CaseCause::Numerical,
            format!("measured record: sample {i} is {v}"),
        ));
    }
    Ok(m.record
        .signal
        .iter()
        .map(|v| v / STANDARD_GRAVITY_M_S2)
        .collect())
}

/// Simulates `case`'s measured record and writes it atomically to `dir/case-NNNNNN.npy`
/// (creating `dir`); its manifest entry.
///
/// # Errors
/// Those of [`measured_record`] and [`entry`]; [`SweepError::Records`] when the file cannot
/// be written.
pub fn write_record(case: &Case, dir: &Path) -> Result<RecordEntry> {
    let x = measured_record(case)?;
    let e = entry(case, x.len())?;
    bearing_io::npy_vector_bytes(&x)
        .and_then(|b| bearing_io::write_atomic_creating_dirs(&dir.join(&e.file), &b))
        .map_err(|err| {
            SweepError::Records(Box::new(DatasetError::Record {
                id: e.id.clone(),
                problem: bearing_datasets::RecordProblem::Write(err),
            }))
        })?;
    Ok(e)
}

/// Number of samples of the record at `path` when it is a readable one-channel `.npy` whose
/// size matches its header (`None` otherwise: missing, truncated, not a record).
#[must_use]
pub fn record_samples(path: &Path) -> Option<usize> {
    let (mut file, len) = bearing_io::open_regular(path).ok()?;
    let h = bearing_io::npy::read_header(&mut file, Some(len)).ok()?;
    match h.table_shape().ok()? {
        (rows, 1) if rows > 0 => Some(rows),
        _ => None,
    }
}

/// The entries of `cases`' records already written in `dir`, in the order given, their sample
/// counts read from the files.
///
/// # Errors
/// [`SweepError::Records`] naming the first record that is missing or not readable, and the
/// errors of [`entry`].
pub fn entries_on_disk<'c>(
    cases: impl IntoIterator<Item = &'c Case>,
    dir: &Path,
) -> Result<Vec<RecordEntry>> {
    cases
        .into_iter()
        .map(|c| {
            let path = dir.join(record_file_name(c.id));
            let n = record_samples(&path).ok_or_else(|| {
                SweepError::Records(Box::new(DatasetError::Record {
                    id: record_file_name(c.id),
                    problem: bearing_datasets::RecordProblem::Npy(format!(
                        "{} is missing or not a one-channel .npy record",
                        path.display()
                    )),
                }))
            })?;
            entry(c, n)
        })
        .collect()
}

/// Writes `dir/manifest.ron` of `entries` atomically (the format of
/// [`bearing_datasets::read_manifest`]).
///
/// # Errors
/// [`SweepError::Records`] when it cannot be written.
pub fn write_manifest(dir: &Path, entries: &[RecordEntry]) -> Result<()> {
    bearing_datasets::synthetic::write_manifest(dir, entries)
        .map_err(|e| SweepError::Records(Box::new(e)))
}
