//! The AVX2 copy of the loop against the portable one, bit for bit, and the buffer layout.

use super::run::{Fixed, Last, Run};
use super::step::{Bufs, Core};
use super::*;
use crate::test_systems::Contact;
use crate::FirstOrderRecorder;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Runs the 4-state contact problem in the portable (`avx2 = false`) or the AVX2 copy; `None`
/// if the CPU has no AVX2.
fn run_copy(settings: &Rk45Settings, avx2: bool) -> Option<(Rk45Stats, FirstOrderRecorder)> {
    let y0 = [1e-4, -2e-4, 0.01, 0.0];
    let mut rec = FirstOrderRecorder::with_capacity(4, 2001);
    let mut scratch = vec![0.0; Bufs::COUNT * 4];
    let mut last_y = [0.0; 4];
    let mut last = Last { t: 0.0, h: 0.0 };
    let run = Run {
        st: settings,
        n: 4,
        t0: 0.0,
        y0: &y0,
        t_end: 2.0,
        last: &mut last,
        last_y: &mut last_y,
        types: std::marker::PhantomData,
    };
    let stats = crate::simd::run_in(
        avx2,
        Fixed::<4, _, _>(run),
        &mut Contact,
        &mut rec,
        &mut scratch,
    )
    .ok()?;
    Some((stats.unwrap(), rec))
}

#[test]
fn avx2_copy_equals_portable_copy() {
    for derivative in [DenseDerivative::Evaluate, DenseDerivative::Interpolate] {
        let settings = Rk45Settings {
            rtol: 1e-9,
            atol: 1e-14,
            output: OutputGrid::Uniform {
                start_s: 0.0,
                interval_s: 1e-3,
            },
            derivative,
            ..Default::default()
        };
        let (sp, rp) = run_copy(&settings, false).unwrap();
        assert!(sp.accepted > 100, "{sp:?}");
        assert_eq!(rp.len(), 2001);
        if let Some((sa, ra)) = run_copy(&settings, true) {
            assert_eq!(sa, sp);
            assert_eq!(bits(&ra.y), bits(&rp.y));
            assert_eq!(bits(&ra.dydt), bits(&rp.dydt));
        }
        // The public entry point takes one of the two.
        let mut rec = FirstOrderRecorder::default();
        Rk45::new(settings.clone())
            .unwrap()
            .integrate(&mut Contact, 0.0, &[1e-4, -2e-4, 0.01, 0.0], 2.0, &mut rec)
            .unwrap();
        assert_eq!(bits(&rec.y), bits(&rp.y));
    }
}

/// `Bufs::split` hands out `Bufs::COUNT` vectors that do not overlap and cover the scratch.
#[test]
fn the_buffers_tile_the_scratch() {
    let n = 3;
    let mut scratch: Vec<f64> = (0..Bufs::COUNT * n).map(|i| i as f64).collect();
    let b = Bufs::split(&mut scratch, n);
    let mut seen: Vec<f64> = [&b.k[..], &b.b[..], &b.d[..]]
        .into_iter()
        .flatten()
        .chain([&b.y, &b.y1, &b.yt, &b.ys, &b.dys])
        .flat_map(|v| v.iter().copied())
        .collect();
    seen.sort_by(f64::total_cmp);
    let want: Vec<f64> = (0..Bufs::COUNT * n).map(|i| i as f64).collect();
    assert_eq!(seen, want);
}

/// The state the stepper reports is (y, f(t, y)) before and after steps (k1 and k7 trade
/// places at each).
#[test]
fn state_is_y_and_its_derivative() {
    let st = Rk45Settings::default();
    let n = 4;
    let mut scratch = vec![0.0; Bufs::COUNT * n];
    let mut system = Contact;
    let mut b = Bufs::split(&mut scratch, n);
    let mut core = Core::start(
        &st,
        &mut b,
        &mut system,
        0.0,
        &[1e-4, -2e-4, 0.01, 0.0],
        1.0,
    )
    .unwrap();
    for _ in 0..5 {
        let (y, dydt) = core.state(&b);
        let mut f = [0.0; 4];
        system.rhs(core.t, y, &mut f);
        assert_eq!(bits(&f), bits(dydt), "dydt is f(t, y) at t = {}", core.t);
        core.step::<4, _>(&st, &mut b, &mut system).unwrap();
    }
}
