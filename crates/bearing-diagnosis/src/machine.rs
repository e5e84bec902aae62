//! The machine a record comes from, and the fault families its bearing can show.

use crate::error::{check_positive, DiagnosisError, Result};
use bearing_kinematics::{CharacteristicFrequencies, Geometry, RaceSpeeds, RotatingRace};
use serde::{Deserialize, Serialize};

/// What the diagnosis needs to know of the machine: the bearing under the sensor, its speed, and
/// the known non-fault lines (shaft harmonics always; the mains frequency when given).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// The bearing under the sensor.
    pub geometry: Geometry,
    /// Speed of the rotating race, rpm (> 0).
    pub speed_rpm: f64,
    /// Which race turns (the other is fixed; the load is fixed).
    pub rotating: RotatingRace,
    /// Mains frequency (50 or 60 Hz) when electrical lines may appear; its harmonics are known
    /// non-fault lines.
    pub mains_hz: Option<f64>,
}

/// Lowest mains fundamental accepted, Hz: 16⅔ Hz railway supplies (and 25 Hz ones) with
/// margin. A "mains" of 0.001 Hz would put its harmonics on every bin of the envelope (they were
/// capped silently and had no effect).
pub const MIN_MAINS_HZ: f64 = 15.0;

/// Highest mains fundamental accepted, Hz: 400 Hz aircraft and ship supplies with their ±5 %
/// tolerance. Public grids are 50 or 60 Hz.
pub const MAX_MAINS_HZ: f64 = 420.0;

impl Machine {
    /// A machine with the inner race turning at `speed_rpm` and no mains lines.
    pub fn inner_rotating(geometry: Geometry, speed_rpm: f64) -> Self {
        Self {
            geometry,
            speed_rpm,
            rotating: RotatingRace::Inner,
            mains_hz: None,
        }
    }

    /// Checks the speed and mains frequency (a fundamental from [`MIN_MAINS_HZ`] to
    /// [`MAX_MAINS_HZ`]).
    pub fn check(&self) -> Result<()> {
        check_positive("machine.speed_rpm", self.speed_rpm)?;
        if let Some(m) = self.mains_hz {
            check_positive("machine.mains_hz", m)?;
            if !(MIN_MAINS_HZ..=MAX_MAINS_HZ).contains(&m) {
                return Err(DiagnosisError::InvalidParameter {
                    field: "machine.mains_hz",
                    value: m,
                    reason: "is not a mains fundamental: give it in 15..=420 Hz (50 or 60 Hz \
                             grids, 16.7 or 25 Hz railways, 400 Hz aircraft and ship supplies)",
                });
            }
        }
        Ok(())
    }

    /// The race speeds (rotating race at `speed_rpm`, the other fixed).
    pub fn speeds(&self) -> Result<RaceSpeeds> {
        self.check()?;
        RaceSpeeds::from_rpm(self.rotating, self.speed_rpm).map_err(DiagnosisError::Machine)
    }

    /// Rotation rate of the turning race (the "shaft"), Hz.
    pub fn shaft_hz(&self) -> f64 {
        self.speed_rpm / 60.0
    }

    /// The kinematic characteristic frequencies (bearing-kinematics).
    pub fn frequencies(&self) -> Result<CharacteristicFrequencies> {
        Ok(self.geometry.frequencies(&self.speeds()?))
    }

    /// The four fault families of the bearing, in the order outer race, inner race, ball, cage.
    ///
    /// Modulation (sideband spacing) follows the relative motion of the defect and the fixed load
    /// zone (Randall & Antoni 2011, MSSP 25, 485–520, §2): a defect on the turning race passes
    /// through the load zone once per revolution of that race, so its family carries sidebands at
    /// that race's rate; a defect on the fixed race has none; a ball defect is carried round by the
    /// cage (sidebands at the cage rate); the cage itself is not modulated.
    pub fn fault_families(&self) -> Result<[FaultFamily; 4]> {
        let f = self.frequencies()?;
        let speeds = self.speeds()?;
        let fam = |fault, fundamental_hz, modulation_hz: f64| FaultFamily {
            fault,
            fundamental_hz,
            modulation_hz: (modulation_hz > 0.0).then_some(modulation_hz),
        };
        Ok([
            fam(FaultKind::OuterRace, f.bpfo_hz, speeds.outer_hz.abs()),
            fam(FaultKind::InnerRace, f.bpfi_hz, speeds.inner_hz.abs()),
            fam(FaultKind::Ball, f.ball_spin_twice_hz, f.cage_hz),
            fam(FaultKind::Cage, f.cage_hz, 0.0),
        ])
    }
}

/// The fault types a verdict is given for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Localised defect on the outer race: ball pass frequency, outer race (BPFO).
    OuterRace,
    /// Localised defect on the inner race: ball pass frequency, inner race (BPFI).
    InnerRace,
    /// Localised defect on a ball: twice the ball spin frequency (it strikes both races).
    Ball,
    /// Cage fault: the cage (fundamental train) frequency.
    Cage,
}

impl FaultKind {
    /// The snake-case name used in reports and JSON (`outer_race`, …).
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::OuterRace => "outer_race",
            FaultKind::InnerRace => "inner_race",
            FaultKind::Ball => "ball",
            FaultKind::Cage => "cage",
        }
    }

    /// The name of its fundamental line (BPFO, BPFI, BSF = 2 f_b, FTF).
    pub fn line_name(self) -> &'static str {
        match self {
            FaultKind::OuterRace => "BPFO",
            FaultKind::InnerRace => "BPFI",
            FaultKind::Ball => "BSF",
            FaultKind::Cage => "FTF",
        }
    }
}

/// The lines a fault type produces in the envelope spectrum: harmonics `h·fundamental_hz`,
/// each with sidebands `± k·modulation_hz`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultFamily {
    /// The fault type.
    pub fault: FaultKind,
    /// Fundamental fault frequency, Hz.
    pub fundamental_hz: f64,
    /// Sideband spacing, Hz (`None`: not modulated).
    pub modulation_hz: Option<f64>,
}

impl FaultFamily {
    /// The frequency of harmonic `h` with sideband order `k`, Hz.
    pub fn line_hz(&self, harmonic: u32, sideband: i32) -> f64 {
        f64::from(harmonic) * self.fundamental_hz
            + f64::from(sideband) * self.modulation_hz.unwrap_or(0.0)
    }
}
