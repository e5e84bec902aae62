//! The AVX2 copy of the loop against the portable one, bit for bit.

use super::run::{Args, Last, Run, Stack};
use super::*;
use crate::test_systems::Contact;
use crate::SecondOrderRecorder;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs the 2-DOF contact problem in the portable (`avx2 = false`) or the AVX2 copy; `None` if
/// the CPU has no AVX2.
fn run_copy(settings: &NewmarkSettings, avx2: bool) -> Option<(NewmarkStats, SecondOrderRecorder)> {
    let mut rec = SecondOrderRecorder::with_capacity(2, 20_001);
    let (mut t, mut state) = (0.0, vec![0.0; 6]);
    let run = Run {
        settings,
        args: Args {
            t0: 0.0,
            x0: &[1e-4, -2e-4],
            v0: &[0.01, 0.0],
            t_end: 2.0,
        },
        last: Last {
            t: &mut t,
            state: &mut state,
        },
        dense: None,
        types: std::marker::PhantomData,
    };
    let stats =
        crate::simd::run_in(avx2, Stack::<2, _, _>(run), &mut Contact, &mut rec, &mut []).ok()?;
    Some((stats.unwrap(), rec))
}

#[test]
fn avx2_copy_equals_portable_copy() {
    let settings = NewmarkSettings {
        dt: 1e-4,
        ..Default::default()
    };
    let (sp, rp) = run_copy(&settings, false).unwrap();
    assert_eq!(rp.len(), 20_001);
    if let Some((sa, ra)) = run_copy(&settings, true) {
        assert_eq!(sa, sp);
        assert_eq!(bits(&ra.a), bits(&rp.a));
        assert_eq!(bits(&ra.x), bits(&rp.x));
    }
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
