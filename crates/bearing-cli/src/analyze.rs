//! `bearing analyze`: statistics, envelope spectrum in a given or kurtogram-chosen band, the
//! characteristic lines with amplitudes and peak-to-median ratios, and sideband ratios.
//!
//! The analysis is [`bearing_diagnosis::analysis::analyze_record`] (the known-line set, the line
//! and sideband readings and the report); this module turns the arguments into its request and
//! formats the report (table, CSV, JSON, RON) and the plot.

use anyhow::{bail, Context, Result};
use bearing_diagnosis::analysis::{
    analyze_record, analyze_record_in_orders, AnalysisRequest, LineEstimator, RecordInput,
};
pub use bearing_diagnosis::analysis::{
    AnalyzeReport, BandReport, LineReport, NamedLine, SidebandReport, SidebandSpec, StatsReport,
};
use bearing_diagnosis::{BandChoice, Machine, Prewhiten, SpeedSource};

use crate::cli::{AnalyzeArgs, EstimatorChoice, Format, PrewhitenChoice};
use crate::io::{self, format_f64};
use crate::output;
use crate::plot::{envelope_svg, Family, LineLike};
use crate::speed::Speed;

impl LineLike for NamedLine {
    fn hz(&self) -> f64 {
        self.hz
    }
    fn label(&self) -> String {
        self.name.clone()
    }
}

/// The lines of `--lines NAME=HZ,...`.
fn parse_lines(specs: &[String]) -> Result<Vec<NamedLine>> {
    let mut out: Vec<NamedLine> = Vec::new();
    for s in specs {
        // User text is echoed as a short excerpt (a 300-digit number is not printed back).
        let q = crate::output::excerpt(s);
        let (name, hz) = s
            .split_once('=')
            .with_context(|| format!("--lines \"{q}\": expected NAME=HZ"))?;
        let hz: f64 = hz.trim().parse().with_context(|| {
            format!(
                "--lines \"{q}\": \"{}\" is not a number",
                crate::output::excerpt(hz)
            )
        })?;
        if !(hz.is_finite() && hz > 0.0) {
            bail!("--lines \"{q}\": the frequency must be positive");
        }
        let name = name.trim().to_owned();
        if name.is_empty() || out.iter().any(|l| l.name == name) {
            bail!("--lines \"{q}\": names must be non-empty and unique");
        }
        out.push(NamedLine { name, hz });
    }
    Ok(out)
}

/// A frequency of `--sidebands`: a line name or a number of Hz.
fn resolve_freq(s: &str, lines: &[NamedLine]) -> Result<f64> {
    let q = crate::output::excerpt(s);
    if let Some(l) = lines.iter().find(|l| l.name.eq_ignore_ascii_case(s.trim())) {
        return Ok(l.hz);
    }
    let hz: f64 = s.trim().parse().with_context(|| {
        let names: Vec<&str> = lines.iter().map(|l| l.name.as_str()).collect();
        format!(
            "--sidebands: \"{q}\" is neither a line name ({}) nor a number of Hz",
            names.join(", ")
        )
    })?;
    if !(hz.is_finite() && hz > 0.0) {
        bail!("--sidebands: \"{q}\" must be a positive frequency");
    }
    Ok(hz)
}

/// The lines to look for, the sideband families, and the machine when `--bearing` is given
/// (its cage and shaft harmonics enter the resolution guard and the least-squares model).
fn targets(
    args: &AnalyzeArgs,
    rpm: Option<f64>,
) -> Result<(Option<Machine>, Vec<NamedLine>, Vec<SidebandSpec>)> {
    let Some(g) = &args.bearing else {
        let lines = parse_lines(&args.lines)?;
        let fam = families_of(&args.sidebands, &lines)?;
        return Ok((None, lines, fam));
    };
    let (_, geometry) = crate::geometry::load(g)?;
    let speed = rpm.context(
        "--bearing needs a speed: --speed RPM|auto, --tacho COLUMN or --speed-profile FILE",
    )?;
    let speeds = crate::geometry::speeds(args.rotating, speed)?;
    let machine = Machine {
        geometry,
        speed_rpm: speed,
        rotating: args.rotating,
        mains_hz: None,
    };
    let lines: Vec<NamedLine> = crate::geometry::lines(&geometry, &speeds)
        .into_iter()
        .map(|l| NamedLine {
            name: l.name,
            hz: l.hz,
        })
        .collect();
    let mut all = lines.clone();
    all.push(NamedLine {
        name: "SHAFT".into(),
        hz: speeds.relative_hz(),
    });
    let fam = if args.sidebands.is_empty() {
        vec![
            "BSF1:FTF".to_owned(),
            "BSF2:FTF".into(),
            "BPFI:SHAFT".into(),
        ]
    } else {
        args.sidebands.clone()
    };
    let families = families_of(&fam, &all)?;
    Ok((Some(machine), lines, families))
}

/// The demodulation band asked for: the restricted fast kurtogram by default (as `bearing
/// diagnose`), or `--band`.
fn band_choice(args: &AnalyzeArgs, fs: f64) -> Result<BandChoice> {
    Ok(match &args.band {
        None => BandChoice::Kurtogram,
        Some(b) => {
            let b = crate::record::parse_band(b, fs)?;
            BandChoice::Fixed {
                low_hz: b.low_hz,
                high_hz: b.high_hz,
            }
        }
    })
}

/// The speed of `bearing analyze`: none (explicit lines in Hz), or resolved as `bearing
/// diagnose` resolves it ([`crate::speed::resolve`]).
fn speed_of(args: &AnalyzeArgs, record: &crate::record::Record) -> Result<Option<Speed>> {
    if !args.speed.given() {
        return Ok(None);
    }
    let speed = crate::speed::resolve(&args.speed, &args.signal, args.fs, record, None)?;
    if matches!(speed, Speed::Constant { .. }) && args.bearing.is_none() {
        bail!("a constant speed needs --bearing (the lines of --lines are in Hz)");
    }
    Ok(Some(speed))
}

/// Runs `bearing analyze`.
pub fn run(args: &AnalyzeArgs) -> Result<()> {
    if let Some(p) = &args.plot {
        let mut inputs = vec![args.signal.clone(), io::meta_path(&args.signal)];
        inputs.extend(args.bearing.iter().cloned());
        inputs.extend(args.speed.speed_profile.iter().cloned());
        crate::atomic::refuse_overwriting_inputs(std::slice::from_ref(p), &inputs)?;
    }
    let record = crate::record::read_record(&args.signal, args.column.as_deref(), args.fs, 256)?;
    if !(args.slip.is_finite() && (0.0..0.5).contains(&args.slip)) {
        bail!(
            "--slip {} must lie in [0, 0.5)",
            bearing_kinematics::Num(args.slip)
        );
    }
    let speed = speed_of(args, &record)?;
    let (rpm, varying, profile) = match speed {
        None => (None, None, false),
        Some(Speed::Constant { rpm, source }) => (Some(rpm), None, source == SpeedSource::Profile),
        // In orders: the machine at 60 rpm, its shaft at order 1.
        Some(Speed::Varying(v)) => (Some(60.0), Some(v), false),
    };
    let (machine, lines, families) = targets(args, rpm)?;
    let fs = record.fs_hz;
    if varying.is_none() {
        if let Some(l) = lines.iter().find(|l| l.hz >= 0.5 * fs) {
            bail!(
                "line {} at {} Hz lies above the Nyquist frequency {} Hz",
                l.name,
                l.hz,
                0.5 * fs
            );
        }
    }
    let request = AnalysisRequest {
        lines: &lines,
        families: &families,
        machine: machine.as_ref(),
        estimator: match args.estimator {
            EstimatorChoice::Ls => LineEstimator::WeightedLeastSquares,
            EstimatorChoice::LsPlain => LineEstimator::LeastSquares,
            EstimatorChoice::Peak => LineEstimator::PeakSearch,
        },
        slip: args.slip,
        band: band_choice(args, fs)?,
        prewhiten: match args.prewhiten {
            PrewhitenChoice::Cepstrum => Prewhiten::Cepstrum,
            PrewhitenChoice::None => Prewhiten::None,
        },
    };
    let input = RecordInput {
        signal: args.signal.display().to_string(),
        column: record.column,
        samples: record.samples,
        sample_rate_hz: fs,
    };
    let mut analysis = match &varying {
        None => analyze_record(input, &request)?,
        Some(v) => analyze_record_in_orders(input, &request, v, args.speed.samples_per_rev)?,
    };
    emit(
        args,
        &mut analysis,
        &lines,
        profile.then_some(rpm).flatten(),
    )
}

/// The outputs of `bearing analyze`; `constant_profile`: the speed of a constant
/// `--speed-profile`, stated in the table.
fn emit(
    args: &AnalyzeArgs,
    analysis: &mut bearing_diagnosis::analysis::Analysis,
    lines: &[NamedLine],
    constant_profile: Option<f64>,
) -> Result<()> {
    let report = &mut analysis.report;
    match &args.band {
        Some(b) if b.trim().eq_ignore_ascii_case("full") => {
            report.band.chosen_by = "--band full".into()
        }
        Some(_) => report.band.chosen_by = "--band".into(),
        None => {}
    }
    let text = match args.format {
        Format::Table => {
            let mut t = table_text(report);
            if let Some(rpm) = constant_profile {
                t.insert_str(
                    0,
                    &format!(
                        "speed {rpm} rpm throughout, from --speed-profile (a constant profile)\n"
                    ),
                );
            }
            t
        }
        Format::Ron => output::ron_pretty(report)?,
        Format::Json => output::json(report)?,
        Format::Csv => csv_text(report),
    };
    if let Some(p) = &args.plot {
        plot(p, analysis, lines, args.plot_max)?;
    }
    output::emit(&text)
}

/// Writes the envelope-spectrum plot of `analysis` to `path`.
fn plot(
    path: &std::path::Path,
    analysis: &bearing_diagnosis::analysis::Analysis,
    lines: &[NamedLine],
    plot_max: Option<f64>,
) -> Result<()> {
    let report = &analysis.report;
    let families: Vec<Family<'_>> = report
        .sidebands
        .iter()
        .map(|sb| Family {
            name: &sb.name,
            carrier_hz: sb.carrier_hz,
            spacing_hz: sb.spacing_hz,
        })
        .collect();
    let caption = format!(
        "Envelope spectrum of {} [{}], band {:.0}–{:.0} Hz ({})",
        report.signal,
        report.column,
        report.band.low_hz,
        report.band.high_hz,
        report.band.chosen_by
    );
    // Through a varying speed the envelope spectrum's axis is in orders of the shaft.
    let x_label = match report.speed {
        Some(_) => "order (× shaft speed)",
        None => "frequency (Hz)",
    };
    let svg = envelope_svg(
        &analysis.spectrum,
        lines,
        &families,
        caption,
        plot_max,
        x_label,
    )?;
    io::write_atomic(path, svg.as_bytes())?;
    Ok(())
}

/// The sideband families of `--sidebands CARRIER:SPACING,...`.
fn families_of(specs: &[String], lines: &[NamedLine]) -> Result<Vec<SidebandSpec>> {
    specs
        .iter()
        .map(|s| {
            let (c, sp) = s
                .split_once(':')
                .with_context(|| format!("--sidebands {s:?}: expected CARRIER:SPACING"))?;
            Ok(SidebandSpec {
                name: format!("{}±{}", c.trim(), sp.trim()),
                carrier_hz: resolve_freq(c, lines)?,
                spacing_hz: resolve_freq(sp, lines)?,
            })
        })
        .collect()
}

fn opt(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "-".into(),
    }
}

fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    format!("{x:.4e}")
}

fn table_text(r: &AnalyzeReport) -> String {
    let mut s = String::new();
    let orders = r.speed.is_some();
    let unit = if orders { "orders" } else { "Hz" };
    if let Some(sp) = &r.speed {
        s.push_str(&crate::diagnose::speed_lines(sp));
    }
    s.push_str(&format!(
        "signal {} [{}]: {} samples at {} Hz = {:.3} s\n",
        r.signal, r.column, r.samples, r.sample_rate_hz, r.duration_s
    ));
    let st = &r.statistics;
    s.push_str(&format!(
        "statistics (units of the signal): RMS {}  peak {}  crest {}  kurtosis {}  mean {}\n",
        sig(st.rms),
        sig(st.peak),
        opt(st.crest_factor, 3),
        opt(st.kurtosis, 3),
        sig(st.mean)
    ));
    let b = &r.band;
    s.push_str(&format!(
        "demodulation band {:.1}-{:.1} Hz, chosen by {}",
        b.low_hz, b.high_hz, b.chosen_by
    ));
    if let (Some(l), Some(k)) = (b.kurtogram_level, b.kurtogram_kurtosis) {
        s.push_str(&format!(" (level {l:.2}, spectral kurtosis {k:.2})"));
    }
    s.push_str(&format!(
        "\n{}envelope spectrum: Hann window, amplitude-scaled, resolution {:.3} {unit}\n\n",
        if orders { "order " } else { "" },
        r.envelope_resolution_hz
    ));
    if !r.lines.is_empty() {
        s.push_str(&lines_table(&r.lines, unit));
    }
    if !r.sidebands.is_empty() {
        s.push('\n');
        s.push_str(&sidebands_table(&r.sidebands, unit));
        s.push_str("R_L = A(c-2s)/A(c-s), R_U = A(c+2s)/A(c+s) (Chen et al. 2022); a NO means a neighbouring known line lies within the resolution: do not trust that number.\n");
    }
    s
}

/// The table of the characteristic lines.
fn lines_table(lines: &[LineReport], unit: &str) -> String {
    let rows: Vec<Vec<String>> = lines
        .iter()
        .map(|l| {
            vec![
                l.name.clone(),
                format!("{:.3}", l.nominal_hz),
                format!("{:.3}", l.measured_hz),
                sig(l.amplitude),
                opt(l.peak_to_median, 1),
                if l.resolved {
                    "yes".into()
                } else {
                    "NO".into()
                },
                l.estimator.clone(),
            ]
        })
        .collect();
    output::text_table(
        &[
            "line",
            &format!("nominal {unit}"),
            &format!("found {unit}"),
            "amplitude",
            "peak/median",
            "resolved",
            "estimator",
        ],
        &rows,
        &[false, true, true, true, true, false, false],
    )
}

/// The table of the sideband families.
fn sidebands_table(sidebands: &[SidebandReport], unit: &str) -> String {
    let rows: Vec<Vec<String>> = sidebands
        .iter()
        .map(|f| {
            vec![
                f.name.clone(),
                format!("{:.3}", f.carrier_hz),
                format!("{:.3}", f.spacing_hz),
                sig(f.lower_amplitudes[1]),
                sig(f.lower_amplitudes[0]),
                sig(f.carrier_amplitude),
                sig(f.upper_amplitudes[0]),
                sig(f.upper_amplitudes[1]),
                opt(f.r_lower, 3),
                opt(f.r_upper, 3),
                if f.resolved {
                    "yes".into()
                } else {
                    "NO".into()
                },
                f.estimator.clone(),
            ]
        })
        .collect();
    output::text_table(
        &[
            "family",
            &format!("carrier {unit}"),
            &format!("spacing {unit}"),
            "A(c-2s)",
            "A(c-s)",
            "A(c)",
            "A(c+s)",
            "A(c+2s)",
            "R_L",
            "R_U",
            "resolved",
            "estimator",
        ],
        &rows,
        &[
            false, true, true, true, true, true, true, true, true, true, false, false,
        ],
    )
}

fn csv_text(r: &AnalyzeReport) -> String {
    let mut s = String::from(
        "kind,name,frequency_hz,measured_hz,value,peak_to_median,resolved,estimator\n",
    );
    let st = &r.statistics;
    for (n, v) in [
        ("rms", Some(st.rms)),
        ("peak", Some(st.peak)),
        ("crest_factor", st.crest_factor),
        ("kurtosis", st.kurtosis),
        ("mean", Some(st.mean)),
    ] {
        s.push_str(&format!(
            "stat,{n},,,{},,,\n",
            format_f64(v.unwrap_or(f64::NAN))
        ));
    }
    s.push_str(&format!(
        "band,{},{},{},,,,\n",
        output::csv_field(&r.band.chosen_by),
        format_f64(r.band.low_hz),
        format_f64(r.band.high_hz)
    ));
    for l in &r.lines {
        s.push_str(&format!(
            "line,{},{},{},{},{},{},{}\n",
            output::csv_field(&l.name),
            format_f64(l.nominal_hz),
            format_f64(l.measured_hz),
            format_f64(l.amplitude),
            format_f64(l.peak_to_median.unwrap_or(f64::NAN)),
            l.resolved,
            output::csv_field(&l.estimator)
        ));
    }
    for f in &r.sidebands {
        for (kind, v) in [("R_L", f.r_lower), ("R_U", f.r_upper)] {
            s.push_str(&format!(
                "{kind},{},{},,{},,{},{}\n",
                output::csv_field(&f.name),
                format_f64(f.carrier_hz),
                format_f64(v.unwrap_or(f64::NAN)),
                f.resolved,
                output::csv_field(&f.estimator)
            ));
        }
    }
    s
}
