//! Scenario files: fixtures load and run; bad files give clear errors.

mod common;

use bearing_dynamics::bearing_faults::{Angle, CageFriction, Fault, OutOfBalance};
use bearing_dynamics::{simulate, Integrator, Scenario, ScenarioError, Theta0};
use bearing_integrators::{NewmarkSettings, Rk45Settings};

const FIXTURES: [&str; 6] = [
    "healthy.ron",
    "light_load_fce_1_2.ron",
    "light_load_fce_8.ron",
    "light_load_fce_60.ron",
    "light_load_fce_100.ron",
    "heavy_load.ron",
];

#[test]
fn every_fixture_loads_and_runs() {
    for f in FIXTURES {
        let s = common::short(f, 0.0, 0.002, 1e5);
        let r = simulate(&s).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(r.time_s.len(), 200, "{f}");
        assert!(r.ax_m_s2.iter().all(|v| v.is_finite()), "{f}");
        assert!(r.stats.equilibrium_residual_n <= 1e-9, "{f}: {:?}", r.stats);
        assert!(r.initial_x_m[0] > 0.0, "{f}: gravity pushes the race down");
    }
}

#[test]
fn fixtures_say_what_the_paper_says() {
    let s = Scenario::from_ron_file(common::fixture("light_load_fce_1_2.ron")).unwrap();
    assert_eq!(
        s.faults,
        vec![
            Fault::CageFriction(CageFriction::new(vec![2, 4], 0.1, 1e-4)),
            Fault::OutOfBalance(OutOfBalance {
                amplitude_n: 1.2,
                phase: Angle::Deg(5.0)
            }),
        ]
    );
    assert!((s.theta0_rad().unwrap().to_degrees() - 100.0).abs() < 1e-12);
    let h = Scenario::from_ron_file(common::fixture("healthy.ron")).unwrap();
    // The healthy file spells out the documented defaults.
    let d = Scenario {
        name: "healthy".into(),
        duration_s: 4.0,
        ..Scenario::default()
    };
    assert_eq!(h, d);
    let heavy = Scenario::from_ron_file(common::fixture("heavy_load.ron")).unwrap();
    assert_eq!(heavy.faults.len(), 2);
}

#[test]
fn scenario_round_trips_through_ron() {
    let mut s = Scenario::from_ron_file(common::fixture("light_load_fce_8.ron")).unwrap();
    s.theta0 = Theta0::Explicit(Angle::Rad(0.5));
    s.integrator = Integrator::Rk45(Rk45Settings {
        rtol: 1e-8,
        ..Default::default()
    });
    let text = s.to_ron_string().unwrap();
    assert_eq!(Scenario::from_ron_str(&text).unwrap(), s);
}

#[test]
fn scenario_with_a_contact_angle_of_1_5_degrees_round_trips() {
    // The scenario_ron fuzz target's first crash (2026-12-16): a fixture scenario with
    // `contact_angle_deg: 1.5` wrote degrees that read back to radians one unit in the last place
    // off, so the written scenario was not the scenario.
    let text = std::fs::read_to_string(common::fixture("light_load_fce_60.ron"))
        .unwrap()
        .replace("contact_angle_deg: 0.0", "contact_angle_deg: 1.5");
    assert!(
        text.contains("contact_angle_deg: 1.5"),
        "the fixture names its contact angle"
    );
    let s = Scenario::from_ron_str(&text).unwrap();
    let back = Scenario::from_ron_str(&s.to_ron_string().unwrap()).unwrap();
    assert_eq!(back, s);
}

fn err(text: &str) -> ScenarioError {
    Scenario::from_ron_str(text).expect_err("must be rejected")
}

#[test]
fn syntax_error_has_line_and_column() {
    let e = err("(\n  name: \"x\",\n  mass_kg: 0.5\n  damping_n_s_per_m: 200.0,\n)");
    match &e {
        ScenarioError::Syntax { line, column, .. } => {
            assert_eq!(*line, 4, "{e}");
            assert!(*column >= 1, "{e}");
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("line 4, column"), "{msg}");
}

#[test]
fn unknown_field_is_named() {
    let e = err("(\n  mass_kgg: 0.5,\n)");
    let msg = e.to_string();
    assert!(
        matches!(e, ScenarioError::UnknownField { ref field, line: 2, .. } if field == "mass_kgg"),
        "{e:?}"
    );
    assert!(
        msg.contains("unknown field `mass_kgg`") && msg.contains("mass_kg"),
        "{msg}"
    );
    // Nested: inside a fault.
    let e = err("(faults: [CageFriction(bals: [2])])");
    assert!(e.to_string().contains("`bals`"), "{e}");
}

#[test]
fn bad_values_name_the_field() {
    let cases: [(&str, &str, &str); 10] = [
        ("(mass_kg: -0.5)", "mass_kg", "> 0"),
        ("(mass_kg: NaN)", "mass_kg", "finite"),
        (
            "(faults: [CageFriction(balls: [0, 2])])",
            "faults[0].balls",
            "ball 0",
        ),
        (
            "(faults: [CageFriction(balls: [2, 10])])",
            "faults[0].balls",
            "ball 10",
        ),
        ("(integrator: Newmark(dt: 0.0))", "integrator.dt", ""),
        ("(integrator: Newmark(dt: -1e-6))", "integrator.dt", ""),
        ("(integrator: Rk45(rtol: 0.0))", "integrator.rtol", ""),
        ("(output_rate_hz: 3e5)", "output_rate_hz", "integer"),
        ("(damping_n_s_per_m: -1.0)", "damping_n_s_per_m", ">= 0"),
        (
            "(geometry: (n_balls: 9, ball_diameter_m: -7.94e-3, pitch_diameter_m: 39.32e-3))",
            "ball_diameter_m",
            "positive",
        ),
    ];
    for (text, field, what) in cases {
        let msg = err(text).to_string();
        assert!(msg.contains(field) && msg.contains(what), "{text} -> {msg}");
    }
    let e = err("(faults: [CageFriction(stiffness_change: -1.2)])").to_string();
    assert!(
        e.contains("faults[0].stiffness_change") && e.contains("> 0"),
        "{e}"
    );
    let e = err("(transient_s: NaN)").to_string();
    assert!(e.contains("transient_s") && e.contains("finite"), "{e}");
}

#[test]
fn file_errors_name_the_file() {
    let dir = tempdir();
    let p = dir.join("bad.ron");
    std::fs::write(&p, "(mass_kg: -1.0)").unwrap();
    let e = Scenario::from_ron_file(&p).unwrap_err().to_string();
    assert!(e.contains("bad.ron") && e.contains("mass_kg"), "{e}");
    let e = Scenario::from_ron_file(dir.join("missing.ron"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.ron"), "{e}");
}

fn tempdir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("bearing-dynamics-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn newmark_stride_follows_output_rate() {
    let mut s = common::short("healthy.ron", 0.001, 0.002, 2e5);
    let p = s.plan().unwrap();
    assert_eq!((p.stride, p.first_sample, p.samples), (5, 200, 400));
    s.integrator = Integrator::Newmark(NewmarkSettings {
        stride: 3,
        ..Default::default()
    });
    assert!(s
        .validate()
        .unwrap_err()
        .to_string()
        .contains("integrator.stride"));
    let s = common::short("healthy.ron", 0.001, 0.002, 2e5);
    let r = simulate(&s).unwrap();
    assert_eq!(r.time_s.len(), 400);
    assert!((r.time_s[0] - 1e-3).abs() < 1e-12 && (r.time_s[399] - 2.995e-3).abs() < 1e-12);
}

/// Hostile sizes of issue 14: each is one typed error naming the field, never a panic or an
/// allocation abort.
#[test]
fn absurd_sizes_are_one_clear_error() {
    let geometry = |n: &str| {
        format!("(geometry: (n_balls: {n}, ball_diameter_m: 1e-9, pitch_diameter_m: 39.32e-3))")
    };
    for n in ["18446744073709551615", "1000000000", "1000000", "1001"] {
        let e = err(&geometry(n));
        let msg = e.to_string();
        assert!(
            matches!(&e, ScenarioError::Invalid { field, .. } if field == "geometry.n_balls"),
            "{n}: {e:?}"
        );
        assert!(msg.contains("at most 1000") && msg.contains(n), "{msg}");
    }
    // The limit itself is accepted.
    Scenario::from_ron_str(&geometry("1000")).unwrap();
    // dt = 1e-15 s plans 1.2e15 steps: accepted by the library (the command line refuses it
    // with an estimate), and the plan says how many.
    let s = Scenario::from_ron_str("(integrator: Newmark(dt: 1e-15))").unwrap();
    let plan = s.plan().unwrap();
    assert_eq!(plan.steps, 1_200_000 * 1_000_000_000);
    // dt = 1e-300 s would plan 1e300 steps: beyond the hard limit.
    let e = err("(integrator: Newmark(dt: 1e-300))").to_string();
    assert!(e.contains("integrator.dt") && e.contains("hard"), "{e}");
    // The default plan: 1.2 s at 1 µs.
    let plan = Scenario::default().plan().unwrap();
    assert_eq!(plan.steps, 1_200_000);
}

#[test]
fn huge_theta0_is_refused_with_the_cause() {
    let e = err("(theta0: Explicit(Deg(1e20)))").to_string();
    assert!(e.contains("theta0") && e.contains("modulo 360"), "{e}");
    Scenario::from_ron_str("(theta0: Explicit(Deg(3600.0)))").unwrap();
}

#[test]
fn a_file_that_is_not_ron_is_not_echoed() {
    let e = err("root:$6$secretsalt$hash:19000:0:99999:7:::\n").to_string();
    assert!(!e.contains("root") && !e.contains("secret"), "{e}");
    assert!(
        e.contains("line 1, column 1") && e.contains("not a RON value"),
        "{e}"
    );
    // Comments and the extension header are RON.
    Scenario::from_ron_str("// c\n/* d */ #![enable(unwrap_variant_newtypes)]\n()").unwrap();
    Scenario::from_ron_str("Scenario (mass_kg: 0.5)").unwrap();
    // A long token inside a RON file is quoted only as a short, escaped excerpt.
    let long = "x".repeat(5000);
    let e = err(&format!("(name: \"a\", {long}: 1)")).to_string();
    assert!(e.len() < 600, "{} bytes: {e}", e.len());
}

#[test]
fn a_fifo_or_huge_file_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    // A file over the limit (sparse: nothing is written) is refused by its size.
    let big = dir.path().join("big.ron");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(bearing_dynamics::scenario::MAX_SCENARIO_FILE_BYTES + 1)
        .unwrap();
    let e = Scenario::from_ron_file(&big).unwrap_err().to_string();
    assert!(e.contains("big.ron") && e.contains("larger than"), "{e}");
    // A FIFO without a writer is refused before it is opened (opening it would block).
    let fifo = dir.path().join("s.ron");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let e = Scenario::from_ron_file(&fifo).unwrap_err().to_string();
        assert!(
            e.contains("FIFO") && e.contains("not a regular file"),
            "{e}"
        );
    } else {
        eprintln!("mkfifo failed: the FIFO case is skipped");
    }
}

/// Issue "hostile inputs, second round": a long transient is blamed on `transient_s`, not on
/// `duration_s`; a huge value is echoed short; a UTF-8 byte-order mark is skipped; the
/// scenario's geometry errors name `geometry.FIELD`, overlapping balls among them.
#[test]
fn second_round_messages_name_the_right_field() {
    let e = err("(transient_s: 1e6, duration_s: 0.01)");
    assert!(
        matches!(&e, ScenarioError::Invalid { field, .. } if field == "transient_s"),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("transient_s = 1e6 s") && msg.len() < 300,
        "{msg}"
    );
    let e = err("(duration_s: 1e6)");
    assert!(
        matches!(&e, ScenarioError::Invalid { field, .. } if field == "duration_s"),
        "{e:?}"
    );
    let msg = err("(mass_kg: -1e300)").to_string();
    assert!(msg.contains("got -1e300") && msg.len() < 100, "{msg}");
    // A byte-order mark before the value.
    let s = Scenario::from_ron_str("\u{feff}(mass_kg: 0.25)").unwrap();
    assert_eq!(s.mass_kg, 0.25);
    let dir = tempdir();
    let p = dir.join("bom.ron");
    std::fs::write(&p, "\u{feff}// comment\n(mass_kg: 0.25)").unwrap();
    assert_eq!(Scenario::from_ron_file(&p).unwrap().mass_kg, 0.25);
    // 40 balls of 7.94 mm on a 39.32 mm pitch circle overlap.
    let e = err("(geometry: (n_balls: 40, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3))");
    assert!(
        matches!(&e, ScenarioError::Invalid { field, .. } if field == "geometry.n_balls"),
        "{e:?}"
    );
    assert!(e.to_string().contains("overlap"), "{e}");
    // Within a scenario the contact angle may be left out (0).
    let s = Scenario::from_ron_str(
        "(geometry: (n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3))",
    )
    .unwrap();
    assert_eq!(s.geometry, bearing_kinematics::Geometry::paper_mb_er_16k());
}
