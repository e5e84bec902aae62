//! The 2-DOF bearing model (`model.md` §3–4): Hertzian ball contacts, faults, gravity.

use std::cell::Cell;

use bearing_faults::{FaultModel, SegmentState};
use bearing_integrators::{FirstOrderSystem, SecondOrderSystem};
use serde::{Deserialize, Serialize};

use crate::trig::FastRotation;

/// Sign convention of the contact compression (`model.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SignConvention {
    /// Physical outer-race convention (default): δ_j = −(x cos θ_j + y sin θ_j) − ε, and ball j
    /// pushes the outer race along +(cos θ_j, sin θ_j), so f_int = −Σ Q_j (cos θ_j, sin θ_j).
    #[default]
    OuterRace,
    /// The convention printed in the paper (eq. 1, 3): δ_j = x cos θ_j + y sin θ_j − ε with
    /// f_int = +Σ Q_j (cos θ_j, sin θ_j). Identical to `OuterRace` with θ_0 shifted by π.
    Printed,
}

impl SignConvention {
    /// s in δ_j = s (x cos θ_j + y sin θ_j) − ε and f_int = s Σ Q_j (cos θ_j, sin θ_j).
    #[inline]
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            SignConvention::OuterRace => -1.0,
            SignConvention::Printed => 1.0,
        }
    }
}

/// The assembled model: a [`SecondOrderSystem`] (dim 2, state (x, y)) and a [`FirstOrderSystem`]
/// (dim 4, state (x, y, ẋ, ẏ)) of `bearing-integrators`.
///
/// Equations (`model.md` §4): m ẍ + c ẋ + f_int,x = m g + F_x(t), m ÿ + c ẏ + f_int,y = F_y(t) with
/// f_int = s Σ_j Q_j (cos θ_j, sin θ_j), Q_j = K_j δ_j^n H(δ_j), δ_j = s (x cos θ_j + y sin θ_j)
/// − ε − e_j (e_j the extra clearance of a spall), θ_j = 2π (j−1)/N + ω_c t + θ_0, and s the
/// [`SignConvention`] sign. The tangent ∂f_int/∂x = Σ_j n K_j δ_j^{n−1} [cos², cs; cs, sin²] is the
/// same in both conventions.
///
/// Build it with [`BearingModel::from_scenario`](crate::Scenario::model).
#[derive(Debug, Clone)]
pub struct BearingModel {
    pub(crate) n_balls: usize,
    /// cos/sin of 2π (j−1)/N + θ_0 (padded to a multiple of [`LANES`] with zeros).
    base_cos: Vec<f64>,
    base_sin: Vec<f64>,
    /// s·`base_cos`, s·`base_sin`, with s the [`SignConvention`] sign.
    dir_cos: Vec<f64>,
    dir_sin: Vec<f64>,
    pub(crate) k: f64,
    pub(crate) exponent: f64,
    ball_law: bool,
    pub(crate) clearance_m: f64,
    pub(crate) mass_kg: f64,
    /// 1 / mass (a multiplication instead of a division per evaluation; same bits as before).
    inv_mass: f64,
    /// m g, the weight along +x, N.
    weight_n: f64,
    pub(crate) damping: f64,
    pub(crate) cage_rad_s: f64,
    pub(crate) theta0_rad: f64,
    pub(crate) sign: SignConvention,
    pub(crate) faults: FaultModel,
    seg: SegmentState,
    /// K_j on the current segment (padded to a multiple of [`LANES`] with K = 0).
    k_seg: Vec<f64>,
    /// ε + extra clearance on the current segment (padding: 1 m, never in contact).
    gap_seg: Vec<f64>,
    /// Whether the ball sums take the AVX2 path (same bits as the portable one).
    simd: bool,
    /// (t, cos(ω_c t), sin(ω_c t)) of the last evaluation.
    trig: Cell<(f64, f64, f64)>,
    /// The same for the time announced by `prepare` (computed ahead, off the critical path).
    trig_next: Cell<(f64, f64, f64)>,
    fast: FastRotation,
}

/// Parameters of [`BearingModel::new`] (all SI, validated by the scenario).
#[derive(Debug, Clone)]
pub struct ModelParams {
    /// Number of balls N.
    pub n_balls: usize,
    /// Load-deflection factor K, N/m^n.
    pub load_deflection_factor: f64,
    /// Contact exponent n (3/2 balls, 10/9 rollers).
    pub exponent: f64,
    /// Radial clearance ε, m.
    pub clearance_m: f64,
    /// Outer race mass, kg.
    pub mass_kg: f64,
    /// Viscous damping, N s/m.
    pub damping_n_s_per_m: f64,
    /// Gravity along +x, m/s².
    pub gravity_m_s2: f64,
    /// Cage angular rate ω_c, rad/s.
    pub cage_rad_s: f64,
    /// Ball-set origin θ_0, rad.
    pub theta0_rad: f64,
    /// Sign convention.
    pub sign: SignConvention,
}

impl BearingModel {
    /// Assembles a model from validated parameters and resolved faults; the fault state is that
    /// of the segment starting at t = 0.
    #[must_use]
    pub fn new(p: &ModelParams, faults: FaultModel) -> Self {
        let n = p.n_balls;
        // Padded to a multiple of LANES with inert balls: no base direction, K = 0, gap 1 m.
        let slots = padded_len(n);
        let (base_sin, base_cos): (Vec<f64>, Vec<f64>) = (0..slots)
            .map(|j| {
                if j < n {
                    (std::f64::consts::TAU * j as f64 / n as f64 + p.theta0_rad).sin_cos()
                } else {
                    (0.0, 0.0)
                }
            })
            .unzip();
        let mut k_seg = vec![0.0; slots];
        let mut gap_seg = vec![1.0; slots];
        k_seg[..n].fill(p.load_deflection_factor);
        gap_seg[..n].fill(p.clearance_m);
        let sg = p.sign.sign();
        let mut m = BearingModel {
            n_balls: n,
            dir_cos: base_cos.iter().map(|c| sg * c).collect(),
            dir_sin: base_sin.iter().map(|s| sg * s).collect(),
            base_cos,
            base_sin,
            k: p.load_deflection_factor,
            exponent: p.exponent,
            ball_law: p.exponent == 1.5,
            clearance_m: p.clearance_m,
            mass_kg: p.mass_kg,
            inv_mass: 1.0 / p.mass_kg,
            weight_n: p.mass_kg * p.gravity_m_s2,
            damping: p.damping_n_s_per_m,
            cage_rad_s: p.cage_rad_s,
            theta0_rad: p.theta0_rad,
            sign: p.sign,
            faults,
            seg: SegmentState::new(n),
            k_seg,
            gap_seg,
            simd: simd_available(),
            trig: Cell::new((0.0, 1.0, 0.0)),
            trig_next: Cell::new((0.0, 1.0, 0.0)),
            fast: FastRotation::new(),
        };
        m.set_segment_from(0.0);
        m
    }

    /// Number of balls.
    #[must_use]
    pub fn n_balls(&self) -> usize {
        self.n_balls
    }

    /// The resolved faults.
    #[must_use]
    pub fn faults(&self) -> &FaultModel {
        &self.faults
    }

    /// Ball-set origin θ_0, rad.
    #[must_use]
    pub fn theta0_rad(&self) -> f64 {
        self.theta0_rad
    }

    /// Cage angular rate ω_c, rad/s.
    #[must_use]
    pub fn cage_rad_s(&self) -> f64 {
        self.cage_rad_s
    }

    /// Sets the fault state to that of the smooth segment starting at `t` (up to the next
    /// breakpoint).
    pub fn set_segment_from(&mut self, t: f64) {
        match self.faults.next_breakpoint(t) {
            Some(b) => self.set_segment(t, b),
            None => self.set_segment(t, t),
        }
    }

    fn set_segment(&mut self, t0: f64, t1: f64) {
        self.faults.segment_state(t0, t1, &mut self.seg);
        self.apply_state();
    }

    /// Sets the fault state to its value at the instant `t` (closed pulse intervals).
    pub fn set_state_at(&mut self, t: f64) {
        self.faults.state_at(t, &mut self.seg);
        self.apply_state();
    }

    fn apply_state(&mut self) {
        for j in 0..self.n_balls {
            self.k_seg[j] = self.k * self.seg.stiffness_factor[j];
            self.gap_seg[j] = self.clearance_m + self.seg.extra_clearance_m[j];
        }
    }

    /// (cos ω_c t, sin ω_c t) from the cache (the last time evaluated, or the one announced by
    /// [`prepare`](SecondOrderSystem::prepare)), else computed. A pure function of t: the cache
    /// changes the speed, not the bits.
    #[inline(always)]
    fn rotation(&self, t: f64) -> (f64, f64) {
        let (tc, c, s) = self.trig.get();
        if tc.to_bits() == t.to_bits() {
            return (c, s);
        }
        let (tn, cn, sn) = self.trig_next.get();
        if tn.to_bits() == t.to_bits() {
            self.trig.set((tn, cn, sn));
            return (cn, sn);
        }
        let (c, s) = self.fast.cos_sin(self.cage_rad_s * t);
        self.trig.set((t, c, s));
        (c, s)
    }

    /// cos θ_j, sin θ_j of ball j (0-based) at time t.
    #[inline]
    #[must_use]
    pub fn ball_cos_sin(&self, j: usize, t: f64) -> (f64, f64) {
        let (c0, s0) = self.rotation(t);
        (
            self.base_cos[j] * c0 - self.base_sin[j] * s0,
            self.base_sin[j] * c0 + self.base_cos[j] * s0,
        )
    }

    /// Angle θ_j of ball j (0-based) at t, wrapped to [0, 2π).
    #[must_use]
    pub fn ball_angle_rad(&self, j: usize, t: f64) -> f64 {
        bearing_kinematics::wrap_angle_rad(
            std::f64::consts::TAU * j as f64 / self.n_balls as f64
                + self.cage_rad_s * t
                + self.theta0_rad,
        )
    }

    /// Contact force Q_j of every ball at (t, x, y) under the current fault state, N.
    pub fn contact_forces(&self, t: f64, x: f64, y: f64, q: &mut [f64]) {
        let s = self.sign.sign();
        for (j, qj) in q.iter_mut().enumerate().take(self.n_balls) {
            let (c, sn) = self.ball_cos_sin(j, t);
            let d = s * (x * c + y * sn) - self.gap_seg[j];
            *qj = if d > 0.0 {
                self.k_seg[j] * self.pow_n(d)
            } else {
                0.0
            };
        }
    }

    #[inline]
    fn pow_n(&self, d: f64) -> f64 {
        if self.ball_law {
            d * d.sqrt()
        } else {
            d.powf(self.exponent)
        }
    }

    /// f_int (and optionally its tangent, row-major 2×2) at (t, x, y). One pass, no allocation.
    #[inline(always)]
    pub fn eval_internal(
        &self,
        t: f64,
        x: f64,
        y: f64,
        with_tangent: bool,
    ) -> ([f64; 2], [f64; 3]) {
        let (c0, s0) = self.rotation(t);
        self.internal_rotated(c0, s0, x, y, with_tangent)
    }

    /// [`eval_internal`](Self::eval_internal) with the ball-set rotation (cos ω_c t, sin ω_c t)
    /// given.
    #[inline(always)]
    fn internal_rotated(
        &self,
        c0: f64,
        s0: f64,
        x: f64,
        y: f64,
        with_tangent: bool,
    ) -> ([f64; 2], [f64; 3]) {
        // The sign convention is folded into the directions: s (x c + y s) = x (s c) + y (s s)
        // and s Σ Q c = Σ Q (s c) hold bit for bit (negation is exact).
        let (dc, ds) = (&self.dir_cos[..], &self.dir_sin[..]);
        let (ks, gs) = (&self.k_seg[..], &self.gap_seg[..]);
        if self.ball_law {
            let o = if with_tangent {
                ball_sums::<true>(self.simd, dc, ds, ks, gs, c0, s0, x, y)
            } else {
                ball_sums::<false>(self.simd, dc, ds, ks, gs, c0, s0, x, y)
            };
            return ([o[0], o[1]], [o[2], o[3], o[4]]);
        }
        let e = self.exponent;
        let (mut fx, mut fy) = (0.0, 0.0);
        let (mut kxx, mut kxy, mut kyy) = (0.0, 0.0, 0.0);
        for j in 0..self.n_balls {
            let c = dc[j] * c0 - ds[j] * s0;
            let sn = ds[j] * c0 + dc[j] * s0;
            let d = x * c + y * sn - gs[j];
            if d > 0.0 {
                let p = d.powf(e - 1.0);
                let q = ks[j] * p * d;
                fx += q * c;
                fy += q * sn;
                if with_tangent {
                    let dq = e * ks[j] * p;
                    kxx += dq * c * c;
                    kxy += dq * c * sn;
                    kyy += dq * sn * sn;
                }
            }
        }
        ([fx, fy], [kxx, kxy, kyy])
    }

    /// External force m g e_x + F(t), N.
    #[inline(always)]
    #[must_use]
    pub fn eval_external(&self, t: f64) -> [f64; 2] {
        let (c, s) = self.rotation(t);
        self.external_rotated(c, s)
    }

    /// [`eval_external`](Self::eval_external) with the rotation given.
    #[inline(always)]
    fn external_rotated(&self, c: f64, s: f64) -> [f64; 2] {
        let f = self.faults.external_force_rotated(c, s);
        [self.weight_n + f[0], f[1]]
    }

    /// Acceleration (ẍ, ÿ) at (t, x, y, ẋ, ẏ), m/s².
    #[inline(always)]
    #[must_use]
    pub fn acceleration(&self, t: f64, x: f64, y: f64, vx: f64, vy: f64) -> [f64; 2] {
        // One rotation for both forces.
        let (c0, s0) = self.rotation(t);
        let (fi, _) = self.internal_rotated(c0, s0, x, y, false);
        let fe = self.external_rotated(c0, s0);
        let inv_m = self.inv_mass;
        [
            (fe[0] - self.damping * vx - fi[0]) * inv_m,
            (fe[1] - self.damping * vy - fi[1]) * inv_m,
        ]
    }

    /// Potential energy of the contacts Σ K_j δ_j^{n+1} / (n+1) at (t, x, y), J
    /// (∫ Q dδ; for n = 3/2 this is (2/5) K δ^{5/2}).
    #[must_use]
    pub fn contact_energy(&self, t: f64, x: f64, y: f64) -> f64 {
        let s = self.sign.sign();
        let mut e = 0.0;
        for j in 0..self.n_balls {
            let (c, sn) = self.ball_cos_sin(j, t);
            let d = s * (x * c + y * sn) - self.gap_seg[j];
            if d > 0.0 {
                e += self.k_seg[j] * d.powf(self.exponent + 1.0) / (self.exponent + 1.0);
            }
        }
        e
    }
}

/// Lanes of the ball sums: the per-ball arrays are padded to a multiple of this with inert balls
/// (K = 0, no base direction, positive gap), and ball j adds into accumulator lane j % LANES.
pub(crate) const LANES: usize = 4;

/// Number of ball slots after padding `n` balls to a multiple of [`LANES`].
pub(crate) fn padded_len(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// Σ Q_j (cos θ_j, sin θ_j) and Σ dQ_j/dδ [c², cs, s²] for Q = K_j δ^{3/2}, formed as (K_j δ) √δ
/// with no branch (the compression is clamped at 0), the rotation applied by angle addition to
/// the precomputed base directions. Ball j accumulates into lane j % [`LANES`]; the lanes are summed as
/// (l0 + l1) + (l2 + l3). Every operation is an IEEE-754 add, multiply, max or square root in a
/// fixed order, so the result has the same bits whether or not the compiler vectorises the lanes
/// (see [`ball_sums`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn ball_sums_lanes<const TANGENT: bool>(
    bc: &[f64],
    bs: &[f64],
    ks: &[f64],
    gs: &[f64],
    c0: f64,
    s0: f64,
    xs: f64,
    ys: f64,
) -> [f64; 5] {
    // The terms of ball j: [Q c, Q s, dQ c², dQ c s, dQ s²] with Q = (K δ) √δ, dQ = 1.5 (K √δ).
    let terms = |j: usize| -> [f64; 5] {
        let c = bc[j] * c0 - bs[j] * s0;
        let sn = bs[j] * c0 + bc[j] * s0;
        let d = (xs * c + ys * sn) - gs[j];
        // max(δ, 0): a NaN δ gives 0, like `maxpd` and the Heaviside H(δ) of model.md §3.
        let d = if d > 0.0 { d } else { 0.0 };
        let r = d.sqrt();
        let q = (ks[j] * d) * r;
        if TANGENT {
            let dq = 1.5 * (ks[j] * r);
            let dqc = dq * c;
            [q * c, q * sn, dqc * c, dqc * sn, (dq * sn) * sn]
        } else {
            [q * c, q * sn, 0.0, 0.0, 0.0]
        }
    };
    // Lane l of the first chunk starts the accumulator (no add to zero: one add less on the
    // critical path); the later chunks add to it.
    let n = bc.len() / LANES * LANES;
    let mut acc = [[0.0f64; LANES]; 5];
    // Without the tangent only the two force sums are formed (the other three stay 0).
    let sums = if TANGENT { 5 } else { 2 };
    for j in 0..n {
        let t = terms(j);
        for (a, t) in acc.iter_mut().zip(t).take(sums) {
            if j < LANES {
                a[j] = t;
            } else {
                a[j % LANES] += t;
            }
        }
    }
    let mut out = [0.0; 5];
    for (o, a) in out.iter_mut().zip(&acc).take(sums) {
        *o = (a[0] + a[1]) + (a[2] + a[3]);
    }
    out
}

/// [`ball_sums_lanes`] with AVX2 intrinsics, the four lanes in one register: the same
/// operations in the same order (separate multiplies and adds, no FMA), so the same bits.
///
/// # Safety
/// The CPU must support AVX2 ([`simd_available`]), and the function should only be inlined
/// into code compiled for AVX2 (as [`ball_sums_avx2`] is), where the intrinsics become single
/// instructions.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments, unsafe_code)]
#[inline(always)]
unsafe fn ball_sums_avx2_body<const TANGENT: bool>(
    bc: &[f64],
    bs: &[f64],
    ks: &[f64],
    gs: &[f64],
    c0: f64,
    s0: f64,
    xs: f64,
    ys: f64,
) -> [f64; 5] {
    // SAFETY: the caller guarantees AVX2 (see above).
    unsafe {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_castpd256_pd128, _mm256_extractf128_pd, _mm256_loadu_pd,
            _mm256_max_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sqrt_pd,
            _mm256_sub_pd, _mm_add_pd, _mm_add_sd, _mm_cvtsd_f64, _mm_unpackhi_pd,
        };
        // Macros, not helper functions: they expand inside this unsafe block.
        macro_rules! load {
            // Lane l = v[j + l]: one `vmovupd` from a bounds-checked sub-slice of 4.
            ($v:expr, $j:expr) => {
                _mm256_loadu_pd($v[$j..$j + LANES].as_ptr())
            };
        }
        macro_rules! hsum {
            // (l0 + l1) + (l2 + l3), as in the portable path.
            ($v:expr) => {{
                let lo = _mm256_castpd256_pd128($v);
                let hi = _mm256_extractf128_pd::<1>($v);
                let s01 = _mm_add_sd(lo, _mm_unpackhi_pd(lo, lo));
                let s23 = _mm_add_sd(hi, _mm_unpackhi_pd(hi, hi));
                _mm_cvtsd_f64(_mm_add_pd(s01, s23))
            }};
        }
        let (c0v, s0v) = (_mm256_set1_pd(c0), _mm256_set1_pd(s0));
        let (xsv, ysv) = (_mm256_set1_pd(xs), _mm256_set1_pd(ys));
        let (zero, three_halves) = (_mm256_setzero_pd(), _mm256_set1_pd(1.5));
        let n = bc.len() / LANES * LANES;
        let (bc, bs, ks, gs) = (&bc[..n], &bs[..n], &ks[..n], &gs[..n]);
        // The terms of the four balls from j, as in the portable path.
        macro_rules! terms {
            ($j:expr) => {{
                let j = $j;
                let (bc, bs, ks, gs) = (load!(bc, j), load!(bs, j), load!(ks, j), load!(gs, j));
                let c = _mm256_sub_pd(_mm256_mul_pd(bc, c0v), _mm256_mul_pd(bs, s0v));
                let sn = _mm256_add_pd(_mm256_mul_pd(bs, c0v), _mm256_mul_pd(bc, s0v));
                let p = _mm256_add_pd(_mm256_mul_pd(xsv, c), _mm256_mul_pd(ysv, sn));
                let d = _mm256_max_pd(_mm256_sub_pd(p, gs), zero);
                let r = _mm256_sqrt_pd(d);
                let q = _mm256_mul_pd(_mm256_mul_pd(ks, d), r);
                if TANGENT {
                    let dq = _mm256_mul_pd(three_halves, _mm256_mul_pd(ks, r));
                    let dqc = _mm256_mul_pd(dq, c);
                    [
                        _mm256_mul_pd(q, c),
                        _mm256_mul_pd(q, sn),
                        _mm256_mul_pd(dqc, c),
                        _mm256_mul_pd(dqc, sn),
                        _mm256_mul_pd(_mm256_mul_pd(dq, sn), sn),
                    ]
                } else {
                    [_mm256_mul_pd(q, c), _mm256_mul_pd(q, sn), zero, zero, zero]
                }
            }};
        }
        // Without the tangent only the two force sums are formed (the other three stay 0).
        let sums = if TANGENT { 5 } else { 2 };
        let mut acc = if n > 0 { terms!(0) } else { [zero; 5] };
        let mut j = LANES;
        while j < n {
            let t = terms!(j);
            for i in 0..sums {
                acc[i] = _mm256_add_pd(acc[i], t[i]);
            }
            j += LANES;
        }
        if TANGENT {
            [
                hsum!(acc[0]),
                hsum!(acc[1]),
                hsum!(acc[2]),
                hsum!(acc[3]),
                hsum!(acc[4]),
            ]
        } else {
            [hsum!(acc[0]), hsum!(acc[1]), 0.0, 0.0, 0.0]
        }
    }
}

/// [`ball_sums_avx2_body`] compiled for AVX2. Inlined into callers compiled for AVX2 (the
/// integrators' AVX2 loops); from any other caller it is one call to code where the intrinsics
/// are single instructions.
///
/// # Safety
/// The CPU must support AVX2 ([`simd_available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments, unsafe_code)]
#[inline]
unsafe fn ball_sums_avx2<const TANGENT: bool>(
    bc: &[f64],
    bs: &[f64],
    ks: &[f64],
    gs: &[f64],
    c0: f64,
    s0: f64,
    xs: f64,
    ys: f64,
) -> [f64; 5] {
    // SAFETY: the caller guarantees AVX2; this function is compiled with it.
    unsafe { ball_sums_avx2_body::<TANGENT>(bc, bs, ks, gs, c0, s0, xs, ys) }
}

/// Whether [`ball_sums`] may take the AVX2 path on this CPU.
pub(crate) fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The ball sums of [`ball_sums_lanes`], on the AVX2 path when `simd` (checked by
/// [`simd_available`]); both paths give the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn ball_sums<const TANGENT: bool>(
    simd: bool,
    bc: &[f64],
    bs: &[f64],
    ks: &[f64],
    gs: &[f64],
    c0: f64,
    s0: f64,
    xs: f64,
    ys: f64,
) -> [f64; 5] {
    #[cfg(target_arch = "x86_64")]
    if simd {
        // SAFETY: `simd` is true only when `is_x86_feature_detected!("avx2")` said so for this
        // CPU (set once in `BearingModel::new`), the precondition of `ball_sums_avx2`.
        #[allow(unsafe_code)]
        return unsafe { ball_sums_avx2::<TANGENT>(bc, bs, ks, gs, c0, s0, xs, ys) };
    }
    let _ = simd;
    ball_sums_lanes::<TANGENT>(bc, bs, ks, gs, c0, s0, xs, ys)
}

impl SecondOrderSystem for BearingModel {
    fn dim(&self) -> usize {
        2
    }

    fn mass(&self, m: &mut [f64]) {
        m.copy_from_slice(&[self.mass_kg, 0.0, 0.0, self.mass_kg]);
    }

    fn damping(&self, c: &mut [f64]) {
        c.copy_from_slice(&[self.damping, 0.0, 0.0, self.damping]);
    }

    #[inline(always)]
    fn internal_force(&self, t: f64, x: &[f64], force: &mut [f64], tangent: Option<&mut [f64]>) {
        let want = tangent.is_some();
        let (f, k) = self.eval_internal(t, x[0], x[1], want);
        // Whole-array copies (vector stores), which the integrator's vector loads can take
        // straight from the store buffer.
        force[..2].copy_from_slice(&f);
        if let Some(kt) = tangent {
            kt[..4].copy_from_slice(&[k[0], k[1], k[1], k[2]]);
        }
    }

    #[inline(always)]
    fn external_force(&self, t: f64, force: &mut [f64]) {
        let f = self.eval_external(t);
        force[..2].copy_from_slice(&f);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.faults.next_breakpoint(t)
    }

    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.set_segment(t_start, t_end);
    }

    /// Computes the ball-set rotation at `t` ahead of its use.
    #[inline(always)]
    fn prepare(&self, t: f64) {
        let (c, s) = self.fast.cos_sin(self.cage_rad_s * t);
        self.trig_next.set((t, c, s));
    }
}

impl FirstOrderSystem for BearingModel {
    fn dim(&self) -> usize {
        4
    }

    /// Computes the ball-set rotation at `t` ahead of its use.
    #[inline(always)]
    fn prepare(&self, t: f64) {
        SecondOrderSystem::prepare(self, t);
    }

    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let a = self.acceleration(t, y[0], y[1], y[2], y[3]);
        // Pairwise copies (one 128-bit store each), which the integrator's 128-bit loads of the
        // position and velocity halves can take straight from the store buffer.
        dydt[..2].copy_from_slice(&y[2..4]);
        dydt[2..4].copy_from_slice(&a);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.faults.next_breakpoint(t)
    }

    fn enter_segment(&mut self, t_start: f64, t_end: f64) {
        self.set_segment(t_start, t_end);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Padded per-ball arrays for `n` balls at base angles 2π j/n + θ_0, K_j and gaps from `kf`
    /// and `gap`; the padding as in `BearingModel::new`.
    #[allow(clippy::type_complexity)]
    fn arrays(n: usize, th0: f64, kf: &[f64], gap: &[f64]) -> [Vec<f64>; 4] {
        let slots = padded_len(n);
        let mut out = [
            vec![0.0; slots],
            vec![0.0; slots],
            vec![0.0; slots],
            vec![1.0; slots],
        ];
        for j in 0..n {
            let (s, c) = (std::f64::consts::TAU * j as f64 / n as f64 + th0).sin_cos();
            out[0][j] = c;
            out[1][j] = s;
            out[2][j] = 9.39e9 * kf[j % kf.len()];
            out[3][j] = gap[j % gap.len()];
        }
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// The AVX2 path gives the same bits as the portable lanes, and both equal a branchy
        /// ball-by-ball sum (another order) to round-off; padding balls contribute nothing.
        #[test]
        fn simd_and_portable_ball_sums_agree(
            n in 3usize..20, th0 in 0.0f64..6.3, wt in -60.0f64..60.0,
            x in -4e-6f64..4e-6, y in -4e-6f64..4e-6,
            kf in proptest::collection::vec(0.5f64..1.2, 1..4),
            gap in proptest::collection::vec(-2e-6f64..2e-6, 1..4),
        ) {
            let [bc, bs, ks, gs] = arrays(n, th0, &kf, &gap);
            let (s0, c0) = wt.sin_cos();
            let lanes = ball_sums_lanes::<true>(&bc, &bs, &ks, &gs, c0, s0, x, y);
            if simd_available() {
                let simd = ball_sums::<true>(true, &bc, &bs, &ks, &gs, c0, s0, x, y);
                prop_assert_eq!(lanes.map(f64::to_bits), simd.map(f64::to_bits));
                let f = ball_sums::<false>(true, &bc, &bs, &ks, &gs, c0, s0, x, y);
                prop_assert_eq!(f[0].to_bits(), lanes[0].to_bits());
                prop_assert_eq!(f[1].to_bits(), lanes[1].to_bits());
            }
            let mut naive = [0.0f64; 5];
            let mut mag = [0.0f64; 5];
            for j in 0..n {
                // The same directions (angle addition); what differs is the sum order, the
                // branch and δ^{3/2} by `powf`.
                let c = bc[j] * c0 - bs[j] * s0;
                let s = bs[j] * c0 + bc[j] * s0;
                let d = x * c + y * s - gs[j];
                if d > 0.0 {
                    let q = ks[j] * d.powf(1.5);
                    let dq = 1.5 * ks[j] * d.sqrt();
                    let terms = [q * c, q * s, dq * c * c, dq * c * s, dq * s * s];
                    for i in 0..5 {
                        naive[i] += terms[i];
                        mag[i] += terms[i].abs();
                    }
                }
            }
            for i in 0..5 {
                // A few ulp of the magnitudes summed.
                prop_assert!((lanes[i] - naive[i]).abs() <= 1e-13 * mag[i] + 1e-300,
                    "component {i}: {} vs {}", lanes[i], naive[i]);
            }
        }
    }
}
