//! Checks of the arguments of `integrate`, shared by both integrators.

use crate::error::IntegrationError;

/// The system's dimension is at least 1.
pub(crate) fn check_dim(n: usize) -> Result<(), IntegrationError> {
    if n == 0 {
        return Err(IntegrationError::InvalidInput {
            field: "system",
            reason: "dim() is 0".into(),
        });
    }
    Ok(())
}

/// `state` has `n` components, all finite.
pub(crate) fn check_state(
    field: &'static str,
    state: &[f64],
    n: usize,
) -> Result<(), IntegrationError> {
    check_len(field, state.len(), n)?;
    if let Some(i) = state.iter().position(|v| !v.is_finite()) {
        return Err(IntegrationError::InvalidInput {
            field,
            reason: format!("component {i} is {}", state[i]),
        });
    }
    Ok(())
}

/// A slice of length `actual` where `expected` components are needed.
pub(crate) fn check_len(
    field: &'static str,
    actual: usize,
    expected: usize,
) -> Result<(), IntegrationError> {
    if actual != expected {
        return Err(IntegrationError::DimensionMismatch {
            field,
            expected,
            actual,
        });
    }
    Ok(())
}

/// t0 finite, t_end finite and not before t0.
pub(crate) fn check_span(t0: f64, t_end: f64) -> Result<(), IntegrationError> {
    if !t0.is_finite() {
        return Err(IntegrationError::InvalidInput {
            field: "t0",
            reason: format!("must be finite, got {t0}"),
        });
    }
    if !(t_end.is_finite() && t_end >= t0) {
        return Err(IntegrationError::InvalidInput {
            field: "t_end",
            reason: format!("must be finite and >= t0 = {t0}, got {t_end}"),
        });
    }
    Ok(())
}
