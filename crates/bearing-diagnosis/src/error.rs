//! Typed errors of the crate. Every variant names the offending field.

use thiserror::Error;

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, DiagnosisError>;

/// What is wrong with the input of a diagnosis, naming the field at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DiagnosisError {
    /// A parameter is out of its valid range.
    #[error("`{field}` = {} is invalid: {reason}", bearing_kinematics::Num(*value))]
    InvalidParameter {
        /// Name of the argument or option.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The record is empty, too short for any analysis, or holds a NaN or infinite sample.
    #[error("record: {0}")]
    Record(bearing_signal::SignalError),
    /// The demodulation band given by the user does not fit the record or the fault lines.
    #[error(
        "`band` = {}–{} Hz is invalid: {reason}",
        bearing_kinematics::Num(*low_hz),
        bearing_kinematics::Num(*high_hz)
    )]
    Band {
        /// Lower edge, Hz.
        low_hz: f64,
        /// Upper edge, Hz.
        high_hz: f64,
        /// What is wrong.
        reason: String,
    },
    /// The machine description is invalid (its speed, as bearing-kinematics checks it).
    #[error("machine: {0}")]
    Machine(#[from] bearing_kinematics::SpeedError),
    /// A speed source gave no speed: a tachometer channel without pulses, a record without an
    /// order ridge (`from`: "tachometer", "speed profile", "tacholess speed").
    #[error("{from}: {error}")]
    Speed {
        /// The speed source.
        from: &'static str,
        /// Its error.
        error: bearing_signal::SignalError,
    },
    /// A signal-processing step failed on valid input (a bug if it ever appears).
    #[error("{step}: {source}")]
    Signal {
        /// The step that failed.
        step: &'static str,
        /// The error of bearing-signal.
        source: bearing_signal::SignalError,
    },
}

impl DiagnosisError {
    /// Wraps a bearing-signal error of a processing step.
    pub(crate) fn signal(step: &'static str) -> impl Fn(bearing_signal::SignalError) -> Self {
        move |source| DiagnosisError::Signal { step, source }
    }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DiagnosisError::InvalidParameter {
            field,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks that `value` is finite and in `[lo, hi]`.
pub(crate) fn check_range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(DiagnosisError::InvalidParameter {
            field,
            value,
            reason: "out of its valid range (see the option's documentation)",
        })
    }
}
