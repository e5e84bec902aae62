//! The window-weighted least-squares fit against the interpolated Hann peak search on the full
//! (4 s after a 0.2 s transient, 1 µs steps) records of the f_ce sweep of Figs. 33–34.
//!
//! Ignored by default: it simulates nine 4.2 s records (several minutes in release on 2 cores).
//! Run it with
//! `cargo test --release -p bearing-validation --test weighted_lsq_full -- --ignored --nocapture`.
//! The fast stand-in of the test suite is `bearing-signal`'s
//! `weighted_fit_reads_the_paper_family_next_to_unmodelled_lines` (same line structure, synthetic).

use bearing_signal::{Estimator, Window};
use bearing_validation::analysis::{
    envelope_analysis, lattice, peak_estimator, sideband_family, EnvelopeAnalysis, Ratios,
    LATTICE_MAX_HZ, LATTICE_MAX_M,
};
use bearing_validation::experiments::fce_sweep::SWEEP_FCE;
use bearing_validation::experiments::load_case::light;
use bearing_validation::{Config, Profile};
use rayon::prelude::*;
use std::path::Path;

/// Half width of the peak search compared with (Hz): two Hann bins of the 4 s record, so the
/// search finds the line's own peak and never its lattice neighbour 1.73 Hz away (the ±2 Hz
/// search of the report's contrast estimator reads that neighbour instead).
const PEAK_HALF_WIDTH_HZ: f64 = 0.5;

type Row = (f64, Ratios, Ratios, Ratios, Ratios, (f64, f64), Ratios);

/// Largest relative difference of R_L and R_U allowed between the weighted fit and the peak search.
const AGREEMENT: f64 = 0.005;

#[test]
#[ignore = "simulates nine 4.2 s records: minutes in release"]
fn weighted_fit_agrees_with_the_peak_search_on_the_full_fce_sweep() {
    let cfg = Config::new(
        Profile::Full,
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."),
    );
    let wls = Estimator::WeightedLeastSquares {
        window: Window::BlackmanHarris,
    };
    let hann = Estimator::WeightedLeastSquares {
        window: Window::Hann,
    };
    let rows: Vec<Row> = SWEEP_FCE
        .par_iter()
        .map(|&f| {
            let r = cfg.cache.get(&light(&cfg, f)).unwrap();
            let ea = envelope_analysis(&r.accel_x, r.fs_hz).unwrap();
            let (fb, fc) = (r.ball_spin_hz, r.cage_hz);
            print_unmodelled(f, &ea, fb, fc);
            let fam = |e: &Estimator| Ratios::of(&sideband_family(&ea, fb, fc, 1, e).unwrap());
            (
                f,
                fam(&Estimator::LeastSquares),
                fam(&wls),
                fam(&Estimator::hann_peak_search(PEAK_HALF_WIDTH_HZ)),
                fam(&hann),
                padded_reference(&ea, fb, fc),
                fam(&peak_estimator()),
            )
        })
        .collect();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let mut worst: f64 = 0.0;
    println!(
        "f_ce N | R_L plain / weighted / peak | R_U plain / weighted / peak | weighted vs peak %"
    );
    for (f, ls, w, pk, h, zp, wide) in &rows {
        let (dl, du) = (rel(w.r_l, pk.r_l), rel(w.r_u, pk.r_u));
        println!(
            "{f:>6} | {:.5} / {:.5} / {:.5} | {:.5} / {:.5} / {:.5} | R_L {:.3} R_U {:.3} (plain {:.3} {:.3})",
            ls.r_l,
            w.r_l,
            pk.r_l,
            ls.r_u,
            w.r_u,
            pk.r_u,
            100.0 * dl,
            100.0 * du,
            100.0 * rel(ls.r_l, pk.r_l),
            100.0 * rel(ls.r_u, pk.r_u),
        );
        println!(
            "       zero-padded Hann reference R_L {:.5} R_U {:.5}: weighted off {:.3} % {:.3} %, \
             plain off {:.3} % {:.3} %, peak ±0.5 Hz off {:.3} % {:.3} %; peak ±2 Hz R_L {:.5} R_U {:.5}",
            zp.0,
            zp.1,
            100.0 * rel(w.r_l, zp.0),
            100.0 * rel(w.r_u, zp.1),
            100.0 * rel(ls.r_l, zp.0),
            100.0 * rel(ls.r_u, zp.1),
            100.0 * rel(pk.r_l, zp.0),
            100.0 * rel(pk.r_u, zp.1),
            wide.r_l,
            wide.r_u,
        );
        println!(
            "       Hann-weighted vs peak %: R_L {:.3} R_U {:.3}",
            100.0 * rel(h.r_l, pk.r_l),
            100.0 * rel(h.r_u, pk.r_u)
        );
        println!(
            "       weighted amplitudes: lower {:?} carrier {:.6e} upper {:?}",
            w.lower, w.carrier, w.upper
        );
        assert!(w.resolved, "f_ce = {f}: weighted fit not resolved");
        worst = worst.max(dl).max(du);
    }
    println!("worst weighted vs peak search: {:.3} %", 100.0 * worst);
    assert!(worst < AGREEMENT, "worst {:.3} %", 100.0 * worst);
}

/// An independent reading: the Hann amplitude spectrum of the decimated envelope zero-padded
/// 32×, its largest value within ±0.3 Hz of each nominal line refined by a parabola through the
/// three bins around it: (R_L, R_U).
fn padded_reference(ea: &EnvelopeAnalysis, fb: f64, fc: f64) -> (f64, f64) {
    let n = ea.envelope.len();
    let spec = bearing_signal::amplitude_spectrum(
        &ea.envelope,
        ea.envelope_fs_hz,
        &bearing_signal::SpectrumOptions {
            window: Window::Hann,
            n_fft: Some(32 * n),
            remove_mean: true,
        },
    )
    .unwrap();
    let a = &spec.amplitude;
    let read = |f: f64| {
        let r = spec.bin_range(f - 0.3, f + 0.3);
        let k = r.max_by(|&i, &j| a[i].total_cmp(&a[j])).unwrap();
        let (y0, y1, y2) = (a[k - 1], a[k], a[k + 1]);
        let d = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
        y1 - 0.25 * (y0 - y2) * d
    };
    (
        read(fb - 2.0 * fc) / read(fb - fc),
        read(fb + 2.0 * fc) / read(fb + fc),
    )
}

/// Prints the envelope-spectrum peaks (local maxima above 1e-3 of the largest line in 5–800 Hz)
/// that lie more than 0.75 Hz from every lattice line: the lines the least-squares model lacks.
fn print_unmodelled(f_ce: f64, ea: &EnvelopeAnalysis, fb: f64, fc: f64) {
    let lat = lattice(fb, fc, LATTICE_MAX_M, LATTICE_MAX_HZ);
    let s = &ea.spectrum;
    let df = s.axis.bin_width_hz();
    let a = &s.amplitude;
    let (k_lo, k_hi) = ((5.0 / df) as usize, (LATTICE_MAX_HZ / df) as usize);
    let top = a[k_lo..k_hi].iter().copied().fold(0.0, f64::max);
    let mut peaks: Vec<(f64, f64)> = (k_lo..k_hi)
        .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] > 1e-3 * top)
        .map(|k| (k as f64 * df, a[k] / top))
        .filter(|(f, _)| lat.iter().all(|g| (g - f).abs() > 0.75))
        .collect();
    peaks.sort_by(|x, y| y.1.total_cmp(&x.1));
    peaks.truncate(8);
    let list: Vec<String> = peaks
        .iter()
        .map(|(f, r)| format!("{f:.2} Hz {r:.1e}"))
        .collect();
    println!("f_ce {f_ce}: f_b {fb:.4} f_c {fc:.4}; unmodelled peaks (rel. to largest): {list:?}");
}
