//! The instruction sets of the fused kernel, chosen as a value.

use super::lanes;

/// The instruction set of the fused kernel: a value passed to the model, never a process-wide
/// switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Isa {
    /// The fastest that the CPU has. The default.
    #[default]
    Auto,
    /// AVX-512 (F, DQ, VL) with FMA.
    Avx512,
    /// AVX2 with FMA.
    Avx2,
    /// Portable code, on every CPU.
    Portable,
}

impl Isa {
    /// The instruction sets this CPU can run, fastest first (`Portable` always last).
    pub fn available() -> Vec<Isa> {
        [Isa::Avx512, Isa::Avx2, Isa::Portable]
            .into_iter()
            .filter(|i| has_isa(*i))
            .collect()
    }

    /// `Auto` resolved to the fastest instruction set this CPU has; the others unchanged.
    pub fn resolve(self) -> Isa {
        match self {
            Isa::Auto => Self::available()[0],
            other => other,
        }
    }

    /// Its name: `auto`, `avx512`, `avx2` or `portable`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Auto => "auto",
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// `true` when this CPU can run the passes compiled for `isa`.
pub(crate) fn has_isa(isa: Isa) -> bool {
    match isa {
        Isa::Auto | Isa::Portable => true,
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => lanes::Avx512::detect().is_some(),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => lanes::Avx2::detect().is_some(),
        #[cfg(not(target_arch = "x86_64"))]
        _ => false,
    }
}
