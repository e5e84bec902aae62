//! Shared breakpoint bookkeeping.

use crate::error::IntegrationError;

/// Time tolerance under which two times count as equal: 1e-12·max(1, |t|) over the run, but
/// never more than 1e-6 of `h` (the step, or the run length) so that tiny time units still work.
#[inline]
pub(crate) fn snap_tol(t0: f64, t_end: f64, h: f64) -> f64 {
    (1e-12 * t0.abs().max(t_end.abs()).max(1.0)).min(1e-6 * h.abs())
}

/// The next representable f64 above `x` (finite `x`).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The first breakpoint strictly after `t + tol` and before `t_end − tol`; `None` if the segment
/// from `t` runs to `t_end`. Breakpoints within `tol` of `t` count as reached and are skipped;
/// a returned value within `tol` below the query (the system's round-off) is tolerated too.
pub(crate) fn next_breakpoint_after(
    next: impl Fn(f64) -> Option<f64>,
    t: f64,
    t_end: f64,
    tol: f64,
) -> Result<Option<f64>, IntegrationError> {
    let mut query = t;
    // Bounded to avoid a livelock on a misbehaving system.
    for _ in 0..64 {
        match next(query) {
            None => return Ok(None),
            Some(b) => {
                if !b.is_finite() || b < query - tol {
                    return Err(IntegrationError::InvalidBreakpoint {
                        t: query,
                        breakpoint: b,
                    });
                }
                if b <= query {
                    // Rounding in the system's own arithmetic (e.g. (⌊t/T⌋ + 1)·T returning t
                    // itself): count it as reached and ask again just past the tolerance.
                    let nudged = query + tol;
                    query = if nudged > query {
                        nudged
                    } else {
                        next_up(query)
                    };
                    continue;
                }
                if b >= t_end - tol {
                    return Ok(None);
                }
                if b > t + tol {
                    return Ok(Some(b));
                }
                query = b;
            }
        }
    }
    Err(IntegrationError::InvalidBreakpoint {
        t: query,
        breakpoint: query,
    })
}
