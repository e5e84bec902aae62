//! Shared test models and independent exact solutions.
#![allow(dead_code, clippy::needless_range_loop)]

use bearing_integrators::{FirstOrderSystem, SecondOrderSystem};

/// Exact solution of x'' + 2ζω x' + ω² x = F cos(Ω t) with x(0) = x0, v(0) = v0 (ζ < 1).
/// Particular solution X cos(Ωt − φ), X = F/√((ω²−Ω²)² + (2ζωΩ)²), tan φ = 2ζωΩ/(ω²−Ω²)
/// (Rao, Mechanical Vibrations, §3.4), homogeneous part the damped free response (§2.6).
pub fn sdof_exact(
    omega: f64,
    zeta: f64,
    force: f64,
    big_omega: f64,
    x0: f64,
    v0: f64,
    t: f64,
) -> (f64, f64) {
    let (xp0, vp0, xp, vp) = if force == 0.0 {
        (0.0, 0.0, 0.0, 0.0)
    } else {
        let w2 = omega * omega - big_omega * big_omega;
        let d = 2.0 * zeta * omega * big_omega;
        let amp = force / (w2 * w2 + d * d).sqrt();
        let phi = d.atan2(w2);
        (
            amp * (-phi).cos(),
            -amp * big_omega * (-phi).sin(),
            amp * (big_omega * t - phi).cos(),
            -amp * big_omega * (big_omega * t - phi).sin(),
        )
    };
    let (a, b) = (x0 - xp0, v0 - vp0);
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let s = zeta * omega;
    let e = (-s * t).exp();
    let (c, sn) = ((wd * t).cos(), (wd * t).sin());
    let xh = e * (a * c + (b + s * a) / wd * sn);
    // derivative of xh
    let vh = e * (b * c - (s * b + omega * omega * a) / wd * sn);
    (xh + xp, vh + vp)
}

/// 1-DOF oscillator m x'' + c x' + k x = F cos(Ω t).
#[derive(Clone, Debug)]
pub struct Sdof {
    pub m: f64,
    pub c: f64,
    pub k: f64,
    pub force: f64,
    pub big_omega: f64,
}

impl Sdof {
    pub fn new(omega: f64, zeta: f64, force: f64, big_omega: f64) -> Self {
        Self {
            m: 1.0,
            c: 2.0 * zeta * omega,
            k: omega * omega,
            force,
            big_omega,
        }
    }
}

impl SecondOrderSystem for Sdof {
    fn dim(&self) -> usize {
        1
    }
    fn mass(&self, m: &mut [f64]) {
        m[0] = self.m;
    }
    fn damping(&self, c: &mut [f64]) {
        c[0] = self.c;
    }
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        f[0] = self.k * x[0];
        if let Some(k) = k {
            k[0] = self.k;
        }
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f[0] = self.force * (self.big_omega * t).cos();
    }
}

impl FirstOrderSystem for Sdof {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = y[1];
        dydt[1] =
            (self.force * (self.big_omega * t).cos() - self.c * y[1] - self.k * y[0]) / self.m;
    }
}

/// Linear MDOF system M a + C v + K x = 0 (dense row-major matrices), usable as second-order or
/// (state [x, v]) first-order system.
#[derive(Clone, Debug)]
pub struct Linear {
    pub n: usize,
    pub m: Vec<f64>,
    pub c: Vec<f64>,
    pub k: Vec<f64>,
    /// M⁻¹ for the first-order form.
    pub minv: Vec<f64>,
}

impl Linear {
    pub fn new(n: usize, m: Vec<f64>, c: Vec<f64>, k: Vec<f64>) -> Self {
        let minv = invert(n, &m);
        Self { n, m, c, k, minv }
    }

    /// First-order system matrix A = [[0, I], [−M⁻¹K, −M⁻¹C]] (2n × 2n, row-major).
    pub fn state_matrix(&self) -> Vec<f64> {
        let n = self.n;
        let nn = 2 * n;
        let mut a = vec![0.0; nn * nn];
        for i in 0..n {
            a[i * nn + n + i] = 1.0;
            for j in 0..n {
                let mut mk = 0.0;
                let mut mc = 0.0;
                for l in 0..n {
                    mk += self.minv[i * n + l] * self.k[l * n + j];
                    mc += self.minv[i * n + l] * self.c[l * n + j];
                }
                a[(n + i) * nn + j] = -mk;
                a[(n + i) * nn + n + j] = -mc;
            }
        }
        a
    }

    pub fn energy(&self, x: &[f64], v: &[f64]) -> f64 {
        0.5 * (quad(self.n, &self.m, v) + quad(self.n, &self.k, x))
    }
}

pub fn quad(n: usize, a: &[f64], x: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += x[i] * a[i * n + j] * x[j];
        }
    }
    s
}

impl SecondOrderSystem for Linear {
    fn dim(&self) -> usize {
        self.n
    }
    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&self.m);
    }
    fn damping(&self, c: &mut [f64]) {
        c.copy_from_slice(&self.c);
    }
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let n = self.n;
        for i in 0..n {
            f[i] = (0..n).map(|j| self.k[i * n + j] * x[j]).sum();
        }
        if let Some(k) = k {
            k.copy_from_slice(&self.k);
        }
    }
    fn external_force(&self, _t: f64, f: &mut [f64]) {
        f.fill(0.0);
    }
}

impl FirstOrderSystem for Linear {
    fn dim(&self) -> usize {
        2 * self.n
    }
    fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.n;
        let (x, v) = y.split_at(n);
        for i in 0..n {
            dydt[i] = v[i];
            let mut f = 0.0;
            for j in 0..n {
                f -= self.k[i * n + j] * x[j] + self.c[i * n + j] * v[j];
            }
            // scratch-free: accumulate M⁻¹ f row by row below
            dydt[n + i] = f;
        }
        // dydt[n..] = M⁻¹ · f (small n, in place through a copy on the stack)
        let mut f = [0.0f64; 8];
        f[..n].copy_from_slice(&dydt[n..2 * n]);
        for i in 0..n {
            dydt[n + i] = (0..n).map(|j| self.minv[i * n + j] * f[j]).sum();
        }
    }
}

/// Gauss–Jordan inverse (test helper, small n).
pub fn invert(n: usize, a: &[f64]) -> Vec<f64> {
    let mut m = a.to_vec();
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap();
        for j in 0..n {
            m.swap(k * n + j, p * n + j);
            inv.swap(k * n + j, p * n + j);
        }
        let d = m[k * n + k];
        for j in 0..n {
            m[k * n + j] /= d;
            inv[k * n + j] /= d;
        }
        for i in 0..n {
            if i != k {
                let f = m[i * n + k];
                for j in 0..n {
                    m[i * n + j] -= f * m[k * n + j];
                    inv[i * n + j] -= f * inv[k * n + j];
                }
            }
        }
    }
    inv
}

fn matmul(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for l in 0..n {
            let ail = a[i * n + l];
            for j in 0..n {
                c[i * n + j] += ail * b[l * n + j];
            }
        }
    }
    c
}

/// exp(A t) by scaling and squaring with a degree-24 Taylor polynomial (Moler & Van Loan,
/// "Nineteen dubious ways…", SIAM Review 45 (2003), method 3): after scaling ‖A t/2^s‖ ≤ 1/2 the
/// truncation error is below 0.5^25/25! ≈ 1e-33.
pub fn expm(n: usize, a: &[f64], t: f64) -> Vec<f64> {
    let norm = (0..n)
        .map(|i| (0..n).map(|j| (a[i * n + j] * t).abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0;
    while norm / f64::powi(2.0, s) > 0.5 {
        s += 1;
    }
    let scale = t / f64::powi(2.0, s);
    let b: Vec<f64> = a.iter().map(|v| v * scale).collect();
    let mut result = vec![0.0; n * n];
    let mut term = vec![0.0; n * n];
    for i in 0..n {
        result[i * n + i] = 1.0;
        term[i * n + i] = 1.0;
    }
    for k in 1..=24 {
        term = matmul(n, &term, &b);
        for v in term.iter_mut() {
            *v /= k as f64;
        }
        for (r, v) in result.iter_mut().zip(&term) {
            *r += v;
        }
    }
    for _ in 0..s {
        result = matmul(n, &result, &result);
    }
    result
}

pub fn matvec(n: usize, a: &[f64], x: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum())
        .collect()
}

/// Least-squares slope of log(err) against log(h).
pub fn order(hs: &[f64], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = hs.iter().map(|h| h.ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// Formats errors in scientific notation for the test logs.
pub fn sci(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|e| format!("{e:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}
