//! Figs. 6–7: healthy bearing under gravity only — waveform and envelope spectrum.

use crate::analysis::{self, envelope_analysis, golden_spectrum, EnvelopeAnalysis, LSQ_NAME};
use crate::claims::{num, Claim, Verdict};
use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::plot::Figure;
use crate::simulation::Simulation;

/// Healthy bearing.
pub struct Fig06_07;

/// "Only VC lines": every non-VC line below this fraction of A(f_VC).
pub const ONLY_VC_FRACTION: f64 = 0.01;

fn request(cfg: &Config) -> Simulation {
    super::scenarios::healthy(cfg, "healthy")
}

impl Experiment for Fig06_07 {
    fn id(&self) -> &'static str {
        "fig06_07"
    }
    fn title(&self) -> &'static str {
        "Healthy bearing: varying-compliance vibration"
    }
    fn paper_figures(&self) -> &'static str {
        "Figs. 6–7"
    }
    fn paper_shows(&self) -> &'static str {
        "Without a fault and with gravity as the only load, the vertical acceleration is the varying-compliance \
         vibration: its envelope spectrum contains the VC frequency (5.409 f_n) and lines related to it, and \
         nothing at the cage or ball-spin frequencies. The paper uses this to validate the integration."
    }
    fn prefetch(&self, cfg: &Config) -> Vec<Simulation> {
        vec![request(cfg)]
    }
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError> {
        let mut out = ExperimentOutput::default();
        let r = cfg.cache.get(&request(cfg))?;
        let (fb, fc, fvc) = (r.ball_spin_hz, r.cage_hz, r.vc_hz);
        let ea = envelope_analysis(&r.accel_x, r.fs_hz)?;
        out.figures.push(Figure::line(
            "fig06_waveform",
            "Fig. 6 — vertical acceleration ẍ, healthy bearing, gravity only (first 0.05 s)",
            analysis::waveform_chart(&r.accel_x, r.fs_hz, 0.05, "ẍ (m/s²)", "ẍ"),
        ));
        out.figures.push(Figure::line(
            "fig07_envelope",
            "Fig. 7 — envelope spectrum of ẍ, healthy bearing",
            analysis::envelope_chart(
                &ea,
                analysis::PLOT_MAX_HZ,
                analysis::markers(fb, fc, fvc, false),
                "envelope spectrum (Hann)",
            ),
        ));
        push_only_vc_claim(&mut out, &ea, fb, fc, fvc)?;
        push_largest_peak_claim(&mut out, &ea, fvc);
        out.golden
            .spectra
            .push(golden_spectrum("healthy", &ea, fb, fc, fvc)?);
        out.golden.scalar("rms_ax_m_s2", analysis::rms(&r.accel_x));
        Ok(out)
    }
}

/// Claim `fig07.only_vc`: by least squares over the lattice, no line other than f_VC's comes
/// near A(f_VC).
fn push_only_vc_claim(
    out: &mut ExperimentOutput,
    ea: &EnvelopeAnalysis,
    fb: f64,
    fc: f64,
    fvc: f64,
) -> Result<(), ValidationError> {
    // Line amplitudes by least squares over the lattice (VC lines are k·9 f_c, in the lattice).
    let probe = [
        ("f_c", fc),
        ("2f_c", 2.0 * fc),
        ("f_b", fb),
        ("f_b−f_c", fb - fc),
        ("f_b+f_c", fb + fc),
        ("f_b−2f_c", fb - 2.0 * fc),
        ("f_b+2f_c", fb + 2.0 * fc),
        ("2f_b", 2.0 * fb),
    ];
    let mut freqs: Vec<f64> = vec![fvc, 2.0 * fvc];
    freqs.extend(probe.iter().map(|p| p.1));
    let fit = analysis::lattice_fit(ea, fb, fc, &freqs)?;
    let a_vc = fit.lines[0].amplitude;
    let (worst_name, worst) = probe
        .iter()
        .zip(&fit.lines[2..])
        .map(|(p, l)| (p.0, l.amplitude))
        .fold(("", 0.0f64), |acc, x| if x.1 > acc.1 { x } else { acc });
    let frac = worst / a_vc;
    let verdict = if fit.lines.iter().all(|l| l.resolved) {
        Verdict::from_bool(frac < ONLY_VC_FRACTION)
    } else {
        Verdict::NotEvaluated("lines not resolved in this record length".into())
    };
    out.claims.push(Claim::new(
        "fig07.only_vc",
        "Healthy bearing: the envelope spectrum shows f_VC and its related lines only",
        "healthy, gravity only",
        format!("largest of A(f_c, 2f_c, f_b, f_b±f_c, f_b±2f_c, 2f_b) < {ONLY_VC_FRACTION} × A(f_VC)"),
        LSQ_NAME,
        format!(
            "A(f_VC) = {} m/s², A(2f_VC) = {} m/s²; largest other: A({worst_name}) = {} m/s² = {} × A(f_VC)",
            num(a_vc),
            num(fit.lines[1].amplitude),
            num(worst),
            num(frac)
        ),
        verdict,
    ));
    Ok(())
}

/// Claim `fig07.largest_is_vc`: the largest envelope-spectrum peak sits at a multiple of f_VC.
fn push_largest_peak_claim(out: &mut ExperimentOutput, ea: &EnvelopeAnalysis, fvc: f64) {
    // Largest peak of the envelope spectrum (contrast: no model of lines needed).
    if let Some((fpk, apk)) = ea.spectrum.peak_in(5.0, analysis::PLOT_MAX_HZ) {
        let k = (fpk / fvc).round();
        let at_vc = k >= 1.0 && (fpk - k * fvc).abs() <= 2.0 * ea.spectrum.axis.bin_width_hz();
        out.claims.push(Claim::new(
            "fig07.largest_is_vc",
            "Healthy bearing: the dominant envelope line is the VC frequency (or a harmonic)",
            "healthy, gravity only",
            "largest envelope-spectrum peak in 5–1000 Hz within 2 bins of k·f_VC",
            "largest bin of the Hann envelope spectrum",
            format!(
                "peak at {} Hz ({} m/s²); f_VC = {} Hz",
                num(fpk),
                num(apk),
                num(fvc)
            ),
            Verdict::from_bool(at_vc),
        ));
    }
}
