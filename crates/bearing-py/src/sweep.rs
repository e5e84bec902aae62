//! `sweep`: a parameter grid over a scenario, each case simulated and measured by
//! the bearing-sweep crate (the library of `bearing sweep`), as a dict of numpy arrays.

use std::path::PathBuf;

use bearing_dynamics::limits::Spelling;
use bearing_sweep::{self as lib, Column, RunOptions, SweepError, SweepFile};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    array, core_interruptible, deserialize, existing_file, py_result, refuse_bool_numbers,
    size_opt, to_python, ToPyErr,
};
use crate::kin::{source, Source};

impl ToPyErr for SweepError {
    fn to_py(&self) -> PyErr {
        if self.is_input() {
            PyValueError::new_err(self.to_string())
        } else {
            PyRuntimeError::new_err(self.to_string())
        }
    }
}

/// Most worker threads a `jobs` keyword may ask for.
const MAX_JOBS: usize = 1024;

/// The definition of a `sweep` argument and the directory its relative `File(...)` base path is
/// relative to: the sweep file's directory, else the current directory.
fn definition(value: &Bound<'_, PyAny>) -> PyResult<(SweepFile, PathBuf)> {
    let here = PathBuf::from(".");
    if let Ok(d) = value.cast::<PyDict>() {
        let file: SweepFile = deserialize(value)?;
        if let (lib::Base::Inline(s), Some(base)) = (&file.base, d.get_item("base")?) {
            if let Some(given) = base
                .cast::<PyDict>()
                .ok()
                .and_then(|b| b.get_item("Inline").ok().flatten())
            {
                refuse_bool_numbers(&given, &to_python(value.py(), s.as_ref())?, "base.Inline")?;
            }
        }
        return Ok((file, here));
    }
    if let Some(path) = existing_file(value)? {
        let dir = path
            .parent()
            .map_or_else(|| here.clone(), std::path::Path::to_path_buf);
        return Ok((py_result(SweepFile::load(&path))?, dir));
    }
    match source(value, "sweep definition")? {
        Source::Text(text) => Ok((py_result(SweepFile::from_ron_str(&text))?, here)),
        Source::File(path, _) => Err(PyValueError::new_err(format!(
            "cannot read sweep definition {}",
            path.display()
        ))),
    }
}

/// Runs a parameter sweep: every case of a grid over a base scenario is simulated and its
/// analysis channel measured, as `bearing sweep` does (the GIL is released while it runs).
///
/// Args:
///     definition: a SWEEP.ron file (path), its RON text, or a dict with its fields (``base``
///         as {"File": "path.ron"} or {"Inline": {scenario fields}}, ``grid`` as a list of
///         {"name", "path", and one of "values", "linspace", "logspace"}, ``analysis``). A
///         relative base path is relative to the sweep file, else to the current directory.
///         ``records: true`` also writes a labelled data set, as `bearing sweep` does: each
///         case's measured record in g as ``case-NNNNNN.npy`` and, last, ``manifest.ron`` with
///         the truth of every record (score it with ``cargo xtask diagnose-benchmark --dir``),
///         into ``records_dir``, else into ``OUTPUT/records`` of the definition's ``output``
///         (relative as a base path is). Otherwise ``output``, ``save_signals`` and
///         ``signal_channels`` belong to the command line and are ignored.
///     jobs: number of worker threads, 1..=1024 (default: one per core). The table is the same
///         for any.
///     max_steps: largest total of integration steps of all cases (default 1e10, as
///         `bearing sweep --max-steps`).
///     max_bytes: largest record one case holds in memory while it is analysed, bytes (the
///         analysis channel as float64; default 8e9, as `--max-bytes`).
///     records_dir: directory of the labelled records of a definition with ``records: true``
///         (str or path; created if needed). Refused for a definition without it.
///
/// Returns:
///     dict of numpy arrays, one per column of the results.csv that `bearing sweep` writes, in
///     its order: "case" (int64, grid order, the first axis slowest), the parameters (float64,
///     bool, or str for names), then the results: rms, peak, kurtosis, A_fc, A_fb, A_2fb, A_fvc,
///     lines_resolved, for each carrier m the sidebands A_{m}fb-2fc … A_{m}fb+2fc, R_L, R_U and
///     resolved, and estimator (str). Estimates the record cannot separate are NaN.
///     ``pandas.DataFrame(result)`` makes a data frame of it.
///
/// Raises:
///     ValueError: the definition does not parse or is invalid (naming the grid parameter,
///         field or case; ``records`` without a directory, or a case that cannot be labelled),
///         a file cannot be read, a case's settings are refused (an unknown
///         channel), ``jobs`` out of range, or the work is beyond max_steps / max_bytes.
///     TypeError: a bool or a non-number where a number is expected.
///     RuntimeError: a case's simulation failed (no static equilibrium, integrator failure,
///         divergence), naming the case and its parameters; a record could not be written.
///     KeyboardInterrupt: Ctrl-C during the sweep (no case starts after it, running ones stop).
#[pyfunction]
#[pyo3(
    signature = (definition, *, jobs=None, max_steps=None, max_bytes=None, records_dir=None),
    text_signature = "(definition, *, jobs=None, max_steps=10000000000, max_bytes=8000000000, records_dir=None)"
)]
pub fn sweep<'py>(
    py: Python<'py>,
    definition: &Bound<'py, PyAny>,
    jobs: Option<&Bound<'py, PyAny>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_bytes: Option<&Bound<'py, PyAny>>,
    records_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let limits = crate::sim::limits(max_steps, max_bytes)?;
    let jobs = size_opt(jobs, "jobs", 1, MAX_JOBS)?;
    let (file, dir) = self::definition(definition)?;
    // As `bearing sweep`: OUTPUT/records when no directory is given.
    let records_dir = match (records_dir, &file.output) {
        (Some(d), _) => Some(d),
        (None, Some(o)) if file.records => Some(dir.join(o).join(lib::records::RECORDS_DIR)),
        (None, _) => None,
    };
    let spelling = Spelling {
        bytes_verb: "hold a record of",
        ..Spelling::PYTHON
    };
    let table = core_interruptible(py, |cancel| {
        let options = RunOptions {
            jobs,
            limits: Some((limits, spelling)),
            cancel: Some(cancel),
            records: records_dir.as_deref(),
        };
        lib::run_with(&file, &dir, &options)
    })?;
    let table = py_result(table)?;
    let out = PyDict::new(py);
    let ids: Vec<i64> = table
        .cases
        .iter()
        .map(|&id| i64::try_from(id).unwrap_or(i64::MAX))
        .collect();
    out.set_item("case", PyArray1::from_vec(py, ids))?;
    let np = py.import("numpy")?;
    for (name, column) in table.named_columns() {
        let value = match column {
            Column::Numbers(v) => array(py, v).into_any(),
            Column::Bools(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Texts(v) => np.call_method1("array", (v,))?,
        };
        out.set_item(name, value)?;
    }
    Ok(out)
}
