//! The CSV signal reader: a table of equally long columns, or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = bearing_io::read_csv(data) {
        let rows = t.rows();
        assert!(t.columns.iter().all(|c| c.len() == rows));
    }
});
