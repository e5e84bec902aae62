//! Step-size selection: the initial step (Hairer's `HINIT`) and the PI controller.
//!
//! Both follow Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
//! Springer 1993: the initial step of §II.4 ("Automatic step size control", starting step size,
//! their code `HINIT` for order 5), and the PI controller of §IV.2 (Gustafsson's
//! fac = err^α / err_old^β with α = 1/5 − 0.75·β, as in DOPRI5).

use crate::fastmath;

use super::settings::Rk45Settings;

/// ln(1e-4): Hairer's lower bound on the previous error in the PI controller.
const LN_1E_4: f64 = -9.210_340_371_976_184;

/// The tolerance `atol_i` of component `i`.
#[inline(always)]
pub(crate) fn atol_i(atol: f64, per: Option<&[f64]>, i: usize) -> f64 {
    match per {
        Some(a) => a[i],
        None => atol,
    }
}

/// First guess of the initial step from f(t0, y0) (Hairer's `HINIT`, first half):
/// h0 = 0.01·‖y0‖/‖f0‖ (1e-6 when either norm is tiny), capped by `h_cap`. Also returns ‖f0‖²
/// (weighted), which [`initial_step`] needs.
pub(crate) fn initial_guess(st: &Rk45Settings, y: &[f64], k1: &[f64], h_cap: f64) -> (f64, f64) {
    let per = st.atol_per_component.as_deref();
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..y.len() {
        let sk = atol_i(st.atol, per, i) + st.rtol * y[i].abs();
        dnf += (k1[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let h0 = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    (h0.min(h_cap), dnf)
}

/// The initial step from the guess `h0`, f(t0, y0) = `k1` and f(t0 + h0, y0 + h0 k1) = `k2`
/// (Hairer's `HINIT`, second half): h = min(100 h0, (0.01 / max(‖f'‖, ‖f0‖))^{1/5}, h_max).
pub(crate) fn initial_step(
    st: &Rk45Settings,
    y: &[f64],
    k1: &[f64],
    k2: &[f64],
    (h0, dnf): (f64, f64),
    h_max: f64,
) -> f64 {
    let per = st.atol_per_component.as_deref();
    let mut der2 = 0.0;
    for i in 0..y.len() {
        let sk = atol_i(st.atol, per, i) + st.rtol * y[i].abs();
        der2 += ((k2[i] - k1[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h0;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 || !der12.is_finite() {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(0.2)
    };
    (100.0 * h0).min(h1).min(h_max)
}

/// The state of the PI controller between steps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Controller {
    /// ln of the error of the last accepted step (bounded below by ln 1e-4).
    ln_facold: f64,
    /// Whether the last attempt was rejected (the next accepted step may not grow).
    pub(crate) last_rejected: bool,
    /// Whether the last attempt had a non-finite error (reported if the step then underflows).
    pub(crate) last_nonfinite: bool,
    alpha: f64,
    beta: f64,
    safety: f64,
    factor_min: f64,
    factor_max: f64,
}

/// What the controller decided about one attempt.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Verdict {
    /// Accept the step; the next one has this size.
    Accept(f64),
    /// Reject the step; retry with this size.
    Reject(f64),
}

impl Controller {
    pub(crate) fn new(st: &Rk45Settings) -> Self {
        Self {
            ln_facold: LN_1E_4,
            last_rejected: false,
            last_nonfinite: false,
            alpha: st.pi_alpha,
            beta: st.pi_beta,
            safety: st.safety,
            factor_min: st.factor_min,
            factor_max: st.factor_max,
        }
    }

    /// The verdict on a step of size `h` whose squared RMS error norm is `err2` (≤ 1 accepts).
    /// In logarithms: one ln and one exp per step, no square root (ln err = ½ ln err²).
    #[inline(always)]
    pub(crate) fn judge(&mut self, h: f64, err2: f64) -> Verdict {
        if !err2.is_finite() {
            // NaN/inf in a stage: shrink hard and retry.
            self.last_nonfinite = true;
            self.last_rejected = true;
            return Verdict::Reject(h * self.factor_min);
        }
        self.last_nonfinite = false;
        let ln_err = 0.5 * fastmath::ln(err2);
        if err2 <= 1.0 {
            // h_new / h = safe / fac, formed without a division (the next step waits for it).
            let ratio = (self.safety
                * fastmath::exp(self.beta * self.ln_facold - self.alpha * ln_err))
            .clamp(self.factor_min, self.factor_max);
            let mut h_new = h * ratio;
            self.ln_facold = ln_err.max(LN_1E_4);
            if self.last_rejected {
                h_new = h_new.min(h);
            }
            self.last_rejected = false;
            Verdict::Accept(h_new)
        } else {
            self.last_rejected = true;
            Verdict::Reject(
                h * (self.safety * fastmath::exp(-self.alpha * ln_err)).max(self.factor_min),
            )
        }
    }
}
