//! Rolling-bearing geometry, race speeds, characteristic frequencies and ball angles.
//!
//! # Guide
//!
//! * [`Geometry`] is a validated bearing geometry (number of balls, ball and pitch diameters,
//!   contact angle, radial clearance). Build it with [`Geometry::new`], a preset
//!   ([`Geometry::paper_mb_er_16k`], [`Geometry::cwru_6205`], [`Geometry::mfpt_nice`]) or from
//!   RON/serde through [`GeometrySpec`] (angles in degrees at that interface).
//! * [`RaceSpeeds`] holds the rotation rates of the inner and outer race in Hz.
//! * [`Geometry::frequencies`] gives the kinematic (no-slip) [`CharacteristicFrequencies`]:
//!   cage, ball spin, ball pass outer/inner race, varying compliance; [`CharacteristicFrequencies::multiples`]
//!   divides them by the relative race rate.
//! * [`ball_angle_rad`] is the one place the ball angle θ_j(t) = 2π (j−1)/N + ω_c t + θ_0 is
//!   written (model.md §1), measured from +x; [`base_angle_rad`] is its first term. The model,
//!   the faults and the outputs all call it.
//! * [`SpeedProfile`] says how the driven race's speed changes over a record (ramp, sinusoidal
//!   fluctuation, table); [`TimeWarp`] is its resolved form, the warped time τ(t) = ∫ s(u) du at
//!   which every kinematic angle is evaluated (ω τ instead of ω t).
//! * [`Slip`] is the random jitter of the rolling elements' positions (1–2 % on real bearings),
//!   drawn from the counter-based generator of [`random`].
//!
//! # Ball index convention
//!
//! A ball *index* j is 1-based everywhere, as in the paper and model.md §1: ball 1 sits at θ_0 at
//! t = 0 and [`validate_ball_index`] accepts 1..=N. Arrays with one entry per ball (forces,
//! stiffness factors, load regions) are 0-based *slots*: slot j − 1 holds ball j, so a loop over
//! slots calls `ball_angle_rad(slot + 1, ..)`.
//!
//! # Formulas
//!
//! With γ = (D_b / D) cos α, inner race at f_i, outer race at f_o, load direction rotating at
//! f_load (Harris & Kotzalas, *Rolling Bearing Analysis*, 5th ed., vol. 1, ch. 8 "Bearing
//! kinematics"; Chen, Deng, Wang, He, Sensors 2022, 22, 8346, Table 2):
//!
//! * cage:               f_c  = ½ [f_i (1 − γ) + f_o (1 + γ)]
//! * ball spin:          f_b  = (D / (2 D_b)) (1 − γ²) |f_o − f_i|  (once per ball revolution; CWRU's "BSF" is 2 f_b)
//! * ball pass, outer:   BPFO = N |f_c − f_o|
//! * ball pass, inner:   BPFI = N |f_c − f_i|
//! * varying compliance: f_VC = N |f_c − f_load|
//!
//! # Example
//!
//! ```
//! use bearing_kinematics::{Geometry, RaceSpeeds};
//!
//! // The paper's MB-ER-16K bearing, outer race turning at 3600 rpm, inner race fixed.
//! let geometry = Geometry::paper_mb_er_16k();
//! let speeds = RaceSpeeds::outer_rotating_rpm(3600.0)?;
//! let f = geometry.frequencies(&speeds);
//! assert!((f.cage_hz - 36.058).abs() < 1e-3);
//! assert!((f.ball_spin_hz - 142.506).abs() < 1e-3);
//! assert!((f.varying_compliance_hz - 324.52).abs() < 1e-2);
//! let m = f.multiples();
//! assert!((m.ball_spin - 2.375).abs() < 5e-4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod random;
mod slip;
mod speed_profile;

pub use slip::{Slip, SlipError, MAX_JITTER_FRACTION};
pub use speed_profile::{
    SpeedProfile, SpeedProfileError, TimeWarp, MAX_FLUCTUATION_FRACTION, MAX_PROFILE_POINTS,
};

use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, TAU};

/// A number as the error messages of the workspace print it: the shortest decimal that reads back
/// (`0.5`, `-2`, `39.32`) when 10⁻⁴ ≤ |v| < 10⁹ or v = 0, scientific (`1e300`, `-1.5e-20`)
/// otherwise, so that a hostile `1e300` is echoed as 5 characters, not as 301 digits; NaN and
/// infinities as Rust prints them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 || (1e-4..1e9).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// Error for an invalid bearing geometry or ball index. Every variant names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A real-valued field has a value outside its admissible range.
    #[error("{field} = {} {reason}", Num(*value))]
    Invalid {
        /// Name of the field (as in [`GeometrySpec`]).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What is wrong, e.g. "must be positive".
        reason: &'static str,
    },
    /// A field must be strictly smaller than another field.
    #[error("{field} = {} must be smaller than {limit_field} = {}", Num(*value), Num(*limit))]
    NotSmaller {
        /// Name of the field that is too large.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Name of the field it must stay below.
        limit_field: &'static str,
        /// The value of that field.
        limit: f64,
    },
    /// Fewer than three balls.
    #[error("n_balls = {n_balls} must be at least 3")]
    TooFewBalls {
        /// The rejected number of balls.
        n_balls: usize,
    },
    /// The balls do not fit on the pitch circle: adjacent balls, whose centres lie
    /// D sin(π/N) apart, would overlap (D sin(π/N) < D_b).
    #[error(
        "n_balls = {n_balls} balls of ball_diameter_m = {} m do not fit on pitch_diameter_m = \
         {} m: adjacent balls overlap (their centres are D sin(pi/N) = {spacing_m:.4e} m apart, \
         less than the ball diameter; at most {max_balls} such balls fit)",
        Num(*ball_diameter_m),
        Num(*pitch_diameter_m)
    )]
    BallsOverlap {
        /// The number of balls N.
        n_balls: usize,
        /// Ball diameter D_b, m.
        ball_diameter_m: f64,
        /// Pitch diameter D, m.
        pitch_diameter_m: f64,
        /// Distance between adjacent ball centres D sin(π/N), m.
        spacing_m: f64,
        /// The largest N whose balls fit.
        max_balls: usize,
    },
    /// A ball index outside 1..=N.
    #[error("ball index j = {j} is out of range 1..={n_balls} (ball indices are 1-based)")]
    BallIndex {
        /// The rejected (1-based) index.
        j: usize,
        /// The number of balls.
        n_balls: usize,
    },
}

impl GeometryError {
    /// Name of the field the error is about (`"j"` for a ball index).
    pub fn field(&self) -> &'static str {
        match self {
            GeometryError::Invalid { field, .. } | GeometryError::NotSmaller { field, .. } => field,
            GeometryError::TooFewBalls { .. } | GeometryError::BallsOverlap { .. } => "n_balls",
            GeometryError::BallIndex { .. } => "j",
        }
    }
}

/// Error for invalid race speeds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpeedError {
    /// A speed is NaN or infinite.
    #[error("{field} = {} must be finite", Num(*value))]
    NonFinite {
        /// Name of the field (`inner_hz`, `outer_hz` or `speed_rpm`).
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
}

/// Plain, unvalidated description of a bearing geometry: the serde / RON form of [`Geometry`].
///
/// Angles are in degrees here (user interface); [`Geometry`] stores radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpec {
    /// Number of balls N (≥ 3).
    pub n_balls: usize,
    /// Ball diameter D_b, m.
    pub ball_diameter_m: f64,
    /// Pitch diameter D, m.
    pub pitch_diameter_m: f64,
    /// Contact angle α in degrees, in [0, 90). Required: a deep-groove bearing writes 0
    /// explicitly (a file that gives the other fields but forgets the angle is refused rather
    /// than read as 0).
    pub contact_angle_deg: f64,
    /// Radial clearance ε, m (≥ 0). Default 0.
    #[serde(default)]
    pub radial_clearance_m: f64,
}

/// The file form of a bearing (`GEOMETRY.ron` of the command line and the Python package, the
/// bearing entries of the recordings' `manifest.ron`): the fields of [`GeometrySpec`] plus an
/// optional free-text name. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryFile {
    /// Free-text name of the bearing.
    #[serde(default)]
    pub name: String,
    /// Number of balls N.
    pub n_balls: usize,
    /// Ball diameter D_b, m.
    pub ball_diameter_m: f64,
    /// Pitch diameter D, m.
    pub pitch_diameter_m: f64,
    /// Contact angle, degrees. Required in a geometry *file* ([`StrictGeometryFile`], how the
    /// command line reads one: write 0 for a deep-groove bearing); this form, also built from
    /// the Python package's dicts, still defaults it to 0.
    #[serde(default)]
    pub contact_angle_deg: f64,
    /// Radial clearance, m (default 0).
    #[serde(default)]
    pub radial_clearance_m: f64,
}

/// A geometry file as read from RON text: the fields of [`GeometryFile`] with
/// `contact_angle_deg` required, so that a file giving the other fields but forgetting the
/// angle is refused naming it instead of reading as 0 (a deep-groove bearing writes
/// `contact_angle_deg: 0.0`). Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename = "GeometryFile")]
pub struct StrictGeometryFile {
    /// Free-text name of the bearing.
    #[serde(default)]
    pub name: String,
    /// Number of balls N.
    pub n_balls: usize,
    /// Ball diameter D_b, m.
    pub ball_diameter_m: f64,
    /// Pitch diameter D, m.
    pub pitch_diameter_m: f64,
    /// Contact angle, degrees (required).
    pub contact_angle_deg: f64,
    /// Radial clearance, m (default 0).
    #[serde(default)]
    pub radial_clearance_m: f64,
}

impl From<StrictGeometryFile> for GeometryFile {
    fn from(f: StrictGeometryFile) -> GeometryFile {
        GeometryFile {
            name: f.name,
            n_balls: f.n_balls,
            ball_diameter_m: f.ball_diameter_m,
            pitch_diameter_m: f.pitch_diameter_m,
            contact_angle_deg: f.contact_angle_deg,
            radial_clearance_m: f.radial_clearance_m,
        }
    }
}

impl GeometryFile {
    /// The unvalidated [`GeometrySpec`] (the name dropped).
    pub fn spec(&self) -> GeometrySpec {
        GeometrySpec {
            n_balls: self.n_balls,
            ball_diameter_m: self.ball_diameter_m,
            pitch_diameter_m: self.pitch_diameter_m,
            contact_angle_deg: self.contact_angle_deg,
            radial_clearance_m: self.radial_clearance_m,
        }
    }

    /// The validated [`Geometry`].
    ///
    /// # Errors
    /// [`GeometryError`] naming the invalid field.
    pub fn geometry(&self) -> Result<Geometry, GeometryError> {
        Geometry::try_from(self.spec())
    }
}

/// A validated rolling-bearing geometry.
///
/// Invariants (checked by [`Geometry::new`] and on deserialisation): N ≥ 3, all values finite,
/// 0 < D_b < D, the balls fit on the pitch circle (D_b ≤ D sin(π/N): adjacent balls do not
/// overlap), 0 ≤ α < 90°, ε ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GeometrySpec", into = "GeometrySpec")]
pub struct Geometry {
    n_balls: usize,
    ball_diameter_m: f64,
    pitch_diameter_m: f64,
    contact_angle_rad: f64,
    radial_clearance_m: f64,
}

fn check_finite(field: &'static str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::Invalid {
            field,
            value,
            reason: "must be finite",
        })
    }
}

/// Refuses N balls of diameter D_b on a pitch circle of diameter D when adjacent balls overlap:
/// their centres are D sin(π/N) apart (the chord), so they fit when D_b ≤ D sin(π/N) (touching is
/// allowed: a full-complement bearing). Called after 0 < D_b < D is checked.
fn check_balls_fit(n: usize, ball_m: f64, pitch_m: f64) -> Result<(), GeometryError> {
    let spacing = |n: usize| pitch_m * (std::f64::consts::PI / n as f64).sin();
    let spacing_m = spacing(n);
    if ball_m <= spacing_m {
        return Ok(());
    }
    // The largest count that fits: N ≤ π / asin(D_b / D) (D_b < D, so asin is defined);
    // corrected by one either way against round-off.
    let mut max_balls = (std::f64::consts::PI / (ball_m / pitch_m).asin()).floor() as usize;
    while max_balls > 1 && ball_m > spacing(max_balls) {
        max_balls -= 1;
    }
    while ball_m <= spacing(max_balls + 1) {
        max_balls += 1;
    }
    Err(GeometryError::BallsOverlap {
        n_balls: n,
        ball_diameter_m: ball_m,
        pitch_diameter_m: pitch_m,
        spacing_m,
        max_balls,
    })
}

impl Geometry {
    /// Builds a validated geometry. Angles in radians.
    ///
    /// # Errors
    /// [`GeometryError`] naming the field if N < 3, a value is not finite, D_b ≤ 0, D ≤ 0,
    /// D_b ≥ D, the balls overlap (D_b > D sin(π/N), [`GeometryError::BallsOverlap`]), α outside
    /// [0, π/2) or ε < 0.
    pub fn new(
        n_balls: usize,
        ball_diameter_m: f64,
        pitch_diameter_m: f64,
        contact_angle_rad: f64,
        radial_clearance_m: f64,
    ) -> Result<Geometry, GeometryError> {
        if n_balls < 3 {
            return Err(GeometryError::TooFewBalls { n_balls });
        }
        check_finite("ball_diameter_m", ball_diameter_m)?;
        check_finite("pitch_diameter_m", pitch_diameter_m)?;
        check_finite("contact_angle_rad", contact_angle_rad)?;
        check_finite("radial_clearance_m", radial_clearance_m)?;
        if ball_diameter_m <= 0.0 {
            return Err(GeometryError::Invalid {
                field: "ball_diameter_m",
                value: ball_diameter_m,
                reason: "must be positive",
            });
        }
        if pitch_diameter_m <= 0.0 {
            return Err(GeometryError::Invalid {
                field: "pitch_diameter_m",
                value: pitch_diameter_m,
                reason: "must be positive",
            });
        }
        if ball_diameter_m >= pitch_diameter_m {
            return Err(GeometryError::NotSmaller {
                field: "ball_diameter_m",
                value: ball_diameter_m,
                limit_field: "pitch_diameter_m",
                limit: pitch_diameter_m,
            });
        }
        check_balls_fit(n_balls, ball_diameter_m, pitch_diameter_m)?;
        if !(0.0..FRAC_PI_2).contains(&contact_angle_rad) {
            return Err(GeometryError::Invalid {
                field: "contact_angle_rad",
                value: contact_angle_rad,
                reason: "must lie in [0, pi/2)",
            });
        }
        if radial_clearance_m < 0.0 {
            return Err(GeometryError::Invalid {
                field: "radial_clearance_m",
                value: radial_clearance_m,
                reason: "must not be negative",
            });
        }
        Ok(Geometry {
            n_balls,
            ball_diameter_m,
            pitch_diameter_m,
            contact_angle_rad,
            radial_clearance_m,
        })
    }

    /// The paper's MB-ER-16K deep-groove bearing (Chen et al. 2022, Table 1):
    /// N = 9, D_b = 7.94 mm, D = 39.32 mm, α = 0, ε = 0.
    pub fn paper_mb_er_16k() -> Geometry {
        Geometry {
            n_balls: 9,
            ball_diameter_m: 7.94e-3,
            pitch_diameter_m: 39.32e-3,
            contact_angle_rad: 0.0,
            radial_clearance_m: 0.0,
        }
    }

    /// SKF 6205-2RS JEM, CWRU drive-end bearing: N = 9, D_b = 0.3126 in = 7.940040 mm,
    /// D = 1.537 in = 39.03980 mm, α = 0, ε = 0 (values of the recordings' manifest.ron).
    pub fn cwru_6205() -> Geometry {
        Geometry {
            n_balls: 9,
            ball_diameter_m: 7.940040e-3,
            pitch_diameter_m: 3.903980e-2,
            contact_angle_rad: 0.0,
            radial_clearance_m: 0.0,
        }
    }

    /// NICE bearing of the MFPT fault data set: N = 8, D_b = 0.235 in = 5.969 mm,
    /// D = 1.245 in = 31.623 mm, α = 0, ε = 0 (values of the recordings' manifest.ron).
    pub fn mfpt_nice() -> Geometry {
        Geometry {
            n_balls: 8,
            ball_diameter_m: 5.969e-3,
            pitch_diameter_m: 3.1623e-2,
            contact_angle_rad: 0.0,
            radial_clearance_m: 0.0,
        }
    }

    /// Number of balls N.
    pub fn n_balls(&self) -> usize {
        self.n_balls
    }

    /// Ball diameter D_b, m.
    pub fn ball_diameter_m(&self) -> f64 {
        self.ball_diameter_m
    }

    /// Pitch diameter D, m.
    pub fn pitch_diameter_m(&self) -> f64 {
        self.pitch_diameter_m
    }

    /// Contact angle α, rad.
    pub fn contact_angle_rad(&self) -> f64 {
        self.contact_angle_rad
    }

    /// Radial clearance ε, m.
    pub fn radial_clearance_m(&self) -> f64 {
        self.radial_clearance_m
    }

    /// γ = (D_b / D) cos α, in [0, 1).
    pub fn gamma(&self) -> f64 {
        self.ball_diameter_m / self.pitch_diameter_m * self.contact_angle_rad.cos()
    }

    /// Signed cage rotation rate f_c = ½ [f_i (1 − γ) + f_o (1 + γ)], Hz (Harris & Kotzalas, ch. 8).
    pub fn cage_rate_hz(&self, speeds: &RaceSpeeds) -> f64 {
        let g = self.gamma();
        0.5 * (speeds.inner_hz * (1.0 - g) + speeds.outer_hz * (1.0 + g))
    }

    /// Signed cage angular rate ω_c = 2π f_c, rad/s (the ω_c of the ball angle θ_j(t)).
    pub fn cage_angular_rate_rad_s(&self, speeds: &RaceSpeeds) -> f64 {
        TAU * self.cage_rate_hz(speeds)
    }

    /// The angular rates (rad/s) the fault models need at these race speeds: cage ω_c, the two
    /// races ω_o and ω_i, and the ball spin 2π f_b (`model.md` §2).
    pub fn kinematic_rates(&self, speeds: &RaceSpeeds) -> KinematicRates {
        KinematicRates::from_hz(
            self.cage_rate_hz(speeds),
            speeds.outer_hz,
            speeds.inner_hz,
            self.frequencies(speeds).ball_spin_hz,
        )
    }

    /// Characteristic frequencies with a fixed load direction (f_load = 0, e.g. gravity).
    pub fn frequencies(&self, speeds: &RaceSpeeds) -> CharacteristicFrequencies {
        self.frequencies_with_load_rotation(speeds, 0.0)
    }

    /// Characteristic frequencies with the load direction rotating at `load_rotation_hz`
    /// (f_VC = N |f_c − f_load|; the other frequencies do not depend on the load).
    pub fn frequencies_with_load_rotation(
        &self,
        speeds: &RaceSpeeds,
        load_rotation_hz: f64,
    ) -> CharacteristicFrequencies {
        let g = self.gamma();
        let n = self.n_balls as f64;
        let fc = self.cage_rate_hz(speeds);
        let rel = speeds.relative_hz();
        let fb = self.pitch_diameter_m / (2.0 * self.ball_diameter_m) * (1.0 - g * g) * rel;
        CharacteristicFrequencies {
            cage_hz: fc.abs(),
            ball_spin_hz: fb,
            ball_spin_twice_hz: 2.0 * fb,
            bpfo_hz: n * (fc - speeds.outer_hz).abs(),
            bpfi_hz: n * (fc - speeds.inner_hz).abs(),
            varying_compliance_hz: n * (fc - load_rotation_hz).abs(),
            reference_hz: rel,
        }
    }
}

impl TryFrom<GeometrySpec> for Geometry {
    type Error = GeometryError;

    fn try_from(spec: GeometrySpec) -> Result<Geometry, GeometryError> {
        let deg = spec.contact_angle_deg;
        if !deg.is_finite() {
            return Err(GeometryError::Invalid {
                field: "contact_angle_deg",
                value: deg,
                reason: "must be finite",
            });
        }
        if !(0.0..90.0).contains(&deg) {
            return Err(GeometryError::Invalid {
                field: "contact_angle_deg",
                value: deg,
                reason: "must lie in [0, 90)",
            });
        }
        let rad = contact_angle_rad_of_deg(deg);
        Geometry::new(
            spec.n_balls,
            spec.ball_diameter_m,
            spec.pitch_diameter_m,
            rad,
            spec.radial_clearance_m,
        )
    }
}

/// The contact angle in radians of `deg` degrees, as a scenario reads it.
fn contact_angle_rad_of_deg(deg: f64) -> f64 {
    // 89.999... degrees may round to exactly pi/2 in radians; clamp below it.
    deg.to_radians().min(FRAC_PI_2.next_down_compat())
}

/// The degrees a scenario writes for the contact angle `rad`: of `rad.to_degrees()` and its
/// nearest neighbours (up to 8 units in the last place either side), the one nearest to it that
/// reads back to exactly `rad`, so that a written scenario reads back bit for bit. A `rad` that
/// came from degrees always has one (`1.5°` is such a case: `to_degrees` of its radians is one
/// unit off); otherwise `rad.to_degrees()`.
fn contact_angle_deg_reading_back(rad: f64) -> f64 {
    let d0 = rad.to_degrees();
    if !(d0.is_finite() && d0 > 0.0) || contact_angle_rad_of_deg(d0) == rad {
        return d0;
    }
    let bits = d0.to_bits();
    (1..=8u64)
        .flat_map(|k| [bits + k, bits.saturating_sub(k)])
        .map(f64::from_bits)
        .find(|&d| contact_angle_rad_of_deg(d) == rad)
        .unwrap_or(d0)
}

/// `f64::next_down` is not stable on the MSRV; a local equivalent for positive finite values.
trait NextDown {
    fn next_down_compat(self) -> f64;
}

impl NextDown for f64 {
    fn next_down_compat(self) -> f64 {
        f64::from_bits(self.to_bits() - 1)
    }
}

impl From<Geometry> for GeometrySpec {
    fn from(g: Geometry) -> GeometrySpec {
        GeometrySpec {
            n_balls: g.n_balls,
            ball_diameter_m: g.ball_diameter_m,
            pitch_diameter_m: g.pitch_diameter_m,
            contact_angle_deg: contact_angle_deg_reading_back(g.contact_angle_rad),
            radial_clearance_m: g.radial_clearance_m,
        }
    }
}

/// Which race turns (the other is fixed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RotatingRace {
    /// Inner race (shaft) turns, outer race fixed (CWRU, MFPT).
    Inner,
    /// Outer race turns, inner race fixed (the paper's flywheel bearing).
    Outer,
}

impl RotatingRace {
    /// Both races, inner first.
    pub const ALL: [RotatingRace; 2] = [RotatingRace::Inner, RotatingRace::Outer];

    /// The name at the user interfaces (command line, Python, reports): `inner` or `outer`.
    pub fn name(self) -> &'static str {
        match self {
            RotatingRace::Inner => "inner",
            RotatingRace::Outer => "outer",
        }
    }

    /// The race called `name` ([`name`](Self::name), any case), if any.
    pub fn from_name(name: &str) -> Option<RotatingRace> {
        Self::ALL
            .into_iter()
            .find(|r| r.name().eq_ignore_ascii_case(name))
    }
}

/// Rotation rates of the two races, Hz (signed: both measured in the same sense).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RaceSpeeds {
    /// Inner race rotation rate f_i, Hz.
    pub inner_hz: f64,
    /// Outer race rotation rate f_o, Hz.
    pub outer_hz: f64,
}

fn check_speed(field: &'static str, value: f64) -> Result<(), SpeedError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SpeedError::NonFinite { field, value })
    }
}

impl RaceSpeeds {
    /// Race speeds from the two rates in Hz.
    ///
    /// # Errors
    /// [`SpeedError::NonFinite`] naming `inner_hz` or `outer_hz`.
    pub fn new(inner_hz: f64, outer_hz: f64) -> Result<RaceSpeeds, SpeedError> {
        check_speed("inner_hz", inner_hz)?;
        check_speed("outer_hz", outer_hz)?;
        Ok(RaceSpeeds { inner_hz, outer_hz })
    }

    /// Outer race turning at `speed_rpm`, inner race fixed (the paper's case).
    ///
    /// # Errors
    /// [`SpeedError::NonFinite`] if `speed_rpm` is not finite.
    pub fn outer_rotating_rpm(speed_rpm: f64) -> Result<RaceSpeeds, SpeedError> {
        Self::from_rpm(RotatingRace::Outer, speed_rpm)
    }

    /// Inner race turning at `speed_rpm`, outer race fixed (CWRU, MFPT).
    ///
    /// # Errors
    /// [`SpeedError::NonFinite`] if `speed_rpm` is not finite.
    pub fn inner_rotating_rpm(speed_rpm: f64) -> Result<RaceSpeeds, SpeedError> {
        Self::from_rpm(RotatingRace::Inner, speed_rpm)
    }

    /// The `rotating` race turning at `speed_rpm`, the other fixed.
    ///
    /// # Errors
    /// [`SpeedError::NonFinite`] if `speed_rpm` is not finite.
    pub fn from_rpm(rotating: RotatingRace, speed_rpm: f64) -> Result<RaceSpeeds, SpeedError> {
        check_speed("speed_rpm", speed_rpm)?;
        let hz = speed_rpm / 60.0;
        Ok(match rotating {
            RotatingRace::Inner => RaceSpeeds {
                inner_hz: hz,
                outer_hz: 0.0,
            },
            RotatingRace::Outer => RaceSpeeds {
                inner_hz: 0.0,
                outer_hz: hz,
            },
        })
    }

    /// Relative race rate |f_o − f_i|, Hz.
    pub fn relative_hz(&self) -> f64 {
        (self.outer_hz - self.inner_hz).abs()
    }
}

/// Angular rates of the bearing's parts, rad/s (`model.md` §2), as the fault models use them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicRates {
    /// Cage (ball set) angular rate ω_c.
    pub cage_rad_s: f64,
    /// Outer race angular rate ω_o.
    pub outer_race_rad_s: f64,
    /// Inner race angular rate ω_i.
    pub inner_race_rad_s: f64,
    /// Ball spin rate relative to the cage, 2π f_b (the paper's f_b).
    pub ball_spin_rad_s: f64,
}

impl KinematicRates {
    /// From frequencies in Hz: cage f_c, outer race f_o, inner race f_i, ball spin f_b.
    #[must_use]
    pub fn from_hz(cage_hz: f64, outer_hz: f64, inner_hz: f64, ball_spin_hz: f64) -> Self {
        Self {
            cage_rad_s: TAU * cage_hz,
            outer_race_rad_s: TAU * outer_hz,
            inner_race_rad_s: TAU * inner_hz,
            ball_spin_rad_s: TAU * ball_spin_hz,
        }
    }
}

/// Kinematic characteristic frequencies of a bearing, Hz (all non-negative).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CharacteristicFrequencies {
    /// Cage (fundamental train) frequency |f_c|.
    pub cage_hz: f64,
    /// Ball spin frequency f_b: once per ball revolution about its own axis (the paper's f_b).
    pub ball_spin_hz: f64,
    /// 2 f_b: a ball defect strikes both races once per ball revolution (CWRU's "BSF").
    pub ball_spin_twice_hz: f64,
    /// Ball pass frequency, outer race: N |f_c − f_o|.
    pub bpfo_hz: f64,
    /// Ball pass frequency, inner race: N |f_c − f_i|.
    pub bpfi_hz: f64,
    /// Varying-compliance frequency N |f_c − f_load|.
    pub varying_compliance_hz: f64,
    /// Reference rate for [`CharacteristicFrequencies::multiples`]: |f_o − f_i|. With one race
    /// fixed this is the rotating race's rate; with both turning it is their relative rate.
    pub reference_hz: f64,
}

/// Characteristic frequencies as multiples of [`CharacteristicFrequencies::reference_hz`]
/// (dimensionless "orders"). All NaN when the reference rate is 0 (no relative race motion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CharacteristicMultiples {
    /// Cage (FTF) multiple.
    pub cage: f64,
    /// Ball spin multiple (f_b / reference).
    pub ball_spin: f64,
    /// Twice the ball spin multiple (CWRU's BSF).
    pub ball_spin_twice: f64,
    /// BPFO multiple.
    pub bpfo: f64,
    /// BPFI multiple.
    pub bpfi: f64,
    /// Varying-compliance multiple.
    pub varying_compliance: f64,
}

impl CharacteristicFrequencies {
    /// Each frequency divided by `reference_hz` = |f_o − f_i| (the rotating race's rate when
    /// the other race is fixed). All fields are NaN if `reference_hz` is 0 or not finite.
    pub fn multiples(&self) -> CharacteristicMultiples {
        let r = self.reference_hz;
        let div = |x: f64| {
            if r > 0.0 && r.is_finite() {
                x / r
            } else {
                f64::NAN
            }
        };
        CharacteristicMultiples {
            cage: div(self.cage_hz),
            ball_spin: div(self.ball_spin_hz),
            ball_spin_twice: div(self.ball_spin_twice_hz),
            bpfo: div(self.bpfo_hz),
            bpfi: div(self.bpfi_hz),
            varying_compliance: div(self.varying_compliance_hz),
        }
    }
}

/// Checks a 1-based ball index: `1 <= j <= n_balls`.
///
/// # Errors
/// [`GeometryError::BallIndex`] otherwise.
pub fn validate_ball_index(j: usize, n_balls: usize) -> Result<(), GeometryError> {
    if (1..=n_balls).contains(&j) {
        Ok(())
    } else {
        Err(GeometryError::BallIndex { j, n_balls })
    }
}

/// Base angle of ball `j` (1-based), 2π (j − 1) / N, rad, measured from +x (model.md §1).
///
/// Does not validate `j` (use [`validate_ball_index`]); never panics (j = 0 gives −2π/N).
#[inline]
pub fn base_angle_rad(j: usize, n_balls: usize) -> f64 {
    TAU * (j as f64 - 1.0) / n_balls as f64
}

/// Angle of ball `j` (1-based) at time `t_s`: θ_j(t) = 2π (j − 1)/N + ω_c t + θ_0, rad
/// (model.md §1; Chen et al. 2022), summed in that order. Not reduced modulo 2π
/// ([`wrap_angle_rad`]). Also the angle of ball j relative to a body turning at ω_b when given
/// the relative rate ω_c − ω_b and origin θ_0 − (the body's angle at t = 0).
#[inline]
pub fn ball_angle_rad(
    j: usize,
    n_balls: usize,
    cage_angular_rate_rad_s: f64,
    t_s: f64,
    theta0_rad: f64,
) -> f64 {
    base_angle_rad(j, n_balls) + cage_angular_rate_rad_s * t_s + theta0_rad
}

/// Reduces an angle to [0, 2π).
#[inline]
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    let r = angle_rad.rem_euclid(TAU);
    // rem_euclid can return exactly TAU for tiny negative inputs due to rounding.
    if r >= TAU {
        0.0
    } else {
        r
    }
}

/// Version of this crate (`bearing-kinematics`), e.g. for provenance records and `bearing --version`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The examples of the crate's README.md, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
