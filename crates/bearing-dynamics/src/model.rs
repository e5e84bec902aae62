//! The 2-DOF bearing model (`model.md` §3–4): Hertzian ball contacts, faults, gravity.

use std::cell::Cell;

use bearing_contact::BallSet;
use bearing_faults::{FaultModel, SegmentState};
use bearing_integrators::{FirstOrderSystem, SecondOrderSystem};
use bearing_kinematics::TimeWarp;
use serde::{Deserialize, Serialize};

use crate::trig::FastRotation;

/// Sign convention of the contact compression (`model.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SignConvention {
    /// Physical outer-race convention (default): δ_j = −(x cos θ_j + y sin θ_j) − ε, and ball j
    /// pushes the outer race along +(cos θ_j, sin θ_j), so f_int = −Σ Q_j (cos θ_j, sin θ_j).
    #[default]
    OuterRace,
    /// The convention printed in the paper (eq. 1, 3): δ_j = x cos θ_j + y sin θ_j − ε with
    /// f_int = +Σ Q_j (cos θ_j, sin θ_j). Identical to `OuterRace` with θ_0 shifted by π.
    Printed,
}

impl SignConvention {
    /// s in δ_j = s (x cos θ_j + y sin θ_j) − ε and f_int = s Σ Q_j (cos θ_j, sin θ_j).
    #[inline]
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            SignConvention::OuterRace => -1.0,
            SignConvention::Printed => 1.0,
        }
    }
}

/// The assembled model: a [`SecondOrderSystem`] (dim 2, state (x, y)) and a [`FirstOrderSystem`]
/// (dim 4, state (x, y, ẋ, ẏ)) of `bearing-integrators`.
///
/// Equations (`model.md` §4): m ẍ + c ẋ + f_int,x = m g + F_x(t), m ÿ + c ẏ + f_int,y = F_y(t) with
/// f_int = s Σ_j Q_j (cos θ_j, sin θ_j), Q_j = K_j δ_j^n H(δ_j), δ_j = s (x cos θ_j + y sin θ_j)
/// − ε − e_j (e_j the extra clearance of a spall), θ_j = 2π (j−1)/N + ω_c t + θ_0, and s the
/// [`SignConvention`] sign. The tangent ∂f_int/∂x = Σ_j n K_j δ_j^{n−1} [cos², cs; cs, sin²] is the
/// same in both conventions.
///
/// Build it with [`BearingModel::from_scenario`](crate::Scenario::model).
#[derive(Debug, Clone)]
pub struct BearingModel {
    pub(crate) n_balls: usize,
    /// The ball contacts (base directions s·(cos, sin)(2π (j−1)/N + θ_0), with s the
    /// [`SignConvention`] sign, and K_j, gaps of the current segment).
    contacts: BallSet,
    pub(crate) k: f64,
    pub(crate) exponent: f64,
    pub(crate) clearance_m: f64,
    pub(crate) mass_kg: f64,
    /// 1 / mass (a multiplication instead of a division per evaluation; same bits as before).
    inv_mass: f64,
    /// m g, the weight along +x, N.
    weight_n: f64,
    pub(crate) damping: f64,
    pub(crate) cage_rad_s: f64,
    pub(crate) theta0_rad: f64,
    pub(crate) faults: FaultModel,
    seg: SegmentState,
    /// (t, cos ω_c t, sin ω_c t) of the last evaluation: the integrators evaluate the forces
    /// several times at one t (Newton iterations, internal + external force).
    trig: Cell<(f64, f64, f64)>,
    fast: FastRotation,
    /// The speed profile's warped time τ(t) (None: constant speed, τ = t). Boxed, so the
    /// constant-speed model keeps its size and layout.
    warp: Option<Box<TimeWarp>>,
}

/// Parameters of [`BearingModel::new`] (all SI, validated by the scenario).
#[derive(Debug, Clone)]
pub struct ModelParams {
    /// Number of balls N.
    pub n_balls: usize,
    /// Load-deflection factor K, N/m^n.
    pub load_deflection_factor: f64,
    /// Contact exponent n (3/2 balls, 10/9 rollers).
    pub exponent: f64,
    /// Radial clearance ε, m.
    pub clearance_m: f64,
    /// Outer race mass, kg.
    pub mass_kg: f64,
    /// Viscous damping, N s/m.
    pub damping_n_s_per_m: f64,
    /// Gravity along +x, m/s².
    pub gravity_m_s2: f64,
    /// Cage angular rate ω_c, rad/s.
    pub cage_rad_s: f64,
    /// Ball-set origin θ_0, rad.
    pub theta0_rad: f64,
    /// Sign convention.
    pub sign: SignConvention,
}

impl BearingModel {
    /// Assembles a model from validated parameters and resolved faults; the fault state is that
    /// of the segment starting at t = 0.
    #[must_use]
    pub fn new(p: &ModelParams, faults: FaultModel) -> Self {
        let n = p.n_balls;
        let sg = p.sign.sign();
        // Ball j's approach direction at t = 0: s (cos θ_j(0), sin θ_j(0)).
        let base: Vec<(f64, f64)> = (1..=n)
            .map(|j| {
                let th = bearing_kinematics::ball_angle_rad(j, n, p.cage_rad_s, 0.0, p.theta0_rad);
                let (s, c) = th.sin_cos();
                (sg * c, sg * s)
            })
            .collect();
        let contacts = match BallSet::new(&base, p.exponent) {
            Ok(c) => c,
            // The scenario validates n_balls >= 3 and exponent >= 1 before building a model.
            Err(e) => unreachable!("validated model parameters: {e}"),
        };
        let mut m = BearingModel {
            n_balls: n,
            contacts,
            k: p.load_deflection_factor,
            exponent: p.exponent,
            clearance_m: p.clearance_m,
            mass_kg: p.mass_kg,
            inv_mass: 1.0 / p.mass_kg,
            weight_n: p.mass_kg * p.gravity_m_s2,
            damping: p.damping_n_s_per_m,
            cage_rad_s: p.cage_rad_s,
            theta0_rad: p.theta0_rad,
            faults,
            seg: SegmentState::new(n),
            trig: Cell::new((0.0, 1.0, 0.0)),
            fast: FastRotation::new(),
            warp: None,
        };
        m.set_segment_from(0.0);
        m
    }

    /// The model under a varying speed: every angle ω t becomes ω τ(t) with the warped time of
    /// `warp` ([`TimeWarp`]), breakpoints are mapped back to t, and the out-of-balance forces
    /// scale with the square of the speed factor. The fault state is reset to the segment at 0.
    #[must_use]
    pub fn with_time_warp(mut self, warp: TimeWarp) -> Self {
        self.warp = Some(Box::new(warp));
        self.trig.set((f64::NAN, 1.0, 0.0));
        self.set_segment_from(0.0);
        self
    }

    /// The speed profile's time warp, if the speed varies.
    #[must_use]
    pub fn time_warp(&self) -> Option<&TimeWarp> {
        self.warp.as_deref()
    }

    /// τ(t): t itself at constant speed (the same bits), else the warped time.
    #[inline(always)]
    fn tau(&self, t: f64) -> f64 {
        match &self.warp {
            None => t,
            Some(w) => warped_time(w, t),
        }
    }

    /// The first fault breakpoint strictly after `t`, in simulation time: at constant speed the
    /// fault model's own; under a profile the one found in τ and mapped back by
    /// [`TimeWarp::unwarp`] (round-off cannot return a time at or before `t`: such a candidate
    /// is skipped for the next).
    pub fn next_breakpoint_time(&self, t: f64) -> Option<f64> {
        let Some(w) = &self.warp else {
            return self.faults.next_breakpoint(t);
        };
        let mut tau = w.warped(t);
        for _ in 0..8 {
            let b = self.faults.next_breakpoint(tau)?;
            let tb = w.unwarp(b);
            if tb > t {
                return Some(tb);
            }
            tau = b;
        }
        None
    }

    /// Number of balls.
    #[must_use]
    pub fn n_balls(&self) -> usize {
        self.n_balls
    }

    /// The resolved faults.
    #[must_use]
    pub fn faults(&self) -> &FaultModel {
        &self.faults
    }

    /// Ball-set origin θ_0, rad.
    #[must_use]
    pub fn theta0_rad(&self) -> f64 {
        self.theta0_rad
    }

    /// Cage angular rate ω_c, rad/s.
    #[must_use]
    pub fn cage_rad_s(&self) -> f64 {
        self.cage_rad_s
    }

    /// Sets the fault state to that of the smooth segment starting at `t` (up to the next
    /// breakpoint).
    pub fn set_segment_from(&mut self, t: f64) {
        match self.next_breakpoint_time(t) {
            Some(b) => self.set_segment(t, b),
            None => self.set_segment(t, t),
        }
    }

    fn set_segment(&mut self, t0: f64, t1: f64) {
        let (a, b) = (self.tau(t0), self.tau(t1));
        self.faults.segment_state(a, b, &mut self.seg);
        self.apply_state();
    }

    /// Sets the fault state to its value at the instant `t` (closed pulse intervals).
    pub fn set_state_at(&mut self, t: f64) {
        self.faults.state_at(self.tau(t), &mut self.seg);
        self.apply_state();
    }

    fn apply_state(&mut self) {
        let (k, eps, seg) = (self.k, self.clearance_m, &self.seg);
        self.contacts
            .set_contacts(|j| (k * seg.stiffness_factor[j], eps + seg.extra_clearance_m[j]));
    }

    /// (cos ω_c t, sin ω_c t), from the cache if t is the time of the last evaluation, else
    /// computed ([`FastRotation`]). A pure function of t: the cache changes the speed, not the
    /// bits.
    #[inline(always)]
    fn rotation(&self, t: f64) -> [f64; 2] {
        let (tc, c, s) = self.trig.get();
        if tc.to_bits() == t.to_bits() {
            return [c, s];
        }
        let (c, s) = self.fast.cos_sin(self.cage_rad_s * self.tau(t));
        self.trig.set((t, c, s));
        [c, s]
    }

    /// Angle θ_j of ball slot j (0-based: ball j + 1 of the paper) at t, wrapped to [0, 2π)
    /// ([`bearing_kinematics::ball_angle_rad`]).
    #[must_use]
    pub fn ball_angle_rad(&self, j: usize, t: f64) -> f64 {
        bearing_kinematics::wrap_angle_rad(bearing_kinematics::ball_angle_rad(
            j + 1,
            self.n_balls,
            self.cage_rad_s,
            self.tau(t),
            self.theta0_rad,
        ))
    }

    /// Contact force Q_j of every ball (slot j, 0-based) at (t, x, y) under the current fault
    /// state, N ([`BallSet::forces`]).
    pub fn contact_forces(&self, t: f64, x: f64, y: f64, q: &mut [f64]) {
        self.contacts.forces(self.rotation(t), x, y, q);
    }

    /// f_int (and optionally its tangent [∂f_x/∂x, ∂f_x/∂y, ∂f_y/∂y]) at (t, x, y), from one
    /// pass of the batched kernel [`BallSet::resultant`]. No allocation.
    #[inline(always)]
    pub fn eval_internal(
        &self,
        t: f64,
        x: f64,
        y: f64,
        with_tangent: bool,
    ) -> ([f64; 2], [f64; 3]) {
        // The sign convention is folded into the directions: s (x c + y s) = x (s c) + y (s s)
        // and s Σ Q c = Σ Q (s c) hold bit for bit (negation is exact).
        let rot = self.rotation(t);
        let r = if with_tangent {
            self.contacts.resultant::<true>(rot, x, y)
        } else {
            self.contacts.resultant::<false>(rot, x, y)
        };
        (r.force_n, r.tangent_n_per_m)
    }

    /// External force m g e_x + F(t), N.
    #[inline(always)]
    #[must_use]
    pub fn eval_external(&self, t: f64) -> [f64; 2] {
        self.external_rotated(t, self.rotation(t))
    }

    /// [`eval_external`](Self::eval_external) with the rotation (cos ω_c t, sin ω_c t) given.
    #[inline(always)]
    fn external_rotated(&self, t: f64, [c, s]: [f64; 2]) -> [f64; 2] {
        let f = match &self.warp {
            None => self.faults.external_force_rotated(c, s),
            Some(w) => {
                let k = w.factor(t);
                self.faults.external_force_rotated_scaled(c, s, k * k)
            }
        };
        [self.weight_n + f[0], f[1]]
    }

    /// Acceleration (ẍ, ÿ) at (t, x, y, ẋ, ẏ), m/s².
    #[inline(always)]
    #[must_use]
    pub fn acceleration(&self, t: f64, x: f64, y: f64, vx: f64, vy: f64) -> [f64; 2] {
        // One rotation for both forces.
        let rot = self.rotation(t);
        let fi = self.contacts.resultant::<false>(rot, x, y).force_n;
        let fe = self.external_rotated(t, rot);
        let inv_m = self.inv_mass;
        [
            (fe[0] - self.damping * vx - fi[0]) * inv_m,
            (fe[1] - self.damping * vy - fi[1]) * inv_m,
        ]
    }

    /// Potential energy of the contacts Σ K_j δ_j^{n+1} / (n+1) at (t, x, y), J
    /// ([`BallSet::energy`]).
    #[must_use]
    pub fn contact_energy(&self, t: f64, x: f64, y: f64) -> f64 {
        self.contacts.energy(self.rotation(t), x, y)
    }
}

/// τ(t) under a profile, kept out of line so the constant-speed loop stays as small as before.
#[cold]
#[inline(never)]
fn warped_time(w: &TimeWarp, t: f64) -> f64 {
    w.warped(t)
}

impl SecondOrderSystem for BearingModel {
    fn dim(&self) -> usize {
        2
    }

    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&[self.mass_kg, 0.0, 0.0, self.mass_kg]);
    }

    fn damping(&self, c: &mut [f64]) {
        c.copy_from_slice(&[self.damping, 0.0, 0.0, self.damping]);
    }

    #[inline(always)]
    fn internal_force(&self, t: f64, x: &[f64], force: &mut [f64], tangent: Option<&mut [f64]>) {
        let want = tangent.is_some();
        let (f, k) = self.eval_internal(t, x[0], x[1], want);
        // Whole-array copies (vector stores), which the integrator's vector loads can take
        // straight from the store buffer.
        force[..2].copy_from_slice(&f);
        if let Some(kt) = tangent {
            kt[..4].copy_from_slice(&[k[0], k[1], k[1], k[2]]);
        }
    }

    #[inline(always)]
    fn external_force(&self, t: f64, force: &mut [f64]) {
        let f = self.eval_external(t);
        force[..2].copy_from_slice(&f);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.next_breakpoint_time(t)
    }

    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.set_segment(t_start, t_end);
    }
}

impl FirstOrderSystem for BearingModel {
    fn dim(&self) -> usize {
        4
    }

    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let a = self.acceleration(t, y[0], y[1], y[2], y[3]);
        // Pairwise copies (one 128-bit store each), which the integrator's 128-bit loads of the
        // position and velocity halves can take straight from the store buffer.
        dydt[..2].copy_from_slice(&y[2..4]);
        dydt[2..4].copy_from_slice(&a);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.next_breakpoint_time(t)
    }

    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.set_segment(t_start, t_end);
    }
}
