//! Dense linear solves without allocation: closed forms and stack Gaussian elimination for
//! dimensions 1–4, faer's LU with partial pivoting for any dimension.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{MatMut, MatRef, Par};

/// Solves `A x = b` in place for a row-major `n × n` matrix `a` (overwritten) and right-hand side
/// `b` (overwritten with `x`). Returns `false` when `A` is singular or the result is not finite.
pub(crate) trait LinearSolve {
    fn solve(&mut self, n: usize, a: &mut [f64], b: &mut [f64]) -> bool;
}

/// Closed form for n = 1, 2 (Cramer's rule), Gaussian elimination with partial pivoting for
/// n = 3, 4, all on the stack. `N` is the compile-time dimension.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Small<const N: usize>;

impl<const N: usize> LinearSolve for Small<N> {
    #[inline(always)]
    fn solve(&mut self, _n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
        solve_small::<N>(a, b)
    }
}

/// Solves a small system of compile-time dimension `N` (1..=4 expected, any `N` works).
#[inline(always)]
pub(crate) fn solve_small<const N: usize>(a: &mut [f64], b: &mut [f64]) -> bool {
    let (Some(a), Some(b)) = (a.get_mut(..N * N), b.get_mut(..N)) else {
        return false;
    };
    match N {
        1 => {
            let x = b[0] / a[0];
            b[0] = x;
            x.is_finite()
        }
        2 => {
            let det = a[0] * a[3] - a[1] * a[2];
            let inv = 1.0 / det;
            let x0 = (a[3] * b[0] - a[1] * b[1]) * inv;
            let x1 = (a[0] * b[1] - a[2] * b[0]) * inv;
            b[0] = x0;
            b[1] = x1;
            x0.is_finite() && x1.is_finite()
        }
        _ => gauss::<N>(a, b),
    }
}

/// Gaussian elimination with partial pivoting (Golub & Van Loan, Matrix Computations, alg. 3.4.1).
#[inline(always)]
fn gauss<const N: usize>(a: &mut [f64], b: &mut [f64]) -> bool {
    for k in 0..N {
        let mut p = k;
        let mut best = a[k * N + k].abs();
        for i in k + 1..N {
            let v = a[i * N + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return false;
        }
        if p != k {
            for j in 0..N {
                a.swap(k * N + j, p * N + j);
            }
            b.swap(k, p);
        }
        let inv = 1.0 / a[k * N + k];
        for i in k + 1..N {
            let l = a[i * N + k] * inv;
            if l != 0.0 {
                for j in k + 1..N {
                    a[i * N + j] -= l * a[k * N + j];
                }
                b[i] -= l * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = b[k];
        for j in k + 1..N {
            s -= a[k * N + j] * b[j];
        }
        let x = s / a[k * N + k];
        if !x.is_finite() {
            return false;
        }
        b[k] = x;
    }
    true
}

/// faer's LU with partial pivoting; permutation and scratch buffers are allocated once per
/// dimension and reused.
pub(crate) struct Dense {
    n: usize,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl std::fmt::Debug for Dense {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dense")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl Dense {
    pub(crate) fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
        }
    }

    pub(crate) fn dim(&self) -> usize {
        self.n
    }
}

impl LinearSolve for Dense {
    fn solve(&mut self, n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
        if n != self.n || a.len() < n * n || b.len() < n {
            return false;
        }
        // faer stores column-major; a row-major matrix is the transpose, so factor Aᵀ-view
        // directly by viewing the row-major slice as a row-major matrix.
        let mut lu = MatMut::from_row_major_slice_mut(&mut a[..n * n], n, n);
        let stack = MemStack::new(&mut self.mem);
        let (_, perm) = factor::lu_in_place(
            lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        for i in 0..n {
            let d = lu[(i, i)];
            if d == 0.0 || !d.is_finite() {
                return false;
            }
        }
        let lu: MatRef<'_, f64> = lu.as_ref();
        let rhs = MatMut::from_column_major_slice_mut(&mut b[..n], n, 1);
        let stack = MemStack::new(&mut self.mem);
        solve::solve_in_place(lu, lu, perm, rhs, Par::Seq, stack);
        b[..n].iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<const N: usize>(a: &[f64], b: &[f64]) {
        let mut a1 = a.to_vec();
        let mut b1 = b.to_vec();
        assert!(Small::<N>.solve(N, &mut a1, &mut b1));
        let mut a2 = a.to_vec();
        let mut b2 = b.to_vec();
        assert!(Dense::new(N).solve(N, &mut a2, &mut b2));
        for i in 0..N {
            // residual of the small solve
            let r: f64 = (0..N).map(|j| a[i * N + j] * b1[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-12, "residual {r}");
            assert!((b1[i] - b2[i]).abs() < 1e-12 * (1.0 + b2[i].abs()));
        }
    }

    #[test]
    fn small_equals_dense() {
        check::<1>(&[3.0], &[1.5]);
        check::<2>(&[1.0, 2.0, 3.0, 4.0], &[1.0, -1.0]);
        check::<3>(
            &[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.5, 2.0],
            &[1.0, 2.0, 3.0],
        );
        check::<4>(
            &[
                0.0, 1.0, 2.0, 3.0, 4.0, 1.0, 0.5, 0.0, 1.0, 0.0, 3.0, 1.0, 2.0, 2.0, 1.0, 5.0,
            ],
            &[1.0, 0.0, -1.0, 2.0],
        );
    }

    #[test]
    fn singular_detected() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut b = [1.0, 1.0];
        assert!(!Small::<2>.solve(2, &mut a, &mut b));
        let mut a = [1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0];
        let mut b = [1.0, 1.0, 1.0];
        assert!(!Small::<3>.solve(3, &mut a.clone(), &mut b.clone()));
        assert!(!Dense::new(3).solve(3, &mut a, &mut b));
    }
}
