//! Sweep definitions: parsing, grid checks and (for small grids) the expansion into validated
//! cases. A `File(...)` base is read from disk (bounded); the fuzzer's inputs are inline.
#![no_main]
use bearing_cli::sweep::{Grid, SimRunner, SweepFile};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(file) = SweepFile::from_ron_str(&text) else {
        return;
    };
    let Ok(grid) = Grid::build(&file, std::path::Path::new("corpus")) else {
        return;
    };
    let n = grid.n_cases().expect("a built grid has a countable size");
    assert!(n <= bearing_cli::sweep::MAX_CASES);
    if n <= 64 {
        if let Ok(runner) = SimRunner::new(&file, false) {
            if let Ok(cases) = grid.cases(&runner) {
                assert_eq!(cases.len(), n);
            }
        }
    }
});
