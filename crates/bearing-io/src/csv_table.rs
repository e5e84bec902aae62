//! Reading a numeric CSV table with a header line, bounded: every line at most
//! [`CsvLimits::max_line_bytes`], the whole stream at most [`CsvLimits::max_bytes`] (CSV costs
//! about 4 bytes of memory per byte of text in the worst case, `0,` per value; `.npy` has no such
//! limit because its header states the size).
//!
//! Rules: lines starting with `#` are comments; fields are trimmed and may be quoted; the header
//! names the columns and must not be all numbers; every row has as many fields as the header; an
//! empty cell or an empty line between rows is an error naming the line (a missing value is never
//! dropped silently); empty lines after the last row are ignored.

use std::io::{BufRead, Read};

use crate::input::excerpt;
use crate::npy::MAX_COLUMNS;
use crate::write::Table;

/// The bounds of a CSV read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvLimits {
    /// Largest stream, bytes.
    pub max_bytes: u64,
    /// Longest line, bytes (without its line end).
    pub max_line_bytes: usize,
}

/// Default [`CsvLimits::max_bytes`]: 1 GiB (about 10^8 samples of one channel, half an hour at
/// 48 kHz; at most ~4 GiB of memory).
pub const DEFAULT_MAX_CSV_BYTES: u64 = 1 << 30;

/// Default [`CsvLimits::max_line_bytes`]: 1 MiB (4 096 columns of 24-character numbers are 100 kB).
pub const DEFAULT_MAX_CSV_LINE_BYTES: usize = 1 << 20;

impl Default for CsvLimits {
    fn default() -> Self {
        Self {
            max_bytes: DEFAULT_MAX_CSV_BYTES,
            max_line_bytes: DEFAULT_MAX_CSV_LINE_BYTES,
        }
    }
}

/// What is wrong with a CSV table.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// Reading the stream failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The stream is larger than [`CsvLimits::max_bytes`].
    #[error(
        "larger than {limit} bytes, the limit of a CSV signal (save it as .npy, which has \
         none, or split it)"
    )]
    TooLarge {
        /// The limit, bytes.
        limit: u64,
    },
    /// A line is longer than [`CsvLimits::max_line_bytes`].
    #[error("line {line} is longer than {limit} bytes (not a CSV table of numbers)")]
    LineTooLong {
        /// 1-based line number.
        line: u64,
        /// The limit, bytes.
        limit: usize,
    },
    /// A line is not UTF-8.
    #[error("line {line} is not UTF-8 text")]
    NotUtf8 {
        /// 1-based line number.
        line: u64,
    },
    /// No header line.
    #[error("the header line is empty")]
    EmptyHeader,
    /// The header line cannot be split into fields.
    #[error("the header line cannot be read: {0}")]
    Header(String),
    /// Too many columns.
    #[error("the header has {0} columns; at most {MAX_COLUMNS} are supported")]
    TooManyColumns(usize),
    /// The first line holds numbers.
    #[error(
        "the first line ({0}) holds numbers, not column names: add a header line, e.g. \
         `t,ax` (a CSV signal needs one)"
    )]
    NumericHeader(String),
    /// A row has the wrong number of fields.
    #[error("line {line} has {found} fields, the header has {expected}")]
    FieldCount {
        /// 1-based line number.
        line: u64,
        /// Fields in the header.
        expected: usize,
        /// Fields on the line.
        found: usize,
    },
    /// An empty line between rows.
    #[error("line {line} is empty (a missing row? remove it or fill in the values)")]
    EmptyLine {
        /// 1-based line number.
        line: u64,
    },
    /// An empty cell.
    #[error("line {line}, column {column} ({name}): the cell is empty (a missing value?)")]
    EmptyCell {
        /// 1-based line number.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// The column's name (an excerpt).
        name: String,
    },
    /// A cell that is not a number.
    #[error("line {line}, column {column} ({name}): \"{text}\" is not a number")]
    NotANumber {
        /// 1-based line number.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// The column's name (an excerpt).
        name: String,
        /// The cell (an excerpt).
        text: String,
    },
}

/// Reads lines with a length and a total limit.
struct Lines<R> {
    r: R,
    limits: CsvLimits,
    total: u64,
    line: u64,
    buf: Vec<u8>,
}

impl<R: BufRead> Lines<R> {
    /// The next line without its line end, or `None` at the end of the stream.
    fn next_line(&mut self) -> Result<Option<&str>, CsvError> {
        self.buf.clear();
        let cap = self.limits.max_line_bytes as u64 + 2;
        let n = (&mut self.r).take(cap).read_until(b'\n', &mut self.buf)?;
        if n == 0 {
            return Ok(None);
        }
        self.line += 1;
        self.total += n as u64;
        if self.total > self.limits.max_bytes {
            return Err(CsvError::TooLarge {
                limit: self.limits.max_bytes,
            });
        }
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        if self.buf.len() > self.limits.max_line_bytes {
            return Err(CsvError::LineTooLong {
                line: self.line,
                limit: self.limits.max_line_bytes,
            });
        }
        std::str::from_utf8(&self.buf)
            .map(Some)
            .map_err(|_| CsvError::NotUtf8 { line: self.line })
    }
}

/// Reads a CSV stream with a header line as a table, with the default [`CsvLimits`].
pub fn read_csv<R: Read>(r: R) -> Result<Table, CsvError> {
    read_csv_with(r, CsvLimits::default())
}

/// Reads a CSV stream with a header line as a table, within `limits`.
pub fn read_csv_with<R: Read>(r: R, limits: CsvLimits) -> Result<Table, CsvError> {
    let mut lines = Lines {
        r: std::io::BufReader::with_capacity(1 << 16, r),
        limits,
        total: 0,
        line: 0,
        buf: Vec::new(),
    };
    let names = read_header(&mut lines)?;
    let mut columns = vec![Vec::new(); names.len()];
    let mut blank: Option<u64> = None;
    loop {
        let line = lines.line + 1;
        let Some(text) = lines.next_line()? else {
            break;
        };
        let t = text.trim();
        if t.is_empty() {
            blank.get_or_insert(line);
            continue;
        }
        if t.starts_with('#') {
            continue;
        }
        if let Some(b) = blank {
            return Err(CsvError::EmptyLine { line: b });
        }
        parse_row(t, line, &names, &mut columns)?;
    }
    Ok(Table { names, columns })
}

/// The header: the first line that is neither empty nor a comment.
fn read_header<R: BufRead>(lines: &mut Lines<R>) -> Result<Vec<String>, CsvError> {
    let text = loop {
        match lines.next_line()? {
            None => return Err(CsvError::EmptyHeader),
            Some(t) if t.trim().starts_with('#') => continue,
            Some(t) => break t.to_owned(),
        }
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let record = match reader.records().next() {
        None => return Err(CsvError::EmptyHeader),
        Some(r) => r.map_err(|e| CsvError::Header(e.to_string()))?,
    };
    let names: Vec<String> = record.iter().map(str::to_owned).collect();
    if names.is_empty() || names.iter().all(String::is_empty) {
        return Err(CsvError::EmptyHeader);
    }
    if names.len() as u64 > MAX_COLUMNS {
        return Err(CsvError::TooManyColumns(names.len()));
    }
    if names.iter().all(|n| n.parse::<f64>().is_ok()) {
        return Err(CsvError::NumericHeader(excerpt(&names.join(","))));
    }
    Ok(names)
}

/// Parses one data row into the columns.
fn parse_row(
    text: &str,
    line: u64,
    names: &[String],
    columns: &mut [Vec<f64>],
) -> Result<(), CsvError> {
    let found = text.split(',').count();
    if found != names.len() {
        return Err(CsvError::FieldCount {
            line,
            expected: names.len(),
            found,
        });
    }
    for (c, field) in text.split(',').enumerate() {
        let f = field.trim();
        let f = f
            .strip_prefix('"')
            .and_then(|s| s.strip_suffix('"'))
            .map_or(f, str::trim);
        if f.is_empty() {
            return Err(CsvError::EmptyCell {
                line,
                column: c + 1,
                name: excerpt(&names[c]),
            });
        }
        let value: f64 = f.parse().map_err(|_| CsvError::NotANumber {
            line,
            column: c + 1,
            name: excerpt(&names[c]),
            text: excerpt(f),
        })?;
        columns[c].push(value);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(s: &str) -> Result<Table, CsvError> {
        read_csv(s.as_bytes())
    }

    #[test]
    fn rows_comments_quotes_and_line_ends() {
        let t =
            read("# logger v2\r\nt,\"a,x\"\r\n0,1.5\r\n# pause\r\n1e-3,\"-2\"\r\n\r\n").unwrap();
        assert_eq!(t.names, vec!["t", "a,x"]);
        assert_eq!(t.columns, vec![vec![0.0, 1e-3], vec![1.5, -2.0]]);
    }

    #[test]
    fn missing_values_are_errors_with_their_place() {
        let e = read("ax\n1\n\n2\n").unwrap_err();
        assert!(matches!(e, CsvError::EmptyLine { line: 3 }), "{e}");
        let e = read("t,ax\n0,1\n1,\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3, column 2 (ax): the cell is empty (a missing value?)"
        );
        let e = read("t,ax\n0,1\n1\n").unwrap_err();
        assert!(
            matches!(
                e,
                CsvError::FieldCount {
                    line: 3,
                    expected: 2,
                    found: 1
                }
            ),
            "{e}"
        );
        let e = read("t,ax\n0,zzz\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("zzz"), "{e}");
        assert!(matches!(
            read("0.0,1.5\n1,2\n"),
            Err(CsvError::NumericHeader(_))
        ));
        assert!(matches!(read(""), Err(CsvError::EmptyHeader)));
    }

    #[test]
    fn long_lines_and_large_streams_are_refused_without_reading_them_whole() {
        let limits = CsvLimits {
            max_bytes: 1 << 20,
            max_line_bytes: 64,
        };
        // An endless line (what /dev/zero or a sparse file looks like) stops at the limit.
        let zeros = std::io::repeat(0).take(1 << 40);
        let e = read_csv_with(zeros, limits).unwrap_err();
        assert!(
            matches!(e, CsvError::LineTooLong { line: 1, limit: 64 }),
            "{e}"
        );
        let rows = std::io::repeat(b'\n').take(1 << 40);
        let body = "ax\n1\n"
            .as_bytes()
            .chain(std::io::repeat(0).take(0))
            .chain(rows);
        let e = read_csv_with(body, limits).unwrap_err();
        assert!(matches!(e, CsvError::TooLarge { limit: 1048576 }), "{e}");
    }
}
