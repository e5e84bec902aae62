//! `bearing diagnose`: a verdict per fault type — present, absent or inconclusive — with the
//! evidence behind it, from [`bearing_diagnosis::diagnose`].
//!
//! The record is read as `bearing analyze` reads it ([`crate::record::read_record`]: .npy or
//! CSV, `--column`, the sample rate from `--fs` or the `.meta.ron` sidecar) and the geometry as
//! every subcommand does ([`crate::geometry::load`]). The JSON output is the serialised
//! [`Diagnosis`] (the contract in the README, section Diagnosis); the table is for people.

use anyhow::{Context, Result};
use bearing_diagnosis::{
    BandChoice, Diagnosis, DiagnosisOptions, EnvelopeKind, Machine, Prewhiten, SpeedDiagnosis,
    SpeedSource, Status, Verdict,
};
use bearing_plot::{Figure, LineChart, Series, VLine};

use crate::cli::{DiagnoseArgs, EnvelopeChoice, Format, PrewhitenChoice, SpeedValue};
use crate::io::format_f64;
use crate::output;

/// Checks what `bearing diagnose` can check before reading the record: the plot outputs do not
/// overwrite an input, the bearing file, a given speed and the mains frequency. Returns the
/// bearing's geometry.
fn check_inputs(args: &DiagnoseArgs) -> Result<bearing_kinematics::Geometry> {
    if let Some(p) = &args.plot {
        let mut inputs = vec![
            args.signal.clone(),
            crate::io::meta_path(&args.signal),
            args.bearing.clone(),
        ];
        inputs.extend(args.speed.speed_profile.clone());
        let outputs = [p.clone(), speed_plot_path(p)];
        crate::atomic::refuse_overwriting_inputs(&outputs, &inputs)?;
    }
    let (_, geometry) = crate::geometry::load(&args.bearing)?;
    if let Some(SpeedValue::Rpm(rpm)) = args.speed.speed {
        crate::geometry::speeds(args.rotating, rpm)?;
    }
    if let Some(m) = args.mains {
        if !(m.is_finite() && m > 0.0) {
            anyhow::bail!(
                "--mains {} must be a positive frequency in Hz",
                bearing_kinematics::Num(m)
            );
        }
        Machine {
            geometry,
            speed_rpm: 1.0,
            rotating: args.rotating,
            mains_hz: Some(m),
        }
        .check()
        .context("--mains")?;
    }
    Ok(geometry)
}

/// Runs `bearing diagnose`.
pub fn run(args: &DiagnoseArgs) -> Result<()> {
    let geometry = check_inputs(args)?;
    let record = crate::record::read_record(
        &args.signal,
        args.column.as_deref(),
        args.fs,
        bearing_diagnosis::MIN_SAMPLES,
    )?;
    let options = options(args, record.fs_hz)?;
    let what = format!("{} [{}]", args.signal.display(), record.column);
    let machine = |speed_rpm| Machine {
        geometry,
        speed_rpm,
        rotating: args.rotating,
        mains_hz: args.mains,
    };
    let bearing = (&machine(60.0), &options);
    let speed = crate::speed::resolve(&args.speed, &args.signal, args.fs, &record, Some(bearing))?;
    let severity_rpm = match &speed {
        crate::speed::Speed::Constant { rpm, .. } => *rpm,
        crate::speed::Speed::Varying(v) => {
            let (lo, hi) = v
                .angle
                .rate_range_hz(0.0, record.samples.len() as f64 / record.fs_hz);
            30.0 * (lo + hi)
        }
    };
    // Before the diagnosis takes the buffer: one FFT of the record, freed before the chain runs.
    let severity = crate::severity::report(
        &record.samples,
        record.fs_hz,
        &args.severity,
        record.unit.as_deref(),
        severity_rpm,
        &what,
    );
    match speed {
        crate::speed::Speed::Constant { rpm, source } => {
            crate::geometry::speeds(args.rotating, rpm)?;
            let machine = machine(rpm);
            // The record's buffer is the chain's work space (memory about 4.5x the record, README).
            let d = bearing_diagnosis::diagnose_record(
                record.samples,
                record.fs_hz,
                &machine,
                &options,
            )
            .with_context(|| format!("{}: diagnosis", args.signal.display()))?;
            emit_constant(args, &d, &what, &machine, source, &severity)
        }
        crate::speed::Speed::Varying(v) => {
            run_varying(args, record, &v, &options, &what, machine, &severity)
        }
    }
}

/// The JSON of `bearing diagnose`: the fields of [`Diagnosis`] (or, through a speed change,
/// of [`SpeedDiagnosis`]) unchanged, then `severity` (the ISO 20816-3 severity, or
/// `{"status": "not_computed", "reason": ...}`).
#[derive(serde::Serialize)]
struct WithSeverity<'a, T: serde::Serialize> {
    #[serde(flatten)]
    diagnosis: &'a T,
    severity: &'a bearing_monitor::SeverityReport,
}

/// `bearing diagnose` with a varying speed: the chain in orders
/// ([`bearing_diagnosis::diagnose_varying`]).
fn run_varying(
    args: &DiagnoseArgs,
    record: crate::record::Record,
    v: &crate::speed::Varying,
    options: &DiagnosisOptions,
    what: &str,
    machine: impl Fn(f64) -> Machine,
    severity: &bearing_monitor::SeverityReport,
) -> Result<()> {
    let duration_s = record.samples.len() as f64 / record.fs_hz;
    let m = bearing_diagnosis::orders::machine_at_mid_speed(&machine(1.0), &v.angle, duration_s);
    let sd = bearing_diagnosis::diagnose_varying(
        &record.samples,
        record.fs_hz,
        &m,
        v,
        options,
        args.speed.samples_per_rev,
    )
    .with_context(|| format!("{}: diagnosis in orders", args.signal.display()))?;
    emit_orders(args, &sd, what, &m, (&v.angle, duration_s), severity)
}

/// `FILE.svg` → `FILE.speed.svg`: the speed plot beside the spectrum plot.
pub fn speed_plot_path(p: &std::path::Path) -> std::path::PathBuf {
    p.with_extension("speed.svg")
}

/// The outputs of a constant-speed diagnosis (the format of every release before issue 25;
/// a constant `--speed-profile` adds one line to the table).
fn emit_constant(
    args: &DiagnoseArgs,
    d: &Diagnosis,
    what: &str,
    machine: &Machine,
    source: SpeedSource,
    severity: &bearing_monitor::SeverityReport,
) -> Result<()> {
    let text = match args.format {
        Format::Table => {
            let mut t = table_text(d, what, machine) + &severity_line(severity);
            if let Some(e) = &d.speed_estimate {
                t.insert_str(0, &format!("speed    {}\n", e.reason));
            }
            if source == SpeedSource::Profile {
                t.insert_str(
                    0,
                    &format!(
                        "speed    {} rpm throughout, from --speed-profile (a constant profile: \
                         the constant-speed chain)\n",
                        machine.speed_rpm
                    ),
                );
            }
            t
        }
        Format::Json => output::json(&WithSeverity {
            diagnosis: d,
            severity,
        })?,
        Format::Ron => output::ron_pretty(d)?,
        Format::Csv => csv_text(d),
    };
    if let Some(p) = &args.plot {
        crate::io::write_atomic(p, plot_svg(d, what)?.as_bytes())?;
    }
    output::emit(&text)
}

/// The severity line of the table.
fn severity_line(severity: &bearing_monitor::SeverityReport) -> String {
    format!("\nseverity {}\n", severity.summary())
}

/// The outputs of a diagnosis in orders: the table with the speed lines, JSON/RON with a
/// `speed` object beside the diagnosis's fields, and with `--plot` the order envelope spectrum
/// and the speed (FILE.speed.svg).
fn emit_orders(
    args: &DiagnoseArgs,
    sd: &SpeedDiagnosis,
    what: &str,
    machine: &Machine,
    (angle, duration_s): (&bearing_signal::ShaftAngle, f64),
    severity: &bearing_monitor::SeverityReport,
) -> Result<()> {
    let d = &sd.diagnosis;
    let text = match args.format {
        Format::Table => {
            speed_lines(&sd.speed)
                + &table_text_in(d, what, &order_machine(machine), true)
                + &severity_line(severity)
        }
        Format::Json => output::json(&WithSeverity {
            diagnosis: sd,
            severity,
        })?,
        Format::Ron => output::ron_pretty(sd)?,
        Format::Csv => csv_text(d),
    };
    if let Some(p) = &args.plot {
        let mut files = crate::io::AtomicFiles::new();
        files.stage(
            p,
            plot_svg_axis(d, what, "order (multiples of the shaft speed)")?.as_bytes(),
        )?;
        let speed = crate::speed::plot_svg(angle, duration_s, what, sd.speed.source)?;
        files.stage(&speed_plot_path(p), speed.as_bytes())?;
        files.commit()?;
    }
    output::emit(&text)
}

/// The machine of the order domain as the table prints it: 60 rpm, shaft at 1.
fn order_machine(m: &Machine) -> Machine {
    Machine {
        speed_rpm: 60.0,
        mains_hz: None,
        ..*m
    }
}

/// The lines of the table that state the speed and the order domain (also `bearing analyze`'s).
pub(crate) fn speed_lines(s: &bearing_diagnosis::SpeedReport) -> String {
    let mut out = format!(
        "speed    from {}: {:.1} to {:.1} rpm (mean {:.1})",
        crate::speed::source_name(s.source),
        s.speed_min_rpm,
        s.speed_max_rpm,
        s.speed_mean_rpm
    );
    if let Some(u) = s.uncertainty_rpm {
        out.push_str(&format!(", uncertainty {u:.1} rpm (1 sigma)"));
    }
    if let Some([p, m, r]) = s.tacho_pulses {
        out.push_str(&format!("; {p} pulses, {m} missing, {r} spurious"));
    }
    out.push('\n');
    if let Some(r) = &s.resampling {
        out.push_str(&format!(
            "orders   {:.1} revolutions at {} samples/rev; orders up to {:.1} analysed. Below, \
             every frequency is in orders of the shaft (× shaft speed, shaft = 1; the band is in \
             Hz); mains lines are not orders\n",
            r.revolutions, r.samples_per_rev, r.max_order
        ));
    }
    out
}

/// The diagnosis options of the command line (every other option at its documented default).
fn options(args: &DiagnoseArgs, fs_hz: f64) -> Result<DiagnosisOptions> {
    let band = match &args.band {
        None => BandChoice::Kurtogram,
        Some(b) => {
            let b = crate::record::parse_band(b, fs_hz)?;
            BandChoice::Fixed {
                low_hz: b.low_hz,
                high_hz: b.high_hz,
            }
        }
    };
    Ok(DiagnosisOptions {
        prewhiten: match args.prewhiten {
            PrewhitenChoice::Cepstrum => Prewhiten::Cepstrum,
            PrewhitenChoice::None => Prewhiten::None,
        },
        envelope: match args.envelope {
            EnvelopeChoice::Squared => EnvelopeKind::Squared,
            EnvelopeChoice::Plain => EnvelopeKind::Plain,
        },
        band,
        band_search: !args.no_band_search,
        band_support: args.band_support,
        raw_envelope: args.raw_envelope,
        speed_tolerance: args.speed_tolerance,
        ..DiagnosisOptions::default()
    })
}

fn opt(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "-".into(),
    }
}

fn envelope_name(kind: EnvelopeKind) -> &'static str {
    match kind {
        EnvelopeKind::Squared => "squared",
        EnvelopeKind::Plain => "plain",
    }
}

/// A probability: two decimals from 0.01 up, else in scientific notation.
fn probability(p: f64) -> String {
    if p >= 0.01 {
        format!("{p:.2}")
    } else {
        format!("{p:.1e}")
    }
}

/// "162.0 Hz (-0.12 %)", in orders "3.58 × (+0.00 %)", or "-".
fn line_found(v: &Verdict, orders: bool) -> String {
    let unit = if orders { "×" } else { "Hz" };
    match (v.measured_hz, v.slip) {
        (Some(f), Some(s)) => format!("{f:.2} {unit} ({:+.2} %)", 100.0 * s),
        _ => "-".into(),
    }
}

/// The report for people: the record, the machine, the band and why; one row per fault type.
pub fn table_text(d: &Diagnosis, what: &str, machine: &Machine) -> String {
    table_text_in(d, what, machine, false)
}

/// The record and machine lines of the table in the order domain: every frequency in orders of
/// the shaft (× shaft speed), the band in Hz.
fn order_header(d: &Diagnosis, what: &str, machine: &Machine) -> String {
    let r = &d.record;
    let f = &d.frequencies;
    format!(
        "record   {what}: {} samples at {} Hz = {:.3} s; order resolution {:.3} (× shaft speed)\n\
         machine  {} race turning; fault orders BPFO {:.2}, BPFI {:.2}, BSF {:.2}, FTF {:.2} \
         (× shaft speed)\n",
        r.samples,
        r.samples as f64 / r.duration_s,
        r.duration_s,
        r.resolution_hz,
        machine.rotating.name(),
        f.bpfo_hz,
        f.bpfi_hz,
        f.ball_spin_twice_hz,
        f.cage_hz,
    )
}

/// The table's `machine` line at constant speed: the speed the lines are at (refined from the
/// record when its tolerance was given) and the fault frequencies.
fn machine_line(d: &Diagnosis, machine: &Machine) -> String {
    let f = &d.frequencies;
    let (rpm, rpm_text) = match &d.speed_estimate {
        Some(e) if e.refined => (e.rpm, format!("{:.2}", e.rpm)),
        _ => (machine.speed_rpm, machine.speed_rpm.to_string()),
    };
    format!(
        "machine  {rpm_text} rpm ({} race turning), shaft {:.2} Hz; BPFO {:.2}, BPFI {:.2}, BSF {:.2}, FTF {:.2} Hz{}\n",
        machine.rotating.name(),
        rpm / 60.0,
        f.bpfo_hz,
        f.bpfi_hz,
        f.ball_spin_twice_hz,
        f.cage_hz,
        machine
            .mains_hz
            .map_or(String::new(), |m| format!("; mains {m} Hz"))
    )
}

/// [`table_text`], in orders when `orders` (the fault frequencies, lines found and the orders
/// analysed are orders of the shaft; the band stays in Hz).
fn table_text_in(d: &Diagnosis, what: &str, machine: &Machine, orders: bool) -> String {
    let r = &d.record;
    let b = &d.band;
    let mut s = if orders {
        order_header(d, what, machine)
    } else {
        format!(
            "record   {what}: {} samples at {} Hz = {:.3} s; envelope resolution {:.2} Hz\n",
            r.samples, r.sample_rate_hz, r.duration_s, r.resolution_hz
        )
    };
    if !orders {
        s.push_str(&machine_line(d, machine));
    }
    let level = match (b.level, b.kurtosis) {
        (Some(l), Some(k)) => format!(", level {l:.1}, spectral kurtosis {k:.2}"),
        _ => String::new(),
    };
    s.push_str(&format!(
        "band     {:.1}-{:.1} Hz, chosen by {}{level}: {}\n",
        b.low_hz, b.high_hz, b.chosen_by, b.reason
    ));
    s.push_str(&method_line(d, orders));
    let rows = verdict_rows(d, orders);
    s.push_str(&output::text_table(
        &[
            "fault",
            "verdict",
            if orders {
                "nominal order"
            } else {
                "nominal Hz"
            },
            "line found",
            "SNR dB",
            "false alarm",
            "why",
        ],
        &rows,
        &[false, false, true, true, true, true, false],
    ));
    s
}

/// The table's method line: pre-whitening, envelope, what else is read, the stated test.
fn method_line(d: &Diagnosis, orders: bool) -> String {
    // What the squared-envelope chain reads beside the pre-whitened record (lib.rs,
    // `searched_outcome`); the plain envelope and the order domain read one spectrum.
    let coherence = d.options.raw_envelope
        && d.options.prewhiten == Prewhiten::Cepstrum
        && d.options.envelope == EnvelopeKind::Squared
        && !orders;
    let searched = d.options.band_search
        && d.options.envelope == EnvelopeKind::Squared
        && d.kurtogram.is_some()
        && !orders;
    format!(
        "method   pre-whitening {}, {} envelope spectrum (Hann){}{}; present needs {} agreeing \
         harmonics and a false-alarm probability <= {:.0e}\n\n",
        match d.options.prewhiten {
            Prewhiten::Cepstrum => "cepstrum",
            Prewhiten::None => "none",
        },
        envelope_name(d.options.envelope),
        if coherence {
            ", beside the raw record's envelope coherence in its most impulsive band"
        } else {
            ""
        },
        match (searched, d.options.band_support) {
            (false, _) => "",
            (true, false) =>
                "; every band of the kurtogram's tree searched too (evidence, never \
                              a present verdict by itself)",
            (true, true) =>
                "; every band of the kurtogram's tree searched too (present where \
                             the kurtogram's band supports it)",
        },
        d.options.min_harmonics,
        d.options.fault_false_alarm
    )
}

/// One table row per verdict.
fn verdict_rows(d: &Diagnosis, orders: bool) -> Vec<Vec<String>> {
    d.verdicts
        .iter()
        .map(|v| {
            vec![
                v.fault.name().to_owned(),
                match v.status {
                    Status::Present => "PRESENT".to_owned(),
                    s => s.name().to_owned(),
                },
                format!("{:.2}", v.fundamental_hz),
                line_found(v, orders),
                opt(v.snr_db, 1),
                probability(v.false_alarm_probability),
                v.reason.clone(),
            ]
        })
        .collect()
}

/// One row per fault type.
pub fn csv_text(d: &Diagnosis) -> String {
    let mut s = String::from(
        "fault,status,fundamental_hz,measured_hz,slip,snr_db,false_alarm_probability,\
         agreeing_harmonics,band_low_hz,band_high_hz,reason\n",
    );
    let num = |x: Option<f64>| x.map_or(String::new(), format_f64);
    for v in &d.verdicts {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            v.fault.name(),
            v.status.name(),
            format_f64(v.fundamental_hz),
            num(v.measured_hz),
            num(v.slip),
            num(v.snr_db.filter(|x| x.is_finite())),
            format_f64(v.false_alarm_probability),
            v.harmonics.iter().filter(|h| h.agrees).count(),
            format_f64(d.band.low_hz),
            format_f64(d.band.high_hz),
            output::csv_field(&v.reason)
        ));
    }
    s
}

/// The envelope spectrum up to a little above the highest fault band, each family's bands drawn
/// as markers on the spectrum (one colour per family), the lines of the faults found present as
/// labelled vertical lines.
pub fn plot_svg(d: &Diagnosis, what: &str) -> Result<String> {
    plot_svg_axis(d, what, "frequency (Hz)")
}

/// [`plot_svg`] with the frequency axis labelled `x_label` (orders in the order domain).
pub fn plot_svg_axis(d: &Diagnosis, what: &str, x_label: &str) -> Result<String> {
    let es = &d.envelope_spectrum;
    let df = es.axis.bin_width_hz();
    let top = d
        .verdicts
        .iter()
        .flat_map(|v| &v.harmonics)
        .flat_map(|h| std::iter::once(&h.line).chain(&h.sidebands))
        .map(|l| l.band_hz[1])
        .fold(50.0, f64::max);
    let max_hz = (1.1 * top).min(0.5 * d.record.sample_rate_hz);
    let n = ((max_hz / df) as usize + 1).min(es.amplitude.len());
    let f: Vec<f64> = (0..n).map(|k| k as f64 * df).collect();
    let a = es.amplitude[..n].to_vec();
    let mut chart = LineChart::new(x_label, "envelope spectrum (units of the signal²)")
        .with(Series::line("envelope spectrum (Hann)", f, a))
        .log_y(true)
        .x_range(0.0, max_hz);
    let mut marks = Vec::new();
    for v in &d.verdicts {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for h in &v.harmonics {
            for l in std::iter::once(&h.line).chain(&h.sidebands) {
                if l.masked_by.is_some() || l.band_hz[1] <= l.band_hz[0] {
                    continue;
                }
                for k in es.bin_range(l.band_hz[0], l.band_hz[1]).filter(|&k| k < n) {
                    x.push(k as f64 * df);
                    y.push(es.amplitude[k]);
                }
            }
            if v.status == Status::Present && h.agrees {
                if let Some(m) = h.line.metrics.and_then(|m| m.peak_hz) {
                    let name = v.fault.line_name();
                    marks.push(VLine::new(m, format!("{}×{name} PRESENT", h.line.harmonic)));
                }
            }
        }
        let label = format!("{} bands ({})", v.fault.name(), v.status.name());
        chart = chart.with(Series::markers(label, x, y));
    }
    let caption = format!(
        "The {} envelope spectrum of {what}, band {:.0}–{:.0} Hz ({}); present: {}",
        envelope_name(d.options.envelope),
        d.band.low_hz,
        d.band.high_hz,
        d.band.chosen_by,
        match d.present() {
            p if p.is_empty() => "none".to_owned(),
            p => p.iter().map(|f| f.name()).collect::<Vec<_>>().join(", "),
        }
    );
    let chart = chart.with_vlines(marks);
    Ok(Figure::line("diagnosis", caption, chart).to_svg()?)
}
