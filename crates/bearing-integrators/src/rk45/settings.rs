//! Settings of [`Rk45`](super::Rk45): tolerances, step-size controller, output grid.

use serde::{Deserialize, Serialize};

use crate::error::IntegrationError;

/// Where the observer is called.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum OutputGrid {
    /// At t0 and at the end of every accepted step (the default).
    #[default]
    Steps,
    /// At the times `start_s + k·interval_s` (k = 0, 1, …, computed by multiplication, not
    /// accumulation) that lie in [t0, t_end], from the 4th-order continuous extension.
    Uniform {
        /// First sample time.
        start_s: f64,
        /// Sampling interval (> 0).
        interval_s: f64,
    },
}

/// How `dydt` is obtained at interpolated output points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DenseDerivative {
    /// Evaluate f(t, y) at the interpolated point (exact for the model; one evaluation per
    /// sample, counted in [`Rk45Stats::evaluations`]). The default.
    #[default]
    Evaluate,
    /// The time derivative of the continuous extension (3rd-order accurate, free).
    Interpolate,
}

/// Settings of [`Rk45`]. Every field has a default (see [`Default`]); unknown fields are rejected
/// when deserialising.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rk45Settings {
    /// Relative tolerance (> 0, default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance (≥ 0, default 1e-9), used for all components unless
    /// `atol_per_component` is given. The error of component i is measured against
    /// `atol_i + rtol·max(|y_i(t)|, |y_i(t + h)|)` (Hairer's norm, RMS over components).
    pub atol: f64,
    /// Per-component absolute tolerances (length `dim`, each ≥ 0; default `None`).
    pub atol_per_component: Option<Vec<f64>>,
    /// Initial step; `None` (default) selects it with Hairer's algorithm (one extra evaluation).
    pub h_init: Option<f64>,
    /// Smallest allowed step (default 0: only round-off limits it, 0.1·h ≤ ε·|t|).
    pub h_min: f64,
    /// Largest allowed step (default `None`: unlimited).
    pub h_max: Option<f64>,
    /// Maximum number of attempted steps (default 100 000 000).
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in (0, 1) (default 0.9).
    pub safety: f64,
    /// PI controller exponent α on the current error (default 0.17 = 1/5 − 0.75·β, Hairer).
    pub pi_alpha: f64,
    /// PI controller exponent β on the previous error (default 0.04, Hairer; 0 gives the classic
    /// I controller).
    pub pi_beta: f64,
    /// Smallest step-size ratio h_new/h (default 0.2).
    pub factor_min: f64,
    /// Largest step-size ratio h_new/h (default 10).
    pub factor_max: f64,
    /// Output times (default [`OutputGrid::Steps`]).
    pub output: OutputGrid,
    /// Derivative at interpolated output points (default [`DenseDerivative::Evaluate`]).
    pub derivative: DenseDerivative,
}

impl Default for Rk45Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            atol_per_component: None,
            h_init: None,
            h_min: 0.0,
            h_max: None,
            max_steps: 100_000_000,
            safety: 0.9,
            pi_alpha: 0.17,
            pi_beta: 0.04,
            factor_min: 0.2,
            factor_max: 10.0,
            output: OutputGrid::Steps,
            derivative: DenseDerivative::Evaluate,
        }
    }
}

impl Rk45Settings {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        self.validate_tolerances()?;
        self.validate_step_sizes()?;
        self.validate_controller()?;
        self.validate_output_grid()
    }

    /// `rtol`, `atol` and `atol_per_component`.
    fn validate_tolerances(&self) -> Result<(), IntegrationError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", format!("must be finite and > 0, got {}", self.rtol));
        }
        if !(self.atol.is_finite() && self.atol >= 0.0) {
            return bad(
                "atol",
                format!("must be finite and >= 0, got {}", self.atol),
            );
        }
        if let Some(a) = &self.atol_per_component {
            if let Some(i) = a.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return bad(
                    "atol_per_component",
                    format!("component {i} must be finite and >= 0, got {}", a[i]),
                );
            }
        }
        Ok(())
    }

    /// `h_init`, `h_min`, `h_max` and `max_steps`.
    fn validate_step_sizes(&self) -> Result<(), IntegrationError> {
        if let Some(h) = self.h_init {
            if !(h.is_finite() && h > 0.0) {
                return bad("h_init", format!("must be finite and > 0, got {h}"));
            }
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad(
                "h_min",
                format!("must be finite and >= 0, got {}", self.h_min),
            );
        }
        if let Some(h) = self.h_max {
            if !(h > 0.0 && h >= self.h_min) || h.is_nan() {
                return bad("h_max", format!("must be > 0 and >= h_min, got {h}"));
            }
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1".into());
        }
        Ok(())
    }

    /// The step-size controller: `safety`, `pi_alpha`, `pi_beta`, `factor_min`, `factor_max`.
    fn validate_controller(&self) -> Result<(), IntegrationError> {
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", format!("must be in (0, 1), got {}", self.safety));
        }
        if !(self.pi_alpha.is_finite() && self.pi_alpha > 0.0 && self.pi_alpha <= 1.0) {
            return bad(
                "pi_alpha",
                format!("must be in (0, 1], got {}", self.pi_alpha),
            );
        }
        if !(self.pi_beta.is_finite() && self.pi_beta >= 0.0 && self.pi_beta < self.pi_alpha) {
            return bad(
                "pi_beta",
                format!("must be in [0, pi_alpha), got {}", self.pi_beta),
            );
        }
        if !(self.factor_min > 0.0 && self.factor_min < 1.0) {
            return bad(
                "factor_min",
                format!("must be in (0, 1), got {}", self.factor_min),
            );
        }
        if !(self.factor_max.is_finite() && self.factor_max > 1.0) {
            return bad(
                "factor_max",
                format!("must be finite and > 1, got {}", self.factor_max),
            );
        }
        Ok(())
    }

    /// A uniform output grid's `start_s` and `interval_s`.
    fn validate_output_grid(&self) -> Result<(), IntegrationError> {
        if let OutputGrid::Uniform {
            start_s,
            interval_s,
        } = self.output
        {
            if !start_s.is_finite() {
                return bad("output.start_s", format!("must be finite, got {start_s}"));
            }
            if !(interval_s.is_finite() && interval_s > 0.0) {
                return bad(
                    "output.interval_s",
                    format!("must be finite and > 0, got {interval_s}"),
                );
            }
        }
        Ok(())
    }
}

fn bad(field: &'static str, reason: String) -> Result<(), IntegrationError> {
    Err(IntegrationError::InvalidSetting { field, reason })
}
