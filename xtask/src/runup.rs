//! `cargo xtask diagnose-benchmark --runup [--quick]`: the order-domain diagnosis scored on
//! simulated run-ups (issue 25; bearing_datasets::runup): detection with a tachometer, without
//! one, and at constant speed, against the speed ratio, and the speed recovered both ways.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use bearing_datasets::runup::{score_runups, MethodScore, RunupSpec, ScoredRunup};
use bearing_diagnosis::DiagnosisOptions;
use bearing_plot::{Figure, LineChart, Series};

/// Runs the run-up benchmark and writes `runup.md`, `runup.html`, `runup.csv` and the figures
/// into `out`.
pub fn run(quick: bool, threads: usize, out: &Path) -> Result<()> {
    let spec = if quick {
        RunupSpec::quick()
    } else {
        RunupSpec::default()
    };
    let options = DiagnosisOptions::default();
    let n = spec.n_cases();
    let bar = indicatif::ProgressBar::new(n as u64);
    let t0 = Instant::now();
    let records = score_runups(&spec, &options, threads, &|_, _| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let md = markdown(&spec, &records, wall, threads);
    write(out, "runup.md", &md)?;
    write(
        out,
        "runup.html",
        &format!(
            "<!DOCTYPE html><meta charset=\"utf-8\"><title>run-ups</title><pre>{}</pre>",
            md.replace('&', "&amp;").replace('<', "&lt;")
        ),
    )?;
    write(out, "runup.csv", &csv(&records))?;
    for fig in figures(&spec, &records) {
        write(out, &format!("{}.svg", fig.id), &fig.to_svg()?)?;
        write(out, &format!("{}.csv", fig.id), &fig.to_csv())?;
    }
    let (c, t, l) = totals(&records, |r| r.ratio >= 2.0 - 1e-9, 0.0);
    println!(
        "{n} run-ups in {wall:.1} s; 2:1 at SNR >= 0 dB: tachometer {}/{} found, tacholess {}/{}, \
         constant speed {}/{}; wrong class {}/{}/{}; false alarms on healthy {}/{}/{}",
        t.found,
        t.faulted,
        l.found,
        l.faulted,
        c.found,
        c.faulted,
        t.wrong_class,
        l.wrong_class,
        c.wrong_class,
        t.false_alarms,
        l.false_alarms,
        c.false_alarms
    );
    println!("wrote {}", out.join("runup.md").display());
    Ok(())
}

fn write(dir: &Path, name: &str, text: &str) -> Result<()> {
    bearing_io::write_atomic_creating_dirs(&dir.join(name), text.as_bytes())
        .with_context(|| format!("writing {name}"))
}

/// Scores of the three methods (constant, tachometer, tacholess) over the records `keep`
/// selects, faulted records counted at SNR ≥ `min_snr_db` (healthy ones at any SNR).
fn totals(
    records: &[ScoredRunup],
    keep: impl Fn(&ScoredRunup) -> bool,
    min_snr_db: f64,
) -> (MethodScore, MethodScore, MethodScore) {
    let (mut c, mut t, mut l) = Default::default();
    for r in records.iter().filter(|r| keep(r)) {
        let healthy = r.tacho.entry.fault == bearing_datasets::RecordFault::Healthy;
        let snr = r.tacho.entry.truth.as_ref().map_or(0.0, |t| t.snr_db);
        if !healthy && snr < min_snr_db {
            continue;
        }
        MethodScore::add(&mut c, Some(&r.constant));
        MethodScore::add(&mut t, Some(&r.tacho));
        MethodScore::add(&mut l, r.tacholess.as_ref());
    }
    (c, t, l)
}

fn pct(k: usize, n: usize) -> String {
    if n == 0 {
        "-".into()
    } else {
        format!("{:.1} % ({k}/{n})", 100.0 * k as f64 / n as f64)
    }
}

fn markdown(spec: &RunupSpec, records: &[ScoredRunup], wall: f64, threads: usize) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Run-ups: diagnosis in orders (issue 25)\n\n{} records of {} s at {} Hz: linear run-ups to {} rpm \
         from {} rpm divided by the ratio, faults {:?} ({} in spalls), SNRs {:?} dB, {} healthy records; \
         scored in {wall:.1} s on {threads} threads. Tachometer: 1 pulse/rev from the true angle, \
         ± {} µs jitter, pulse 7 dropped. Tacholess: the race fault trains of the envelope when one stands out after its search's union bound, the shaft order otherwise, searched in 0.4–1.2 × {} rpm.\n",
        records.len(),
        spec.base.duration_s,
        spec.base.sample_rate_hz,
        spec.top_rpm,
        spec.top_rpm,
        spec.base.faults,
        spec.base.defect_lengths_m.iter().map(|m| format!("{:.3}", m / 0.0254)).collect::<Vec<_>>().join(", "),
        spec.base.snr_db,
        spec.base.healthy_records,
        bearing_datasets::runup::TACHO_JITTER_S * 1e6,
        spec.top_rpm
    );
    let _ = writeln!(md, "## Detection at SNR >= 0 dB, by speed ratio\n");
    let _ = writeln!(
        md,
        "| ratio | method | found | wrong class | false alarms (healthy) | not diagnosed |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for &ratio in &spec.ratios {
        let (c, t, l) = totals(records, |r| (r.ratio - ratio).abs() < 1e-9, 0.0);
        for (name, s) in [("tachometer", t), ("tacholess", l), ("constant speed", c)] {
            let _ = writeln!(
                md,
                "| {ratio}:1 | {name} | {} | {} | {} | {} |",
                pct(s.found, s.faulted),
                s.wrong_class,
                pct(s.false_alarms, s.healthy),
                s.failed
            );
        }
    }
    let goal = |t: MethodScore, l: MethodScore| {
        format!(
            "tachometer {} (goal ≥ 95 %), tacholess {} (goal ≥ 90 %), wrong class {} / {} (goal 0), \
             false alarms {} / {} (goal 0)",
            pct(t.found, t.faulted),
            pct(l.found, l.faulted),
            t.wrong_class,
            l.wrong_class,
            t.false_alarms,
            l.false_alarms
        )
    };
    let (_, t, l) = totals(records, |r| (r.ratio - 2.0).abs() < 1e-9, 0.0);
    let _ = writeln!(
        md,
        "\n**Acceptance (2:1 run-ups, SNR ≥ 0 dB):** {}.\n",
        goal(t, l)
    );
    speed_section(&mut md, records);
    md
}

fn speed_section(md: &mut String, records: &[ScoredRunup]) {
    let worst = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, f64::max);
    let tacho = worst(&mut records.iter().map(|r| r.tacho_speed_error));
    let mut less: Vec<f64> = records
        .iter()
        .filter_map(|r| r.tacholess_speed_error)
        .collect();
    less.sort_by(f64::total_cmp);
    let failed = records
        .iter()
        .filter(|r| r.tacholess_speed_error.is_none())
        .count();
    let within = less.iter().filter(|&&e| e <= 0.01).count();
    let by_family = records.iter().filter(|r| r.fault_lock.is_some()).count();
    let median = less.get(less.len() / 2).copied().unwrap_or(f64::NAN);
    let _ = writeln!(
        md,
        "## Speed recovered (largest relative error over each record)\n\n\
         * tachometer: worst {:.3} % over {} records (goal ≤ 0.1 %)\n\
         * tacholess: median {:.3} %, worst {:.3} %, within 1 % on {} of {} records; tracking failed on {failed}; \
         speed set by a fault family's train on {by_family} records\n",
        100.0 * tacho,
        records.len(),
        100.0 * median,
        100.0 * less.last().copied().unwrap_or(f64::NAN),
        within,
        less.len() + failed
    );
}

fn csv(records: &[ScoredRunup]) -> String {
    let mut s = String::from(
        "id,fault,snr_db,ratio,constant_present,tacho_present,tacholess_present,tacho_speed_error,tacholess_speed_error,speed_set_by,family_search_log10,candidates,shaft_statistic,margin_log10,conflict\n",
    );
    let names = |v: Vec<bearing_diagnosis::FaultKind>| {
        v.iter().map(|f| f.name()).collect::<Vec<_>>().join(" ")
    };
    for r in records {
        let e = &r.tacho.entry;
        let _ = writeln!(
            s,
            "{},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.id,
            e.fault,
            e.truth.as_ref().map_or(f64::NAN, |t| t.snr_db),
            r.ratio,
            names(r.constant.present()),
            names(r.tacho.present()),
            r.tacholess
                .as_ref()
                .map_or("failed".into(), |t| names(t.present())),
            r.tacho_speed_error,
            r.tacholess_speed_error.map_or(f64::NAN, |v| v),
            r.fault_lock.map_or("shaft line", |l| l.fault.name()),
            r.search.map_or(f64::NAN, |l| l.false_alarm_log10),
            r.search.map_or(0, |l| l.candidates),
            r.search
                .and_then(|l| l.shaft_statistic)
                .map_or(f64::NAN, |v| v),
            r.search
                .and_then(|l| l.margin_log10)
                .map_or(f64::NAN, |v| v),
            r.search.is_some_and(|l| l.conflict)
        );
    }
    s
}

/// Detection against the speed ratio (SNR ≥ 0 dB), one line per method.
fn figures(spec: &RunupSpec, records: &[ScoredRunup]) -> Vec<Figure> {
    let mut chart = LineChart::new(
        "speed ratio top / start of the run-up",
        "fraction of faulted records found",
    )
    .y_range(0.0, 1.02);
    let mut series: [Vec<f64>; 3] = Default::default();
    for &ratio in &spec.ratios {
        let (c, t, l) = totals(records, |r| (r.ratio - ratio).abs() < 1e-9, 0.0);
        series[0].push(t.detection());
        series[1].push(l.detection());
        series[2].push(c.detection());
    }
    for (k, (name, y)) in ["tachometer", "tacholess", "constant speed"]
        .iter()
        .zip(series)
        .enumerate()
    {
        chart = chart.with(Series::line_markers(*name, spec.ratios.clone(), y).colour(k));
    }
    vec![Figure::line(
        "runup_detection",
        "Faults found through run-ups (outer and inner race, SNR >= 0 dB), against the speed ratio",
        chart,
    )]
}
