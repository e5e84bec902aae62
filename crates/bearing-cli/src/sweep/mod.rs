//! `bearing sweep`: a parameter grid over a base scenario, run in parallel, resumable and
//! shardable; `bearing sweep merge` joins shard tables. The command line's part is its
//! arguments, the output directory's choice, the worker pool and the progress bar; the run in
//! the directory is bearing-sweep's ([`bearing_sweep::directory`], [`bearing_sweep::store`],
//! [`bearing_sweep::claim`], [`bearing_sweep::shard`], [`bearing_sweep::merge`]).
//!
//! Layout of an output directory `OUT`:
//!
//! * `OUT/cases/case-NNNNNN.ron`: one file per finished case (written atomically): the digest of
//!   the case's definition, its parameters, its row of the results table and a digest of all of
//!   these (`check`). A case file *verifies* when it parses, its definition digest and parameters
//!   are those of this sweep's case, its row has the table's number of fields and starts with the
//!   case id and parameters, and `check` matches its content. A rerun skips every case whose file
//!   verifies; a case file that does not (edited, damaged, or left by another definition) is
//!   recomputed and replaced, with a warning. The table is built only from case files that
//!   verify.
//! * `OUT/sweep-claim.ron`, `OUT/.bearing-sweep.lock`, `OUT/.bearing-lock.shard-K-of-N`: the
//!   directory's owner and the OS locks ([`bearing_sweep::claim`]): a second process of the same shard, or a
//!   different sweep while one runs, is refused with the holder's pid and host.
//! * `OUT/signals/case-NNNNNN.npy`: the case's signal, on request (written before the case file).
//! * `OUT/records/case-NNNNNN.npy` with `records: true` in SWEEP.ron: the case's measured record
//!   in g (bearing-sweep's `records` module; written before the case file, and, like a signal, a
//!   verified case whose record is missing or unreadable is run again, a finished one is never
//!   rewritten). After the table, `OUT/records/manifest.ron` (unsharded) or
//!   `OUT/records/manifest.shard-K-of-N.ron` (shard K of N; `merge` joins them into
//!   `records/manifest.ron` beside the merged table): one entry per case in case order, with
//!   the truth of each record, the set `cargo xtask diagnose-benchmark --dir OUT/records`
//!   scores.
//! * `OUT/results.csv` (+ `results.meta.ron`) for an unsharded run, or
//!   `OUT/results.shard-K-of-N.csv` (+ `.meta.ron`) for shard K of N: the table assembled from the
//!   case files in case order, written atomically at the end. The sidecar holds the digest of the
//!   table's text (`table_digest`), which `merge` verifies. The digests are FNV-1a: they detect
//!   accidental edits and mix-ups, they do not authenticate.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};

use crate::cli::{MergeArgs, SweepAction, SweepArgs};
use crate::io;
pub use bearing_diagnosis::measure::context_without;
use bearing_sweep::directory::{run_in_directory, DirectoryOptions, DirectoryRunner, Progress};
use bearing_sweep::shard::{manifest_name, Shard};
use bearing_sweep::store::records_dir;
pub use bearing_sweep::{digest, Case, CaseRunner, Grid, SweepFile, MAX_CASES};

/// Runs `bearing sweep` or `bearing sweep merge`.
pub fn run(args: &SweepArgs, quiet: bool) -> Result<()> {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return merge(m);
    }
    let Some(sweep_path) = &args.sweep else {
        bail!("give a sweep file: bearing sweep SWEEP.ron -o OUT");
    };
    let file = SweepFile::load(sweep_path)?;
    let out_dir = output_dir(args, &file, sweep_path)?;
    bearing_sweep::claim::check_output_dir(&out_dir, args.force)?;
    let shard = resolve_shard(args.shard.as_deref())?;
    let table_path = out_dir.join(format!("{}.csv", shard.table_stem()));
    crate::atomic::refuse_overwriting_inputs(
        &[
            io::meta_path(&table_path),
            table_path,
            out_dir.join("sweep-claim.ron"),
            records_dir(&out_dir).join(manifest_name(&shard.table_stem())),
        ],
        std::slice::from_ref(sweep_path),
    )?;
    let runner = DirectoryRunner::new(&file, args.save_signals)?;
    let grid = Grid::build(&file, sweep_path.parent().unwrap_or_else(|| Path::new(".")))?;
    let cases = grid.cases(&runner)?;
    if runner.writes_records() {
        bearing_sweep::records::check(&cases)?;
    }
    let mine = cases.iter().filter(|c| shard.owns(c.id)).count();
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(j) = args.jobs {
            b = b.num_threads(capped_jobs(j, mine)?);
        }
        b.build().context("cannot start the worker threads")?
    };
    let bar = Bar::new(!(quiet || args.budget.no_progress));
    let options = DirectoryOptions {
        limits: args.budget.limits(),
        spelling: crate::plan::CLI,
        progress: &bar,
    };
    let started = Instant::now();
    let done =
        pool.install(|| run_in_directory(&runner, &grid, &cases, &out_dir, shard, &options))?;
    eprintln!(
        "sweep: {} case(s) in this shard ({} run, {} already done) in {:.2} s -> {}",
        done.cases,
        done.ran,
        done.already_done,
        started.elapsed().as_secs_f64(),
        done.table.display()
    );
    Ok(())
}

/// `--shard K/N`, else the shard of a Slurm array task (SLURM_ARRAY_TASK_*, rules in
/// [`bearing_sweep::shard`]), else 0/1.
fn resolve_shard(arg: Option<&str>) -> Result<Shard> {
    if let Some(s) = arg {
        return Shard::parse(s).with_context(|| format!("invalid --shard {s:?}"));
    }
    let env = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
    if let Some(shard) = Shard::from_slurm_env(env)? {
        tracing::info!(shard.index, shard.count, "shard from SLURM_ARRAY_TASK_*");
        return Ok(shard);
    }
    Ok(Shard::WHOLE)
}

/// Runs `bearing sweep merge`.
fn merge(args: &MergeArgs) -> Result<()> {
    let merged = bearing_sweep::merge::merge(&args.inputs, args.output.as_deref())?;
    eprintln!(
        "merge: {} table(s), {} cases -> {}",
        merged.tables,
        merged.n_cases,
        merged.target.display()
    );
    Ok(())
}

/// The sweep's progress bar (hidden when progress is off or nothing runs).
struct Bar {
    shown: bool,
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl Bar {
    fn new(shown: bool) -> Self {
        Self {
            shown,
            bar: std::sync::OnceLock::new(),
        }
    }
}

impl Progress for Bar {
    fn start(&self, cases: usize) {
        if !self.shown || cases == 0 {
            return;
        }
        let pb = crate::output::progress_bar(
            cases as u64,
            "{spinner} sweep [{bar:40}] {pos}/{len} cases, {elapsed} elapsed, eta {eta}",
        );
        let _ = self.bar.set(pb);
    }

    fn case_done(&self) {
        if let Some(b) = self.bar.get() {
            b.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}

/// The output directory: `-o`, else the sweep file's `output`, which must stay below the sweep
/// file's directory (a relative path without `..`; a path elsewhere must be given with `-o`).
fn output_dir(args: &SweepArgs, file: &SweepFile, sweep_path: &Path) -> Result<PathBuf> {
    use std::path::Component;
    let o = match (&args.output, &file.output) {
        (Some(o), _) => return Ok(o.clone()),
        (None, Some(o)) => o,
        (None, None) => bail!(
            "no output directory: give -o DIR or `output: \"DIR\"` in {}",
            sweep_path.display()
        ),
    };
    let below =
        !o.as_os_str().is_empty() && o.components().all(|c| matches!(c, Component::Normal(_)));
    if !below {
        bail!(
            "{}: `output: {:?}` must name a directory below the sweep file's directory (a \
             relative path without `..` or `.`); give any other directory with -o",
            sweep_path.display(),
            io::excerpt(&o.display().to_string())
        );
    }
    Ok(sweep_path
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join(o))
}

/// Largest number of worker threads per core (`--jobs` is capped there: more threads than
/// that only add switching, the work is CPU-bound).
pub const MAX_JOBS_PER_CORE: usize = 4;

/// `--jobs j` for `cases` cases: at least 1, at most the number of cases and
/// [`MAX_JOBS_PER_CORE`] per core (a note says when it is capped).
fn capped_jobs(j: usize, cases: usize) -> Result<usize> {
    if j == 0 {
        bail!("--jobs must be at least 1");
    }
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let cap = cases.max(1).min(MAX_JOBS_PER_CORE * cores);
    if j > cap {
        tracing::info!(
            "--jobs {j} capped at {cap} ({cases} case(s) to run, {cores} core(s), at most \
             {MAX_JOBS_PER_CORE} threads per core)"
        );
    }
    Ok(j.min(cap))
}
