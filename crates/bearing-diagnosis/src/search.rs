//! The band search: each fault family asks its own question of every candidate band.
//!
//! One band chosen by impulsiveness alone (the kurtogram's) is a single point of failure: a
//! fault whose lines stand well above the noise in another band, or only in the record before
//! pre-whitening (an impulse train with no slip is strictly periodic, and cepstrum pre-whitening
//! removes every strictly periodic component), would be missed. So, as the IESFOgram of
//! Mauricio, Smith, Randall, Antoni & Gryllias (MSSP 144 (2020) 106891) and targeted band
//! selection do, every family's test of [`crate::decision`] is run in the squared envelope
//! spectrum of every candidate band — the cells of the fast kurtogram's 1/3-binary tree at
//! levels ≥ 1 that hold neither DC nor Nyquist and are wide enough for the family's lines, the
//! kurtogram's own band first — each read from the pre-whitened record and from the raw one
//! ([`EnvelopeSource`]; the raw record's envelope coherence, opt-in, in one band: the one where
//! the raw record is most impulsive, and it calls a fault present only where that band is
//! impulsive, [`IMPULSIVE_BAND_Z`]). All of them come from two spectra of the record
//! ([`bearing_signal::RecordSpectrum`], the decimated band envelopes of
//! [`bearing_signal::band_envelope`]).
//!
//! **The stated probability stays true.** Searching M spectra and keeping the best multiplies
//! the chance that noise alone passes the test by up to M. The search is a weighted Bonferroni
//! test (Holm, Scand. J. Statist. 6 (1979) 65–70; weights: Benjamini & Hochberg 1997): the
//! kurtogram's band in the default record holds half the false-alarm budget (weight 1/2, it is
//! the best band chosen before looking at the fault lines), the other M − 1 spectra share the
//! other half (weight 1/(2(M − 1)) each), and a spectrum's probability is stated divided by its
//! weight. With one spectrum (a fixed band and no pre-whitening) the weight is 1 and the test is
//! the single-band one. A spectrum other than the kurtogram's is shown as the evidence only when
//! one of its harmonics passes the per-line threshold at its weight (p ≤ `line_false_alarm` ×
//! weight): otherwise the verdict reads the kurtogram's band, as without the search, so "absent"
//! keeps its meaning and healthy records are not made inconclusive by chance lines in the many
//! bands. Another band's evidence may call the fault present only where the kurtogram's band
//! supports it: one of the family's harmonics detected there (at its weight) at the slip the other
//! band's agreeing harmonics give ([`Candidate::support_in`]); the kurtogram's band chose where to
//! look, the other band confirms with the lines the kurtogram's band was too narrow or too noisy to
//! hold. That call is opt-in ([`DiagnosisOptions::band_support`]); by default, and without that
//! support, another band's verdict is inconclusive.

use crate::band_select::{min_bandwidth_hz, BandReport};
use crate::bands::{fault_bands, known_lines, FaultBand, KnownLine};
use crate::decision::{self, Candidate, DetectionLimit, EnvelopeSource, Inputs};
use crate::error::{DiagnosisError, Result};
use crate::machine::{FaultFamily, FaultKind, Machine};
use crate::metrics::{band_false_alarm_of, bin_exceedance, BandMetrics};
use crate::options::DiagnosisOptions;
use bearing_signal::{
    AmplitudeSpectrum, Band, Kurtogram, RecordSpectrum, SpectrumAnalyzer, Window,
};

/// How many null standard deviations the raw band's spectral kurtosis must exceed before the
/// raw record's envelope coherence may call a fault present: Φ⁻¹(1 − 10⁻³), the one-sided
/// normal quantile at the default per-line threshold. The coherence tests phase locking, which
/// an impulse train shows whether or not it slips, but so does any deterministic periodic
/// vibration at a fault's period — a healthy bearing's varying compliance at the ball-pass
/// frequency, shaft harmonics — whose band is not impulsive (a tone's kurtosis is −1); on the
/// simulated healthy records such a comb at BPFO, read at 20 dB, was called an outer-race fault.
pub const IMPULSIVE_BAND_Z: f64 = 3.09;

/// The candidate bands, the primary (kurtogram's or fixed) band first: every kurtogram cell at
/// level ≥ 1 holding neither DC nor Nyquist and at least `min_bw_hz` wide.
pub(crate) fn candidate_bands(
    primary: &BandReport,
    kurtogram: Option<&Kurtogram>,
    min_bw_hz: f64,
) -> Vec<Band> {
    let mut out = vec![primary.band()];
    let Some(kg) = kurtogram else {
        return out;
    };
    for (row, bands) in kg.kurtosis.iter().enumerate() {
        for b in 1..bands.len().saturating_sub(1) {
            let Some(cell) = kg.cell(row, b) else {
                continue;
            };
            if cell.level < 1.0 || cell.bandwidth_hz < min_bw_hz * (1.0 - 1e-9) {
                continue;
            }
            let band = cell.band();
            let same = |o: &Band| {
                (o.low_hz - band.low_hz).abs() < 1e-6 && (o.high_hz - band.high_hz).abs() < 1e-6
            };
            if !out.iter().any(same) {
                out.push(band);
            }
        }
    }
    out
}

/// The narrowest band a family is searched in: its own lines (the cage, never called present,
/// in the bands of the narrowest other family).
fn family_min_bandwidth_hz(
    families: &[FaultFamily],
    fam: &FaultFamily,
    o: &DiagnosisOptions,
) -> f64 {
    let own = |f: &FaultFamily| min_bandwidth_hz(&[*f], o.sidebands, o.min_band_multiple);
    match fam.fault {
        FaultKind::Cage => families
            .iter()
            .filter(|f| f.fault != FaultKind::Cage)
            .map(own)
            .fold(f64::INFINITY, f64::min),
        _ => own(fam),
    }
}

/// One envelope spectrum of the search and what every family shows in it.
pub(crate) struct Searched {
    pub spectrum: AmplitudeSpectrum,
    /// The mean of the squared envelope the spectrum is taken of (units²; NaN where not known:
    /// a spectrum given ready-made, or the dimensionless coherence).
    pub envelope_mean: f64,
    pub known: Vec<KnownLine>,
    pub max_hz: f64,
    pub candidates: Vec<Candidate>,
}

/// What the search leaves: per family the candidate shown, the spectra searched for it, and the
/// primary spectrum (kurtogram band, default record) with its known lines.
pub(crate) struct Outcome {
    pub chosen: Vec<Candidate>,
    pub primary: Searched,
    pub raw_primary: Option<RawPrimary>,
    pub max_hz: f64,
    pub spectra: usize,
}

/// The raw record's primary band: every family's evidence there and the mean of its squared
/// envelope (units²), for the detection limits and the check of an "absent".
pub(crate) struct RawPrimary {
    pub candidates: Vec<Candidate>,
    pub envelope_mean: f64,
}

impl From<Searched> for RawPrimary {
    fn from(s: Searched) -> Self {
        RawPrimary {
            candidates: s.candidates,
            envelope_mean: s.envelope_mean,
        }
    }
}

/// Everything one spectrum's evaluation reads.
pub(crate) struct Chain<'a> {
    pub machine: &'a Machine,
    pub families: &'a [FaultFamily],
    pub options: &'a DiagnosisOptions,
    pub fs_hz: f64,
    /// Whether the spectrum is an order spectrum (frequencies in orders of the shaft): the
    /// reasons then say so.
    pub orders: bool,
}

impl Chain<'_> {
    /// The families' evidence in the squared envelope spectrum of `band` of `record`.
    pub(crate) fn evaluate(
        &self,
        analyzer: &mut SpectrumAnalyzer,
        record: &RecordSpectrum,
        band: Band,
        source: EnvelopeSource,
    ) -> Result<Searched> {
        let (spectrum, mean) = match source {
            EnvelopeSource::RawCoherence => (
                analyzer
                    .band_envelope_coherence(record, &band)
                    .map_err(DiagnosisError::signal("envelope coherence"))?,
                f64::NAN,
            ),
            EnvelopeSource::Prewhitened | EnvelopeSource::Raw => {
                let e = analyzer
                    .band_squared_envelope_spectrum(record, &band, Window::Hann)
                    .map_err(DiagnosisError::signal("envelope spectrum"))?;
                (e.spectrum, e.envelope_mean)
            }
        };
        let mut searched = self.evaluate_spectrum(spectrum, band, source);
        searched.envelope_mean = mean;
        Ok(searched)
    }

    /// The families' evidence in an envelope spectrum of `band`.
    pub(crate) fn evaluate_spectrum(
        &self,
        spectrum: AmplitudeSpectrum,
        band: Band,
        source: EnvelopeSource,
    ) -> Searched {
        let bin_hz = spectrum.axis.bin_width_hz();
        let resolution_hz = spectrum.resolution_hz();
        let plan = crate::band_plan(self.machine, self.options, resolution_hz, bin_hz);
        let max_hz = crate::max_modulation_hz(&band, self.fs_hz);
        let known = known_lines(self.families, &plan, max_hz * 1.5);
        let bands: Vec<FaultBand> = fault_bands(self.families, &plan, &known)
            .into_iter()
            .filter(|b| b.high_hz <= max_hz)
            .collect();
        let metrics = crate::metrics_of_bands(self.families, &bands, &spectrum, &known);
        let candidates = decision::evidence_of_spectrum(&Inputs {
            band_hz: [band.low_hz, band.high_hz],
            source,
            families: self.families,
            bands: &bands,
            metrics: &metrics,
            options: self.options,
            bin_hz,
            resolution_hz,
            max_hz,
            orders: self.orders,
        });
        Searched {
            spectrum,
            envelope_mean: f64::NAN,
            known,
            max_hz,
            candidates,
        }
    }

    /// Runs the search over `bands` (primary first) of each record of `records` (default
    /// first); see the module docs.
    pub(crate) fn search(
        &self,
        records: &[(EnvelopeSource, &RecordSpectrum)],
        bands: &[Band],
    ) -> Result<Outcome> {
        let min_bw: Vec<f64> = self
            .families
            .iter()
            .map(|f| family_min_bandwidth_hz(self.families, f, self.options))
            .collect();
        let spectra = spectra_per_family(&min_bw, records.len(), bands);
        let mut analyzer = SpectrumAnalyzer::new();
        let mut best: Vec<Best> = vec![Best::default(); self.families.len()];
        let (mut primary, mut raw_primary, mut max_hz) = (None, None, 0.0f64);
        for (r, &(source, record)) in records.iter().enumerate() {
            let (own, raw_kurtosis_z) =
                bands_of_record(&mut analyzer, (r, source, record), bands, &min_bw)?;
            for (i, band) in own.iter().enumerate() {
                let is_primary = r == 0 && i == 0;
                if !min_bw.iter().any(|&w| eligible(w, band, i)) {
                    continue;
                }
                let searched = self.evaluate(&mut analyzer, record, *band, source)?;
                max_hz = max_hz.max(searched.max_hz);
                for (f, cand) in searched.candidates.iter().enumerate() {
                    if eligible(min_bw[f], band, i) {
                        let w = weight(is_primary, spectra[f]);
                        let mut cand = cand.clone().reweighted(w, is_primary);
                        cand.raw_kurtosis_z = raw_kurtosis_z;
                        // (Only the raw coherence's one band carries a kurtosis.)
                        cand.may_call |= raw_kurtosis_z.is_some_and(|z| z > IMPULSIVE_BAND_Z);
                        best[f].consider(cand, w, self.options);
                    }
                }
                if is_primary {
                    primary = Some(searched);
                } else if i == 0 && source == EnvelopeSource::Raw {
                    raw_primary = Some(RawPrimary::from(searched));
                }
            }
        }
        let no_band = || no_band_to_search(bands);
        let primary = primary.ok_or_else(no_band)?;
        let mut chosen = Vec::with_capacity(best.len());
        for (b, &m) in best.into_iter().zip(&spectra) {
            let mut c = b.shown(self.options).ok_or_else(no_band)?;
            c.verdict.spectra_searched = m;
            chosen.push(c);
        }
        if records.first().map(|r| r.0) == Some(EnvelopeSource::Raw) {
            raw_primary = Some(RawPrimary {
                candidates: primary.candidates.clone(),
                envelope_mean: primary.envelope_mean,
            });
        }
        Ok(Outcome {
            chosen,
            raw_primary,
            primary,
            max_hz,
            spectra: spectra.iter().copied().max().unwrap_or(1),
        })
    }
}

/// The bands the `r`-th record of a search is read in, and for the raw record's coherence the
/// z-score of its band's kurtosis: the default record (r = 0) in every band; the raw record
/// beside a pre-whitened one in one band — its coherence where it is most impulsive, its plain
/// squared envelope in the primary band.
fn bands_of_record(
    analyzer: &mut SpectrumAnalyzer,
    (r, source, record): (usize, EnvelopeSource, &RecordSpectrum),
    bands: &[Band],
    min_bw: &[f64],
) -> Result<(Vec<Band>, Option<f64>)> {
    Ok(if r == 0 {
        (bands.to_vec(), None)
    } else if source == EnvelopeSource::RawCoherence {
        let (band, k) = most_impulsive_band(analyzer, record, bands, min_bw)?;
        (vec![band], Some(k.z_score()))
    } else {
        (bands[..1.min(bands.len())].to_vec(), None)
    })
}

/// The error of a search with no band to read.
fn no_band_to_search(bands: &[Band]) -> DiagnosisError {
    DiagnosisError::Band {
        low_hz: bands.first().map_or(0.0, |b| b.low_hz),
        high_hz: bands.first().map_or(0.0, |b| b.high_hz),
        reason: "no band to search".into(),
    }
}

/// The band of `bands` (primary first) in which the record of `spectrum` is most impulsive —
/// the largest spectral kurtosis of its complex envelope
/// ([`SpectrumAnalyzer::band_envelope_kurtosis`])
/// among the primary band and the bands wide enough for every family's lines — and that
/// kurtosis. The kurtogram chose the primary band in the pre-whitened record, from which a
/// strictly periodic impulse train has been removed; this is the same choice, by impulsiveness
/// before any fault line is read, in the raw record that still holds it.
fn most_impulsive_band(
    analyzer: &mut SpectrumAnalyzer,
    spectrum: &RecordSpectrum,
    bands: &[Band],
    min_bw: &[f64],
) -> Result<(Band, bearing_signal::BandKurtosis)> {
    let widest_need = min_bw
        .iter()
        .copied()
        .filter(|w| w.is_finite())
        .fold(0.0, f64::max);
    let mut best: Option<(Band, f64)> = None;
    for (i, band) in bands.iter().enumerate() {
        if !eligible(widest_need, band, i) {
            continue;
        }
        let k = analyzer
            .band_envelope_kurtosis(spectrum, band)
            .map_err(DiagnosisError::signal("band kurtosis"))?;
        if best.is_none_or(|(_, b)| k > b) {
            best = Some((*band, k));
        }
    }
    let (band, kurtosis) = best.ok_or_else(|| no_band_to_search(bands))?;
    let null_std = analyzer
        .band_kurtosis_null_std(spectrum, &band)
        .map_err(DiagnosisError::signal("band kurtosis"))?;
    Ok((band, bearing_signal::BandKurtosis { kurtosis, null_std }))
}

/// Whether the `index`-th candidate band is searched for a family whose lines need `min_bw_hz`
/// (the primary band always is).
fn eligible(min_bw_hz: f64, band: &Band, index: usize) -> bool {
    index == 0 || band.bandwidth_hz() >= min_bw_hz * (1.0 - 1e-9)
}

/// The spectra searched per family: its eligible bands of the first record, plus the primary
/// band of each further record. Fixed before any spectrum is read, as the correction needs.
fn spectra_per_family(min_bw: &[f64], records: usize, bands: &[Band]) -> Vec<usize> {
    min_bw
        .iter()
        .map(|&w| {
            let own = (0..bands.len())
                .filter(|&i| eligible(w, &bands[i], i))
                .count();
            own + records.saturating_sub(1)
        })
        .collect()
}

/// The Bonferroni weight of a spectrum among `m` searched (module docs).
pub(crate) fn weight(is_primary: bool, m: usize) -> f64 {
    match (m, is_primary) {
        (0 | 1, _) => 1.0,
        (_, true) => 0.5,
        (m, false) => 0.5 / (m - 1) as f64,
    }
}

/// The best candidates of a family so far: the primary spectrum's, the best other one, and the
/// best other one that calls the fault present and may.
#[derive(Clone, Default)]
struct Best {
    primary: Option<Candidate>,
    other: Option<((f64, f64), Candidate)>,
    caller: Option<((f64, f64), Candidate)>,
}

/// Keeps `cand` in `slot` when its key (stated log₁₀ probability, then weighted single-line
/// probability) is smaller.
fn keep_smaller(slot: &mut Option<((f64, f64), Candidate)>, key: (f64, f64), cand: &Candidate) {
    let better = slot
        .as_ref()
        .is_none_or(|(k, _)| key.0 < k.0 || (key.0 == k.0 && key.1 < k.1));
    if better {
        *slot = Some((key, cand.clone()));
    }
}

impl Best {
    /// Keeps `cand` if it is the primary spectrum's (read first), or better than the best other
    /// one (the smallest stated probability, then the smallest weighted single-line
    /// probability), or the best other one that may call the fault present and does; a
    /// non-primary spectrum only when one of its lines passes the per-line threshold at its
    /// weight. Another band's support by the primary is found here
    /// ([`Candidate::support_in`]); with `band_support` it lets that band call.
    fn consider(&mut self, mut cand: Candidate, w: f64, o: &DiagnosisOptions) {
        if cand.primary {
            self.primary = Some(cand);
            return;
        }
        let line = cand.smallest_line_p() / w;
        if line > o.line_false_alarm {
            return;
        }
        if let Some(primary) = &self.primary {
            cand.supported_by = cand.support_in(primary, o);
            cand.may_call |= cand.supported_by.is_some() && o.band_support;
        }
        let key = (cand.verdict.false_alarm_log10, line);
        if cand.may_call && cand.confirms(o) {
            keep_smaller(&mut self.caller, key, &cand);
        }
        keep_smaller(&mut self.other, key, &cand);
    }

    /// The candidate shown: the primary one when it calls the fault present; else the best
    /// other one that may call it and does; else the best other one if it is stronger evidence
    /// than the primary's; else the primary one.
    fn shown(self, o: &DiagnosisOptions) -> Option<Candidate> {
        let primary = self.primary?;
        if primary.confirms(o) {
            return Some(primary);
        }
        if let Some((_, caller)) = self.caller {
            return Some(caller);
        }
        match self.other {
            Some(((log10, line), other)) => {
                let primary_line = primary.smallest_line_p() / primary.weight;
                let stronger = log10 < primary.verdict.false_alarm_log10
                    || (log10 == primary.verdict.false_alarm_log10 && line < primary_line);
                Some(if stronger { other } else { primary })
            }
            None => Some(primary),
        }
    }
}

/// The detection limit of an absent family from its evidence in the raw record's primary band
/// (see [`DetectionLimit`]): per testable harmonic, the line amplitude at which it alone would
/// reach the probability p* that `min_harmonics` such lines need together
/// (`C(T, k) · p*^k / w = fault_false_alarm`, and p* ≤ `line_false_alarm`); the limit is the
/// k-th smallest of them.
pub(crate) fn detection_limit(
    raw: &Candidate,
    band: Band,
    weight: f64,
    (mean_square, envelope_mean): (f64, f64),
    o: &DiagnosisOptions,
) -> Option<DetectionLimit> {
    let tested: Vec<(u32, BandMetrics)> = raw
        .verdict
        .harmonics
        .iter()
        .filter(|h| h.line.masked_by.is_none())
        .filter_map(|h| Some((h.line.harmonic, h.line.metrics?)))
        .collect();
    let k = o.min_harmonics as usize;
    if tested.len() < k {
        return None;
    }
    let combos = decision::binomial_of(tested.len(), k);
    let p_star =
        ((o.fault_false_alarm * weight / combos).powf(1.0 / k as f64)).min(o.line_false_alarm);
    let mut lines: Vec<(u32, f64, f64)> = tested
        .iter()
        .filter_map(|(h, m)| {
            let threshold = line_amplitude_for(p_star, m)?;
            Some((*h, threshold, detected_amplitude(threshold, m)?))
        })
        .collect();
    if lines.len() < k {
        return None;
    }
    lines.sort_by_key(|l| l.0);
    let harmonics: Vec<(u32, f64)> = lines.iter().map(|l| (l.0, l.1)).collect();
    let harmonics_detected: Vec<(u32, f64)> = lines.iter().map(|l| (l.0, l.2)).collect();
    let kth_smallest = |list: &[(u32, f64)]| {
        let mut amps: Vec<f64> = list.iter().map(|h| h.1).collect();
        amps.sort_by(f64::total_cmp);
        amps.get(k - 1).copied().unwrap_or(f64::NAN)
    };
    let amplitude = kth_smallest(&harmonics);
    Some(DetectionLimit {
        amplitude_detected: kth_smallest(&harmonics_detected),
        harmonics_detected,
        band_hz: [band.low_hz, band.high_hz],
        amplitude,
        relative_to_mean_square: if mean_square > 0.0 {
            amplitude / mean_square
        } else {
            f64::NAN
        },
        train_fraction: (envelope_mean > 0.0).then(|| amplitude / (2.0 * envelope_mean)),
        harmonics,
    })
}

/// The probability with which [`DetectionLimit::amplitude_detected`] is called per harmonic.
pub const DETECTION_PROBABILITY: f64 = 0.9;

/// The line amplitude called with [`DETECTION_PROBABILITY`] where a line of `threshold` reaches
/// the test's level, in a band with `m`'s floor: the bin's power under noise is exponential with
/// median `noise_floor²` (mean `noise_floor²/ln 2`), so a line A in it exceeds the threshold
/// with probability Q₁(A/s, threshold/s), s = noise_floor/√(2 ln 2) the noise's spread per
/// component ([`crate::metrics::marcum_q1`]); solved for A by bisection (Q₁ grows with A).
fn detected_amplitude(threshold: f64, m: &BandMetrics) -> Option<f64> {
    let s = m.noise_floor / (2.0 * std::f64::consts::LN_2).sqrt();
    if !(s > 0.0 && threshold.is_finite()) {
        return None;
    }
    let b = threshold / s;
    let (mut lo, mut hi) = (b, b + 10.0);
    // 40 halvings of the bracket: 10 · 2⁻⁴⁰ ≈ 1e-11 of the noise's spread.
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if crate::metrics::marcum_q1(mid, b) < DETECTION_PROBABILITY {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi * s)
}

/// The peak amplitude at which a band with `m`'s floor and size reaches false-alarm
/// probability `p`: the power ratio c solving `band_false_alarm_of(bin_exceedance(c, L), M/ENBW)
/// = p` (bisection; both sides are monotone in c), times the floor.
fn line_amplitude_for(p: f64, m: &BandMetrics) -> Option<f64> {
    if !(p > 0.0 && p < 1.0) || m.noise_floor <= 0.0 || m.floor_bins == 0 {
        return None;
    }
    let independent = (m.bins as f64 / 1.5).max(1.0);
    let at = |c: f64| band_false_alarm_of(bin_exceedance(c, m.floor_bins), independent);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while at(hi) > p {
        hi *= 2.0;
        if hi > 1e12 {
            return None;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if at(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(m.noise_floor * hi.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::tests::candidate;

    /// `c` as if its agreeing set were its first two harmonics with stated probability `p`.
    fn agreeing(mut c: Candidate, p: f64) -> Candidate {
        c.group = vec![0, 1];
        c.verdict.false_alarm_probability = p;
        c.verdict.false_alarm_log10 = p.log10();
        c
    }

    /// The primary band detects harmonic 1 at −1 % (no agreeing set); another band's two
    /// harmonics agree at −1 % (P = 1e-12), a third band's at +1 % more strongly (P = 1e-20).
    fn best(o: &DiagnosisOptions) -> Option<Candidate> {
        let primary = candidate(&[(1, 99.0, 1e-6), (2, 201.0, 0.3)], None, 0.5);
        let mut primary = primary.reweighted(0.5, true);
        primary.group.clear();
        let supported = agreeing(
            candidate(&[(1, 99.0, 1e-14), (2, 198.0, 1e-14)], Some(-0.01), 0.01),
            1e-12,
        );
        let unsupported = agreeing(
            candidate(&[(1, 101.0, 1e-22), (2, 202.0, 1e-22)], Some(0.01), 0.01),
            1e-20,
        );
        let mut b = Best::default();
        b.consider(primary, 0.5, o);
        b.consider(supported, 0.01, o);
        b.consider(unsupported, 0.01, o);
        b.shown(o)
    }

    /// By default another band is evidence only: the strongest is shown and cannot call; with
    /// `band_support` the supported band calls, even where an unsupported one is stronger.
    #[test]
    fn another_band_calls_only_with_band_support_and_support() {
        let o = DiagnosisOptions::default();
        let shown = best(&o).unwrap();
        assert!(!shown.may_call);
        assert_eq!(shown.verdict.slip, Some(0.01));
        let with = DiagnosisOptions {
            band_support: true,
            ..o
        };
        let shown = best(&with).unwrap();
        assert!(shown.may_call);
        assert_eq!(shown.supported_by, Some(1));
        assert_eq!(shown.verdict.slip, Some(-0.01));
    }
}
