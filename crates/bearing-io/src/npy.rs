//! The numpy `.npy` format: a header parser that checks every size before anything is allocated,
//! and a chunked reader that decodes the data straight into columns (memory: the record as f64,
//! once; the file is never held in memory).
//!
//! Format (numpy's `format.py`, "NPY format" version 1.0–3.0): the magic `\x93NUMPY`, a major and
//! a minor version byte, the header length (u16 LE for 1.x, u32 LE for 2.x/3.x), and an ASCII
//! (3.x: UTF-8) Python dict literal `{'descr': '<f8', 'fortran_order': False, 'shape': (R, C), }`
//! padded with spaces and a newline; the data follows.

use std::io::Read;

use crate::input::excerpt;

/// Largest header accepted, bytes (numpy writes 64–128; a megabyte is not a header).
pub const MAX_HEADER_BYTES: usize = 1 << 16;

/// Largest number of channels (columns) of a 2-D array.
pub const MAX_COLUMNS: u64 = 4096;

/// What is wrong with a `.npy` file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NpyError {
    /// Reading the stream failed.
    #[error("{0}")]
    Io(String),
    /// No magic string.
    #[error("no .npy magic (the file does not start with \\x93NUMPY)")]
    NoMagic,
    /// A version other than 1.0–3.0.
    #[error("unsupported .npy version {major}.{minor} (1.0 to 3.0 are read)")]
    Version {
        /// Major version.
        major: u8,
        /// Minor version.
        minor: u8,
    },
    /// The header length field is beyond [`MAX_HEADER_BYTES`].
    #[error("header length {0} bytes exceeds {MAX_HEADER_BYTES}")]
    HeaderTooLong(usize),
    /// The stream ends inside the header.
    #[error("truncated header ({0})")]
    TruncatedHeader(&'static str),
    /// The header dict is not text.
    #[error("header is not text")]
    HeaderNotText,
    /// The header dict cannot be parsed.
    #[error("header: {0}")]
    Dict(DictError),
    /// An element type that is not read.
    #[error("unsupported element type \"{0}\" (float64, float32 or an integer type is read)")]
    ElementType(String),
    /// The shape's product overflows.
    #[error("shape {0} overflows: too many elements")]
    ShapeOverflow(String),
    /// More than two dimensions.
    #[error("expected a 1-D or 2-D array, found {0} dimensions")]
    Dimensions(usize),
    /// Too many columns.
    #[error(
        "the array has {0} columns (channels); at most {MAX_COLUMNS} are supported (is it \
         transposed? rows must be samples)"
    )]
    TooManyColumns(u64),
    /// More rows than this machine can index.
    #[error("too many rows for this machine")]
    TooManyRows,
    /// The file length does not match the shape.
    #[error("shape {shape} needs {needs} bytes of data, the file holds {holds}")]
    Length {
        /// The shape, as written.
        shape: String,
        /// Bytes the shape needs.
        needs: u64,
        /// Bytes the file holds after the header.
        holds: u64,
    },
    /// The columns cannot be allocated.
    #[error("cannot allocate {0} samples per channel (out of memory)")]
    OutOfMemory(usize),
    /// The stream ends inside the data.
    #[error("truncated data: {present} of {count} values present (shape {shape})")]
    TruncatedData {
        /// Values read.
        present: u64,
        /// Values the shape announces.
        count: u64,
        /// The shape.
        shape: String,
    },
    /// Not one channel of the expected number of samples.
    #[error("shape {shape}: expected one channel of {samples} values")]
    NotOneChannel {
        /// The shape, as written.
        shape: String,
        /// Samples expected.
        samples: u64,
    },
    /// A stream continues past the shape.
    #[error("data continue past the shape {0}")]
    TrailingData(String),
}

/// What is wrong with the header dict (`{'descr': ..., 'fortran_order': ..., 'shape': ...}`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DictError {
    /// Not a dict.
    #[error("expected a dict `{{...}}`")]
    NotADict,
    /// A key or value that should be a quoted string.
    #[error("expected a quoted string at byte {0}")]
    ExpectedString(usize),
    /// A string without its closing quote.
    #[error("unterminated string")]
    UnterminatedString,
    /// No `:` after a key.
    #[error("expected `:` after \"{0}\"")]
    ExpectedColon(String),
    /// Neither `,` nor `}` after an entry.
    #[error("expected `,` or `}}` at byte {0}")]
    ExpectedComma(usize),
    /// A key that is not one of the three.
    #[error("unknown key \"{0}\"")]
    UnknownKey(String),
    /// A required key is missing.
    #[error("no {0:?}")]
    MissingKey(&'static str),
    /// `fortran_order` is not `True` or `False`.
    #[error("fortran_order \"{0}\" is not True/False")]
    FortranOrder(String),
    /// `shape` is not a tuple.
    #[error("'shape' must be a tuple, found \"{0}\"")]
    ShapeNotTuple(String),
    /// More than 32 dimensions.
    #[error("more than 32 dimensions")]
    TooManyDimensions,
    /// A shape entry that is not a non-negative integer.
    #[error("shape entry \"{0}\" is not a size (a non-negative integer)")]
    ShapeEntry(String),
    /// Neither `,` nor `)` in the shape.
    #[error("expected `,` or `)` in the shape")]
    ShapeSeparator,
}

impl From<DictError> for NpyError {
    fn from(e: DictError) -> Self {
        NpyError::Dict(e)
    }
}

/// Element types the reader converts to f64.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elem {
    /// IEEE float of 4 or 8 bytes.
    Float(usize),
    /// Signed integer of 1, 2, 4 or 8 bytes.
    Int(usize),
    /// Unsigned integer of 1, 2, 4 or 8 bytes.
    Uint(usize),
}

impl Elem {
    /// Size of one element, bytes.
    pub fn size(self) -> usize {
        match self {
            Elem::Float(n) | Elem::Int(n) | Elem::Uint(n) => n,
        }
    }
}

/// A parsed and size-checked `.npy` header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Element type.
    pub elem: Elem,
    /// Big-endian data.
    pub big_endian: bool,
    /// Fortran (column-major) order.
    pub fortran_order: bool,
    /// The shape as written.
    pub shape: Vec<u64>,
    /// Bytes before the data (magic, version, length field and dict).
    pub data_offset: u64,
    /// Number of elements (the product of the shape, checked).
    pub count: u64,
    /// Bytes of data the shape needs (checked).
    pub data_bytes: u64,
}

impl Header {
    /// (rows, columns) of the table the array is read as: 1-D `(n,)` and a single row `(1, n)`
    /// are one column of n samples; `(r, c)` is r samples of c channels.
    pub fn table_shape(&self) -> Result<(usize, usize), NpyError> {
        let (r, c) = match self.shape.as_slice() {
            [n] => (*n, 1),
            [1, n] => (*n, 1),
            [r, c] => (*r, *c),
            other => return Err(NpyError::Dimensions(other.len())),
        };
        if c > MAX_COLUMNS {
            return Err(NpyError::TooManyColumns(c));
        }
        let r = usize::try_from(r).map_err(|_| NpyError::TooManyRows)?;
        Ok((r, c as usize))
    }
}

/// Parses the header at the start of `bytes` (which must hold at least the whole header).
/// `file_len`, when known, must equal the header plus the data the shape needs.
pub fn parse_header(bytes: &[u8], file_len: Option<u64>) -> Result<Header, NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(NpyError::NoMagic);
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len, start) = match major {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(NpyError::TruncatedHeader("no length field"));
            }
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (usize::try_from(n).unwrap_or(usize::MAX), 12)
        }
        _ => return Err(NpyError::Version { major, minor }),
    };
    if len > MAX_HEADER_BYTES {
        return Err(NpyError::HeaderTooLong(len));
    }
    let end = start + len;
    let Some(dict) = bytes.get(start..end) else {
        return Err(NpyError::TruncatedHeader("shorter than its length field"));
    };
    let text = std::str::from_utf8(dict).map_err(|_| NpyError::HeaderNotText)?;
    let (descr, fortran_order, shape) = parse_dict(text)?;
    let (elem, big_endian) = parse_descr(&descr)?;
    let count = shape
        .iter()
        .try_fold(1u64, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| NpyError::ShapeOverflow(show_shape(&shape)))?;
    let data_bytes = count
        .checked_mul(elem.size() as u64)
        .ok_or_else(|| NpyError::ShapeOverflow(show_shape(&shape)))?;
    let data_offset = end as u64;
    if let Some(n) = file_len {
        let have = n.saturating_sub(data_offset);
        if have != data_bytes {
            return Err(NpyError::Length {
                shape: show_shape(&shape),
                needs: data_bytes,
                holds: have,
            });
        }
    }
    Ok(Header {
        elem,
        big_endian,
        fortran_order,
        shape,
        data_offset,
        count,
        data_bytes,
    })
}

fn show_shape(shape: &[u64]) -> String {
    if shape.len() > 4 {
        return format!("of {} dimensions", shape.len());
    }
    let parts: Vec<String> = shape.iter().map(u64::to_string).collect();
    format!("({})", parts.join(", "))
}

fn parse_descr(d: &str) -> Result<(Elem, bool), NpyError> {
    let mut chars = d.chars();
    let (order, rest) = match chars.next() {
        Some(c @ ('<' | '>' | '=' | '|')) => (c, chars.as_str()),
        _ => ('=', d),
    };
    let elem = match rest {
        "f8" => Elem::Float(8),
        "f4" => Elem::Float(4),
        "i8" => Elem::Int(8),
        "i4" => Elem::Int(4),
        "i2" => Elem::Int(2),
        "i1" => Elem::Int(1),
        "u8" => Elem::Uint(8),
        "u4" => Elem::Uint(4),
        "u2" => Elem::Uint(2),
        "u1" => Elem::Uint(1),
        _ => return Err(NpyError::ElementType(excerpt(d))),
    };
    Ok((elem, order == '>' && elem.size() > 1))
}

/// A tiny parser for the header dict: string keys, and values that are strings, `True` /
/// `False`, or tuples of non-negative integers.
struct Dict<'a> {
    s: &'a [u8],
    i: usize,
}

impl Dict<'_> {
    fn ws(&mut self) {
        while self.s.get(self.i).is_some_and(u8::is_ascii_whitespace) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn string(&mut self) -> Result<String, DictError> {
        self.ws();
        let q = match self.s.get(self.i) {
            Some(&q @ (b'\'' | b'"')) => q,
            _ => return Err(DictError::ExpectedString(self.i)),
        };
        let start = self.i + 1;
        let len = self.s[start..]
            .iter()
            .position(|&c| c == q)
            .ok_or(DictError::UnterminatedString)?;
        self.i = start + len + 1;
        Ok(String::from_utf8_lossy(&self.s[start..start + len]).into_owned())
    }

    /// The next bare token: everything up to whitespace or a delimiter (`,`, `)`, `}`), so an
    /// error quotes what is there (`-5`, `'yes'`) rather than nothing.
    fn token(&mut self) -> &str {
        self.ws();
        let start = self.i;
        while self
            .s
            .get(self.i)
            .is_some_and(|c| !c.is_ascii_whitespace() && !b",)}".contains(c))
        {
            self.i += 1;
        }
        std::str::from_utf8(&self.s[start..self.i]).unwrap_or("")
    }

    fn shape(&mut self) -> Result<Vec<u64>, DictError> {
        if !self.eat(b'(') {
            return Err(DictError::ShapeNotTuple(excerpt(self.token())));
        }
        let mut dims = Vec::new();
        loop {
            if self.eat(b')') {
                return Ok(dims);
            }
            if dims.len() >= 32 {
                return Err(DictError::TooManyDimensions);
            }
            let w = self.token();
            let d: u64 = w
                .trim_end_matches('L')
                .parse()
                .map_err(|_| DictError::ShapeEntry(excerpt(w)))?;
            dims.push(d);
            if self.eat(b',') {
                continue;
            }
            if self.eat(b')') {
                return Ok(dims);
            }
            return Err(DictError::ShapeSeparator);
        }
    }
}

fn parse_dict(text: &str) -> Result<(String, bool, Vec<u64>), DictError> {
    let mut p = Dict {
        s: text.as_bytes(),
        i: 0,
    };
    if !p.eat(b'{') {
        return Err(DictError::NotADict);
    }
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        if !p.eat(b':') {
            return Err(DictError::ExpectedColon(excerpt(&key)));
        }
        match key.as_str() {
            "descr" => descr = Some(p.string()?),
            "fortran_order" => {
                fortran = Some(match p.token() {
                    "True" => true,
                    "False" => false,
                    w => return Err(DictError::FortranOrder(excerpt(w))),
                })
            }
            "shape" => shape = Some(p.shape()?),
            other => return Err(DictError::UnknownKey(excerpt(other))),
        }
        if !p.eat(b',') {
            if p.eat(b'}') {
                break;
            }
            return Err(DictError::ExpectedComma(p.i));
        }
    }
    Ok((
        descr.ok_or(DictError::MissingKey("descr"))?,
        fortran.ok_or(DictError::MissingKey("fortran_order"))?,
        shape.ok_or(DictError::MissingKey("shape"))?,
    ))
}

/// Reads an `.npy` stream into columns (rows = samples). `file_len` (when known) is checked
/// against the shape before any column is allocated.
pub fn read_columns<R: Read>(mut r: R, file_len: Option<u64>) -> Result<Vec<Vec<f64>>, NpyError> {
    let h = read_header(&mut r, file_len)?;
    read_data(r, &h, file_len)
}

/// Reads an `.npy` stream that must hold one channel of exactly `samples` values (1-D, or a
/// single row or column): the shape is checked against `samples` before anything is allocated.
pub fn read_one_channel<R: Read>(
    mut r: R,
    file_len: Option<u64>,
    samples: u64,
) -> Result<Vec<f64>, NpyError> {
    let h = read_header(&mut r, file_len)?;
    let (rows, cols) = h.table_shape()?;
    if cols != 1 || rows as u64 != samples {
        return Err(NpyError::NotOneChannel {
            shape: show_shape(&h.shape),
            samples,
        });
    }
    let mut columns = read_data(r, &h, file_len)?;
    Ok(columns.pop().unwrap_or_default())
}

/// Reads and checks the header at the start of a stream (the fixed prefix, then the dict).
pub fn read_header<R: Read>(r: &mut R, file_len: Option<u64>) -> Result<Header, NpyError> {
    let mut head = vec![0u8; 12];
    r.read_exact(&mut head[..10])
        .map_err(|_| NpyError::TruncatedHeader("no .npy header"))?;
    if head.starts_with(b"\x93NUMPY") && head[6] >= 2 {
        r.read_exact(&mut head[10..12])
            .map_err(|_| NpyError::TruncatedHeader("shorter than its length field"))?;
    } else {
        head.truncate(10);
    }
    let len = if head.len() == 12 {
        u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as usize
    } else {
        usize::from(u16::from_le_bytes([head[8], head[9]]))
    };
    if !head.starts_with(b"\x93NUMPY") {
        parse_header(&head, file_len)?; // the magic error
    }
    if len > MAX_HEADER_BYTES {
        return Err(NpyError::HeaderTooLong(len));
    }
    let prefix = head.len();
    head.resize(prefix + len, 0);
    r.read_exact(&mut head[prefix..])
        .map_err(|_| NpyError::TruncatedHeader("shorter than its length field"))?;
    parse_header(&head, file_len)
}

/// Reads the data after a header into columns (`file_len`, when known, was checked against the
/// shape by [`read_header`]; otherwise a stream that continues past the shape is an error).
fn read_data<R: Read>(
    mut r: R,
    h: &Header,
    file_len: Option<u64>,
) -> Result<Vec<Vec<f64>>, NpyError> {
    let (rows, cols) = h.table_shape()?;
    let mut columns: Vec<Vec<f64>> = Vec::new();
    columns
        .try_reserve_exact(cols)
        .map_err(|_| NpyError::OutOfMemory(rows))?;
    for _ in 0..cols {
        let mut c = Vec::new();
        c.try_reserve_exact(rows)
            .map_err(|_| NpyError::OutOfMemory(rows))?;
        columns.push(c);
    }
    let size = h.elem.size();
    let mut buf = vec![0u8; 1 << 16];
    let mut index: u64 = 0;
    let mut carry = 0usize;
    while index < h.count {
        let want = (h.data_bytes - index * size as u64).min((buf.len() - carry) as u64) as usize;
        let got = read_some(&mut r, &mut buf[carry..carry + want])?;
        if got == 0 {
            return Err(NpyError::TruncatedData {
                present: index,
                count: h.count,
                shape: show_shape(&h.shape),
            });
        }
        let avail = carry + got;
        let whole = avail / size * size;
        for item in buf[..whole].chunks_exact(size) {
            let v = decode(item, h.elem, h.big_endian);
            let i = index as usize;
            let c = if h.fortran_order && cols > 1 {
                i / rows
            } else {
                i % cols
            };
            columns[c].push(v);
            index += 1;
        }
        buf.copy_within(whole..avail, 0);
        carry = avail - whole;
    }
    if file_len.is_none() {
        let mut extra = [0u8; 1];
        if read_some(&mut r, &mut extra)? != 0 {
            return Err(NpyError::TrailingData(show_shape(&h.shape)));
        }
    }
    Ok(columns)
}

/// One `read` call, retried on interruption; errors become [`NpyError::Io`].
fn read_some<R: Read>(r: &mut R, buf: &mut [u8]) -> Result<usize, NpyError> {
    loop {
        match r.read(buf) {
            Ok(n) => return Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(NpyError::Io(e.to_string())),
        }
    }
}

fn decode(b: &[u8], elem: Elem, big: bool) -> f64 {
    let mut a = [0u8; 8];
    let n = b.len();
    a[..n].copy_from_slice(b);
    if big {
        a[..n].reverse();
    }
    let sign_extend = |bits: u32| -> i64 {
        let v = u64::from_le_bytes(a);
        let shift = 64 - bits;
        ((v << shift) as i64) >> shift
    };
    match elem {
        Elem::Float(8) => f64::from_le_bytes(a),
        Elem::Float(_) => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
        Elem::Int(k) => sign_extend(8 * k as u32) as f64,
        Elem::Uint(_) => u64::from_le_bytes(a) as f64,
    }
}

/// A version 1.0 `.npy` file with any header dict text, valid or not: the magic, `dict` padded
/// with spaces and a newline so the data starts on a 64-byte boundary (as numpy writes it),
/// then `data`. For tests and tools that need hand-made files; real outputs use
/// [`crate::npy_bytes`] or [`crate::SignalWriter`].
pub fn npy_v1_with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_owned();
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len().min(usize::from(u16::MAX)) as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::npy_v1_with_header as npy;

    fn read(bytes: &[u8]) -> Result<Vec<Vec<f64>>, NpyError> {
        read_columns(bytes, Some(bytes.len() as u64))
    }

    #[test]
    fn overflowing_shapes_are_errors_not_aborts() {
        for shape in [
            "(4294967296, 4294967296)",
            "(18446744073709551615, 2)",
            "(3037000500, 3037000500)",
            "(2305843009213693952,)",
        ] {
            let b = npy(
                &format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"),
                &[0u8; 16],
            );
            let e = read(&b).unwrap_err().to_string();
            assert!(
                e.contains("overflows") || e.contains("needs") || e.contains("columns"),
                "{shape}: {e}"
            );
            // Without the file length (a stream), the truncation is found while reading.
            assert!(read_columns(&b[..], None).is_err(), "{shape}");
        }
    }

    #[test]
    fn c_and_fortran_order_and_types_decode() {
        let data: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let c = read(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 2), }",
            &data,
        ))
        .unwrap();
        assert_eq!(c, vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, 6.0]]);
        let f = read(&npy(
            "{'descr': '<f8', 'fortran_order': True, 'shape': (3, 2), }",
            &data,
        ))
        .unwrap();
        assert_eq!(f, vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]);
        let be: Vec<u8> = [-3i16, 7].iter().flat_map(|v| v.to_be_bytes()).collect();
        let i = read(&npy(
            "{'descr': '>i2', 'fortran_order': False, 'shape': (2,), }",
            &be,
        ))
        .unwrap();
        assert_eq!(i, vec![vec![-3.0, 7.0]]);
        // A single row (1, n) is one signal of n samples.
        let row = read(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 6), }",
            &data,
        ))
        .unwrap();
        assert_eq!(row, vec![vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]]);
    }

    #[test]
    fn bad_header_values_are_quoted_in_the_error() {
        let e = read(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (-5,), }",
            &[],
        ));
        assert_eq!(
            e.unwrap_err().to_string(),
            "header: shape entry \"-5\" is not a size (a non-negative integer)"
        );
        let e = read(&npy(
            "{'descr': '<f8', 'fortran_order': 'yes', 'shape': (0,), }",
            &[],
        ));
        assert_eq!(
            e.unwrap_err().to_string(),
            "header: fortran_order \"'yes'\" is not True/False"
        );
    }

    #[test]
    fn npyz_output_is_read_identically() {
        let t = crate::Table {
            names: vec!["a".into(), "b".into()],
            columns: vec![vec![1.0, -2.5, 1e-300], vec![0.1, 0.2, f64::MAX]],
        };
        let bytes = crate::npy_bytes(&t).unwrap();
        assert_eq!(read(&bytes).unwrap(), t.columns);
    }
}
