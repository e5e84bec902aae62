//! `cargo xtask diagnose-benchmark --synthetic [--quick]`: the diagnosis scored on simulated
//! records with the truth attached (bearing_datasets::closed_loop), written as a report
//! (Markdown, HTML, SVG curves, CSV).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use bearing_datasets::closed_loop::{
    power_cells, score_set, snr_for_power, Calibration, CalibrationRow, PowerCell, ScoredRecord,
};
use bearing_datasets::synthetic::SyntheticSpec;
use bearing_datasets::RecordFault;
use bearing_diagnosis::DiagnosisOptions;
use bearing_plot::{Figure, LineChart, Series};

/// Options of a synthetic run.
pub struct SyntheticArgs {
    /// The quick configuration.
    pub quick: bool,
    /// Worker threads.
    pub threads: usize,
    /// Also write the set (records + manifest.ron) here.
    pub write_set: Option<std::path::PathBuf>,
    /// Manifest directories whose healthy records are cut into 1 s segments for the measured
    /// calibration.
    pub measured_dirs: Vec<std::path::PathBuf>,
    /// The diagnosis options (the defaults, or with the band search's calls or the raw
    /// coherence switched on).
    pub options: DiagnosisOptions,
}

/// Runs the synthetic benchmark and writes its report into `out`; returns whether the
/// calibration holds and no wrong class is present at SNR ≥ 0 dB.
pub fn run(args: &SyntheticArgs, out: &Path) -> Result<bool> {
    let spec = if args.quick {
        SyntheticSpec::quick()
    } else {
        SyntheticSpec::default()
    };
    let options = args.options;
    let n = spec.n_cases();
    let bar = indicatif::ProgressBar::new(n as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} records, {elapsed} ({eta} left)",
        )
        .context("progress bar style")?,
    );
    let t0 = Instant::now();
    let records = score_set(&spec, &options, args.threads, &|_, _| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if let Some(dir) = &args.write_set {
        let t = Instant::now();
        bearing_datasets::synthetic::write_set(&spec, dir, |_, _| {})?;
        println!(
            "wrote the set ({n} records + manifest.ron) to {} in {:.1} s",
            dir.display(),
            t.elapsed().as_secs_f64()
        );
    }
    let cal = Calibration::of(&records, &options);
    let cells = power_cells(&records);
    let mut md = markdown(&spec, &records, &cal, &cells, wall, args.threads);
    let checks = bearing_datasets::closed_loop::absent_limit_checks(&spec, &records, &options)?;
    limits_section(&mut md, &checks);
    measured_section(&mut md, &args.measured_dirs, &options)?;
    write(out, "report.md", &md)?;
    write(out, "report.html", &html(&md))?;
    write(out, "power.csv", &power_csv(&cells))?;
    for fig in figures(&spec, &cal, &cells) {
        write(out, &format!("{}.svg", fig.id), &fig.to_svg()?)?;
        write(out, &format!("{}.csv", fig.id), &fig.to_csv())?;
    }
    println!("{}", summary_line(&cal, &cells, n, wall));
    println!("wrote {}", out.join("report.md").display());
    let wrong: usize = cells
        .iter()
        .filter(|c| c.snr_db >= 0.0)
        .map(|c| c.wrong_class)
        .sum();
    Ok(cal.holds() && wrong == 0)
}

fn write(dir: &Path, name: &str, text: &str) -> Result<()> {
    bearing_io::write_atomic_creating_dirs(&dir.join(name), text.as_bytes())
        .with_context(|| format!("writing {name}"))
}

fn summary_line(cal: &Calibration, cells: &[PowerCell], n: usize, wall: f64) -> String {
    let wrong: usize = cells
        .iter()
        .filter(|c| c.snr_db >= 0.0)
        .map(|c| c.wrong_class)
        .sum();
    let faulted: usize = cells
        .iter()
        .filter(|c| c.snr_db >= 0.0)
        .map(|c| c.records)
        .sum();
    format!(
        "{n} synthetic records in {wall:.1} s: calibration {} ({} present in {} healthy tests, bound {}); \
         wrong class at SNR >= 0 dB on {wrong} of {faulted} faulted records",
        if cal.holds() { "holds" } else { "does not hold" },
        cal.present,
        cal.tests,
        cal.bound_95
    )
}

fn fault_name(f: RecordFault) -> &'static str {
    match f {
        RecordFault::Healthy => "healthy",
        RecordFault::OuterRace => "outer race",
        RecordFault::InnerRace => "inner race",
        RecordFault::Ball => "ball",
    }
}

fn inches(m: f64) -> String {
    format!("{:.3} in", m / 0.0254)
}

fn markdown(
    spec: &SyntheticSpec,
    records: &[ScoredRecord],
    cal: &Calibration,
    cells: &[PowerCell],
    wall: f64,
    threads: usize,
) -> String {
    let mut md = String::new();
    let n = records.len();
    let _ = writeln!(md, "# The diagnosis on synthetic records\n");
    let _ = writeln!(md, "{}\n", summary_line(cal, cells, n, wall));
    let _ = writeln!(
        md,
        "Set `{}`: {} healthy records and {} per (fault, size, SNR) cell, {} s each at {} Hz, \
         seed {}; machine: {} in a housing of {} kg under {} N, speeds {:?} rpm with a sinusoidal \
         fluctuation of up to {} %, slip {:?}, a sensor resonance drawn in {:?} Hz, shaft \
         harmonics up to {} m/s². SNR = record power (bearing + interference) over noise power. \
         Simulated and diagnosed in {wall:.1} s on {threads} thread(s) ({:.1} records/s).\n",
        spec.name,
        spec.healthy_records,
        spec.records_per_cell,
        spec.duration_s,
        spec.sample_rate_hz,
        spec.seed,
        spec.machine.bearing.name,
        spec.machine.mass_kg,
        spec.machine.radial_load_n,
        spec.speeds_rpm,
        100.0 * spec.variation.speed_fluctuation_max,
        spec.variation.slip_fraction,
        spec.variation.resonance_hz,
        spec.variation.shaft_harmonic_max_m_s2,
        n as f64 / wall.max(1e-9),
    );
    calibration_section(&mut md, cal);
    false_alarms_section(&mut md, records);
    power_section(&mut md, spec, cells);
    verdicts_section(&mut md, records);
    md
}

/// The stated detection limit of every "absent" verdict on a faulted record against the
/// noise-free truth (issue 24, item 4: "absent" means something only if its limit is true).
fn limits_section(md: &mut String, checks: &[bearing_datasets::closed_loop::LimitCheck]) {
    let _ = writeln!(md, "## The detection limits of the \"absent\" verdicts\n");
    if checks.is_empty() {
        let _ = writeln!(md, "No faulted record is called \"absent\".\n");
        return;
    }
    let honest = checks.iter().filter(|c| c.honest()).count();
    let _ = writeln!(
        md,
        "Each faulted record called \"absent\" simulated again without its noise: its fault's \
         lines in the band of the stated detection limit (raw squared envelope spectrum, the \
         largest bin of each harmonic's fault band) against the line at which each harmonic \
         is called with probability {} (a line at the test's threshold is called only about \
         half the time). A limit is honest when fewer harmonics than the test needs reach it: \
         **{honest} of {}** are.\n",
        bearing_diagnosis::search::DETECTION_PROBABILITY,
        checks.len()
    );
    let _ = writeln!(
        md,
        "| record | fault | SNR | harmonics: noise-free line / threshold / called at {} | reached | honest |\n\
         |---|---|---|---|---|---|",
        bearing_diagnosis::search::DETECTION_PROBABILITY
    );
    for c in checks {
        let lines: Vec<String> = c
            .harmonics
            .iter()
            .map(|l| {
                format!(
                    "{}: {:.2} / {:.2}",
                    l.harmonic,
                    l.noise_free / l.threshold,
                    l.noise_free / l.detected
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {:?} | {:.0} dB | {} | {} of {} needed | {} |",
            c.id,
            c.fault,
            c.snr_db,
            lines.join(", "),
            c.reached(),
            c.min_harmonics,
            if c.honest() { "yes" } else { "**no**" }
        );
    }
    let _ = writeln!(md);
}

/// Every healthy record with a fault called present, and the evidence that called it: a
/// reviewer of the calibration reads its exceptions, not only their count.
fn false_alarms_section(md: &mut String, records: &[ScoredRecord]) {
    let alarms: Vec<(&ScoredRecord, &bearing_diagnosis::Verdict)> = records
        .iter()
        .filter(|r| r.entry.fault == RecordFault::Healthy)
        .flat_map(|r| {
            r.verdicts
                .iter()
                .filter(|v| v.status == bearing_diagnosis::Status::Present)
                .map(move |v| (r, v))
        })
        .collect();
    if alarms.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "Healthy records with a fault called present:\n\n\
         | record | speed, rpm | SNR | fault | band, Hz | read in | slip | log10 P | detected lines (harmonic: log10 p) |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    for (r, v) in alarms {
        let lines: Vec<String> = v
            .harmonics
            .iter()
            .filter(|h| h.line.detected)
            .filter_map(|h| {
                let p = h.line.metrics.as_ref()?.false_alarm_probability;
                Some(format!("{}: {:.1}", h.line.harmonic, p.max(1e-300).log10()))
            })
            .collect();
        let snr = r.entry.truth.as_ref().map_or(f64::NAN, |t| t.snr_db);
        let _ = writeln!(
            md,
            "| {} | {:.1} | {snr:.0} dB | {:?} | {:.0}–{:.0} | {:?} | {} | {:.1} | {} |",
            r.entry.id,
            r.entry.shaft_speed_rpm,
            v.fault,
            v.band_hz[0],
            v.band_hz[1],
            v.envelope_source,
            v.slip
                .map_or("–".into(), |s| format!("{:+.2} %", 100.0 * s)),
            v.false_alarm_log10,
            lines.join(", ")
        );
    }
    let _ = writeln!(md);
}

/// The true fault's verdict on the faulted records, per class and SNR: present / absent /
/// inconclusive, and the records with a wrong class present (issue 24: "absent" goal 0).
fn verdicts_section(md: &mut String, records: &[ScoredRecord]) {
    use bearing_diagnosis::Status;
    let _ = writeln!(md, "## Verdicts on the faulted records\n");
    let _ = writeln!(
        md,
        "The true fault's verdict per class and SNR (a faulted record called \"absent\" tells an \
         engineer the bearing is fine: the goal is none).\n"
    );
    let _ = writeln!(
        md,
        "| fault | SNR | records | present | absent | inconclusive | wrong class present |\n\
         |---|---|---|---|---|---|---|"
    );
    let mut rows: Vec<(RecordFault, i64)> = records
        .iter()
        .filter(|r| r.entry.fault != RecordFault::Healthy)
        .filter_map(|r| Some((r.entry.fault, r.entry.truth.as_ref()?.snr_db.round() as i64)))
        .collect();
    rows.sort_by_key(|&(f, snr)| (fault_name(f), snr));
    rows.dedup();
    let mut absent_total = 0;
    for (fault, snr) in rows {
        let of: Vec<&ScoredRecord> = records
            .iter()
            .filter(|r| {
                r.entry.fault == fault
                    && r.entry
                        .truth
                        .as_ref()
                        .is_some_and(|t| t.snr_db.round() as i64 == snr)
            })
            .collect();
        let status_of = |r: &ScoredRecord| {
            let t = bearing_datasets::benchmark::truth_kind(r.entry.fault)?;
            r.verdicts.iter().find(|v| v.fault == t).map(|v| v.status)
        };
        let count = |st: Status| of.iter().filter(|r| status_of(r) == Some(st)).count();
        let absent = count(Status::Absent);
        absent_total += absent;
        let _ = writeln!(
            md,
            "| {} | {snr} dB | {} | {} | {absent} | {} | {} |",
            fault_name(fault),
            of.len(),
            count(Status::Present),
            count(Status::Inconclusive),
            of.iter().filter(|r| r.wrong_class()).count()
        );
    }
    let _ = writeln!(
        md,
        "\nFaulted records whose true fault is \"absent\": {absent_total}.\n"
    );
}

fn calibration_section(md: &mut String, cal: &Calibration) {
    let _ = writeln!(md, "## Calibration on healthy simulated records\n");
    calibration_rows(md, cal);
}

/// The bound and the α table of one calibration.
fn calibration_rows(md: &mut String, cal: &Calibration) {
    let _ =
        writeln!(
        md,
        "{} healthy records, {} fault tests (outer race, inner race, ball; inconclusive verdicts \
         state no probability and are not counted, but for balls without lines): **{} present**, \
         where the stated threshold {:e} predicts {:.2} and the 95 % binomial quantile is {} — {}.\n",
        cal.records,
        cal.tests,
        cal.present,
        cal.threshold,
        cal.tests as f64 * cal.threshold,
        cal.bound_95,
        if cal.holds() { "holds" } else { "**does not hold**" }
    );
    let _ = writeln!(md, "Fraction of tests whose stated probability is ≤ α (a calibrated test stays at or below α; Wilson 95 % intervals):\n");
    let _ = writeln!(
        md,
        "| α | faults: observed | interval | lines: observed | interval |\n|---|---|---|---|---|"
    );
    for (f, l) in cal.faults.iter().zip(&cal.lines) {
        let frac = |r: &CalibrationRow| r.observed as f64 / r.tests.max(1) as f64;
        let _ =
            writeln!(
            md,
            "| {:e} | {} / {} = {:.2e} | [{:.1e}, {:.1e}] | {} / {} = {:.2e} | [{:.1e}, {:.1e}] |",
            f.alpha, f.observed, f.tests, frac(f), f.interval.0, f.interval.1, l.observed, l.tests,
            frac(l), l.interval.0, l.interval.1
        );
    }
    md.push('\n');
    lines_by_family(md, cal);
}

/// The harmonic lines' calibration per fault family.
fn lines_by_family(md: &mut String, cal: &Calibration) {
    let _ = writeln!(md, "Harmonic lines by family (observed fraction ≤ α):\n");
    let mut head = "| α |".to_string();
    for (k, _) in &cal.lines_by_fault {
        let _ = write!(head, " {} |", k.name());
    }
    let _ = writeln!(
        md,
        "{head}\n|---|{}",
        "---|".repeat(cal.lines_by_fault.len())
    );
    for (i, alpha) in bearing_datasets::closed_loop::ALPHAS.iter().enumerate() {
        let mut row = format!("| {alpha:e} |");
        for (_, rows) in &cal.lines_by_fault {
            let r = rows[i];
            let f = r.observed as f64 / r.tests.max(1) as f64;
            let _ = write!(row, " {} / {} = {f:.1e} |", r.observed, r.tests);
        }
        let _ = writeln!(md, "{row}");
    }
    md.push('\n');
}

/// The calibration on healthy measured records cut into 1 s segments.
fn measured_section(
    md: &mut String,
    dirs: &[std::path::PathBuf],
    options: &DiagnosisOptions,
) -> Result<()> {
    let segments = bearing_datasets::closed_loop::score_measured_segments(dirs, 1.0, options)?;
    let _ = writeln!(md, "## Calibration on healthy measured segments\n");
    let names: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    let _ = writeln!(
        md,
        "The healthy-bearing records of {} cut into 1 s segments ({} segments of {} records):\n",
        if names.is_empty() {
            "no directory".to_string()
        } else {
            names.join(", ")
        },
        segments.len(),
        {
            let mut ids: Vec<&str> = segments
                .iter()
                .map(|s| s.entry.id.split('#').next().unwrap_or(""))
                .collect();
            ids.dedup();
            ids.len()
        }
    );
    if segments.is_empty() {
        return Ok(());
    }
    let cal = Calibration::of(&segments, options);
    calibration_rows(md, &cal);
    for s in segments.iter().filter(|s| !s.present().is_empty()) {
        let _ = writeln!(md, "- `{}`: {:?} present", s.entry.id, s.present());
    }
    md.push('\n');
    Ok(())
}

fn power_section(md: &mut String, spec: &SyntheticSpec, cells: &[PowerCell]) {
    let _ = writeln!(md, "## Detection power\n");
    let _ = writeln!(md, "Fraction of faulted records with the true fault present (wrong-class present in parentheses where any):\n");
    let mut head = "| fault | size |".to_string();
    let mut rule = "|---|---|".to_string();
    for s in &spec.snr_db {
        let _ = write!(head, " {s} dB |");
        rule.push_str("---|");
    }
    let _ = writeln!(md, "{head} SNR for 90 % |\n{rule}---|");
    for &fault in &spec.faults {
        for &len in &spec.defect_lengths_m {
            let mut row = format!("| {} | {} |", fault_name(fault), inches(len));
            for &s in &spec.snr_db {
                let c = cells
                    .iter()
                    .find(|c| c.fault == fault && c.length_m == len && c.snr_db == s);
                match c {
                    Some(c) if c.wrong_class > 0 => {
                        let _ = write!(row, " {:.2} ({}) |", c.power(), c.wrong_class);
                    }
                    Some(c) => {
                        let _ = write!(row, " {:.2} |", c.power());
                    }
                    None => row.push_str(" – |"),
                }
            }
            let at = snr_for_power(cells, fault, len, 0.9)
                .map_or("not reached".to_string(), |s| format!("{s:.1} dB"));
            let _ = writeln!(md, "{row} {at} |");
        }
    }
    md.push('\n');
}

fn power_csv(cells: &[PowerCell]) -> String {
    let mut s = "fault,defect_length_m,snr_db,records,found,wrong_class,power\n".to_string();
    for c in cells {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            fault_name(c.fault).replace(' ', "_"),
            c.length_m,
            c.snr_db,
            c.records,
            c.found,
            c.wrong_class,
            c.power()
        );
    }
    s
}

fn figures(spec: &SyntheticSpec, cal: &Calibration, cells: &[PowerCell]) -> Vec<Figure> {
    let mut out = Vec::new();
    for &fault in &spec.faults {
        let mut chart = LineChart::new("SNR (dB)", "probability of \"present\"").y_range(0.0, 1.02);
        for (k, &len) in spec.defect_lengths_m.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = cells
                .iter()
                .filter(|c| c.fault == fault && c.length_m == len)
                .map(|c| (c.snr_db, c.power()))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (x, y) = pts.into_iter().unzip();
            chart = chart.with(Series::line_markers(inches(len), x, y).colour(k));
        }
        let id = format!("power_{}", fault_name(fault).replace(' ', "_"));
        out.push(Figure::line(
            id,
            format!("Detection power, {} spall, by size", fault_name(fault)),
            chart,
        ));
    }
    let diag: Vec<f64> = cal.faults.iter().map(|r| r.alpha).collect();
    let frac = |rows: &[CalibrationRow]| -> Vec<f64> {
        rows.iter()
            .map(|r| (r.observed as f64 / r.tests.max(1) as f64).max(1e-6))
            .collect()
    };
    let chart = LineChart::new("stated level α", "observed fraction ≤ α")
        .log_x(true)
        .log_y(true)
        .with(Series::line("calibrated (observed = α)", diag.clone(), diag.clone()).colour(7))
        .with(Series::line_markers("fault tests", diag.clone(), frac(&cal.faults)).colour(0))
        .with(Series::line_markers("harmonic lines", diag, frac(&cal.lines)).colour(1));
    out.push(Figure::line(
        "calibration",
        "Stated vs observed false-alarm fractions on healthy records (observed floored at 1e-6 for the log axis)",
        chart,
    ));
    out
}

fn html(md: &str) -> String {
    let mut body = String::new();
    let mut in_table = false;
    for line in md.lines() {
        let esc = line
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        let is_row = esc.starts_with('|');
        if in_table && !is_row {
            body.push_str("</table>\n");
            in_table = false;
        }
        if is_row {
            if esc.starts_with("|---") {
                continue;
            }
            if !in_table {
                body.push_str("<table>\n");
                in_table = true;
            }
            let cells: String = esc
                .trim_matches('|')
                .split('|')
                .map(|c| format!("<td>{}</td>", c.trim()))
                .collect();
            let _ = writeln!(body, "<tr>{cells}</tr>");
        } else if let Some(h) = esc.strip_prefix("## ") {
            let _ = writeln!(body, "<h2>{h}</h2>");
        } else if let Some(h) = esc.strip_prefix("# ") {
            let _ = writeln!(body, "<h1>{h}</h1>");
        } else if !esc.is_empty() {
            let _ = writeln!(body, "<p>{}</p>", esc.replace("**", ""));
        }
    }
    if in_table {
        body.push_str("</table>\n");
    }
    let figs: String = [
        "calibration",
        "power_outer_race",
        "power_inner_race",
        "power_ball",
    ]
    .iter()
    .map(|f| format!("<p><img src=\"{f}.svg\" alt=\"{f}\" style=\"max-width:100%\"></p>"))
    .collect();
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>Synthetic benchmark</title>\
         <style>body{{font-family:sans-serif;max-width:1000px;margin:auto}}\
         td{{border:1px solid #ccc;padding:2px 6px}}table{{border-collapse:collapse}}</style>\
         </head><body>{body}{figs}</body></html>\n"
    )
}
