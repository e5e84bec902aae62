//! Reading and writing signals (numpy `.npy`, CSV), bounded reading of text inputs.
//!
//! Every file the CLI produces goes through [`AtomicFiles`] (module [`crate::atomic`]): the bytes
//! are written to a temporary file in the destination directory and renamed into place only when
//! everything succeeded, so a failed or killed run never leaves a partial output behind. Writing
//! (atomic files, `.npy` and CSV encoding, [`SignalWriter`]) is owned by
//! [`bearing_validation::io`], which the report uses too; this module re-exports it and adds the
//! readers.
//!
//! Signals are read in a stream: a `.npy` file through [`crate::npy::read_columns`] (sizes checked
//! against the file length before anything is allocated, data decoded in 64 kB chunks), a CSV
//! file record by record; the memory is that of the record as f64 columns, once.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

pub use crate::atomic::{write_atomic, AtomicFiles, TempFile};
pub use crate::output::excerpt;
pub use bearing_validation::io::signal::{
    csv_bytes, format_f64, npy_bytes, table_bytes, SignalFormat, SignalWriter, Table,
};

/// Largest text input read (scenario, geometry, sweep, sidecar and case files), bytes.
pub const MAX_TEXT_BYTES: u64 = bearing_dynamics::scenario::MAX_SCENARIO_FILE_BYTES;

/// Reads a text input of at most [`MAX_TEXT_BYTES`]; `what` names it in the error.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    bearing_dynamics::scenario::read_bounded(path, MAX_TEXT_BYTES)
        .map_err(|e| anyhow::anyhow!("cannot read {what} {}: {e}", path.display()))
}

/// Largest magnitude a signal sample may have: beyond it the fourth moment of the statistics
/// (kurtosis) overflows to infinity and would be reported as NaN.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e70;

/// Reads a signal table from a `.npy` (1-D or 2-D float or integer array) or `.csv` file, in
/// a stream (memory: the record as f64 columns).
pub fn read_table(path: &Path) -> Result<Table> {
    let format = SignalFormat::from_path(path)?;
    let file = fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let meta = file
        .metadata()
        .with_context(|| format!("cannot read {}", path.display()))?;
    if meta.is_dir() {
        bail!("{} is a directory, not a signal file", path.display());
    }
    let len = meta.is_file().then_some(meta.len());
    let reader = std::io::BufReader::with_capacity(1 << 16, file);
    match format {
        SignalFormat::Npy => read_npy(reader, len)
            .with_context(|| format!("{}: not a valid .npy file", path.display())),
        SignalFormat::Csv => {
            read_csv(reader).with_context(|| format!("{}: not a valid CSV table", path.display()))
        }
    }
}

/// Reads a `.npy` stream as a table (`len`: the file length, checked against the shape).
pub fn read_npy<R: std::io::Read>(r: R, len: Option<u64>) -> Result<Table> {
    let columns = crate::npy::read_columns(r, len)?;
    let names = (0..columns.len()).map(|c| format!("col{c}")).collect();
    Ok(Table { names, columns })
}

/// Reads a CSV stream with a header line as a table.
pub fn read_csv<R: std::io::Read>(r: R) -> Result<Table> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(r);
    let headers = reader.headers()?.clone();
    let names: Vec<String> = headers.iter().map(str::to_owned).collect();
    if names.is_empty() || names.iter().all(String::is_empty) {
        bail!("the header line is empty");
    }
    if names.len() > crate::npy::MAX_COLUMNS as usize {
        bail!(
            "the header has {} columns; at most {} are supported",
            names.len(),
            crate::npy::MAX_COLUMNS
        );
    }
    if names.iter().all(|n| n.parse::<f64>().is_ok()) {
        bail!(
            "the first line ({}) holds numbers, not column names: add a header line, e.g. \
             `t,ax` (a CSV signal needs one)",
            excerpt(&names.join(","))
        );
    }
    let mut columns = vec![Vec::new(); names.len()];
    for (i, record) in reader.records().enumerate() {
        let record = record?;
        let line = record.position().map_or(i as u64 + 2, |p| p.line());
        for (c, field) in record.iter().enumerate() {
            let value: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "line {line}, column {} ({}): \"{}\" is not a number",
                    c + 1,
                    excerpt(&names[c]),
                    excerpt(field)
                )
            })?;
            columns[c].push(value);
        }
    }
    Ok(Table { names, columns })
}

/// The metadata sidecar path for an output: `OUT.npy` → `OUT.meta.ron`.
pub fn meta_path(out: &Path) -> PathBuf {
    out.with_extension("meta.ron")
}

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

/// A RON parse error as `FILE: line L, column C: message`.
/// The message is sanitised: excerpts of the input are cut short and escaped.
pub fn ron_error(path: &Path, e: &ron::error::SpannedError) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: line {}, column {}: {}",
        path.display(),
        e.span.start.line,
        e.span.start.col,
        bearing_dynamics::error::sanitize_message(&e.code.to_string())
    )
}

/// Parses a RON input file (bounded read; refuses a text that is not RON without quoting it).
pub fn ron_file<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
    opts: &ron::Options,
) -> Result<T> {
    let text = read_text(path, what)?;
    bearing_dynamics::error::check_looks_like_ron(&text)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    opts.from_str(&text).map_err(|e| ron_error(path, &e))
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
        let back = read_npy(&bytes[..], Some(bytes.len() as u64)).unwrap();
        assert_eq!(back.columns, t.columns);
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
