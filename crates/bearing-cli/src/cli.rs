//! Command-line arguments (clap derive).

use std::path::PathBuf;

use bearing_kinematics::RotatingRace;
use bearing_monitor::severity::{MachineClass, MachineGroup, Support, VibrationUnit};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{ArgGroup, Args, Parser, Subcommand, ValueEnum};

/// Simulate rolling-bearing vibration and diagnose bearing faults from vibration records.
#[derive(Debug, Parser)]
#[command(name = "bearing", version, about, propagate_version = true)]
#[command(after_help = "Examples:
  bearing freqs crates/bearing-cli/tests/data/cwru_6205.ron --speed 1797
  bearing simulate fixtures/scenarios/light_load_fce_100.ron -o out.npy --duration 0.5
  bearing analyze rec.npy --fs 12000 --bearing crates/bearing-cli/tests/data/cwru_6205.ron --speed 1797
  bearing sweep crates/bearing-cli/tests/data/sweep_example.ron -o sweep-out")]
pub struct Cli {
    /// More log output on stderr (-v info, -vv debug, -vvv trace). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Less log output (-q errors only, -qq nothing); also hides progress bars.
    #[arg(short, long, action = clap::ArgAction::Count, global = true, conflicts_with = "verbose")]
    pub quiet: u8,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario and write the chosen channels (.npy or .csv) plus OUT.meta.ron.
    Simulate(SimulateArgs),
    /// Statistics, envelope spectrum and characteristic lines of a recorded signal.
    Analyze(AnalyzeArgs),
    /// Fault verdict per fault type (present / absent / inconclusive) of a recorded signal.
    Diagnose(DiagnoseArgs),
    /// Characteristic frequencies of a bearing at a given speed.
    Freqs(FreqsArgs),
    /// Run a parameter grid over a scenario (parallel, resumable, shardable).
    Sweep(SweepArgs),
    /// ISO 20816-3 (ISO 10816-3) vibration severity of a record: velocity RMS and zone A-D.
    Severity(SeverityArgs),
    /// Trend a machine's records over its life: indicators, severity, verdicts, alarms.
    Trend(TrendArgs),
}

/// Output format of a report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// An aligned text table for people.
    Table,
    /// RON.
    Ron,
    /// JSON.
    Json,
    /// CSV (one row per line or frequency).
    Csv,
}

/// The values of `--rotating`: the names of [`RotatingRace`] (owned by bearing-kinematics).
fn rotating_race() -> impl TypedValueParser<Value = RotatingRace> {
    let help = |r: RotatingRace| match r {
        RotatingRace::Inner => "Inner race turns, outer race fixed (CWRU, MFPT, most machines)",
        RotatingRace::Outer => "Outer race turns, inner race fixed (the paper's flywheel)",
    };
    PossibleValuesParser::new(RotatingRace::ALL.map(|r| PossibleValue::new(r.name()).help(help(r))))
        // The parser only lets the names through.
        .map(|name| RotatingRace::from_name(&name).unwrap_or(RotatingRace::Inner))
}

/// Integrator override.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorChoice {
    /// Newmark-β average acceleration with Newton iterations.
    Newmark,
    /// Adaptive Dormand–Prince 5(4).
    Rk45,
}

/// `bearing simulate`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing simulate fixtures/scenarios/light_load_fce_100.ron -o light.npy
  bearing simulate scen.ron -o short.csv --channels t,ax,ay --duration 0.05 --integrator rk45

Channels: t (s), x, y (m), vx, vy (m/s), ax, ay (m/s^2) and whatever else the scenario's
simulation records (the error for an unknown channel lists them). The .npy output is a 2-D float64
array (samples x channels, C order); the CSV output has a header line. OUT.meta.ron beside the
output records the scenario, sample rate, channel names and units and the crate versions.")]
pub struct SimulateArgs {
    /// Scenario file (RON).
    pub scenario: PathBuf,
    /// Output file: .npy or .csv.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Comma-separated channels to write, in order.
    #[arg(long, value_delimiter = ',', default_value = "t,ax,ay")]
    pub channels: Vec<String>,
    /// Override the recorded duration, seconds (after the discarded transient).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Override the integrator.
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorChoice>,
    /// The run's bounds and progress bar.
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Also write a tachometer column `tacho` (0/5 V, N pulses per revolution of the driven race,
    /// from the scenario's speed profile; edges rising over 2 samples) beside `measured`. Only for
    /// a scenario with a `measurement`.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub tacho_ppr: Option<u32>,
}

/// Line estimator of `bearing analyze`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorChoice {
    /// Interpolated peak search (Hann window) within the slip tolerance, with a resolution guard.
    Peak,
    /// Joint least squares of all known lines at their nominal frequencies, weighted by a Hann
    /// window (within 0.2 % of an independent model on the paper's sideband ratios).
    Ls,
    /// The same fit unweighted (off by up to 3 % where lines outside the model leak in).
    LsPlain,
}

/// `bearing analyze`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing analyze cwru_105_ir007_12k_de.npy --fs 12000 --bearing crates/bearing-cli/tests/data/cwru_6205.ron --speed 1797
  bearing analyze sim.npy --fs 1e6 --column 1 --lines fb=142.506,fc=36.058 --band 2000:20000
  bearing analyze rec.csv --fs 48000 --column ax --format json --plot env.svg

Without --band the demodulation band is chosen as `bearing diagnose` chooses it: the fast kurtogram
among the bands at least 3x the highest fault line with its sidebands wide, away from DC and
Nyquist (bearing_diagnosis::select_band). Line amplitudes are read
from the envelope spectrum; each line reports its peak-to-median ratio and whether a neighbouring
line lies within the spectral resolution (such a line is flagged, not trusted).")]
pub struct AnalyzeArgs {
    /// Signal file: .npy (1-D, or 2-D samples x channels) or .csv with a header.
    pub signal: PathBuf,
    /// Sample rate, Hz (may be left out for a `bearing simulate` output with its .meta.ron).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Bearing geometry (RON) for the characteristic lines; needs a speed (--speed, --tacho or
    /// --speed-profile).
    #[arg(long, value_name = "GEOMETRY.ron", conflicts_with = "lines")]
    pub bearing: Option<PathBuf>,
    /// How the speed is known (with --bearing): --speed RPM, --speed auto, --tacho COLUMN or
    /// --speed-profile FILE. A speed that changes (auto, --tacho, --speed-profile) reads the
    /// envelope in orders: the lines of --bearing become fault orders, and --lines NAME=ORDER
    /// are orders of the shaft.
    #[command(flatten)]
    pub speed: SpeedArgs,
    /// Which race turns.
    #[arg(long, value_parser = rotating_race(), default_value = "inner", requires = "bearing")]
    pub rotating: RotatingRace,
    /// Explicit lines instead of a bearing: NAME=HZ,NAME=HZ,... (orders of the shaft through
    /// a changing speed).
    #[arg(long, value_delimiter = ',', value_name = "NAME=HZ")]
    pub lines: Vec<String>,
    /// Demodulation band LO:HI in Hz, or `full` (the whole band, model.md §7); default: the band
    /// chosen by the fast kurtogram.
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Column of a 2-D .npy (0-based index) or of a CSV (index or header name).
    #[arg(long, value_name = "K")]
    pub column: Option<String>,
    /// Sideband families CARRIER:SPACING (line names or Hz), orders 1 and 2, e.g. BSF1:FTF.
    /// Default with --bearing: BSF1:FTF, BSF2:FTF, BPFI:SHAFT; with --lines: none.
    #[arg(long, value_delimiter = ',', value_name = "C:S")]
    pub sidebands: Vec<String>,
    /// Line estimator on the envelope: peak (interpolated peak search within the slip
    /// tolerance, Hann window), ls (Hann-weighted joint least squares at the nominal
    /// frequencies, for simulated signals without slip) or ls-plain (the unweighted fit).
    #[arg(long, value_enum, default_value = "peak")]
    pub estimator: EstimatorChoice,
    /// Slip tolerance of the peak search, as a fraction of each line's frequency.
    #[arg(long, default_value = "0.02")]
    pub slip: f64,
    /// Pre-processing before demodulation: none (default: amplitudes stay in the units of the
    /// signal) or cepstrum pre-whitening (as `bearing diagnose`; removes discrete shaft lines).
    #[arg(long, value_enum, default_value = "none")]
    pub prewhiten: PrewhitenChoice,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Also draw the envelope spectrum with the lines marked, as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Upper frequency of the plot, Hz, or order through a varying speed (default: a little
    /// above the highest line).
    #[arg(long, value_name = "HZ")]
    pub plot_max: Option<f64>,
}

/// Pre-processing before demodulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrewhitenChoice {
    /// Cepstrum pre-whitening: removes discrete shaft and gear lines before demodulation.
    Cepstrum,
    /// None: the record as measured (mean removed).
    None,
}

/// Envelope spectrum kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EnvelopeChoice {
    /// Squared envelope spectrum (Antoni; Randall & Antoni).
    Squared,
    /// Envelope |z| spectrum.
    Plain,
}

/// `--speed`: a constant speed in rpm, or `auto` (estimated from the record).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedValue {
    /// A constant speed, rpm.
    Rpm(f64),
    /// Tracked from the record (bearing_signal::speed_track).
    Auto,
}

fn parse_speed(s: &str) -> Result<SpeedValue, String> {
    if s.eq_ignore_ascii_case("auto") {
        return Ok(SpeedValue::Auto);
    }
    s.trim()
        .parse::<f64>()
        .map(SpeedValue::Rpm)
        .map_err(|_| format!("`{s}` is neither a speed in rpm nor `auto`"))
}

/// How the speed of a record is known (issue 25): one of --speed RPM, --speed auto, --tacho
/// COLUMN (with --ppr) or --speed-profile FILE. Every source but a constant speed runs the
/// diagnosis in the order domain. `bearing diagnose` requires one (its group `speed_source`);
/// `bearing analyze` takes none for explicit lines in Hz.
#[derive(Debug, Clone, Args)]
pub struct SpeedArgs {
    /// Speed of the turning race, rpm; or `auto`: tracked from the record (the ridge of a shaft
    /// order in the time-frequency map, searched within --speed-range).
    #[arg(
        long,
        value_name = "RPM|auto",
        allow_negative_numbers = true,
        value_parser = parse_speed,
        conflicts_with_all = ["tacho", "speed_profile"]
    )]
    pub speed: Option<SpeedValue>,
    /// Tachometer column of the signal file (index or header name): the speed from its pulses.
    #[arg(long, value_name = "COLUMN", conflicts_with = "speed_profile")]
    pub tacho: Option<String>,
    /// Tachometer pulses per revolution.
    #[arg(long, value_name = "N", default_value_t = 1, requires = "tacho")]
    pub ppr: u32,
    /// Tachometer trigger level in the channel's units (default: midway between its extremes).
    #[arg(
        long,
        value_name = "LEVEL",
        allow_negative_numbers = true,
        requires = "tacho"
    )]
    pub tacho_level: Option<f64>,
    /// Speed profile: a (time_s, speed_rpm) table, .csv (columns time_s, speed_rpm) or .ron
    /// ([(0.0, 900.0), (4.0, 1800.0)]); time 0 is the record's first sample.
    #[arg(long, value_name = "FILE")]
    pub speed_profile: Option<PathBuf>,
    /// With --speed auto: the speed range searched, LO:HI rpm.
    #[arg(long, value_name = "LO:HI", default_value = "60:6000")]
    pub speed_range: String,
    /// With --speed auto: the shaft order whose ridge is tracked.
    #[arg(long, value_name = "ORDER", default_value_t = 1.0)]
    pub track_order: f64,
    /// Samples per revolution of the order-domain record (default: chosen so that the
    /// demodulation band is neither filtered nor folded).
    #[arg(long, value_name = "S")]
    pub samples_per_rev: Option<usize>,
}

impl SpeedArgs {
    /// Whether any speed source was given.
    pub fn given(&self) -> bool {
        self.speed.is_some() || self.tacho.is_some() || self.speed_profile.is_some()
    }
}

/// The bounds of a long run (`bearing simulate`, `bearing sweep run`), checked on its plan before
/// it starts, and its progress bar.
#[derive(Debug, Clone, Args)]
pub struct BudgetArgs {
    /// Refuse a run (a sweep: this shard) of more integration steps in total than this (the
    /// plan is checked before it starts).
    #[arg(long, value_name = "N", default_value = "1e10", value_parser = crate::plan::parse_count)]
    pub max_steps: u64,
    /// Refuse a run (a sweep: this shard) that would write more bytes than this.
    #[arg(long, value_name = "BYTES", default_value = "8e9", value_parser = crate::plan::parse_count)]
    pub max_bytes: u64,
    /// Never draw a progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

impl BudgetArgs {
    /// The bounds as [`crate::plan::Limits`].
    pub fn limits(&self) -> crate::plan::Limits {
        crate::plan::Limits {
            max_steps: self.max_steps,
            max_bytes: self.max_bytes,
        }
    }
}

/// `bearing diagnose`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing diagnose fixtures/recordings/cwru_105_ir007_12k_de.npy --fs 12000 --bearing crates/bearing-cli/tests/data/cwru_6205.ron --speed 1797
  bearing diagnose rec.csv --fs 48000 --column ax --bearing 6205.ron --speed 1796 --format json
  bearing diagnose rec.npy --fs 12000 --bearing 6205.ron --speed 1797 --mains 60 --plot ses.svg
  bearing simulate fixtures/scenarios/runup_outer_race.ron -o runup.csv --tacho-ppr 1
  bearing diagnose runup.csv --column measured --tacho tacho --bearing crates/bearing-cli/tests/data/cwru_6205.ron --plot runup.svg
  bearing diagnose runup.csv --column measured --speed auto --speed-range 600:2400 --bearing crates/bearing-cli/tests/data/cwru_6205.ron
  bearing diagnose runup.csv --column measured --speed-profile runup_profile.csv --bearing crates/bearing-cli/tests/data/cwru_6205.ron

A speed that changes (--tacho, --speed-profile, --speed auto) runs the same chain in the order
domain: band chosen on the time record, squared envelope in time, resampled at uniform shaft
angle, fault orders (BPFO/f_r, ...) instead of fault frequencies; the report states the speed
source and range, and --plot also draws the speed (FILE.speed.svg).

One verdict per fault type (outer race, inner race, ball, cage): present, absent or inconclusive,
with the line found, its SNR, the false-alarm probability of the evidence and the reason. The chain
(bearing-diagnosis): mean removal, cepstrum pre-whitening, demodulation band by a restricted fast
kurtogram (or --band), squared envelope spectrum, fault bands trimmed against shaft, mains and the
other families' lines, a stated test per fault type. The JSON output is a documented contract
(README, section Diagnosis).")]
#[command(group(ArgGroup::new("speed_source").args(["speed", "tacho", "speed_profile"]).required(true)))]
pub struct DiagnoseArgs {
    /// Signal file: .npy (1-D, or 2-D samples x channels) or .csv with a header.
    pub signal: PathBuf,
    /// Sample rate, Hz (may be left out for a `bearing simulate` output with its .meta.ron).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Bearing geometry (RON) of the bearing under the sensor.
    #[arg(long, value_name = "GEOMETRY.ron")]
    pub bearing: PathBuf,
    /// How the speed is known: --speed RPM, --speed auto, --tacho COLUMN or --speed-profile FILE.
    #[command(flatten)]
    pub speed: SpeedArgs,
    /// Which race turns.
    #[arg(long, value_parser = rotating_race(), default_value = "inner")]
    pub rotating: RotatingRace,
    /// Column of a 2-D .npy (0-based index) or of a CSV (index or header name).
    #[arg(long, value_name = "K")]
    pub column: Option<String>,
    /// Demodulation band LO:HI in Hz, or `full`; default: the restricted fast kurtogram.
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub band: Option<String>,
    /// Pre-processing before demodulation.
    #[arg(long, value_enum, default_value = "cepstrum")]
    pub prewhiten: PrewhitenChoice,
    /// Mains frequency, Hz (50 or 60): its harmonics become known non-fault lines.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub mains: Option<f64>,
    /// Envelope spectrum kind.
    #[arg(long, value_enum, default_value = "squared")]
    pub envelope: EnvelopeChoice,
    /// Read the kurtogram's band alone: no search of the other bands of its tree (by default
    /// every fault's lines are searched there too, the stated probability corrected for the
    /// bands searched; a fault found only there is inconclusive, never present, and keeps a
    /// fault from being called absent).
    #[arg(long, conflicts_with = "band_support")]
    pub no_band_search: bool,
    /// Let another band of the search call a fault present where the kurtogram's band
    /// supports it (one of its harmonics detected there at the other band's slip). `--band-search`
    /// is the same flag (its name before the search became the default).
    #[arg(long, alias = "band-search")]
    pub band_support: bool,
    /// With --speed RPM: its tolerance, a fraction (0 to 0.2; e.g. 0.04 for a motor's nameplate
    /// speed): the shaft speed is refined from the record's shaft harmonics within
    /// RPM·(1 ± FRACTION) when they stand out at the stated false-alarm rate, else the speed is
    /// kept and every fault band widens by the tolerance. The report states which.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
    pub speed_tolerance: f64,
    /// Also read the raw record's envelope coherence, in the band where the raw record is most
    /// impulsive (finds an impulse train that does not slip, which pre-whitening removes; may
    /// call a fault present only where that band is impulsive, sharing the false-alarm budget).
    #[arg(long)]
    pub raw_envelope: bool,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Also draw the envelope spectrum with the fault bands marked, as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// The ISO severity of the record.
    #[command(flatten)]
    pub severity: SeverityOptions,
}

/// Units of a vibration record: the names of [`VibrationUnit`] (owned by bearing-monitor).
fn vibration_unit() -> impl TypedValueParser<Value = VibrationUnit> {
    PossibleValuesParser::new(VibrationUnit::ALL.map(|u| PossibleValue::new(u.name())))
        // The parser only lets the names through.
        .map(|name| VibrationUnit::from_name(&name).unwrap_or(VibrationUnit::G))
}

/// ISO 10816-3 machine group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GroupChoice {
    /// Group 1: large machines, rated power above 300 kW.
    #[value(name = "1")]
    One,
    /// Group 2: medium machines, 15 kW to 300 kW.
    #[value(name = "2")]
    Two,
}

/// ISO 10816-3 support.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SupportChoice {
    /// Rigid: the lowest natural frequency of machine and support at least 25 % above the main excitation.
    Rigid,
    /// Flexible: any other support.
    Flexible,
}

/// The options of an ISO severity (`diagnose`, `severity`, `trend`).
#[derive(Debug, Clone, Args)]
pub struct SeverityOptions {
    /// Units of the record: g, m/s^2 (acceleration, integrated to velocity) or mm/s, m/s
    /// (velocity). Default: the sidecar's channel `unit`; never guessed (without units the
    /// severity is not computed).
    #[arg(long, value_parser = vibration_unit())]
    pub units: Option<VibrationUnit>,
    /// ISO 10816-3 machine group: 1 (> 300 kW) or 2 (15-300 kW).
    #[arg(long, value_enum, default_value = "2")]
    pub machine_group: GroupChoice,
    /// ISO 10816-3 support of the machine.
    #[arg(long, value_enum, default_value = "rigid")]
    pub support: SupportChoice,
}

impl SeverityOptions {
    /// The machine class of the zone table.
    pub fn class(&self) -> MachineClass {
        MachineClass {
            group: match self.machine_group {
                GroupChoice::One => MachineGroup::Group1,
                GroupChoice::Two => MachineGroup::Group2,
            },
            support: match self.support {
                SupportChoice::Rigid => Support::Rigid,
                SupportChoice::Flexible => Support::Flexible,
            },
        }
    }
}

/// `bearing severity`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing severity fixtures/recordings/cwru_105_ir007_12k_de.npy --fs 12000 --units g --speed 1797
  bearing severity velocity.csv --fs 5000 --column v --units mm/s --speed 450 --machine-group 1 --support flexible

The RMS vibration velocity in 10-1000 Hz (2-1000 Hz below 600 rpm), integrated from acceleration
in the frequency domain, and its zone: A newly commissioned, B unrestricted long-term operation,
C limited operation until remedial action, D severe enough to cause damage. Zone boundaries
(mm/s): group 2 rigid 1.4/2.8/4.5, flexible 2.3/4.5/7.1; group 1 rigid 2.3/4.5/7.1, flexible
3.5/7.1/11.0 (ISO 10816-3:2009 Tables A.1, A.2). Units are never guessed: give --units or a
sidecar channel `unit`.")]
pub struct SeverityArgs {
    /// Signal file: .npy (1-D, or 2-D samples x channels) or .csv with a header.
    pub signal: PathBuf,
    /// Sample rate, Hz (may be left out when a .meta.ron sidecar gives it).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Shaft speed, rpm (chooses the band: 2-1000 Hz below 600 rpm, else 10-1000 Hz).
    #[arg(long, value_name = "RPM", allow_negative_numbers = true)]
    pub speed: f64,
    /// Column of a 2-D .npy (0-based index) or of a CSV (index or header name).
    #[arg(long, value_name = "K")]
    pub column: Option<String>,
    /// The severity's units and machine class.
    #[command(flatten)]
    pub severity: SeverityOptions,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

/// `bearing trend`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing trend records/ -o trend-out --bearing 6205.ron --speed 1797 --fs 12000 --units g
  bearing trend set/manifest.ron -o trend-out --baseline 30

Records: a manifest.ron (its entries give rate, units, speed and bearing) or a folder of .npy/.csv
files (rate and units from each file's .meta.ron sidecar, else --fs and --units; the machine from
--bearing and --speed). Time stamps: the first YYYYMMDDTHHMMSS group (UTC) of each file name,
e.g. pump_20260314T081500.npy. One sample rate and one unit per trend.

Writes OUT/trend.csv, OUT/trend.json and OUT/trend.svg together (atomically). Alarm rule: after
the baseline (median m and robust sigma = 1.4826 MAD of its records), an indicator alarms when one
record lies above m + k1 sigma, or r records in a row above m + k sigma; k1 and k follow from the
false-alarm budget (--false-alarm over --design-records records and all indicators).")]
pub struct TrendArgs {
    /// A manifest.ron, a folder holding one, or a folder of records.
    pub input: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Bearing geometry (RON) of a folder's records.
    #[arg(long, value_name = "GEOMETRY.ron", requires = "speed")]
    pub bearing: Option<PathBuf>,
    /// Speed of the turning race of a folder's records, rpm.
    #[arg(
        long,
        value_name = "RPM",
        allow_negative_numbers = true,
        requires = "bearing"
    )]
    pub speed: Option<f64>,
    /// Which race turns.
    #[arg(long, value_parser = rotating_race(), default_value = "inner")]
    pub rotating: RotatingRace,
    /// Sample rate of records without a sidecar, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Column of multi-column records (0-based).
    #[arg(long, value_name = "K")]
    pub column: Option<usize>,
    /// The baseline: the first N records.
    #[arg(
        long,
        value_name = "N",
        default_value = "20",
        conflicts_with = "baseline_span"
    )]
    pub baseline: usize,
    /// The baseline: records A..B (0-based, B excluded) instead of the first N.
    #[arg(long, value_name = "A:B")]
    pub baseline_span: Option<String>,
    /// Records in a row above m + k sigma that make an alarm.
    #[arg(long, value_name = "R", default_value = "2")]
    pub persistence: usize,
    /// False-alarm budget: probability of any false alarm over --design-records records.
    #[arg(long, value_name = "P", default_value = "0.01")]
    pub false_alarm: f64,
    /// The number of records the false-alarm budget is spent over.
    #[arg(long, value_name = "N", default_value = "1000")]
    pub design_records: usize,
    /// The severity's units and machine class.
    #[command(flatten)]
    pub severity: SeverityOptions,
    /// Never draw a progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

/// `bearing freqs`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  bearing freqs crates/bearing-cli/tests/data/cwru_6205.ron --speed 1797
  bearing freqs crates/bearing-cli/tests/data/paper_mb_er_16k.ron --speed 3600 --rotating outer --format ron

GEOMETRY.ron: (n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.04e-3,
contact_angle_deg: 0.0), optionally with name: \"...\". The manifest of the measured
recordings uses the same fields.")]
pub struct FreqsArgs {
    /// Bearing geometry (RON).
    pub geometry: PathBuf,
    /// Shaft speed, rpm.
    #[arg(long, value_name = "RPM", allow_negative_numbers = true)]
    pub speed: f64,
    /// Which race turns.
    #[arg(long, value_parser = rotating_race(), default_value = "inner")]
    pub rotating: RotatingRace,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

/// `bearing sweep`.
#[derive(Debug, Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Examples:
  bearing sweep crates/bearing-cli/tests/data/sweep_example.ron -o out
  bearing sweep sweep.ron -o out --shard 0/3      # cases 0, 3, 6, ... (0-based K)
  bearing sweep merge out                          # join out/results.shard-*-of-3.csv
  sbatch --array=0-15 examples/slurm/sweep.sbatch sweep.ron out   # K/N from SLURM_ARRAY_*

A rerun with the same output directory skips every case already in OUT/cases/; a killed sweep
loses at most the cases that were running. Cases are numbered in grid order, the first
parameter varying slowest. See crates/bearing-cli/tests/data/sweep_example.ron for the SWEEP.ron format.

Labelled data sets: `records: true` in SWEEP.ron also writes each case's measured record (the
scenario's `measurement` chain, in g; without one the raw ax at output_rate_hz) to
OUT/records/case-NNNNNN.npy and, last, OUT/records/manifest.ron with the truth of every record
(fault, defect size, SNR, speed profile, seed); shards write their records and
records/manifest.shard-K-of-N.ron, `merge` writes records/manifest.ron. Score it with
  cargo xtask diagnose-benchmark --dir OUT/records"
)]
pub struct SweepArgs {
    /// `merge` joins shard tables.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// Sweep definition (RON).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output directory (default: `output` of the sweep file, relative to that file).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Run only cases i with i % N == K (K is 0-based). Default in a Slurm job array A-B[:S]:
    /// K = (SLURM_ARRAY_TASK_ID − MIN) / STEP, N = SLURM_ARRAY_TASK_COUNT; else 0/1.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores; capped at the number of cases of this shard and at
    /// 4 per core). Results do not depend on it.
    #[arg(short, long)]
    pub jobs: Option<usize>,
    /// Write into an output directory that holds other files and no sweep of this project
    /// (by default such a directory is refused, so no user file is overwritten).
    #[arg(long)]
    pub force: bool,
    /// Also write each case's signal to OUT/signals/case-NNNNNN.npy.
    #[arg(long)]
    pub save_signals: bool,
    /// The sweep's (this shard's) bounds and progress bar.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Sub-actions of `bearing sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepAction {
    /// Join shard tables into the table an unsharded run writes (byte for byte), and, for
    /// `records: true`, the shards' record manifests into records/manifest.ron beside it.
    #[command(after_help = "Examples:
  bearing sweep merge out                 # all out/results.shard-K-of-N.csv
  bearing sweep merge out-0 out-1 out-2 -o results.csv")]
    Merge(MergeArgs),
}

/// `bearing sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directories of the shards, or shard tables (.csv) themselves.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Merged table (default: results.csv in the first input directory).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}
