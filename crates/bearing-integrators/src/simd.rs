//! Run-time CPU feature detection for the vectorised copies of the integration loops.
//!
//! The copies compiled with `target_feature(enable = "avx2")` perform the same IEEE-754
//! operations in the same order as the portable ones (Rust never fuses a multiply and an add
//! into an FMA on its own), so the choice changes the speed, never the bits.

/// Whether this CPU has AVX2 (cached by the standard library after the first call).
#[inline]
pub(crate) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    //! The AVX2 copies of the loops against the portable ones, bit for bit, on nonlinear
    //! problems with a square root in the force (the operations the copies vectorise).
    use crate::{
        DenseDerivative, FirstOrderRecorder, FirstOrderSystem, Newmark, NewmarkSettings,
        OutputGrid, Rk45, Rk45Settings, SecondOrderRecorder, SecondOrderSystem,
    };

    /// A 2-DOF oscillator with a one-sided δ^{3/2} contact along a rotating direction.
    struct Contact;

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

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn avx2_newmark_equals_portable() {
        if !super::avx2_available() {
            return;
        }
        let settings = NewmarkSettings {
            dt: 1e-4,
            ..Default::default()
        };
        let run = |avx2: bool| {
            let mut rec = SecondOrderRecorder::with_capacity(2, 20_001);
            let args = crate::newmark::Args {
                t0: 0.0,
                x0: &[1e-4, -2e-4],
                v0: &[0.01, 0.0],
                t_end: 2.0,
            };
            let (mut t, mut last) = (0.0, vec![0.0; 6]);
            let last = crate::newmark::Last {
                t: &mut t,
                state: &mut last,
            };
            let st = if avx2 {
                // SAFETY: AVX2 was detected above.
                #[allow(unsafe_code)]
                unsafe {
                    crate::newmark::run_small_avx2::<2, _, _>(
                        &settings,
                        &mut Contact,
                        args,
                        &mut rec,
                        last,
                    )
                }
            } else {
                crate::newmark::run_small::<2, _, _>(&settings, &mut Contact, args, &mut rec, last)
            };
            (st.unwrap(), rec)
        };
        let ((sa, ra), (sp, rp)) = (run(true), run(false));
        assert_eq!(sa, sp);
        assert_eq!(ra.len(), 20_001);
        assert_eq!(bits(&ra.a), bits(&rp.a));
        assert_eq!(bits(&ra.x), bits(&rp.x));
        // The public entry point takes one of the two.
        let mut rec = SecondOrderRecorder::default();
        Newmark::new(settings.clone())
            .unwrap()
            .integrate(
                &mut Contact,
                0.0,
                &[1e-4, -2e-4],
                &[0.01, 0.0],
                2.0,
                &mut rec,
            )
            .unwrap();
        assert_eq!(bits(&rec.a), bits(&rp.a));
    }

    #[test]
    fn avx2_rk45_equals_portable() {
        if !super::avx2_available() {
            return;
        }
        for derivative in [DenseDerivative::Evaluate, DenseDerivative::Interpolate] {
            rk45_copies_agree(Rk45Settings {
                rtol: 1e-9,
                atol: 1e-14,
                output: OutputGrid::Uniform {
                    start_s: 0.0,
                    interval_s: 1e-3,
                },
                derivative,
                ..Default::default()
            });
        }
    }

    fn rk45_copies_agree(settings: Rk45Settings) {
        let y0 = [1e-4, -2e-4, 0.01, 0.0];
        let run = |avx2: bool| {
            let mut rec = FirstOrderRecorder::with_capacity(4, 2001);
            let mut scratch = vec![0.0; crate::rk45::NBUF * 4];
            let (mut lt, mut lh) = (0.0, 0.0);
            // A safe function coerces to an `unsafe fn` pointer: one call for both copies.
            type Run = unsafe fn(
                &Rk45Settings,
                &mut [f64],
                usize,
                &mut Contact,
                f64,
                &[f64],
                f64,
                &mut FirstOrderRecorder,
                &mut f64,
                &mut f64,
            ) -> Result<crate::Rk45Stats, crate::IntegrationError>;
            let f: Run = if avx2 {
                crate::rk45::run_avx2::<4, _, _>
            } else {
                crate::rk45::run::<4, _, _>
            };
            // SAFETY: the AVX2 copy is chosen only after AVX2 was detected above.
            #[allow(unsafe_code)]
            let st = unsafe {
                f(
                    &settings,
                    &mut scratch,
                    4,
                    &mut Contact,
                    0.0,
                    &y0,
                    2.0,
                    &mut rec,
                    &mut lt,
                    &mut lh,
                )
            };
            (st.unwrap(), rec)
        };
        let ((sa, ra), (sp, rp)) = (run(true), run(false));
        assert_eq!(sa, sp);
        assert!(sa.accepted > 100, "{sa:?}");
        assert_eq!(bits(&ra.y), bits(&rp.y));
        assert_eq!(bits(&ra.dydt), bits(&rp.dydt));
        let mut rec = FirstOrderRecorder::default();
        Rk45::new(settings.clone())
            .unwrap()
            .integrate(&mut Contact, 0.0, &y0, 2.0, &mut rec)
            .unwrap();
        assert_eq!(bits(&rec.y), bits(&rp.y));
    }
}
