//! Reading and writing signals (numpy `.npy`, CSV), bounded reading of text inputs.
//!
//! Every file the CLI produces goes through [`AtomicFiles`] (module [`crate::atomic`]): the bytes
//! are written to a temporary file in the destination directory and renamed into place only when
//! everything succeeded, so a failed or killed run never leaves a partial output behind.
//!
//! Signals are read in a stream: a `.npy` file through [`crate::npy::read_columns`] (sizes checked
//! against the file length before anything is allocated, data decoded in 64 kB chunks), a CSV
//! file record by record; the memory is that of the record as f64 columns, once.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

pub use crate::atomic::{write_atomic, AtomicFiles, TempFile};

/// Largest text input read (scenario, geometry, sweep, sidecar and case files), bytes.
pub const MAX_TEXT_BYTES: u64 = bearing_dynamics::scenario::MAX_SCENARIO_FILE_BYTES;

/// Reads a text input of at most [`MAX_TEXT_BYTES`]; `what` names it in the error.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    bearing_dynamics::scenario::read_bounded(path, MAX_TEXT_BYTES)
        .map_err(|e| anyhow::anyhow!("cannot read {what} {}: {e}", path.display()))
}

/// A short, escaped excerpt of an input for an error message (at most 40 characters).
pub fn excerpt(s: &str) -> String {
    let limit = bearing_dynamics::error::MAX_EXCERPT_CHARS;
    let mut out: String = s.chars().take(limit).flat_map(char::escape_debug).collect();
    if s.chars().count() > limit {
        out.push_str("...");
    }
    out
}

/// Largest magnitude a signal sample may have: beyond it the fourth moment of the statistics
/// (kurtosis) overflows to infinity and would be reported as NaN.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e70;

/// A table of equally long float64 columns (samples × channels).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names, one per column.
    pub names: Vec<String>,
    /// Column data; every column has the same length.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
}

/// The file format chosen from a path's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalFormat {
    /// numpy `.npy` (float64, C order).
    Npy,
    /// comma-separated values with a header line.
    Csv,
}

impl SignalFormat {
    /// Picks the format from the extension of `path` (`.npy` or `.csv`, case-insensitive).
    pub fn from_path(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("npy") => Ok(Self::Npy),
            Some("csv") => Ok(Self::Csv),
            _ => bail!(
                "{}: unknown file type (expected a .npy or .csv extension)",
                path.display()
            ),
        }
    }
}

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

/// Serialises `table` as a 2-D float64 `.npy` array (rows = samples, columns = channels).
pub fn npy_bytes(table: &Table) -> Result<Vec<u8>> {
    use npyz::WriterBuilder;
    let rows = table.rows();
    let cols = table.columns.len();
    let mut out = Vec::with_capacity(rows * cols * 8 + 128);
    {
        let mut writer = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .shape(&[rows as u64, cols as u64])
            .writer(&mut out)
            .begin_nd()?;
        for r in 0..rows {
            for column in &table.columns {
                writer.push(&column[r])?;
            }
        }
        writer.finish()?;
    }
    Ok(out)
}

/// Serialises `table` as CSV with a header line; floats are written in Rust's shortest
/// round-trip form, so reading the file back gives the identical numbers.
pub fn csv_bytes(table: &Table) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(table.rows() * table.columns.len() * 24 + 64);
    writeln!(out, "{}", table.names.join(","))?;
    let mut line = String::new();
    for r in 0..table.rows() {
        line.clear();
        for (c, column) in table.columns.iter().enumerate() {
            if c > 0 {
                line.push(',');
            }
            line.push_str(&format_f64(column[r]));
        }
        line.push('\n');
        out.extend_from_slice(line.as_bytes());
    }
    Ok(out)
}

/// Formats a float in the shortest form that parses back to the same value (`{}` of Rust), with
/// `NaN`/`inf` spelled as numpy and most CSV readers expect.
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{x}")
    }
}

/// Encodes `table` in the format chosen by the extension of `path`.
pub fn table_bytes(table: &Table, path: &Path) -> Result<Vec<u8>> {
    match SignalFormat::from_path(path)? {
        SignalFormat::Npy => npy_bytes(table),
        SignalFormat::Csv => csv_bytes(table),
    }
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

/// A signal written sample by sample to a temporary file beside its destination: NPY with the
/// shape known in advance, or CSV with a header line. Numbers are formatted as in
/// [`npy_bytes`] / [`csv_bytes`], so the files are byte-identical to the in-memory path.
pub struct SignalWriter {
    tmp: TempFile,
    out: BufWriter<fs::File>,
    format: SignalFormat,
    cols: usize,
    rows_expected: u64,
    rows: u64,
    line: String,
}

impl SignalWriter {
    /// Starts `path` (its format from the extension) for `rows` samples of the named channels.
    pub fn create(path: &Path, names: &[String], rows: u64) -> Result<SignalWriter> {
        let format = SignalFormat::from_path(path)?;
        let tmp = TempFile::beside(path)?;
        let file = tmp
            .file()
            .try_clone()
            .context("cannot open the temporary output")?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        match format {
            SignalFormat::Npy => out.write_all(&npy_header(rows, names.len() as u64)?)?,
            SignalFormat::Csv => writeln!(out, "{}", names.join(","))?,
        }
        Ok(SignalWriter {
            tmp,
            out,
            format,
            cols: names.len(),
            rows_expected: rows,
            rows: 0,
            line: String::new(),
        })
    }

    /// Appends one sample (one value per channel).
    pub fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.cols);
        self.rows += 1;
        match self.format {
            SignalFormat::Npy => {
                for v in values {
                    self.out.write_all(&v.to_le_bytes())?;
                }
                Ok(())
            }
            SignalFormat::Csv => {
                self.line.clear();
                for (c, v) in values.iter().enumerate() {
                    if c > 0 {
                        self.line.push(',');
                    }
                    self.line.push_str(&format_f64(*v));
                }
                self.line.push('\n');
                self.out.write_all(self.line.as_bytes())
            }
        }
    }

    /// Flushes, checks the row count against the announced shape and makes the file durable;
    /// returns the temporary file (to commit) and its length in bytes.
    pub fn finish(mut self) -> Result<(TempFile, u64)> {
        if self.rows != self.rows_expected {
            bail!(
                "{} samples were produced, the plan announced {}",
                self.rows,
                self.rows_expected
            );
        }
        self.out.flush().context("cannot write the output")?;
        drop(self.out);
        self.tmp.finish().context("cannot write the output")?;
        let len = self.tmp.file().metadata()?.len();
        Ok((self.tmp, len))
    }
}

/// The header npyz writes for a C-order float64 array of `rows` × `cols` (so a streamed file is
/// byte-identical to [`npy_bytes`]).
fn npy_header(rows: u64, cols: u64) -> Result<Vec<u8>> {
    use npyz::WriterBuilder;
    let mut out = Vec::new();
    {
        let writer = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .shape(&[rows, cols])
            .writer(&mut out)
            .begin_nd()?;
        drop(writer);
    }
    // The header is written by begin_nd; nothing else was pushed.
    Ok(out)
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
    fn streamed_files_equal_the_in_memory_encoding() {
        let t = Table {
            names: vec!["t".into(), "ax".into()],
            columns: vec![vec![0.0, 1e-6, 2e-6], vec![0.1 + 0.2, f64::NAN, 1.0 / 3.0]],
        };
        let dir = tempfile::tempdir().unwrap();
        for name in ["s.npy", "s.csv"] {
            let p = dir.path().join(name);
            let mut w = SignalWriter::create(&p, &t.names, 3).unwrap();
            for r in 0..3 {
                w.push(&[t.columns[0][r], t.columns[1][r]]).unwrap();
            }
            let (tmp, len) = w.finish().unwrap();
            let mut files = AtomicFiles::new();
            files.stage_file(tmp, &p);
            files.commit().unwrap();
            let bytes = fs::read(&p).unwrap();
            assert_eq!(bytes.len() as u64, len);
            assert_eq!(bytes, table_bytes(&t, &p).unwrap(), "{name}");
        }
        // A short stream is an error, not a file with a wrong shape.
        let p = dir.path().join("short.npy");
        let mut w = SignalWriter::create(&p, &t.names, 3).unwrap();
        w.push(&[0.0, 0.0]).unwrap();
        assert!(w.finish().is_err());
        assert!(!p.exists());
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
