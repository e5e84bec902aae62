//! Speed that changes over a record: [`SpeedProfile`] (what a scenario says) and [`TimeWarp`]
//! (what the model runs on).
//!
//! Every kinematic rate of a bearing — cage, ball spin, ball passes, the race angles — is
//! proportional to the speed of the driven race when the ratio of the race speeds stays fixed
//! (Harris & Kotzalas, ch. 8: each rate is linear in f_i and f_o). A speed profile is therefore
//! one dimensionless factor s(t) = rpm(t) / rpm_nominal on all of them, and every angle the model
//! knows, ω t at constant speed, becomes ω τ(t) with the *warped time*
//!
//! τ(t) = ∫₀ᵗ s(u) du,
//!
//! the shaft angle divided by the nominal shaft rate. The fault windows, pulse trains and ball
//! angles are resolved at the nominal speed and evaluated at τ(t); a breakpoint found in τ is
//! mapped back to t by [`TimeWarp::unwarp`]. Profile time is *record* time: t_r = t − transient;
//! during the transient the speed is the profile's speed at t_r = 0.
//!
//! The integral is exact: piecewise-linear profiles (ramps, tables) integrate to piecewise
//! quadratics, inverted in closed form; a sinusoidal fluctuation s = 1 + a sin(ω t_r + φ)
//! integrates to t_r + (a/ω)(cos φ − cos(ω t_r + φ)), inverted by safeguarded Newton
//! iterations (s ≥ 1 − a > 0, so τ is strictly increasing).
//!
//! ```
//! use bearing_kinematics::{SpeedProfile, TimeWarp};
//!
//! // 900 → 1800 rpm over the first second of the record, after a 0.1 s transient at 900 rpm.
//! let p = SpeedProfile::Ramp { start_rpm: 900.0, end_rpm: 1800.0, duration_s: 1.0 };
//! let w = TimeWarp::new(&p, 1800.0, 0.1)?.expect("a ramp varies");
//! assert_eq!(w.factor(0.05), 0.5);
//! // τ(0.1 + 1) = 0.5·0.1 + (0.5 + 1)/2 · 1 = 0.8 s of nominal-speed rotation.
//! assert!((w.warped(1.1) - 0.8).abs() < 1e-15);
//! assert!((w.unwarp(0.8) - 1.1).abs() < 1e-14);
//! # Ok::<(), bearing_kinematics::SpeedProfileError>(())
//! ```

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::Num;

/// Largest number of points of a [`SpeedProfile::Table`] (a tachometer log of an hour at 250 Hz
/// is 10⁶ points; the table is searched by bisection).
pub const MAX_PROFILE_POINTS: usize = 1_000_000;

/// Largest amplitude of a [`SpeedProfile::Sinusoidal`] fluctuation, as a fraction of the mean:
/// the speed stays ≥ 10 % of the mean.
pub const MAX_FLUCTUATION_FRACTION: f64 = 0.9;

/// How the speed of the driven race varies with record time (the race with the larger |rpm| of
/// the scenario's nominal speeds; the other race keeps its ratio to it). Times are record times
/// (0 at the first recorded sample); speeds in rpm of the driven race, all > 0: a profile
/// through standstill or a reversal is refused.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum SpeedProfile {
    /// The nominal speed throughout (default; the model runs exactly as without a profile).
    #[default]
    Constant,
    /// A linear run-up or coast-down from `start_rpm` at t_r = 0 to `end_rpm` at
    /// t_r = `duration_s`, constant after; `start_rpm` during the transient.
    Ramp {
        /// Speed at the start of the record, rpm (> 0).
        start_rpm: f64,
        /// Speed at the end of the ramp, rpm (> 0).
        end_rpm: f64,
        /// Length of the ramp, s (> 0).
        duration_s: f64,
    },
    /// A sinusoidal fluctuation around the nominal speed:
    /// rpm(t_r) = rpm_nominal (1 + a sin(2π f t_r + φ)).
    Sinusoidal {
        /// a, the amplitude as a fraction of the nominal speed (0 ≤ a ≤ 0.9; 0.1 for ± 10 %).
        amplitude_fraction: f64,
        /// f, the frequency of the fluctuation, Hz (> 0).
        frequency_hz: f64,
        /// φ, rad (default 0).
        #[serde(default)]
        phase_rad: f64,
    },
    /// (t_r in s, rpm) points, times strictly increasing and ≥ 0, linear between points, held
    /// constant before the first and after the last (at most [`MAX_PROFILE_POINTS`]).
    Table(Vec<(f64, f64)>),
}

/// An invalid [`SpeedProfile`]: the field and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}`: {message}")]
pub struct SpeedProfileError {
    /// Path of the field relative to the profile, e.g. `Table[3]` or `Ramp.end_rpm`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn err(field: impl Into<String>, message: impl Into<String>) -> SpeedProfileError {
    SpeedProfileError {
        field: field.into(),
        message: message.into(),
    }
}

fn positive(field: &str, v: f64) -> Result<f64, SpeedProfileError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(err(
            field,
            format!("must be finite and > 0, got {}", Num(v)),
        ))
    }
}

/// The resolved form of a varying [`SpeedProfile`]: s(t), τ(t) and t(τ) in simulation time (the
/// transient included). Built by [`TimeWarp::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimeWarp {
    /// Start of the record in simulation time, s.
    transient_s: f64,
    /// s during the transient (the profile's factor at t_r = 0).
    factor0: f64,
    kind: WarpKind,
}

#[derive(Debug, Clone, PartialEq)]
enum WarpKind {
    /// Knots (x_i, s_i) from x_0 = 0, with cum_i = ∫₀^{x_i} s; constant after the last knot.
    Linear {
        x: Vec<f64>,
        s: Vec<f64>,
        cum: Vec<f64>,
    },
    /// s = 1 + a sin(ω x + φ).
    Sine { a: f64, omega: f64, phase: f64 },
}

impl TimeWarp {
    /// Resolves `profile` for a driven race turning at `nominal_rpm` (> 0, the speed where the
    /// factor is 1) and a record starting at `transient_s`. `None` for [`SpeedProfile::Constant`]:
    /// the caller then uses t itself, bit for bit.
    pub fn new(
        profile: &SpeedProfile,
        nominal_rpm: f64,
        transient_s: f64,
    ) -> Result<Option<Self>, SpeedProfileError> {
        let nominal = positive("nominal_rpm", nominal_rpm)?;
        if !(transient_s.is_finite() && transient_s >= 0.0) {
            return Err(err("transient_s", "must be finite and >= 0"));
        }
        let kind = match profile {
            SpeedProfile::Constant => return Ok(None),
            SpeedProfile::Ramp {
                start_rpm,
                end_rpm,
                duration_s,
            } => {
                let a = positive("Ramp.start_rpm", *start_rpm)? / nominal;
                let b = positive("Ramp.end_rpm", *end_rpm)? / nominal;
                let d = positive("Ramp.duration_s", *duration_s)?;
                linear(vec![0.0, d], vec![a, b])
            }
            SpeedProfile::Sinusoidal {
                amplitude_fraction,
                frequency_hz,
                phase_rad,
            } => sine(*amplitude_fraction, *frequency_hz, *phase_rad)?,
            SpeedProfile::Table(points) => table(points, nominal)?,
        };
        let factor0 = kind.factor(0.0);
        Ok(Some(TimeWarp {
            transient_s,
            factor0,
            kind,
        }))
    }

    /// The speed factor s(t) = rpm(t) / rpm_nominal at simulation time `t_s`.
    #[must_use]
    pub fn factor(&self, t_s: f64) -> f64 {
        let x = t_s - self.transient_s;
        if x <= 0.0 {
            self.factor0
        } else {
            self.kind.factor(x)
        }
    }

    /// The warped time τ(t) = ∫₀ᵗ s(u) du, s: the angle of any body divided by its nominal rate.
    #[must_use]
    pub fn warped(&self, t_s: f64) -> f64 {
        let x = t_s - self.transient_s;
        if x <= 0.0 {
            self.factor0 * t_s
        } else {
            self.factor0 * self.transient_s + self.kind.integral(x)
        }
    }

    /// The simulation time t with τ(t) = `tau_s` (the inverse of [`warped`](Self::warped)).
    #[must_use]
    pub fn unwarp(&self, tau_s: f64) -> f64 {
        let tau_transient = self.factor0 * self.transient_s;
        if tau_s <= tau_transient {
            tau_s / self.factor0
        } else {
            self.transient_s + self.kind.inverse(tau_s - tau_transient)
        }
    }

    /// The smallest and largest speed factor the profile reaches (over the transient and the
    /// record, the record taken as unbounded).
    #[must_use]
    pub fn factor_range(&self) -> (f64, f64) {
        match &self.kind {
            WarpKind::Linear { s, .. } => s
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                }),
            WarpKind::Sine { a, .. } => (1.0 - a, 1.0 + a),
        }
    }
}

fn linear(x: Vec<f64>, s: Vec<f64>) -> WarpKind {
    let mut cum = Vec::with_capacity(x.len());
    cum.push(0.0);
    for i in 1..x.len() {
        let area = 0.5 * (s[i - 1] + s[i]) * (x[i] - x[i - 1]);
        cum.push(cum[i - 1] + area);
    }
    WarpKind::Linear { x, s, cum }
}

fn sine(a: f64, f_hz: f64, phase: f64) -> Result<WarpKind, SpeedProfileError> {
    if !(a.is_finite() && (0.0..=MAX_FLUCTUATION_FRACTION).contains(&a)) {
        return Err(err(
            "Sinusoidal.amplitude_fraction",
            format!(
                "must lie in [0, {MAX_FLUCTUATION_FRACTION}] (the speed must stay > 0), got {}",
                Num(a)
            ),
        ));
    }
    let f = positive("Sinusoidal.frequency_hz", f_hz)?;
    if !phase.is_finite() {
        return Err(err("Sinusoidal.phase_rad", "must be finite"));
    }
    Ok(WarpKind::Sine {
        a,
        omega: TAU * f,
        phase,
    })
}

fn table(points: &[(f64, f64)], nominal: f64) -> Result<WarpKind, SpeedProfileError> {
    if points.is_empty() {
        return Err(err("Table", "needs at least one (time_s, rpm) point"));
    }
    if points.len() > MAX_PROFILE_POINTS {
        return Err(err(
            "Table",
            format!(
                "has {} points; at most {MAX_PROFILE_POINTS} are accepted",
                points.len()
            ),
        ));
    }
    let mut x = Vec::with_capacity(points.len() + 1);
    let mut s = Vec::with_capacity(points.len() + 1);
    for (i, &(t, rpm)) in points.iter().enumerate() {
        if !(t.is_finite() && t >= 0.0) {
            return Err(err(
                format!("Table[{i}].0"),
                format!("time must be finite and >= 0 s, got {}", Num(t)),
            ));
        }
        if let Some(&prev) = x.last() {
            if t <= prev {
                return Err(err(
                    format!("Table[{i}].0"),
                    format!(
                        "times must increase strictly: {} s after {} s",
                        Num(t),
                        Num(prev)
                    ),
                ));
            }
        }
        let f = positive(&format!("Table[{i}].1"), rpm)? / nominal;
        if i == 0 && t > 0.0 {
            x.push(0.0);
            s.push(f);
        }
        x.push(t);
        s.push(f);
    }
    Ok(linear(x, s))
}

impl WarpKind {
    /// s at record time x ≥ 0.
    fn factor(&self, x: f64) -> f64 {
        match self {
            WarpKind::Linear { x: xs, s, .. } => {
                let i = segment(xs, x);
                if i + 1 == xs.len() {
                    return s[i];
                }
                let u = (x - xs[i]) / (xs[i + 1] - xs[i]);
                s[i] + (s[i + 1] - s[i]) * u
            }
            WarpKind::Sine { a, omega, phase } => 1.0 + a * (omega * x + phase).sin(),
        }
    }

    /// ∫₀ˣ s, x ≥ 0.
    fn integral(&self, x: f64) -> f64 {
        match self {
            WarpKind::Linear { x: xs, s, cum } => {
                let i = segment(xs, x);
                let dx = x - xs[i];
                if i + 1 == xs.len() {
                    return cum[i] + s[i] * dx;
                }
                let g = (s[i + 1] - s[i]) / (xs[i + 1] - xs[i]);
                cum[i] + dx * (s[i] + 0.5 * g * dx)
            }
            WarpKind::Sine { a, omega, phase } => {
                x + (a / omega) * (phase.cos() - (omega * x + phase).cos())
            }
        }
    }

    /// The x ≥ 0 with ∫₀ˣ s = σ (σ ≥ 0).
    fn inverse(&self, sigma: f64) -> f64 {
        match self {
            WarpKind::Linear { x: xs, s, cum } => {
                let i = cum.partition_point(|&c| c <= sigma).saturating_sub(1);
                let r = sigma - cum[i];
                if i + 1 == xs.len() {
                    return xs[i] + r / s[i];
                }
                let g = (s[i + 1] - s[i]) / (xs[i + 1] - xs[i]);
                // ½ g dx² + s_i dx − r = 0, the root without cancellation.
                let dx = 2.0 * r / (s[i] + (s[i] * s[i] + 2.0 * g * r).max(0.0).sqrt());
                xs[i] + dx
            }
            WarpKind::Sine { a, .. } => {
                // ∫ s is within a/ω·2 of x and its slope is in [1 − a, 1 + a]: bracket and Newton.
                let (mut lo, mut hi) = ((sigma / (1.0 + a)).max(0.0), sigma / (1.0 - a));
                let mut x = sigma.clamp(lo, hi);
                for _ in 0..100 {
                    let fx = self.integral(x) - sigma;
                    if fx > 0.0 {
                        hi = x;
                    } else {
                        lo = x;
                    }
                    let next = x - fx / self.factor(x);
                    let next = if next > lo && next < hi {
                        next
                    } else {
                        0.5 * (lo + hi)
                    };
                    if (next - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(1e-300) {
                        return next;
                    }
                    x = next;
                }
                x
            }
        }
    }
}

/// The index i of the knot with x_i ≤ x < x_{i+1} (the last knot beyond it).
fn segment(xs: &[f64], x: f64) -> usize {
    xs.partition_point(|&k| k <= x).saturating_sub(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// τ(t) by the composite Simpson rule on 20 000 panels: an independent integral.
    fn simpson(w: &TimeWarp, t: f64) -> f64 {
        let n = 20_000;
        let h = t / n as f64;
        let mut s = w.factor(0.0) + w.factor(t);
        for i in 1..n {
            let c = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += c * w.factor(i as f64 * h);
        }
        s * h / 3.0
    }

    fn profiles() -> Vec<SpeedProfile> {
        vec![
            SpeedProfile::Ramp {
                start_rpm: 900.0,
                end_rpm: 1800.0,
                duration_s: 0.7,
            },
            SpeedProfile::Ramp {
                start_rpm: 3000.0,
                end_rpm: 1200.0,
                duration_s: 1.3,
            },
            SpeedProfile::Sinusoidal {
                amplitude_fraction: 0.1,
                frequency_hz: 3.0,
                phase_rad: 0.4,
            },
            SpeedProfile::Table(vec![
                (0.2, 1000.0),
                (0.5, 1500.0),
                (0.9, 1400.0),
                (1.4, 2000.0),
            ]),
        ]
    }

    /// The closed-form τ agrees with quadrature; the inverse returns t; the factor is the rpm.
    #[test]
    fn warped_time_is_the_integral_of_the_factor_and_unwarp_inverts_it() {
        for p in profiles() {
            let w = TimeWarp::new(&p, 1800.0, 0.15).unwrap().unwrap();
            for &t in &[0.01, 0.15, 0.3, 0.77, 1.2, 2.5] {
                let tau = w.warped(t);
                // Simpson is exact for the piecewise quadratics only within a panel that
                // straddles a knot: 1e-8 covers the kinks.
                let q = simpson(&w, t);
                assert!(
                    (tau - q).abs() < 1e-8 * q.max(1.0),
                    "{p:?} t {t}: {tau} vs {q}"
                );
                let back = w.unwarp(tau);
                assert!(
                    (back - t).abs() < 1e-13 * t.max(1.0),
                    "{p:?} t {t}: back {back}"
                );
            }
        }
    }

    #[test]
    fn factor_follows_the_profile() {
        let ramp = &profiles()[0];
        let w = TimeWarp::new(ramp, 1800.0, 0.1).unwrap().unwrap();
        assert_eq!(w.factor(0.0), 0.5);
        assert!((w.factor(0.1 + 0.35) - 0.75).abs() < 1e-15);
        assert_eq!(w.factor(5.0), 1.0);
        assert_eq!(w.factor_range(), (0.5, 1.0));
        let table = &profiles()[3];
        let w = TimeWarp::new(table, 1000.0, 0.0).unwrap().unwrap();
        assert_eq!(w.factor(0.1), 1.0); // held before the first point
        assert!((w.factor(0.35) - 1.25).abs() < 1e-15);
        assert_eq!(w.factor(3.0), 2.0); // held after the last
    }

    #[test]
    fn constant_profile_resolves_to_none() {
        assert_eq!(
            TimeWarp::new(&SpeedProfile::Constant, 1800.0, 0.2).unwrap(),
            None
        );
    }

    #[test]
    fn bad_profiles_name_the_field() {
        let cases = [
            (
                SpeedProfile::Ramp {
                    start_rpm: 0.0,
                    end_rpm: 10.0,
                    duration_s: 1.0,
                },
                "Ramp.start_rpm",
            ),
            (
                SpeedProfile::Sinusoidal {
                    amplitude_fraction: 1.0,
                    frequency_hz: 1.0,
                    phase_rad: 0.0,
                },
                "Sinusoidal.amplitude_fraction",
            ),
            (SpeedProfile::Table(vec![]), "Table"),
            (
                SpeedProfile::Table(vec![(0.0, 100.0), (0.0, 200.0)]),
                "Table[1].0",
            ),
            (
                SpeedProfile::Table(vec![(0.0, 100.0), (1.0, -5.0)]),
                "Table[1].1",
            ),
            (SpeedProfile::Table(vec![(f64::NAN, 100.0)]), "Table[0].0"),
        ];
        for (p, field) in cases {
            let e = TimeWarp::new(&p, 1000.0, 0.0).unwrap_err();
            assert_eq!(e.field, field, "{e}");
        }
    }

    proptest::proptest! {
        /// τ is strictly increasing and unwarp(warped(t)) = t for random tables.
        #[test]
        fn unwarp_inverts_warped_on_random_tables(
            rpms in proptest::collection::vec(100.0f64..5000.0, 1..12),
            t in 0.0f64..5.0,
        ) {
            let pts: Vec<(f64, f64)> =
                rpms.iter().enumerate().map(|(i, &r)| (0.3 * i as f64, r)).collect();
            let w = TimeWarp::new(&SpeedProfile::Table(pts), 1000.0, 0.05).unwrap().unwrap();
            let tau = w.warped(t);
            proptest::prop_assert!(w.warped(t + 1e-3) > tau);
            proptest::prop_assert!((w.unwarp(tau) - t).abs() <= 1e-12 * t.max(1.0));
        }
    }
}
