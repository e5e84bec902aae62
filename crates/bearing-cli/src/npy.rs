//! The numpy `.npy` format: a header parser that checks every size before anything is allocated,
//! and a chunked reader that decodes the data straight into columns (memory: the record as f64,
//! once; the file is never held in memory).
//!
//! Format (numpy's `format.py`, "NPY format" version 1.0–3.0): the magic `\x93NUMPY`, a major and
//! a minor version byte, the header length (u16 LE for 1.x, u32 LE for 2.x/3.x), and an ASCII
//! (3.x: UTF-8) Python dict literal `{'descr': '<f8', 'fortran_order': False, 'shape': (R, C), }`
//! padded with spaces and a newline; the data follows.

use std::io::Read;

use anyhow::{bail, Context, Result};

use crate::output::excerpt;

/// Largest header accepted, bytes (numpy writes 64–128; a megabyte is not a header).
pub const MAX_HEADER_BYTES: usize = 1 << 16;

/// Largest number of channels (columns) of a 2-D array.
pub const MAX_COLUMNS: u64 = 4096;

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
    pub fn table_shape(&self) -> Result<(usize, usize)> {
        let (r, c) = match self.shape.as_slice() {
            [n] => (*n, 1),
            [1, n] => (*n, 1),
            [r, c] => (*r, *c),
            other => bail!(
                "expected a 1-D or 2-D array, found {} dimensions",
                other.len()
            ),
        };
        if c > MAX_COLUMNS {
            bail!(
                "the array has {c} columns (channels); at most {MAX_COLUMNS} are supported \
                 (is it transposed? rows must be samples)"
            );
        }
        let r = usize::try_from(r).context("too many rows for this machine")?;
        Ok((r, c as usize))
    }
}

/// Parses the header at the start of `bytes` (which must hold at least the whole header).
/// `file_len`, when known, must equal the header plus the data the shape needs.
pub fn parse_header(bytes: &[u8], file_len: Option<u64>) -> Result<Header> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        bail!("no .npy magic (the file does not start with \\x93NUMPY)");
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len, start) = match major {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 => {
            if bytes.len() < 12 {
                bail!("truncated header");
            }
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (usize::try_from(n).unwrap_or(usize::MAX), 12)
        }
        _ => bail!("unsupported .npy version {major}.{minor} (1.0 to 3.0 are read)"),
    };
    if len > MAX_HEADER_BYTES {
        bail!("header length {len} bytes exceeds {MAX_HEADER_BYTES}");
    }
    let end = start + len;
    let Some(dict) = bytes.get(start..end) else {
        bail!("truncated header ({len} bytes announced)");
    };
    let text = std::str::from_utf8(dict).map_err(|_| anyhow::anyhow!("header is not text"))?;
    let (descr, fortran_order, shape) = parse_dict(text)?;
    let (elem, big_endian) = parse_descr(&descr)?;
    let count = shape
        .iter()
        .try_fold(1u64, |acc, &d| acc.checked_mul(d))
        .with_context(|| format!("shape {} overflows: too many elements", show_shape(&shape)))?;
    let data_bytes = count
        .checked_mul(elem.size() as u64)
        .with_context(|| format!("shape {} overflows: too many bytes", show_shape(&shape)))?;
    let data_offset = end as u64;
    if let Some(n) = file_len {
        let have = n.saturating_sub(data_offset);
        if have != data_bytes {
            bail!(
                "shape {} needs {data_bytes} bytes of data, the file holds {have}",
                show_shape(&shape)
            );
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

fn parse_descr(d: &str) -> Result<(Elem, bool)> {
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
        _ => bail!(
            "unsupported element type {:?} (float64, float32 or an integer type is read)",
            excerpt(d)
        ),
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

    fn string(&mut self) -> Result<String> {
        self.ws();
        let q = match self.s.get(self.i) {
            Some(&q @ (b'\'' | b'"')) => q,
            _ => bail!("header: expected a quoted string at byte {}", self.i),
        };
        let start = self.i + 1;
        let len = self.s[start..]
            .iter()
            .position(|&c| c == q)
            .context("header: unterminated string")?;
        self.i = start + len + 1;
        Ok(String::from_utf8_lossy(&self.s[start..start + len]).into_owned())
    }

    fn word(&mut self) -> &str {
        self.ws();
        let start = self.i;
        while self.s.get(self.i).is_some_and(u8::is_ascii_alphanumeric) {
            self.i += 1;
        }
        std::str::from_utf8(&self.s[start..self.i]).unwrap_or("")
    }

    fn shape(&mut self) -> Result<Vec<u64>> {
        if !self.eat(b'(') {
            bail!("header: 'shape' must be a tuple");
        }
        let mut dims = Vec::new();
        loop {
            if self.eat(b')') {
                return Ok(dims);
            }
            if dims.len() >= 32 {
                bail!("header: more than 32 dimensions");
            }
            let w = self.word();
            let d: u64 = w.trim_end_matches('L').parse().map_err(|_| {
                anyhow::anyhow!("header: shape entry {:?} is not a size", excerpt(w))
            })?;
            dims.push(d);
            if self.eat(b',') {
                continue;
            }
            if self.eat(b')') {
                return Ok(dims);
            }
            bail!("header: expected `,` or `)` in the shape");
        }
    }
}

fn parse_dict(text: &str) -> Result<(String, bool, Vec<u64>)> {
    let mut p = Dict {
        s: text.as_bytes(),
        i: 0,
    };
    if !p.eat(b'{') {
        bail!("header: expected a dict `{{...}}`");
    }
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        if !p.eat(b':') {
            bail!("header: expected `:` after {:?}", excerpt(&key));
        }
        match key.as_str() {
            "descr" => descr = Some(p.string()?),
            "fortran_order" => {
                fortran = Some(match p.word() {
                    "True" => true,
                    "False" => false,
                    w => bail!("header: fortran_order {:?} is not True/False", excerpt(w)),
                })
            }
            "shape" => shape = Some(p.shape()?),
            other => bail!("header: unknown key {:?}", excerpt(other)),
        }
        if !p.eat(b',') {
            if p.eat(b'}') {
                break;
            }
            bail!("header: expected `,` or `}}` at byte {}", p.i);
        }
    }
    Ok((
        descr.context("header: no 'descr'")?,
        fortran.context("header: no 'fortran_order'")?,
        shape.context("header: no 'shape'")?,
    ))
}

/// Reads an `.npy` stream into columns (rows = samples). `file_len` (when known) is checked
/// against the shape before any column is allocated.
pub fn read_columns<R: Read>(mut r: R, file_len: Option<u64>) -> Result<Vec<Vec<f64>>> {
    // The header: the fixed prefix, then the announced dict.
    let mut head = vec![0u8; 12];
    r.read_exact(&mut head[..10])
        .context("truncated: no .npy header")?;
    if head.starts_with(b"\x93NUMPY") && head[6] >= 2 {
        r.read_exact(&mut head[10..12])
            .context("truncated .npy header")?;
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
        bail!("header length {len} bytes exceeds {MAX_HEADER_BYTES}");
    }
    let prefix = head.len();
    head.resize(prefix + len, 0);
    r.read_exact(&mut head[prefix..])
        .context("truncated .npy header")?;
    let h = parse_header(&head, file_len)?;
    let (rows, cols) = h.table_shape()?;
    let mut columns: Vec<Vec<f64>> = Vec::new();
    columns
        .try_reserve_exact(cols)
        .context("out of memory for the columns")?;
    for _ in 0..cols {
        let mut c = Vec::new();
        c.try_reserve_exact(rows).with_context(|| {
            format!("cannot allocate {rows} samples per channel (out of memory)")
        })?;
        columns.push(c);
    }
    let size = h.elem.size();
    let mut buf = vec![0u8; 1 << 16];
    let mut index: u64 = 0;
    let mut carry = 0usize;
    while index < h.count {
        let want = (h.data_bytes - index * size as u64).min((buf.len() - carry) as u64) as usize;
        let got = r.read(&mut buf[carry..carry + want])?;
        if got == 0 {
            bail!(
                "truncated data: {index} of {} values present (shape {})",
                h.count,
                show_shape(&h.shape)
            );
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
        if r.read(&mut extra)? != 0 {
            bail!("data continue past the shape {}", show_shape(&h.shape));
        }
    }
    Ok(columns)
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

/// The tests' `.npy` builder, shared with the integration tests.
#[cfg(test)]
#[path = "../tests/common/npy.rs"]
mod npy_test_file;

#[cfg(test)]
mod tests {
    use super::*;

    use super::npy_test_file::npy_v1 as npy;

    fn read(bytes: &[u8]) -> Result<Vec<Vec<f64>>> {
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
            let e = format!("{:#}", read(&b).unwrap_err());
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
    fn npyz_output_is_read_identically() {
        let t = crate::io::Table {
            names: vec!["a".into(), "b".into()],
            columns: vec![vec![1.0, -2.5, 1e-300], vec![0.1, 0.2, f64::MAX]],
        };
        let bytes = crate::io::npy_bytes(&t).unwrap();
        assert_eq!(read(&bytes).unwrap(), t.columns);
    }
}
