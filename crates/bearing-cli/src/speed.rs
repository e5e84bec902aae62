//! The speed of a record as the command line gives it (issue 25): `--speed RPM` (constant),
//! `--speed auto` (tracked from the record, [`bearing_signal::speed_track`]), `--tacho COLUMN
//! --ppr N` (a tachometer column of the same file, [`bearing_signal::tacho`]) or
//! `--speed-profile FILE` (a table read by [`bearing_io::read_speed_table`]). A profile whose
//! every point has the same speed is that constant speed: the constant-speed chain runs, bit
//! for bit, as `bearing_kinematics::TimeWarp` treats `SpeedProfile::Constant`.

use anyhow::{bail, Context, Result};
use bearing_diagnosis::{DiagnosisOptions, Machine, SpeedInput, SpeedSource};
use bearing_plot::{Figure, LineChart, Series};
use bearing_signal::{ShaftAngle, TachoOptions, TrackOptions};

use crate::cli::{SpeedArgs, SpeedValue};

pub use bearing_diagnosis::{ResolvedSpeed as Speed, VaryingSpeed as Varying};

/// Resolves the speed arguments for `record` (the analysed column of `signal`, whose sample
/// rate was given as `fs`): the files are read here, the speed by
/// [`bearing_diagnosis::resolve_speed`]; with `bearing` (the machine and the diagnosis
/// options), `--speed auto` also searches the envelope for the bearing's race fault trains
/// ([`bearing_diagnosis::resolve_speed_for_machine`]).
pub fn resolve(
    args: &SpeedArgs,
    signal: &std::path::Path,
    fs: Option<f64>,
    record: &crate::record::Record,
    bearing: Option<(&Machine, &DiagnosisOptions)>,
) -> Result<Speed> {
    let (fs_hz, record) = (record.fs_hz, &record.samples[..]);
    if let Some(path) = &args.speed_profile {
        let table = bearing_io::read_speed_table(path)?;
        return bearing_diagnosis::resolve_speed(&SpeedInput::Profile(&table), record, fs_hz)
            .with_context(|| format!("{}: speed profile", path.display()));
    }
    if let Some(column) = &args.tacho {
        let tacho = crate::record::read_record(signal, Some(column), fs, 3)?;
        let input = SpeedInput::Tachometer {
            samples: &tacho.samples,
            fs_hz: tacho.fs_hz,
            options: TachoOptions {
                pulses_per_rev: args.ppr,
                trigger_level: args.tacho_level,
                ..TachoOptions::default()
            },
        };
        let speed = bearing_diagnosis::resolve_speed(&input, record, fs_hz)
            .with_context(|| format!("{} column {column}: tachometer", signal.display()))?;
        if let Speed::Varying(v) = &speed {
            if let Some([p, m, r]) = v.tacho_pulses {
                tracing::info!(pulses = p, missing = m, spurious = r, "tachometer");
            }
        }
        return Ok(speed);
    }
    match args.speed {
        Some(SpeedValue::Rpm(rpm)) => Ok(Speed::Constant {
            rpm,
            source: SpeedSource::Constant,
        }),
        Some(SpeedValue::Auto) => {
            let (lo, hi) = parse_range(&args.speed_range)?;
            let options = TrackOptions {
                order: args.track_order,
                min_rpm: lo,
                max_rpm: hi,
                ..TrackOptions::default()
            };
            let input = SpeedInput::Tracked(options);
            let speed = match bearing {
                Some((machine, o)) => {
                    bearing_diagnosis::resolve_speed_for_machine(&input, record, fs_hz, machine, o)
                }
                None => bearing_diagnosis::resolve_speed(&input, record, fs_hz),
            }
            .with_context(|| format!("{}: --speed auto", signal.display()))?;
            if let Speed::Varying(v) = &speed {
                tracing::info!(
                    uncertainty_rpm = v.uncertainty_rpm,
                    set_by = v.fault_lock.map_or("shaft line", |l| l.fault.name()),
                    "speed tracked from the record"
                );
            }
            Ok(speed)
        }
        None => bail!(
            "give the speed: --speed RPM, --speed auto, --tacho COLUMN or --speed-profile FILE"
        ),
    }
}

/// `LO:HI` rpm, 0 < LO < HI.
fn parse_range(s: &str) -> Result<(f64, f64)> {
    let bad = || anyhow::anyhow!("--speed-range `{s}` must be LO:HI in rpm with 0 < LO < HI");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// The name of a speed source as the reports print it.
pub fn source_name(s: SpeedSource) -> &'static str {
    match s {
        SpeedSource::Constant => "--speed (constant)",
        SpeedSource::Profile => "--speed-profile",
        SpeedSource::Tachometer => "--tacho",
        SpeedSource::Tracked => "--speed auto (tracked from the record)",
    }
}

/// The speed over the record as an SVG line chart (200 points).
pub fn plot_svg(
    angle: &ShaftAngle,
    duration_s: f64,
    what: &str,
    source: SpeedSource,
) -> Result<String> {
    let t: Vec<f64> = (0..=200).map(|i| duration_s * i as f64 / 200.0).collect();
    let rpm: Vec<f64> = t.iter().map(|&ti| angle.speed_rpm_at(ti)).collect();
    let chart = LineChart::new("time (s)", "speed (rpm)")
        .with(Series::line("shaft speed", t, rpm))
        .x_range(0.0, duration_s);
    let caption = format!("Shaft speed of {what}, from {}", source_name(source));
    Ok(Figure::line("speed", caption, chart).to_svg()?)
}
