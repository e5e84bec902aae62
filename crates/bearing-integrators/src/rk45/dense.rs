//! The continuous extension of Dormand–Prince 5(4): 4th-order dense output inside a step.
//!
//! DOPRI5's `CONTD5` (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6, eq. (6.12); the
//! weights `D` in [`tableau`](super::tableau)) writes it as
//! y + θ(r2 + (1−θ)(r3 + θ(r4 + (1−θ) r5))) with r2 = Δy, r3 = h k1 − Δy, r4 = Δy − h k7 − r3,
//! r5 = h Σ d_j k_j. Here it is rewritten in powers of θ, y(t + θh) = y + θ(b1 + θ(b2 + θ(b3 +
//! θ b4))) with b1 = h k1, b2 = r4 + r5 − r3, b3 = −(r4 + 2 r5), b4 = r5, so a sample costs four
//! multiply-adds per component; its time derivative is d1 + θ(d2 + θ(d3 + θ d4)) with d1 = k1
//! (not stored), d2 = 2 b2/h, d3 = 3 b3/h, d4 = 4 b4/h.
//!
//! Component-wise kernels written once with [`each`], which the compiler vectorises in the
//! small-dimension copies.

use crate::simd::each;

use super::tableau::D;

/// The derivative coefficients d1..d4 of the continuous extension and the slice its value goes
/// to, if it is wanted.
pub(crate) type Derivative<'a> = Option<([&'a [f64]; 4], &'a mut [f64])>;

/// The coefficients b1..b4 and d2..d4 of the step from (t, y) to (t + h, y1) with stages
/// k1, k3..k7 (k2 has weight 0). `N` is the dimension as a constant (0: taken from `y`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn coefficients<const N: usize>(
    h: f64,
    inv_h: f64,
    y: &[f64],
    y1: &[f64],
    [k1, k3, k4, k5, k6, k7]: [&[f64]; 6],
    [b1, b2, b3, b4]: [&mut [f64]; 4],
    [d2, d3, d4]: [&mut [f64]; 3],
) {
    let ins = [y, y1, k1, k3, k4, k5, k6, k7];
    let outs = [b1, b2, b3, b4, d2, d3, d4];
    each::<N, 8, 7>(ins, outs, |[y, y1, k1, k3, k4, k5, k6, k7]| {
        let ydiff = y1 - y;
        let r3 = h * k1 - ydiff;
        let r4 = ydiff - h * k7 - r3;
        let r5 = h * (D[0] * k1 + D[2] * k3 + D[3] * k4 + D[4] * k5 + D[5] * k6 + D[6] * k7);
        let b2 = (r4 + r5) - r3;
        let b3 = -(r4 + 2.0 * r5);
        let (d2, d3, d4) = ((2.0 * b2) * inv_h, (3.0 * b3) * inv_h, (4.0 * r5) * inv_h);
        [h * k1, b2, b3, r5, d2, d3, d4]
    });
}

/// The continuous extension at θ, y + θ(b1 + θ(b2 + θ(b3 + θ b4))), into `ys`, and, if given,
/// its time derivative d1 + θ(d2 + θ(d3 + θ d4)) into the slice paired with the d coefficients.
#[inline(always)]
pub(crate) fn sample<const N: usize>(
    theta: f64,
    y: &[f64],
    [b1, b2, b3, b4]: [&[f64]; 4],
    ys: &mut [f64],
    d: Derivative<'_>,
) {
    each::<N, 5, 1>([y, b1, b2, b3, b4], [ys], |[y, b1, b2, b3, b4]| {
        [y + theta * (b1 + theta * (b2 + theta * (b3 + theta * b4)))]
    });
    if let Some((dc, dys)) = d {
        each::<N, 4, 1>(dc, [dys], |[d1, d2, d3, d4]| {
            [d1 + theta * (d2 + theta * (d3 + theta * d4))]
        });
    }
}
