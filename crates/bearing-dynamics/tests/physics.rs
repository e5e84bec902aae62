//! Physics checks against independent truth: a second integrator, conservation of energy, the
//! static balance, kinematic frequencies, the equivalence of the two sign conventions, a naive
//! re-implementation of the contact forces.

mod common;

use bearing_dynamics::bearing_faults::{Angle, DefectLocation, Fault, LocalizedDefect};
use bearing_dynamics::{
    simulate, static_equilibrium, EquilibriumError, InitialState, Integrator, Record, Response,
    Scenario, SignConvention, Speed, Theta0,
};
use bearing_integrators::{NewmarkSettings, Rk45Settings};

fn rk45(rtol: f64) -> Integrator {
    Integrator::Rk45(Rk45Settings {
        rtol,
        atol: 1e-16,
        ..Default::default()
    })
}

fn newmark(dt: f64) -> Integrator {
    Integrator::Newmark(NewmarkSettings {
        dt,
        ..Default::default()
    })
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Newmark (1 µs, breakpoints at the pulse edges) and RK45 (rtol 1e-8) agree on ẍ of the
/// f_ce = 100 N case over 0.1 s.
#[test]
fn newmark_and_rk45_agree_on_the_fault_case() {
    let mut s = common::short("light_load_fce_100.ron", 0.0, 0.1, 1e6);
    let nm = simulate(&s).unwrap();
    s.integrator = rk45(1e-8);
    let rk = simulate(&s).unwrap();
    let d = max_abs_diff(&nm.ax_m_s2, &rk.ax_m_s2);
    let rel = d / common::rms(&rk.ax_m_s2);
    eprintln!(
        "Newmark vs RK45: max|dax| = {d:.3e} m/s^2, rms(ax) = {:.3e}, ratio {rel:.3e}; \
         Newmark {:?}; RK45 {:?}",
        common::rms(&rk.ax_m_s2),
        nm.stats,
        rk.stats
    );
    assert!(rel <= 2e-3, "max|dax|/rms = {rel:e}");
    // ẍ from the derivative of the continuous extension (no extra evaluation per sample) agrees
    // as well: the difference is Newmark's own error.
    s.integrator = Integrator::Rk45(Rk45Settings {
        rtol: 1e-8,
        atol: 1e-16,
        derivative: bearing_integrators::DenseDerivative::Interpolate,
        ..Default::default()
    });
    let rki = simulate(&s).unwrap();
    let rel_i = max_abs_diff(&nm.ax_m_s2, &rki.ax_m_s2) / common::rms(&rki.ax_m_s2);
    let rel_rk = max_abs_diff(&rk.ax_m_s2, &rki.ax_m_s2) / common::rms(&rk.ax_m_s2);
    eprintln!(
        "RK45 interpolated derivative: vs Newmark {rel_i:.3e}, vs evaluated {rel_rk:.3e}, \
         {} evaluations",
        rki.stats.evaluations
    );
    assert!(rel_i <= 2e-3 && rel_rk <= 1e-4);
    // Breakpoints honoured: one per pulse edge in (0, t_end).
    let t0 = 1.0 / nm.frequencies.ball_spin_hz;
    // Pulse n spans [n T_0, n T_0 + τ]; count its edges inside (0, t_end).
    let t_end = 0.1 - 1e-6;
    let edges: usize = (0..100)
        .map(|n| {
            let a = n as f64 * t0;
            usize::from(a > 0.0 && a < t_end) + usize::from(a + 1e-4 < t_end)
        })
        .sum();
    assert_eq!(nm.stats.breakpoints, edges, "breakpoints vs pulse edges");
    assert_eq!(nm.stats.breakpoints, rk.stats.breakpoints);
    // Newton iterations per step: with the extrapolating predictor nearly every step converges
    // in one iteration (one force + tangent evaluation); the rest need two.
    let per_step = nm.stats.newton_iterations as f64 / nm.stats.steps as f64;
    eprintln!(
        "Newton iterations per step: {per_step:.4} (max {})",
        nm.stats.max_newton_iterations
    );
    assert!(per_step <= 1.01 && nm.stats.max_newton_iterations <= 2);
}

/// Accepting a step on the Newton increment alone with the lagged tangent (the defaults, mostly
/// one iteration) gives the response of full Newton with the strict test (increment and residual
/// both below 1e-13, at least two iterations) to round-off.
#[test]
fn one_newton_iteration_gives_the_converged_response() {
    let mut s = common::short("light_load_fce_100.ron", 0.0, 0.02, 1e6);
    let fast = simulate(&s).unwrap();
    s.integrator = Integrator::Newmark(NewmarkSettings {
        dt: 1e-6,
        convergence: bearing_integrators::Convergence::IncrementAndResidual,
        newton_matrix: bearing_integrators::NewtonMatrix::Current,
        increment_tol: 1e-13,
        residual_tol: 1e-13,
        ..Default::default()
    });
    let strict = simulate(&s).unwrap();
    let rel = max_abs_diff(&fast.ax_m_s2, &strict.ax_m_s2) / common::rms(&strict.ax_m_s2);
    let it = |r: &Response| r.stats.newton_iterations as f64 / r.stats.steps as f64;
    eprintln!(
        "increment test: {:.4} iterations per step; strict: {:.4}; max|dax|/rms = {rel:.2e}",
        it(&fast),
        it(&strict)
    );
    assert!(it(&strict) >= 2.0);
    assert!(rel <= 1e-11, "max|dax|/rms = {rel:e}");
}

/// Breakpoints keep Newmark second order across the pulse edges: halving dt quarters the error
/// against a tight RK45 reference.
#[test]
fn newmark_is_second_order_across_pulse_edges() {
    let mut s = common::short("light_load_fce_100.ron", 0.0, 0.02, 1.25e5);
    s.integrator = rk45(1e-10);
    let reference = simulate(&s).unwrap();
    let mut errs = Vec::new();
    for dt in [8e-6, 4e-6, 2e-6] {
        s.integrator = newmark(dt);
        let r = simulate(&s).unwrap();
        errs.push(max_abs_diff(&r.x_m, &reference.x_m));
    }
    let (o1, o2) = ((errs[0] / errs[1]).log2(), (errs[1] / errs[2]).log2());
    eprintln!("Newmark x errors {errs:.3?}, observed orders {o1:.2} {o2:.2}");
    assert!(o1 > 1.8 && o2 > 1.8, "orders {o1} {o2}");
}

fn conservative_scenario(integrator: Integrator, duration_s: f64) -> Scenario {
    Scenario {
        damping_n_s_per_m: 0.0,
        speed: Speed {
            outer_rpm: 0.0,
            inner_rpm: 0.0,
        },
        initial_state: InitialState::Displaced {
            x_m: 1.5e-6,
            y_m: 0.4e-6,
        },
        theta0: Theta0::Explicit(Angle::Deg(7.0)),
        transient_s: 0.0,
        duration_s,
        output_rate_hz: 1e4,
        integrator,
        ..Scenario::default()
    }
}

/// Energy error |E(t) − E(0)| per sample, E(0) and the largest kinetic energy.
fn energy_errors(s: &Scenario) -> (Vec<f64>, f64, f64) {
    let model = s.model().unwrap();
    let r = simulate(s).unwrap();
    let InitialState::Displaced { x_m, y_m } = s.initial_state else {
        unreachable!()
    };
    let e0 = model.contact_energy(0.0, x_m, y_m) - s.mass_kg * s.gravity_m_s2 * x_m;
    let mut ke_max = 0.0f64;
    let errs = (0..r.x_m.len())
        .map(|i| {
            let ke = 0.5 * s.mass_kg * (r.vx_m_s[i].powi(2) + r.vy_m_s[i].powi(2));
            ke_max = ke_max.max(ke);
            let e = ke + model.contact_energy(0.0, r.x_m[i], r.y_m[i])
                - s.mass_kg * s.gravity_m_s2 * r.x_m[i];
            (e - e0).abs()
        })
        .collect();
    (errs, e0, ke_max)
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(0.0, f64::max)
}

/// With c = 0, both races at rest (the ball set stands still: autonomous) and no fault or forcing,
/// E = ½ m v² + Σ (2/5) K δ^{5/2} − m g x is conserved over 1 s from a displaced start
/// (RK45: a non-symplectic method, so drift would show). The start loses and regains contact
/// every cycle, and Q ∝ δ^{3/2} is not smooth at contact onset, which costs RK45 its order
/// there: at rtol 1e-10 it drifts 2.6e-5 over 1 s (measured), so this uses rtol 1e-12.
#[test]
fn energy_is_conserved_without_damping() {
    let s = conservative_scenario(rk45(1e-12), 1.0);
    let (errs, e0, ke_max) = energy_errors(&s);
    let drift = max(&errs);
    eprintln!(
        "energy (RK45 rtol 1e-12): E0 = {e0:.6e} J, max KE = {ke_max:.6e} J, max |E - E0| = \
         {drift:.3e} J = {:.3e} of |E0|, {:.3e} of max KE",
        drift / e0.abs(),
        drift / ke_max
    );
    assert!(
        ke_max > 0.5 * e0.abs(),
        "the start must really be displaced"
    );
    assert!(drift <= 1e-6 * e0.abs() && drift <= 1e-6 * ke_max);
}

/// Newmark average acceleration does not conserve this nonlinear energy exactly: its energy error
/// is a bounded O(dt²) oscillation, not a drift. At dt = 1 µs it stays below 2e-5 of E over 1 s,
/// the last tenth of the run is no worse than the first, and halving dt divides it by ~4.
#[test]
fn newmark_energy_error_is_bounded_and_second_order() {
    let (errs, e0, _) = energy_errors(&conservative_scenario(newmark(1e-6), 1.0));
    let n = errs.len();
    let (first, last) = (max(&errs[..n / 10]), max(&errs[n - n / 10..]));
    eprintln!(
        "energy (Newmark 1 us, 1 s): max rel {:.3e}, first 0.1 s {:.3e}, last 0.1 s {:.3e}",
        max(&errs) / e0.abs(),
        first / e0.abs(),
        last / e0.abs()
    );
    assert!(max(&errs) <= 2e-5 * e0.abs());
    assert!(
        last <= 1.5 * first,
        "energy error grows: {first:e} -> {last:e}"
    );
    let (e_half, _, _) = energy_errors(&conservative_scenario(newmark(0.5e-6), 0.1));
    let ratio = first / max(&e_half);
    eprintln!("energy error ratio dt 1 us / 0.5 us over 0.1 s: {ratio:.2}");
    assert!((3.0..5.5).contains(&ratio), "ratio {ratio}");
}

#[test]
fn static_equilibrium_balances_the_loads() {
    let mut cases: Vec<Scenario> = [
        "healthy.ron",
        "light_load_fce_1_2.ron",
        "light_load_fce_100.ron",
        "heavy_load.ron",
    ]
    .iter()
    .map(|f| Scenario::from_ron_file(common::fixture(f)).unwrap())
    .collect();
    let mut printed = cases[2].clone();
    printed.sign_convention = SignConvention::Printed;
    cases.push(printed);
    let mut clear = cases[0].clone();
    clear.geometry = bearing_kinematics::Geometry::new(9, 7.94e-3, 39.32e-3, 0.0, 5e-6).unwrap();
    cases.push(clear.clone());
    let mut roller = cases[3].clone();
    roller.contact.exponent = 10.0 / 9.0;
    roller.contact.load_deflection_factor = 1e9;
    cases.push(roller);
    for s in &cases {
        let m = s.model().unwrap();
        let e = static_equilibrium(&m, 0.0).unwrap();
        // Independent check of the residual from the force evaluation itself.
        let (fi, _) = m.eval_internal(0.0, e.x_m[0], e.x_m[1], false);
        let fe = m.eval_external(0.0);
        let res = (fi[0] - fe[0]).hypot(fi[1] - fe[1]);
        eprintln!(
            "{}: x = {:.4e}, y = {:.4e} m, residual {res:.2e} N in {} iterations",
            s.name, e.x_m[0], e.x_m[1], e.iterations
        );
        assert!(res <= 1e-9, "{}: residual {res:e} N", s.name);
        // Balls of the heavy case: the race moves along the load direction.
        if s.name == "heavy_load" {
            assert!(e.x_m[0] > 0.0 && e.x_m[1] > 0.0);
        }
    }
    // No load and a clearance: no unique equilibrium.
    clear.gravity_m_s2 = 0.0;
    let m = clear.model().unwrap();
    assert!(matches!(
        static_equilibrium(&m, 0.0),
        Err(EquilibriumError::NotUnique { .. })
    ));
    let e = simulate(&clear).unwrap_err().to_string();
    assert!(e.contains("clearance") && e.contains("Origin"), "{e}");
}

/// Local maxima of `amp` in [f_lo, f_hi] above `frac` of the band's maximum, ascending in f.
fn local_maxima(df: f64, amp: &[f64], f_lo: f64, f_hi: f64, frac: f64) -> Vec<f64> {
    let lo = (f_lo / df).ceil() as usize;
    let hi = (f_hi / df).floor() as usize;
    let max = amp[lo..=hi].iter().cloned().fold(0.0, f64::max);
    (lo..=hi)
        .filter(|&k| amp[k] > frac * max && amp[k] >= amp[k - 1] && amp[k] >= amp[k + 1])
        .map(|k| k as f64 * df)
        .collect()
}

/// Healthy bearing under gravity (paper Figs. 6–7): the spectra of ẍ contain the
/// varying-compliance family k f_VC only, f_VC = 9 f_c = 324.52 Hz.
#[test]
fn healthy_strongest_envelope_line_is_varying_compliance() {
    let s = common::short("healthy.ron", 0.05, 0.5, 1e5);
    let r = simulate(&s).unwrap();
    let fvc = r.frequencies.varying_compliance_hz;
    assert!((fvc - 324.52).abs() < 0.01);
    // Envelope |hilbert(ẍ − mean)|, mean removed, Hann, amplitude spectrum (bins of 2 Hz).
    let env = common::hilbert_envelope(&r.ax_m_s2);
    let (df, amp) = common::amplitude_spectrum(&env, r.sample_rate_hz);
    let (f_env, a_env) = common::strongest(df, &amp, 5.0, 5000.0);
    // Plain spectrum of ẍ − mean.
    let (df2, amp2) = common::amplitude_spectrum(&r.ax_m_s2, r.sample_rate_hz);
    let (f_raw, a_raw) = common::strongest(df2, &amp2, 5.0, 20000.0);
    eprintln!(
        "healthy: envelope strongest {f_env:.1} Hz ({a_env:.3e} m/s^2); raw spectrum strongest \
         {f_raw:.1} Hz ({a_raw:.3e}); f_VC = {fvc:.2} Hz"
    );
    for k in 1..=4 {
        let f = k as f64 * fvc;
        eprintln!(
            "  {k} f_VC = {f:.1} Hz: envelope {:.3e}, raw {:.3e}",
            common::peak_near(df, &amp, f, df),
            common::peak_near(df2, &amp2, f, df2)
        );
    }
    for f in [36.058, 72.116, 142.506, 285.0] {
        eprintln!(
            "  {f:.1} Hz: envelope {:.3e}, raw {:.3e}",
            common::peak_near(df, &amp, f, df),
            common::peak_near(df2, &amp2, f, df2)
        );
    }
    // What the model shows (reported, not tuned): both spectra consist of the varying-compliance
    // family only. The strongest envelope line is 2 f_VC and the strongest raw line 3 f_VC (next
    // to the ~1 kHz contact resonance); f_VC is the lowest line of the family. Cage and ball-spin
    // frequencies are absent.
    for (name, d, a) in [("envelope", df, &amp), ("raw", df2, &amp2)] {
        let lines = local_maxima(d, a, 5.0, 5000.0, 0.03);
        eprintln!("  {name} lines above 3 % of max: {lines:.1?}");
        for &f in &lines {
            let k = (f / fvc).round();
            assert!(
                k >= 1.0 && (f - k * fvc).abs() <= 3.0 * d,
                "{name}: line {f} Hz is not k f_VC"
            );
        }
        assert!(
            (lines[0] - fvc).abs() <= d,
            "{name}: lowest line {} Hz",
            lines[0]
        );
        let strongest = common::strongest(d, a, 5.0, 5000.0).1;
        for f in [36.058, 142.506] {
            assert!(
                common::peak_near(d, a, f, d) < 1e-4 * strongest,
                "{name}: line at {f} Hz"
            );
        }
    }
    assert!((f_env - 2.0 * fvc).abs() <= df && (f_raw - 3.0 * fvc).abs() <= df2);
}

/// The printed convention with θ_0 + π is the same system as the outer-race convention.
#[test]
fn sign_conventions_agree_when_theta0_differs_by_pi() {
    let mut a = common::short("light_load_fce_100.ron", 0.0, 0.02, 1e6);
    a.theta0 = Theta0::Explicit(Angle::Deg(100.0));
    let mut b = a.clone();
    b.sign_convention = SignConvention::Printed;
    b.theta0 = Theta0::Explicit(Angle::Deg(280.0));
    let ra = simulate(&a).unwrap();
    let rb = simulate(&b).unwrap();
    let rel = max_abs_diff(&ra.ax_m_s2, &rb.ax_m_s2) / common::rms(&ra.ax_m_s2);
    let relx = max_abs_diff(&ra.x_m, &rb.x_m) / common::rms(&ra.x_m);
    eprintln!("sign conventions: max|dax|/rms {rel:.2e}, max|dx|/rms {relx:.2e}");
    assert!(rel < 1e-8 && relx < 1e-10);
    // Without the shift they differ (the test can fail).
    b.theta0 = Theta0::Explicit(Angle::Deg(100.0));
    let rc = simulate(&b).unwrap();
    assert!(max_abs_diff(&ra.ax_m_s2, &rc.ax_m_s2) / common::rms(&ra.ax_m_s2) > 1e-2);
}

fn with_outer_spall(mut s: Scenario) -> Scenario {
    s.faults.push(Fault::LocalizedDefect(LocalizedDefect {
        location: DefectLocation::OuterRace,
        depth_m: 1e-6,
        width: Angle::Deg(2.0),
        initial_angle: Angle::Deg(0.0),
    }));
    s
}

/// An outer-race spall produces its kinematic line BPFO = N |f_c − f_o| = 215.5 Hz in the envelope
/// spectrum, far above the healthy bearing's level there.
#[test]
fn outer_race_spall_shows_bpfo() {
    let healthy = common::short("healthy.ron", 0.05, 0.5, 1e5);
    let spall = with_outer_spall(healthy.clone());
    let rh = simulate(&healthy).unwrap();
    let rs = simulate(&spall).unwrap();
    let bpfo = rs.frequencies.bpfo_hz;
    assert!((bpfo - 9.0 * (60.0 - 36.058)).abs() < 0.01);
    let spec =
        |r: &Response| common::amplitude_spectrum(&common::hilbert_envelope(&r.ax_m_s2), 1e5);
    let (df, ah) = spec(&rh);
    let (_, asp) = spec(&rs);
    let at_bpfo = common::peak_near(df, &asp, bpfo, df);
    let healthy_there = common::peak_near(df, &ah, bpfo, df);
    let (f_max, a_max) = common::strongest(df, &asp, 5.0, 1000.0);
    // Background: median of the spall spectrum over 5..1000 Hz.
    let mut band: Vec<f64> = asp[(5.0 / df) as usize..(1000.0 / df) as usize].to_vec();
    band.sort_by(f64::total_cmp);
    let median = band[band.len() / 2];
    eprintln!(
        "spall: envelope at BPFO {bpfo:.2} Hz = {at_bpfo:.3e} (healthy {healthy_there:.3e}, \
         median {median:.3e}); strongest line {f_max:.1} Hz = {a_max:.3e}; stats {:?}",
        rs.stats
    );
    assert!(at_bpfo > 10.0 * healthy_there);
    assert!(at_bpfo > 20.0 * median);
    // Entries and exits are breakpoints: two per ball passage, 2 BPFO per second.
    let expect = 2.0 * bpfo * 0.55;
    assert!(
        (rs.stats.breakpoints as f64 - expect).abs() <= 18.0,
        "{} breakpoints vs {expect}",
        rs.stats.breakpoints
    );
}

/// The recorded ball forces satisfy the equation of motion at every sample, and the load region
/// is the set of balls with Q > 0 at their kinematic angles.
#[test]
#[allow(clippy::needless_range_loop)]
fn recorded_ball_forces_close_the_equation_of_motion() {
    let mut s = common::short("light_load_fce_8.ron", 0.0, 0.01, 1e5);
    s.record = Record {
        ball_forces: true,
        load_region: true,
    };
    s.integrator = rk45(1e-9);
    let r = simulate(&s).unwrap();
    let q = r.ball_forces_n.as_ref().unwrap();
    let lr = r.load_region.as_ref().unwrap();
    let model = s.model().unwrap();
    let wc = model.cage_rad_s();
    let th0 = model.theta0_rad();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..r.time_s.len() {
        let t = r.time_s[i];
        let (mut sx, mut sy) = (0.0, 0.0);
        for j in 0..9 {
            let th = bearing_kinematics::ball_angle_rad(j + 1, 9, wc, t, th0);
            sx += q[j][i] * th.cos();
            sy += q[j][i] * th.sin();
            assert_eq!(lr.in_contact[i * 9 + j], q[j][i] > 0.0);
            let wrapped = bearing_kinematics::wrap_angle_rad(th);
            assert!((lr.angle_rad[i * 9 + j] - wrapped).abs() < 1e-9);
        }
        let f = model.faults().external_force(t);
        let rx = s.mass_kg * r.ax_m_s2[i] + s.damping_n_s_per_m * r.vx_m_s[i]
            - sx
            - s.mass_kg * s.gravity_m_s2
            - f[0];
        let ry = s.mass_kg * r.ay_m_s2[i] + s.damping_n_s_per_m * r.vy_m_s[i] - sy - f[1];
        worst = worst.max(rx.abs()).max(ry.abs());
        scale = scale.max(sx.abs()).max(sy.abs());
    }
    eprintln!("EOM residual from recorded forces: {worst:.2e} N (force scale {scale:.2e} N)");
    assert!(worst <= 1e-9 * scale, "{worst:e} N");
    assert!(lr.contacts(0).count() >= 1);
}
