//! The E_A term of the membrane energy.

use super::TermCore;

/// Global area energy, Eq 7: E_A = 1/2 K_A A0 ((A - A0)/A0)^2, with A the total triangulated area
/// and A0 its reference value (m^2).
///
/// Gradient: dE_A/dr = K_A (A - A0)/A0 dA/dr, dA_f/dN_f = n_f/2.
///
/// Made by [`crate::Model`] when K_A (N/m) is positive; see [`crate::Model::terms`].
#[derive(Debug, Clone)]
pub struct GlobalArea {
    pub(crate) core: TermCore,
}

impl GlobalArea {
    /// Its modulus K_A (N/m).
    pub fn modulus(&self) -> f64 {
        self.core.moduli.k_area
    }
}

super::impl_energy!(GlobalArea, "E_A");
