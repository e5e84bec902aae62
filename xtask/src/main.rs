//! `cargo xtask`: project automation (matklad's xtask convention).
//!
//! * `cargo xtask reproduce [--only <id>]... [--out DIR] [--quick] [--check]` regenerates the
//!   paper's tables and figures, checks its claims and writes `report.md` / `report.html`
//!   (default output `target/reproduce/`). `--check` compares the run with
//!   `fixtures/golden/*.ron` and exits non-zero with a readable diff when they differ (goldens
//!   are of the `--quick` configuration, so `--check` implies `--quick`).
//! * `cargo xtask bless [--only <id>]...` reruns the quick configuration and rewrites the goldens.
//! * `cargo xtask dist [--out DIR]` writes the shell completions and man pages of `bearing`
//!   (default `target/dist/`, see [`dist`]).
//!
//! Claims that do not hold are results, not failures: `reproduce` exits 0 when it ran. A claim
//! whose data is missing (no `../shared`, or `BEARING_NO_SHARED=1`) is counted as not evaluated,
//! with the reason; `--require-all` turns any claim not evaluated into exit code 3. Exit codes:
//! 1 an experiment failed, 2 the golden check failed, 3 `--require-all` not met.

mod dist;
mod runup;
mod synthetic;

use anyhow::{bail, Context, Result};
use bearing_validation::experiments::{experiment_ids, select};
use bearing_validation::report;
use bearing_validation::runner::{self, Progress};
use bearing_validation::{Config, Profile};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(name = "xtask", about = "bearing-dynamics project automation")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Reproduce the paper: tables, figures, claims, report.
    Reproduce(ReproduceArgs),
    /// Shell completions (bash, zsh, fish) and man pages of `bearing` into target/dist/.
    Dist {
        /// Output directory (default: <workspace>/target/dist).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Diagnose every record of the benchmark manifests; write the confusion table and evidence.
    DiagnoseBenchmark {
        /// Manifest directory (repeatable; default: ../shared/data/bearing-benchmark and
        /// ../shared/data/bearing-recordings).
        #[arg(long = "dir", value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output directory (default: <workspace>/target/diagnose-benchmark, or
        /// target/diagnose-benchmark-synthetic with --synthetic).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Score the diagnosis on simulated records with the truth attached instead (calibration
        /// on healthy records, detection power against SNR and defect size).
        #[arg(long)]
        synthetic: bool,
        /// Score the order-domain diagnosis on simulated run-ups (issue 25): with a tachometer,
        /// without one, and at constant speed, against the speed ratio.
        #[arg(long, conflicts_with_all = ["synthetic", "dirs"])]
        runup: bool,
        /// With --synthetic or --runup: the quick configuration (CI runs both).
        #[arg(long)]
        quick: bool,
        /// With --synthetic: exit with status 2 when the calibration on healthy simulated records
        /// does not hold or a wrong fault class is present at SNR >= 0 dB (CI's guard).
        #[arg(long, requires = "synthetic")]
        check: bool,
        /// With --synthetic: also write the set (records + manifest.ron) into DIR.
        #[arg(long, value_name = "DIR", requires = "synthetic")]
        write_set: Option<PathBuf>,
        /// Worker threads (default: the available parallelism).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Another band of the search may call a fault present where the
        /// kurtogram's band supports it (`bearing diagnose --band-support`, alias
        /// `--band-search`).
        #[arg(long, alias = "band-search")]
        band_support: bool,
        /// The kurtogram's band alone (`bearing diagnose --no-band-search`).
        #[arg(long, conflicts_with = "band_support")]
        no_band_search: bool,
        /// Also read the raw record's envelope coherence
        /// (`bearing diagnose --raw-envelope`).
        #[arg(long)]
        raw_envelope: bool,
        /// Measured records: give each record's speed as this factor times its manifest speed
        /// (0.975: a speed 2.5 % slow, as a nameplate speed may be).
        #[arg(long, value_name = "F", default_value_t = 1.0)]
        speed_factor: f64,
        /// Measured records: the speed's tolerance (`bearing diagnose --speed-tolerance`).
        #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
        speed_tolerance: f64,
    },
    /// Rewrite fixtures/golden/*.ron from a quick run.
    Bless {
        /// Bless only this experiment (repeatable).
        #[arg(long = "only", value_name = "ID")]
        only: Vec<String>,
        /// Worker threads.
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
    },
}

// The options of `cargo xtask reproduce`.
#[derive(clap::Args)]
struct ReproduceArgs {
    /// Run only this experiment (repeatable). Ids: see `--list`.
    #[arg(long = "only", value_name = "ID")]
    only: Vec<String>,
    /// Output directory (default: <workspace>/target/reproduce).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Short records (0.5 s): fast, sidebands not resolved (the estimators say so).
    #[arg(long)]
    quick: bool,
    /// Compare with fixtures/golden and fail on differences (implies --quick).
    #[arg(long)]
    check: bool,
    /// List experiment ids and exit.
    #[arg(long)]
    list: bool,
    /// Multiply the outer-race mass of every scenario (demonstrates that --check catches a model change).
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0, hide = true)]
    perturb_mass: f64,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Exit with code 3 when any claim is not evaluated (missing data, unresolved lines).
    #[arg(long)]
    require_all: bool,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn progress_bar(total: usize) -> ProgressBar {
    let pb = ProgressBar::new(total as u64);
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb
}

fn run_summary(cfg: &Config, only: &[String]) -> Result<runner::RunSummary> {
    let exps = select(only)?;
    let n_sims = runner::planned_simulations(cfg, &exps).len();
    let pb = progress_bar(n_sims + exps.len());
    let report = |p: Progress| {
        match p {
            Progress::Simulation(l) => pb.set_message(format!("simulated {l}")),
            Progress::Experiment(id) => pb.set_message(format!("experiment {id} done")),
        }
        pb.inc(1);
    };
    let summary = runner::run(cfg, &exps, &report);
    pb.finish_with_message("done");
    Ok(summary)
}

fn init_threads(threads: Option<usize>) -> Result<()> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("building the thread pool")?;
    }
    Ok(())
}

/// Where the healthy measured records for the calibration are: the shared benchmark and
/// recordings sets when present, else the committed excerpts (one healthy record of 1 s).
fn measured_healthy_dirs(root: &Path) -> Vec<PathBuf> {
    use bearing_validation::experiment::{shared_data_dir, DataDir};
    let shared: Vec<PathBuf> = [
        ("bearing-benchmark", "BEARING_BENCHMARK_DIR"),
        ("bearing-recordings", "BEARING_RECORDINGS_DIR"),
    ]
    .iter()
    .filter_map(|(name, var)| match shared_data_dir(root, name, var) {
        DataDir::Found(p) => Some(p),
        DataDir::Absent(_) => None,
    })
    .collect();
    if shared.is_empty() {
        vec![root.join("fixtures/recordings")]
    } else {
        shared
    }
}

fn diagnose_benchmark(
    root: &Path,
    dirs: Vec<PathBuf>,
    out: &Path,
    options: &bearing_diagnosis::DiagnosisOptions,
    speed_factor: f64,
) -> Result<()> {
    use bearing_validation::benchmark as bm;
    if !(speed_factor.is_finite() && speed_factor > 0.0) {
        bail!("--speed-factor {speed_factor} must be a positive number");
    }
    let dirs: Vec<PathBuf> = if dirs.is_empty() {
        use bearing_validation::experiment::shared_data_dir;
        [
            ("bearing-benchmark", "BEARING_BENCHMARK_DIR"),
            ("bearing-recordings", "BEARING_RECORDINGS_DIR"),
        ]
        .iter()
        .filter_map(|(name, var)| match shared_data_dir(root, name, var) {
            bearing_validation::experiment::DataDir::Found(p) => Some(p),
            bearing_validation::experiment::DataDir::Absent(why) => {
                eprintln!("{name}: {why}");
                None
            }
        })
        .collect()
    } else {
        dirs
    };
    if dirs.is_empty() {
        bail!("no benchmark data found; give --dir DIR (a directory with manifest.ron)");
    }
    let records = bm::run_benchmark_at(&dirs, options, speed_factor)?;
    let score = bm::score(&records);
    let speeds = if speed_factor != 1.0 || options.speed_tolerance > 0.0 {
        format!(
            "\n\nSpeeds given as {speed_factor} × the manifest's, tolerance {} (`--speed-tolerance`).",
            options.speed_tolerance
        )
    } else {
        String::new()
    };
    let md = format!(
        "# Diagnosis benchmark\n\n{}\n\nDirectories: {}{speeds}\n\n## Confusion table\n\n{}\n## Verdicts per class\n\n{}\n## Records\n\n{}",
        bm::summary_line(&score),
        dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "),
        bm::confusion_markdown(&records),
        bm::verdicts_markdown(&records, options.fault_false_alarm),
        bm::records_markdown(&records)
    );
    bearing_io::write_atomic_creating_dirs(&out.join("report.md"), md.as_bytes())?;
    bearing_io::write_atomic_creating_dirs(
        &out.join("report.csv"),
        bm::records_csv(&records).as_bytes(),
    )?;
    for r in &records {
        let json = serde_json::to_string_pretty(&r.diagnosis).context("diagnosis to JSON")?;
        let path = out.join("records").join(format!("{}.json", r.entry.id));
        bearing_io::write_atomic_creating_dirs(&path, json.as_bytes())?;
    }
    println!("{}", bm::summary_line(&score));
    print!("{}", bm::confusion_markdown(&records));
    print!(
        "{}",
        bm::verdicts_markdown(&records, options.fault_false_alarm)
    );
    println!("wrote {}", out.join("report.md").display());
    Ok(())
}

/// `cargo xtask reproduce`: runs, writes the report, prints the counts and (with `--check`) the
/// golden comparison; returns the exit code.
fn reproduce(root: &Path, args: &ReproduceArgs, t0: Instant) -> Result<i32> {
    if args.list {
        for id in experiment_ids() {
            println!("{id}");
        }
        return Ok(0);
    }
    init_threads(args.threads)?;
    let perturb_mass = args.perturb_mass;
    if !(perturb_mass.is_finite() && perturb_mass > 0.0) {
        bail!("--perturb-mass must be a positive number, got {perturb_mass}");
    }
    let profile = if args.quick || args.check {
        Profile::Quick
    } else {
        Profile::Full
    };
    let mut cfg = Config::new(profile, root);
    cfg.mass_factor = perturb_mass;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("target/reproduce"));
    let summary = run_summary(&cfg, &args.only)?;
    let written = report::write_outputs(&out_dir, &summary)?;
    let failed = summary.runs.iter().filter(|r| r.result.is_err()).count();
    for r in &summary.runs {
        if let Err(e) = &r.result {
            eprintln!("experiment {} failed: {e}", r.id);
        }
    }
    let counts = bearing_validation::report::counts(&summary);
    println!(
        "{} experiments ({} configuration), {} simulations: {}{}",
        summary.runs.len(),
        profile.name(),
        summary.n_simulations,
        counts.summary(),
        if failed > 0 {
            format!(", {failed} experiment(s) failed")
        } else {
            String::new()
        }
    );
    println!(
        "wrote {} files; report: {}",
        written.len(),
        out_dir.join("report.html").display()
    );
    let mut exit_code = if failed > 0 { 1 } else { 0 };
    if args.require_all && counts.not_evaluated > 0 && exit_code == 0 {
        println!(
            "--require-all: {} claim(s) not evaluated",
            counts.not_evaluated
        );
        exit_code = 3;
    }
    if args.check && !check_goldens(&summary, &cfg) {
        exit_code = 2;
    }
    println!("took {:.1} s", t0.elapsed().as_secs_f64());
    Ok(exit_code)
}

/// Compares the run with fixtures/golden and prints the result; true when every experiment
/// matched.
fn check_goldens(summary: &runner::RunSummary, cfg: &Config) -> bool {
    let rep = runner::check(summary, &cfg.fixtures_dir.join("golden"));
    for m in &rep.mismatches {
        eprint!("{m}");
        if !m.ends_with('\n') {
            eprintln!();
        }
    }
    for m in &rep.missing {
        eprintln!("no golden: {m}");
    }
    for m in &rep.skipped {
        println!("golden check skipped for {m}");
    }
    if rep.ok() {
        println!(
            "golden check: {} experiment(s) match fixtures/golden",
            rep.matching.len()
        );
    } else {
        println!(
            "golden check FAILED: {} match, {} differ, {} without golden",
            rep.matching.len(),
            rep.mismatches.len(),
            rep.missing.len()
        );
    }
    rep.ok()
}

/// `cargo xtask bless`: the quick experiments (or `only` of them) run and their goldens written.
fn bless(
    root: &std::path::Path,
    only: &[String],
    threads: Option<usize>,
    t0: Instant,
) -> Result<()> {
    init_threads(threads)?;
    let cfg = Config::new(Profile::Quick, root);
    let summary = run_summary(&cfg, only)?;
    let written = runner::bless(&summary, &cfg.fixtures_dir.join("golden"))?;
    for p in &written {
        println!("blessed {}", p.display());
    }
    println!("took {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// The thread count asked for, else the machine's parallelism.
fn default_threads(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    })
}

/// `diagnose-benchmark --synthetic`: the report, then with `check` exit code 2 when the
/// calibration or the wrong-class bound fails.
fn run_synthetic(
    args: &synthetic::SyntheticArgs,
    out: &std::path::Path,
    check: bool,
    t0: Instant,
) -> Result<()> {
    let ok = synthetic::run(args, out)?;
    println!("took {:.1} s", t0.elapsed().as_secs_f64());
    if check && !ok {
        eprintln!(
            "synthetic check failed: see {}",
            out.join("report.md").display()
        );
        std::process::exit(2);
    }
    Ok(())
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let root = workspace_root();
    let t0 = Instant::now();
    match cli.cmd {
        Cmd::Reproduce(args) => {
            let exit_code = reproduce(&root, &args, t0)?;
            if exit_code != 0 {
                std::process::exit(exit_code);
            }
        }
        Cmd::Dist { out } => {
            let out_dir = out.unwrap_or_else(|| root.join("target/dist"));
            for p in dist::write(bearing_cli::command(), &out_dir)? {
                println!("wrote {}", p.display());
            }
        }
        Cmd::DiagnoseBenchmark {
            runup: true,
            out,
            quick,
            threads,
            ..
        } => {
            let out = out.unwrap_or_else(|| root.join("target/diagnose-benchmark-runup"));
            runup::run(quick, default_threads(threads), &out)?;
            println!("took {:.1} s", t0.elapsed().as_secs_f64());
        }
        Cmd::DiagnoseBenchmark {
            dirs,
            out,
            synthetic: true,
            quick,
            check,
            write_set,
            threads,
            band_support,
            no_band_search,
            raw_envelope,
            ..
        } => {
            if !dirs.is_empty() {
                bail!("--synthetic generates its records; it takes no --dir");
            }
            let options = diagnosis_options(!no_band_search, band_support, raw_envelope, 0.0);
            let out = out.unwrap_or_else(|| root.join("target/diagnose-benchmark-synthetic"));
            let args = synthetic::SyntheticArgs {
                quick,
                threads: default_threads(threads),
                write_set,
                measured_dirs: measured_healthy_dirs(&root),
                options,
            };
            run_synthetic(&args, &out, check, t0)?;
        }
        Cmd::DiagnoseBenchmark {
            dirs,
            out,
            band_support,
            no_band_search,
            raw_envelope,
            speed_factor,
            speed_tolerance,
            ..
        } => {
            let out = out.unwrap_or_else(|| root.join("target/diagnose-benchmark"));
            let options =
                diagnosis_options(!no_band_search, band_support, raw_envelope, speed_tolerance);
            diagnose_benchmark(&root, dirs, &out, &options, speed_factor)?;
            println!("took {:.1} s", t0.elapsed().as_secs_f64());
        }
        Cmd::Bless { only, threads } => bless(&root, &only, threads, t0)?,
    }
    Ok(())
}

/// The diagnosis options of `diagnose-benchmark`'s flags (the defaults otherwise).
fn diagnosis_options(
    band_search: bool,
    band_support: bool,
    raw_envelope: bool,
    speed_tolerance: f64,
) -> bearing_diagnosis::DiagnosisOptions {
    bearing_diagnosis::DiagnosisOptions {
        band_search,
        band_support,
        raw_envelope,
        speed_tolerance,
        ..bearing_diagnosis::DiagnosisOptions::default()
    }
}
