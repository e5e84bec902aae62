//! The pieces of a Newton iteration of the Newmark step: the Newton matrix, the residual and its
//! force scale, the round-off floor of the residual test, the forward-difference tangent, and
//! the max-norm helpers. Each is a loop over the components, inlined into the step.

use crate::problem::SecondOrderSystem;

/// Multiple of ε·max_i Σ_j (|M_ij a_j| + |C_ij v_j| + |K_ij x_j|) accepted as the residual's
/// round-off floor.
const ROUNDOFF: f64 = 64.0 * f64::EPSILON;

/// The Newton matrix M + γh C + βh² K into `keff` (`klin` = M + γ dt C for grid steps).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn newton_matrix(
    grid_step: bool,
    bh2: f64,
    gh: f64,
    m: &[f64],
    c: &[f64],
    klin: &[f64],
    k: &[f64],
    keff: &mut [f64],
) {
    let nn = keff.len();
    let (m, c, klin, k) = (&m[..nn], &c[..nn], &klin[..nn], &k[..nn]);
    if grid_step {
        for i in 0..nn {
            keff[i] = klin[i] + bh2 * k[i];
        }
    } else {
        for i in 0..nn {
            keff[i] = m[i] + gh * c[i] + bh2 * k[i];
        }
    }
}

/// What [`residual`] measured.
#[derive(Clone, Copy)]
pub(super) struct Residual {
    /// ‖r‖∞.
    pub(super) norm: f64,
    /// max(‖M a‖∞, ‖C v‖∞, ‖f_int‖∞, ‖f_ext‖∞) when asked for, else 0.
    pub(super) scale: f64,
    /// Σ r_i: not finite if any r_i is not.
    pub(super) sum: f64,
}

/// The residual M a + C (ṽ + γh a) + f_int − f_ext of the iterate `ai`, negated into `r` (the
/// right-hand side of the Newton solve); with `scale`, also the force scale of the residual
/// test.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn residual(
    n: usize,
    m: &[f64],
    c: &[f64],
    vt: &[f64],
    gh: f64,
    ai: &[f64],
    [fint, fext]: [&[f64]; 2],
    r: &mut [f64],
    scale: bool,
) -> Residual {
    let mut out = Residual {
        norm: 0.0,
        scale: 0.0,
        sum: 0.0,
    };
    for i in 0..n {
        let mut ma = 0.0;
        let mut cv = 0.0;
        for j in 0..n {
            ma += m[i * n + j] * ai[j];
            cv += c[i * n + j] * (vt[j] + gh * ai[j]);
        }
        let ri = ma + cv + fint[i] - fext[i];
        r[i] = -ri;
        if scale {
            out.scale = fmax(
                fmax(out.scale, ma.abs()),
                fmax(fmax(cv.abs(), fint[i].abs()), fext[i].abs()),
            );
        }
        out.norm = fmax(out.norm, ri.abs());
        out.sum += ri;
    }
    out
}

/// The round-off floor of the residual test, ROUNDOFF·max_i Σ_j (|M_ij a_j| + |C_ij v_j| +
/// |K_ij x_j|): only needed when forces nearly cancel.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn roundoff_floor(
    n: usize,
    [m, c, kt]: [&[f64]; 3],
    vt: &[f64],
    gh: f64,
    ai: &[f64],
    xi: &[f64],
) -> f64 {
    let mut floor = 0.0f64;
    for i in 0..n {
        let mut fl = 0.0;
        for j in 0..n {
            fl += (m[i * n + j] * ai[j]).abs()
                + (c[i * n + j] * (vt[j] + gh * ai[j])).abs()
                + (kt[i * n + j] * xi[j]).abs();
        }
        floor = fmax(floor, fl);
    }
    ROUNDOFF * floor
}

/// Forward-difference tangent K[i][j] ≈ (f_i(x + h_j e_j) − f_i(x)) / h_j.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn fd_tangent<S: SecondOrderSystem>(
    system: &S,
    t: f64,
    n: usize,
    x: &[f64],
    f0: &[f64],
    xp: &mut [f64],
    fp: &mut [f64],
    kt: &mut [f64],
) {
    let sqrt_eps = f64::EPSILON.sqrt();
    let xn = norm_inf(x);
    xp.copy_from_slice(x);
    for j in 0..n {
        let mut hj = sqrt_eps * x[j].abs().max(xn);
        if hj == 0.0 {
            hj = sqrt_eps;
        }
        xp[j] = x[j] + hj;
        let hj = xp[j] - x[j];
        system.internal_force(t, xp, fp, None);
        for i in 0..n {
            kt[i * n + j] = (fp[i] - f0[i]) / hj;
        }
        xp[j] = x[j];
    }
}

/// max without NaN handling (compiles to one `maxsd`); NaNs are caught separately.
#[inline(always)]
pub(super) fn fmax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

#[inline(always)]
fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}
