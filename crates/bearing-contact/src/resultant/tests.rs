//! The batched kernel against independent references: a naive ball-by-ball sum (another order,
//! a branch, `powf`), finite differences of the force and of the energy, and the AVX2 path
//! against the portable lanes bit for bit.

use super::*;
use proptest::prelude::*;
use std::f64::consts::TAU;

/// A set of `n` balls at 2π j/n + θ_0 with K_j = 9.39e9 kf[j % ..] and gaps gap[j % ..].
fn ball_set(n: usize, th0: f64, exponent: f64, kf: &[f64], gap: &[f64]) -> BallSet {
    let dirs: Vec<(f64, f64)> = (0..n)
        .map(|j| {
            let (s, c) = (TAU * j as f64 / n as f64 + th0).sin_cos();
            (c, s)
        })
        .collect();
    let mut b = BallSet::new(&dirs, exponent).unwrap();
    b.set_contacts(|j| (9.39e9 * kf[j % kf.len()], gap[j % gap.len()]));
    b
}

/// The five sums ball by ball in index order, with a branch and δ^n by `powf`, and the sums
/// of their magnitudes (for a round-off bound).
fn naive(b: &BallSet, rot: [f64; 2], x: f64, y: f64) -> ([f64; 5], [f64; 5]) {
    let (mut o, mut mag) = ([0.0; 5], [0.0; 5]);
    let n = b.exponent;
    for j in 0..b.n_balls {
        // The same directions (angle addition); what differs is everything after.
        let [c, s] = b.direction(j, rot).unwrap();
        let d = x * c + y * s - b.gap_m[j];
        if d > 0.0 {
            let q = b.k[j] * d.powf(n);
            let dq = n * b.k[j] * d.powf(n - 1.0);
            let t = [q * c, q * s, dq * c * c, dq * c * s, dq * s * s];
            for i in 0..5 {
                o[i] += t[i];
                mag[i] += t[i].abs();
            }
        }
    }
    (o, mag)
}

fn flat(r: Resultant) -> [f64; 5] {
    [
        r.force_n[0],
        r.force_n[1],
        r.tangent_n_per_m[0],
        r.tangent_n_per_m[1],
        r.tangent_n_per_m[2],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Both exponents: the kernel equals the naive sum to a few ulp of the magnitudes; without
    /// the tangent the forces are the same bits and the tangent is zero.
    #[test]
    fn kernel_matches_naive_sum(
        n in 1usize..20, th0 in 0.0f64..6.3, wt in -60.0f64..60.0,
        x in -4e-6f64..4e-6, y in -4e-6f64..4e-6, roller in any::<bool>(),
        kf in proptest::collection::vec(0.5f64..1.2, 1..4),
        gap in proptest::collection::vec(-2e-6f64..2e-6, 1..4),
    ) {
        let e = if roller { crate::ContactExponent::ROLLER } else { crate::ContactExponent::BALL };
        let b = ball_set(n, th0, e, &kf, &gap);
        let (s0, c0) = wt.sin_cos();
        let got = flat(b.resultant::<true>([c0, s0], x, y));
        let (want, mag) = naive(&b, [c0, s0], x, y);
        for i in 0..5 {
            prop_assert!((got[i] - want[i]).abs() <= 1e-13 * mag[i],
                "component {i}: {} vs {}", got[i], want[i]);
        }
        let f = b.resultant::<false>([c0, s0], x, y);
        prop_assert_eq!(f.force_n.map(f64::to_bits), [got[0].to_bits(), got[1].to_bits()]);
        prop_assert_eq!(f.tangent_n_per_m, [0.0; 3]);
    }

    /// The AVX2 path (when the CPU has it) gives the same bits as the portable lanes.
    #[test]
    fn avx2_and_portable_lanes_agree_bit_for_bit(
        n in 1usize..20, th0 in 0.0f64..6.3, wt in -60.0f64..60.0,
        x in -4e-6f64..4e-6, y in -4e-6f64..4e-6,
        kf in proptest::collection::vec(0.5f64..1.2, 1..4),
        gap in proptest::collection::vec(-2e-6f64..2e-6, 1..4),
    ) {
        let b = ball_set(n, th0, crate::ContactExponent::BALL, &kf, &gap);
        let mut portable = b.clone();
        portable.avx2 = None;
        let (s0, c0) = wt.sin_cos();
        let a = flat(b.resultant::<true>([c0, s0], x, y)).map(f64::to_bits);
        let p = flat(portable.resultant::<true>([c0, s0], x, y)).map(f64::to_bits);
        prop_assert_eq!(a, p);
        let a = b.resultant::<false>([c0, s0], x, y).force_n.map(f64::to_bits);
        let p = portable.resultant::<false>([c0, s0], x, y).force_n.map(f64::to_bits);
        prop_assert_eq!(a, p);
    }

    /// The tangent is the central difference of the force, the force that of the energy, and
    /// the per-ball forces sum to the resultant.
    #[test]
    fn tangent_force_energy_are_consistent(
        n in 3usize..13, th0 in 0.0f64..6.3, wt in -60.0f64..60.0,
        x in -4e-6f64..4e-6, y in -4e-6f64..4e-6, roller in any::<bool>(),
    ) {
        let e = if roller { crate::ContactExponent::ROLLER } else { crate::ContactExponent::BALL };
        let b = ball_set(n, th0, e, &[1.0], &[-1e-7]);
        let (s0, c0) = wt.sin_cos();
        let rot = [c0, s0];
        let r = b.resultant::<true>(rot, x, y);
        let h = 1e-11;
        let fx = |x: f64, y: f64| b.resultant::<false>(rot, x, y).force_n;
        let (dxp, dxm, dyp, dym) = (fx(x + h, y), fx(x - h, y), fx(x, y + h), fx(x, y - h));
        let scale = r.tangent_n_per_m.iter().fold(1e3f64, |m, v| m.max(v.abs()));
        let fd = [(dxp[0] - dxm[0]) / (2.0 * h), (dyp[0] - dym[0]) / (2.0 * h), (dyp[1] - dym[1]) / (2.0 * h)];
        for (i, (fd, t)) in fd.iter().zip(r.tangent_n_per_m).enumerate() {
            prop_assert!((fd - t).abs() <= 1e-4 * scale, "tangent {i}: {t} vs FD {fd}");
        }
        let en = |x: f64, y: f64| b.energy(rot, x, y);
        let gx = (en(x + h, y) - en(x - h, y)) / (2.0 * h);
        let gy = (en(x, y + h) - en(x, y - h)) / (2.0 * h);
        let fscale = r.force_n[0].abs().max(r.force_n[1].abs()).max(1e-3);
        prop_assert!((gx - r.force_n[0]).abs() <= 1e-4 * fscale, "dE/dx {gx} vs {}", r.force_n[0]);
        prop_assert!((gy - r.force_n[1]).abs() <= 1e-4 * fscale, "dE/dy {gy} vs {}", r.force_n[1]);
        let mut q = vec![0.0; n];
        b.forces(rot, x, y, &mut q);
        let (mut sx, mut sy) = (0.0, 0.0);
        for (j, qj) in q.iter().enumerate() {
            prop_assert!(*qj >= 0.0);
            let [c, s] = b.direction(j, rot).unwrap();
            sx += qj * c;
            sy += qj * s;
        }
        prop_assert!((sx - r.force_n[0]).abs() <= 1e-12 * (fscale + q.iter().sum::<f64>()));
        prop_assert!((sy - r.force_n[1]).abs() <= 1e-12 * (fscale + q.iter().sum::<f64>()));
    }
}

#[test]
fn one_ball_by_hand_and_invalid_input() {
    // One ball along +x, K = 1e9, gap 1 µm, ring at x = 5 µm: δ = 4 µm, Q = 1e9 (4e-6)^1.5 = 8 N.
    let mut b = BallSet::new(&[(1.0, 0.0)], 1.5).unwrap();
    b.set_contacts(|_| (1e9, 1e-6));
    let r = b.resultant::<true>([1.0, 0.0], 5e-6, 0.0);
    assert!((r.force_n[0] - 8.0).abs() < 1e-12, "{:?}", r);
    assert_eq!(r.force_n[1], 0.0);
    // dQ/dδ = 1.5 K √δ = 3e6 N/m.
    assert!((r.tangent_n_per_m[0] - 3e6).abs() < 1e-6);
    // Rotated by 90°, the ball points along +y and the ring at +x does not touch it.
    let r = b.resultant::<true>([0.0, 1.0], 5e-6, 0.0);
    assert_eq!(r.force_n, [0.0, 0.0]);
    // E = K δ^{5/2} / 2.5 = 1e9 (4e-6)^2.5 / 2.5 = 1.28e-5 J.
    assert!((b.energy([1.0, 0.0], 5e-6, 0.0) - 1.28e-5).abs() < 1e-18);
    assert_eq!(b.direction(1, [1.0, 0.0]), None);
    assert_eq!(BallSet::new(&[], 1.5).unwrap_err().field(), "n_balls");
    assert_eq!(
        BallSet::new(&[(1.0, 0.0)], 0.5).unwrap_err().field(),
        "exponent"
    );
    assert_eq!(
        BallSet::new(&[(1.0, 0.0)], f64::NAN).unwrap_err().field(),
        "exponent"
    );
}
