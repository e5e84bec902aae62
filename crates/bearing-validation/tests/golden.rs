//! Golden-spectrum regression tests (quick configuration).
//!
//! * `quick_experiments_match_goldens`: runs the quick experiments and compares them with
//!   `fixtures/golden/*.ron` (tolerances in the files: 1e-6 relative). All of them by default
//!   (~20 s in the dev profile on 2 cores); `BEARING_GOLDEN_SUBSET=1` checks only the four with
//!   the shortest run time.
//! * `check_fails_when_the_mass_changes`: the same comparison with the outer-race mass + 1 % must
//!   report differences, so the goldens do catch a model change.

use bearing_validation::experiments::select;
use bearing_validation::runner::{self, Progress};
use bearing_validation::{Config, Profile};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Experiments checked with `BEARING_GOLDEN_SUBSET=1`: one simulation each (or none).
const SUBSET: [&str; 4] = ["table2", "fig06_07", "fig08_09", "fig10_11"];

fn ids() -> Vec<String> {
    if std::env::var_os("BEARING_GOLDEN_SUBSET").is_some_and(|v| v != "0") {
        return SUBSET.iter().map(|s| s.to_string()).collect();
    }
    let cfg = Config::new(Profile::Quick, &root());
    if let Err(why) = cfg.recordings_dir.found() {
        eprintln!("recordings absent ({why}): the experiments that use them are not checked");
    }
    let have_records = cfg.recordings_dir.path().is_some();
    bearing_validation::experiments::registry()
        .into_iter()
        .filter(|e| have_records || !e.uses_recordings())
        .map(|e| e.id().to_string())
        .collect()
}

#[test]
fn quick_experiments_match_goldens() {
    let cfg = Config::new(Profile::Quick, &root());
    let exps = select(&ids()).unwrap();
    let summary = runner::run(&cfg, &exps, &|_: Progress| {});
    let rep = runner::check(&summary, &cfg.fixtures_dir.join("golden"));
    assert!(
        rep.ok(),
        "golden check failed:\n{}\n{}",
        rep.mismatches.join("\n"),
        rep.missing.join("\n")
    );
    assert_eq!(rep.matching.len(), exps.len());
}

#[test]
fn check_fails_when_the_mass_changes() {
    let mut cfg = Config::new(Profile::Quick, &root());
    cfg.mass_factor = 1.01;
    let exps = select(&["fig06_07".to_string()]).unwrap();
    let summary = runner::run(&cfg, &exps, &|_: Progress| {});
    let rep = runner::check(&summary, &cfg.fixtures_dir.join("golden"));
    assert!(!rep.ok(), "a 1 % mass change went unnoticed");
    assert_eq!(rep.mismatches.len(), 1);
    let diff = &rep.mismatches[0];
    // The diff is readable: names the experiment and the quantity, golden and new values.
    assert!(diff.contains("golden mismatch in `fig06_07`"), "{diff}");
    assert!(
        diff.contains("spectra[\"healthy\"].lines[\"f_c\"].amplitude"),
        "{diff}"
    );
    assert!(diff.contains("golden ") && diff.contains("now "), "{diff}");
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let cfg = Config::new(Profile::Quick, &root());
    let exps = select(&["fig06_07".to_string()]).unwrap();
    let many = runner::run(&cfg, &exps, &|_: Progress| {});
    let one_cfg = Config::new(Profile::Quick, &root());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let one = pool.install(|| runner::run(&one_cfg, &exps, &|_: Progress| {}));
    let a = &many.runs[0].result.as_ref().unwrap().golden;
    let b = &one.runs[0].result.as_ref().unwrap().golden;
    assert_eq!(a, b, "results differ between thread counts");
}
