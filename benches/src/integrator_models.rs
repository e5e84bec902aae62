//! Test models for the integrator benchmarks: a 2-DOF oscillator with a Hertzian δ^{3/2} contact
//! ([`HertzOscillator`], second order, for Newmark) and the same system as a 4-state first-order
//! ODE ([`HertzOde`], for RK45 and `ode_solvers`).
//!
//! Mass 1 (the shaft, `m1_kg`) presses on mass 2 (the housing, `m2_kg`) through a Hertzian
//! contact f_c = K_h·max(δ, 0)^{3/2}, δ = x1 − x2 (Harris & Kotzalas, *Rolling Bearing Analysis*,
//! 5th ed., eq. 6.39 for a ball contact); the housing sits on a linear spring and damper to
//! ground, the contact carries a viscous damper, and mass 1 is loaded by F0 + A sin(ω t).
//! Optionally the contact stiffness drops by `pulse_depth` during pulses of width `pulse_width_s`
//! every `pulse_period_s` (a crude localised fault), with breakpoints at the pulse edges.

use bearing_integrators::{FirstOrderSystem, SecondOrderSystem};

/// 2-DOF Hertzian contact oscillator (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct HertzOscillator {
    /// Mass 1 (shaft) in kg.
    pub m1_kg: f64,
    /// Mass 2 (housing) in kg.
    pub m2_kg: f64,
    /// Hertzian contact constant K_h in N/m^{3/2}.
    pub contact_n_per_m15: f64,
    /// Contact damping in N·s/m (on the relative velocity).
    pub contact_damping_n_s_per_m: f64,
    /// Housing support stiffness in N/m.
    pub support_stiffness_n_per_m: f64,
    /// Housing support damping in N·s/m.
    pub support_damping_n_s_per_m: f64,
    /// Static load on mass 1 in N.
    pub load_n: f64,
    /// Amplitude of the harmonic load in N.
    pub load_amplitude_n: f64,
    /// Angular frequency of the harmonic load in rad/s.
    pub load_omega_rad_s: f64,
    /// Period of the stiffness pulses in s (`None`: no pulses, no breakpoints).
    pub pulse_period_s: Option<f64>,
    /// Width of each stiffness pulse in s.
    pub pulse_width_s: f64,
    /// Relative stiffness drop inside a pulse (0..1).
    pub pulse_depth: f64,
    /// Stiffness factor of the current segment (set by `enter_segment`).
    pub segment_factor: f64,
}

impl Default for HertzOscillator {
    /// Steel ball-contact magnitudes: K_h = 8·10⁹ N/m^{3/2}, 500 N static load (static
    /// deflection ≈ 16 µm, contact natural frequency ≈ 0.8 kHz).
    fn default() -> Self {
        Self {
            m1_kg: 2.0,
            m2_kg: 5.0,
            contact_n_per_m15: 8e9,
            contact_damping_n_s_per_m: 200.0,
            support_stiffness_n_per_m: 1e7,
            support_damping_n_s_per_m: 500.0,
            load_n: 500.0,
            load_amplitude_n: 100.0,
            load_omega_rad_s: 2.0 * std::f64::consts::PI * 157.0,
            pulse_period_s: None,
            pulse_width_s: 0.0,
            pulse_depth: 0.0,
            segment_factor: 1.0,
        }
    }
}

impl HertzOscillator {
    /// The same oscillator with stiffness pulses (breakpoints at the pulse edges).
    pub fn with_pulses(period_s: f64, width_s: f64, depth: f64) -> Self {
        Self {
            pulse_period_s: Some(period_s),
            pulse_width_s: width_s,
            pulse_depth: depth,
            ..Self::default()
        }
    }

    /// Contact force and its derivative dF/dδ at compression δ (m).
    #[inline(always)]
    pub fn contact(&self, delta_m: f64) -> (f64, f64) {
        let kh = self.contact_n_per_m15 * self.segment_factor;
        let d = delta_m.max(0.0);
        let s = d.sqrt();
        (kh * d * s, 1.5 * kh * s)
    }

    fn pulse_factor_at(&self, t: f64) -> f64 {
        match self.pulse_period_s {
            Some(p) if p > 0.0 => {
                let phase = t - (t / p).floor() * p;
                if phase < self.pulse_width_s {
                    1.0 - self.pulse_depth
                } else {
                    1.0
                }
            }
            _ => 1.0,
        }
    }

    fn next_edge(&self, t: f64) -> Option<f64> {
        let p = self.pulse_period_s.filter(|p| *p > 0.0)?;
        let k = (t / p).floor();
        let candidates = [k * p, k * p + self.pulse_width_s, (k + 1.0) * p];
        candidates.into_iter().find(|&e| e > t)
    }

    fn freeze(&mut self, t_start: f64, t_end: f64) {
        self.segment_factor = self.pulse_factor_at(0.5 * (t_start + t_end));
    }
}

impl SecondOrderSystem for HertzOscillator {
    fn dim(&self) -> usize {
        2
    }
    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&[self.m1_kg, 0.0, 0.0, self.m2_kg]);
    }
    fn damping(&self, c: &mut [f64]) {
        let cc = self.contact_damping_n_s_per_m;
        c.copy_from_slice(&[cc, -cc, -cc, cc + self.support_damping_n_s_per_m]);
    }
    #[inline]
    fn internal_force(&self, _t: f64, x: &[f64], f: &mut [f64], k: Option<&mut [f64]>) {
        let (fc, kc) = self.contact(x[0] - x[1]);
        let ks = self.support_stiffness_n_per_m;
        f[0] = fc;
        f[1] = -fc + ks * x[1];
        if let Some(k) = k {
            k[0] = kc;
            k[1] = -kc;
            k[2] = -kc;
            k[3] = kc + ks;
        }
    }
    #[inline]
    fn external_force(&self, t: f64, f: &mut [f64]) {
        f[0] = self.load_n + self.load_amplitude_n * (self.load_omega_rad_s * t).sin();
        f[1] = 0.0;
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.next_edge(t)
    }
    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.freeze(t_start, t_end);
    }
}

/// [`HertzOscillator`] as the 4-state ODE y = (x1, x2, v1, v2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HertzOde(pub HertzOscillator);

impl HertzOde {
    /// y' = f(t, y), shared with adapters for other ODE libraries.
    #[inline(always)]
    pub fn eval(&self, t: f64, y: &[f64; 4]) -> [f64; 4] {
        let s = &self.0;
        let (fc, _) = s.contact(y[0] - y[1]);
        let cc = s.contact_damping_n_s_per_m;
        let dv = y[2] - y[3];
        let load = s.load_n + s.load_amplitude_n * (s.load_omega_rad_s * t).sin();
        let a1 = (load - fc - cc * dv) / s.m1_kg;
        let a2 = (fc + cc * dv
            - s.support_stiffness_n_per_m * y[1]
            - s.support_damping_n_s_per_m * y[3])
            / s.m2_kg;
        [y[2], y[3], a1, a2]
    }
}

impl FirstOrderSystem for HertzOde {
    fn dim(&self) -> usize {
        4
    }
    #[inline]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        if let (Ok(y), Ok(d)) = (<&[f64; 4]>::try_from(y), <&mut [f64; 4]>::try_from(dydt)) {
            *d = self.eval(t, y);
        }
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.0.next_edge(t)
    }
    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.0.freeze(t_start, t_end);
    }
}

/// Initial state at the static equilibrium of the default load (x1, x2 in m, zero velocities),
/// so the benchmarks measure steady forced vibration rather than an impact transient.
pub fn hertz_equilibrium(model: &HertzOscillator) -> [f64; 2] {
    // Support: ks x2 = F0; contact: K_h δ^{3/2} = F0.
    let x2 = model.load_n / model.support_stiffness_n_per_m;
    let delta = (model.load_n / model.contact_n_per_m15).powf(2.0 / 3.0);
    [x2 + delta, x2]
}
