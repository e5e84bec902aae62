//! Reading and writing signals (numpy `.npy`, CSV) and atomic file output.
//!
//! Every file the CLI produces goes through [`AtomicFiles`]: the bytes are written to a temporary
//! file in the destination directory and renamed into place only when everything succeeded, so a
//! failed or killed run never leaves a partial output behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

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

/// Reads a signal table from a `.npy` (1-D or 2-D float64/float32/integer array) or `.csv` file.
pub fn read_table(path: &Path) -> Result<Table> {
    let format = SignalFormat::from_path(path)?;
    let bytes = fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    match format {
        SignalFormat::Npy => {
            read_npy(&bytes).with_context(|| format!("{}: not a valid .npy file", path.display()))
        }
        SignalFormat::Csv => {
            read_csv(&bytes).with_context(|| format!("{}: not a valid CSV table", path.display()))
        }
    }
}

fn read_npy(bytes: &[u8]) -> Result<Table> {
    let npy = npyz::NpyFile::new(bytes)?;
    let shape = npy.shape().to_vec();
    let order = npy.order();
    let dtype = npy.dtype();
    let data: Vec<f64> = match npy.data::<f64>() {
        Ok(reader) => reader.collect::<std::io::Result<Vec<f64>>>()?,
        Err(_) => {
            // Re-open to try other element types.
            let npy = npyz::NpyFile::new(bytes)?;
            match npy.try_data::<f32>() {
                Ok(r) => r
                    .map(|v| v.map(f64::from))
                    .collect::<std::io::Result<Vec<f64>>>()?,
                Err(npy) => match npy.try_data::<i64>() {
                    Ok(r) => r
                        .map(|v| v.map(|x| x as f64))
                        .collect::<std::io::Result<Vec<f64>>>()?,
                    Err(_) => bail!(
                        "unsupported element type {dtype:?} (expected float64, float32 or int64)"
                    ),
                },
            }
        }
    };
    let (rows, cols) = match shape.as_slice() {
        [n] => (*n as usize, 1usize),
        [r, c] => (*r as usize, *c as usize),
        _ => bail!("expected a 1-D or 2-D array, found shape {shape:?}"),
    };
    if rows * cols != data.len() {
        bail!(
            "shape {shape:?} does not match the {} stored values",
            data.len()
        );
    }
    let mut columns = vec![Vec::with_capacity(rows); cols];
    for (c, column) in columns.iter_mut().enumerate() {
        for r in 0..rows {
            let idx = match order {
                npyz::Order::C => r * cols + c,
                npyz::Order::Fortran => c * rows + r,
            };
            column.push(data[idx]);
        }
    }
    let names = (0..cols).map(|c| format!("col{c}")).collect();
    Ok(Table { names, columns })
}

fn read_csv(bytes: &[u8]) -> Result<Table> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let headers = reader.headers()?.clone();
    let names: Vec<String> = headers.iter().map(str::to_owned).collect();
    if names.is_empty() {
        bail!("the header line is empty");
    }
    let mut columns = vec![Vec::new(); names.len()];
    for (i, record) in reader.records().enumerate() {
        let record = record?;
        let line = record.position().map_or(i as u64 + 2, |p| p.line());
        for (c, field) in record.iter().enumerate() {
            let value: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "line {line}, column {} ({}): {field:?} is not a number",
                    c + 1,
                    names[c]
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

/// A set of output files committed together: each is staged in a temporary file beside its
/// destination and renamed into place by [`AtomicFiles::commit`]. Dropping the set without
/// committing deletes the temporaries, so nothing partial is ever visible.
#[derive(Default)]
pub struct AtomicFiles {
    staged: Vec<(tempfile::NamedTempFile, PathBuf)>,
}

impl AtomicFiles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` for `path`.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        let dir = parent_dir(path);
        if !dir.is_dir() {
            bail!(
                "cannot write {}: directory {} does not exist",
                path.display(),
                dir.display()
            );
        }
        let mut tmp = tempfile::Builder::new()
            .prefix(".bearing-tmp-")
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
        tmp.write_all(bytes)
            .and_then(|()| set_readable(tmp.as_file()))
            .and_then(|()| tmp.as_file().sync_all())
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Renames every staged file into place, in staging order.
    pub fn commit(self) -> Result<()> {
        for (tmp, path) in self.staged {
            tmp.persist(&path)
                .map_err(|e| e.error)
                .with_context(|| format!("cannot move the output into {}", path.display()))?;
        }
        Ok(())
    }
}

/// Writes one file atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut files = AtomicFiles::new();
    files.stage(path, bytes)?;
    files.commit()
}

/// Temporary files are created private (0600); outputs get the usual 0644.
#[cfg(unix)]
fn set_readable(f: &fs::File) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    f.set_permissions(fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn set_readable(_f: &fs::File) -> std::io::Result<()> {
    Ok(())
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The metadata sidecar path for an output: `OUT.npy` → `OUT.meta.ron`.
pub fn meta_path(out: &Path) -> PathBuf {
    out.with_extension("meta.ron")
}

/// Checks that a signal is finite; names the first bad sample.
pub fn check_finite(name: &str, data: &[f64]) -> Result<()> {
    if let Some((i, v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        let n_bad = data.iter().filter(|v| !v.is_finite()).count();
        bail!(
            "signal {name} contains {} non-finite value(s): sample {i} is {v} \
             (clean or interpolate the record before analysis)",
            n_bad
        );
    }
    Ok(())
}

/// A RON parse error as `FILE: line L, column C: message`.
pub fn ron_error(path: &Path, e: &ron::error::SpannedError) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: line {}, column {}: {}",
        path.display(),
        e.span.start.line,
        e.span.start.col,
        e.code
    )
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
        let back = read_npy(&bytes).unwrap();
        assert_eq!(back.columns, t.columns);
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let t = Table {
            names: vec!["t".into(), "ax".into()],
            columns: vec![vec![0.0, 1e-6, 2e-6], vec![0.1 + 0.2, -3.0, 1.0 / 3.0]],
        };
        let bytes = csv_bytes(&t).unwrap();
        let back = read_csv(&bytes).unwrap();
        assert_eq!(back, t);
    }
}
