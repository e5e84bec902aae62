//! The measured recordings (CWRU, MFPT): manifest and `.npy` loading.
//!
//! The manifest is `manifest.ron` in the recordings directory (see
//! [`default_recordings_dir`](crate::lookup::default_recordings_dir)); each record is a 1-D
//! float64 `.npy` in the units of the manifest (g).

use crate::{DatasetError, RecordProblem};
use bearing_kinematics::{Geometry, RotatingRace};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Seeded fault of a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    pub fn geometry(&self) -> Result<Geometry, DatasetError> {
        Geometry::new(
            self.n_balls,
            self.ball_diameter_m,
            self.pitch_diameter_m,
            self.contact_angle_deg.to_radians(),
            0.0,
        )
        .map_err(|e| DatasetError::Record {
            id: excerpt(&self.name),
            problem: RecordProblem::Geometry(e),
        })
    }
}

/// Fault-frequency multipliers published by the data provider (of the shaft rate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// For a simulated record, everything that made it (left out for measured records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<crate::synthetic::SyntheticTruth>,
}

/// Largest `manifest.ron` read, bytes (a manifest of tens of records is a few kB).
pub const MAX_MANIFEST_BYTES: u64 = 4 << 20;

/// Reads `manifest.ron` from `dir` (at most [`MAX_MANIFEST_BYTES`]) and checks every entry
/// ([`parse_manifest`]).
pub fn read_manifest(dir: &Path) -> Result<Vec<RecordEntry>, DatasetError> {
    let path = dir.join("manifest.ron");
    let text = bearing_io::read_text_bounded(&path, MAX_MANIFEST_BYTES)?;
    parse_manifest(bearing_io::strip_bom(&text), &path)
}

/// Parses the text of a manifest (`path` names it in errors) and checks every entry
/// ([`RecordEntry::validate`]).
pub fn parse_manifest(text: &str, path: &Path) -> Result<Vec<RecordEntry>, DatasetError> {
    let entries: Vec<RecordEntry> = ron::from_str(text).map_err(|e| DatasetError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    for e in &entries {
        e.validate()?;
    }
    Ok(entries)
}

use bearing_io::excerpt;

impl RecordEntry {
    /// Checks the entry: a relative `.npy` file name inside the directory, a positive finite
    /// sample rate and speed, at least one sample, a valid bearing geometry (at most
    /// [`MAX_BALLS`](bearing_dynamics::scenario::MAX_BALLS) balls) and positive finite published
    /// multipliers.
    pub fn validate(&self) -> Result<(), DatasetError> {
        let fail = |problem: RecordProblem| DatasetError::Record {
            id: excerpt(&self.id),
            problem,
        };
        let file = Path::new(&self.file);
        let inside = file
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
        if self.file.is_empty() || !inside || file.extension().is_none_or(|e| e != "npy") {
            return Err(fail(RecordProblem::File(excerpt(&self.file))));
        }
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(fail(RecordProblem::NotPositive { field, value }))
            }
        };
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("shaft_speed_rpm", self.shaft_speed_rpm)?;
        if self.samples == 0 || self.samples > MAX_RECORD_SAMPLES {
            return Err(fail(RecordProblem::Samples(self.samples)));
        }
        if let Some(m) = &self.published_multipliers {
            for (name, v) in [
                ("bpfi", m.bpfi),
                ("bpfo", m.bpfo),
                ("ftf", m.ftf),
                ("bsf_twice_spin", m.bsf_twice_spin),
            ] {
                positive(name, v)?;
            }
        }
        let max_balls = bearing_dynamics::scenario::MAX_BALLS;
        if self.bearing.n_balls > max_balls {
            return Err(fail(RecordProblem::TooManyBalls(self.bearing.n_balls)));
        }
        self.bearing.geometry().map(drop)
    }
}

/// Largest number of samples a manifest entry may declare (2^31: a 16 GiB float64 record).
pub const MAX_RECORD_SAMPLES: usize = 1 << 31;

/// Loads the samples of a record (units of the manifest, g): a 1-D little-endian float64 `.npy`
/// of exactly `entry.samples` values ([`read_record_npy`]).
pub fn load_samples(dir: &Path, entry: &RecordEntry) -> Result<Vec<f64>, DatasetError> {
    let path = dir.join(&entry.file);
    let (file, len) = bearing_io::open_regular(&path)?;
    read_record_npy(std::io::BufReader::new(file), Some(len), entry.samples).map_err(|message| {
        DatasetError::Record {
            id: excerpt(&entry.id),
            problem: RecordProblem::Npy(message),
        }
    })
}

/// Reads a record `.npy` stream of exactly `samples` values in one channel (any dtype and
/// version the reader of `bearing_io::npy` takes; the shape checked against `samples`, and the
/// data against `len`, the stream length, when known, before anything is allocated). The error
/// says what does not match.
pub fn read_record_npy<R: std::io::Read>(
    r: R,
    len: Option<u64>,
    samples: usize,
) -> Result<Vec<f64>, String> {
    if samples > MAX_RECORD_SAMPLES {
        return Err(format!("{samples} samples: more than {MAX_RECORD_SAMPLES}"));
    }
    bearing_io::npy::read_one_channel(r, len, samples as u64).map_err(|e| format!("npy: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    #[test]
    fn manifest_parses_and_records_load() {
        let found = crate::lookup::default_recordings_dir(&root());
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
        if let Some(full) = crate::lookup::default_recordings_dir(&root()).path() {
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

    /// The `.npy` bytes numpy writes for a 1-D float64 array (version 1, header padded to 64).
    fn npy_of(x: &[f64], shape: &str) -> Vec<u8> {
        let mut dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + dict.len() + 1) % 64 != 0 {
            dict.push(' ');
        }
        dict.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        for v in x {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    #[test]
    fn record_reader_matches_npyz_on_the_excerpts() {
        // A second reader: npyz decodes the same files to the same bits.
        let d = root().join("fixtures/recordings");
        for e in read_manifest(&d).unwrap() {
            let bytes = std::fs::read(d.join(&e.file)).unwrap();
            let theirs: Vec<f64> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
            let ours = read_record_npy(&bytes[..], Some(bytes.len() as u64), e.samples).unwrap();
            assert_eq!(ours.len(), theirs.len());
            assert!(ours
                .iter()
                .zip(&theirs)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }

    #[test]
    fn record_reader_refuses_hostile_headers_with_an_error() {
        let x = [1.5, -2.0, 1e300];
        let good = npy_of(&x, "(3,)");
        assert_eq!(read_record_npy(&good[..], None, 3).unwrap(), x);
        let len = Some(good.len() as u64);
        assert_eq!(read_record_npy(&good[..], len, 3).unwrap(), x);
        // The shape of issue 14 whose product overflows, a 2-D shape, a wrong count.
        let overflow = npy_of(&x, "(4294967296, 4294967296)");
        let e = read_record_npy(&overflow[..], None, 3).unwrap_err();
        assert!(e.contains("overflows"), "{e}");
        assert!(read_record_npy(&npy_of(&x, "(3, 2)")[..], None, 3).is_err());
        let e = read_record_npy(&good[..], len, 4).unwrap_err();
        assert!(e.contains("expected one channel of 4 values"), "{e}");
        // Truncated data, with and without the length; a longer file; no magic.
        let short = &good[..good.len() - 1];
        let e = read_record_npy(short, Some(short.len() as u64), 3).unwrap_err();
        assert!(
            e.contains("needs 24 bytes of data, the file holds 23"),
            "{e}"
        );
        assert!(read_record_npy(short, None, 3).is_err());
        let mut long = good.clone();
        long.push(0);
        assert!(read_record_npy(&long[..], Some(long.len() as u64), 3).is_err());
        assert!(read_record_npy(&b"NUMPY"[..], None, 3).is_err());
        assert!(read_record_npy(&good[..], None, usize::MAX).is_err());
    }

    fn entry(text: &str) -> Result<Vec<RecordEntry>, DatasetError> {
        let base =
            std::fs::read_to_string(root().join("fixtures/recordings/manifest.ron")).unwrap();
        let one = &base[base.find("    (id").unwrap()..base.find("samples: 48000),").unwrap()];
        let (field, value) = text.split_once('=').unwrap();
        let start = one.find(&format!("{field}: ")).unwrap() + field.len() + 2;
        let end = start + one[start..].find([',', ')']).unwrap();
        let edited = format!("[{}{value}{}samples: 48000)]", &one[..start], &one[end..]);
        parse_manifest(&edited, Path::new("m.ron"))
    }

    #[test]
    fn manifest_entries_are_checked() {
        assert_eq!(entry("units=\"g\"").unwrap().len(), 1);
        for (edit, says) in [
            ("file=\"../../etc/passwd.npy\"", "relative .npy path"),
            ("file=\"/tmp/x.npy\"", "relative .npy path"),
            ("file=\"x.csv\"", "relative .npy path"),
            ("sample_rate_hz=0.0", "sample_rate_hz = 0 must be positive"),
            (
                "shaft_speed_rpm=inf",
                "shaft_speed_rpm = inf must be positive",
            ),
            (
                "n_balls=18446744073709551615",
                "n_balls = 18446744073709551615 must be at most 1000",
            ),
            ("n_balls=0", "recording"),
            ("ball_diameter_m=-1.0", "recording"),
            ("bpfi=NaN", "bpfi = NaN must be positive"),
        ] {
            let e = entry(edit).expect_err(edit).to_string();
            assert!(e.contains(says), "{edit}: {e}");
        }
    }
}
