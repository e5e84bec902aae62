//! Reading and writing signals (numpy `.npy`, CSV), bounded reading of text inputs.
//!
//! Every file the CLI produces goes through [`AtomicFiles`] (module [`crate::atomic`]): the bytes
//! are written to a temporary file in the destination directory and renamed into place only when
//! everything succeeded, so a failed or killed run never leaves a partial output behind. Writing
//! (atomic files, `.npy` and CSV encoding, [`SignalWriter`]) is owned by
//! [`bearing_io`], which the report uses too; this module re-exports it and adds the
//! readers.
//!
//! Signals are read in a stream: a `.npy` file through [`crate::npy::read_columns`] (sizes checked
//! against the file length before anything is allocated, data decoded in 64 kB chunks), a CSV
//! file record by record; the memory is that of the record as f64 columns, once.

use std::path::Path;

use anyhow::{bail, Result};

pub use crate::atomic::{write_atomic, AtomicFiles, TempFile};
pub use crate::output::excerpt;
pub use bearing_io::{
    csv_bytes, format_f64, npy_bytes, read_csv, table_bytes, SignalFormat, SignalWriter, Table,
};

/// Largest text input read (scenario, geometry, sweep, sidecar and case files), bytes.
pub const MAX_TEXT_BYTES: u64 = bearing_io::MAX_TEXT_BYTES;

/// Reads a text input of at most [`MAX_TEXT_BYTES`] (a regular file; see
/// [`bearing_io::read_text_bounded`]); `what` names it in the error.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    bearing_io::read_text_bounded(path, MAX_TEXT_BYTES).map_err(|e| {
        anyhow::anyhow!(
            "cannot read {what} {}: {}",
            path.display(),
            e.without_path()
        )
    })
}

/// Largest magnitude a signal sample may have: beyond it the fourth moment of the statistics
/// (kurtosis) overflows to infinity and would be reported as NaN.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e70;

/// Reads a signal table from a `.npy` (1-D or 2-D float or integer array) or `.csv` file, in
/// a stream (memory: the record as f64 columns); see [`bearing_io::read_table`].
pub fn read_table(path: &Path) -> Result<Table> {
    Ok(bearing_io::read_table(path)?)
}

pub use bearing_io::meta_path;

/// Checks that a signal is finite and within [`MAX_SAMPLE_MAGNITUDE`]; names the first bad
/// sample.
pub fn check_finite(name: &str, data: &[f64]) -> Result<()> {
    if let Some((i, v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        let n_bad = data.iter().filter(|v| !v.is_finite()).count();
        bail!(
            "signal {name} contains {} non-finite value(s): sample {i} is {v} \
             (clean or interpolate the record before analysis)",
            n_bad
        );
    }
    if let Some((i, v)) = data
        .iter()
        .enumerate()
        .find(|(_, v)| v.abs() > MAX_SAMPLE_MAGNITUDE)
    {
        bail!(
            "signal {name}: sample {i} is {v:e}, beyond +-{MAX_SAMPLE_MAGNITUDE:e} where the \
             statistics (fourth moments) overflow; rescale the record"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_round_trip_is_exact() {
        let t = Table {
            names: vec!["a".into(), "b".into()],
            columns: vec![vec![1.0, -2.5, 1e-300], vec![0.1, 0.2, f64::MAX]],
        };
        let bytes = npy_bytes(&t).unwrap();
        let back = bearing_io::read_columns(&bytes[..], Some(bytes.len() as u64)).unwrap();
        assert_eq!(back, t.columns);
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let t = Table {
            names: vec!["t".into(), "ax".into()],
            columns: vec![vec![0.0, 1e-6, 2e-6], vec![0.1 + 0.2, -3.0, 1.0 / 3.0]],
        };
        let bytes = csv_bytes(&t).unwrap();
        let back = read_csv(&bytes[..]).unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn a_csv_without_header_is_refused() {
        let e = read_csv(&b"0.0,1.5\n1e-3,2.5\n"[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("header"), "{e}");
        let e = read_csv(&b"t,ax\n0.0,zzz\n"[..]).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("zzz"), "{e}");
    }
}
