//! [`Scenario`]: everything one simulation needs, as a serde / RON value with documented defaults.

use std::path::Path;

use bearing_faults::{
    first_cage_fault_balls, opposite_fault_balls_theta0, Angle, Fault, FaultModel, KinematicRates,
};
use bearing_integrators::{NewmarkSettings, Rk45Settings};
use bearing_kinematics::{
    CharacteristicFrequencies, Geometry, GeometrySpec, Num, RaceSpeeds, Slip, SpeedProfile,
    TimeWarp,
};
use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, FIELD_ERROR_PREFIX};
use crate::measurement::{Measurement, MeasurementError};
use crate::model::{BearingModel, ModelParams, SignConvention};

/// Race speeds at the user interface, rpm (same sense for both races).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Speed {
    /// Outer race speed, rpm (default 3600, the paper's flywheel).
    pub outer_rpm: f64,
    /// Inner race speed, rpm (default 0: fixed).
    pub inner_rpm: f64,
}

impl Default for Speed {
    fn default() -> Self {
        Self {
            outer_rpm: 3600.0,
            inner_rpm: 0.0,
        }
    }
}

/// Hertzian contact law Q = K δ^n (`model.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contact {
    /// Load-deflection factor K, N/m^n (Table 1: 9.39e9 N/m^1.5).
    pub load_deflection_factor: f64,
    /// Exponent n: 1.5 for balls (default), 10/9 for rollers. Must be ≥ 1.
    pub exponent: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            load_deflection_factor: 9.39e9,
            exponent: 1.5,
        }
    }
}

/// Ball-set origin θ_0 of θ_j(t) = 2π (j−1)/N + ω_c t + θ_0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Theta0 {
    /// θ_0 = π − circular mean of the first cage fault's ball base angles (`model.md` §5.2; 100°
    /// for balls 2 and 4 of 9), so the out-of-balance force points away from the fault balls.
    /// 0 when there is no cage fault. Default.
    #[default]
    OppositeFaultBalls,
    /// An explicit angle.
    Explicit(Angle),
}

/// Which integrator and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Integrator {
    /// Newmark-β with Newton (default: average acceleration, dt = 1 µs). `stride` is derived from
    /// `output_rate_hz` (leave it at 1 or set it consistently).
    Newmark(NewmarkSettings),
    /// Adaptive Dormand–Prince 5(4) with dense output at `output_rate_hz`.
    Rk45(Rk45Settings),
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Newmark(NewmarkSettings::default())
    }
}

/// Which integrator: the kind of an [`Integrator`] without its settings (and, in a run's
/// statistics, which integrator ran).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Newmark-β.
    Newmark,
    /// Dormand–Prince 5(4).
    Rk45,
}

/// Initial state at t = 0 (at rest in both cases).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum InitialState {
    /// Static equilibrium under the loads at t = 0 (default).
    #[default]
    StaticEquilibrium,
    /// The origin x = y = 0.
    Origin,
    /// Displaced: (x, y) in metres, at rest.
    Displaced {
        /// x, m.
        x_m: f64,
        /// y, m.
        y_m: f64,
    },
}

/// Optional per-sample channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Record {
    /// Each ball's contact force Q_j per output sample.
    pub ball_forces: bool,
    /// The load region: which balls are in contact and their angles, per output sample.
    pub load_region: bool,
}

/// One simulation case. Every field has a default (Table 1 of Chen et al. 2022, 3600 rpm outer
/// race, Newmark at 1 µs, 0.2 s transient, 1 s record at 1 MHz); unknown fields are rejected.
///
/// RON files may write newtype variants without the inner parentheses
/// (`CageFriction(balls: [2, 4])`, `Newmark(dt: 1e-6)`): [`Scenario::from_ron_str`] enables ron's
/// `unwrap_variant_newtypes` extension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name (free text, used in logs).
    pub name: String,
    /// Bearing geometry, RON fields `n_balls`, `ball_diameter_m`, `pitch_diameter_m`,
    /// `contact_angle_deg`, `radial_clearance_m` (default: MB-ER-16K, N = 9, D_b = 7.94 mm,
    /// D = 39.32 mm, α = 0, ε = 0). Within a scenario `contact_angle_deg` may be left out (0,
    /// the deep-groove bearing of the model); a geometry *file* must give it
    /// ([`bearing_kinematics::GeometryFile`]). An invalid value names `geometry.FIELD`.
    #[serde(deserialize_with = "geometry_of_scenario")]
    pub geometry: Geometry,
    /// Race speeds (default outer 3600 rpm, inner fixed): the nominal speeds.
    pub speed: Speed,
    /// How the speed of the driven race (the one with the larger |rpm| in `speed`) changes over
    /// the record (default [`SpeedProfile::Constant`]: the nominal speed; the model then runs
    /// exactly as without the field). Both races keep their ratio; every kinematic angle follows
    /// the integral of the speed ([`TimeWarp`]). Left out of the RON written when constant.
    #[serde(skip_serializing_if = "is_constant_profile")]
    pub speed_profile: SpeedProfile,
    /// Random slip of the rolling elements: a seeded jitter of each defect pass (default none).
    /// Left out of the RON written when none.
    #[serde(skip_serializing_if = "Slip::is_none")]
    pub slip: Slip,
    /// Contact law (default K = 9.39e9 N/m^1.5, n = 1.5).
    pub contact: Contact,
    /// Outer race mass m, kg (default 0.5).
    pub mass_kg: f64,
    /// Viscous damping c, N s/m (default 200).
    pub damping_n_s_per_m: f64,
    /// Gravity g along +x (x vertical, positive along gravity), m/s² (default 9.81).
    pub gravity_m_s2: f64,
    /// Contact sign convention (default [`SignConvention::OuterRace`]).
    pub sign_convention: SignConvention,
    /// Ball-set origin θ_0 (default [`Theta0::OppositeFaultBalls`]).
    pub theta0: Theta0,
    /// Faults and loads (default none: healthy, gravity only).
    pub faults: Vec<Fault>,
    /// Integrator (default Newmark, dt = 1 µs).
    pub integrator: Integrator,
    /// Time simulated before recording starts, s (default 0.2; rounded to the output grid).
    pub transient_s: f64,
    /// Length of the record after the transient, s (default 1.0).
    pub duration_s: f64,
    /// Output sample rate, Hz (default 1e6). For Newmark 1/(dt · rate) must be an integer (the
    /// stride); samples are taken, not filtered.
    pub output_rate_hz: f64,
    /// Initial state (default static equilibrium).
    pub initial_state: InitialState,
    /// Optional channels (default none).
    pub record: Record,
    /// The sensor and DAQ the record is seen through ([`Measurement`]: transmission path,
    /// interference, noise, sample rate), applied by
    /// [`simulate_measured`](crate::simulate_measured); default none (the raw response, as
    /// [`simulate`](crate::simulate) returns it). Left out of the RON written when none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measurement: Option<Measurement>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: String::new(),
            geometry: Geometry::paper_mb_er_16k(),
            speed: Speed::default(),
            speed_profile: SpeedProfile::Constant,
            slip: Slip::default(),
            contact: Contact::default(),
            mass_kg: 0.5,
            damping_n_s_per_m: 200.0,
            gravity_m_s2: 9.81,
            sign_convention: SignConvention::OuterRace,
            theta0: Theta0::OppositeFaultBalls,
            faults: Vec::new(),
            integrator: Integrator::default(),
            transient_s: 0.2,
            duration_s: 1.0,
            output_rate_hz: 1e6,
            initial_state: InitialState::StaticEquilibrium,
            record: Record::default(),
            measurement: None,
        }
    }
}

fn is_constant_profile(p: &SpeedProfile) -> bool {
    *p == SpeedProfile::Constant
}

/// Largest number of balls a scenario may have. Real bearings have a few to a few hundred
/// (large slewing rings); the limit keeps the per-ball arrays and the per-step work bounded.
pub const MAX_BALLS: usize = 1000;

/// The scenario form of a geometry: [`GeometrySpec`]'s fields with the contact angle optional
/// (0 when left out).
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "GeometrySpec")]
struct ScenarioGeometry {
    n_balls: usize,
    ball_diameter_m: f64,
    pitch_diameter_m: f64,
    #[serde(default)]
    contact_angle_deg: f64,
    #[serde(default)]
    radial_clearance_m: f64,
}

/// Reads the `geometry` of a scenario: the ball count is held to [`MAX_BALLS`] first (a count of
/// 10^9 is refused for what it is, not for the overlap it implies), then the geometry is
/// validated; the error names `geometry.FIELD`.
fn geometry_of_scenario<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Geometry, D::Error> {
    use serde::de::Error as _;
    let g = ScenarioGeometry::deserialize(d)?;
    if g.n_balls > MAX_BALLS {
        return Err(D::Error::custom(format!(
            "{FIELD_ERROR_PREFIX}geometry.n_balls`: must be at most {MAX_BALLS}, got {}",
            g.n_balls
        )));
    }
    Geometry::try_from(GeometrySpec {
        n_balls: g.n_balls,
        ball_diameter_m: g.ball_diameter_m,
        pitch_diameter_m: g.pitch_diameter_m,
        contact_angle_deg: g.contact_angle_deg,
        radial_clearance_m: g.radial_clearance_m,
    })
    .map_err(|e| D::Error::custom(format!("{FIELD_ERROR_PREFIX}geometry.{}`: {e}", e.field())))
}

/// Largest |θ_0| accepted, rad (1000 turns): beyond it θ_j = 2π (j−1)/N + θ_0 loses the ball
/// spacing to round-off (the ulp of 10^18 rad is 256 rad).
pub const MAX_THETA0_RAD: f64 = 1000.0 * std::f64::consts::TAU;

/// Largest number of integration steps any scenario may plan (a hard limit that keeps the step
/// counters exact; the command line applies much lower, adjustable limits).
pub const MAX_PLANNED_STEPS: u64 = 1_000_000_000_000_000_000;

/// Largest number of output-grid samples from t = 0 to the end of the record (transient plus
/// record): 10^10 samples are 80 GB of one channel, and beyond 2^53 the grid index loses
/// exactness.
pub const MAX_GRID_SAMPLES: f64 = 1e10;

/// Largest scenario file read, bytes (a scenario is a few kB; `/dev/zero` is not one).
pub const MAX_SCENARIO_FILE_BYTES: u64 = 16 << 20;

/// The time plan of a validated scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Output sample interval, s.
    pub sample_interval_s: f64,
    /// Index (on the output grid from t = 0) of the first recorded sample.
    pub first_sample: usize,
    /// Number of recorded samples.
    pub samples: usize,
    /// Newmark stride (1 for RK45).
    pub stride: usize,
    /// Time of the first recorded sample, s.
    pub record_start_s: f64,
    /// Time of the last recorded sample, s.
    pub record_end_s: f64,
    /// Integration steps planned: for Newmark the grid steps from t = 0 to the last sample,
    /// (first_sample + samples) · stride (a landed breakpoint adds one partial step); for RK45,
    /// whose step count adapts, the attempted-step limit `max_steps` (an upper bound).
    pub steps: u64,
}

/// Reads a UTF-8 text file of at most `limit` bytes, a regular file only (a FIFO or device is
/// refused before it is opened). Kept for one release: the owner is
/// [`bearing_io::read_text_bounded`], whose typed error this flattens to its message without
/// the path.
#[deprecated(note = "use bearing_io::read_text_bounded (typed error; ReadError::without_path)")]
pub fn read_bounded(path: &Path, limit: u64) -> Result<String, String> {
    bearing_io::read_text_bounded(path, limit).map_err(|e| e.without_path())
}

fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
}

fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must be finite, got {}", Num(v)),
        ))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, ScenarioError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must be > 0, got {}", Num(v)),
        ))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, ScenarioError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must be >= 0, got {}", Num(v)),
        ))
    }
}

impl Scenario {
    /// Parses a scenario from RON text and validates it.
    ///
    /// Errors: [`ScenarioError::Syntax`] with line and column, [`ScenarioError::UnknownField`]
    /// naming the field, [`ScenarioError::Invalid`] naming the field of a bad value.
    ///
    /// A leading UTF-8 byte-order mark (written by some Windows editors) is skipped.
    pub fn from_ron_str(text: &str) -> Result<Self, ScenarioError> {
        let text = crate::error::strip_bom(text);
        crate::error::check_looks_like_ron(text)?;
        let s: Scenario = ron_options()
            .from_str(text)
            .map_err(ScenarioError::from_ron)?;
        s.validate()?;
        Ok(s)
    }

    /// Reads and parses a RON scenario file (see [`from_ron_str`](Self::from_ron_str)). At most
    /// [`MAX_SCENARIO_FILE_BYTES`] are read (a larger file or a device is an error).
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let io_err = |message: String| ScenarioError::Io {
            path: path.display().to_string(),
            message,
        };
        let text = bearing_io::read_text_bounded(path, MAX_SCENARIO_FILE_BYTES)
            .map_err(|e| io_err(e.without_path()))?;
        Self::from_ron_str(&text).map_err(|e| e.in_file(path))
    }

    /// Pretty RON text of the scenario (readable back by [`from_ron_str`](Self::from_ron_str)).
    pub fn to_ron_string(&self) -> Result<String, ScenarioError> {
        ron_options()
            .to_string_pretty(self, ron::ser::PrettyConfig::default())
            .map_err(|e| ScenarioError::invalid("scenario", e.to_string()))
    }

    /// Switches to the default settings of integrator `kind` unless the scenario already uses
    /// that kind (whose settings are then kept). Used by `bearing simulate --integrator` and the
    /// Python package; call [`validate`](Self::validate) afterwards.
    pub fn set_integrator_kind(&mut self, kind: IntegratorKind) {
        match (kind, &self.integrator) {
            (IntegratorKind::Newmark, Integrator::Rk45(_)) => {
                self.integrator = Integrator::Newmark(NewmarkSettings::default());
            }
            (IntegratorKind::Rk45, Integrator::Newmark(_)) => {
                self.integrator = Integrator::Rk45(Rk45Settings::default());
            }
            _ => {}
        }
    }

    /// Race speeds in Hz.
    pub fn race_speeds(&self) -> Result<RaceSpeeds, ScenarioError> {
        let o = finite("speed.outer_rpm", self.speed.outer_rpm)?;
        let i = finite("speed.inner_rpm", self.speed.inner_rpm)?;
        RaceSpeeds::new(i / 60.0, o / 60.0)
            .map_err(|e| ScenarioError::invalid("speed", e.to_string()))
    }

    /// Kinematic characteristic frequencies (load direction fixed).
    pub fn frequencies(&self) -> Result<CharacteristicFrequencies, ScenarioError> {
        Ok(self.geometry.frequencies(&self.race_speeds()?))
    }

    /// Kinematic rates for the faults.
    pub fn kinematic_rates(&self) -> Result<KinematicRates, ScenarioError> {
        Ok(self.geometry.kinematic_rates(&self.race_speeds()?))
    }

    /// The resolved θ_0, rad.
    pub fn theta0_rad(&self) -> Result<f64, ScenarioError> {
        match self.theta0 {
            Theta0::Explicit(a) => {
                let v = finite("theta0", a.to_rad())?;
                if v.abs() > MAX_THETA0_RAD {
                    return Err(ScenarioError::invalid(
                        "theta0",
                        format!(
                            "|theta0| = {:e} rad is too large (at most {MAX_THETA0_RAD:.0} rad = \
                             1000 turns: beyond it the ball angles lose their spacing to \
                             round-off); reduce it modulo 360 degrees",
                            v.abs()
                        ),
                    ));
                }
                Ok(v)
            }
            Theta0::OppositeFaultBalls => match first_cage_fault_balls(&self.faults) {
                None => Ok(0.0),
                Some(b) => {
                    let i = self
                        .faults
                        .iter()
                        .position(|f| matches!(f, Fault::CageFriction(_)))
                        .unwrap_or(0);
                    opposite_fault_balls_theta0(b, self.geometry.n_balls())
                        .map_err(|e| ScenarioError::from_fault(e.prefixed(&format!("faults[{i}]"))))
                }
            },
        }
    }

    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.model()?;
        self.plan()?;
        self.validate_measurement()
    }

    /// Checks the [`measurement`](Self::measurement) chain and that its DAQ rate divides
    /// `output_rate_hz`.
    fn validate_measurement(&self) -> Result<(), ScenarioError> {
        let Some(m) = &self.measurement else {
            return Ok(());
        };
        let to_scenario = |e: MeasurementError| match e {
            MeasurementError::Invalid { field, message } => ScenarioError::invalid(field, message),
            other => ScenarioError::invalid("measurement", other.to_string()),
        };
        m.validate().map_err(to_scenario)?;
        if let Some(rate) = m.sample_rate_hz {
            crate::measurement::decimation_factor(self.output_rate_hz, rate)
                .map_err(to_scenario)?;
        }
        Ok(())
    }

    /// Assembles the [`BearingModel`] (validating the physical fields and faults).
    pub fn model(&self) -> Result<BearingModel, ScenarioError> {
        positive(
            "contact.load_deflection_factor",
            self.contact.load_deflection_factor,
        )?;
        finite("contact.exponent", self.contact.exponent)?;
        if self.contact.exponent < 1.0 {
            return Err(ScenarioError::invalid(
                "contact.exponent",
                format!("must be >= 1, got {}", self.contact.exponent),
            ));
        }
        positive("mass_kg", self.mass_kg)?;
        non_negative("damping_n_s_per_m", self.damping_n_s_per_m)?;
        finite("gravity_m_s2", self.gravity_m_s2)?;
        let n_balls = self.geometry.n_balls();
        if n_balls > MAX_BALLS {
            return Err(ScenarioError::invalid(
                "geometry.n_balls",
                format!("must be at most {MAX_BALLS}, got {n_balls}"),
            ));
        }
        let rates = self.kinematic_rates()?;
        let theta0 = self.theta0_rad()?;
        for (i, f) in self.faults.iter().enumerate() {
            f.validate_for(&self.geometry)
                .map_err(|e| ScenarioError::from_fault(e.prefixed(&format!("faults[{i}]"))))?;
        }
        let faults = FaultModel::resolve(&self.faults, self.geometry.n_balls(), &rates, theta0)
            .and_then(|m| m.with_slip(self.slip))
            .map_err(ScenarioError::from_fault)?;
        if let InitialState::Displaced { x_m, y_m } = self.initial_state {
            finite("initial_state.x_m", x_m)?;
            finite("initial_state.y_m", y_m)?;
        }
        let p = ModelParams {
            n_balls: self.geometry.n_balls(),
            load_deflection_factor: self.contact.load_deflection_factor,
            exponent: self.contact.exponent,
            clearance_m: self.geometry.radial_clearance_m(),
            mass_kg: self.mass_kg,
            damping_n_s_per_m: self.damping_n_s_per_m,
            gravity_m_s2: self.gravity_m_s2,
            cage_rad_s: rates.cage_rad_s,
            theta0_rad: theta0,
            sign: self.sign_convention,
        };
        let model = BearingModel::new(&p, faults);
        Ok(match self.time_warp()? {
            None => model,
            Some(w) => model.with_time_warp(w),
        })
    }

    /// The nominal speed of the driven race, rpm: the larger |rpm| of `speed`.
    #[must_use]
    pub fn driven_race_rpm(&self) -> f64 {
        self.speed.outer_rpm.abs().max(self.speed.inner_rpm.abs())
    }

    /// The resolved [`speed_profile`](Self::speed_profile) (None at constant speed); errors name
    /// `speed_profile.FIELD`.
    pub fn time_warp(&self) -> Result<Option<TimeWarp>, ScenarioError> {
        if is_constant_profile(&self.speed_profile) {
            return Ok(None);
        }
        TimeWarp::new(
            &self.speed_profile,
            self.driven_race_rpm(),
            self.transient_s,
        )
        .map_err(|e| {
            let field = match e.field.as_str() {
                "nominal_rpm" => "speed".to_string(),
                "transient_s" => "transient_s".to_string(),
                f => format!("speed_profile.{f}"),
            };
            ScenarioError::invalid(&field, e.message)
        })
    }

    /// Refuses a plan of more than [`MAX_GRID_SAMPLES`] output-grid samples, blaming the field
    /// that holds most of them (a long transient is not a long record).
    fn check_grid_samples(&self, first: f64, samples: f64, rate: f64) -> Result<(), ScenarioError> {
        if first + samples <= MAX_GRID_SAMPLES {
            return Ok(());
        }
        let (field, value, n) = if first > samples {
            ("transient_s", self.transient_s, first)
        } else {
            ("duration_s", self.duration_s, samples)
        };
        Err(ScenarioError::invalid(
            field,
            format!(
                "{field} = {value:e} s is {n:.3e} samples at output_rate_hz = {rate:e}; the \
                 transient and the record together may span at most {MAX_GRID_SAMPLES:e} \
                 samples of the output grid"
            ),
        ))
    }

    /// Checks the timing fields and the integrator settings and returns the time plan.
    pub fn plan(&self) -> Result<Plan, ScenarioError> {
        non_negative("transient_s", self.transient_s)?;
        positive("duration_s", self.duration_s)?;
        let rate = positive("output_rate_hz", self.output_rate_hz)?;
        let dt_out = 1.0 / rate;
        let first = (self.transient_s * rate).round();
        let samples = (self.duration_s * rate).round();
        if samples < 1.0 {
            return Err(ScenarioError::invalid(
                "duration_s",
                format!(
                    "gives no sample at output_rate_hz = {rate}: need duration_s >= {dt_out} s"
                ),
            ));
        }
        self.check_grid_samples(first, samples, rate)?;
        let (stride, steps) = match &self.integrator {
            Integrator::Newmark(s) => {
                s.validate()
                    .map_err(|e| ScenarioError::from_integrator(&e))?;
                let r = 1.0 / (s.dt * rate);
                let k = r.round();
                if !k.is_finite() || k < 1.0 || (r - k).abs() > 1e-9 * k {
                    return Err(ScenarioError::invalid(
                        "output_rate_hz",
                        format!(
                            "must divide the integration rate 1/dt = {} Hz (stride 1/(dt*rate) = {r} is not an integer)",
                            1.0 / s.dt
                        ),
                    ));
                }
                let steps = (first + samples) * k;
                if steps > MAX_PLANNED_STEPS as f64 {
                    return Err(ScenarioError::invalid(
                        "integrator.dt",
                        format!(
                            "dt = {} s gives {steps:e} integration steps, more than the hard \
                             limit {MAX_PLANNED_STEPS:e}",
                            s.dt
                        ),
                    ));
                }
                let k = k as usize;
                if s.stride != 1 && s.stride != k {
                    return Err(ScenarioError::invalid(
                        "integrator.stride",
                        format!(
                            "is derived from output_rate_hz (stride {k}); leave it at 1, got {}",
                            s.stride
                        ),
                    ));
                }
                (k, steps as u64)
            }
            Integrator::Rk45(s) => {
                s.validate()
                    .map_err(|e| ScenarioError::from_integrator(&e))?;
                (1, s.max_steps as u64)
            }
        };
        let first = first as usize;
        let samples = samples as usize;
        Ok(Plan {
            sample_interval_s: dt_out,
            first_sample: first,
            samples,
            stride,
            record_start_s: first as f64 * dt_out,
            record_end_s: (first + samples - 1) as f64 * dt_out,
            steps,
        })
    }
}
