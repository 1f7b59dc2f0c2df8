//! The E_V term of the membrane energy.

use super::TermCore;

/// Volume penalty, Eqs 10-12: E_V = 1/2 K_V V0 ((V - V0)/V0)^2, with V the enclosed volume by the
/// paper's prism construction, V = sum_faces 1/2 [(x_b - x_a)(y_c - y_a) - (x_c - x_a)(y_b - y_a)]
/// (z_a + z_b + z_c)/3 (m^3), equal to the divergence-theorem volume on a closed mesh.
///
/// Gradient: dE_V/dV = K_V (V - V0)/V0; dV_f/dN_f = (0, 0, (z_a + z_b + z_c)/6) plus dV_f/dz =
/// N_z/6 at each corner.
///
/// Made by [`crate::Model`] when K_V (N/m^2), with V0 (m^3) is positive; see
/// [`crate::Model::terms`].
#[derive(Debug, Clone)]
pub struct Volume {
    pub(crate) core: TermCore,
}

impl Volume {
    /// Its modulus K_V (N/m^2), with V0 (m^3).
    pub fn modulus(&self) -> f64 {
        self.core.moduli.k_v
    }
}

super::impl_energy!(Volume, "E_V");
