//! The `.npy` header parser and chunked reader, with and without the file length.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = bearing_cli::io::read_npy(data, Some(data.len() as u64)) {
        let values: usize = t.columns.iter().map(Vec::len).sum();
        assert!(values <= data.len());
    }
    let _ = bearing_cli::io::read_npy(data, None);
});
