//! The `.meta.ron` sidecar reader and its check against a signal: a sidecar, or an error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.meta.ron");
    if let Ok(s) = bearing_io::Sidecar::from_ron_str(text, path) {
        assert!(s.sample_rate_hz.is_finite() && s.sample_rate_hz > 0.0);
        let table = bearing_io::Table {
            names: vec!["a".into()],
            columns: vec![vec![0.0; 4]],
        };
        let _ = s.check_matches(&table, path);
    }
});
