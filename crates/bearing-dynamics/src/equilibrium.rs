//! Static equilibrium f_int(t, x) = f_ext(t) by damped Newton on the 2×2 system.

use crate::model::BearingModel;

/// Why no static equilibrium was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EquilibriumError {
    /// No load and a clearance: every point inside the clearance is an equilibrium.
    #[error(
        "no unique static equilibrium: the load is zero and the clearance is {clearance_m} m \
         (the race floats); start from the origin instead (initial_state: Origin)"
    )]
    NotUnique {
        /// The radial clearance, m.
        clearance_m: f64,
    },
    /// Newton did not converge.
    #[error(
        "static equilibrium: Newton did not converge after {iterations} iterations \
         (residual {residual_n:e} N under a load of {load_n:e} N, clearance {clearance_m:e} m, \
         start deflection {start_m:e} m): {}",
        not_converged_hint(*clearance_m, *start_m, *theta0_rad)
    )]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Euclidean norm of the final force residual, N.
        residual_n: f64,
        /// Magnitude of the external load at t = 0, N.
        load_n: f64,
        /// The radial clearance, m.
        clearance_m: f64,
        /// Stribeck's start deflection (clearance included), m.
        start_m: f64,
        /// The ball-set origin θ_0, rad.
        theta0_rad: f64,
    },
}

fn not_converged_hint(clearance_m: f64, start_m: f64, theta0_rad: f64) -> &'static str {
    if theta0_rad.abs() > 1e6 {
        "theta0 is so large that the ball angles lose their spacing to round-off; reduce it \
         modulo 360 degrees"
    } else if clearance_m > 0.0 && clearance_m > 1e3 * (start_m - clearance_m) {
        "the clearance is very large against the contact deflection, so the load is carried \
         by one ball at the edge of contact; check radial_clearance_m or start from \
         initial_state: Origin"
    } else {
        "check the load, contact stiffness and clearance, or start from initial_state: Origin"
    }
}

/// A static equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// Displacement (x, y), m.
    pub x_m: [f64; 2],
    /// Euclidean norm of f_int − f_ext there, N.
    pub residual_n: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Solves f_int(t, x) = f_ext(t) with the fault state currently set in `model`.
///
/// Start: along the load direction at the Stribeck estimate of the deflection,
/// δ ≈ ε + (4.37 |F| / (N K))^{1/n} (Harris & Kotzalas, Rolling Bearing Analysis, 5th ed., vol. 1,
/// §7.2, Stribeck's formula for zero clearance); then Newton with the analytic tangent and
/// backtracking on the residual norm. Converges to |r| ≤ max(1e-11 N, 1e-14 |F|).
pub fn static_equilibrium(model: &BearingModel, t: f64) -> Result<Equilibrium, EquilibriumError> {
    let fe = model.eval_external(t);
    let fmag = fe[0].hypot(fe[1]);
    if fmag == 0.0 {
        if model.clearance_m > 0.0 {
            return Err(EquilibriumError::NotUnique {
                clearance_m: model.clearance_m,
            });
        }
        return Ok(Equilibrium {
            x_m: [0.0, 0.0],
            residual_n: 0.0,
            iterations: 0,
        });
    }
    let tol = (1e-14 * fmag).max(1e-11);
    let n = model.n_balls as f64;
    let d0 = model.clearance_m + (4.37 * fmag / (n * model.k)).powf(1.0 / model.exponent);
    let mut x = [d0 * fe[0] / fmag, d0 * fe[1] / fmag];
    let resid = |x: &[f64; 2]| {
        let (fi, k) = model.eval_internal(t, x[0], x[1], true);
        ([fi[0] - fe[0], fi[1] - fe[1]], k)
    };
    let (mut r, mut k) = resid(&x);
    let mut rn = r[0].hypot(r[1]);
    const MAX_IT: usize = 200;
    for it in 0..MAX_IT {
        if rn <= tol {
            return Ok(Equilibrium {
                x_m: x,
                residual_n: rn,
                iterations: it,
            });
        }
        let det = k[0] * k[2] - k[1] * k[1];
        // Newton direction, or a stiffness-scaled step along the residual when singular.
        let dx = if det.abs() > 1e-30 * (k[0] * k[0] + k[2] * k[2]).max(1e-300) {
            [
                -(k[2] * r[0] - k[1] * r[1]) / det,
                -(-k[1] * r[0] + k[0] * r[1]) / det,
            ]
        } else {
            let s = d0 / fmag.max(1e-300);
            [-r[0] * s, -r[1] * s]
        };
        let mut lam = 1.0;
        loop {
            let xt = [x[0] + lam * dx[0], x[1] + lam * dx[1]];
            let (rt, kt) = resid(&xt);
            let rtn = rt[0].hypot(rt[1]);
            if rtn < rn || lam < 1e-12 {
                x = xt;
                r = rt;
                k = kt;
                rn = rtn;
                break;
            }
            lam *= 0.5;
        }
        if !rn.is_finite() {
            break;
        }
    }
    if rn <= tol {
        return Ok(Equilibrium {
            x_m: x,
            residual_n: rn,
            iterations: MAX_IT,
        });
    }
    Err(EquilibriumError::NotConverged {
        iterations: MAX_IT,
        residual_n: rn,
        load_n: fmag,
        clearance_m: model.clearance_m,
        start_m: d0,
        theta0_rad: model.theta0_rad,
    })
}
