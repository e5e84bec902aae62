//! The measured recordings (CWRU, MFPT): manifest and `.npy` loading.
//!
//! The manifest is `manifest.ron` in the recordings directory (see
//! [`default_recordings_dir`](crate::experiment::default_recordings_dir)); each record is a 1-D
//! little-endian float64 `.npy` in units of g.

use crate::error::ValidationError;
use bearing_kinematics::{Geometry, RotatingRace};
use serde::Deserialize;
use std::path::Path;

/// Seeded fault of a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum RecordFault {
    /// No fault.
    Healthy,
    /// Inner-race defect.
    InnerRace,
    /// Outer-race defect.
    OuterRace,
    /// Ball defect.
    Ball,
}

/// Bearing of a record (angles in degrees, as in the manifest).
#[derive(Debug, Clone, Deserialize)]
pub struct RecordBearing {
    /// Bearing name.
    pub name: String,
    /// Number of balls.
    pub n_balls: usize,
    /// Ball diameter (m).
    pub ball_diameter_m: f64,
    /// Pitch diameter (m).
    pub pitch_diameter_m: f64,
    /// Contact angle (deg).
    pub contact_angle_deg: f64,
}

impl RecordBearing {
    /// Validated geometry.
    pub fn geometry(&self) -> Result<Geometry, ValidationError> {
        Geometry::new(
            self.n_balls,
            self.ball_diameter_m,
            self.pitch_diameter_m,
            self.contact_angle_deg.to_radians(),
            0.0,
        )
        .map_err(|e| ValidationError::Recording {
            id: self.name.clone(),
            message: e.to_string(),
        })
    }
}

/// Fault-frequency multipliers published by the data provider (of the shaft rate).
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct PublishedMultipliers {
    /// Ball pass frequency, inner race.
    pub bpfi: f64,
    /// Ball pass frequency, outer race.
    pub bpfo: f64,
    /// Fundamental train (cage) frequency.
    pub ftf: f64,
    /// CWRU's "BSF", which is twice the ball spin frequency.
    pub bsf_twice_spin: f64,
}

/// One record of the manifest.
#[derive(Debug, Clone, Deserialize)]
pub struct RecordEntry {
    /// Identifier.
    pub id: String,
    /// File name in the recordings directory.
    pub file: String,
    /// Origin.
    pub source: String,
    /// Unit of the samples.
    pub units: String,
    /// Sampling rate (Hz).
    pub sample_rate_hz: f64,
    /// Shaft speed (rpm).
    pub shaft_speed_rpm: f64,
    /// Which race turns.
    pub rotating_race: RotatingRace,
    /// Load description.
    pub load: String,
    /// Seeded fault.
    pub fault: RecordFault,
    /// Fault size description.
    pub fault_size: String,
    /// Bearing.
    pub bearing: RecordBearing,
    /// Published multipliers (CWRU only).
    pub published_multipliers: Option<PublishedMultipliers>,
    /// Number of samples.
    pub samples: usize,
}

/// Reads `manifest.ron` from `dir`.
pub fn read_manifest(dir: &Path) -> Result<Vec<RecordEntry>, ValidationError> {
    let path = dir.join("manifest.ron");
    let text = std::fs::read_to_string(&path).map_err(|e| ValidationError::Io {
        path: path.clone(),
        source: e,
    })?;
    ron::from_str(&text).map_err(|e| ValidationError::Parse {
        path,
        message: e.to_string(),
    })
}

/// Loads the samples of a record (units of the manifest, g).
pub fn load_samples(dir: &Path, entry: &RecordEntry) -> Result<Vec<f64>, ValidationError> {
    let path = dir.join(&entry.file);
    let bytes = std::fs::read(&path).map_err(|e| ValidationError::Io {
        path: path.clone(),
        source: e,
    })?;
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| ValidationError::Recording {
        id: entry.id.clone(),
        message: format!("npy header: {e}"),
    })?;
    let v: Vec<f64> = npy
        .into_vec::<f64>()
        .map_err(|e| ValidationError::Recording {
            id: entry.id.clone(),
            message: format!("npy data: {e}"),
        })?;
    if v.len() != entry.samples {
        return Err(ValidationError::Recording {
            id: entry.id.clone(),
            message: format!(
                "manifest says {} samples, file has {}",
                entry.samples,
                v.len()
            ),
        });
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    #[test]
    fn manifest_parses_and_records_load() {
        let found = crate::experiment::default_recordings_dir(&root());
        let Some(d) = found.path() else {
            eprintln!("full recordings absent ({found:?}): skipped");
            return;
        };
        let m = read_manifest(d).unwrap();
        assert_eq!(m.len(), 6);
        let e = m.iter().find(|e| e.id == "cwru_105_ir007_12k_de").unwrap();
        assert_eq!(e.fault, RecordFault::InnerRace);
        let x = load_samples(d, e).unwrap();
        assert_eq!(x.len(), 121_265);
        assert!(x.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn excerpts_parse_and_load() {
        // fixtures/recordings/PROVENANCE.md: 2 s at 12 kHz of three fault records, 1 s at 48 kHz
        // of the healthy one.
        let d = root().join("fixtures/recordings");
        let m = read_manifest(&d).unwrap();
        let got: Vec<(&str, RecordFault, usize)> = m
            .iter()
            .map(|e| (e.id.as_str(), e.fault, e.samples))
            .collect();
        assert_eq!(
            got,
            [
                ("cwru_97_normal_48k_de", RecordFault::Healthy, 48_000),
                ("cwru_105_ir007_12k_de", RecordFault::InnerRace, 24_000),
                ("cwru_130_or007_12k_de", RecordFault::OuterRace, 24_000),
                ("cwru_118_b007_12k_de", RecordFault::Ball, 24_000),
            ]
        );
        for e in &m {
            assert!(e.source.starts_with("CWRU"), "{}: CWRU only", e.id);
            let x = load_samples(&d, e).unwrap();
            assert!(x.iter().all(|v| v.is_finite()), "{}", e.id);
            let secs = x.len() as f64 / e.sample_rate_hz;
            assert!((1.0..=2.0).contains(&secs), "{}: {secs} s", e.id);
        }
        // The first sample of the inner-race excerpt is the first sample of CWRU record 105.
        let ir = load_samples(&d, &m[1]).unwrap();
        if let Some(full) = crate::experiment::default_recordings_dir(&root()).path() {
            let entries = read_manifest(full).unwrap();
            let src = entries.iter().find(|e| e.id == m[1].id).unwrap();
            let y = load_samples(full, src).unwrap();
            assert_eq!(
                &y[..ir.len()],
                &ir[..],
                "excerpt is samples [0, 24000) of the source"
            );
        }
    }
}
