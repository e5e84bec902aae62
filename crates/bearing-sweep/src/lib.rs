//! Parameter sweeps of the simulator: a grid of scenarios, each simulated and measured, as one
//! table — the library part of `bearing sweep` and of Python's `bearing_dynamics.sweep()`.
//!
//! # Guide
//!
//! * [`SweepFile`] ([`definition`]): the SWEEP.ron format — a base scenario, grid axes (explicit
//!   values, `linspace`, `logspace`) that set scenario fields by dotted path, and the per-case
//!   analysis ([`AnalysisSpec`]).
//! * [`Grid`] ([`grid`]): the axes checked on the base scenario, expanded into validated
//!   [`Case`]s in grid order (first axis slowest), each with a digest of everything that
//!   determines its row. The scenario is edited through a [`node::Node`] tree, which keeps the
//!   enum-variant names serde's own value types forget.
//! * [`SimAnalysis`] ([`case`]): one case — simulate, then statistics, the lines and the
//!   sideband families of one channel by bearing-diagnosis's
//!   [`measure`](bearing_diagnosis::measure) chain — as typed [`Value`]s.
//! * [`run`] ([`table`]): every case in parallel, collected in case order into a
//!   [`SweepTable`] (the same for any number of threads), whose [`SweepTable::to_csv`] is the
//!   text `bearing sweep` writes to `results.csv`.
//! * [`records`]: with `records: true` in SWEEP.ron, each case's measured record
//!   ([`simulate_measured`](bearing_dynamics::simulate_measured), in g) as
//!   `DIR/case-NNNNNN.npy`, and `DIR/manifest.ron` with the truth of every record (fault type,
//!   defect size, SNR, speed profile, slip, seed) in the format of the measured sets — a
//!   labelled set `cargo xtask diagnose-benchmark --dir DIR` scores. `bearing sweep` writes it
//!   to `OUT/records/` (shards write their records, `bearing sweep merge` the manifest);
//!   [`run_with`] to [`RunOptions::records`].
//! * [`SweepError`] ([`error`]): every message names the field, parameter or case at fault;
//!   [`SweepError::is_input`] tells the input's fault from a failed computation.
//!
//! * [`run_in_directory`] ([`directory`]): a sweep run in an output directory, resumable and
//!   shardable — one case file per finished case ([`store`]: verified by digests, so a rerun
//!   skips what is done and recomputes what was edited or left by another definition), the
//!   directory claimed and the shard locked by OS locks ([`claim`]), the shard's table and
//!   sidecar written atomically at the end, saved signals and records beside it.
//! * [`Shard`] ([`shard`]): K of N from `K/N` or a Slurm job array's `SLURM_ARRAY_TASK_*`
//!   variables; [`merge::merge`] joins the shards' tables (and records manifests) into the
//!   table an unsharded run writes, byte for byte.
//!
//! What the command line adds — its arguments, the worker pool, the progress bar — lives in
//! bearing-cli's `sweep` module. This crate used to be the `sweep` module of
//! bearing-validation, which re-exports it for one release.
//!
//! # Examples
//!
//! A definition parsed and its grid expanded (nothing is simulated): two axes of 2 and 3 values
//! give 6 cases, first axis slowest.
//!
//! ```
//! use bearing_sweep::{Grid, SimAnalysis, SweepFile};
//! let def = SweepFile::from_ron_str(r#"(
//!     base: Inline(name: "x", faults: [CageFriction(balls: [2, 4])], transient_s: 0.002,
//!                  duration_s: 0.01, output_rate_hz: 20000.0),
//!     grid: [
//!         (name: "xi", path: "faults.0.stiffness_change", values: [-0.1, 0.1]),
//!         (name: "dur", path: "duration_s", values: [0.01, 0.02, 0.03]),
//!     ],
//! )"#)?;
//! let grid = Grid::build(&def, std::path::Path::new("."))?;
//! assert_eq!(grid.n_cases(), Some(6));
//! let cases = grid.cases(&SimAnalysis::new(&def.analysis)?)?;
//! assert_eq!(cases.len(), 6);
//! assert_eq!(cases[1].params, ["-0.1", "0.02"]);
//! assert_eq!(cases[3].params, ["0.1", "0.01"]);
//! # Ok::<(), bearing_sweep::SweepError>(())
//! ```
//!
//! A sweep run: every case simulated and measured, as one table.
//!
//! ```
//! use bearing_sweep::{self as sweep, Column, SweepFile};
//! let def = SweepFile::from_ron_str(r#"(
//!     base: Inline(name: "x", faults: [CageFriction(balls: [2, 4])], transient_s: 0.002,
//!                  duration_s: 0.01, output_rate_hz: 20000.0),
//!     grid: [(name: "xi", path: "faults.0.stiffness_change", values: [-0.1, 0.1])],
//! )"#)?;
//! let table = sweep::run(&def, std::path::Path::new("."), Some(1))?;
//! assert_eq!(table.cases, vec![0, 1]);
//! let Some(Column::Numbers(rms)) = table.column("rms") else { panic!() };
//! assert!(rms.iter().all(|r| r.is_finite() && *r > 0.0));
//! assert!(table.to_csv().starts_with("case,xi,rms,peak,kurtosis,"));
//! # Ok::<(), bearing_sweep::SweepError>(())
//! ```
#![warn(missing_docs)]

pub mod case;
pub mod claim;
pub mod definition;
pub mod directory;
pub mod error;
pub mod grid;
pub mod merge;
pub mod node;
pub mod records;
pub mod shard;
pub mod store;
pub mod table;

pub use case::{CaseOutput, SimAnalysis, Value};
pub use definition::{AnalysisSpec, Base, Param, Spacing, SweepFile, MAX_CASES, MAX_TEXT_BYTES};
pub use directory::{run_in_directory, DirectoryOptions, DirectoryRun, DirectoryRunner};
pub use error::{CaseCause, DefinitionError, DirectoryError, MergeError, Result, SweepError};
pub use grid::{Case, CaseRunner, Grid};
pub use shard::{Shard, ShardError};
pub use table::{check_limits, run, run_with, Column, RunOptions, SweepTable};

/// FNV-1a, 64 bit, as 16 hex digits: a stable digest (not cryptographic) of a case definition.
pub fn digest(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.as_bytes().iter().chain(std::iter::once(&0xffu8)) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The example of the crate's README.md, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digest_is_stable_and_separates_parts() {
        assert_eq!(digest(&["a", "b"]), digest(&["a", "b"]));
        assert_ne!(digest(&["ab", ""]), digest(&["a", "b"]));
        // FNV-1a of the empty input is the offset basis xor 0xff times the prime.
        assert_eq!(digest(&[]), "cbf29ce484222325");
    }
}
