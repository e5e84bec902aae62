use super::*;
use proptest::prelude::*;

// Paper kinematics at 3600 rpm, outer race rotating (model.md §2).
fn paper_rates() -> KinematicRates {
    KinematicRates::from_hz(36.058, 60.0, 0.0, 142.506)
}

fn paper_cage() -> Fault {
    Fault::CageFriction(CageFriction::new(vec![2, 4], 0.1, 1e-4))
}

#[test]
fn pulse_edges_follow_the_train() {
    let m = FaultModel::resolve(&[paper_cage()], 9, &paper_rates(), 0.0).unwrap();
    let t0 = 1.0 / 142.506;
    let mut t = 0.0;
    let mut edges = Vec::new();
    for _ in 0..6 {
        t = m.next_breakpoint(t).unwrap();
        edges.push(t);
    }
    let expect = [1e-4, t0, t0 + 1e-4, 2.0 * t0, 2.0 * t0 + 1e-4, 3.0 * t0];
    for (e, x) in edges.iter().zip(expect) {
        assert!((e - x).abs() < 1e-15, "{e} vs {x}");
    }
}

#[test]
fn pulse_is_on_its_closed_interval() {
    let tr = PulseTrain {
        period_s: 0.01,
        width_s: 0.001,
        offset_s: 0.002,
    };
    assert_eq!(tr.value(0.002), 1.0);
    assert_eq!(tr.value(0.003), 1.0);
    assert_eq!(tr.value(0.0031), 0.0);
    assert_eq!(tr.value(0.0019), 0.0);
    assert_eq!(tr.value(0.012), 1.0);
    // Periodic backwards too (offset is a phase).
    assert_eq!(tr.value(-0.0075), 1.0);
}

#[test]
fn theta0_rule_gives_100_degrees_for_balls_2_and_4() {
    let th = opposite_fault_balls_theta0(&[2, 4], 9).unwrap();
    assert!(
        (th.to_degrees() - 100.0).abs() < 1e-12,
        "{}",
        th.to_degrees()
    );
    // A single ball at base angle 0 → θ_0 = π.
    assert!((opposite_fault_balls_theta0(&[1], 9).unwrap() - PI).abs() < 1e-15);
    // Evenly spread balls have no mean.
    assert!(opposite_fault_balls_theta0(&[1, 4, 7], 9).is_err());
}

#[test]
fn bad_fault_balls_name_the_field() {
    let mk = |balls| Fault::CageFriction(CageFriction::new(balls, 0.1, 1e-4));
    for balls in [vec![0], vec![10], vec![2, 2], vec![]] {
        let e = FaultModel::resolve(&[paper_cage(), mk(balls.clone())], 9, &paper_rates(), 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("faults[1].balls"), "{balls:?}: {e}");
    }
    let e = mk(vec![10]).validate(9).unwrap_err().to_string();
    assert!(e.contains("ball 10") && e.contains("1..=9"), "{e}");
}

#[test]
fn stiffness_must_stay_positive() {
    let f = Fault::CageFriction(CageFriction::new(vec![1], -1.0, 1e-4));
    assert!(f
        .validate(9)
        .unwrap_err()
        .to_string()
        .contains("stiffness_change"));
    // Two faults of ξ = -0.6 each on ball 1: each valid alone, together not.
    let g = Fault::CageFriction(CageFriction::new(vec![1], -0.6, 1e-4));
    assert!(FaultModel::resolve(std::slice::from_ref(&g), 9, &paper_rates(), 0.0).is_ok());
    let e = FaultModel::resolve(&[g.clone(), g], 9, &paper_rates(), 0.0).unwrap_err();
    assert!(e.to_string().contains("ball 1"), "{e}");
    // Negative ξ is fine.
    let h = Fault::CageFriction(CageFriction::new(vec![1], -0.15, 1e-4));
    let m = FaultModel::resolve(&[h], 9, &paper_rates(), 0.0).unwrap();
    let mut s = SegmentState::new(9);
    m.state_at(0.0, &mut s);
    assert!((s.stiffness_factor[0] - 0.85).abs() < 1e-15);
}

#[test]
fn pulse_width_and_period_are_checked() {
    let mut c = CageFriction::new(vec![2], 0.1, 0.0);
    assert!(c
        .validate(9)
        .unwrap_err()
        .to_string()
        .contains("pulse_width_s"));
    c.pulse_width_s = f64::NAN;
    assert!(c.validate(9).unwrap_err().to_string().contains("finite"));
    c.pulse_width_s = 0.01; // longer than 1/f_b = 7 ms
    let e = FaultModel::resolve(&[Fault::CageFriction(c)], 9, &paper_rates(), 0.0).unwrap_err();
    assert!(e.to_string().contains("pulse_width_s"), "{e}");
}

#[test]
fn out_of_balance_force_is_the_printed_form() {
    let o = OutOfBalance::new(100.0);
    let wc = TAU * 36.058;
    let t = 0.0123;
    let f = o.force(t, wc);
    let phi = 5f64.to_radians();
    assert!((f[0] - 100.0 * (wc * t + phi).cos()).abs() < 1e-12);
    assert!((f[1] - 100.0 * (wc * t - phi).sin()).abs() < 1e-12);
    let r = OutOfBalance {
        amplitude_n: 1.0,
        phase: Angle::Rad(5.0),
    };
    assert!((r.force(0.0, wc)[0] - 5f64.cos()).abs() < 1e-15);
    let m = FaultModel::resolve(
        &[
            Fault::OutOfBalance(o),
            Fault::ConstantLoad(ConstantLoad {
                fx_n: 100.0,
                fy_n: 100.0,
            }),
        ],
        9,
        &paper_rates(),
        0.0,
    )
    .unwrap();
    let g = m.external_force(t);
    assert!((g[0] - f[0] - 100.0).abs() < 1e-12 && (g[1] - f[1] - 100.0).abs() < 1e-12);
    let (s, c) = (wc * t).sin_cos();
    let h = m.external_force_rotated(c, s);
    assert!(
        (h[0] - g[0]).abs() < 1e-12 && (h[1] - g[1]).abs() < 1e-12,
        "{h:?} vs {g:?}"
    );
    assert!(m.next_breakpoint(0.0).is_none());
}

/// A ball enters an outer-race spall once per relative turn: over 1 s the entries over all balls
/// number BPFO = N |f_c − f_o| (± 1 per ball for the ends).
#[test]
fn outer_race_spall_is_met_at_bpfo() {
    let d = Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::OuterRace,
        depth_m: 1e-6,
        width: Angle::Deg(3.0),
        initial_angle: Angle::Deg(0.0),
    });
    let rates = paper_rates();
    let m = FaultModel::resolve(&[d], 9, &rates, 0.3).unwrap();
    let mut t = 0.0;
    let mut s = SegmentState::new(9);
    let mut prev = SegmentState::new(9);
    let mut entries = 0;
    let mut segments = 0;
    while let Some(b) = m.next_breakpoint(t) {
        if b > 1.0 {
            break;
        }
        m.segment_state(t, b, &mut s);
        // Constant on the segment: check at quarter points.
        let mut q = SegmentState::new(9);
        m.state_at(t + 0.25 * (b - t), &mut q);
        assert_eq!(q, s);
        m.state_at(t + 0.75 * (b - t), &mut q);
        assert_eq!(q, s);
        for j in 0..9 {
            if s.extra_clearance_m[j] > 0.0 && prev.extra_clearance_m[j] == 0.0 {
                entries += 1;
            }
        }
        std::mem::swap(&mut prev, &mut s);
        t = b;
        segments += 1;
    }
    let bpfo = 9.0 * (36.058f64 - 60.0).abs();
    assert!(
        (f64::from(entries) - bpfo).abs() <= 9.0,
        "{entries} entries vs BPFO {bpfo}"
    );
    assert!(segments > 400);
}

#[test]
fn ball_defect_meets_both_races_per_spin_turn() {
    let d = Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::Ball { ball: 3 },
        depth_m: 2e-6,
        width: Angle::Deg(10.0),
        initial_angle: Angle::Deg(90.0),
    });
    let m = FaultModel::resolve(&[d], 9, &paper_rates(), 0.0).unwrap();
    let mut s = SegmentState::new(9);
    let (mut t, mut hits, mut was) = (0.0, 0, false);
    while let Some(b) = m.next_breakpoint(t) {
        if b > 1.0 {
            break;
        }
        m.segment_state(t, b, &mut s);
        let on = s.extra_clearance_m[2] > 0.0;
        assert!(s.extra_clearance_m[..2].iter().all(|&v| v == 0.0));
        if on && !was {
            hits += 1;
        }
        was = on;
        t = b;
    }
    let expect = 2.0 * 142.506;
    assert!(
        (f64::from(hits) - expect).abs() <= 1.0,
        "{hits} vs {expect}"
    );
    let bad = LocalizedDefect {
        location: DefectLocation::Ball { ball: 0 },
        depth_m: 1e-6,
        width: Angle::Deg(10.0),
        initial_angle: Angle::Deg(0.0),
    };
    assert!(bad
        .validate(9)
        .unwrap_err()
        .to_string()
        .contains("location.ball"));
}

#[test]
fn faults_round_trip_through_ron() {
    let faults = vec![
        paper_cage(),
        Fault::OutOfBalance(OutOfBalance::new(8.0)),
        Fault::ConstantLoad(ConstantLoad {
            fx_n: 100.0,
            fy_n: 0.0,
        }),
        Fault::LocalizedDefect(LocalizedDefect {
            location: DefectLocation::InnerRace,
            depth_m: 1e-6,
            width: Angle::Rad(0.05),
            initial_angle: Angle::Deg(0.0),
        }),
    ];
    let s = ron::to_string(&faults).unwrap();
    let back: Vec<Fault> = ron::from_str(&s).unwrap();
    assert_eq!(back, faults);
    // Defaults: balls [2, 4], ξ 0.1, τ 0.1 ms, phase 5°.
    let d: Vec<Fault> =
        ron::from_str("[CageFriction(()), OutOfBalance((amplitude_n: 1.2))]").unwrap();
    assert_eq!(d[0], paper_cage());
    assert_eq!(d[1], Fault::OutOfBalance(OutOfBalance::new(1.2)));
    let e = ron::from_str::<Vec<Fault>>("[CageFriction((bals: [2]))]").unwrap_err();
    assert!(e.to_string().contains("bals"), "{e}");
}

proptest! {
    /// Breakpoints are strictly increasing and the pulse state is constant between them.
    #[test]
    fn pulse_state_constant_between_breakpoints(
        xi in -0.5f64..0.5, tau in 1e-5f64..5e-3, off in -0.01f64..0.01, t in 0.0f64..0.2,
    ) {
        let f = Fault::CageFriction(CageFriction {
            balls: vec![1, 5], stiffness_change: xi, pulse_width_s: tau,
            period: PulsePeriod::Seconds(6e-3), offset_s: off,
        });
        let m = FaultModel::resolve(&[f], 9, &paper_rates(), 0.0).unwrap();
        let b1 = m.next_breakpoint(t).unwrap();
        let b2 = m.next_breakpoint(b1).unwrap();
        prop_assert!(b1 > t && b2 > b1 && b2 - b1 <= 6e-3 + 1e-12);
        let mut s = SegmentState::new(9);
        let mut q = SegmentState::new(9);
        m.segment_state(b1, b2, &mut s);
        for frac in [0.01, 0.3, 0.99] {
            m.state_at(b1 + frac * (b2 - b1), &mut q);
            prop_assert_eq!(&q, &s);
        }
    }
}

/// A 1 m spall on a 7.94 mm ball bearing is refused naming `depth_m`; a 100 µm one is fine.
#[test]
fn implausible_defect_depth_is_refused_for_the_geometry() {
    let g = bearing_kinematics::Geometry::paper_mb_er_16k();
    let defect = |depth_m: f64| {
        Fault::LocalizedDefect(LocalizedDefect {
            location: DefectLocation::OuterRace,
            depth_m,
            width: Angle::Deg(2.0),
            initial_angle: Angle::Deg(0.0),
        })
    };
    defect(1e-4).validate_for(&g).unwrap();
    for depth in [1.0, 7.94e-3, 1e300] {
        let e = defect(depth).validate_for(&g).unwrap_err();
        let FaultError::InvalidField { field, message } = &e;
        assert_eq!(field, "depth_m");
        assert!(message.contains("ball diameter 0.00794 m"), "{message}");
        assert!(message.len() < 200, "{message}");
    }
    // The geometry-free checks still run first.
    let e = defect(-1.0).validate_for(&g).unwrap_err();
    assert!(
        e.to_string().contains("depth_m") && e.to_string().contains(">= 0"),
        "{e}"
    );
}

/// Walks the breakpoints of `m` over [0, t_end] and returns the entry times of each ball slot
/// into a defect, checking the state is constant on every segment.
fn defect_entries(m: &FaultModel, t_end: f64) -> Vec<(usize, f64)> {
    let n = m.n_balls();
    let (mut t, mut s, mut prev) = (0.0, SegmentState::new(n), SegmentState::new(n));
    let mut q = SegmentState::new(n);
    let mut entries = Vec::new();
    while let Some(b) = m.next_breakpoint(t) {
        assert!(b > t, "breakpoints must advance: {b} after {t}");
        if b > t_end {
            break;
        }
        m.segment_state(t, b, &mut s);
        m.state_at(t + 0.2 * (b - t), &mut q);
        assert_eq!(q, s, "state not constant on [{t}, {b}]");
        for j in 0..n {
            if s.extra_clearance_m[j] > 0.0 && prev.extra_clearance_m[j] == 0.0 {
                entries.push((j, t));
            }
        }
        std::mem::swap(&mut prev, &mut s);
        t = b;
    }
    entries
}

fn outer_spall(width_deg: f64) -> Fault {
    Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::OuterRace,
        depth_m: 1e-6,
        width: Angle::Deg(width_deg),
        initial_angle: Angle::Deg(0.0),
    })
}

/// A vanishing slip takes the jittered path and gives the breakpoints of the exact one (to
/// 1e-9 s): the two implementations check each other.
#[test]
fn tiny_slip_reproduces_the_exact_defect_windows() {
    let exact = FaultModel::resolve(&[outer_spall(3.0)], 9, &paper_rates(), 0.3).unwrap();
    let slip = Slip {
        jitter_fraction: 1e-12,
        seed: 1,
    };
    let jittered = exact.clone().with_slip(slip).unwrap();
    let a = defect_entries(&exact, 0.5);
    let b = defect_entries(&jittered, 0.5);
    assert!(a.len() > 100);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0, y.0);
        assert!((x.1 - y.1).abs() < 1e-9, "{x:?} vs {y:?}");
    }
}

/// With 2 % slip the spacing of successive defect entries has a standard deviation of 2 % of
/// the mean spacing 1/BPFO (within 10 %, 4.5 standard errors, on ~1 000 impacts), and the
/// mean spacing stays 1/BPFO.
#[test]
fn slip_jitters_the_impact_spacing_by_the_stated_fraction() {
    let slip = Slip {
        jitter_fraction: 0.02,
        seed: 7,
    };
    let m = FaultModel::resolve(&[outer_spall(2.0)], 9, &paper_rates(), 0.3)
        .unwrap()
        .with_slip(slip)
        .unwrap();
    let entries = defect_entries(&m, 5.0);
    let times: Vec<f64> = entries.iter().map(|e| e.1).collect();
    let gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let n = gaps.len() as f64;
    let mean = gaps.iter().sum::<f64>() / n;
    let sd = (gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n).sqrt();
    let bpfo = 9.0 * (60.0 - 36.058);
    assert!((mean * bpfo - 1.0).abs() < 1e-3, "mean gap {mean}");
    // ~1 070 gaps: the sample sd has a relative standard error of 1/√(2n) ≈ 2.2 %.
    assert!(
        (sd * bpfo / 0.02 - 1.0).abs() < 0.1,
        "sd {} of the spacing",
        sd * bpfo
    );
    // Successive entries are successive balls (the jitter never swaps two passes).
    let step = |w: &[(usize, f64)]| (w[1].0 + 9 - w[0].0) % 9;
    let first = step(&entries[..2]);
    assert!(first == 1 || first == 8);
    for w in entries.windows(2) {
        assert_eq!(step(w), first, "{w:?}");
    }
}

#[test]
fn slip_out_of_range_names_the_field() {
    let m = FaultModel::resolve(&[outer_spall(2.0)], 9, &paper_rates(), 0.0).unwrap();
    let e = m
        .with_slip(Slip {
            jitter_fraction: 0.5,
            seed: 0,
        })
        .unwrap_err();
    assert!(e.to_string().starts_with("`slip.jitter_fraction`"), "{e}");
}

/// The CWRU 6205's 0.007 in outer-race spall: width L/r_o and the ball's sagitta as depth.
#[test]
fn spall_from_size_uses_the_raceway_radius_and_the_balls_sagitta() {
    let g = Geometry::cwru_6205();
    let l = 0.007 * 0.0254;
    let d = LocalizedDefect::spall(DefectLocation::OuterRace, l, 0.28e-3, &g).unwrap();
    let r_o = 0.5 * (g.pitch_diameter_m() + g.ball_diameter_m());
    assert!((d.width.to_rad() - l / r_o).abs() < 1e-15);
    // Sagitta ≈ L²/(8 r_b) for L ≪ r_b: 1.0 µm for the 6205.
    let r_b = 0.5 * g.ball_diameter_m();
    let approx = l * l / (8.0 * r_b);
    assert!(
        (d.depth_m / approx - 1.0).abs() < 1e-3,
        "{} vs {approx}",
        d.depth_m
    );
    // A shallow pit limits the depth.
    let shallow = LocalizedDefect::spall(DefectLocation::InnerRace, l, 2e-7, &g).unwrap();
    assert_eq!(shallow.depth_m, 2e-7);
    let e = LocalizedDefect::spall(DefectLocation::Ball { ball: 1 }, 0.02, 1e-4, &g).unwrap_err();
    assert!(e.to_string().starts_with("`length_m`"), "{e}");
}
