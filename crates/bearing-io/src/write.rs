//! Signals as numpy `.npy` (2-D float64, C order: rows = samples, columns = channels) or CSV
//! tables with a header line, written in memory ([`npy_bytes`], [`csv_bytes`]) or streamed
//! sample by sample ([`SignalWriter`]) with byte-identical results.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::{OutputError, TempFile};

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
    pub fn from_path(path: &Path) -> Result<Self, OutputError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("npy") => Ok(Self::Npy),
            Some("csv") => Ok(Self::Csv),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Serialises `table` as a 2-D float64 `.npy` array (rows = samples, columns = channels).
pub fn npy_bytes(table: &Table) -> Result<Vec<u8>, OutputError> {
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

/// Serialises one channel as a 1-D float64 `.npy` array (shape `(n,)`, the layout of the
/// records of a data set's manifest).
pub fn npy_vector_bytes(x: &[f64]) -> Result<Vec<u8>, OutputError> {
    use npyz::WriterBuilder;
    let mut out = Vec::with_capacity(x.len() * 8 + 128);
    {
        let mut writer = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .shape(&[x.len() as u64])
            .writer(&mut out)
            .begin_nd()?;
        for v in x {
            writer.push(v)?;
        }
        writer.finish()?;
    }
    Ok(out)
}

/// Serialises `table` as CSV with a header line; floats are written in Rust's shortest
/// round-trip form ([`format_f64`]), so reading the file back gives the identical numbers.
pub fn csv_bytes(table: &Table) -> Result<Vec<u8>, OutputError> {
    let mut out = Vec::with_capacity(table.rows() * table.columns.len() * 24 + 64);
    writeln!(out, "{}", table.names.join(","))?;
    let mut line = String::new();
    for r in 0..table.rows() {
        line.clear();
        push_csv_row(&mut line, table.columns.iter().map(|c| c[r]));
        out.extend_from_slice(line.as_bytes());
    }
    Ok(out)
}

/// Appends one CSV row of numbers (with its line end) to `line`.
fn push_csv_row(line: &mut String, values: impl Iterator<Item = f64>) {
    for (c, v) in values.enumerate() {
        if c > 0 {
            line.push(',');
        }
        line.push_str(&format_f64(v));
    }
    line.push('\n');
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

/// Quotes a CSV field if it needs it (a comma, quote or line break in it; RFC 4180).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Encodes `table` in the format chosen by the extension of `path`.
pub fn table_bytes(table: &Table, path: &Path) -> Result<Vec<u8>, OutputError> {
    match SignalFormat::from_path(path)? {
        SignalFormat::Npy => npy_bytes(table),
        SignalFormat::Csv => csv_bytes(table),
    }
}

/// A signal written sample by sample to a temporary file beside its destination: NPY with the
/// shape known in advance, or CSV with a header line. Numbers are formatted as in
/// [`npy_bytes`] / [`csv_bytes`], so the files are byte-identical to the in-memory path.
pub struct SignalWriter {
    dest: PathBuf,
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
    pub fn create(path: &Path, names: &[String], rows: u64) -> Result<SignalWriter, OutputError> {
        let format = SignalFormat::from_path(path)?;
        let tmp = TempFile::beside(path)?;
        let file = tmp
            .file()
            .try_clone()
            .map_err(|source| OutputError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        match format {
            SignalFormat::Npy => out.write_all(&npy_header(rows, names.len() as u64)?)?,
            SignalFormat::Csv => writeln!(out, "{}", names.join(","))?,
        }
        Ok(SignalWriter {
            dest: path.to_path_buf(),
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
                push_csv_row(&mut self.line, values.iter().copied());
                self.out.write_all(self.line.as_bytes())
            }
        }
    }

    /// Flushes, checks the row count against the announced shape and makes the file durable;
    /// returns the temporary file (to commit) and its length in bytes.
    pub fn finish(mut self) -> Result<(TempFile, u64), OutputError> {
        if self.rows != self.rows_expected {
            return Err(OutputError::RowCount {
                produced: self.rows,
                announced: self.rows_expected,
            });
        }
        let path = self.dest.clone();
        let failed = |source| OutputError::Write { path, source };
        let len = self
            .out
            .flush()
            .and_then(|()| self.tmp.finish())
            .and_then(|()| self.tmp.file().metadata())
            .map_err(failed)?
            .len();
        drop(self.out);
        Ok((self.tmp, len))
    }
}

/// The header npyz writes for a C-order float64 array of `rows` × `cols` (so a streamed file is
/// byte-identical to [`npy_bytes`]).
fn npy_header(rows: u64, cols: u64) -> Result<Vec<u8>, OutputError> {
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
    use crate::AtomicFiles;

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
        let csv = fs::read_to_string(dir.path().join("s.csv")).unwrap();
        assert_eq!(
            csv,
            "t,ax\n0,0.30000000000000004\n0.000001,nan\n0.000002,0.3333333333333333\n"
        );
        // A short stream is an error, not a file with a wrong shape.
        let p = dir.path().join("short.npy");
        let mut w = SignalWriter::create(&p, &t.names, 3).unwrap();
        w.push(&[0.0, 0.0]).unwrap();
        assert!(matches!(
            w.finish(),
            Err(OutputError::RowCount {
                produced: 1,
                announced: 3
            })
        ));
        assert!(!p.exists());
    }

    #[test]
    fn npy_bytes_are_read_back_by_npyz() {
        let t = Table {
            names: vec!["a".into(), "b".into()],
            columns: vec![vec![1.0, -2.5, 1e-300], vec![0.1, 0.2, f64::MAX]],
        };
        let bytes = npy_bytes(&t).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), &[3, 2]);
        let v: Vec<f64> = npy.into_vec().unwrap();
        assert_eq!(v, vec![1.0, 0.1, -2.5, 0.2, 1e-300, f64::MAX]);
    }

    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_field("two\r\nlines"), "\"two\r\nlines\"");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-inf");
        assert_eq!(
            SignalFormat::from_path(Path::new("a.NPY")).unwrap(),
            SignalFormat::Npy
        );
        assert!(SignalFormat::from_path(Path::new("a.txt")).is_err());
    }
}
