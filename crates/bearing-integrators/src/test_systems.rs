//! Test problems shared by the unit tests of both integrators.

use crate::{FirstOrderSystem, SecondOrderSystem};

/// A 2-DOF oscillator with a one-sided δ^{3/2} contact along a rotating direction (the kind of
/// nonlinearity, with a square root, that the vectorised copies of the loops compute), and its
/// 4-state first-order form.
pub(crate) struct Contact;

impl Contact {
    fn force(t: f64, x: &[f64]) -> ([f64; 2], [f64; 4]) {
        let (s, c) = (40.0 * t).sin_cos();
        let d = x[0] * c + x[1] * s - 1e-5;
        let (q, dq) = if d > 0.0 {
            (2e6 * d * d.sqrt(), 3e6 * d.sqrt())
        } else {
            (0.0, 0.0)
        };
        (
            [q * c + 5e3 * x[0], q * s + 8e3 * x[1]],
            [dq * c * c + 5e3, dq * c * s, dq * c * s, dq * s * s + 8e3],
        )
    }
}

impl SecondOrderSystem for Contact {
    fn dim(&self) -> usize {
        2
    }
    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&[1.0, 0.0, 0.0, 1.3]);
    }
    fn damping(&self, c: &mut [f64]) {
        c.copy_from_slice(&[0.4, 0.1, 0.1, 0.2]);
    }
    fn internal_force(&self, t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let (ff, kk) = Self::force(t, x);
        f.copy_from_slice(&ff);
        if let Some(k) = k {
            k.copy_from_slice(&kk);
        }
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f.copy_from_slice(&[0.3 * (9.0 * t).cos(), 0.4]);
    }
}

impl FirstOrderSystem for Contact {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let (f, _) = Self::force(t, &y[..2]);
        dydt[0] = y[2];
        dydt[1] = y[3];
        dydt[2] = 0.3 * (9.0 * t).cos() - 0.4 * y[2] - 0.1 * y[3] - f[0];
        dydt[3] = (0.4 - 0.1 * y[2] - 0.2 * y[3] - f[1]) / 1.3;
    }
}
