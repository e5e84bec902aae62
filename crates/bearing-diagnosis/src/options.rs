//! Options of a diagnosis, with the defaults and the reasoning behind each.

use crate::error::{check_positive, check_range, DiagnosisError, Result};
use serde::{Deserialize, Serialize};

/// Pre-processing before demodulation (the mean is always removed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prewhiten {
    /// Cepstrum pre-whitening ([`bearing_signal::prewhiten`]): removes discrete shaft and gear lines
    /// and the transmission path's resonances before demodulation (the default).
    Cepstrum,
    /// None: the record as measured.
    None,
}

/// How the demodulation band is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BandChoice {
    /// The band of largest spectral kurtosis (Antoni's fast kurtogram) among the bands wide enough
    /// for the fault families and away from DC and Nyquist (see [`crate::select_band`]).
    Kurtogram,
    /// A fixed band `[low_hz, high_hz]`.
    Fixed {
        /// Lower edge, Hz.
        low_hz: f64,
        /// Upper edge, Hz.
        high_hz: f64,
    },
}

/// Envelope spectrum kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvelopeKind {
    /// Squared envelope spectrum (Antoni 2007; Randall & Antoni 2011), the default.
    Squared,
    /// Envelope |z| spectrum.
    Plain,
}

/// Options of [`crate::diagnose`]. `Default` gives the documented choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiagnosisOptions {
    /// Pre-processing; default [`Prewhiten::Cepstrum`].
    pub prewhiten: Prewhiten,
    /// Demodulation band; default [`BandChoice::Kurtogram`].
    pub band: BandChoice,
    /// Envelope kind; default [`EnvelopeKind::Squared`].
    pub envelope: EnvelopeKind,
    /// Harmonics 1..=H of each fault frequency searched; default 3.
    pub harmonics: u32,
    /// Sideband orders 1..=K at the modulating rate around each harmonic; default 2.
    pub sidebands: u32,
    /// Slip allowance: each fault band spans ± this fraction of the harmonic's nominal frequency
    /// (rolling elements slip; the stated speed may be off); default 0.02.
    pub slip: f64,
    /// Slip consistency: two harmonics agree when their measured fractional offsets from nominal
    /// differ by at most this plus their frequency uncertainty (one bin each); default 0.0025.
    pub slip_consistency: f64,
    /// A kurtogram band must be at least this multiple of (highest fundamental + its largest
    /// sideband offset) wide; default 3.
    pub min_band_multiple: f64,
    /// Deepest kurtogram level considered; default 6 (the level is also limited by the record
    /// length and by the minimum band width).
    pub kurtogram_max_level: usize,
    /// A harmonic counts as detected when the probability that noise alone gives a peak as large
    /// in its band is at most this; default 1e-3.
    pub line_false_alarm: f64,
    /// A fault is present when the false-alarm probability of its consistent harmonics together
    /// is at most this; default 1e-4.
    pub fault_false_alarm: f64,
    /// Harmonics that must agree for a fault to be present; default 2.
    pub min_harmonics: u32,
    /// Search each family's lines in every candidate band of the kurtogram's tree besides the
    /// kurtogram's own band (see [`crate::search`]); default **true**. Another band's evidence
    /// is shown where it is stronger and turns an "absent" into an inconclusive verdict (the
    /// record shows the family's lines, in a band the kurtogram did not choose), but calls no
    /// fault present unless [`Self::band_support`] allows it. On the 26 training records the
    /// search changes no present verdict and makes five "absent" verdicts inconclusive (the
    /// healthy fan-end channel of an outer-race test holding the other bearing's lines, among
    /// them); it halves the primary band's false-alarm budget (the stated probabilities double).
    /// The order domain ([`crate::diagnose_in_orders`]) reads the kurtogram's band alone.
    pub band_search: bool,
    /// With [`Self::band_search`]: another band may call a fault present where the kurtogram's
    /// band supports it, one of the family's harmonics detected there at the slip of the other
    /// band's agreeing harmonics ([`crate::search`]); default false. On the training records it
    /// finds the MFPT outer race (P = 5e-48 in 8138–16276 Hz) but also an outer race on the
    /// ball-fault record CWRU 118 (P = 2e-20, two BPFO harmonics at +0.37 % that the benchmark
    /// counts as a wrong class).
    pub band_support: bool,
    /// Also read the raw record's envelope coherence in the kurtogram's band when the default
    /// record is pre-whitened (an impulse train that does not slip is strictly periodic and
    /// pre-whitening removes it); it may call a fault present, with half the false-alarm budget
    /// (the pre-whitened record holds the other half). The raw record's plain squared envelope
    /// spectrum holds the beats of every pair of discrete components in the band, beyond the
    /// noise model (read so, it made 12 of 20 healthy-bearing verdicts of the training records
    /// inconclusive, with stated probabilities down to 1e-49 on a healthy channel); its coherence
    /// ([`bearing_signal::envelope_coherence`]: the squared envelope spectrum over its spread
    /// under random phases) is not fooled by them. It is read in the band where the raw record
    /// is most impulsive, and calls a fault present only where that band is impulsive
    /// ([`crate::search::IMPULSIVE_BAND_Z`]: a healthy bearing's smooth ball-pass vibration locks
    /// phases too). Default false: it finds all 36 simulated spalls on balls that do not slip
    /// (28 without it) and holds its calibration on the simulated healthy records (2 present in
    /// 5948 tests, bound 2), but on the training records it calls the outer race present on a
    /// ball-fault record (CWRU 119, B007, P = 1.9e-17: two BPFO harmonics at +0.37 %, which the
    /// benchmark counts as a wrong class).
    pub raw_envelope: bool,
    /// The given speed's tolerance, a fraction (0 to 0.2): with a speed only roughly known (a
    /// nameplate speed, an induction motor's slip) the shaft speed is refined from the record's
    /// shaft lines within `speed_rpm · (1 ± speed_tolerance)`, or, where no shaft line stands
    /// out, the given speed is kept and the fault bands widen by the tolerance
    /// ([`crate::speed_refine`]). Default 0: the speed is taken as given (the slip allowance
    /// already covers a speed off by less than `slip`). Constant speed only.
    pub speed_tolerance: f64,
}

impl Default for DiagnosisOptions {
    fn default() -> Self {
        Self {
            prewhiten: Prewhiten::Cepstrum,
            band: BandChoice::Kurtogram,
            envelope: EnvelopeKind::Squared,
            harmonics: 3,
            sidebands: 2,
            slip: 0.02,
            slip_consistency: 0.0025,
            min_band_multiple: 3.0,
            kurtogram_max_level: 6,
            line_false_alarm: 1e-3,
            fault_false_alarm: 1e-4,
            min_harmonics: 2,
            band_search: true,
            band_support: false,
            raw_envelope: false,
            speed_tolerance: 0.0,
        }
    }
}

/// Largest harmonic count accepted (bounds the work per record).
pub const MAX_HARMONICS: u32 = 20;
/// Largest sideband order accepted.
pub const MAX_SIDEBANDS: u32 = 10;

impl DiagnosisOptions {
    /// Checks every option, naming the first one that is out of range.
    pub fn check(&self) -> Result<()> {
        if !(1..=MAX_HARMONICS).contains(&self.harmonics) {
            return Err(DiagnosisError::InvalidParameter {
                field: "options.harmonics",
                value: f64::from(self.harmonics),
                reason: "must be in 1..=20",
            });
        }
        if self.sidebands > MAX_SIDEBANDS {
            return Err(DiagnosisError::InvalidParameter {
                field: "options.sidebands",
                value: f64::from(self.sidebands),
                reason: "must be in 0..=10",
            });
        }
        if !(1..=self.harmonics).contains(&self.min_harmonics) {
            return Err(DiagnosisError::InvalidParameter {
                field: "options.min_harmonics",
                value: f64::from(self.min_harmonics),
                reason: "must be in 1..=harmonics",
            });
        }
        check_range("options.slip", self.slip, 0.0, 0.2)?;
        check_range("options.speed_tolerance", self.speed_tolerance, 0.0, 0.2)?;
        check_range("options.slip_consistency", self.slip_consistency, 0.0, 0.2)?;
        check_range(
            "options.min_band_multiple",
            self.min_band_multiple,
            0.5,
            100.0,
        )?;
        check_range("options.line_false_alarm", self.line_false_alarm, 0.0, 1.0)?;
        check_range(
            "options.fault_false_alarm",
            self.fault_false_alarm,
            0.0,
            1.0,
        )?;
        if let BandChoice::Fixed { low_hz, high_hz } = self.band {
            check_range("options.band.low_hz", low_hz, 0.0, f64::MAX)?;
            check_positive("options.band.high_hz", high_hz)?;
        }
        if !(1..=12).contains(&self.kurtogram_max_level) {
            return Err(DiagnosisError::InvalidParameter {
                field: "options.kurtogram_max_level",
                value: self.kurtogram_max_level as f64,
                reason: "must be in 1..=12",
            });
        }
        Ok(())
    }
}
