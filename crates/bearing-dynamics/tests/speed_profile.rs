//! Speed profiles and slip in the dynamic model, against independent truth: the warped time of
//! each defect impact, the count of impacts over a run-up, the s² law of an unbalance force,
//! and the constant-speed model reached through the profile path.

mod common;

use bearing_dynamics::bearing_faults::{
    Angle, DefectLocation, Fault, LocalizedDefect, OutOfBalance, SegmentState,
};
use bearing_dynamics::{simulate, Scenario};
use bearing_kinematics::{Slip, SpeedProfile};

fn outer_spall() -> Fault {
    Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::OuterRace,
        depth_m: 1e-6,
        width: Angle::Deg(2.0),
        initial_angle: Angle::Deg(0.0),
    })
}

/// Times at which some ball enters the defect, found by walking the model's breakpoints and
/// reading the fault state (the extra clearance) at each segment's midpoint.
fn entry_times(s: &Scenario, t_end: f64) -> Vec<f64> {
    let m = s.model().unwrap();
    let n = m.n_balls();
    let mut st = SegmentState::new(n);
    let (mut t, mut inside, mut out) = (0.0, vec![false; n], Vec::new());
    while let Some(b) = m.next_breakpoint_time(t) {
        assert!(b > t);
        if b > t_end {
            break;
        }
        let mid = 0.5 * (t + b);
        let tau = m.time_warp().map_or(mid, |w| w.warped(mid));
        m.faults().state_at(tau, &mut st);
        for (was, e) in inside.iter_mut().zip(&st.extra_clearance_m) {
            let on = *e > 0.0;
            // A ball inside the defect at t = 0 did not enter it.
            if on && !*was && t > 0.0 {
                out.push(t);
            }
            *was = on;
        }
        t = b;
    }
    out
}

fn ramp_scenario() -> Scenario {
    let mut s = common::short("healthy.ron", 0.1, 1.0, 1e5);
    s.faults.push(outer_spall());
    s.speed_profile = SpeedProfile::Ramp {
        start_rpm: 1800.0,
        end_rpm: 3600.0,
        duration_s: 1.0,
    };
    s
}

/// Under a 2:1 run-up each impact lands where the warped time has advanced by exactly one
/// nominal BPFO period since the last (to 1e-9 s), while the spacing in real time shrinks
/// from 1/(BPFO/2) to 1/BPFO; the number of impacts is ∫ BPFO(t) dt.
#[test]
fn run_up_impacts_follow_the_integral_of_the_speed() {
    let s = ramp_scenario();
    let bpfo = s.frequencies().unwrap().bpfo_hz;
    let w = s.time_warp().unwrap().unwrap();
    let times = entry_times(&s, 1.1);
    for p in times.windows(2) {
        let dtau = w.warped(p[1]) - w.warped(p[0]);
        assert!(
            (dtau * bpfo - 1.0).abs() < 1e-6,
            "Δτ·BPFO = {}",
            dtau * bpfo
        );
    }
    let first_gap = times[1] - times[0];
    let last_gap = times[times.len() - 1] - times[times.len() - 2];
    assert!(
        (first_gap * bpfo - 2.0).abs() < 0.01,
        "{}",
        first_gap * bpfo
    );
    assert!((last_gap * bpfo - 1.0).abs() < 0.01, "{}", last_gap * bpfo);
    // τ(1.1) = 0.5·0.1 + 0.75·1 = 0.8 s of nominal rotation.
    let expected = bpfo * 0.8;
    assert!(
        (times.len() as f64 - expected).abs() <= 1.0,
        "{} vs {expected}",
        times.len()
    );
}

/// With slip the warped spacing of the impacts varies by the stated fraction (5 s: the run-up,
/// then 4 s at the top speed).
#[test]
fn slip_jitters_the_run_up_impacts() {
    let mut s = ramp_scenario();
    s.slip = Slip {
        jitter_fraction: 0.02,
        seed: 4,
    };
    let bpfo = s.frequencies().unwrap().bpfo_hz;
    let w = s.time_warp().unwrap().unwrap();
    s.duration_s = 5.0;
    let times = entry_times(&s, 5.1);
    let gaps: Vec<f64> = times
        .windows(2)
        .map(|p| (w.warped(p[1]) - w.warped(p[0])) * bpfo)
        .collect();
    let n = gaps.len() as f64;
    let mean = gaps.iter().sum::<f64>() / n;
    let sd = (gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!((mean - 1.0).abs() < 0.005, "mean {mean}");
    // ~1 030 gaps: the sample sd has a relative standard error of 1/√(2n) ≈ 2.2 %.
    assert!((sd / 0.02 - 1.0).abs() < 0.1, "sd {sd} on {n} gaps");
}

/// An unbalance force grows with the square of the speed and turns with the warped angle:
/// F(t) = s(t)² F_constant(τ(t)).
#[test]
fn unbalance_force_scales_with_the_square_of_the_speed_factor() {
    let mut s = ramp_scenario();
    s.faults = vec![Fault::OutOfBalance(OutOfBalance::new(10.0))];
    let mut c = s.clone();
    c.speed_profile = SpeedProfile::Constant;
    let (m, mc) = (s.model().unwrap(), c.model().unwrap());
    let w = s.time_warp().unwrap().unwrap();
    let weight = s.mass_kg * s.gravity_m_s2;
    for &t in &[0.05, 0.3, 0.6, 1.05] {
        let f = m.eval_external(t);
        let fc = mc.eval_external(w.warped(t));
        let k2 = w.factor(t).powi(2);
        for i in 0..2 {
            let base = if i == 0 { weight } else { 0.0 };
            let (a, b) = (f[i] - base, k2 * (fc[i] - base));
            assert!((a - b).abs() < 1e-9, "t {t}, component {i}: {a} vs {b}");
        }
        assert!(k2 < 1.0 || t > 1.0);
    }
}

/// A profile that holds the nominal speed takes the warped path and reproduces the constant-
/// speed response (to 1e-9 of its RMS): the profile path adds no error of its own.
#[test]
fn a_flat_profile_reproduces_the_constant_speed_response() {
    let mut c = common::short("light_load_fce_100.ron", 0.01, 0.02, 1e6);
    c.faults.push(outer_spall());
    let mut p = c.clone();
    p.speed_profile = SpeedProfile::Table(vec![(0.0, c.driven_race_rpm())]);
    let (rc, rp) = (simulate(&c).unwrap(), simulate(&p).unwrap());
    let rms = (rc.ax_m_s2.iter().map(|v| v * v).sum::<f64>() / rc.ax_m_s2.len() as f64).sqrt();
    let max = rc
        .ax_m_s2
        .iter()
        .zip(&rp.ax_m_s2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(max < 1e-9 * rms, "max |Δẍ| {max:e} vs rms {rms:e}");
    assert_eq!(rc.stats.breakpoints, rp.stats.breakpoints);
}

#[test]
fn bad_profile_names_the_field() {
    let mut s = ramp_scenario();
    s.speed_profile = SpeedProfile::Ramp {
        start_rpm: 1800.0,
        end_rpm: -1.0,
        duration_s: 1.0,
    };
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("speed_profile.Ramp.end_rpm"), "{e}");
    let text = "(speed_profile: Sinusoidal(amplitude_fraction: 0.1, frequency_hz: 2.0), \
                slip: (jitter_fraction: 0.01, seed: 3))";
    let s = Scenario::from_ron_str(text).unwrap();
    s.validate().unwrap();
    // The defaults are left out of the RON written, so old files and keys stay as they were.
    let plain = Scenario::default().to_ron_string().unwrap();
    assert!(!plain.contains("speed_profile") && !plain.contains("slip"));
}

/// The measured-record example of the README parses, validates and simulates: 12 kHz, 1 s, the
/// stated SNR met exactly.
#[test]
fn the_measured_record_example_runs() {
    let mut s = Scenario::from_ron_file(common::fixture("measured_outer_race.ron")).unwrap();
    s.duration_s = 0.2;
    let m = bearing_dynamics::simulate_measured(&s).unwrap();
    assert_eq!(m.record.sample_rate_hz, 12_000.0);
    assert_eq!(m.record.signal.len(), 2400);
    let snr = 20.0 * (m.record.signal_rms_m_s2 / m.record.noise_rms_m_s2).log10();
    assert!(snr.abs() < 1e-9, "SNR {snr} dB");
}
