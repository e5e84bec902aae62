//! The test kit of the workspace (not published): the helpers every test crate needs, written
//! once.
//!
//! * Where things are: [`workspace_root`], [`fixtures_dir`], [`excerpts_dir`] (the CWRU
//!   excerpts committed in `fixtures/recordings/`), and [`shared_recordings`], the tests' one
//!   lookup of the measured recordings in `../shared` (through `bearing_io::data_dir`: it honours
//!   `BEARING_RECORDINGS_DIR` and `BEARING_NO_SHARED`, and prints a note when the data are
//!   absent so a skipped check is visible).
//! * Numbers: [`rel`], the relative error.
//! * Text: [`read`], a file's text or a panic naming it.
//! * Allocation-free proofs: [`counting_alloc`] — declare its [`counting_alloc::CountingAlloc`]
//!   as the `#[global_allocator]` of a test binary and measure with [`counting_alloc::count`].
//!
//! # Example
//!
//! ```
//! assert!(bearing_testkit::excerpts_dir().join("manifest.ron").is_file());
//! assert!((bearing_testkit::rel(1.01, 1.0) - 0.01).abs() < 1e-12);
//! ```

pub mod counting_alloc;

use std::path::{Path, PathBuf};

/// The workspace's root directory.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `fixtures/` of the workspace.
pub fn fixtures_dir() -> PathBuf {
    workspace_root().join("fixtures")
}

/// The CWRU excerpts committed in `fixtures/recordings/` (see its PROVENANCE.md).
pub fn excerpts_dir() -> PathBuf {
    fixtures_dir().join("recordings")
}

/// The full measured recordings (`../shared/data/bearing-recordings` or
/// `$BEARING_RECORDINGS_DIR`), or `None` with a note on stderr naming `what` is skipped and why.
pub fn shared_recordings(what: &str) -> Option<PathBuf> {
    match bearing_io::data_dir::default_recordings_dir(&workspace_root()) {
        bearing_io::data_dir::DataDir::Found(p) => Some(p),
        bearing_io::data_dir::DataDir::Absent(why) => {
            eprintln!("{why}: {what} skipped");
            None
        }
    }
}

/// The relative error |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The text of `p`; panics naming the file when it cannot be read.
pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Deterministic uniform deviates in [−0.5, 0.5) for test signals: Knuth's MMIX linear
/// congruential step on `seed`, its top 53 bits as the fraction (the same numbers on any
/// machine and in any test order).
pub fn lcg_uniform(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}
