//! Bearing geometry files (`GEOMETRY.ron`) and race speeds from the command line.

use std::path::Path;

use anyhow::{Context, Result};
use bearing_kinematics::{Geometry, RaceSpeeds, RotatingRace};
use serde::Serialize;

/// The RON form of a bearing (owned by bearing-kinematics).
pub use bearing_kinematics::GeometryFile;

/// Reads and validates a geometry file.
pub fn load(path: &Path) -> Result<(GeometryFile, Geometry)> {
    // The strict form: a file must give the contact angle (0 for a deep-groove bearing).
    let file: GeometryFile =
        bearing_io::read_ron_file::<bearing_kinematics::StrictGeometryFile>(path)
            .context("invalid geometry file")?
            .into();
    let geometry = Geometry::try_from(file.spec())
        .with_context(|| format!("{}: invalid bearing geometry", path.display()))?;
    Ok((file, geometry))
}

/// Race speeds for `speed_rpm` of the `rotating` race.
pub fn speeds(rotating: RotatingRace, speed_rpm: f64) -> Result<RaceSpeeds> {
    if !(speed_rpm.is_finite() && speed_rpm > 0.0) {
        anyhow::bail!(
            "--speed {} must be a positive number of rpm",
            bearing_kinematics::Num(speed_rpm)
        );
    }
    Ok(RaceSpeeds::from_rpm(rotating, speed_rpm)?)
}

/// One named characteristic line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineFreq {
    /// Short name (BPFO, BPFI, FTF, BSF1, BSF2, FVC).
    pub name: String,
    /// What it is.
    pub description: String,
    /// Frequency, Hz.
    pub hz: f64,
    /// Frequency as a multiple of the rotating race's rate.
    pub multiple: f64,
}

/// The bearing's characteristic lines at the given speeds.
pub fn lines(geometry: &Geometry, speeds: &RaceSpeeds) -> Vec<LineFreq> {
    let f = geometry.frequencies(speeds);
    let m = f.multiples();
    let mk = |name: &str, description: &str, hz: f64, multiple: f64| LineFreq {
        name: name.to_owned(),
        description: description.to_owned(),
        hz,
        multiple,
    };
    vec![
        mk("BPFO", "ball pass, outer race", f.bpfo_hz, m.bpfo),
        mk("BPFI", "ball pass, inner race", f.bpfi_hz, m.bpfi),
        mk("FTF", "cage (fundamental train)", f.cage_hz, m.cage),
        mk("BSF1", "ball spin f_b", f.ball_spin_hz, m.ball_spin),
        mk(
            "BSF2",
            "2x ball spin (CWRU's BSF)",
            f.ball_spin_twice_hz,
            m.ball_spin_twice,
        ),
        mk(
            "FVC",
            "varying compliance (fixed load)",
            f.varying_compliance_hz,
            m.varying_compliance,
        ),
    ]
}
