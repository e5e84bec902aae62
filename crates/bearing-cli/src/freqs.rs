//! `bearing freqs`: the characteristic frequencies of a bearing.

use anyhow::Result;
use serde::Serialize;

use crate::cli::{Format, FreqsArgs};
use crate::geometry::{self, GeometryFile, LineFreq};
use crate::output;

/// What `bearing freqs` reports.
#[derive(Debug, Serialize)]
struct FreqsReport {
    bearing: GeometryFile,
    speed_rpm: f64,
    rotating: &'static str,
    reference_hz: f64,
    lines: Vec<LineFreq>,
}

/// Runs `bearing freqs`.
pub fn run(args: &FreqsArgs) -> Result<()> {
    let (file, geometry) = geometry::load(&args.geometry)?;
    let speeds = geometry::speeds(args.rotating, args.speed)?;
    let lines = geometry::lines(&geometry, &speeds);
    let report = FreqsReport {
        bearing: file,
        speed_rpm: args.speed,
        rotating: args.rotating.name(),
        reference_hz: speeds.relative_hz(),
        lines,
    };
    let text = match args.format {
        Format::Table => table(&report),
        Format::Ron => output::ron_pretty(&report)?,
        Format::Json => output::json(&report)?,
        Format::Csv => {
            let mut s = String::from("line,description,hz,multiple\n");
            for l in &report.lines {
                s.push_str(&format!(
                    "{},{},{},{}\n",
                    l.name,
                    output::csv_field(&l.description),
                    crate::io::format_f64(l.hz),
                    crate::io::format_f64(l.multiple)
                ));
            }
            s
        }
    };
    output::emit(&text)
}

fn table(r: &FreqsReport) -> String {
    let mut s = String::new();
    let name = if r.bearing.name.is_empty() {
        "bearing".to_owned()
    } else {
        r.bearing.name.clone()
    };
    s.push_str(&format!(
        "{name}: N = {}, D_b = {:.4} mm, D = {:.4} mm, alpha = {} deg\n",
        r.bearing.n_balls,
        r.bearing.ball_diameter_m * 1e3,
        r.bearing.pitch_diameter_m * 1e3,
        r.bearing.contact_angle_deg
    ));
    s.push_str(&format!(
        "{} race at {} rpm = {:.4} Hz (multiples are of this rate)\n\n",
        r.rotating, r.speed_rpm, r.reference_hz
    ));
    let rows: Vec<Vec<String>> = r
        .lines
        .iter()
        .map(|l| {
            vec![
                l.name.clone(),
                format!("{:.4}", l.hz),
                format!("{:.5}", l.multiple),
                l.description.clone(),
            ]
        })
        .collect();
    s.push_str(&output::text_table(
        &["line", "Hz", "x shaft", "meaning"],
        &rows,
        &[false, true, true, false],
    ));
    s
}
