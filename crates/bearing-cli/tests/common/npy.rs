//! The one builder of hand-made `.npy` files for the tests (the unit tests of `src/npy.rs`, the
//! proptest parsers in `fuzz_parsers.rs`, the end-to-end `hostile.rs`): any header text, valid or
//! not, in a version 1.0 file.

/// A version 1.0 `.npy` file: magic, the header `dict` padded with spaces and a newline so the
/// data starts on a 64-byte boundary (as numpy writes it), then `data`.
pub fn npy_v1(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_owned();
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}
