//! The resultant of the Hertz contacts of a ball set on a ring: Σ_j Q_j u_j, its tangent
//! Σ_j dQ_j/dδ u_j u_jᵀ, the per-ball forces Q_j and the stored energy, for N balls at once.
//!
//! Ball j has a unit approach direction u_j = R(ω_c t) b_j (its base direction b_j rotated by
//! the ball-set rotation, given as (cos ω_c t, sin ω_c t)), a load-deflection factor K_j and a
//! gap g_j; a ring displaced by (x, y) compresses it by δ_j = x u_jx + y u_jy − g_j, and the
//! contact carries Q_j = K_j δ_j^n H(δ_j) ([`contact_law`]; model.md §3). The sign convention of
//! the model is folded into the base directions (u_j = ±(cos θ_j, sin θ_j)).
//!
//! # Bits
//!
//! [`BallSet::resultant`] is written once over fixed-width lanes ([`LANES`] balls per chunk,
//! plain `[f64; 4]` arrays), and once more with AVX2 intrinsics in `resultant/avx2.rs`, taken
//! when the CPU has AVX2 (the compiler vectorises the portable lanes only partly: +58 %
//! instructions on the Newmark fault case). Ball j adds into lane j % [`LANES`] (the first chunk starts the accumulators)
//! and the lanes are summed as (l0 + l1) + (l2 + l3). Every operation is one IEEE-754 add,
//! multiply, compare-select or square root in a fixed order (Rust never contracts a multiply and
//! an add into an FMA), so both paths, and any vectorisation of the portable one, give the same
//! bits (a proptest checks it).

use crate::ContactError;

#[cfg(target_arch = "x86_64")]
mod avx2;
/// No AVX2 off x86-64: the token cannot exist.
#[cfg(not(target_arch = "x86_64"))]
mod avx2 {
    /// Uninhabited: no AVX2 on this architecture.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub(super) enum Avx2 {}

    impl Avx2 {
        pub(super) fn detect() -> Option<Self> {
            None
        }

        #[allow(clippy::too_many_arguments)]
        pub(super) fn ball_sums<const TANGENT: bool>(
            self,
            _: &[f64],
            _: &[f64],
            _: &[f64],
            _: &[f64],
            _: [f64; 2],
            _: f64,
            _: f64,
        ) -> [f64; 5] {
            match self {}
        }
    }
}
#[cfg(test)]
mod tests;

/// Balls per chunk of the batched kernel; the per-ball arrays are padded to a multiple of it
/// with inert balls (K = 0, no direction, gap 1 m).
pub const LANES: usize = 4;

/// Q and dQ/dδ of one contact for δ ≥ 0: the law Q = K δ^n, dQ/dδ = n K δ^{n−1} (Hertz; model.md
/// §3), formed for n = 3/2 as Q = (K δ) √δ, dQ/dδ = 1.5 (K √δ) and otherwise as p = δ^{n−1},
/// Q = (K p) δ, dQ/dδ = (n K) p. The one place the law is written: [`crate::HertzContact`] and
/// [`BallSet`] call it.
#[inline(always)]
#[must_use]
pub fn contact_law(k: f64, exponent: f64, delta: f64) -> (f64, f64) {
    if exponent == crate::ContactExponent::BALL {
        let r = delta.sqrt();
        ((k * delta) * r, 1.5 * (k * r))
    } else {
        let p = delta.powf(exponent - 1.0);
        ((k * p) * delta, (exponent * k) * p)
    }
}

/// Σ Q_j u_j and the tangent ∂(Σ Q_j u_j)/∂(x, y) of a [`BallSet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resultant {
    /// (Σ Q_j u_jx, Σ Q_j u_jy), N.
    pub force_n: [f64; 2],
    /// The symmetric tangent [∂F_x/∂x, ∂F_x/∂y = ∂F_y/∂x, ∂F_y/∂y] = Σ dQ_j/dδ [u_x², u_x u_y,
    /// u_y²], N/m (zeros when not asked for).
    pub tangent_n_per_m: [f64; 3],
}

/// The contacts of N balls: base directions, exponent, and the K_j and gaps that hold on the
/// current smooth segment, stored padded to a multiple of [`LANES`] (structure of arrays).
#[derive(Debug, Clone, PartialEq)]
pub struct BallSet {
    n_balls: usize,
    exponent: f64,
    base_cos: Vec<f64>,
    base_sin: Vec<f64>,
    k: Vec<f64>,
    gap_m: Vec<f64>,
    /// Set when this CPU has AVX2: the n = 3/2 sums then take the intrinsics of `avx2.rs`
    /// (same bits as the portable lanes).
    avx2: Option<avx2::Avx2>,
}

impl BallSet {
    /// A ball set with base directions (cos, sin) from `base_directions` (one per ball, unit
    /// vectors along which each ball's approach is measured), the contact exponent n, and all
    /// K_j = 0, gaps 0 until [`set_contacts`](Self::set_contacts).
    ///
    /// # Errors
    /// [`ContactError::Invalid`] naming `n_balls` (no ball given) or `exponent` (finite, ≥ 1).
    pub fn new(base_directions: &[(f64, f64)], exponent: f64) -> Result<Self, ContactError> {
        let n = base_directions.len();
        if n == 0 {
            return Err(crate::invalid("n_balls", 0.0, "must be at least 1"));
        }
        if !exponent.is_finite() || exponent < 1.0 {
            return Err(crate::invalid(
                "exponent",
                exponent,
                "must be finite and >= 1",
            ));
        }
        let slots = n.div_ceil(LANES) * LANES;
        let pad = |v: Vec<f64>, fill: f64| {
            let mut v = v;
            v.resize(slots, fill);
            v
        };
        Ok(Self {
            n_balls: n,
            exponent,
            base_cos: pad(base_directions.iter().map(|d| d.0).collect(), 0.0),
            base_sin: pad(base_directions.iter().map(|d| d.1).collect(), 0.0),
            k: pad(vec![0.0; n], 0.0),
            gap_m: pad(vec![0.0; n], 1.0),
            avx2: avx2::Avx2::detect(),
        })
    }

    /// Number of balls N.
    #[must_use]
    pub fn n_balls(&self) -> usize {
        self.n_balls
    }

    /// The contact exponent n.
    #[must_use]
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// Sets (K_j, g_j) of every ball j (0-based) to `f(j)`: load-deflection factor in N/m^n
    /// and gap (clearance plus any extra clearance) in m.
    pub fn set_contacts(&mut self, mut f: impl FnMut(usize) -> (f64, f64)) {
        for j in 0..self.n_balls {
            (self.k[j], self.gap_m[j]) = f(j);
        }
    }

    /// Direction u_j of ball j (0-based) under the rotation (cos ω_c t, sin ω_c t), by angle
    /// addition from the base direction; `None` if j ≥ N.
    #[inline]
    #[must_use]
    pub fn direction(&self, j: usize, rotation: [f64; 2]) -> Option<[f64; 2]> {
        (j < self.n_balls).then(|| rotate(self.base_cos[j], self.base_sin[j], rotation))
    }

    /// Compression δ_j (not clamped) of ball j at (x, y); j < N.
    #[inline(always)]
    fn compression(&self, j: usize, rotation: [f64; 2], x: f64, y: f64) -> ([f64; 2], f64) {
        let u = rotate(self.base_cos[j], self.base_sin[j], rotation);
        (u, (x * u[0] + y * u[1]) - self.gap_m[j])
    }

    /// Contact force Q_j of every ball (0-based) at ring displacement (x, y), N, into
    /// `q[..min(N, q.len())]`.
    pub fn forces(&self, rotation: [f64; 2], x: f64, y: f64, q: &mut [f64]) {
        for (j, qj) in q.iter_mut().enumerate().take(self.n_balls) {
            let (_, d) = self.compression(j, rotation, x, y);
            *qj = if d > 0.0 {
                contact_law(self.k[j], self.exponent, d).0
            } else {
                0.0
            };
        }
    }

    /// Energy stored in the contacts, Σ K_j δ_j^{n+1} / (n+1) (∫ Q dδ; for n = 3/2 this is
    /// (2/5) K δ^{5/2}), J.
    #[must_use]
    pub fn energy(&self, rotation: [f64; 2], x: f64, y: f64) -> f64 {
        let e1 = self.exponent + 1.0;
        (0..self.n_balls)
            .map(|j| self.compression(j, rotation, x, y).1)
            .zip(&self.k)
            .filter(|(d, _)| *d > 0.0)
            .fold(0.0, |e, (d, k)| e + k * d.powf(e1) / e1)
    }

    /// Σ Q_j u_j and, when `TANGENT`, Σ dQ_j/dδ u_j u_jᵀ at ring displacement (x, y) under the
    /// ball-set rotation (cos ω_c t, sin ω_c t). Allocation-free. For n = 3/2 the batched,
    /// branch-free kernel of the module doc (δ clamped at 0, a NaN δ counting as 0); for other
    /// exponents a ball-by-ball sum.
    #[inline(always)]
    #[must_use]
    pub fn resultant<const TANGENT: bool>(&self, rotation: [f64; 2], x: f64, y: f64) -> Resultant {
        let o = if self.exponent == crate::ContactExponent::BALL {
            self.ball_lanes::<TANGENT>(rotation, x, y)
        } else {
            self.ball_by_ball::<TANGENT>(rotation, x, y)
        };
        Resultant {
            force_n: [o[0], o[1]],
            tangent_n_per_m: [o[2], o[3], o[4]],
        }
    }

    /// The general-exponent sums, ball by ball in index order.
    #[inline(always)]
    fn ball_by_ball<const TANGENT: bool>(&self, rotation: [f64; 2], x: f64, y: f64) -> [f64; 5] {
        let mut o = [0.0; 5];
        for j in 0..self.n_balls {
            let ([c, s], d) = self.compression(j, rotation, x, y);
            if d > 0.0 {
                let (q, dq) = contact_law(self.k[j], self.exponent, d);
                o[0] += q * c;
                o[1] += q * s;
                if TANGENT {
                    o[2] += dq * c * c;
                    o[3] += dq * c * s;
                    o[4] += dq * s * s;
                }
            }
        }
        o
    }

    /// The n = 3/2 sums over chunks of [`LANES`] balls (see the module doc for the order).
    #[inline(always)]
    fn ball_lanes<const TANGENT: bool>(&self, rotation: [f64; 2], x: f64, y: f64) -> [f64; 5] {
        let (bc, bs, k, g) = (&self.base_cos, &self.base_sin, &self.k, &self.gap_m);
        if let Some(simd) = self.avx2 {
            return simd.ball_sums::<TANGENT>(bc, bs, k, g, rotation, x, y);
        }
        let n = bc.len() / LANES * LANES;
        if n == 0 {
            return [0.0; 5];
        }
        let (c0, s0) = (Lanes::splat(rotation[0]), Lanes::splat(rotation[1]));
        let (x, y) = (Lanes::splat(x), Lanes::splat(y));
        // Chunk j..j + LANES (a macro, not a closure: closures are not inlined reliably into
        // the callers' vector code).
        macro_rules! terms {
            ($j:expr) => {
                chunk_terms::<TANGENT>(
                    [Lanes::load(bc, $j), Lanes::load(bs, $j)],
                    Lanes::load(k, $j),
                    Lanes::load(g, $j),
                    [c0, s0],
                    x,
                    y,
                )
            };
        }
        // The first chunk starts the accumulators (no add to zero); without the tangent only
        // the two force sums are formed (the other three stay 0).
        let mut acc = terms!(0);
        let sums = if TANGENT { 5 } else { 2 };
        let mut j = LANES;
        while j < n {
            let t = terms!(j);
            for i in 0..sums {
                acc[i] = acc[i].add(t[i]);
            }
            j += LANES;
        }
        acc.map(Lanes::sum)
    }
}

/// [`LANES`] f64 values with the lane-wise IEEE-754 operations of the kernel, each written out
/// lane by lane so that the compiler maps a `Lanes` operation onto one vector instruction.
#[derive(Debug, Clone, Copy)]
struct Lanes([f64; LANES]);

impl Lanes {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; LANES])
    }

    /// Lanes v[j..j + LANES] (j + LANES ≤ v.len()).
    #[inline(always)]
    fn load(v: &[f64], j: usize) -> Self {
        let c = &v[j..j + LANES];
        Self([c[0], c[1], c[2], c[3]])
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.0, o.0);
        Self([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }

    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }

    /// max(v, 0) lane-wise, a NaN giving 0 (the `maxpd` semantics).
    #[inline(always)]
    fn max0(self) -> Self {
        self.zip(Self::splat(0.0), |a, z| if a > z { a } else { z })
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        let a = self.0;
        Self([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }

    /// (l0 + l1) + (l2 + l3).
    #[inline(always)]
    fn sum(self) -> f64 {
        let a = self.0;
        (a[0] + a[1]) + (a[2] + a[3])
    }
}

/// (b_x, b_y) rotated by (cos a, sin a): (b_x c − b_y s, b_y c + b_x s).
#[inline(always)]
fn rotate(bc: f64, bs: f64, [c0, s0]: [f64; 2]) -> [f64; 2] {
    [bc * c0 - bs * s0, bs * c0 + bc * s0]
}

/// The terms [Q u_x, Q u_y, dQ u_x², dQ u_x u_y, dQ u_y²] of one chunk of balls for n = 3/2 (the
/// last three 0 without `TANGENT`), δ clamped at 0 with no branch: the operations of
/// [`rotate`] and [`contact_law`], lane-wise.
#[inline(always)]
fn chunk_terms<const TANGENT: bool>(
    [bc, bs]: [Lanes; 2],
    k: Lanes,
    g: Lanes,
    [c0, s0]: [Lanes; 2],
    x: Lanes,
    y: Lanes,
) -> [Lanes; 5] {
    let c = bc.mul(c0).sub(bs.mul(s0));
    let s = bs.mul(c0).add(bc.mul(s0));
    // max(δ, 0): a NaN δ gives 0, like the Heaviside H(δ) of model.md §3.
    let d = x.mul(c).add(y.mul(s)).sub(g).max0();
    let r = d.sqrt();
    let q = k.mul(d).mul(r);
    if TANGENT {
        let dq = Lanes::splat(1.5).mul(k.mul(r));
        let dqc = dq.mul(c);
        [q.mul(c), q.mul(s), dqc.mul(c), dqc.mul(s), dq.mul(s).mul(s)]
    } else {
        let z = Lanes::splat(0.0);
        [q.mul(c), q.mul(s), z, z, z]
    }
}
