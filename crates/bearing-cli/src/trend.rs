//! `bearing trend`: a machine's records over its life, from [`bearing_monitor`]: the records
//! of a manifest or a folder, per record the indicators, the ISO severity and the verdicts,
//! the baseline and the alarms; `OUT/trend.{csv,json,svg}` written together.

use anyhow::{bail, Context, Result};
use bearing_monitor::source::FolderDefaults;
use bearing_monitor::trend::{AlarmRule, Baseline, TrendOptions};
use bearing_monitor::RecordSource;

use crate::cli::TrendArgs;

/// The records named by `args.input`: a manifest (the file, or a folder holding
/// `manifest.ron`), else the folder's `.npy`/`.csv` files with `--bearing`, `--speed`, `--fs`
/// and `--units`.
fn sources(args: &TrendArgs) -> Result<Vec<RecordSource>> {
    let input = &args.input;
    let manifest_dir = if input.is_file() {
        if input.file_name().is_none_or(|n| n != "manifest.ron") {
            bail!(
                "{}: give a manifest.ron or a folder of records",
                input.display()
            );
        }
        Some(bearing_io::parent_dir(input).to_path_buf())
    } else if input.join("manifest.ron").is_file() {
        Some(input.clone())
    } else {
        None
    };
    if let Some(dir) = manifest_dir {
        if args.bearing.is_some() || args.fs.is_some() || args.severity.units.is_some() {
            tracing::warn!("a manifest states rate, units, speed and bearing: --bearing, --speed, --fs and --units are ignored");
        }
        return Ok(bearing_monitor::from_manifest(&dir)?);
    }
    let (Some(bearing), Some(speed)) = (&args.bearing, args.speed) else {
        bail!(
            "{}: a folder of records needs --bearing and --speed (a manifest.ron states them)",
            input.display()
        );
    };
    let (_, geometry) = crate::geometry::load(bearing)?;
    crate::geometry::speeds(args.rotating, speed)?;
    let defaults = FolderDefaults {
        machine: bearing_diagnosis::Machine {
            geometry,
            speed_rpm: speed,
            rotating: args.rotating,
            mains_hz: None,
        },
        sample_rate_hz: args.fs,
        units: args.severity.units,
        column: args.column,
    };
    Ok(bearing_monitor::from_folder(input, &defaults)?)
}

/// The alarm rule of the command line.
fn rule(args: &TrendArgs) -> Result<AlarmRule> {
    let baseline = match &args.baseline_span {
        None => Baseline::First(args.baseline),
        Some(s) => {
            let q = crate::output::excerpt(s);
            let (a, b) = s.split_once(':').with_context(|| {
                format!("--baseline-span \"{q}\": expected A:B (0-based, B excluded)")
            })?;
            let parse = |x: &str| {
                x.trim().parse::<usize>().with_context(|| {
                    format!(
                        "--baseline-span \"{q}\": \"{}\" is not a record index",
                        crate::output::excerpt(x)
                    )
                })
            };
            Baseline::Span {
                start: parse(a)?,
                end: parse(b)?,
            }
        }
    };
    Ok(AlarmRule {
        baseline,
        persistence: args.persistence,
        false_alarm_probability: args.false_alarm,
        design_records: args.design_records,
    })
}

fn progress_bar(n: usize, hidden: bool) -> indicatif::ProgressBar {
    if hidden || n < 2 {
        return indicatif::ProgressBar::hidden();
    }
    crate::output::progress_bar(
        n as u64,
        "{spinner} trend [{bar:40}] {pos}/{len} records, {elapsed} elapsed, eta {eta}",
    )
}

/// Runs `bearing trend`.
pub fn run(args: &TrendArgs, quiet: bool) -> Result<()> {
    let srcs = sources(args)?;
    let options = TrendOptions {
        rule: rule(args)?,
        class: args.severity.class(),
        ..TrendOptions::default()
    };
    tracing::info!(records = srcs.len(), "trend");
    let bar = progress_bar(srcs.len(), quiet || args.no_progress);
    let t = bearing_monitor::trend(&srcs, &options, &|| bar.inc(1))?;
    bar.finish_and_clear();
    if !args.output.exists() {
        std::fs::create_dir_all(&args.output)
            .with_context(|| format!("cannot create {}", args.output.display()))?;
    }
    bearing_monitor::output::write(&t, &srcs, &args.output)?;
    let first = |j: Option<usize>| {
        j.map_or("none".to_owned(), |j| {
            format!("record {j} ({})", t.records[j].time_utc)
        })
    };
    println!(
        "trend of {} records: first alarm {}; first fault present {}; wrote {}",
        t.records.len(),
        first(t.first_alarm),
        first(t.first_present),
        bearing_monitor::output::output_paths(&args.output)
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
