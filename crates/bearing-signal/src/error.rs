//! Typed errors of the crate. Every variant names the offending field.

use thiserror::Error;

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, SignalError>;

/// What went wrong, naming the field (argument or option) at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A signal or list has fewer elements than the operation needs.
    #[error("`{field}` has {len} elements; at least {min} are needed")]
    TooShort {
        /// Name of the argument.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The minimum length needed.
        min: usize,
    },
    /// A sample or parameter is NaN or infinite.
    #[error("`{field}`[{index}] = {value} is not finite")]
    NonFinite {
        /// Name of the argument.
        field: &'static str,
        /// Index of the first offending element (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A parameter is out of its valid range.
    #[error("`{field}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Name of the argument or option.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A frequency lies above the Nyquist frequency of the record.
    #[error("`{field}` = {value_hz} Hz lies above the Nyquist frequency {nyquist_hz} Hz")]
    AboveNyquist {
        /// Name of the argument or option.
        field: &'static str,
        /// The offending frequency in Hz.
        value_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// A statistic is undefined because the signal has zero variance.
    #[error("`{field}` has zero variance: {statistic} is undefined")]
    ZeroVariance {
        /// Name of the argument.
        field: &'static str,
        /// The statistic that could not be computed.
        statistic: &'static str,
    },
    /// The least-squares normal equations are not positive definite (duplicate or unresolvable lines).
    #[error("least-squares fit of `{field}` failed: {reason}")]
    SingularFit {
        /// Name of the argument (the line list).
        field: &'static str,
        /// Why the Cholesky factorisation failed.
        reason: String,
    },
    /// The FFT library reported an error (a bug of this crate if it ever appears).
    #[error("FFT failed: {0}")]
    Fft(String),
}

/// Checks that `x` has at least `min` elements and that all are finite.
pub(crate) fn check_signal(field: &'static str, x: &[f64], min: usize) -> Result<()> {
    if x.len() < min.max(1) {
        return Err(SignalError::TooShort {
            field,
            len: x.len(),
            min: min.max(1),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SignalError::NonFinite {
            field,
            index,
            value,
        });
    }
    Ok(())
}

/// Checks that a scalar is finite and strictly positive.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(SignalError::NonFinite {
            field,
            index: 0,
            value,
        });
    }
    if value <= 0.0 {
        return Err(SignalError::InvalidParameter {
            field,
            value,
            reason: "must be > 0",
        });
    }
    Ok(())
}

/// Checks a sample rate (finite, > 0).
pub(crate) fn check_sample_rate(sample_rate_hz: f64) -> Result<()> {
    check_positive("sample_rate_hz", sample_rate_hz)
}

/// The DFT length for a signal of `n` samples: `n_fft` if given (it must be ≥ `n`), else `n`.
pub(crate) fn dft_length(n_fft: Option<usize>, n: usize) -> Result<usize> {
    let n_fft = n_fft.unwrap_or(n);
    if n_fft < n {
        return Err(SignalError::InvalidParameter {
            field: "n_fft",
            value: n_fft as f64,
            reason: "the DFT length must be >= the signal length",
        });
    }
    Ok(n_fft)
}

/// Checks that a frequency is finite, ≥ 0 and ≤ Nyquist.
pub(crate) fn check_frequency(field: &'static str, f_hz: f64, sample_rate_hz: f64) -> Result<()> {
    if !f_hz.is_finite() {
        return Err(SignalError::NonFinite {
            field,
            index: 0,
            value: f_hz,
        });
    }
    if f_hz < 0.0 {
        return Err(SignalError::InvalidParameter {
            field,
            value: f_hz,
            reason: "a frequency must be >= 0 Hz",
        });
    }
    let nyquist_hz = 0.5 * sample_rate_hz;
    if f_hz > nyquist_hz {
        return Err(SignalError::AboveNyquist {
            field,
            value_hz: f_hz,
            nyquist_hz,
        });
    }
    Ok(())
}
