//! Kinematic invariants (proptest), validation errors, serde/RON and ball angles.

use bearing_kinematics::{
    ball_angle_rad, base_angle_rad, validate_ball_index, wrap_angle_rad, Geometry, GeometryError,
    GeometrySpec, RaceSpeeds, RotatingRace,
};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn geometry_strategy() -> impl Strategy<Value = Geometry> {
    (3usize..40, 1e-3f64..0.5, 0.0f64..80.0, 0.0f64..1e-4).prop_map(|(n, ratio, alpha_deg, eps)| {
        let d = 0.05;
        // Balls that fit on the pitch circle: D_b ≤ D sin(π/N).
        let ratio = ratio.min((PI / n as f64).sin());
        Geometry::new(n, ratio * d, d, alpha_deg.to_radians(), eps).unwrap()
    })
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

proptest! {
    #[test]
    fn cage_rate_lies_between_race_rates(g in geometry_strategy(), fi in -200.0f64..200.0, fo in -200.0f64..200.0) {
        let s = RaceSpeeds::new(fi, fo).unwrap();
        let fc = g.cage_rate_hz(&s);
        let tol = 1e-12 * (fi.abs() + fo.abs());
        prop_assert!(fc >= fi.min(fo) - tol && fc <= fi.max(fo) + tol, "f_c {fc} not in [{fi}, {fo}]");
        prop_assert_eq!(g.cage_angular_rate_rad_s(&s), TAU * fc);
    }

    #[test]
    fn ball_passes_sum_to_n_times_relative_rate(g in geometry_strategy(), fi in -200.0f64..200.0, fo in -200.0f64..200.0) {
        let s = RaceSpeeds::new(fi, fo).unwrap();
        let f = g.frequencies(&s);
        let n = g.n_balls() as f64;
        prop_assert!(close(f.bpfo_hz + f.bpfi_hz, n * (fi - fo).abs(), n * 400.0));
        // Closed forms: BPFO = N (1 − γ)/2 |Δf|, BPFI = N (1 + γ)/2 |Δf|.
        let gm = g.gamma();
        prop_assert!(close(f.bpfo_hz, 0.5 * n * (1.0 - gm) * s.relative_hz(), n * 400.0));
        prop_assert!(close(f.bpfi_hz, 0.5 * n * (1.0 + gm) * s.relative_hz(), n * 400.0));
    }

    /// Swapping which race turns (f_i ↔ f_o): by the no-slip kinematics the ball-pass and spin
    /// frequencies depend only on |f_o − f_i| and are unchanged (BPFO stays BPFO — they do not
    /// swap), the cage rate maps to f_i + f_o − f_c, and f_VC (fixed load) to N |f_i + f_o − f_c|.
    #[test]
    fn swapping_the_rotating_race(g in geometry_strategy(), fi in -200.0f64..200.0, fo in -200.0f64..200.0) {
        let s = RaceSpeeds::new(fi, fo).unwrap();
        let w = RaceSpeeds::new(fo, fi).unwrap();
        let (a, b) = (g.frequencies(&s), g.frequencies(&w));
        let scale = 400.0 * g.n_balls() as f64;
        prop_assert!(close(a.bpfo_hz, b.bpfo_hz, scale));
        prop_assert!(close(a.bpfi_hz, b.bpfi_hz, scale));
        prop_assert!(close(a.ball_spin_hz, b.ball_spin_hz, scale));
        let fc = g.cage_rate_hz(&s);
        prop_assert!(close(g.cage_rate_hz(&w), fi + fo - fc, scale));
        prop_assert!(close(b.varying_compliance_hz, g.n_balls() as f64 * (fi + fo - fc).abs(), scale));
    }

    /// One race turning at f: outer-race rotation gives f_c = f (1 + γ)/2, inner-race rotation
    /// f (1 − γ)/2; the two cage rates add to f, and f_VC(outer turning) = BPFI.
    #[test]
    fn single_race_rotation(g in geometry_strategy(), rpm in 1.0f64..30000.0) {
        let o = RaceSpeeds::from_rpm(RotatingRace::Outer, rpm).unwrap();
        let i = RaceSpeeds::from_rpm(RotatingRace::Inner, rpm).unwrap();
        prop_assert_eq!(o, RaceSpeeds::outer_rotating_rpm(rpm).unwrap());
        prop_assert_eq!(i, RaceSpeeds::inner_rotating_rpm(rpm).unwrap());
        let f = rpm / 60.0;
        let (fo, fi) = (g.frequencies(&o), g.frequencies(&i));
        prop_assert!(close(fo.cage_hz + fi.cage_hz, f, f));
        prop_assert!(close(fo.varying_compliance_hz, fo.bpfi_hz, 100.0 * f));
        prop_assert!(close(fi.varying_compliance_hz, fi.bpfo_hz, 100.0 * f));
        prop_assert_eq!(fo.reference_hz, f);
        prop_assert!(close(fo.multiples().cage, 0.5 * (1.0 + g.gamma()), 1.0));
    }

    #[test]
    fn ron_round_trip(g in geometry_strategy()) {
        let text = ron::to_string(&g).unwrap();
        let back: Geometry = ron::from_str(&text).unwrap();
        prop_assert_eq!(back.n_balls(), g.n_balls());
        prop_assert_eq!(back.ball_diameter_m(), g.ball_diameter_m());
        prop_assert_eq!(back.pitch_diameter_m(), g.pitch_diameter_m());
        prop_assert_eq!(back.radial_clearance_m(), g.radial_clearance_m());
        // Degrees at the interface: the angle survives rad → deg → rad bit for bit.
        prop_assert_eq!(back.contact_angle_rad().to_bits(), g.contact_angle_rad().to_bits());
    }

    #[test]
    fn ball_angles_are_evenly_spaced(n in 3usize..40, rate in -1e3f64..1e3, t in 0.0f64..10.0, th0 in -10.0f64..10.0) {
        for j in 1..=n {
            let a = ball_angle_rad(j, n, rate, t, th0);
            prop_assert_eq!(a, base_angle_rad(j, n) + rate * t + th0);
            let next = ball_angle_rad(j % n + 1, n, rate, t, th0);
            let gap = wrap_angle_rad(next - a);
            prop_assert!((gap - TAU / n as f64).abs() < 1e-9, "gap {gap}");
        }
    }
}

#[test]
fn presets_are_valid_and_equal_their_data() {
    for (g, n, db, d) in [
        (Geometry::paper_mb_er_16k(), 9, 7.94e-3, 39.32e-3),
        (Geometry::cwru_6205(), 9, 7.940040e-3, 3.903980e-2),
        (Geometry::mfpt_nice(), 8, 5.969e-3, 3.1623e-2),
    ] {
        let checked = Geometry::new(n, db, d, 0.0, 0.0).unwrap();
        assert_eq!(g, checked);
        assert_eq!(g.gamma(), db / d);
    }
}

#[test]
fn bad_geometry_names_the_field() {
    let cases: [(Result<Geometry, GeometryError>, &str); 12] = [
        (Geometry::new(2, 0.008, 0.04, 0.0, 0.0), "n_balls"),
        (Geometry::new(9, 0.0, 0.04, 0.0, 0.0), "ball_diameter_m"),
        (Geometry::new(9, -0.008, 0.04, 0.0, 0.0), "ball_diameter_m"),
        (
            Geometry::new(9, f64::NAN, 0.04, 0.0, 0.0),
            "ball_diameter_m",
        ),
        (Geometry::new(9, 0.008, 0.0, 0.0, 0.0), "pitch_diameter_m"),
        (
            Geometry::new(9, 0.008, f64::INFINITY, 0.0, 0.0),
            "pitch_diameter_m",
        ),
        (Geometry::new(9, 0.05, 0.039, 0.0, 0.0), "ball_diameter_m"),
        (Geometry::new(9, 0.04, 0.04, 0.0, 0.0), "ball_diameter_m"),
        (
            Geometry::new(9, 0.008, 0.04, -0.1, 0.0),
            "contact_angle_rad",
        ),
        (
            Geometry::new(9, 0.008, 0.04, PI / 2.0, 0.0),
            "contact_angle_rad",
        ),
        (
            Geometry::new(9, 0.008, 0.04, 0.0, -1e-6),
            "radial_clearance_m",
        ),
        (
            Geometry::new(9, 0.008, 0.04, 0.0, f64::NAN),
            "radial_clearance_m",
        ),
    ];
    for (result, field) in cases {
        let err = result.expect_err(field);
        assert_eq!(err.field(), field, "{err}");
        assert!(err.to_string().starts_with(field), "{err}");
    }
    let err = Geometry::new(9, 0.05, 0.039, 0.0, 0.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "ball_diameter_m = 0.05 must be smaller than pitch_diameter_m = 0.039"
    );
    assert_eq!(
        Geometry::new(2, 0.008, 0.04, 0.0, 0.0)
            .unwrap_err()
            .to_string(),
        "n_balls = 2 must be at least 3"
    );
    assert!(Geometry::new(3, 0.008, 0.04, 89f64.to_radians(), 0.0).is_ok());
}

#[test]
fn ron_file_with_bad_value_gives_the_validation_error() {
    let bad = "(n_balls: 9, ball_diameter_m: 0.05, pitch_diameter_m: 0.039, contact_angle_deg: 0)";
    let err = ron::from_str::<Geometry>(bad).unwrap_err().to_string();
    assert!(
        err.contains("ball_diameter_m = 0.05 must be smaller than pitch_diameter_m = 0.039"),
        "{err}"
    );
    let bad_angle =
        "(n_balls: 9, ball_diameter_m: 0.008, pitch_diameter_m: 0.04, contact_angle_deg: 90.0)";
    let err = ron::from_str::<Geometry>(bad_angle)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("contact_angle_deg = 90 must lie in [0, 90)"),
        "{err}"
    );
    let unknown =
        "(n_balls: 9, ball_diameter_m: 0.008, pitch_diameter_m: 0.04, contact_angle: 1.0)";
    let err = ron::from_str::<Geometry>(unknown).unwrap_err().to_string();
    assert!(err.contains("contact_angle"), "{err}");
}

#[test]
fn ron_defaults_and_degrees() {
    let g: Geometry = ron::from_str(
        "(n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3, contact_angle_deg: 0.0)",
    )
    .unwrap();
    assert_eq!(g, Geometry::paper_mb_er_16k());
    let g: Geometry = ron::from_str(
        "(n_balls: 12, ball_diameter_m: 0.01, pitch_diameter_m: 0.06, contact_angle_deg: 60.0, radial_clearance_m: 1e-5)",
    )
    .unwrap();
    assert_eq!(g.contact_angle_rad(), 60f64.to_radians());
    assert!((g.gamma() - 0.01 / 0.06 * 0.5).abs() < 1e-15);
    assert_eq!(g.radial_clearance_m(), 1e-5);
    let spec = GeometrySpec::from(g);
    assert!((spec.contact_angle_deg - 60.0).abs() < 1e-12);
}

#[test]
fn race_speeds_validate() {
    assert_eq!(
        RaceSpeeds::new(f64::NAN, 0.0).unwrap_err().to_string(),
        "inner_hz = NaN must be finite"
    );
    assert!(RaceSpeeds::new(0.0, f64::INFINITY).is_err());
    assert!(RaceSpeeds::outer_rotating_rpm(f64::NAN).is_err());
    let s = RaceSpeeds::inner_rotating_rpm(1797.0).unwrap();
    assert_eq!((s.inner_hz, s.outer_hz), (1797.0 / 60.0, 0.0));
    assert_eq!(RaceSpeeds::new(10.0, 25.0).unwrap().relative_hz(), 15.0);
    let r: RotatingRace = ron::from_str("Outer").unwrap();
    assert_eq!(r, RotatingRace::Outer);
}

#[test]
fn multiples_are_nan_without_relative_motion() {
    let g = Geometry::paper_mb_er_16k();
    let f = g.frequencies(&RaceSpeeds::new(5.0, 5.0).unwrap());
    assert_eq!(f.reference_hz, 0.0);
    assert_eq!(f.ball_spin_hz, 0.0);
    assert_eq!(f.bpfo_hz, 0.0);
    assert!(
        (f.cage_hz - 5.0).abs() < 1e-12,
        "rigid-body rotation: cage turns with the races"
    );
    assert!(f.multiples().cage.is_nan());
}

#[test]
fn ball_index_and_angles() {
    assert!(validate_ball_index(1, 9).is_ok());
    assert!(validate_ball_index(9, 9).is_ok());
    let err = validate_ball_index(0, 9).unwrap_err();
    assert_eq!(err.field(), "j");
    assert!(err.to_string().contains("1-based"), "{err}");
    assert!(validate_ball_index(10, 9).is_err());
    assert_eq!(base_angle_rad(1, 9), 0.0);
    assert!((base_angle_rad(2, 9) - 40f64.to_radians()).abs() < 1e-15);
    assert!((base_angle_rad(4, 9) - 120f64.to_radians()).abs() < 1e-15);
    // θ_0 = π − μ = 100° for fault balls 2 and 4 (model.md §5.2): μ = 80°.
    let mu = 0.5 * (base_angle_rad(2, 9) + base_angle_rad(4, 9));
    assert!(((PI - mu).to_degrees() - 100.0).abs() < 1e-12);
    // One cage turn brings every ball back.
    let g = Geometry::paper_mb_er_16k();
    let s = RaceSpeeds::outer_rotating_rpm(3600.0).unwrap();
    let w = g.cage_angular_rate_rad_s(&s);
    let t = TAU / w;
    let a = ball_angle_rad(3, 9, w, t, 0.3);
    assert!((a - base_angle_rad(3, 9) - 0.3 - TAU).abs() < 1e-12);
    assert_eq!(wrap_angle_rad(-1e-20), 0.0);
    assert!((wrap_angle_rad(-0.5) - (TAU - 0.5)).abs() < 1e-15);
}

/// The geometry of `deg` degrees read from RON, then written and read again.
fn deg_round_trip(deg: f64) -> (Geometry, Geometry) {
    let text = format!(
        "(n_balls: 9, ball_diameter_m: 0.00794, pitch_diameter_m: 0.03932, contact_angle_deg: {deg:?}, radial_clearance_m: 0.0)"
    );
    let g: Geometry = ron::from_str(&text).unwrap();
    let back: Geometry = ron::from_str(&ron::to_string(&g).unwrap()).unwrap();
    (g, back)
}

#[test]
fn contact_angle_of_one_and_a_half_degrees_reads_back_bit_for_bit() {
    // Found by the scenario_ron fuzz target: 1.5° -> rad -> to_degrees() is one unit in the last
    // place off, and read again gave other radians.
    let rad = 1.5f64.to_radians();
    assert_ne!(
        rad.to_degrees().to_radians(),
        rad,
        "the case this test is for"
    );
    let (g, back) = deg_round_trip(1.5);
    assert_eq!(g.contact_angle_rad(), rad);
    assert_eq!(back.contact_angle_rad().to_bits(), rad.to_bits());
    assert_eq!(back, g);
}

proptest! {
    #[test]
    fn a_written_geometry_reads_back_bit_for_bit(deg in 0.0f64..90.0) {
        let (g, back) = deg_round_trip(deg);
        prop_assert_eq!(back.contact_angle_rad().to_bits(), g.contact_angle_rad().to_bits());
        // The degrees written are those read, to within a few units in the last place.
        let written = GeometrySpec::from(g).contact_angle_deg;
        prop_assert!((written - deg).abs() <= 8.0 * f64::EPSILON * deg.max(1.0));
    }
}

/// A geometry that gives the other fields but not the contact angle is refused naming the field
/// (it used to read as 0 silently); a deep-groove bearing writes `contact_angle_deg: 0.0`.
#[test]
fn a_missing_contact_angle_is_an_error_naming_it() {
    let text = "(n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3)";
    let err = ron::from_str::<Geometry>(text).unwrap_err().to_string();
    assert!(err.contains("contact_angle_deg"), "{err}");
    let file = format!("(name: \"x\", {}", &text[1..]);
    let err = ron::from_str::<bearing_kinematics::StrictGeometryFile>(&file)
        .unwrap_err()
        .to_string();
    assert!(err.contains("contact_angle_deg"), "{err}");
    // Given, it reads into the file form.
    let given = file.replace(')', ", contact_angle_deg: 0.0)");
    let f: bearing_kinematics::GeometryFile =
        ron::from_str::<bearing_kinematics::StrictGeometryFile>(&given)
            .unwrap()
            .into();
    assert_eq!(f.geometry().unwrap(), Geometry::paper_mb_er_16k());
}

/// Balls that cannot fit on the pitch circle (adjacent balls overlap, D_b > D sin(π/N)) are
/// refused with the numbers; a full complement that just fits is accepted.
#[test]
fn overlapping_balls_are_refused_with_the_numbers() {
    for n in [40, 1000] {
        let err = Geometry::new(n, 7.94e-3, 39.32e-3, 0.0, 0.0).unwrap_err();
        assert_eq!(err.field(), "n_balls");
        let msg = err.to_string();
        assert!(msg.contains(&format!("n_balls = {n}")), "{msg}");
        assert!(msg.contains("0.00794") && msg.contains("0.03932"), "{msg}");
        assert!(
            msg.contains("overlap") && msg.contains("at most 15"),
            "{msg}"
        );
    }
    // 15 balls fit (D sin(π/15) = 8.18 mm ≥ 7.94 mm), 16 do not (7.67 mm).
    assert!(Geometry::new(15, 7.94e-3, 39.32e-3, 0.0, 0.0).is_ok());
    assert!(Geometry::new(16, 7.94e-3, 39.32e-3, 0.0, 0.0).is_err());
    // Touching balls (D_b = D sin(π/N) exactly) fit.
    let d = 0.04;
    let touching = d * (PI / 12.0).sin();
    assert!(Geometry::new(12, touching, d, 0.0, 0.0).is_ok());
    // Through RON too.
    let text =
        "(n_balls: 40, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3, contact_angle_deg: 0)";
    let err = ron::from_str::<Geometry>(text).unwrap_err().to_string();
    assert!(err.contains("overlap"), "{err}");
}

/// Huge values are echoed in scientific notation, not as hundreds of digits.
#[test]
fn huge_values_print_short() {
    use bearing_kinematics::Num;
    assert_eq!(Num(0.5).to_string(), "0.5");
    assert_eq!(Num(-2.0).to_string(), "-2");
    assert_eq!(Num(0.0).to_string(), "0");
    assert_eq!(Num(1e300).to_string(), "1e300");
    assert_eq!(Num(-1.5e-20).to_string(), "-1.5e-20");
    let msg = Geometry::new(9, 1e300, 0.04, 0.0, 0.0)
        .unwrap_err()
        .to_string();
    assert_eq!(
        msg,
        "ball_diameter_m = 1e300 must be smaller than pitch_diameter_m = 0.04"
    );
}
