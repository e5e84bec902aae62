//! The `.npy` header parser and chunked reader, with and without the file length.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = bearing_io::read_columns(data, Some(data.len() as u64)) {
        let values: usize = t.iter().map(Vec::len).sum();
        assert!(values <= data.len());
    }
    let _ = bearing_io::read_columns(data, None);
});
