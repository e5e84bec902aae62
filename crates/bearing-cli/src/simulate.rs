//! `bearing simulate`: run a scenario, write the chosen channels and a metadata sidecar.

use std::path::Path;

use anyhow::{bail, Context, Result};
use bearing_dynamics::{
    simulate_channels, simulate_with_sink, IntegratorKind, RunSummary, Sample, Scenario,
};

use crate::cli::{IntegratorChoice, SimulateArgs};
use crate::io::{self, Table};

pub use bearing_dynamics::Channel;

/// Parses a channel list for `scenario`; turns on ball-force recording if a `qJ` is asked for.
pub fn parse_channels(names: &[String], scenario: &mut Scenario) -> Result<Vec<Channel>> {
    Ok(Channel::parse_list(names, scenario)?)
}

/// Runs `scenario` and keeps `channels`; `progress` is advanced per sample when given.
pub fn run_channels(
    scenario: &Scenario,
    channels: &[Channel],
    progress: Option<&indicatif::ProgressBar>,
) -> Result<(Table, RunSummary)> {
    scenario.plan().context("invalid scenario")?;
    let on_sample = |i: usize| {
        if let Some(pb) = progress {
            if i.is_multiple_of(1024) {
                pb.set_position(i as u64);
            }
        }
    };
    let record = simulate_channels(scenario, channels, on_sample).context("simulation failed")?;
    let table = Table {
        names: channels.iter().map(Channel::name).collect(),
        columns: record.columns,
    };
    for (name, col) in table.names.iter().zip(&table.columns) {
        io::check_finite(name, col).context("the simulation diverged")?;
    }
    Ok((table, record.summary))
}

/// Applies the command-line overrides to a scenario and re-validates it.
pub fn apply_overrides(
    scenario: &mut Scenario,
    duration: Option<f64>,
    integrator: Option<IntegratorChoice>,
) -> Result<()> {
    if let Some(d) = duration {
        scenario.duration_s = d;
    }
    if let Some(choice) = integrator {
        scenario.set_integrator_kind(match choice {
            IntegratorChoice::Newmark => IntegratorKind::Newmark,
            IntegratorChoice::Rk45 => IntegratorKind::Rk45,
        });
    }
    scenario
        .validate()
        .context("the scenario with the command-line overrides is invalid")
}

/// The first non-finite value of a streamed run: (channel, sample, value), and how many.
#[derive(Debug, Default)]
struct BadValues {
    first: Option<(usize, usize, f64)>,
    count: u64,
}

/// Largest values of a run, checked against the geometry afterwards.
#[derive(Debug, Default, Clone, Copy)]
pub struct Extremes {
    /// Largest |(x, y)|, m.
    pub displacement_m: f64,
    /// Largest recorded ball force, N (when ball forces were recorded).
    pub ball_force_n: Option<f64>,
}

impl Extremes {
    /// Folds one sample in.
    pub fn observe(&mut self, s: &Sample<'_>) {
        let d = s.x_m[0].hypot(s.x_m[1]);
        if d > self.displacement_m || d.is_nan() {
            self.displacement_m = d;
        }
        if !s.ball_forces_n.is_empty() {
            let q = s.ball_forces_n.iter().copied().fold(0.0, f64::max);
            self.ball_force_n = Some(self.ball_force_n.map_or(q, |m| m.max(q)));
        }
    }

    /// Plausibility warnings (empty when the run is plausible). A ball's deflection is at most
    /// |(x, y)| − ε; a Hertzian contact is a small-deflection model, so a deflection above 1 % of
    /// the ball diameter (or a displacement above the clearance plus that) is outside it.
    pub fn warnings(&self, scenario: &Scenario) -> Vec<String> {
        let g = &scenario.geometry;
        let (db, eps) = (g.ball_diameter_m(), g.radial_clearance_m());
        let limit = PLAUSIBLE_DEFLECTION_FRACTION * db;
        let deflection = (self.displacement_m - eps).max(0.0);
        let k = scenario.contact.load_deflection_factor;
        let q = k * deflection.powf(scenario.contact.exponent);
        let mut w = Vec::new();
        if deflection > limit {
            w.push(format!(
                "largest ball deflection {deflection:.3e} m (contact force up to {q:.3e} N) exceeds \
                 {:.0} % of the ball diameter ({limit:.3e} m): outside the Hertzian \
                 small-deflection range; check contact.load_deflection_factor and the loads",
                100.0 * PLAUSIBLE_DEFLECTION_FRACTION
            ));
        }
        if self.displacement_m > eps + limit {
            w.push(format!(
                "largest displacement {:.3e} m exceeds the clearance plus the largest sensible \
                 deflection ({eps:.3e} m + {limit:.3e} m)",
                self.displacement_m
            ));
        }
        if let Some(qmax) = self.ball_force_n {
            let qlim = k * limit.powf(scenario.contact.exponent);
            if qmax > qlim {
                w.push(format!(
                    "largest recorded ball force {qmax:.3e} N exceeds K * ({limit:.3e} m)^n = \
                     {qlim:.3e} N"
                ));
            }
        }
        w
    }
}

/// Deflection limit of the plausibility check, as a fraction of the ball diameter.
pub const PLAUSIBLE_DEFLECTION_FRACTION: f64 = 0.01;

/// Checks the output paths against the inputs and the plan against the limits.
fn preflight(args: &SimulateArgs, scenario: &Scenario, channels: &[Channel]) -> Result<()> {
    let format = io::SignalFormat::from_path(&args.output)?;
    let plan = scenario.plan()?;
    let cost = crate::plan::cost(scenario, &plan);
    let bytes = crate::plan::signal_bytes(
        cost.samples,
        channels.len() as u64,
        format == io::SignalFormat::Csv,
    );
    let limits = args.budget.limits();
    crate::plan::check(
        "the simulation",
        cost.steps,
        cost.steps_exact,
        cost.seconds,
        bytes,
        &limits,
    )?;
    tracing::info!(
        steps = cost.steps,
        samples = cost.samples,
        bytes,
        estimate_s = cost.seconds,
        "plan"
    );
    Ok(())
}

fn progress_bar(samples: usize, hidden: bool) -> indicatif::ProgressBar {
    if hidden || samples < 20_000 {
        return indicatif::ProgressBar::hidden();
    }
    let pb = crate::output::progress_bar(
        samples as u64,
        "{spinner} simulate [{bar:40}] {percent}% of the record, {elapsed} elapsed, eta {eta}",
    );
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    pb
}

/// Runs `bearing simulate`: the samples are written to a temporary file as they are computed
/// (memory: one sample), and the file and its sidecar are committed together at the end.
pub fn run(args: &SimulateArgs, quiet: bool) -> Result<()> {
    let meta_out = io::meta_path(&args.output);
    io::SignalFormat::from_path(&args.output)?;
    crate::atomic::refuse_overwriting_inputs(
        &[args.output.clone(), meta_out.clone()],
        std::slice::from_ref(&args.scenario),
    )?;
    let mut scenario = Scenario::from_ron_file(&args.scenario)?;
    apply_overrides(&mut scenario, args.duration, args.integrator)
        .with_context(|| format!("{}", args.scenario.display()))?;
    let channels = parse_channels(&args.channels, &mut scenario)?;
    preflight(args, &scenario, &channels)?;
    if scenario.measurement.is_none() && args.tacho_ppr.is_some() {
        bail!(
            "--tacho-ppr needs a scenario with a `measurement` (the tachometer is written beside \
             the measured channel)"
        );
    }
    if scenario.measurement.is_some() {
        return run_measured(args, &scenario, &meta_out);
    }
    let streamed = stream_to_file(args, &scenario, &channels, quiet)?;
    commit_streamed(args, &scenario, &channels, &meta_out, streamed)
}

/// A simulation streamed to a temporary file, not yet committed.
struct Streamed {
    tmp: bearing_io::TempFile,
    data_bytes: u64,
    seconds: f64,
    summary: RunSummary,
    extremes: Extremes,
}

/// Simulates `scenario` and writes `channels` sample by sample to a temporary file of
/// `args.output`'s format (memory: one sample); a write error or a non-finite value ends it.
fn stream_to_file(
    args: &SimulateArgs,
    scenario: &Scenario,
    channels: &[Channel],
    quiet: bool,
) -> Result<Streamed> {
    let plan = scenario.plan()?;
    let names: Vec<String> = channels.iter().map(Channel::name).collect();
    let mut writer = io::SignalWriter::create(&args.output, &names, plan.samples as u64)?;
    let pb = progress_bar(plan.samples, quiet || args.budget.no_progress);
    let started = std::time::Instant::now();
    let mut values = vec![0.0; channels.len()];
    let mut io_error: Option<std::io::Error> = None;
    let mut bad = BadValues::default();
    let mut extremes = Extremes::default();
    let mut sink = |s: &Sample<'_>| {
        for (k, (v, ch)) in values.iter_mut().zip(channels).enumerate() {
            *v = ch.value(s);
            if !v.is_finite() {
                bad.count += 1;
                bad.first.get_or_insert((k, s.index, *v));
            }
        }
        extremes.observe(s);
        if io_error.is_none() {
            if let Err(e) = writer.push(&values) {
                io_error = Some(e);
            }
        }
        if s.index.is_multiple_of(1024) {
            pb.set_position(s.index as u64);
        }
    };
    let summary = simulate_with_sink(scenario, &mut sink).context("simulation failed")?;
    pb.finish_and_clear();
    if let Some(e) = io_error {
        return Err(e).with_context(|| format!("cannot write {}", args.output.display()));
    }
    if let Some((k, i, v)) = bad.first {
        bail!(
            "the simulation diverged: signal {} contains {} non-finite value(s): sample {i} is \
             {v} (try a smaller integrator.dt or rtol)",
            names[k],
            bad.count
        );
    }
    let (tmp, data_bytes) = writer.finish()?;
    Ok(Streamed {
        tmp,
        data_bytes,
        seconds: started.elapsed().as_secs_f64(),
        summary,
        extremes,
    })
}

/// Commits a streamed simulation: the data file and its sidecar (with the run's figures and
/// warnings) together.
fn commit_streamed(
    args: &SimulateArgs,
    scenario: &Scenario,
    channels: &[Channel],
    meta_out: &Path,
    streamed: Streamed,
) -> Result<()> {
    let warnings = streamed.extremes.warnings(scenario);
    for w in &warnings {
        tracing::warn!("implausible result: {w}");
    }
    let run = RunInfo {
        samples: streamed.summary.plan.samples,
        data_bytes: streamed.data_bytes,
        seconds: streamed.seconds,
        warnings: &warnings,
    };
    let rows = RowInfo {
        sample_rate_hz: scenario.output_rate_hz,
        start_s: streamed.summary.plan.record_start_s,
        end_s: streamed.summary.plan.record_end_s,
    };
    let columns = raw_columns(channels);
    let meta = metadata(
        &args.scenario,
        scenario,
        &columns,
        &rows,
        &streamed.summary,
        &run,
    )?;
    let mut files = io::AtomicFiles::new();
    files.stage_file(streamed.tmp, &args.output);
    files.stage(meta_out, meta.as_bytes())?;
    files.commit()?;
    tracing::info!(
        samples = streamed.summary.plan.samples,
        seconds = streamed.seconds,
        out = %args.output.display(),
        "simulate done"
    );
    Ok(())
}

/// `bearing simulate` of a scenario with a `measurement`: the record as the sensor and the DAQ
/// give it, columns `t` (s) and `measured` (m/s²) at the DAQ rate (`--channels` does not apply:
/// the chain measures one axis). The record is held in memory at the simulation rate (one
/// channel), as `simulate_measured` needs it whole for the zero-phase anti-alias filter.
fn run_measured(args: &SimulateArgs, scenario: &Scenario, meta_out: &Path) -> Result<()> {
    if args.channels != ["t", "ax", "ay"] {
        bail!(
            "--channels does not apply to a scenario with a `measurement`: it writes the measured \
             channel (t, measured); remove `measurement` for the raw channels"
        );
    }
    let started = std::time::Instant::now();
    let m = bearing_dynamics::simulate_measured(scenario).context("simulation failed")?;
    let rec = &m.record;
    if let Some((i, v)) = rec.signal.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        bail!("the simulation diverged: sample {i} of the measured record is {v}");
    }
    let mut names = vec!["t".to_string(), "measured".to_string()];
    let tacho = match args.tacho_ppr {
        Some(ppr) => {
            names.push("tacho".into());
            Some(Tacho::of(scenario, ppr, rec.sample_rate_hz)?)
        }
        None => None,
    };
    let mut writer = io::SignalWriter::create(&args.output, &names, rec.signal.len() as u64)?;
    let dt = 1.0 / rec.sample_rate_hz;
    let mut row = Vec::with_capacity(3);
    for (i, v) in rec.signal.iter().enumerate() {
        let t = m.t0_s + i as f64 * dt;
        row.clear();
        row.extend([t, *v]);
        if let Some(k) = &tacho {
            row.push(k.volts(t));
        }
        writer
            .push(&row)
            .with_context(|| format!("cannot write {}", args.output.display()))?;
    }
    let (tmp, data_bytes) = writer.finish()?;
    let run = RunInfo {
        samples: rec.signal.len(),
        data_bytes,
        seconds: started.elapsed().as_secs_f64(),
        warnings: &[],
    };
    let rows = RowInfo {
        sample_rate_hz: rec.sample_rate_hz,
        start_s: m.t0_s,
        end_s: m.t0_s + rec.signal.len().saturating_sub(1) as f64 * dt,
    };
    let columns = [
        ColumnInfo {
            name: "t".into(),
            unit: "s",
            description: "time since the start of the simulation".into(),
        },
        ColumnInfo {
            name: "measured".into(),
            unit: "m/s^2",
            description: format!(
                "acceleration through the measurement chain (signal RMS {:.4e}, noise RMS {:.4e})",
                rec.signal_rms_m_s2, rec.noise_rms_m_s2
            ),
        },
    ];
    let mut columns = Vec::from(columns);
    if let Some(ppr) = args.tacho_ppr {
        columns.push(ColumnInfo {
            name: "tacho".into(),
            unit: "V",
            description: format!(
                "tachometer, {ppr} pulse(s) per revolution of the driven race (0/5 V)"
            ),
        });
    }
    let meta = metadata(&args.scenario, scenario, &columns, &rows, &m.summary, &run)?;
    let mut files = io::AtomicFiles::new();
    files.stage_file(tmp, &args.output);
    files.stage(meta_out, meta.as_bytes())?;
    files.commit()?;
    Ok(())
}

/// A simulated tachometer (issue 25): pulses at every 1/P turn of the driven race, whose angle
/// is (rpm/60) τ(t) with the scenario's warped time τ; each rising and falling edge a linear
/// ramp over 2 samples centred on the exact crossing, so a trigger at 2.5 V finds it to
/// round-off (bearing_signal::tacho interpolates linearly).
struct Tacho {
    warp: Option<bearing_kinematics::TimeWarp>,
    shaft_hz: f64,
    ppr: f64,
    fs_hz: f64,
}

impl Tacho {
    fn of(scenario: &Scenario, ppr: u32, fs_hz: f64) -> Result<Self> {
        Ok(Self {
            warp: scenario.time_warp().context("speed_profile")?,
            shaft_hz: scenario.driven_race_rpm().abs() / 60.0,
            ppr: f64::from(ppr),
            fs_hz,
        })
    }

    /// The channel at simulation time `t_s`, V.
    fn volts(&self, t_s: f64) -> f64 {
        let (turns, factor) = match &self.warp {
            Some(w) => (w.warped(t_s), w.factor(t_s)),
            None => (t_s, 1.0),
        };
        let pulses = self.shaft_hz * turns * self.ppr;
        let pulse_rate = self.shaft_hz * factor * self.ppr;
        let u = pulses - pulses.floor();
        // Seconds since the nearest rising edge (u = 0) and falling edge (u = 1/2).
        let rise = (if u > 0.5 { u - 1.0 } else { u }) / pulse_rate;
        let fall = (u - 0.5) / pulse_rate;
        let ramp = |d: f64| (0.5 + d * self.fs_hz / 2.0).clamp(0.0, 1.0);
        let level = if rise.abs() <= fall.abs() {
            ramp(rise)
        } else {
            ramp(-fall)
        };
        5.0 * level
    }
}

/// The rows of the written table: their rate and the times of the first and last.
struct RowInfo {
    sample_rate_hz: f64,
    start_s: f64,
    end_s: f64,
}

/// What the sidecar records of the run itself.
struct RunInfo<'a> {
    samples: usize,
    data_bytes: u64,
    seconds: f64,
    warnings: &'a [String],
}

/// A RON string literal.
fn ron_str(s: &str) -> String {
    bearing_io::to_ron(s).unwrap_or_else(|_| "\"\"".into())
}

/// A RON number.
fn ron_f64(x: f64) -> String {
    bearing_io::to_ron(&x).unwrap_or_else(|_| "0.0".into())
}

/// The `OUT.meta.ron` sidecar.
/// One column of the written table as the sidecar describes it: name, unit, description.
struct ColumnInfo {
    name: String,
    unit: &'static str,
    description: String,
}

fn raw_columns(channels: &[Channel]) -> Vec<ColumnInfo> {
    channels
        .iter()
        .map(|c| ColumnInfo {
            name: c.name(),
            unit: c.unit(),
            description: c.description(),
        })
        .collect()
}

/// The sidecar: the record's layout (`columns`, the rate and span of `rows`), the run and the
/// scenario.
fn metadata(
    scenario_path: &Path,
    scenario: &Scenario,
    columns: &[ColumnInfo],
    rows: &RowInfo,
    summary: &RunSummary,
    run: &RunInfo<'_>,
) -> Result<String> {
    use std::fmt::Write as _;
    let (q, f) = (ron_str, ron_f64);
    let mut m = String::new();
    let _ = writeln!(
        m,
        "// Written by `bearing simulate`. Read it with ron's unwrap_variant_newtypes extension."
    );
    let _ = writeln!(m, "#![enable(unwrap_variant_newtypes)]");
    let _ = writeln!(m, "(");
    let _ = writeln!(
        m,
        "    scenario_file: {},",
        q(&scenario_path.display().to_string())
    );
    let _ = writeln!(m, "    sample_rate_hz: {},", f(rows.sample_rate_hz));
    let _ = writeln!(m, "    samples: {},", run.samples);
    let _ = writeln!(
        m,
        "    data_bytes: {}, // length of the data file this sidecar commits",
        run.data_bytes
    );
    let _ = writeln!(m, "    record_start_s: {},", f(rows.start_s));
    let _ = writeln!(m, "    record_end_s: {},", f(rows.end_s));
    let _ = writeln!(
        m,
        "    layout: \"rows are samples, columns are channels (float64)\","
    );
    let _ = writeln!(m, "    channels: [");
    for c in columns {
        let _ = writeln!(
            m,
            "        (name: {}, unit: {}, description: {}),",
            q(&c.name),
            q(c.unit),
            q(&c.description)
        );
    }
    let _ = writeln!(m, "    ],");
    write_run_fields(&mut m, summary, run);
    let text = scenario
        .to_ron_string()
        .context("cannot encode the scenario for the metadata")?;
    let _ = write!(m, "    scenario: ");
    for (i, line) in text.lines().enumerate() {
        if i > 0 {
            m.push_str("\n    ");
        }
        m.push_str(line);
    }
    let _ = writeln!(m, ",\n)");
    Ok(m)
}

/// The sidecar's fields on the run: frequencies, integrator statistics, initial state, warnings
/// and versions.
fn write_run_fields(m: &mut String, summary: &RunSummary, run: &RunInfo<'_>) {
    use std::fmt::Write as _;
    let (q, f) = (ron_str, ron_f64);
    let fr = &summary.frequencies;
    let _ = writeln!(
        m,
        "    frequencies_hz: (cage: {}, ball_spin: {}, ball_spin_twice: {}, bpfo: {}, bpfi: {}, varying_compliance: {}),",
        f(fr.cage_hz),
        f(fr.ball_spin_hz),
        f(fr.ball_spin_twice_hz),
        f(fr.bpfo_hz),
        f(fr.bpfi_hz),
        f(fr.varying_compliance_hz)
    );
    let st = &summary.stats;
    let _ = writeln!(
        m,
        "    run: (integrator: {:?}, steps: {}, rejected_steps: {}, newton_iterations: {}, breakpoints: {}, wall_time_s: {}),",
        format!("{:?}", st.integrator),
        st.steps,
        st.rejected_steps,
        st.newton_iterations,
        st.breakpoints,
        f(run.seconds)
    );
    let _ = writeln!(
        m,
        "    initial_x_m: ({}, {}),",
        f(summary.initial_x_m[0]),
        f(summary.initial_x_m[1])
    );
    let _ = writeln!(m, "    theta0_rad: {},", f(summary.theta0_rad));
    let _ = writeln!(m, "    warnings: [");
    for w in run.warnings {
        let _ = writeln!(m, "        {},", q(w));
    }
    let _ = writeln!(m, "    ],");
    let _ = writeln!(
        m,
        "    versions: (bearing_cli: {}, bearing_dynamics: {}, bearing_signal: {}, bearing_kinematics: {}),",
        q(env!("CARGO_PKG_VERSION")),
        q(bearing_dynamics::VERSION),
        q(bearing_signal::VERSION),
        q(bearing_kinematics::VERSION)
    );
}
