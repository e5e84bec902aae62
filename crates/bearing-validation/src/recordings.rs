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

/// Largest `manifest.ron` read, bytes (a manifest of tens of records is a few kB).
pub const MAX_MANIFEST_BYTES: u64 = 4 << 20;

/// Reads `manifest.ron` from `dir` (at most [`MAX_MANIFEST_BYTES`]) and checks every entry
/// ([`parse_manifest`]).
pub fn read_manifest(dir: &Path) -> Result<Vec<RecordEntry>, ValidationError> {
    use std::io::Read;
    let path = dir.join("manifest.ron");
    let io = |source| ValidationError::Io {
        path: path.clone(),
        source,
    };
    let mut text = String::new();
    std::fs::File::open(&path)
        .map_err(io)?
        .take(MAX_MANIFEST_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_MANIFEST_BYTES {
        return Err(ValidationError::Parse {
            path,
            message: format!("larger than {MAX_MANIFEST_BYTES} bytes: not a manifest"),
        });
    }
    parse_manifest(&text, &path)
}

/// Parses the text of a manifest (`path` names it in errors) and checks every entry
/// ([`RecordEntry::validate`]).
pub fn parse_manifest(text: &str, path: &Path) -> Result<Vec<RecordEntry>, ValidationError> {
    let entries: Vec<RecordEntry> = ron::from_str(text).map_err(|e| ValidationError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    for e in &entries {
        e.validate()?;
    }
    Ok(entries)
}

/// The first 40 characters of a manifest string, escaped (for error messages).
use bearing_dynamics::error::excerpt;

impl RecordEntry {
    /// Checks the entry: a relative `.npy` file name inside the directory, a positive finite
    /// sample rate and speed, at least one sample, a valid bearing geometry (at most
    /// [`MAX_BALLS`](bearing_dynamics::scenario::MAX_BALLS) balls) and positive finite published
    /// multipliers.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let fail = |message: String| ValidationError::Recording {
            id: excerpt(&self.id),
            message,
        };
        let file = Path::new(&self.file);
        let inside = file
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
        if self.file.is_empty() || !inside || file.extension().is_none_or(|e| e != "npy") {
            return Err(fail(format!(
                "file `{}` must be a relative .npy path inside the manifest's directory",
                excerpt(&self.file)
            )));
        }
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(fail(format!("{name} = {v} must be positive and finite")))
            }
        };
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("shaft_speed_rpm", self.shaft_speed_rpm)?;
        if self.samples == 0 || self.samples > MAX_RECORD_SAMPLES {
            return Err(fail(format!(
                "samples = {} must lie in [1, {MAX_RECORD_SAMPLES}]",
                self.samples
            )));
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
            return Err(fail(format!(
                "bearing.n_balls = {} must be at most {max_balls}",
                self.bearing.n_balls
            )));
        }
        self.bearing.geometry().map(drop)
    }
}

/// Largest number of samples a manifest entry may declare (2^31: a 16 GiB float64 record).
pub const MAX_RECORD_SAMPLES: usize = 1 << 31;

/// Loads the samples of a record (units of the manifest, g): a 1-D little-endian float64 `.npy`
/// of exactly `entry.samples` values ([`read_record_npy`]).
pub fn load_samples(dir: &Path, entry: &RecordEntry) -> Result<Vec<f64>, ValidationError> {
    let path = dir.join(&entry.file);
    let file = std::fs::File::open(&path).map_err(|e| ValidationError::Io {
        path: path.clone(),
        source: e,
    })?;
    let len = file.metadata().ok().map(|m| m.len());
    read_record_npy(std::io::BufReader::new(file), len, entry.samples).map_err(|message| {
        ValidationError::Recording {
            id: excerpt(&entry.id),
            message,
        }
    })
}

/// Reads a record `.npy` stream: the header must be that of a C-order 1-D `<f8` array of
/// `samples` values (as `numpy.save` writes it, versions 1–3), the data exactly `8·samples`
/// bytes (checked against `len`, the stream length, when known, before anything is allocated).
/// The error says what does not match.
pub fn read_record_npy<R: std::io::Read>(
    mut r: R,
    len: Option<u64>,
    samples: usize,
) -> Result<Vec<f64>, String> {
    if samples > MAX_RECORD_SAMPLES {
        return Err(format!("{samples} samples: more than {MAX_RECORD_SAMPLES}"));
    }
    let header_len = read_record_header(&mut r, samples)?;
    let data_len = 8 * samples as u64;
    if let Some(len) = len {
        if len != header_len + data_len {
            return Err(format!(
                "npy data: the file has {} bytes after the header, {samples} samples need {data_len}",
                len.saturating_sub(header_len)
            ));
        }
    }
    let mut x = Vec::with_capacity(if len.is_some() { samples } else { 0 });
    let mut buf = vec![0u8; 1 << 16];
    while x.len() < samples {
        let want = ((samples - x.len()) * 8).min(buf.len());
        r.read_exact(&mut buf[..want])
            .map_err(|e| format!("npy data after {} samples: {e}", x.len()))?;
        x.extend(
            buf[..want]
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("chunks of 8 bytes"))),
        );
    }
    Ok(x)
}

/// Reads and checks the `.npy` header; returns its length in bytes (magic to end of padding).
fn read_record_header<R: std::io::Read>(r: &mut R, samples: usize) -> Result<u64, String> {
    let mut pre = [0u8; 8];
    r.read_exact(&mut pre)
        .map_err(|e| format!("npy header: {e}"))?;
    if &pre[..6] != b"\x93NUMPY" {
        return Err("npy header: not a .npy file (no \\x93NUMPY magic)".into());
    }
    let (dict_len, pre_len) = match pre[6] {
        1 => {
            let mut b = [0u8; 2];
            r.read_exact(&mut b)
                .map_err(|e| format!("npy header: {e}"))?;
            (u64::from(u16::from_le_bytes(b)), 10)
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            r.read_exact(&mut b)
                .map_err(|e| format!("npy header: {e}"))?;
            (u64::from(u32::from_le_bytes(b)), 12)
        }
        v => return Err(format!("npy header: unknown format version {v}")),
    };
    if dict_len > 1 << 16 {
        return Err(format!("npy header: {dict_len} bytes, more than 65536"));
    }
    let mut dict = vec![0u8; dict_len as usize];
    r.read_exact(&mut dict)
        .map_err(|e| format!("npy header: {e}"))?;
    let dict: String = String::from_utf8_lossy(&dict)
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    let dict = dict.replace(",}", "}");
    let pairs = [
        "'descr':'<f8'".to_owned(),
        "'fortran_order':False".to_owned(),
        format!("'shape':({samples},)"),
    ];
    let ok = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ]
    .iter()
    .any(|p| dict == format!("{{{},{},{}}}", pairs[p[0]], pairs[p[1]], pairs[p[2]]));
    if !ok {
        return Err(format!(
            "npy header `{}`: expected a C-order 1-D little-endian float64 array of {samples} \
             values ({{'descr': '<f8', 'fortran_order': False, 'shape': ({samples},)}})",
            excerpt(&dict)
        ));
    }
    Ok(pre_len + dict_len)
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
        assert!(e.contains("expected a C-order 1-D"), "{e}");
        assert!(read_record_npy(&npy_of(&x, "(3, 1)")[..], None, 3).is_err());
        let e = read_record_npy(&good[..], len, 4).unwrap_err();
        assert!(e.contains("of 4 values"), "{e}");
        // Truncated data, with and without the length; a longer file; no magic.
        let short = &good[..good.len() - 1];
        let e = read_record_npy(short, Some(short.len() as u64), 3).unwrap_err();
        assert!(
            e.contains("23 bytes after the header, 3 samples need 24"),
            "{e}"
        );
        assert!(read_record_npy(short, None, 3).is_err());
        let mut long = good.clone();
        long.push(0);
        assert!(read_record_npy(&long[..], Some(long.len() as u64), 3).is_err());
        assert!(read_record_npy(&b"NUMPY"[..], None, 3).is_err());
        assert!(read_record_npy(&good[..], None, usize::MAX).is_err());
    }

    fn entry(text: &str) -> Result<Vec<RecordEntry>, ValidationError> {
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
