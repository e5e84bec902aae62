//! The tests' builder of hand-made `.npy` files: any header text, valid or not, in a version
//! 1.0 file (owned by bearing-io, [`bearing_io::npy::npy_v1_with_header`]).

/// A version 1.0 `.npy` file with the header `dict`, then `data`.
pub fn npy_v1(dict: &str, data: &[u8]) -> Vec<u8> {
    bearing_io::npy::npy_v1_with_header(dict, data)
}
