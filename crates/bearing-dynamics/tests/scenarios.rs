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
