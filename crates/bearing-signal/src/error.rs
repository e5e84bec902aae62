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
    #[error("`{field}`[{index}] = {} is not finite", short(*value))]
    NonFinite {
        /// Name of the argument.
        field: &'static str,
        /// Index of the first offending element (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A parameter is out of its valid range.
    #[error("`{field}` = {} is invalid: {reason}", short(*value))]
    InvalidParameter {
        /// Name of the argument or option.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A frequency lies above the Nyquist frequency of the record.
    #[error(
        "`{field}` = {} Hz lies above the Nyquist frequency {} Hz",
        short(*value_hz),
        short(*nyquist_hz)
    )]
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
    /// The record holds no signal: it is constant (all zero included) or spans no more than
    /// [`NO_SIGNAL_RELATIVE_RANGE`] of its magnitude ([`check_has_signal`]).
    #[error(
        "`{field}` has no signal: {}; a dead or disconnected sensor? (a record must vary by \
         more than 1e-13 of its magnitude)",
        no_signal_what(*min, *max)
    )]
    NoSignal {
        /// Name of the argument.
        field: &'static str,
        /// Smallest sample.
        min: f64,
        /// Largest sample.
        max: f64,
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

fn no_signal_what(min: f64, max: f64) -> String {
    if min == 0.0 && max == 0.0 {
        "every sample is 0".into()
    } else if min == max {
        format!("every sample is {}", short(min))
    } else {
        format!("its samples span only {} to {}", short(min), short(max))
    }
}

/// A number as messages print it: the shortest decimal when 10⁻⁴ ≤ |v| < 10⁹ or v = 0,
/// scientific otherwise (so 1e300 is not printed as 301 digits). The same rule as
/// `bearing_kinematics::Num` (this crate depends on no bearing crate).
pub(crate) fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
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

/// Largest sample rate accepted, Hz (10¹² = 1 THz). The fastest digitisers sample at about
/// 10¹¹ S/s and vibration records at kHz to a few MHz; a rate above it is a unit or typing error
/// (10³⁰⁰ was accepted and printed as 301 digits), and keeps every frequency of an analysis
/// (bands, lines, resolutions) far from overflow.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e12;

/// Checks a sample rate: finite, > 0 and at most [`MAX_SAMPLE_RATE_HZ`].
///
/// # Errors
/// [`SignalError::NonFinite`] or [`SignalError::InvalidParameter`] naming `field`.
pub fn check_sample_rate_named(field: &'static str, sample_rate_hz: f64) -> Result<()> {
    check_positive(field, sample_rate_hz)?;
    if sample_rate_hz > MAX_SAMPLE_RATE_HZ {
        return Err(SignalError::InvalidParameter {
            field,
            value: sample_rate_hz,
            reason: "at most 1e12 Hz is plausible (no digitiser is faster; check the unit)",
        });
    }
    Ok(())
}

/// Checks a sample rate (finite, > 0, at most [`MAX_SAMPLE_RATE_HZ`]).
pub(crate) fn check_sample_rate(sample_rate_hz: f64) -> Result<()> {
    check_sample_rate_named("sample_rate_hz", sample_rate_hz)
}

/// A record has no signal when its peak-to-peak range is at most this fraction of its largest
/// magnitude: max − min ≤ 10⁻¹³ · max |x| (all zero included). f64 carries 2⁻⁵² ≈ 2.2·10⁻¹⁶ of
/// relative precision, so such a record spans at most about 450 units in the last place of its
/// samples: after the mean is removed what is left is round-off, and every statistic, band
/// choice and verdict computed from it is noise of the arithmetic. A live sensor's record spans
/// at least one step of its converter, 10⁻⁵ (16 bits) to 10⁻¹⁰ (32 bits) of full scale, far above
/// the floor; a unit signal on a DC offset of 10¹² (range / magnitude ≈ 10⁻¹²) is still analysed.
pub const NO_SIGNAL_RELATIVE_RANGE: f64 = 1e-13;

/// Refuses a record with no signal (constant, all zero, or spanning no more than
/// [`NO_SIGNAL_RELATIVE_RANGE`] of its magnitude: a dead sensor). Samples must be finite
/// (checked before).
///
/// # Errors
/// [`SignalError::NoSignal`] naming `field`.
pub fn check_has_signal(field: &'static str, x: &[f64]) -> Result<()> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in x {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let magnitude = lo.abs().max(hi.abs());
    if x.is_empty() || hi - lo > NO_SIGNAL_RELATIVE_RANGE * magnitude {
        return Ok(());
    }
    Err(SignalError::NoSignal {
        field,
        min: lo,
        max: hi,
    })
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
