//! The Dormand–Prince 5(4) coefficients as data.
//!
//! Butcher tableau and error weights: Dormand & Prince, "A family of embedded Runge–Kutta
//! formulae", J. Comput. Appl. Math. 6 (1980) 19–26, Table 2 (the RK5(4)7M pair), as printed in
//! Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993,
//! Table II.5.2 and their code DOPRI5 (`CDOPRI`). Dense-output weights: Hairer, Nørsett &
//! Wanner, §II.6, eq. (6.12) and DOPRI5's `D1..D7` (Shampine, Math. Comp. 46 (1986) 135–150).
//!
//! Stage i (1-based, as in the sources) is k_i = f(t + c_i h, y + h Σ_{j<i} a_ij k_j). Row 7 of
//! `A` is the 5th-order solution's weights b (the method is FSAL: k7 = f(t + h, y_{n+1}) is the
//! next step's k1). `E` holds b − b̂, the weights of the error estimate. Zeros (a_72, e_2, d_2)
//! are data like the rest; the stage loops skip them.

/// Nodes c_1..c_7.
pub(crate) const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Row `i` holds a_{i+1, 1..i} (zero-padded).
pub(crate) const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// Error weights e_i = b_i − b̂_i, i = 1..7.
pub(crate) const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Dense-output weights d_i, i = 1..7 (the r5 term of DOPRI5's `CONTD5`).
pub(crate) const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ_j a_ij = c_i (row sums), and the order conditions of the 5th-order weights b (row 7)
    /// up to order 4 (Hairer, Nørsett & Wanner, Table II.2.2), and Σ e_i = 0 (both weight sets
    /// are consistent).
    #[test]
    fn tableau_satisfies_its_order_conditions() {
        for i in 0..7 {
            let s: f64 = A[i].iter().sum();
            assert!((s - C[i]).abs() < 1e-15, "row {i}: {s} vs {}", C[i]);
        }
        let b = A[6];
        let bc = |p: i32| -> f64 { (0..6).map(|i| b[i] * C[i].powi(p)).sum() };
        for p in 0..5 {
            let want = 1.0 / f64::from(p + 1);
            assert!((bc(p) - want).abs() < 1e-14, "Σ b c^{p} = {}", bc(p));
        }
        // Σ b_i a_ij c_j = 1/6 and Σ b_i c_i a_ij c_j = 1/8.
        let bac: f64 = (0..6)
            .map(|i| b[i] * (0..6).map(|j| A[i][j] * C[j]).sum::<f64>())
            .sum();
        assert!((bac - 1.0 / 6.0).abs() < 1e-14, "{bac}");
        let bcac: f64 = (0..6)
            .map(|i| b[i] * C[i] * (0..6).map(|j| A[i][j] * C[j]).sum::<f64>())
            .sum();
        assert!((bcac - 1.0 / 8.0).abs() < 1e-14, "{bcac}");
        let e: f64 = E.iter().sum();
        assert!(e.abs() < 1e-16, "Σ e = {e}");
        // The FSAL row: c_7 = 1 and the last stage is evaluated at y_{n+1}.
        assert_eq!(C[6], 1.0);
        assert_eq!((A[6][1], E[1], D[1]), (0.0, 0.0, 0.0));
    }
}
