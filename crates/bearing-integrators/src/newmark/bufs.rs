//! The named vectors and matrices of a Newmark run, each of the system's dimension n (vectors)
//! or n × n row-major (matrices). [`Bufs::new`] is the one constructor: the heap path carves
//! them out of one scratch slice ([`Bufs::split`]), the stack path of the small dimensions
//! hands in local arrays (see `run`).

/// Number of vectors in [`Bufs`].
pub(super) const NVEC: usize = 14;
/// Number of matrices in [`Bufs`].
pub(super) const NMAT: usize = 7;

/// Length of the scratch slice [`Bufs::split`] needs for dimension `n`.
pub(super) fn scratch_len(n: usize) -> usize {
    NVEC * n + NMAT * n * n
}

/// The working vectors and matrices of [`Core`](super::run::Core).
pub(super) struct Bufs<'a> {
    /// Displacement, velocity and acceleration at the current time.
    pub(super) x: &'a mut [f64],
    pub(super) v: &'a mut [f64],
    pub(super) a: &'a mut [f64],
    /// Predictor part x_n + h v_n + h²(½ − β) a_n.
    pub(super) xt: &'a mut [f64],
    /// Predictor part v_n + h (1 − γ) a_n.
    pub(super) vt: &'a mut [f64],
    /// Newton iterate of x_{n+1}.
    pub(super) xi: &'a mut [f64],
    /// Internal and external force.
    pub(super) fint: &'a mut [f64],
    pub(super) fext: &'a mut [f64],
    /// The residual, then (after the solve) the increment of the acceleration.
    pub(super) r: &'a mut [f64],
    /// Perturbed force and perturbed displacement of the finite-difference tangent.
    pub(super) dx: &'a mut [f64],
    pub(super) xp: &'a mut [f64],
    /// The Newton iterate of a_{n+1}.
    pub(super) ai: &'a mut [f64],
    /// Accelerations at the previous two grid points (predictor history).
    pub(super) a1: &'a mut [f64],
    pub(super) a2: &'a mut [f64],
    /// Mass and damping matrices.
    pub(super) m: &'a mut [f64],
    pub(super) c: &'a mut [f64],
    /// M + γ dt C, the linear part of the Newton matrix of a grid step.
    pub(super) klin: &'a mut [f64],
    /// Tangent stiffness of the current evaluation.
    pub(super) kt: &'a mut [f64],
    /// The Newton matrix (factorised in place by the solve).
    pub(super) keff: &'a mut [f64],
    /// Tangent of an earlier force evaluation ([`NewtonMatrix::Lagged`](super::NewtonMatrix),
    /// `Reused`).
    pub(super) kp: &'a mut [f64],
    /// The mass matrix factorised by the solve for the acceleration.
    pub(super) mfac: &'a mut [f64],
}

impl<'a> Bufs<'a> {
    /// From the vectors x, v, a, xt, vt, xi, fint, fext, r, dx, xp, ai, a1, a2 and the matrices
    /// m, c, klin, kt, keff, kp, mfac, in this order.
    #[inline(always)]
    pub(super) fn new(vecs: [&'a mut [f64]; NVEC], mats: [&'a mut [f64]; NMAT]) -> Self {
        let [x, v, a, xt, vt, xi, fint, fext, r, dx, xp, ai, a1, a2] = vecs;
        let [m, c, klin, kt, keff, kp, mfac] = mats;
        Self {
            x,
            v,
            a,
            xt,
            vt,
            xi,
            fint,
            fext,
            r,
            dx,
            xp,
            ai,
            a1,
            a2,
            m,
            c,
            klin,
            kt,
            keff,
            kp,
            mfac,
        }
    }

    /// Carves the buffers out of `data` (at least [`scratch_len`]`(n)` long).
    pub(super) fn split(data: &'a mut [f64], n: usize) -> Self {
        let (vecs, mats) = data.split_at_mut(NVEC * n);
        let mut v = vecs.chunks_exact_mut(n.max(1));
        let mut m = mats.chunks_exact_mut((n * n).max(1));
        Self::new(
            std::array::from_fn(|_| v.next().unwrap_or_default()),
            std::array::from_fn(|_| m.next().unwrap_or_default()),
        )
    }
}
