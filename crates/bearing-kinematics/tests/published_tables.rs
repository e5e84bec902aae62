//! Characteristic frequencies against published tables: the paper's Table 2, the CWRU 6205
//! multipliers of the recordings' manifest, and the MFPT NICE bearing frequencies.

use bearing_kinematics::{Geometry, GeometrySpec, RaceSpeeds, RotatingRace};
use serde::Deserialize;
use std::path::Path;

/// The part of a manifest.ron entry this test needs (other fields are ignored).
#[derive(Debug, Deserialize)]
struct ManifestEntry {
    id: String,
    shaft_speed_rpm: f64,
    rotating_race: RotatingRace,
    bearing: ManifestBearing,
    published_multipliers: Option<PublishedMultipliers>,
}

#[derive(Debug, Deserialize)]
struct ManifestBearing {
    n_balls: usize,
    ball_diameter_m: f64,
    pitch_diameter_m: f64,
    contact_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
struct PublishedMultipliers {
    bpfi: f64,
    bpfo: f64,
    ftf: f64,
    bsf_twice_spin: f64,
}

fn read_manifest(dir: &Path) -> Vec<ManifestEntry> {
    let path = dir.join("manifest.ron");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    ron::from_str(&text).unwrap_or_else(|e| panic!("cannot parse {}: {e}", path.display()))
}

/// Asserts |actual − expected| ≤ half a unit of the last printed digit of `expected`.
fn assert_to_digits(name: &str, actual: f64, expected: f64, decimals: i32) {
    let half_unit = 0.5 * 10f64.powi(-decimals);
    assert!(
        (actual - expected).abs() <= half_unit,
        "{name}: computed {actual:.6} does not round to the published {expected} ({decimals} decimals)"
    );
}

#[test]
fn paper_table2_multiples_outer_race_rotating() {
    // Chen et al. 2022, Table 2: f_b = 2.375 f_n, f_c = 0.601 f_n, f_VC = 5.409 f_n.
    let g = Geometry::paper_mb_er_16k();
    let f = g.frequencies(&RaceSpeeds::outer_rotating_rpm(1234.5).unwrap());
    let m = f.multiples();
    assert_to_digits("f_b / f_n", m.ball_spin, 2.375, 3);
    assert_to_digits("f_c / f_n", m.cage, 0.601, 3);
    assert_to_digits("f_VC / f_n", m.varying_compliance, 5.409, 3);
    // f_VC = N f_c for a fixed load direction.
    assert!((f.varying_compliance_hz - 9.0 * f.cage_hz).abs() < 1e-12 * f.varying_compliance_hz);
}

#[test]
fn paper_frequencies_at_3600_rpm() {
    // model.md §2: f_c = 36.058 Hz, f_b = 142.506 Hz, f_VC = 324.52 Hz, T_0 = 7.017 ms.
    let g = Geometry::paper_mb_er_16k();
    let f = g.frequencies(&RaceSpeeds::outer_rotating_rpm(3600.0).unwrap());
    assert_eq!(f.reference_hz, 60.0);
    assert_to_digits("f_c", f.cage_hz, 36.058, 3);
    assert_to_digits("f_b", f.ball_spin_hz, 142.506, 3);
    assert_to_digits("f_VC", f.varying_compliance_hz, 324.52, 2);
    assert_to_digits("T_0 in ms", 1e3 / f.ball_spin_hz, 7.017, 3);
    assert_eq!(f.ball_spin_twice_hz, 2.0 * f.ball_spin_hz);
    // The resolution trap of model.md §7: |f_b − 4 f_c| = 1.73 Hz.
    assert_to_digits(
        "|f_b - 4 f_c|",
        (f.ball_spin_hz - 4.0 * f.cage_hz).abs(),
        1.73,
        2,
    );
}

#[test]
fn paper_kinematic_rates_at_3600_rpm() {
    // model.md §2: ω_c = 2π · 36.058 rad/s, ω_o = 2π · 60 rad/s, ω_i = 0, 2π f_b = 2π · 142.506.
    let g = Geometry::paper_mb_er_16k();
    let r = g.kinematic_rates(&RaceSpeeds::outer_rotating_rpm(3600.0).unwrap());
    let tau = std::f64::consts::TAU;
    assert_to_digits("ω_c / 2π", r.cage_rad_s / tau, 36.058, 3);
    assert_to_digits("ω_o / 2π", r.outer_race_rad_s / tau, 60.0, 6);
    assert_eq!(r.inner_race_rad_s, 0.0);
    assert_to_digits("2π f_b / 2π", r.ball_spin_rad_s / tau, 142.506, 3);
}

#[test]
fn cwru_6205_published_multipliers_from_manifest() {
    // The excerpts' manifest always, the full one where ../shared is.
    check_cwru_multipliers(&bearing_testkit::excerpts_dir());
    if let Some(dir) = bearing_testkit::shared_recordings("the shared manifest") {
        check_cwru_multipliers(&dir);
    }
}

fn check_cwru_multipliers(dir: &Path) {
    let manifest = read_manifest(dir);
    let mut checked = 0;
    for entry in manifest.iter().filter(|e| e.id.starts_with("cwru")) {
        let b = &entry.bearing;
        let g = Geometry::try_from(GeometrySpec {
            n_balls: b.n_balls,
            ball_diameter_m: b.ball_diameter_m,
            pitch_diameter_m: b.pitch_diameter_m,
            contact_angle_deg: b.contact_angle_deg,
            radial_clearance_m: 0.0,
        })
        .unwrap();
        assert_eq!(
            g,
            Geometry::cwru_6205(),
            "preset differs from manifest ({})",
            entry.id
        );
        assert_eq!(entry.rotating_race, RotatingRace::Inner);
        let speeds = RaceSpeeds::from_rpm(entry.rotating_race, entry.shaft_speed_rpm).unwrap();
        let f = g.frequencies(&speeds);
        assert!((f.reference_hz - entry.shaft_speed_rpm / 60.0).abs() < 1e-12);
        let m = f.multiples();
        let p = entry
            .published_multipliers
            .as_ref()
            .expect("CWRU entries carry published multipliers");
        // 4 significant digits: relative error below 1e-4. Measured deviations
        // (computed 5.415224, 3.584776, 0.398308, 4.713443): BPFI +4.4e-6, BPFO -6.7e-6,
        // FTF +7.1e-5, 2x spin -1.2e-5.
        for (name, computed, published) in [
            ("BPFI", m.bpfi, p.bpfi),
            ("BPFO", m.bpfo, p.bpfo),
            ("FTF", m.cage, p.ftf),
            ("2x spin", m.ball_spin_twice, p.bsf_twice_spin),
        ] {
            let rel = (computed - published).abs() / published;
            assert!(
                rel < 1e-4,
                "{} {name}: computed {computed:.6}, published {published}, rel. error {rel:.2e}",
                entry.id
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 4, "expected the four CWRU entries of the manifest");
}

#[test]
fn mfpt_nice_bearing_frequencies_at_25_hz() {
    // MFPT data set documentation: shaft 25 Hz, BPFO 81.125 Hz, BPFI 118.875 Hz. The preset is
    // compared with the shared manifest's geometry where ../shared is (MFPT is not excerpted).
    let manifest =
        bearing_testkit::shared_recordings("the shared manifest").map(|d| read_manifest(&d));
    let mut checked = 0;
    for entry in manifest
        .iter()
        .flatten()
        .filter(|e| e.id.starts_with("mfpt"))
    {
        let b = &entry.bearing;
        let g = Geometry::new(
            b.n_balls,
            b.ball_diameter_m,
            b.pitch_diameter_m,
            b.contact_angle_deg.to_radians(),
            0.0,
        )
        .unwrap();
        assert_eq!(
            g,
            Geometry::mfpt_nice(),
            "preset differs from manifest ({})",
            entry.id
        );
        assert_eq!(entry.shaft_speed_rpm, 1500.0);
        checked += 1;
    }
    assert_eq!(checked, if manifest.is_some() { 2 } else { 0 });
    let g = Geometry::mfpt_nice();
    let f = g.frequencies(&RaceSpeeds::new(25.0, 0.0).unwrap());
    // The geometry (0.235 in / 1.245 in) gives BPFO 81.124498 Hz and BPFI 118.875502 Hz. The
    // published values are these rounded twice (to 81.1245, then 81.125): the error is
    // 5.02e-4 Hz, just over half a unit of the 3rd decimal, so they agree to 2 decimals
    // (relative error 6.2e-6), not to 3.
    let (bpfo_err, bpfi_err) = (f.bpfo_hz - 81.125, f.bpfi_hz - 118.875);
    assert!((bpfo_err + 5.02e-4).abs() < 1e-6, "BPFO {:.6}", f.bpfo_hz);
    assert!((bpfi_err - 5.02e-4).abs() < 1e-6, "BPFI {:.6}", f.bpfi_hz);
    assert_to_digits("BPFO", f.bpfo_hz, 81.125, 2);
    assert_to_digits("BPFI", f.bpfi_hz, 118.875, 2);
}

#[test]
fn varying_compliance_follows_the_load_direction() {
    let g = Geometry::paper_mb_er_16k();
    let s = RaceSpeeds::outer_rotating_rpm(3600.0).unwrap();
    let fixed = g.frequencies(&s);
    // Load turning with the cage: the ball set does not move relative to the load.
    let with_cage = g.frequencies_with_load_rotation(&s, g.cage_rate_hz(&s));
    assert!(with_cage.varying_compliance_hz.abs() < 1e-12);
    // Load turning with the outer race (its out-of-balance): balls pass it at BPFO.
    let with_outer = g.frequencies_with_load_rotation(&s, s.outer_hz);
    assert!((with_outer.varying_compliance_hz - fixed.bpfo_hz).abs() < 1e-9);
    // The other frequencies do not depend on the load.
    assert_eq!(with_outer.bpfi_hz, fixed.bpfi_hz);
    assert_eq!(with_outer.ball_spin_hz, fixed.ball_spin_hz);
}
