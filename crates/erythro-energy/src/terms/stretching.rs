//! The E_S term of the membrane energy.

use super::TermCore;

/// Stretching energy, Eqs 1-3: E_S = 1/2 K_S sum_edges (L - L0)^2, with L the current and L0 the
/// reference length of each unique edge (m).
///
/// Gradient: dE_S/dr_a = K_S (L - L0) (r_a - r_b) / L for edge (a, b) (Eq 3).
///
/// Made by [`crate::Model`] when K_S (N/m) is positive; see [`crate::Model::terms`].
#[derive(Debug, Clone)]
pub struct Stretching {
    pub(crate) core: TermCore,
}

impl Stretching {
    /// Its modulus K_S (N/m).
    pub fn modulus(&self) -> f64 {
        self.core.moduli.k_s
    }
}

super::impl_energy!(Stretching, "E_S");
