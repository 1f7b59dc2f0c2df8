//! COMSOL Multiphysics text meshes (`.mphtxt`): a token reader, surface import and a writer.

use std::fmt;
use std::str::FromStr;

/// The length unit of coordinates in a file (COMSOL writes model units, often micrometres).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Metres (SI; the default).
    #[default]
    Metre,
    /// Millimetres (1e-3 m).
    Millimetre,
    /// Micrometres (1e-6 m).
    Micrometre,
}

impl LengthUnit {
    /// One unit in metres: 1, 1e-3 or 1e-6.
    pub fn in_metres(self) -> f64 {
        match self {
            Self::Metre => 1.0,
            Self::Millimetre => 1e-3,
            Self::Micrometre => 1e-6,
        }
    }

    /// Converts a coordinate in this unit to metres. Exact (no rounding) for metres.
    pub fn to_metres(self, value: f64) -> f64 {
        match self {
            Self::Metre => value,
            // Dividing by the exact integer 1e3 / 1e6 rounds once, where multiplying by the
            // inexact 1e-3 / 1e-6 would round twice.
            Self::Millimetre => value / 1e3,
            Self::Micrometre => value / 1e6,
        }
    }

    /// Converts a length in metres to this unit. Exact (no rounding) for metres.
    pub fn from_metres(self, value: f64) -> f64 {
        match self {
            Self::Metre => value,
            Self::Millimetre => value * 1e3,
            Self::Micrometre => value * 1e6,
        }
    }

    /// The unit's symbol: `m`, `mm` or `um`.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Metre => "m",
            Self::Millimetre => "mm",
            Self::Micrometre => "um",
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The text given for a [`LengthUnit`] is none of `m`, `mm`, `um` (or `µm`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown length unit {0:?} (expected m, mm or um)")]
pub struct UnknownUnit(pub String);

impl FromStr for LengthUnit {
    type Err = UnknownUnit;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "m" => Ok(Self::Metre),
            "mm" => Ok(Self::Millimetre),
            "um" | "µm" | "micron" => Ok(Self::Micrometre),
            other => Err(UnknownUnit(other.to_owned())),
        }
    }
}
