//! `bearing sweep`: a parameter grid over a base scenario, run in parallel, resumable and
//! shardable; `bearing sweep merge` joins shard tables.
//!
//! Layout of an output directory `OUT`:
//!
//! * `OUT/cases/case-NNNNNN.ron`: one file per finished case (written atomically): its digest,
//!   parameters and its row of the results table. A rerun skips every case whose file exists and
//!   whose digest matches.
//! * `OUT/signals/case-NNNNNN.npy`: the case's signal, on request (written before the case file).
//! * `OUT/results.csv` (+ `results.meta.ron`) for an unsharded run, or
//!   `OUT/results.shard-K-of-N.csv` (+ `.meta.ron`) for shard K of N: the table assembled from the
//!   case files in case order, written atomically at the end.

mod grid;
mod merge;
mod runner;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cli::{SweepAction, SweepArgs};
use crate::io;
pub use grid::{Case, Grid, SweepFile};
pub use runner::estimator_name as runner_estimator_name;
pub use runner::{context_without, CaseRunner};

/// Runs `bearing sweep` or `bearing sweep merge`.
pub fn run(args: &SweepArgs, quiet: bool) -> Result<()> {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return merge::run(m);
    }
    let Some(sweep_path) = &args.sweep else {
        bail!("give a sweep file: bearing sweep SWEEP.ron -o OUT");
    };
    let file = SweepFile::load(sweep_path)?;
    let out_dir = match (&args.output, &file.output) {
        (Some(o), _) => o.clone(),
        (None, Some(o)) => sweep_path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(o),
        (None, None) => bail!(
            "no output directory: give -o DIR or `output: \"DIR\"` in {}",
            sweep_path.display()
        ),
    };
    let shard = Shard::resolve(args.shard.as_deref())?;
    let runner = runner::SimRunner::new(&file, args.save_signals || file.save_signals)?;
    let grid = Grid::build(&file, sweep_path)?;
    let cases = grid.cases(&runner)?;
    let progress = !(quiet || args.no_progress);
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(j) = args.jobs {
            if j == 0 {
                bail!("--jobs must be at least 1");
            }
            b = b.num_threads(j);
        }
        b.build().context("cannot start the worker threads")?
    };
    pool.install(|| execute(&runner, &grid, &cases, &out_dir, shard, progress))
}

/// Which part of the grid this process runs: cases i with i % count == index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// `--shard K/N`, else SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN over
    /// SLURM_ARRAY_TASK_COUNT, else 0/1.
    pub fn resolve(arg: Option<&str>) -> Result<Shard> {
        if let Some(s) = arg {
            return Self::parse(s).with_context(|| format!("invalid --shard {s:?}"));
        }
        let env = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        if let Some(id) = env("SLURM_ARRAY_TASK_ID") {
            let num = |k: &str, v: &str| -> Result<usize> {
                v.trim()
                    .parse::<usize>()
                    .with_context(|| format!("{k}={v:?} is not a non-negative integer"))
            };
            let id = num("SLURM_ARRAY_TASK_ID", &id)?;
            let min = match env("SLURM_ARRAY_TASK_MIN") {
                Some(v) => num("SLURM_ARRAY_TASK_MIN", &v)?,
                None => 0,
            };
            let count = match (env("SLURM_ARRAY_TASK_COUNT"), env("SLURM_ARRAY_TASK_MAX")) {
                (Some(c), _) => num("SLURM_ARRAY_TASK_COUNT", &c)?,
                (None, Some(max)) => num("SLURM_ARRAY_TASK_MAX", &max)? + 1 - min,
                (None, None) => bail!(
                    "SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor \
                     SLURM_ARRAY_TASK_MAX is; pass --shard K/N"
                ),
            };
            let index = id.checked_sub(min).with_context(|| {
                format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
            })?;
            let shard = Shard { index, count };
            shard.check().context(
                "from the SLURM_ARRAY_TASK_* variables (the array must be contiguous, step 1)",
            )?;
            tracing::info!(index, count, "shard from SLURM_ARRAY_TASK_*");
            return Ok(shard);
        }
        Ok(Shard { index: 0, count: 1 })
    }

    fn parse(s: &str) -> Result<Shard> {
        let (k, n) = s
            .split_once('/')
            .context("expected K/N, e.g. 0/4 (K is 0-based)")?;
        let index: usize = k
            .trim()
            .parse()
            .context("K is not a non-negative integer")?;
        let count: usize = n.trim().parse().context("N is not a positive integer")?;
        let shard = Shard { index, count };
        shard.check()?;
        Ok(shard)
    }

    fn check(&self) -> Result<()> {
        if self.count == 0 {
            bail!("the number of shards N must be at least 1");
        }
        if self.index >= self.count {
            bail!(
                "shard index K = {} must be below N = {} (K is 0-based)",
                self.index,
                self.count
            );
        }
        Ok(())
    }

    /// Does this shard run case `id`?
    pub fn owns(&self, id: usize) -> bool {
        id % self.count == self.index
    }

    /// File stem of this shard's table: `results` or `results.shard-K-of-N`.
    pub fn table_stem(&self) -> String {
        if self.count == 1 {
            "results".to_owned()
        } else {
            format!("results.shard-{}-of-{}", self.index, self.count)
        }
    }
}

/// One finished case as stored in `OUT/cases/case-NNNNNN.ron`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    /// Case id (grid order, 0-based).
    pub case: usize,
    /// Digest of the case's full definition (scenario text, analysis, table header, version).
    pub digest: String,
    /// Parameter values, as in the table.
    pub params: Vec<String>,
    /// The case's row of the results table, without the line end.
    pub row: String,
    /// Wall time of the case, s (not part of the table).
    pub seconds: f64,
}

/// The sidecar of a results table: what merge needs to check shards against each other.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableMeta {
    /// Number of cases in the whole grid.
    pub n_cases: usize,
    /// Shard index K (0-based).
    pub shard: usize,
    /// Number of shards N.
    pub shards: usize,
    /// Digest of the whole sweep (all case digests in order).
    pub sweep_digest: String,
    /// Case ids in this table.
    pub cases: Vec<usize>,
    /// The table header.
    pub header: String,
}

fn case_file(out: &Path, id: usize) -> PathBuf {
    out.join("cases").join(format!("case-{id:06}.ron"))
}

/// Path of a case's saved signal.
pub fn signal_file(out: &Path, id: usize) -> PathBuf {
    out.join("signals").join(format!("case-{id:06}.npy"))
}

/// Reads a finished case; `Ok(None)` if it does not exist.
fn read_case(path: &Path) -> Result<Option<CaseRecord>> {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            let rec: CaseRecord = ron::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
                .context("a case file is damaged (delete it to rerun that case)")?;
            Ok(Some(rec))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
}

fn execute(
    runner: &runner::SimRunner,
    grid: &Grid,
    cases: &[Case],
    out: &Path,
    shard: Shard,
    progress: bool,
) -> Result<()> {
    let started = Instant::now();
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create {}", out.join("cases").display()))?;
    if runner.saves_signals() {
        std::fs::create_dir_all(out.join("signals"))
            .with_context(|| format!("cannot create {}", out.join("signals").display()))?;
    }
    let header = grid.header(runner);
    let mine: Vec<&Case> = cases.iter().filter(|c| shard.owns(c.id)).collect();
    // Which cases are done already?
    let mut pending = Vec::new();
    for c in &mine {
        match read_case(&case_file(out, c.id))? {
            Some(rec) if rec.digest == c.digest && rec.case == c.id => {}
            Some(_) => bail!(
                "{} was written by a different sweep definition (scenario, grid, analysis or \
                 version changed); use a new output directory or delete {}",
                case_file(out, c.id).display(),
                out.join("cases").display()
            ),
            None => pending.push(*c),
        }
    }
    let skipped = mine.len() - pending.len();
    tracing::info!(
        total = cases.len(),
        shard = %format!("{}/{}", shard.index, shard.count),
        to_run = pending.len(),
        already_done = skipped,
        "sweep"
    );
    let bar = if progress && !pending.is_empty() {
        let pb = indicatif::ProgressBar::new(pending.len() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} sweep [{bar:40}] {pos}/{len} cases, {elapsed} elapsed, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let failures: Vec<(usize, anyhow::Error)> = pending
        .par_iter()
        .filter_map(|c| {
            let r = run_case(runner, c, out);
            bar.inc(1);
            r.err().map(|e| (c.id, e))
        })
        .collect();
    bar.finish_and_clear();
    let bad = runner.failed_estimates();
    if bad > 0 {
        tracing::warn!(
            "{bad} case(s) have line or sideband estimates the record cannot separate (nan in \
             the table; -vv shows why): record longer (duration_s) or use a PeakSearch estimator"
        );
    }
    if !failures.is_empty() {
        let mut failures = failures;
        failures.sort_by_key(|(id, _)| *id);
        let n = failures.len();
        let list: Vec<String> = failures
            .iter()
            .take(5)
            .map(|(id, e)| format!("case {id}: {e:#}"))
            .collect();
        bail!(
            "{n} case(s) failed (the others are saved; rerun to retry): {}{}",
            list.join("; "),
            if n > 5 { "; ..." } else { "" }
        );
    }
    // Assemble this shard's table from the case files, in case order.
    let mut table = String::with_capacity(64 * (mine.len() + 1));
    table.push_str(&header);
    table.push('\n');
    for c in &mine {
        let rec = read_case(&case_file(out, c.id))?
            .with_context(|| format!("{} vanished", case_file(out, c.id).display()))?;
        table.push_str(&rec.row);
        table.push('\n');
    }
    let meta = TableMeta {
        n_cases: cases.len(),
        shard: shard.index,
        shards: shard.count,
        sweep_digest: grid.sweep_digest(cases),
        cases: mine.iter().map(|c| c.id).collect(),
        header: header.clone(),
    };
    write_table(out, &shard.table_stem(), &table, &meta)?;
    let table_path = out.join(format!("{}.csv", shard.table_stem()));
    eprintln!(
        "sweep: {} case(s) in this shard ({} run, {} already done) in {:.2} s -> {}",
        mine.len(),
        pending.len(),
        skipped,
        started.elapsed().as_secs_f64(),
        table_path.display()
    );
    Ok(())
}

/// Writes `OUT/STEM.csv` and `OUT/STEM.meta.ron` atomically.
pub fn write_table(out: &Path, stem: &str, table: &str, meta: &TableMeta) -> Result<()> {
    write_table_at(&out.join(format!("{stem}.csv")), table, meta)
}

/// Writes a table and its `.meta.ron` sidecar atomically.
pub fn write_table_at(path: &Path, table: &str, meta: &TableMeta) -> Result<()> {
    let meta_text = ron::ser::to_string_pretty(meta, ron::ser::PrettyConfig::default())
        .context("cannot encode the table metadata")?;
    let mut files = io::AtomicFiles::new();
    files.stage(path, table.as_bytes())?;
    files.stage(&io::meta_path(path), meta_text.as_bytes())?;
    files.commit()
}

fn run_case(runner: &runner::SimRunner, case: &Case, out: &Path) -> Result<()> {
    let t0 = Instant::now();
    let signal_path = runner.saves_signals().then(|| signal_file(out, case.id));
    let values = runner
        .run(case, signal_path.as_deref())
        .with_context(|| format!("parameters {}", case.describe()))?;
    let mut row = Vec::with_capacity(1 + case.params.len() + values.len());
    row.push(case.id.to_string());
    row.extend(case.params.iter().cloned());
    row.extend(values);
    let rec = CaseRecord {
        case: case.id,
        digest: case.digest.clone(),
        params: case.params.clone(),
        row: row.join(","),
        seconds: t0.elapsed().as_secs_f64(),
    };
    let text = ron::to_string(&rec).context("cannot encode the case record")?;
    io::write_atomic(&case_file(out, case.id), text.as_bytes())?;
    tracing::debug!(case = case.id, seconds = rec.seconds, "case done");
    Ok(())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parsing() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("x").is_err());
        let s = Shard { index: 1, count: 3 };
        let owned: Vec<usize> = (0..8).filter(|&i| s.owns(i)).collect();
        assert_eq!(owned, vec![1, 4, 7]);
    }

    #[test]
    fn digest_is_stable_and_separates_parts() {
        assert_eq!(digest(&["a", "b"]), digest(&["a", "b"]));
        assert_ne!(digest(&["ab", ""]), digest(&["a", "b"]));
        // FNV-1a of the empty input is the offset basis xor 0xff times the prime.
        assert_eq!(digest(&[]), "cbf29ce484222325");
    }
}
