//! The measured-data manifest reader (`bearing_datasets::manifest`): any text is a list of
//! checked entries or a typed error; a checked entry has a machine with fault families. Input
//! starting with the `.npy` magic goes to the record reader instead, against a few sample counts.
#![no_main]
use bearing_datasets::manifest::{parse_manifest, read_record_npy};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.starts_with(b"\x93NUMPY") {
        let len = data.len() as u64;
        let guess = data.len().saturating_sub(64) / 8;
        for samples in [1, 3, guess, usize::MAX] {
            if let Ok(x) = read_record_npy(data, Some(len), samples) {
                assert_eq!(x.len(), samples);
            }
            let _ = read_record_npy(data, None, samples);
        }
        return;
    }
    let text = String::from_utf8_lossy(data);
    let path = std::path::Path::new("manifest.ron");
    if let Ok(entries) = parse_manifest(&text, path) {
        for e in &entries {
            let machine = bearing_datasets::benchmark::machine_of(e)
                .expect("a checked entry has a valid geometry");
            let _ = machine.fault_families();
        }
    }
});
