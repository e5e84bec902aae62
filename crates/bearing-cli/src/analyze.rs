//! `bearing analyze`: statistics, envelope spectrum in a given or kurtogram-chosen band, the
//! characteristic lines with amplitudes and peak-to-median ratios, and sideband ratios.

use anyhow::{bail, Context, Result};
use bearing_diagnosis::{
    BandChoice, BandPlan, DiagnosisOptions, FaultFamily, FaultKind, LineSource, Machine,
};
use bearing_signal::{
    same_line, sideband_family_in_spectrum, AmplitudeSpectrum, Band, EnvelopeOptions,
    EnvelopeSpectrum, Estimator, LineEstimate, SpectrumAnalyzer, SpectrumOptions, Window,
};
use serde::Serialize;

use crate::cli::{AnalyzeArgs, EstimatorChoice, Format, PrewhitenChoice};
use crate::io::{self, format_f64};
use crate::output;
use crate::plot::{envelope_svg, Family, LineLike};
use crate::sweep::{context_without, runner_estimator_name as estimator_name};

/// Statistics of the signal (units of the signal).
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    /// Mean.
    pub mean: f64,
    /// Root mean square (mean included).
    pub rms: f64,
    /// Largest absolute value.
    pub peak: f64,
    /// Peak / RMS.
    pub crest_factor: Option<f64>,
    /// Kurtosis (non-excess: 3 for a Gaussian).
    pub kurtosis: Option<f64>,
}

/// The demodulation band and how it was chosen.
#[derive(Debug, Clone, Serialize)]
pub struct BandReport {
    /// Lower edge, Hz.
    pub low_hz: f64,
    /// Upper edge, Hz.
    pub high_hz: f64,
    /// `"--band"`, `"kurtogram"` or `"full band"`.
    pub chosen_by: String,
    /// Kurtogram level of the band (kurtogram only).
    pub kurtogram_level: Option<f64>,
    /// Spectral kurtosis of the band (kurtogram only).
    pub kurtogram_kurtosis: Option<f64>,
    /// Why this band (`bearing_diagnosis::select_band`).
    pub reason: String,
}

/// One characteristic line in the envelope.
#[derive(Debug, Clone, Serialize)]
pub struct LineReport {
    /// Name (BPFO, ...).
    pub name: String,
    /// Nominal (kinematic) frequency, Hz.
    pub nominal_hz: f64,
    /// Frequency of the estimate, Hz (peak search: the interpolated peak).
    pub measured_hz: f64,
    /// Amplitude in the envelope, units of the signal.
    pub amplitude: f64,
    /// Largest envelope-spectrum bin within the search window over the median of the bins in
    /// [0.5 f, 1.5 f].
    pub peak_to_median: Option<f64>,
    /// Whether the nearest other known line lies beyond the resolution limit.
    pub resolved: bool,
    /// The nearest other known line, Hz.
    pub nearest_neighbour_hz: Option<f64>,
    /// The resolution limit applied, Hz.
    pub resolution_limit_hz: f64,
    /// The estimator that produced the amplitude.
    pub estimator: String,
}

/// One sideband family `carrier ± k spacing`, k = 1, 2.
#[derive(Debug, Clone, Serialize)]
pub struct SidebandReport {
    /// `CARRIER±SPACING`.
    pub name: String,
    /// Carrier, Hz.
    pub carrier_hz: f64,
    /// Spacing, Hz.
    pub spacing_hz: f64,
    /// Carrier amplitude.
    pub carrier_amplitude: f64,
    /// A(c − s), A(c − 2s).
    pub lower_amplitudes: [f64; 2],
    /// A(c + s), A(c + 2s).
    pub upper_amplitudes: [f64; 2],
    /// R_L = A(c − 2s) / A(c − s).
    pub r_lower: Option<f64>,
    /// R_U = A(c + 2s) / A(c + s).
    pub r_upper: Option<f64>,
    /// All four sidebands resolved.
    pub resolved: bool,
    /// Lines that failed the resolution guard: (line, neighbour, limit) in Hz.
    pub unresolved: Vec<(f64, f64, f64)>,
    /// The estimator.
    pub estimator: String,
}

/// Everything `bearing analyze` reports.
#[derive(Debug, Clone, Serialize)]
pub struct AnalyzeReport {
    /// The input file.
    pub signal: String,
    /// The column analysed.
    pub column: String,
    /// Number of samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// Resolution of the envelope spectrum (ENBW · fs / n, Hann), Hz.
    pub envelope_resolution_hz: f64,
    /// Statistics of the raw signal.
    pub statistics: StatsReport,
    /// The demodulation band.
    pub band: BandReport,
    /// The characteristic lines.
    pub lines: Vec<LineReport>,
    /// The sideband families.
    pub sidebands: Vec<SidebandReport>,
}

/// A named frequency.
#[derive(Debug, Clone)]
struct Named {
    name: String,
    hz: f64,
}

impl LineLike for Named {
    fn hz(&self) -> f64 {
        self.hz
    }
    fn label(&self) -> String {
        self.name.clone()
    }
}

fn parse_lines(specs: &[String]) -> Result<Vec<Named>> {
    let mut out: Vec<Named> = Vec::new();
    for s in specs {
        // User text is echoed as a short excerpt (a 300-digit number is not printed back).
        let q = crate::output::excerpt(s);
        let (name, hz) = s
            .split_once('=')
            .with_context(|| format!("--lines \"{q}\": expected NAME=HZ"))?;
        let hz: f64 = hz.trim().parse().with_context(|| {
            format!(
                "--lines \"{q}\": \"{}\" is not a number",
                crate::output::excerpt(hz)
            )
        })?;
        if !(hz.is_finite() && hz > 0.0) {
            bail!("--lines \"{q}\": the frequency must be positive");
        }
        let name = name.trim().to_owned();
        if name.is_empty() || out.iter().any(|l| l.name == name) {
            bail!("--lines \"{q}\": names must be non-empty and unique");
        }
        out.push(Named { name, hz });
    }
    Ok(out)
}

fn resolve_freq(s: &str, lines: &[Named]) -> Result<f64> {
    let q = crate::output::excerpt(s);
    if let Some(l) = lines.iter().find(|l| l.name.eq_ignore_ascii_case(s.trim())) {
        return Ok(l.hz);
    }
    let hz: f64 = s.trim().parse().with_context(|| {
        let names: Vec<&str> = lines.iter().map(|l| l.name.as_str()).collect();
        format!(
            "--sidebands: \"{q}\" is neither a line name ({}) nor a number of Hz",
            names.join(", ")
        )
    })?;
    if !(hz.is_finite() && hz > 0.0) {
        bail!("--sidebands: \"{q}\" must be a positive frequency");
    }
    Ok(hz)
}

/// Runs `bearing analyze`.
pub fn run(args: &AnalyzeArgs) -> Result<()> {
    if let Some(p) = &args.plot {
        let mut inputs = vec![args.signal.clone(), io::meta_path(&args.signal)];
        inputs.extend(args.bearing.iter().cloned());
        crate::atomic::refuse_overwriting_inputs(std::slice::from_ref(p), &inputs)?;
    }
    let record = crate::record::read_record(&args.signal, args.column.as_deref(), args.fs, 256)?;
    let (fs, name, x) = (record.fs_hz, record.column, &record.samples);
    if !(args.slip.is_finite() && (0.0..0.5).contains(&args.slip)) {
        bail!(
            "--slip {} must lie in [0, 0.5)",
            bearing_kinematics::Num(args.slip)
        );
    }
    // The lines to look for, the sideband families, and other known lines (cage and shaft
    // harmonics) that enter the resolution guard and the least-squares model.
    let mut machine = None;
    let (lines, families) = if let Some(g) = &args.bearing {
        let (_, geometry) = crate::geometry::load(g)?;
        let speed = args.speed.context("--bearing needs --speed RPM")?;
        let speeds = crate::geometry::speeds(args.rotating, speed)?;
        machine = Some(Machine {
            geometry,
            speed_rpm: speed,
            rotating: args.rotating,
            mains_hz: None,
        });
        let lines: Vec<Named> = crate::geometry::lines(&geometry, &speeds)
            .into_iter()
            .map(|l| Named {
                name: l.name,
                hz: l.hz,
            })
            .collect();
        let mut all = lines.clone();
        let shaft = speeds.relative_hz();
        all.push(Named {
            name: "SHAFT".into(),
            hz: shaft,
        });
        let fam = if args.sidebands.is_empty() {
            vec![
                "BSF1:FTF".to_owned(),
                "BSF2:FTF".into(),
                "BPFI:SHAFT".into(),
            ]
        } else {
            args.sidebands.clone()
        };
        (lines, families_of(&fam, &all)?)
    } else {
        let lines = parse_lines(&args.lines)?;
        let fam = families_of(&args.sidebands, &lines)?;
        (lines, fam)
    };
    for l in &lines {
        if l.hz >= 0.5 * fs {
            bail!(
                "line {} at {} Hz lies above the Nyquist frequency {} Hz",
                l.name,
                l.hz,
                0.5 * fs
            );
        }
    }
    // The statistics of the record as given; then its buffer is pre-processed in place and
    // becomes the work space of the envelope (memory about 4.5x the record, see the README).
    let st = bearing_signal::statistics(x).context("statistics")?;
    let mut xc = record.samples;
    preprocess(args, &mut xc)?;
    let (report, es) = analyze(
        args,
        fs,
        xc,
        &st,
        &name,
        &lines,
        &families,
        machine.as_ref(),
    )?;
    let text = match args.format {
        Format::Table => table_text(&report),
        Format::Ron => output::ron_pretty(&report)?,
        Format::Json => output::json(&report)?,
        Format::Csv => csv_text(&report),
    };
    if let Some(p) = &args.plot {
        let families: Vec<Family<'_>> = report
            .sidebands
            .iter()
            .map(|sb| Family {
                name: &sb.name,
                carrier_hz: sb.carrier_hz,
                spacing_hz: sb.spacing_hz,
            })
            .collect();
        let caption = format!(
            "Envelope spectrum of {} [{}], band {:.0}–{:.0} Hz ({})",
            report.signal,
            report.column,
            report.band.low_hz,
            report.band.high_hz,
            report.band.chosen_by
        );
        let svg = envelope_svg(&es, &lines, &families, caption, args.plot_max)?;
        io::write_atomic(p, svg.as_bytes())?;
    }
    output::emit(&text)
}

fn families_of(specs: &[String], lines: &[Named]) -> Result<Vec<(String, f64, f64)>> {
    specs
        .iter()
        .map(|s| {
            let (c, sp) = s
                .split_once(':')
                .with_context(|| format!("--sidebands {s:?}: expected CARRIER:SPACING"))?;
            Ok((
                format!("{}±{}", c.trim(), sp.trim()),
                resolve_freq(c, lines)?,
                resolve_freq(sp, lines)?,
            ))
        })
        .collect()
}

/// The record demodulated in place: mean removed, pre-whitened when asked
/// (`bearing_diagnosis::preprocess_in_place`).
fn preprocess(args: &AnalyzeArgs, x: &mut [f64]) -> Result<()> {
    let prewhiten = match args.prewhiten {
        PrewhitenChoice::Cepstrum => bearing_diagnosis::Prewhiten::Cepstrum,
        PrewhitenChoice::None => bearing_diagnosis::Prewhiten::None,
    };
    bearing_diagnosis::preprocess_in_place(
        x,
        prewhiten,
        &mut SpectrumAnalyzer::without_plan_cache(),
    )
    .context("pre-processing")
}

/// The families `select_band` sizes its bands by: the bearing's fault families, or for `--lines`
/// each line and each sideband family (only their frequencies matter to the band width).
fn band_families(
    machine: Option<&Machine>,
    lines: &[Named],
    families: &[(String, f64, f64)],
) -> Result<Vec<FaultFamily>> {
    if let Some(m) = machine {
        return Ok(m.fault_families()?.to_vec());
    }
    let fam = |fundamental_hz, modulation_hz| FaultFamily {
        fault: FaultKind::OuterRace,
        fundamental_hz,
        modulation_hz,
    };
    Ok(lines
        .iter()
        .map(|l| fam(l.hz, None))
        .chain(families.iter().map(|(_, c, sp)| fam(*c, Some(*sp))))
        .collect())
}

/// The demodulation band from `bearing_diagnosis::select_band` on the demodulated record: the
/// restricted fast kurtogram by default (as `bearing diagnose`), or `--band`.
fn demodulation_band(
    args: &AnalyzeArgs,
    fs: f64,
    xc: &[f64],
    families: &[FaultFamily],
) -> Result<BandReport> {
    let band = match &args.band {
        None => BandChoice::Kurtogram,
        Some(b) => {
            let b = crate::record::parse_band(b, fs)?;
            BandChoice::Fixed {
                low_hz: b.low_hz,
                high_hz: b.high_hz,
            }
        }
    };
    let options = DiagnosisOptions {
        band,
        ..DiagnosisOptions::default()
    };
    let r =
        bearing_diagnosis::select_band(xc, fs, families, &options).context("demodulation band")?;
    let chosen_by = match &args.band {
        Some(b) if b.trim().eq_ignore_ascii_case("full") => "--band full".to_owned(),
        Some(_) => "--band".to_owned(),
        None => r.chosen_by,
    };
    Ok(BandReport {
        low_hz: r.low_hz,
        high_hz: r.high_hz,
        chosen_by,
        kurtogram_level: r.level,
        kurtogram_kurtosis: r.kurtosis,
        reason: r.reason,
    })
}

/// Known non-target lines up to 1.5 × the highest line analysed: with a bearing, the lines of
/// `bearing_diagnosis::known_lines` that limit a fault band in `bearing_diagnosis::fault_bands`
/// (every shaft harmonic, every harmonic of the fault families and the cage harmonics; not the
/// families' sidebands, which are only there when that fault is); with `--lines`, none.
fn context_lines(
    machine: Option<&Machine>,
    families: &[FaultFamily],
    top_hz: f64,
    fs: f64,
    resolution_hz: f64,
    bin_hz: f64,
) -> Vec<f64> {
    let Some(m) = machine else {
        return Vec::new();
    };
    let d = DiagnosisOptions::default();
    let plan = BandPlan {
        harmonics: d.harmonics,
        sidebands: d.sidebands,
        slip: d.slip,
        resolution_hz,
        bin_hz,
        shaft_hz: m.shaft_hz(),
        mains_hz: m.mains_hz,
    };
    bearing_diagnosis::known_lines(families, &plan, (1.5 * top_hz).min(0.5 * fs))
        .into_iter()
        .filter(|l| !matches!(l.source, LineSource::Fault { sideband, .. } if sideband != 0))
        .map(|l| l.hz)
        .filter(|&f| f > 0.0 && f < 0.5 * fs)
        .collect()
}

#[allow(clippy::too_many_arguments)]
/// The report, and the envelope spectrum it read (for the plot). `xc` (the pre-processed record)
/// is consumed: its buffer is the envelope's work space.
fn analyze(
    args: &AnalyzeArgs,
    fs: f64,
    xc: Vec<f64>,
    st: &bearing_signal::Statistics,
    column: &str,
    lines: &[Named],
    families: &[(String, f64, f64)],
    machine: Option<&Machine>,
) -> Result<(AnalyzeReport, EnvelopeSpectrum)> {
    let n = xc.len();
    let fault_families = band_families(machine, lines, families)?;
    let band = demodulation_band(args, fs, &xc, &fault_families)?;
    let b = Band::new(band.low_hz, band.high_hz)?;
    // The Hilbert envelope (the lines are read in it) and the envelope spectrum from one FFT of
    // the record, in its buffer.
    let (env, es) = SpectrumAnalyzer::without_plan_cache()
        .envelope_and_spectrum_of(xc, fs, &b, &EnvelopeOptions::default())
        .context("envelope spectrum")?;
    let mut analyzer = SpectrumAnalyzer::new();
    // The peak search reads the envelope's amplitude spectrum (Hann, mean removed), computed once
    // for every line and family.
    let env_spectrum = match args.estimator {
        EstimatorChoice::Peak => Some(
            SpectrumAnalyzer::without_plan_cache()
                .amplitude_spectrum_of(
                    env.clone(),
                    fs,
                    &SpectrumOptions {
                        window: Window::Hann,
                        n_fft: None,
                        remove_mean: true,
                    },
                )
                .context("peak search")?,
        ),
        EstimatorChoice::Ls => None,
    };
    let resolution = es.spectrum.resolution_hz();
    let extras = |top_hz: f64, set: &[FaultFamily]| {
        context_lines(
            machine,
            set,
            top_hz,
            fs,
            resolution,
            es.spectrum.axis.bin_width_hz(),
        )
    };
    let set = KnownSet::new(lines, families, |top_hz| extras(top_hz, &fault_families));
    let cx = LineContext {
        estimator: args.estimator,
        env: &env,
        fs,
        set: &set,
        ls_gap: Estimator::LeastSquares.resolution_limit_hz(n, fs),
        slip: args.slip,
        resolution,
        env_spectrum: env_spectrum.as_ref(),
    };
    let estimates = cx.line_estimates(&mut analyzer)?;
    let line_reports = cx.line_reports(lines, &estimates, &es);
    let sidebands = cx.sideband_reports(&mut analyzer, families)?;
    let report = AnalyzeReport {
        signal: args.signal.display().to_string(),
        column: column.to_owned(),
        samples: n,
        sample_rate_hz: fs,
        duration_s: n as f64 / fs,
        envelope_resolution_hz: resolution,
        statistics: StatsReport {
            mean: st.mean,
            rms: st.rms,
            peak: st.peak,
            crest_factor: st.crest_factor,
            kurtosis: st.kurtosis,
        },
        band,
        lines: line_reports,
        sidebands,
    };
    Ok((report, es))
}

/// The search half width and resolution factor of the Hann peak search of half width `hw`
/// (those of `Estimator::hann_peak_search(hw)`).
fn peak_search_of(hw: f64) -> (f64, f64) {
    (hw, Window::Hann.default_resolution_factor())
}

/// The known lines of an analysis. The characteristic lines are read against each other and the
/// cage/shaft harmonics; a sideband family against every known line (also all families'
/// members). A peak search window never reaches past half the distance to the nearest other
/// known line; the least-squares model includes the known lines the record can separate.
struct KnownSet {
    /// The characteristic lines' unique frequencies (f_VC coincides with BPFO or BPFI when one
    /// race is fixed).
    uniq: Vec<f64>,
    /// `uniq` and the context lines (shaft and mains harmonics, the fault families' lines).
    line_set: Vec<f64>,
    /// `line_set` and every sideband family's members `carrier ± k spacing`, |k| ≤ 2.
    known: Vec<f64>,
}

impl KnownSet {
    /// The set of `lines` and `families`; `context(top_hz)` gives the context lines up to the
    /// highest line `top_hz`.
    fn new(
        lines: &[Named],
        families: &[(String, f64, f64)],
        context: impl Fn(f64) -> Vec<f64>,
    ) -> Self {
        let mut uniq: Vec<f64> = Vec::new();
        for l in lines {
            if !uniq.iter().any(|&u| same_line(u, l.hz)) {
                uniq.push(l.hz);
            }
        }
        let top_hz = uniq
            .iter()
            .copied()
            .chain(families.iter().map(|(_, c, sp)| c + 2.0 * sp))
            .fold(0.0, f64::max);
        let mut line_set: Vec<f64> = uniq.clone();
        for f in context(top_hz) {
            if !line_set.iter().any(|&u| same_line(u, f)) {
                line_set.push(f);
            }
        }
        let mut known: Vec<f64> = line_set.clone();
        for (_, c, sp) in families {
            for k in -2i32..=2 {
                let f = c + f64::from(k) * sp;
                if f > 0.0 && !known.iter().any(|&u| same_line(u, f)) {
                    known.push(f);
                }
            }
        }
        Self {
            uniq,
            line_set,
            known,
        }
    }
}

/// What the line and sideband estimates of one analysis share.
struct LineContext<'a> {
    estimator: EstimatorChoice,
    /// The envelope of the demodulation band.
    env: &'a [f64],
    fs: f64,
    set: &'a KnownSet,
    /// Resolution limit of the least-squares fit, Hz.
    ls_gap: f64,
    /// Relative slip of the search windows (`--slip`).
    slip: f64,
    /// Resolution of the envelope spectrum, Hz.
    resolution: f64,
    /// The envelope's amplitude spectrum (Hann, mean removed) the peak search reads; `None` for
    /// the least-squares fit.
    env_spectrum: Option<&'a AmplitudeSpectrum>,
}

impl LineContext<'_> {
    /// Half-width of a peak-search window around `targets`: the slip, at most half the distance
    /// to the nearest other line of `set`, at least half the resolution.
    fn half_width(&self, targets: &[f64], set: &[f64]) -> f64 {
        targets
            .iter()
            .map(|&f| {
                let gap = set
                    .iter()
                    .filter(|&&g| !targets.iter().any(|&h| same_line(h, g)))
                    .map(|&g| (g - f).abs())
                    .fold(f64::INFINITY, f64::min);
                (self.slip * f).min(0.5 * gap)
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.5 * self.resolution)
    }

    /// The estimate of each unique characteristic line (`None`: not estimated).
    fn line_estimates(&self, analyzer: &mut SpectrumAnalyzer) -> Result<Vec<Option<LineEstimate>>> {
        let (env, fs, set) = (self.env, self.fs, self.set);
        Ok(match self.estimator {
            EstimatorChoice::Ls => {
                let fit = analyzer
                    .estimate_lines(
                        env,
                        fs,
                        &set.uniq,
                        &context_without(&set.known, &set.uniq, self.ls_gap),
                        &Estimator::LeastSquares,
                    )
                    .context("least-squares line fit (try --estimator peak)")?;
                set.uniq
                    .iter()
                    .map(|f| {
                        fit.lines
                            .iter()
                            .find(|l| same_line(l.nominal_hz, *f))
                            .cloned()
                    })
                    .collect()
            }
            EstimatorChoice::Peak => {
                let spectrum = self.env_spectrum.context("peak search: no spectrum")?;
                set.uniq
                    .iter()
                    .map(|&f| {
                        let others: Vec<f64> = set
                            .line_set
                            .iter()
                            .copied()
                            .filter(|&o| !same_line(o, f))
                            .collect();
                        let (hw, rf) = peak_search_of(self.half_width(&[f], &set.line_set));
                        bearing_signal::peak_search_lines(spectrum, &[f], &others, hw, rf)
                            .map(|fit| fit.lines.into_iter().next())
                    })
                    .collect::<std::result::Result<Vec<_>, _>>()
                    .context("peak search")?
            }
        })
    }

    /// The report of each characteristic line that has an estimate.
    fn line_reports(
        &self,
        lines: &[Named],
        estimates: &[Option<LineEstimate>],
        es: &EnvelopeSpectrum,
    ) -> Vec<LineReport> {
        let mut line_reports = Vec::with_capacity(lines.len());
        for l in lines {
            let i = self
                .set
                .uniq
                .iter()
                .position(|&u| same_line(u, l.hz))
                .unwrap_or(0);
            let Some(e) = estimates[i].clone() else {
                continue;
            };
            let half = self.half_width(&[l.hz], &self.set.line_set);
            let peak = es
                .spectrum
                .peak_in(l.hz - half, l.hz + half)
                .map(|(_, a)| a);
            let median = es.spectrum.median_in(0.5 * l.hz, 1.5 * l.hz);
            let ptm = match (peak, median) {
                (Some(p), Some(m)) if m > 0.0 => Some(p / m),
                _ => None,
            };
            line_reports.push(LineReport {
                name: l.name.clone(),
                nominal_hz: l.hz,
                measured_hz: e.measured_hz,
                amplitude: e.amplitude,
                peak_to_median: ptm,
                resolved: e.resolved,
                nearest_neighbour_hz: e.nearest_neighbour_hz,
                resolution_limit_hz: e.resolution_limit_hz,
                estimator: estimator_name(&e.estimator),
            });
        }
        line_reports
    }

    /// The report of each sideband family inside (0, Nyquist).
    fn sideband_reports(
        &self,
        analyzer: &mut SpectrumAnalyzer,
        families: &[(String, f64, f64)],
    ) -> Result<Vec<SidebandReport>> {
        let mut sidebands = Vec::new();
        for (fname, carrier, spacing) in families {
            if carrier - 2.0 * spacing <= 0.0 || carrier + 2.0 * spacing >= 0.5 * self.fs {
                tracing::warn!(family = %fname, "sideband family skipped: carrier ± 2 spacing leaves (0, Nyquist)");
                continue;
            }
            sidebands.push(self.sideband_report(analyzer, fname, *carrier, *spacing)?);
        }
        Ok(sidebands)
    }

    /// The report of the family `carrier ± k spacing`, k = 1, 2.
    fn sideband_report(
        &self,
        analyzer: &mut SpectrumAnalyzer,
        fname: &str,
        carrier: f64,
        spacing: f64,
    ) -> Result<SidebandReport> {
        let known = &self.set.known;
        let members: Vec<f64> = (-2i32..=2)
            .map(|k| carrier + f64::from(k) * spacing)
            .collect();
        let context: Vec<f64> = known
            .iter()
            .copied()
            .filter(|&g| !members.iter().any(|&m| same_line(m, g)))
            .collect();
        let fam = match (self.estimator, self.env_spectrum) {
            (EstimatorChoice::Peak, Some(spectrum)) => {
                let (hw, rf) = peak_search_of(self.half_width(&members, known));
                sideband_family_in_spectrum(spectrum, carrier, spacing, 2, &context, hw, rf)
            }
            _ => analyzer.sideband_family(
                self.env,
                self.fs,
                carrier,
                spacing,
                2,
                &context_without(&context, &members, self.ls_gap),
                &Estimator::LeastSquares,
            ),
        };
        let (f, r) = fam
            .and_then(|f| f.ratio().map(|r| (f, r)))
            .with_context(|| format!("sideband family {fname}"))?;
        Ok(SidebandReport {
            name: fname.to_string(),
            carrier_hz: carrier,
            spacing_hz: spacing,
            carrier_amplitude: f.carrier.amplitude,
            lower_amplitudes: r.lower_amplitudes,
            upper_amplitudes: r.upper_amplitudes,
            r_lower: r.lower,
            r_upper: r.upper,
            resolved: r.resolved && f.carrier.resolved,
            unresolved: r
                .unresolved
                .iter()
                .map(|u| (u.line_hz, u.neighbour_hz, u.resolution_limit_hz))
                .collect(),
            estimator: estimator_name(&r.estimator),
        })
    }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "-".into(),
    }
}

fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    format!("{x:.4e}")
}

fn table_text(r: &AnalyzeReport) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "signal {} [{}]: {} samples at {} Hz = {:.3} s\n",
        r.signal, r.column, r.samples, r.sample_rate_hz, r.duration_s
    ));
    let st = &r.statistics;
    s.push_str(&format!(
        "statistics (units of the signal): RMS {}  peak {}  crest {}  kurtosis {}  mean {}\n",
        sig(st.rms),
        sig(st.peak),
        opt(st.crest_factor, 3),
        opt(st.kurtosis, 3),
        sig(st.mean)
    ));
    let b = &r.band;
    s.push_str(&format!(
        "demodulation band {:.1}-{:.1} Hz, chosen by {}",
        b.low_hz, b.high_hz, b.chosen_by
    ));
    if let (Some(l), Some(k)) = (b.kurtogram_level, b.kurtogram_kurtosis) {
        s.push_str(&format!(" (level {l:.2}, spectral kurtosis {k:.2})"));
    }
    s.push_str(&format!(
        "\nenvelope spectrum: Hann window, amplitude-scaled, resolution {:.3} Hz\n\n",
        r.envelope_resolution_hz
    ));
    if !r.lines.is_empty() {
        s.push_str(&lines_table(&r.lines));
    }
    if !r.sidebands.is_empty() {
        s.push('\n');
        s.push_str(&sidebands_table(&r.sidebands));
        s.push_str("R_L = A(c-2s)/A(c-s), R_U = A(c+2s)/A(c+s) (Chen et al. 2022); a NO means a neighbouring known line lies within the resolution: do not trust that number.\n");
    }
    s
}

/// The table of the characteristic lines.
fn lines_table(lines: &[LineReport]) -> String {
    let rows: Vec<Vec<String>> = lines
        .iter()
        .map(|l| {
            vec![
                l.name.clone(),
                format!("{:.3}", l.nominal_hz),
                format!("{:.3}", l.measured_hz),
                sig(l.amplitude),
                opt(l.peak_to_median, 1),
                if l.resolved {
                    "yes".into()
                } else {
                    "NO".into()
                },
                l.estimator.clone(),
            ]
        })
        .collect();
    output::text_table(
        &[
            "line",
            "nominal Hz",
            "found Hz",
            "amplitude",
            "peak/median",
            "resolved",
            "estimator",
        ],
        &rows,
        &[false, true, true, true, true, false, false],
    )
}

/// The table of the sideband families.
fn sidebands_table(sidebands: &[SidebandReport]) -> String {
    let rows: Vec<Vec<String>> = sidebands
        .iter()
        .map(|f| {
            vec![
                f.name.clone(),
                format!("{:.3}", f.carrier_hz),
                format!("{:.3}", f.spacing_hz),
                sig(f.lower_amplitudes[1]),
                sig(f.lower_amplitudes[0]),
                sig(f.carrier_amplitude),
                sig(f.upper_amplitudes[0]),
                sig(f.upper_amplitudes[1]),
                opt(f.r_lower, 3),
                opt(f.r_upper, 3),
                if f.resolved {
                    "yes".into()
                } else {
                    "NO".into()
                },
                f.estimator.clone(),
            ]
        })
        .collect();
    output::text_table(
        &[
            "family",
            "carrier Hz",
            "spacing Hz",
            "A(c-2s)",
            "A(c-s)",
            "A(c)",
            "A(c+s)",
            "A(c+2s)",
            "R_L",
            "R_U",
            "resolved",
            "estimator",
        ],
        &rows,
        &[
            false, true, true, true, true, true, true, true, true, true, false, false,
        ],
    )
}

fn csv_text(r: &AnalyzeReport) -> String {
    let mut s = String::from(
        "kind,name,frequency_hz,measured_hz,value,peak_to_median,resolved,estimator\n",
    );
    let st = &r.statistics;
    for (n, v) in [
        ("rms", Some(st.rms)),
        ("peak", Some(st.peak)),
        ("crest_factor", st.crest_factor),
        ("kurtosis", st.kurtosis),
        ("mean", Some(st.mean)),
    ] {
        s.push_str(&format!(
            "stat,{n},,,{},,,\n",
            format_f64(v.unwrap_or(f64::NAN))
        ));
    }
    s.push_str(&format!(
        "band,{},{},{},,,,\n",
        output::csv_field(&r.band.chosen_by),
        format_f64(r.band.low_hz),
        format_f64(r.band.high_hz)
    ));
    for l in &r.lines {
        s.push_str(&format!(
            "line,{},{},{},{},{},{},{}\n",
            output::csv_field(&l.name),
            format_f64(l.nominal_hz),
            format_f64(l.measured_hz),
            format_f64(l.amplitude),
            format_f64(l.peak_to_median.unwrap_or(f64::NAN)),
            l.resolved,
            output::csv_field(&l.estimator)
        ));
    }
    for f in &r.sidebands {
        for (kind, v) in [("R_L", f.r_lower), ("R_U", f.r_upper)] {
            s.push_str(&format!(
                "{kind},{},{},,{},,{},{}\n",
                output::csv_field(&f.name),
                format_f64(f.carrier_hz),
                format_f64(v.unwrap_or(f64::NAN)),
                f.resolved,
                output::csv_field(&f.estimator)
            ));
        }
    }
    s
}
