//! Fault bands, as MATLAB's `bearingFaultBands` gives them: for each fault type its harmonics
//! `h·f_0` (h = 1..H) with sidebands `± k·f_m` (k = 1..K), each band `± slip·h·f_0` wide but
//! never covering a known line of something else.
//!
//! Known lines: the harmonics of the shaft rate up to the analysed range, the mains frequency and
//! its harmonics when given, and the harmonics of the other fault families. A band is trimmed so
//! that it stops one resolution short of a shaft or mains line, and halfway to another family's
//! harmonic (the two bands share the gap). A line whose nominal frequency lies within the
//! resolution of a known line of something else cannot be told apart from it: its band is
//! *masked* and the line is never evidence for a fault.

use crate::machine::{FaultFamily, FaultKind};
use serde::{Deserialize, Serialize};

/// Where a known line comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LineSource {
    /// Harmonic `harmonic` of the shaft (rotating race) rate.
    Shaft {
        /// Harmonic number (1 = the shaft rate).
        harmonic: u32,
    },
    /// Harmonic `harmonic` of the mains frequency.
    Mains {
        /// Harmonic number (1 = the mains frequency).
        harmonic: u32,
    },
    /// A line of a fault family.
    Fault {
        /// The fault type.
        fault: FaultKind,
        /// Harmonic of its fundamental.
        harmonic: u32,
        /// Sideband order (0 = the harmonic itself).
        sideband: i32,
    },
}

impl LineSource {
    /// A short label: `3×shaft`, `2×mains`, `2×BPFI`, `BPFI+1×shaft` …
    pub fn label(&self) -> String {
        match self {
            LineSource::Shaft { harmonic } => format!("{harmonic}×shaft"),
            LineSource::Mains { harmonic } => format!("{harmonic}×mains"),
            LineSource::Fault {
                fault,
                harmonic,
                sideband,
            } => {
                let h = if *harmonic == 1 {
                    String::new()
                } else {
                    format!("{harmonic}×")
                };
                match sideband {
                    0 => format!("{h}{}", fault.line_name()),
                    k => format!("{h}{}{k:+}×fm", fault.line_name()),
                }
            }
        }
    }
}

/// A known spectral line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KnownLine {
    /// Frequency, Hz.
    pub hz: f64,
    /// What produces it.
    pub source: LineSource,
}

/// One search band of a fault family.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultBand {
    /// The fault type.
    pub fault: FaultKind,
    /// Harmonic number h ≥ 1.
    pub harmonic: u32,
    /// Sideband order k (0: the harmonic itself).
    pub sideband: i32,
    /// Nominal frequency `h·f_0 + k·f_m`, Hz.
    pub nominal_hz: f64,
    /// Lower edge after trimming, Hz.
    pub low_hz: f64,
    /// Upper edge after trimming, Hz.
    pub high_hz: f64,
    /// The known line within the resolution of the nominal frequency, if any: the band is then
    /// not evidence for the fault.
    pub masked_by: Option<KnownLine>,
}

/// Everything [`fault_bands`] needs to know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPlan {
    /// Harmonics per family.
    pub harmonics: u32,
    /// Sideband orders per harmonic.
    pub sidebands: u32,
    /// Slip allowance (fraction).
    pub slip: f64,
    /// Resolution of the spectrum the bands are read in, Hz.
    pub resolution_hz: f64,
    /// Bin width of that spectrum, Hz (a band is at least ± 2 bins wide).
    pub bin_hz: f64,
    /// Shaft rate, Hz.
    pub shaft_hz: f64,
    /// Mains frequency, Hz.
    pub mains_hz: Option<f64>,
}

/// The known lines up to `max_hz`: shaft and mains harmonics and every family's lines
/// (every harmonic up to `max_hz`, at least 1..=H, with sidebands −K..=K; the cage 1..=H only),
/// sorted by frequency.
pub fn known_lines(families: &[FaultFamily], plan: &BandPlan, max_hz: f64) -> Vec<KnownLine> {
    let mut v = Vec::new();
    let mut push_harmonics = |base: f64, make: &dyn Fn(u32) -> LineSource| {
        if base > 0.0 {
            let n = (max_hz / base).floor().min(10_000.0) as u32;
            v.extend((1..=n).map(|h| KnownLine {
                hz: f64::from(h) * base,
                source: make(h),
            }));
        }
    };
    push_harmonics(plan.shaft_hz, &|harmonic| LineSource::Shaft { harmonic });
    if let Some(m) = plan.mains_hz {
        push_harmonics(m, &|harmonic| LineSource::Mains { harmonic });
    }
    for fam in families {
        // Every harmonic in the range: a band of another family must not cover any of them.
        // Not so for the cage: its harmonics, 0.4 f_r apart, would cover the whole spectrum, and
        // its N-th harmonic is BPFO itself (N·FTF = BPFO with the outer race fixed).
        let h_max = match fam.fault {
            FaultKind::Cage => plan.harmonics,
            _ => ((max_hz / fam.fundamental_hz).floor() as u32).clamp(plan.harmonics, 1000),
        };
        for h in 1..=h_max {
            for k in sideband_orders(fam, plan.sidebands) {
                let hz = fam.line_hz(h, k);
                if hz > 0.0 && hz <= max_hz {
                    v.push(KnownLine {
                        hz,
                        source: LineSource::Fault {
                            fault: fam.fault,
                            harmonic: h,
                            sideband: k,
                        },
                    });
                }
            }
        }
    }
    v.sort_by(|a, b| a.hz.total_cmp(&b.hz));
    v
}

/// Sideband orders −K..=K of a modulated family, 0 alone otherwise.
pub fn sideband_orders(fam: &FaultFamily, sidebands: u32) -> Vec<i32> {
    let k = if fam.modulation_hz.is_some() {
        sidebands as i32
    } else {
        0
    };
    (-k..=k).collect()
}

/// Whether a known line counts against a band of `fault`: shaft and mains lines always, another
/// family's harmonics (not its sidebands) always, the own family never.
fn competes(line: &KnownLine, fault: FaultKind) -> bool {
    match line.source {
        LineSource::Shaft { .. } | LineSource::Mains { .. } => true,
        LineSource::Fault {
            fault: f, sideband, ..
        } => f != fault && sideband == 0,
    }
}

/// The search bands of every family (harmonics and sidebands), trimmed against `known`
/// (see the module docs).
pub fn fault_bands(
    families: &[FaultFamily],
    plan: &BandPlan,
    known: &[KnownLine],
) -> Vec<FaultBand> {
    let mut out = Vec::new();
    for fam in families {
        for h in 1..=plan.harmonics {
            for k in sideband_orders(fam, plan.sidebands) {
                let nominal = fam.line_hz(h, k);
                if nominal > 0.0 {
                    out.push(trimmed_band(fam, h, k, nominal, plan, known));
                }
            }
        }
    }
    out
}

fn trimmed_band(
    fam: &FaultFamily,
    harmonic: u32,
    sideband: i32,
    nominal: f64,
    plan: &BandPlan,
    known: &[KnownLine],
) -> FaultBand {
    let half = (plan.slip * f64::from(harmonic) * fam.fundamental_hz).max(2.0 * plan.bin_hz);
    let (mut low, mut high) = (nominal - half, nominal + half);
    let mut masked_by = None;
    for line in known.iter().filter(|l| competes(l, fam.fault)) {
        let gap = line.hz - nominal;
        if gap.abs() <= plan.resolution_hz {
            masked_by = masked_by.or(Some(*line));
            continue;
        }
        let margin = match line.source {
            LineSource::Fault { .. } => 0.5 * gap.abs(),
            _ => plan.resolution_hz,
        };
        if gap < 0.0 {
            low = low.max(line.hz + margin);
        } else {
            high = high.min(line.hz - margin);
        }
    }
    FaultBand {
        fault: fam.fault,
        harmonic,
        sideband,
        nominal_hz: nominal,
        low_hz: low.max(0.0),
        high_hz: high.max(low),
        masked_by,
    }
}
