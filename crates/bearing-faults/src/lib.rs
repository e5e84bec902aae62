//! Bearing faults as serde values that combine freely.
//!
//! A scenario carries a `Vec<`[`Fault`]`>`; every entry adds its effect and entries of the same kind
//! stack:
//!
//! - [`Fault::CageFriction`] — cage–ball friction as a variable stiffness of the fault balls,
//!   K_j(t) = K (1 + ξ e(t)), e(t) a block-pulse train (Chen et al., Sensors 2022, 22, 8346,
//!   eqs. 5–7; `model.md` §5.1). Several such faults add their ΔK = ξ e K.
//! - [`Fault::OutOfBalance`] — the out-of-balance force of the outer race rotating at the cage
//!   rate, F_x = f_ce cos(ω_c t + φ), F_y = f_ce sin(ω_c t − φ) as printed (paper eq. 8,
//!   `model.md` §5.2).
//! - [`Fault::ConstantLoad`] — a constant external force on the outer race (the heavy-load case:
//!   100 N in x and in y, `model.md` §5.3).
//! - [`Fault::LocalizedDefect`] — a spall on the outer race, the inner race or a ball: an extra
//!   clearance (depth) over an angular width that moves with the body carrying it. This is the
//!   classic rectangular-depth model of N. Sawalhi and R. B. Randall, "Simulating gear and bearing
//!   interactions in the presence of faults, Part I", Mech. Syst. Signal Process. 22 (2008)
//!   1924–1951, and of P. D. McFadden and J. D. Smith, "Model for the vibration produced by a
//!   single point defect in a rolling element bearing", J. Sound Vib. 96 (1984) 69–82.
//!
//! The user-facing values are resolved once into a [`FaultModel`] (given the number of balls, the
//! kinematic rates and the ball-set origin θ_0); the model answers the questions an integrator
//! loop asks: the next discontinuity ([`FaultModel::next_breakpoint`]), the per-ball stiffness factor
//! and extra clearance that hold on a smooth segment ([`FaultModel::segment_state`], evaluated
//! at the segment midpoint) and the external force ([`FaultModel::external_force`]).
//!
//! Every discontinuity — the edges of the stiffness pulses and the entry into / exit from a spall —
//! is a breakpoint, so the state returned for a segment is exactly constant on it.
//!
//! Ball angles follow `model.md` §1: θ_j(t) = 2π (j−1)/N + ω_c t + θ_0, ball j 1-based.
//!
//! ```
//! use bearing_faults::{CageFriction, Fault, FaultModel, KinematicRates, SegmentState};
//!
//! // The paper's fault: balls 2 and 4 of 9, ξ = 0.1, τ = 0.1 ms, period 1/f_b.
//! let fault = Fault::CageFriction(CageFriction::new(vec![2, 4], 0.1, 1e-4));
//! let rates = KinematicRates::from_hz(36.058, 60.0, 0.0, 142.506);
//! let model = FaultModel::resolve(&[fault], 9, &rates, 0.0)?;
//! // First pulse edge after t = 0 is its end at τ.
//! assert!((model.next_breakpoint(0.0).unwrap() - 1e-4).abs() < 1e-15);
//! let mut state = SegmentState::new(9);
//! model.segment_state(0.0, 1e-4, &mut state);
//! assert_eq!(state.stiffness_factor[1], 1.1); // ball 2 pulsing
//! assert_eq!(state.stiffness_factor[0], 1.0);
//! # Ok::<(), bearing_faults::FaultError>(())
//! ```
#![warn(missing_docs)]

use std::f64::consts::{PI, TAU};

/// The rates the fault models run on; owned by `bearing-kinematics`.
pub use bearing_kinematics::KinematicRates;
pub use bearing_kinematics::Slip;
use bearing_kinematics::{ball_angle_rad, Geometry, Num};
use serde::{Deserialize, Serialize};

/// Errors from validating or resolving faults. Each names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultError {
    /// A field has an invalid value.
    #[error("`{field}`: {message}")]
    InvalidField {
        /// Path of the field, e.g. `faults[0].balls`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl FaultError {
    fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        FaultError::InvalidField {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Prefixes the field path (e.g. with `faults[2]`).
    #[must_use]
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            FaultError::InvalidField { field, message } => FaultError::InvalidField {
                field: format!("{prefix}.{field}"),
                message,
            },
        }
    }
}

fn check_finite(field: &str, v: f64) -> Result<(), FaultError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FaultError::field(
            field,
            format!("must be finite, got {}", Num(v)),
        ))
    }
}

/// An angle at the user interface: degrees (default reading) or radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Angle {
    /// Degrees.
    Deg(f64),
    /// Radians.
    Rad(f64),
}

impl Angle {
    /// The angle in radians.
    #[must_use]
    pub fn to_rad(self) -> f64 {
        match self {
            Angle::Deg(d) => d.to_radians(),
            Angle::Rad(r) => r,
        }
    }

    fn raw(self) -> f64 {
        match self {
            Angle::Deg(v) | Angle::Rad(v) => v,
        }
    }
}

impl Default for Angle {
    fn default() -> Self {
        Angle::Deg(0.0)
    }
}

/// One fault (or load). Combine several in a `Vec<Fault>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Fault {
    /// Cage–ball friction as variable stiffness of the fault balls (`model.md` §5.1).
    CageFriction(CageFriction),
    /// Out-of-balance force of the outer race (`model.md` §5.2).
    OutOfBalance(OutOfBalance),
    /// Constant external force on the outer race (`model.md` §5.3).
    ConstantLoad(ConstantLoad),
    /// Localized defect (spall) on a race or a ball.
    LocalizedDefect(LocalizedDefect),
}

impl Fault {
    /// Checks the fault against a bearing of `n_balls` balls. Field paths are relative to the fault
    /// (prefix them with [`FaultError::prefixed`]).
    pub fn validate(&self, n_balls: usize) -> Result<(), FaultError> {
        match self {
            Fault::CageFriction(f) => f.validate(n_balls),
            Fault::OutOfBalance(f) => f.validate(),
            Fault::ConstantLoad(f) => f.validate(),
            Fault::LocalizedDefect(f) => f.validate(n_balls),
        }
    }
}

/// Repetition period of the stiffness pulses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum PulsePeriod {
    /// T_0 = 1/f_b, the ball rotation period (the paper's choice, default).
    #[default]
    BallSpin,
    /// An explicit period in seconds.
    Seconds(f64),
}

fn default_balls() -> Vec<usize> {
    vec![2, 4]
}
fn default_xi() -> f64 {
    0.1
}
fn default_tau() -> f64 {
    1e-4
}

/// Cage–ball friction modelled as variable stiffness (paper eqs. 5–7, `model.md` §5.1).
///
/// Fault balls have K_j(t) = K (1 + ξ e(t)) with e(t) = Σ_n φ(t − t_off − n T_0), φ(s) = 1 on the
/// closed interval 0 ≤ s ≤ τ and 0 elsewhere. All fault balls pulse together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CageFriction {
    /// Fault balls, 1-based (paper: 2 and 4). Non-empty, distinct, each in 1..=N.
    #[serde(default = "default_balls")]
    pub balls: Vec<usize>,
    /// Stiffness change factor ξ (either sign; 1 + ξ must stay > 0). Paper: 0.1.
    #[serde(default = "default_xi")]
    pub stiffness_change: f64,
    /// Pulse width τ in seconds (paper: 0.1 ms). 0 < τ < period.
    #[serde(default = "default_tau")]
    pub pulse_width_s: f64,
    /// Repetition period (default 1/f_b).
    #[serde(default)]
    pub period: PulsePeriod,
    /// Start of the first pulse in seconds (pulse phase); pulses repeat with the period in both
    /// directions of time. Default 0: a pulse starts at t = 0.
    #[serde(default)]
    pub offset_s: f64,
}

impl CageFriction {
    /// A fault on `balls` (1-based) with factor ξ and width τ; period 1/f_b, offset 0.
    #[must_use]
    pub fn new(balls: Vec<usize>, stiffness_change: f64, pulse_width_s: f64) -> Self {
        Self {
            balls,
            stiffness_change,
            pulse_width_s,
            period: PulsePeriod::BallSpin,
            offset_s: 0.0,
        }
    }

    /// Checks balls, ξ, τ, the period and the offset.
    pub fn validate(&self, n_balls: usize) -> Result<(), FaultError> {
        validate_balls("balls", &self.balls, n_balls)?;
        check_finite("stiffness_change", self.stiffness_change)?;
        if 1.0 + self.stiffness_change.min(0.0) <= 0.0 {
            return Err(FaultError::field(
                "stiffness_change",
                format!(
                    "K (1 + ξ) must stay > 0, got ξ = {} (need ξ > -1)",
                    Num(self.stiffness_change)
                ),
            ));
        }
        check_finite("pulse_width_s", self.pulse_width_s)?;
        if self.pulse_width_s <= 0.0 {
            return Err(FaultError::field(
                "pulse_width_s",
                format!("must be > 0 s, got {}", Num(self.pulse_width_s)),
            ));
        }
        if let PulsePeriod::Seconds(p) = self.period {
            check_finite("period", p)?;
            if p <= self.pulse_width_s {
                return Err(FaultError::field(
                    "period",
                    format!(
                        "must exceed pulse_width_s = {} s, got {} s",
                        Num(self.pulse_width_s),
                        Num(p)
                    ),
                ));
            }
        }
        check_finite("offset_s", self.offset_s)?;
        Ok(())
    }
}

fn validate_balls(field: &str, balls: &[usize], n_balls: usize) -> Result<(), FaultError> {
    if balls.is_empty() {
        return Err(FaultError::field(field, "needs at least one ball"));
    }
    for (i, &b) in balls.iter().enumerate() {
        if b == 0 || b > n_balls {
            return Err(FaultError::field(
                field,
                format!("ball {b} is out of range: balls are numbered 1..={n_balls}"),
            ));
        }
        if balls[..i].contains(&b) {
            return Err(FaultError::field(
                field,
                format!("ball {b} is listed twice"),
            ));
        }
    }
    Ok(())
}

fn default_phase() -> Angle {
    Angle::Deg(5.0)
}

/// Out-of-balance force of the outer race (paper eq. 8, `model.md` §5.2), as printed:
/// F_x = f_ce cos(ω_c t + φ), F_y = f_ce sin(ω_c t − φ), rotating at the cage rate ω_c.
///
/// Its direction relative to the fault balls is set through the ball-set origin θ_0 (see
/// [`opposite_fault_balls_theta0`]); that choice lives with the scenario, not here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutOfBalance {
    /// Amplitude f_ce in newtons (paper: 1…100 N). ≥ 0.
    pub amplitude_n: f64,
    /// Phase φ. The paper prints "5" with no unit; `Deg(5.0)` (default) reads degrees,
    /// `Rad(5.0)` the radian reading.
    #[serde(default = "default_phase")]
    pub phase: Angle,
}

impl OutOfBalance {
    /// A force of amplitude `amplitude_n` with φ = 5°.
    #[must_use]
    pub fn new(amplitude_n: f64) -> Self {
        Self {
            amplitude_n,
            phase: default_phase(),
        }
    }

    /// Checks amplitude and phase.
    pub fn validate(&self) -> Result<(), FaultError> {
        check_finite("amplitude_n", self.amplitude_n)?;
        if self.amplitude_n < 0.0 {
            return Err(FaultError::field(
                "amplitude_n",
                format!("must be >= 0 N, got {}", Num(self.amplitude_n)),
            ));
        }
        check_finite("phase", self.phase.raw())
    }

    /// (F_x, F_y) at time t for cage rate ω_c (rad/s): [`out_of_balance_force`] of this
    /// force's phasor.
    #[must_use]
    pub fn force(&self, t: f64, cage_rad_s: f64) -> [f64; 2] {
        let (s, c) = (cage_rad_s * t).sin_cos();
        out_of_balance_force([0.0; 2], self.phasor(), c, s)
    }

    /// The phasor (f_ce cos φ, f_ce sin φ), N.
    fn phasor(&self) -> [f64; 2] {
        let (sp, cp) = self.phase.to_rad().sin_cos();
        [self.amplitude_n * cp, self.amplitude_n * sp]
    }
}

/// `base` plus the out-of-balance force of phasor (a, b) = (f_ce cos φ, f_ce sin φ) at the
/// rotation (cos ω_c t, sin ω_c t), N — the one place paper eq. 8 is written: by angle addition,
/// F_x = f_ce cos(ω_c t + φ) = a cos ω_c t − b sin ω_c t and F_y = f_ce sin(ω_c t − φ) =
/// a sin ω_c t − b cos ω_c t. Linear in the phasor, so forces of several faults add by adding
/// their phasors.
#[inline]
#[must_use]
pub fn out_of_balance_force(
    base: [f64; 2],
    [a, b]: [f64; 2],
    cos_wt: f64,
    sin_wt: f64,
) -> [f64; 2] {
    [
        base[0] + cos_wt * a - sin_wt * b,
        base[1] + sin_wt * a - cos_wt * b,
    ]
}

/// A constant external force on the outer race, in newtons (x vertical along gravity).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantLoad {
    /// Force along +x (vertical, along gravity), N.
    #[serde(default)]
    pub fx_n: f64,
    /// Force along +y (horizontal), N.
    #[serde(default)]
    pub fy_n: f64,
}

impl ConstantLoad {
    /// Checks both components are finite.
    pub fn validate(&self) -> Result<(), FaultError> {
        check_finite("fx_n", self.fx_n)?;
        check_finite("fy_n", self.fy_n)
    }
}

/// Which body carries a localized defect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DefectLocation {
    /// On the outer race; moves with the outer race at ω_o. Balls pass it at BPFO = N |f_c − f_o|.
    OuterRace,
    /// On the inner race; moves with the inner race at ω_i. Balls pass it at BPFI = N |f_c − f_i|.
    InnerRace,
    /// On ball `ball` (1-based); turns at the ball spin rate relative to the cage and meets the outer
    /// race and the inner race once each per spin turn (so its line is 2 f_b).
    Ball {
        /// The ball carrying the defect, 1-based.
        ball: usize,
    },
}

/// A localized defect (spall): an extra clearance `depth_m` over an angular width, rectangular
/// profile (Sawalhi & Randall 2008, McFadden & Smith 1984).
///
/// For race defects the angles are race angles in the model's θ frame (from +x, same frame and sense
/// as the ball angles); a ball j is in the defect while |wrap(θ_j(t) − φ_d(t))| ≤ width/2 with
/// φ_d(t) = φ_d0 + ω_race t, and then its compression δ_j is reduced by the depth. For a ball defect
/// the angle is the angle on the ball, ψ(t) = ψ_0 + 2π f_b t; the ball meets the outer race at ψ ≡ 0
/// and the inner race at ψ ≡ π, and in either window its δ is reduced by the depth.
/// Entry and exit are breakpoints, so integrators never step across the jump.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalizedDefect {
    /// Body carrying the defect.
    pub location: DefectLocation,
    /// Extra clearance in the defect, m (≥ 0).
    pub depth_m: f64,
    /// Angular width of the defect on its body (0 < width < 180° for a ball, < 360° for a race).
    pub width: Angle,
    /// Angular position of the defect centre at t = 0 (default 0).
    #[serde(default)]
    pub initial_angle: Angle,
}

impl LocalizedDefect {
    /// Checks depth, width, angle and ball index.
    pub fn validate(&self, n_balls: usize) -> Result<(), FaultError> {
        check_finite("depth_m", self.depth_m)?;
        if self.depth_m < 0.0 {
            return Err(FaultError::field(
                "depth_m",
                format!("must be >= 0 m, got {}", Num(self.depth_m)),
            ));
        }
        check_finite("width", self.width.raw())?;
        check_finite("initial_angle", self.initial_angle.raw())?;
        let w = self.width.to_rad();
        let max = match self.location {
            DefectLocation::Ball { ball } => {
                if ball == 0 || ball > n_balls {
                    return Err(FaultError::field(
                        "location.ball",
                        format!("ball {ball} is out of range: balls are numbered 1..={n_balls}"),
                    ));
                }
                PI
            }
            _ => TAU,
        };
        if !(w > 0.0 && w < max) {
            return Err(FaultError::field(
                "width",
                format!(
                    "must lie in (0, {}) degrees, got {} degrees",
                    max.to_degrees(),
                    w.to_degrees()
                ),
            ));
        }
        Ok(())
    }
}

impl LocalizedDefect {
    /// A spall of circumferential length `length_m` (the size data sets quote: CWRU's 0.007,
    /// 0.014, 0.021 in) and pit depth `pit_depth_m` on `location` of `geometry`, as the model
    /// sees it:
    /// - the angular width is the length over the radius of the surface carrying it: the outer
    ///   raceway (D + D_b)/2, the inner raceway (D − D_b)/2, or the ball D_b/2 (contact angle
    ///   0; `model.md` §5.4);
    /// - the extra clearance is the pit depth, but no more than the ball can sink into a pit of
    ///   that length: the sagitta r_b − √(r_b² − (L/2)²) of the ball's radius r_b = D_b/2 over
    ///   the chord L (Sawalhi & Randall 2008, Part I, §3.3: a ball crossing a narrow spall drops
    ///   by its curvature, not to the bottom of the pit). A 0.007 in spall of the CWRU 6205 is
    ///   thus about 1 µm deep for the ball.
    ///
    /// Errors name `length_m` or `pit_depth_m` (finite, > 0 and ≥ 0, and the length below the
    /// ball diameter).
    pub fn spall(
        location: DefectLocation,
        length_m: f64,
        pit_depth_m: f64,
        geometry: &Geometry,
    ) -> Result<Self, FaultError> {
        let d_b = geometry.ball_diameter_m();
        let d = geometry.pitch_diameter_m();
        if !(length_m.is_finite() && length_m > 0.0 && length_m < d_b) {
            return Err(FaultError::field(
                "length_m",
                format!(
                    "must be > 0 and smaller than the ball diameter {} m, got {}",
                    Num(d_b),
                    Num(length_m)
                ),
            ));
        }
        if !(pit_depth_m.is_finite() && pit_depth_m >= 0.0) {
            return Err(FaultError::field(
                "pit_depth_m",
                format!("must be finite and >= 0 m, got {}", Num(pit_depth_m)),
            ));
        }
        let radius = match location {
            DefectLocation::OuterRace => 0.5 * (d + d_b),
            DefectLocation::InnerRace => 0.5 * (d - d_b),
            DefectLocation::Ball { .. } => 0.5 * d_b,
        };
        let r_b = 0.5 * d_b;
        let half = 0.5 * length_m;
        let sagitta = r_b - (r_b * r_b - half * half).sqrt();
        let d = LocalizedDefect {
            location,
            depth_m: pit_depth_m.min(sagitta),
            width: Angle::Rad(length_m / radius),
            initial_angle: Angle::Deg(0.0),
        };
        d.validate_for(geometry)?;
        Ok(d)
    }

    /// Checks the defect against the bearing's dimensions: a spall is a shallow pit (tens to a few
    /// hundred µm deep on a real bearing), so a depth of the ball diameter or more is refused (a
    /// ball would sink into the "defect" entirely; a 1 m depth is a unit error). The angular
    /// width is bounded by [`validate`](Self::validate) (less than the whole race or half the
    /// ball), which also bounds the arc length by the circumference.
    pub fn validate_for(&self, geometry: &Geometry) -> Result<(), FaultError> {
        let ball_m = geometry.ball_diameter_m();
        if self.depth_m >= ball_m {
            return Err(FaultError::field(
                "depth_m",
                format!(
                    "{} m is not smaller than the ball diameter {} m: a spall is a shallow pit \
                     (typically 10 to 500 µm deep); check the unit (metres)",
                    Num(self.depth_m),
                    Num(ball_m)
                ),
            ));
        }
        Ok(())
    }
}

impl Fault {
    /// The checks of a fault that need the bearing's dimensions (see
    /// [`LocalizedDefect::validate_for`]); [`validate`](Self::validate) first. Field paths are
    /// relative to the fault.
    pub fn validate_for(&self, geometry: &Geometry) -> Result<(), FaultError> {
        self.validate(geometry.n_balls())?;
        match self {
            Fault::LocalizedDefect(d) => d.validate_for(geometry),
            _ => Ok(()),
        }
    }
}

/// θ_0 that puts the out-of-balance force on the side opposite the fault balls (`model.md` §5.2):
/// θ_0 = π − μ with μ the circular mean of the base angles 2π (j−1)/N of `balls` (1-based).
/// Balls 2 and 4 of 9 give 100°. Errors if a ball is out of range or the mean is undefined
/// (balls spread evenly round the set).
pub fn opposite_fault_balls_theta0(balls: &[usize], n_balls: usize) -> Result<f64, FaultError> {
    validate_balls("balls", balls, n_balls)?;
    let (mut s, mut c) = (0.0, 0.0);
    for &b in balls {
        let a = bearing_kinematics::base_angle_rad(b, n_balls);
        s += a.sin();
        c += a.cos();
    }
    if s.hypot(c) < 1e-9 * balls.len() as f64 {
        return Err(FaultError::field(
            "balls",
            "the fault balls are spread evenly: their circular mean angle is undefined",
        ));
    }
    Ok(PI - s.atan2(c))
}

/// Wraps an angle to [−π, π).
#[inline]
#[must_use]
pub fn wrap_pi(a: f64) -> f64 {
    a - TAU * ((a + PI) / TAU).floor()
}

/// The earliest time s > t with phase0 + rate·s = level + 2πk for some integer k (None if rate = 0).
/// Evaluates each candidate with one fixed formula so repeated calls give bit-identical edges.
fn next_crossing(phase0: f64, rate: f64, level: f64, t: f64) -> Option<f64> {
    if rate == 0.0 || !rate.is_finite() {
        return None;
    }
    let kc = ((phase0 + rate * t - level) / TAU).floor();
    let mut best: Option<f64> = None;
    for dk in -2..=2 {
        let k = kc + f64::from(dk);
        let s = (level + TAU * k - phase0) / rate;
        if s > t && best.is_none_or(|b| s < b) {
            best = Some(s);
        }
    }
    best
}

/// A resolved block-pulse train e(t) (paper eq. 6–7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseTrain {
    /// Period T_0, s.
    pub period_s: f64,
    /// Width τ, s.
    pub width_s: f64,
    /// Start of pulse n = 0, s.
    pub offset_s: f64,
}

impl PulseTrain {
    #[inline]
    fn start(&self, n: f64) -> f64 {
        self.offset_s + n * self.period_s
    }

    /// e(t) on the closed pulse [start, start + τ].
    #[must_use]
    pub fn value(&self, t: f64) -> f64 {
        let n = ((t - self.offset_s) / self.period_s).floor();
        for dn in [-1.0, 0.0, 1.0] {
            let s = self.start(n + dn);
            if t >= s && t <= s + self.width_s {
                return 1.0;
            }
        }
        0.0
    }

    /// The first pulse edge strictly after `t`.
    #[must_use]
    pub fn next_edge(&self, t: f64) -> f64 {
        let n = ((t - self.offset_s) / self.period_s).floor();
        let mut best = f64::INFINITY;
        for dn in [-1.0, 0.0, 1.0, 2.0] {
            let s = self.start(n + dn);
            for e in [s, s + self.width_s] {
                if e > t && e < best {
                    best = e;
                }
            }
        }
        best
    }
}

#[derive(Debug, Clone)]
struct ResolvedCage {
    balls: Vec<usize>, // 0-based
    xi: f64,
    train: PulseTrain,
}

#[derive(Debug, Clone, Copy)]
enum ResolvedDefectKind {
    /// Race defect: the angle of ball j relative to the defect is θ_j(t) − (a_0 + ω_race t) =
    /// [`ball_angle_rad`] with rate `rel_rate` = ω_c − ω_race and origin `rel0` = θ_0 − a_0.
    Race { rel0: f64, rel_rate: f64 },
    /// Ball defect: ψ(t) = psi0 + spin t on ball `ball` (0-based).
    Ball { ball: usize, psi0: f64, spin: f64 },
}

#[derive(Debug, Clone, Copy)]
struct ResolvedDefect {
    kind: ResolvedDefectKind,
    half_width: f64,
    depth_m: f64,
}

impl ResolvedCage {
    /// A validated cage fault with its pulse period resolved (`BallSpin`: 1/f_b from `rates`).
    fn new(c: &CageFriction, rates: &KinematicRates, prefix: &str) -> Result<Self, FaultError> {
        let period_s = match c.period {
            PulsePeriod::Seconds(p) => p,
            PulsePeriod::BallSpin => {
                let p = TAU / rates.ball_spin_rad_s.abs();
                if !p.is_finite() {
                    return Err(FaultError::field(
                        format!("{prefix}.period"),
                        "BallSpin period 1/f_b is undefined: the ball does not spin \
                         (races at equal speed); give Seconds(..)",
                    ));
                }
                if p <= c.pulse_width_s {
                    return Err(FaultError::field(
                        format!("{prefix}.pulse_width_s"),
                        format!(
                            "must be shorter than the period 1/f_b = {p} s, got {} s",
                            c.pulse_width_s
                        ),
                    ));
                }
                p
            }
        };
        Ok(ResolvedCage {
            balls: c.balls.iter().map(|b| b - 1).collect(),
            xi: c.stiffness_change,
            train: PulseTrain {
                period_s,
                width_s: c.pulse_width_s,
                offset_s: c.offset_s,
            },
        })
    }
}

impl ResolvedDefect {
    /// A validated defect in the frame of the body carrying it.
    fn new(d: &LocalizedDefect, rates: &KinematicRates, theta0_rad: f64) -> Self {
        let a0 = d.initial_angle.to_rad();
        let kind = match d.location {
            DefectLocation::OuterRace => ResolvedDefectKind::Race {
                rel0: theta0_rad - a0,
                rel_rate: rates.cage_rad_s - rates.outer_race_rad_s,
            },
            DefectLocation::InnerRace => ResolvedDefectKind::Race {
                rel0: theta0_rad - a0,
                rel_rate: rates.cage_rad_s - rates.inner_race_rad_s,
            },
            DefectLocation::Ball { ball } => ResolvedDefectKind::Ball {
                ball: ball - 1,
                psi0: a0,
                spin: rates.ball_spin_rad_s,
            },
        };
        ResolvedDefect {
            kind,
            half_width: 0.5 * d.width.to_rad(),
            depth_m: d.depth_m,
        }
    }
}

/// Per-ball fault state that holds on one smooth segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentState {
    /// K_j / K for each ball (0-based index j−1).
    pub stiffness_factor: Vec<f64>,
    /// Extra clearance of each ball's contact from localized defects, m.
    pub extra_clearance_m: Vec<f64>,
}

impl SegmentState {
    /// Healthy state for `n_balls` balls (factor 1, no extra clearance).
    #[must_use]
    pub fn new(n_balls: usize) -> Self {
        Self {
            stiffness_factor: vec![1.0; n_balls],
            extra_clearance_m: vec![0.0; n_balls],
        }
    }
}

/// Faults resolved for one bearing and speed: answers breakpoints, segment state and force.
#[derive(Debug, Clone)]
pub struct FaultModel {
    n_balls: usize,
    cages: Vec<ResolvedCage>,
    constant_force_n: [f64; 2],
    defects: Vec<ResolvedDefect>,
    cage_rad_s: f64,
    theta0_rad: f64,
    /// Σ f_ce cos φ and Σ f_ce sin φ over the out-of-balance forces.
    oob_cos_sin: [f64; 2],
    /// Random jitter of the defect passes (none by default).
    slip: Slip,
}

impl FaultModel {
    /// Validates and resolves `faults` for `n_balls` balls, kinematic `rates` and ball-set origin
    /// θ_0 (radians). Error field paths start with `faults[i]`.
    pub fn resolve(
        faults: &[Fault],
        n_balls: usize,
        rates: &KinematicRates,
        theta0_rad: f64,
    ) -> Result<Self, FaultError> {
        let mut m = FaultModel {
            n_balls,
            cages: Vec::new(),
            constant_force_n: [0.0; 2],
            defects: Vec::new(),
            cage_rad_s: rates.cage_rad_s,
            theta0_rad,
            oob_cos_sin: [0.0; 2],
            slip: Slip::default(),
        };
        for (i, f) in faults.iter().enumerate() {
            let prefix = format!("faults[{i}]");
            f.validate(n_balls).map_err(|e| e.prefixed(&prefix))?;
            match f {
                Fault::CageFriction(c) => m.cages.push(ResolvedCage::new(c, rates, &prefix)?),
                Fault::OutOfBalance(o) => {
                    let [a, b] = o.phasor();
                    m.oob_cos_sin[0] += a;
                    m.oob_cos_sin[1] += b;
                }
                Fault::ConstantLoad(l) => {
                    m.constant_force_n[0] += l.fx_n;
                    m.constant_force_n[1] += l.fy_n;
                }
                Fault::LocalizedDefect(d) => {
                    m.defects.push(ResolvedDefect::new(d, rates, theta0_rad))
                }
            }
        }
        m.check_stiffness_stays_positive()?;
        Ok(m)
    }

    /// K_j > 0 under the worst combination of negative ξ on one ball.
    fn check_stiffness_stays_positive(&self) -> Result<(), FaultError> {
        for j in 0..self.n_balls {
            let worst: f64 = self
                .cages
                .iter()
                .filter(|c| c.balls.contains(&j))
                .map(|c| c.xi.min(0.0))
                .sum();
            if 1.0 + worst <= 0.0 {
                return Err(FaultError::field(
                    "faults",
                    format!(
                        "the stiffness changes on ball {} add up to {worst}: K_j would not stay > 0",
                        j + 1
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Number of balls the model was resolved for.
    #[must_use]
    pub fn n_balls(&self) -> usize {
        self.n_balls
    }

    /// True if nothing depends on time discontinuously (no pulses, no defects).
    #[must_use]
    pub fn is_smooth(&self) -> bool {
        self.cages.is_empty() && self.defects.is_empty()
    }

    /// The first discontinuity strictly after `t`: a pulse edge or a defect entry/exit.
    #[must_use]
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        if !self.slip.is_none() {
            return self.next_breakpoint_slipping(t);
        }
        let mut best = self.next_pulse_edge(t);
        for d in &self.defects {
            match d.kind {
                ResolvedDefectKind::Race { rel0, rel_rate } => {
                    for j in 0..self.n_balls {
                        let p0 = ball_angle_rad(j + 1, self.n_balls, rel_rate, 0.0, rel0);
                        for lvl in [-d.half_width, d.half_width] {
                            if let Some(s) = next_crossing(p0, rel_rate, lvl, t) {
                                best = best.min(s);
                            }
                        }
                    }
                }
                ResolvedDefectKind::Ball { psi0, spin, .. } => {
                    for centre in [0.0, PI] {
                        for lvl in [centre - d.half_width, centre + d.half_width] {
                            if let Some(s) = next_crossing(psi0, spin, lvl, t) {
                                best = best.min(s);
                            }
                        }
                    }
                }
            }
        }
        best.is_finite().then_some(best)
    }

    /// The first cage-pulse edge strictly after `t` (∞ without cage faults).
    fn next_pulse_edge(&self, t: f64) -> f64 {
        let mut best = f64::INFINITY;
        for c in &self.cages {
            best = best.min(c.train.next_edge(t));
        }
        best
    }

    /// Resets `state` to healthy and applies the cage pulses at `t`.
    fn pulse_state_at(&self, t: f64, state: &mut SegmentState) {
        state.stiffness_factor.fill(1.0);
        state.extra_clearance_m.fill(0.0);
        for c in &self.cages {
            let e = c.train.value(t);
            if e != 0.0 {
                for &b in &c.balls {
                    state.stiffness_factor[b] += c.xi * e;
                }
            }
        }
    }

    /// Writes the state that holds on the smooth segment `[t_start, t_end]` (evaluated at its
    /// midpoint) into `state`. Allocates nothing.
    pub fn segment_state(&self, t_start: f64, t_end: f64, state: &mut SegmentState) {
        self.state_at(0.5 * (t_start + t_end), state);
    }

    /// Writes the state at time `t` into `state` (pulses on their closed intervals, defects on
    /// their closed windows). Allocates nothing.
    pub fn state_at(&self, t: f64, state: &mut SegmentState) {
        if !self.slip.is_none() {
            return self.state_at_slipping(t, state);
        }
        self.pulse_state_at(t, state);
        for d in &self.defects {
            match d.kind {
                ResolvedDefectKind::Race { rel0, rel_rate } => {
                    for j in 0..self.n_balls {
                        let r = wrap_pi(ball_angle_rad(j + 1, self.n_balls, rel_rate, t, rel0));
                        if r.abs() <= d.half_width {
                            let v = &mut state.extra_clearance_m[j];
                            *v = v.max(d.depth_m);
                        }
                    }
                }
                ResolvedDefectKind::Ball { ball, psi0, spin } => {
                    let psi = psi0 + spin * t;
                    if wrap_pi(psi).abs() <= d.half_width || wrap_pi(psi - PI).abs() <= d.half_width
                    {
                        let v = &mut state.extra_clearance_m[ball];
                        *v = v.max(d.depth_m);
                    }
                }
            }
        }
    }

    /// External force (F_x, F_y) at time `t`: out-of-balance forces plus constant loads (gravity
    /// is not a fault and is not included).
    #[must_use]
    pub fn external_force(&self, t: f64) -> [f64; 2] {
        let (s, c) = (self.cage_rad_s * t).sin_cos();
        self.external_force_rotated(c, s)
    }

    /// [`external_force`](Self::external_force) from a precomputed rotation (cos ω_c t, sin ω_c t)
    /// instead of t ([`out_of_balance_force`] of the summed phasors). No trigonometric call.
    #[inline]
    #[must_use]
    pub fn external_force_rotated(&self, cos_wt: f64, sin_wt: f64) -> [f64; 2] {
        out_of_balance_force(self.constant_force_n, self.oob_cos_sin, cos_wt, sin_wt)
    }

    /// [`external_force_rotated`](Self::external_force_rotated) with the out-of-balance forces
    /// scaled by `oob_scale` (s² under a speed profile: an unbalance force grows with the square
    /// of the speed, F = m e ω²). A scale of 1 gives the same bits.
    #[inline]
    #[must_use]
    pub fn external_force_rotated_scaled(
        &self,
        cos_wt: f64,
        sin_wt: f64,
        oob_scale: f64,
    ) -> [f64; 2] {
        let [a, b] = self.oob_cos_sin;
        out_of_balance_force(
            self.constant_force_n,
            [a * oob_scale, b * oob_scale],
            cos_wt,
            sin_wt,
        )
    }

    /// Cage angular rate ω_c the out-of-balance forces rotate at, rad/s.
    #[must_use]
    pub fn cage_rad_s(&self) -> f64 {
        self.cage_rad_s
    }

    /// The model with the defect passes jittered by `slip` ([`Slip`]: pass k of ball j over a
    /// race defect, and pass k of a ball defect over a race, each displaced independently;
    /// `jitter_fraction` = 0 leaves the model unchanged). Cage-friction pulses are not jittered.
    pub fn with_slip(mut self, slip: Slip) -> Result<Self, FaultError> {
        slip.validate()
            .map_err(|e| FaultError::field(format!("slip.{}", e.field), e.message))?;
        self.slip = slip;
        Ok(self)
    }

    /// The slip the model was resolved with.
    #[must_use]
    pub fn slip(&self) -> Slip {
        self.slip
    }

    /// The ball-set origin θ_0 the model was resolved with, rad.
    #[must_use]
    pub fn theta0_rad(&self) -> f64 {
        self.theta0_rad
    }
}

/// The fault balls (1-based) of the first cage-friction fault in `faults`, if any.
#[must_use]
pub fn first_cage_fault_balls(faults: &[Fault]) -> Option<&[usize]> {
    faults.iter().find_map(|f| match f {
        Fault::CageFriction(c) => Some(c.balls.as_slice()),
        _ => None,
    })
}

mod slipping;

#[cfg(test)]
mod tests;

/// Version of this crate (`bearing-faults`), e.g. for provenance records and `bearing --version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
