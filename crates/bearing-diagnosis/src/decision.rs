//! The decision per fault type: **present**, **absent** or **inconclusive**, with the evidence.
//!
//! The stated test (thresholds in [`DiagnosisOptions`], reasoning in the crate docs):
//! 1. A harmonic `h·f_0` is *testable* when its band is not masked by a known line and holds a
//!    noise floor; it is *detected* when its band's peak has a false-alarm probability
//!    `p_h ≤ line_false_alarm`.
//! 2. Detected harmonics *agree* when their fractional offsets from nominal (the slip) differ by at
//!    most `slip_consistency` plus one bin of each: slip moves every harmonic by the same
//!    fraction. The largest agreeing set G is kept.
//! 3. The fault's false-alarm probability is the probability that noise alone gives |G| such
//!    detections among the T testable harmonics, and the S sidebands that agree with their
//!    carriers among the T_s testable sidebands of G's harmonics (the modulation the physics
//!    gives each fault: ± shaft rate for the inner race, ± cage rate for a ball, which passes
//!    in and out of the load zone; their bins are disjoint from the harmonics', so independent
//!    under noise): `P = C(T, |G|) · Π_{h∈G} p_h · C(T_s, |S|) · Π_{s∈S} p_s`. A sideband
//!    agrees when it is detected within the slip consistency (plus two bins) of its carrier's
//!    measured frequency plus its nominal offset. Sidebands only ever lower P (with none
//!    agreeing the factor is 1), and only once |G| ≥ `min_harmonics`: they strengthen a case
//!    the harmonics make, never make one.
//! 4. **Present** when `|G| ≥ min_harmonics` and `P ≤ fault_false_alarm`, unless the agreeing
//!    lines are explained by a fault already found present (a line within the tolerance of
//!    `h'·f_0'(1+s') + k·f_m'`, |k| ≤ 2K+1, of that fault with its measured slip s', or within
//!    the search band `h'·f_0'(1 ± slip)` of one of its harmonics), in which
//!    case they are discounted and the test is repeated on what remains. Faults are accepted
//!    strongest first.
//! 5. **Absent** when at least `min_harmonics` harmonics are testable and none is detected, the
//!    detection limit is below what any impulse train in the band could give
//!    ([`DetectionLimit::train_fraction`] < 1), and,
//!    for a pre-whitened squared envelope, the raw record's squared envelope spectrum of the same
//!    band does not hold the family's lines as the options would call present there (the
//!    pre-whitening removes a strictly periodic train and discrete lines alike: the record then
//!    cannot rule the fault out, and the verdict is inconclusive, with that reason). A **ball**
//!    is never absent: its defect strikes only while it lies on the ball's rolling track, which
//!    wanders with the spin axis, so a record without its lines does not show a healthy ball;
//!    the verdict is inconclusive, keeps the detection limit, and names the cage-rate modulation
//!    where the cage verdict holds a detected line.
//! 6. The cage is never called present from the envelope: a ball defect carried through the
//!    load zone, and rolling elements of unequal size, modulate at the cage rate too. Its
//!    agreeing lines give an inconclusive verdict that says so.
//! 7. **Inconclusive** otherwise: a detection that no other harmonic confirms, lines explained by
//!    another fault, or too few testable harmonics (masked by a shaft, mains or other fault line,
//!    or a record too short to resolve the band). Never present on a masked line.

use crate::bands::{FaultBand, KnownLine};
use crate::machine::{FaultFamily, FaultKind};
use crate::metrics::BandMetrics;
use crate::options::DiagnosisOptions;
use serde::{Deserialize, Serialize};

/// Verdict of one fault type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The fault's lines are there, agreeing across harmonics, beyond the stated false-alarm level.
    Present,
    /// Its lines are testable and none stands above the noise (never for a ball, see the module
    /// docs, step 5).
    Absent,
    /// The evidence supports neither (see the verdict's reason).
    Inconclusive,
}

impl Status {
    /// `present`, `absent` or `inconclusive`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Present => "present",
            Status::Absent => "absent",
            Status::Inconclusive => "inconclusive",
        }
    }
}

/// Evidence of one line (a harmonic or one of its sidebands).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineEvidence {
    /// Harmonic number.
    pub harmonic: u32,
    /// Sideband order (0: the harmonic).
    pub sideband: i32,
    /// Nominal frequency, Hz.
    pub nominal_hz: f64,
    /// Search band after trimming, Hz.
    pub band_hz: [f64; 2],
    /// The known line that masks it, as a label (`"4×shaft"`), if any.
    pub masked_by: Option<String>,
    /// What its band shows (`None`: too few bins or no noise floor).
    pub metrics: Option<BandMetrics>,
    /// Whether it counts as detected (`p ≤ line_false_alarm`, not masked).
    pub detected: bool,
    /// For a sideband: detected where its carrier's measured line puts it (the carrier's
    /// measured frequency plus the sideband's nominal offset, within the slip consistency of its
    /// frequency plus two bins): evidence of the fault's modulation, counted in the
    /// false-alarm probability when its carrier is in the agreeing set. Always false for a
    /// harmonic itself.
    #[serde(default)]
    pub agrees_with_carrier: bool,
}

impl LineEvidence {
    fn measured_hz(&self) -> Option<f64> {
        self.metrics.and_then(|m| m.peak_hz)
    }
    fn p(&self) -> f64 {
        self.metrics.map_or(1.0, |m| m.false_alarm_probability)
    }
}

/// A harmonic with its sidebands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarmonicEvidence {
    /// The harmonic line itself.
    #[serde(flatten)]
    pub line: LineEvidence,
    /// Whether it belongs to the agreeing set G.
    pub agrees: bool,
    /// Its sidebands ±1..=K; those that agree with it count in the false-alarm probability when
    /// it is in the agreeing set ([`LineEvidence::agrees_with_carrier`]).
    pub sidebands: Vec<LineEvidence>,
}

/// The verdict of one fault type with the numbers behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The fault type.
    pub fault: FaultKind,
    /// present / absent / inconclusive.
    pub status: Status,
    /// Nominal fundamental, Hz.
    pub fundamental_hz: f64,
    /// The fundamental as measured: median of `f_h / h` over the agreeing harmonics.
    pub measured_hz: Option<f64>,
    /// Measured slip `measured / nominal − 1`.
    pub slip: Option<f64>,
    /// Every harmonic's evidence.
    pub harmonics: Vec<HarmonicEvidence>,
    /// Largest SNR among the agreeing harmonics (or all testable ones if none agrees), dB.
    pub snr_db: Option<f64>,
    /// False-alarm probability of the agreeing harmonics together, corrected for the spectra
    /// searched (1 if none; never 0: at least [`MIN_STATED_PROBABILITY`], see
    /// `false_alarm_log10` for the exact size of smaller ones).
    pub false_alarm_probability: f64,
    /// log₁₀ of the false-alarm probability, computed in logs (exact where the probability
    /// itself would underflow).
    #[serde(default)]
    pub false_alarm_log10: f64,
    /// The demodulation band of the envelope spectrum the evidence is read from, Hz.
    #[serde(default)]
    pub band_hz: [f64; 2],
    /// The record that envelope spectrum was taken of (pre-whitened or raw).
    #[serde(default)]
    pub envelope_source: EnvelopeSource,
    /// Envelope spectra searched for this fault (bands × records); the stated probability is
    /// corrected for them (see [`crate::search`]).
    #[serde(default)]
    pub spectra_searched: usize,
    /// For an absent fault, and for a ball without lines (inconclusive): the smallest fault
    /// lines the test would have called (see [`DetectionLimit`]).
    #[serde(default)]
    pub detection_limit: Option<DetectionLimit>,
    /// Detected sidebands over the sidebands testable, of every harmonic.
    pub sidebands_detected: [usize; 2],
    /// Of the agreeing harmonics: the sidebands that agree with their carrier
    /// ([`LineEvidence::agrees_with_carrier`]) over those testable; the agreeing ones are counted in the
    /// false-alarm probability.
    #[serde(default)]
    pub sidebands_agreeing: [usize; 2],
    /// Why, in one sentence.
    pub reason: String,
}

/// The smallest probability a verdict states: smaller ones print as this bound, with their exact
/// size in `false_alarm_log10`.
pub const MIN_STATED_PROBABILITY: f64 = 1e-300;

/// The record an envelope spectrum is taken of.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvelopeSource {
    /// The cepstrum-pre-whitened record: discrete lines and resonances removed, and with them
    /// any strictly periodic fault impulse train (a defect on balls that do not slip).
    #[default]
    Prewhitened,
    /// The record as measured (mean removed): keeps a strictly periodic impulse train, and the
    /// shaft and mains lines (masked as known lines).
    Raw,
    /// The record as measured, its squared envelope spectrum normalised by its spread under
    /// random phases ([`bearing_signal::envelope_coherence`]): keeps a strictly periodic impulse
    /// train, while the beats of the record's unrelated discrete lines, which crowd the raw
    /// squared envelope spectrum, are no more likely there than noise.
    RawCoherence,
}

impl EnvelopeSource {
    /// `prewhitened`, `raw` or `raw envelope coherence` (the reasons' words).
    pub fn name(self) -> &'static str {
        match self {
            EnvelopeSource::Prewhitened => "prewhitened",
            EnvelopeSource::Raw => "raw",
            EnvelopeSource::RawCoherence => "raw envelope coherence",
        }
    }
}

/// What an "absent" verdict could have seen: the level at which two harmonics of the fault,
/// each as large, would have been called present in the band it names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionLimit {
    /// Band of the raw record's squared envelope spectrum the limit is read in, Hz.
    pub band_hz: [f64; 2],
    /// The line amplitude of that squared envelope spectrum, in the record's units squared.
    pub amplitude: f64,
    /// `amplitude` over the record's mean square (dimensionless).
    pub relative_to_mean_square: f64,
    /// The smallest share of the band's envelope power (the mean of its squared envelope, μ) a
    /// fault's impulse train must carry to give such lines: `amplitude / (2μ)`. The squared
    /// envelope of a train is non-negative, so its Fourier coefficients are at most its mean,
    /// and its one-sided line amplitudes at most twice the mean (reached by short impulses),
    /// whatever noise is added (independent noise adds no periodic part); at 1 or above, no
    /// fault in this band could have been called. `None` where the mean is not known (the order
    /// domain).
    #[serde(default)]
    pub train_fraction: Option<f64>,
    /// Per testable harmonic: its number and the amplitude it would need alone.
    pub harmonics: Vec<(u32, f64)>,
    /// The line amplitude (units²) at which each harmonic is called with probability
    /// [`crate::search::DETECTION_PROBABILITY`] in the noise of its band (a line of `amplitude`
    /// is called only about half the time): the k-th smallest of `harmonics_detected`, as
    /// `amplitude` is of `harmonics`. A fault whose `min_harmonics` harmonics reach it would have
    /// been called with at least that probability per harmonic.
    #[serde(default)]
    pub amplitude_detected: f64,
    /// Per testable harmonic: its number and the amplitude at which it is called with
    /// [`crate::search::DETECTION_PROBABILITY`] (Rician law of a line in the band's noise,
    /// [`crate::metrics::marcum_q1`]).
    #[serde(default)]
    pub harmonics_detected: Vec<(u32, f64)>,
}

/// Everything the decision reads.
pub(crate) struct Inputs<'a> {
    pub band_hz: [f64; 2],
    pub source: EnvelopeSource,
    pub families: &'a [FaultFamily],
    pub bands: &'a [FaultBand],
    pub metrics: &'a [Option<BandMetrics>],
    pub options: &'a DiagnosisOptions,
    pub bin_hz: f64,
    pub resolution_hz: f64,
    pub max_hz: f64,
    /// Frequencies in orders of the shaft (the order domain), not Hz.
    pub orders: bool,
}

/// First-pass state of one family in one envelope spectrum.
#[derive(Debug, Clone)]
pub(crate) struct Candidate {
    pub verdict: Verdict,
    pub group: Vec<usize>,
    pub testable: usize,
    /// Bonferroni weight of the spectrum (its share of the false-alarm budget, see
    /// [`crate::search`]); the stated probability is the spectrum's divided by it.
    pub weight: f64,
    /// Whether it is read in the primary spectrum (the kurtogram's band of the default record):
    /// only there, and in the raw record's coherence (in its most impulsive band, where that band
    /// is impulsive), can a fault be called present
    /// (see [`crate::search`]).
    pub primary: bool,
    /// Whether it may call the fault present: the primary spectrum, the raw record's envelope
    /// coherence in an impulsive band, or another band of the search whose agreeing harmonics the
    /// primary spectrum supports ([`Candidate::supported_by`]).
    pub may_call: bool,
    /// For a candidate of another band of the search: the harmonic of the same family that the
    /// primary spectrum detects at the same slip, which lets it call the fault present.
    pub supported_by: Option<u32>,
    /// For the raw record's envelope coherence: the z-score of the raw band's spectral
    /// kurtosis ([`bearing_signal::BandKurtosis`]); it may call a fault present only above
    /// [`crate::search::IMPULSIVE_BAND_Z`].
    pub raw_kurtosis_z: Option<f64>,
    /// The options' `min_harmonics`: the agreeing set's sidebands count in the stated
    /// probability only from this size on (they strengthen a case the harmonics make).
    pub min_harmonics: usize,
}

impl Candidate {
    /// The harmonic by which `primary` (the same family's candidate in the primary spectrum)
    /// supports this one: detected there at its weight (p / weight ≤ `line_false_alarm`), not
    /// masked, at this candidate's measured slip within `slip_consistency` plus two bins of the
    /// primary's line. `None` when it has no measured slip or no such harmonic.
    pub fn support_in(&self, primary: &Candidate, o: &DiagnosisOptions) -> Option<u32> {
        let slip = self.verdict.slip?;
        primary.verdict.harmonics.iter().find_map(|h| {
            let l = &h.line;
            let m = l.metrics?;
            if l.masked_by.is_some()
                || m.false_alarm_probability / primary.weight > o.line_false_alarm
            {
                return None;
            }
            let hf = f64::from(l.harmonic) * primary.verdict.fundamental_hz;
            let bin = (l.band_hz[1] - l.band_hz[0]) / m.bins.max(1) as f64;
            let s = m.peak_hz? / hf - 1.0;
            ((s - slip).abs() <= o.slip_consistency + 2.0 * bin / hf).then_some(l.harmonic)
        })
    }

    /// Whether its agreeing harmonics pass the stated test: at least `min_harmonics` of them,
    /// false-alarm probability at most `fault_false_alarm` (before the cage and band rules).
    pub(crate) fn confirms(&self, o: &DiagnosisOptions) -> bool {
        self.group.len() >= o.min_harmonics as usize
            && self.verdict.false_alarm_probability <= o.fault_false_alarm
    }

    /// The smallest false-alarm probability of a single tested harmonic (1 if none).
    pub fn smallest_line_p(&self) -> f64 {
        smallest_tested_p(&self.verdict.harmonics)
    }
    /// Sets the spectrum's weight and role and restates the probabilities with them.
    pub fn reweighted(mut self, weight: f64, primary: bool) -> Self {
        self.weight = weight;
        self.primary = primary;
        self.may_call = primary;
        summarise(&mut self);
        self
    }
}

/// Each family's evidence in the one spectrum of `inp`, in the families' order (weight 1).
pub(crate) fn evidence_of_spectrum(inp: &Inputs<'_>) -> Vec<Candidate> {
    inp.families.iter().map(|f| evidence(inp, f)).collect()
}

/// Verdicts for every family from one candidate each (in the families' order, each from the
/// spectrum chosen for it): strongest first, lines explained by a fault already accepted
/// discounted. `inp` gives the options, resolution and analysed range (its bands are not read).
pub(crate) fn decide_candidates(inp: &Inputs<'_>, mut cands: Vec<Candidate>) -> Vec<Verdict> {
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&i, &j| {
        cands[i]
            .verdict
            .false_alarm_log10
            .total_cmp(&cands[j].verdict.false_alarm_log10)
    });
    let mut accepted: Vec<(FaultFamily, f64)> = Vec::new();
    for i in order {
        let fam = inp.families[i];
        let c = &mut cands[i];
        let explained = explained_members(inp, c, &accepted);
        if !explained.is_empty() {
            c.group.retain(|g| !explained.contains(g));
            for h in c.verdict.harmonics.iter_mut() {
                h.agrees = c.group.contains(&((h.line.harmonic - 1) as usize));
            }
        }
        finish(inp, c, &explained, &accepted);
        if c.verdict.status == Status::Present {
            accepted.push((fam, c.verdict.slip.unwrap_or(0.0)));
        }
    }
    cands.into_iter().map(|c| c.verdict).collect()
}

fn evidence(inp: &Inputs<'_>, fam: &FaultFamily) -> Candidate {
    let mut harmonics = harmonics_of(inp, fam);
    for h in &mut harmonics {
        mark_agreeing_sidebands(h, inp);
    }
    let testable = harmonics
        .iter()
        .filter(|h| h.line.masked_by.is_none() && h.line.metrics.is_some())
        .count();
    let group = agreeing_set(&harmonics, fam.fundamental_hz, inp);
    let mut verdict = Verdict {
        fault: fam.fault,
        status: Status::Inconclusive,
        fundamental_hz: fam.fundamental_hz,
        measured_hz: None,
        slip: None,
        harmonics,
        snr_db: None,
        false_alarm_probability: 1.0,
        false_alarm_log10: 0.0,
        band_hz: inp.band_hz,
        envelope_source: inp.source,
        spectra_searched: 1,
        detection_limit: None,
        sidebands_detected: [0, 0],
        sidebands_agreeing: [0, 0],
        reason: String::new(),
    };
    for &g in &group {
        verdict.harmonics[g].agrees = true;
    }
    let mut c = Candidate {
        verdict,
        group,
        testable,
        weight: 1.0,
        primary: true,
        may_call: true,
        supported_by: None,
        raw_kurtosis_z: None,
        min_harmonics: inp.options.min_harmonics as usize,
    };
    summarise(&mut c);
    c
}

/// The evidence of fault band `b` of `inp`.
fn line_evidence(inp: &Inputs<'_>, b: usize) -> LineEvidence {
    let band = &inp.bands[b];
    let metrics = inp.metrics[b];
    let masked_by = band.masked_by.map(|l: KnownLine| l.source.label());
    let detected = masked_by.is_none()
        && metrics.is_some_and(|m| {
            m.peak_hz.is_some() && m.false_alarm_probability <= inp.options.line_false_alarm
        });
    LineEvidence {
        harmonic: band.harmonic,
        sideband: band.sideband,
        nominal_hz: band.nominal_hz,
        band_hz: [band.low_hz, band.high_hz],
        masked_by,
        metrics,
        detected,
        agrees_with_carrier: false,
    }
}

/// Each harmonic 1..=H of `fam` with its sidebands, as its fault bands in `inp` show them.
fn harmonics_of(inp: &Inputs<'_>, fam: &FaultFamily) -> Vec<HarmonicEvidence> {
    let mine: Vec<usize> = (0..inp.bands.len())
        .filter(|&b| inp.bands[b].fault == fam.fault)
        .collect();
    (1..=inp.options.harmonics)
        .map(|h| {
            let of_h = |b: &&usize| inp.bands[**b].harmonic == h;
            let carrier = mine
                .iter()
                .filter(of_h)
                .find(|&&b| inp.bands[b].sideband == 0);
            HarmonicEvidence {
                line: carrier
                    .map(|&b| line_evidence(inp, b))
                    .unwrap_or_else(|| empty_line(fam, h)),
                agrees: false,
                sidebands: mine
                    .iter()
                    .filter(of_h)
                    .filter(|&&b| inp.bands[b].sideband != 0)
                    .map(|&b| line_evidence(inp, b))
                    .collect(),
            }
        })
        .collect()
}

/// Marks the sidebands of `h` detected where its measured carrier puts them (see
/// [`LineEvidence::agrees_with_carrier`]).
fn mark_agreeing_sidebands(h: &mut HarmonicEvidence, inp: &Inputs<'_>) {
    let Some(carrier_hz) = h.line.measured_hz().filter(|_| h.line.detected) else {
        return;
    };
    let nominal_carrier = h.line.nominal_hz;
    for sb in &mut h.sidebands {
        let expected = carrier_hz + (sb.nominal_hz - nominal_carrier);
        let tolerance = inp.options.slip_consistency * sb.nominal_hz.abs() + 2.0 * inp.bin_hz;
        sb.agrees_with_carrier = sb.detected
            && sb
                .measured_hz()
                .is_some_and(|f| (f - expected).abs() <= tolerance);
    }
}

fn empty_line(fam: &FaultFamily, h: u32) -> LineEvidence {
    LineEvidence {
        harmonic: h,
        sideband: 0,
        nominal_hz: fam.line_hz(h, 0),
        band_hz: [0.0, 0.0],
        masked_by: Some("above the analysed range".into()),
        metrics: None,
        detected: false,
        agrees_with_carrier: false,
    }
}

/// Indices (harmonic − 1) of the largest set of detected harmonics whose slips agree; ties go
/// to the set with the smaller product of false-alarm probabilities.
fn agreeing_set(harmonics: &[HarmonicEvidence], f0: f64, inp: &Inputs<'_>) -> Vec<usize> {
    let det: Vec<(usize, f64, f64)> = harmonics
        .iter()
        .enumerate()
        .filter(|(_, h)| h.line.detected)
        .filter_map(|(i, h)| {
            let f = h.line.measured_hz()?;
            let hf = f64::from(h.line.harmonic) * f0;
            Some((i, f / hf - 1.0, inp.bin_hz / hf))
        })
        .collect();
    let mut best: (Vec<usize>, f64) = (Vec::new(), 1.0);
    for mask in 1u32..(1u32 << det.len()) {
        let set: Vec<&(usize, f64, f64)> = det
            .iter()
            .enumerate()
            .filter(|(j, _)| mask & (1 << j) != 0)
            .map(|(_, d)| d)
            .collect();
        let agree = set.iter().all(|a| {
            set.iter()
                .all(|b| (a.1 - b.1).abs() <= inp.options.slip_consistency + a.2 + b.2)
        });
        if !agree {
            continue;
        }
        let p: f64 = set.iter().map(|d| harmonics[d.0].line.p()).product();
        if set.len() > best.0.len() || (set.len() == best.0.len() && p < best.1) {
            best = (set.iter().map(|d| d.0).collect(), p);
        }
    }
    best.0
}

/// Fills the measured frequency, slip, SNR, false-alarm probability and sideband counts.
fn summarise(c: &mut Candidate) {
    let v = &mut c.verdict;
    let mut f: Vec<f64> = c
        .group
        .iter()
        .filter_map(|&g| {
            let h = &v.harmonics[g].line;
            Some(h.measured_hz()? / f64::from(h.harmonic))
        })
        .collect();
    f.sort_by(|a, b| a.total_cmp(b));
    v.measured_hz = (!f.is_empty()).then(|| f[f.len() / 2]);
    v.slip = v.measured_hz.map(|m| m / v.fundamental_hz - 1.0);
    let pool: Vec<&HarmonicEvidence> = if c.group.is_empty() {
        v.harmonics
            .iter()
            .filter(|h| h.line.masked_by.is_none())
            .collect()
    } else {
        c.group.iter().map(|&g| &v.harmonics[g]).collect()
    };
    v.snr_db = pool
        .iter()
        .filter_map(|h| h.line.metrics.map(|m| m.snr_db))
        .filter(|s| s.is_finite())
        .reduce(f64::max);
    let m = c.group.len();
    // The sidebands of the agreeing harmonics: the testable ones, and those that agree.
    let group_sidebands = || c.group.iter().flat_map(|&g| &v.harmonics[g].sidebands);
    let sb_testable = group_sidebands()
        .filter(|s| s.masked_by.is_none() && s.metrics.is_some())
        .count();
    // Sidebands strengthen a case the harmonics make, never make one: they count from
    // `min_harmonics` agreeing harmonics on (a lone harmonic with sidebands stays unconfirmed, and
    // its probability does not put it ahead of the faults tested first).
    let sb_agreeing: Vec<f64> = group_sidebands()
        .filter(|s| s.agrees_with_carrier && m >= c.min_harmonics)
        .map(|s| s.p().max(f64::MIN_POSITIVE).log10())
        .collect();
    v.sidebands_agreeing = [sb_agreeing.len(), sb_testable];
    v.false_alarm_log10 = if m == 0 {
        0.0
    } else {
        let log_prod: f64 = c
            .group
            .iter()
            .map(|&g| v.harmonics[g].line.p().max(f64::MIN_POSITIVE).log10())
            .sum();
        let sidebands =
            binomial(sb_testable, sb_agreeing.len()).log10() + sb_agreeing.iter().sum::<f64>();
        (binomial(c.testable, m).log10() + log_prod + sidebands - c.weight.log10()).min(0.0)
    };
    v.false_alarm_probability = 10f64
        .powf(v.false_alarm_log10)
        .clamp(MIN_STATED_PROBABILITY, 1.0);
    let sb = v.harmonics.iter().flat_map(|h| &h.sidebands);
    let testable = sb
        .clone()
        .filter(|s| s.masked_by.is_none() && s.metrics.is_some())
        .count();
    v.sidebands_detected = [sb.filter(|s| s.detected).count(), testable];
}

/// The smallest false-alarm probability over the harmonics tested: a masked harmonic's band is
/// not evidence (its number is the known line that masks it, 1.6e-29 for a mains harmonic on a
/// fault line), so it does not count.
fn smallest_tested_p(harmonics: &[HarmonicEvidence]) -> f64 {
    harmonics
        .iter()
        .filter(|h| h.line.masked_by.is_none())
        .map(|h| h.line.p())
        .fold(1.0, f64::min)
}

/// "m harmonics agree (slip …) in the … envelope of …, false-alarm probability …"; in the
/// order domain the band is the orders analysed, "orders 0.0–51.2 (× shaft speed)".
fn agreement(v: &Verdict, m: usize, orders: bool) -> String {
    let searched = if v.spectra_searched > 1 {
        format!(" ({} spectra searched)", v.spectra_searched)
    } else {
        String::new()
    };
    let band = if orders {
        format!(
            "order envelope spectrum, orders {:.1}–{:.1} (× shaft speed)",
            v.band_hz[0], v.band_hz[1]
        )
    } else {
        format!("envelope of {:.0}–{:.0} Hz", v.band_hz[0], v.band_hz[1])
    };
    let [k, t] = v.sidebands_agreeing;
    let sidebands = if k > 0 {
        format!(" with {k} of their {t} sidebands")
    } else {
        String::new()
    };
    format!(
        "{m} harmonics agree (slip {:+.2} %){sidebands} in the {} {band}, false-alarm \
         probability {}{searched}",
        100.0 * v.slip.unwrap_or(0.0),
        v.envelope_source.name(),
        format_probability(v.false_alarm_log10),
    )
}

/// Why detected harmonics do not make the fault present.
fn unconfirmed(v: &Verdict, m: usize, detected: &[u32], fault_false_alarm: f64) -> String {
    if m >= 2 {
        return format!(
            "{m} harmonics agree but their false-alarm probability {} ({} spectra searched) \
             exceeds {fault_false_alarm:.0e}",
            format_probability(v.false_alarm_log10),
            v.spectra_searched.max(1),
        );
    }
    let list = detected
        .iter()
        .map(|h| h.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if detected.len() == 1 {
        format!(
            "harmonic {list} stands above the noise but no other harmonic confirms it with the \
             same slip"
        )
    } else {
        format!(
            "harmonics {list} stand above the noise but their slips disagree, so no two confirm \
             each other"
        )
    }
}

/// A probability given by its log₁₀, printed as `2.0e-340` (exact below `f64`'s range).
pub fn format_probability(log10: f64) -> String {
    if !log10.is_finite() || log10 >= 0.0 {
        return "1.0e0".into();
    }
    let mut e = log10.floor();
    let mut mantissa = 10f64.powf(log10 - e);
    if mantissa >= 9.95 {
        mantissa /= 10.0;
        e += 1.0;
    }
    format!("{mantissa:.1}e{e}")
}

/// The binomial coefficient C(n, k) as a float.
pub(crate) fn binomial_of(n: usize, k: usize) -> f64 {
    binomial(n, k)
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Members of the agreeing set that a fault already found present explains.
fn explained_members(
    inp: &Inputs<'_>,
    c: &Candidate,
    accepted: &[(FaultFamily, f64)],
) -> Vec<usize> {
    c.group
        .iter()
        .copied()
        .filter(|&g| {
            let Some(f) = c.verdict.harmonics[g].line.measured_hz() else {
                return false;
            };
            accepted
                .iter()
                .any(|(fam, slip)| explains(inp, fam, *slip, f))
        })
        .collect()
}

/// Whether `f_hz` lies on a line `|h·f_0(1+s) + k·f_m|` of `fam` (any harmonic in the analysed
/// range, any integer k,
/// with f_m nominal or scaled by the same slip): a defect on a turning race is struck once per
/// pass and modulated once per revolution, so its envelope holds every such combination,
/// folded at 0 Hz (e.g. BPFO = N·f_r − BPFI for an inner-race defect).
fn explains(inp: &Inputs<'_>, fam: &FaultFamily, slip: f64, f_hz: f64) -> bool {
    if in_harmonic_search_band(inp, fam, f_hz) {
        return true;
    }
    let f0 = fam.fundamental_hz * (1.0 + slip);
    let tol = (inp.options.slip_consistency * f_hz).max(inp.resolution_hz);
    let near = |x: f64| (x.abs() - f_hz).abs() <= tol;
    let h_max = ((inp.max_hz / f0).ceil() as u32).clamp(inp.options.harmonics, 1000);
    let Some(fm) = fam.modulation_hz else {
        return (1..=h_max).any(|h| near(f64::from(h) * f0));
    };
    [fm, fm * (1.0 + slip)].iter().any(|&m| {
        (1..=h_max).any(|h| {
            let c = f64::from(h) * f0;
            // The nearest k on either side of +f and of −f.
            [f_hz, -f_hz].iter().any(|&target| {
                let k = ((target - c) / m).round();
                near(c + k * m)
            })
        })
    })
}

/// Whether `f_hz` lies in the band where a harmonic h·f_0 of `fam` is searched, h·f_0 (1 ± slip)
/// widened by the resolution: a line there could be that harmonic wherever the speed and the
/// slip put it (a speed that wanders by a percent smears h·f_0 over ± a percent), so it is not
/// evidence for a second fault. One line is evidence for one fault: the fault accepted first (the
/// stronger evidence) claims it. This is what separates 2·BPFI from 3·BPFO on the 6205
/// (10.83 f_r against 10.75 f_r, 0.7 % apart).
fn in_harmonic_search_band(inp: &Inputs<'_>, fam: &FaultFamily, f_hz: f64) -> bool {
    let f0 = fam.fundamental_hz;
    if f0.is_nan() || f0 <= 0.0 {
        return false;
    }
    let h_max = ((inp.max_hz / f0).ceil() as u32).clamp(inp.options.harmonics, 1000);
    (1..=h_max).any(|h| {
        let c = f64::from(h) * f0;
        (f_hz - c).abs() <= inp.options.slip * c + inp.resolution_hz
    })
}

/// The final status and reason of a candidate, after the cross-fault discount.
fn finish(
    inp: &Inputs<'_>,
    c: &mut Candidate,
    explained: &[usize],
    accepted: &[(FaultFamily, f64)],
) {
    summarise(c);
    let o = inp.options;
    let confirmed = c.confirms(o);
    let v = &mut c.verdict;
    let m = c.group.len();
    let detected: Vec<u32> = v
        .harmonics
        .iter()
        .filter(|h| h.line.detected)
        .map(|h| h.line.harmonic)
        .collect();
    let by = |fs: &[(FaultFamily, f64)]| {
        fs.iter()
            .map(|(f, _)| f.fault.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if confirmed && v.fault == FaultKind::Cage {
        v.status = Status::Inconclusive;
        v.reason = format!(
            "cage-rate lines stand out ({m} harmonics agree, false-alarm probability {}), but a \
             ball defect carried through the load zone and uneven rolling elements modulate at the \
             same rate, so the envelope alone cannot single out a cage fault",
            format_probability(v.false_alarm_log10)
        );
    } else if confirmed && !c.may_call && v.envelope_source == EnvelopeSource::RawCoherence {
        v.status = Status::Inconclusive;
        v.reason = format!(
            "{}, but that band of the raw record is not impulsive (its spectral kurtosis stands \
             {:.1} standard deviations from a Gaussian's, under {}): a smooth periodic vibration \
             (a healthy bearing's varying compliance, shaft lines) locks the phases of its lines \
             too, and only an impulse train's coherence calls a fault present",
            agreement(v, m, inp.orders),
            c.raw_kurtosis_z.unwrap_or(f64::NAN),
            crate::search::IMPULSIVE_BAND_Z
        );
    } else if confirmed && !c.may_call {
        v.status = Status::Inconclusive;
        let why = match c.supported_by {
            Some(h) => format!(
                ", which shows its harmonic {h} above the noise at the same slip: another band \
                 calls a fault present only with band_support (--band-support)"
            ),
            None => ": the band search never calls a fault present unless the kurtogram's band \
                     shows one of its harmonics at the same slip"
                .into(),
        };
        v.reason = format!(
            "{}, but not in the kurtogram's band{why}",
            agreement(v, m, inp.orders)
        );
    } else if confirmed {
        v.status = Status::Present;
        v.reason = agreement(v, m, inp.orders);
        if let Some(h) = c.supported_by {
            v.reason.push_str(&format!(
                "; the kurtogram's band shows its harmonic {h} above the noise at the same slip"
            ));
        }
    } else if c.testable < o.min_harmonics as usize {
        v.status = Status::Inconclusive;
        v.reason = format!(
            "only {} of {} harmonics can be tested (the others are masked by known lines or \
             unresolved in this record)",
            c.testable, o.harmonics
        );
    } else if !explained.is_empty() {
        v.status = Status::Inconclusive;
        v.reason = format!(
            "its lines coincide with lines of the {} fault found present",
            by(accepted)
        );
    } else if detected.is_empty() {
        v.status = Status::Absent;
        let pmin = smallest_tested_p(&v.harmonics);
        v.reason = format!(
            "no harmonic above the noise ({} tested, smallest false-alarm probability {pmin:.1e})",
            c.testable
        );
    } else {
        v.status = Status::Inconclusive;
        v.reason = unconfirmed(v, m, &detected, o.fault_false_alarm);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A candidate of a 100 Hz family whose harmonics `lines` = (harmonic, measured Hz, p) sit in
    /// bands of 20 bins of 0.5 Hz, with slip `slip` and weight `weight`.
    pub(crate) fn candidate(
        lines: &[(u32, f64, f64)],
        slip: Option<f64>,
        weight: f64,
    ) -> Candidate {
        let harmonics = lines
            .iter()
            .map(|&(h, f, p)| {
                let nominal = 100.0 * f64::from(h);
                HarmonicEvidence {
                    line: LineEvidence {
                        harmonic: h,
                        sideband: 0,
                        nominal_hz: nominal,
                        band_hz: [nominal - 5.0, nominal + 5.0],
                        masked_by: None,
                        metrics: Some(BandMetrics {
                            peak_hz: Some(f),
                            peak_amplitude: 1.0,
                            band_power: 1.0,
                            noise_floor: 0.1,
                            snr_db: 20.0,
                            false_alarm_probability: p,
                            bins: 20,
                            floor_bins: 100,
                        }),
                        detected: p <= 1e-3,
                        agrees_with_carrier: false,
                    },
                    agrees: false,
                    sidebands: Vec::new(),
                }
            })
            .collect();
        Candidate {
            verdict: Verdict {
                fault: FaultKind::OuterRace,
                status: Status::Inconclusive,
                fundamental_hz: 100.0,
                measured_hz: slip.map(|s| 100.0 * (1.0 + s)),
                slip,
                harmonics,
                snr_db: None,
                false_alarm_probability: 1.0,
                false_alarm_log10: 0.0,
                band_hz: [1000.0, 2000.0],
                envelope_source: EnvelopeSource::Prewhitened,
                spectra_searched: 1,
                detection_limit: None,
                sidebands_detected: [0, 0],
                sidebands_agreeing: [0, 0],
                reason: String::new(),
            },
            group: Vec::new(),
            testable: lines.len(),
            weight,
            primary: weight == 0.5,
            may_call: weight == 0.5,
            supported_by: None,
            raw_kurtosis_z: None,
            min_harmonics: 2,
        }
    }

    #[test]
    fn another_band_is_supported_only_by_a_primary_line_at_its_own_slip() {
        let o = DiagnosisOptions::default();
        // The other band's harmonics agree at −1.0 % slip.
        let other = candidate(&[(1, 99.0, 1e-9), (2, 198.0, 1e-8)], Some(-0.01), 0.01);
        // The primary band detects harmonic 1 at −1.0 % (p = 1e-6 at weight 1/2): support.
        let at_slip = candidate(&[(1, 99.0, 1e-6), (2, 201.0, 0.3)], None, 0.5);
        assert_eq!(other.support_in(&at_slip, &o), Some(1));
        // Its line at +1.0 %: 2 % from the other's slip, beyond the consistency (0.25 %) and two
        // bins (1 %): no support.
        let off_slip = candidate(&[(1, 101.0, 1e-6), (2, 201.0, 0.3)], None, 0.5);
        assert_eq!(other.support_in(&off_slip, &o), None);
        // A primary line at the slip but not detected at its weight (p / weight > 1e-3): none.
        let weak = candidate(&[(1, 99.0, 8e-4), (2, 198.0, 0.3)], None, 0.5);
        assert_eq!(other.support_in(&weak, &o), None);
        // A candidate with no measured slip is supported by nothing.
        let none = candidate(&[(1, 99.0, 0.5)], None, 0.01);
        assert_eq!(none.support_in(&at_slip, &o), None);
    }
}
