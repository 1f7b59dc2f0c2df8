//! The E_a term of the membrane energy.

use super::TermCore;

/// Local area energy, Eq 8: E_a = 1/2 K_a sum_faces A_n0 ((A_n - A_n0)/A_n0)^2, with A_n each
/// triangle's current and A_n0 its reference area (m^2).
///
/// Gradient: dE_a/dA_n = K_a (A_n - A_n0)/A_n0.
///
/// Made by [`crate::Model`] when K_a (N/m) is positive; see [`crate::Model::terms`].
#[derive(Debug, Clone)]
pub struct LocalArea {
    pub(crate) core: TermCore,
}

impl LocalArea {
    /// Its modulus K_a (N/m).
    pub fn modulus(&self) -> f64 {
        self.core.moduli.k_local
    }
}

super::impl_energy!(LocalArea, "E_a");
