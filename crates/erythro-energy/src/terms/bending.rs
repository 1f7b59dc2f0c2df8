//! The E_B term of the membrane energy.

use super::TermCore;

/// Bending energy, Eq 5: E_B = 1/2 K_B sum_hinges L_e (1 - n1.n2)/(1 + n1.n2), with n1, n2 the unit
/// outward normals of the two faces (i, j, k) and (j, i, l) of interior edge e and L_e its current
/// length (m). (1 - cos t)/(1 + cos t) = tan^2(t/2): this is the paper's working form Eq 5, not the
/// tan^2(t) of Eq 4; the reference angle is 0.
///
/// Gradient: `dE_B/dc = -K_B L / (1 + c)^2` and `dE_B/dL = 1/2 K_B (1 - c)/(1 + c)`, with
/// `dc/dN_1 = (n_2 - c n_1) / |N_1|` through the unnormalised normal N_1. A hinge with
/// `c <= -1 + FOLD_TOLERANCE` is reported as `Status::FoldedHinge`.
///
/// Made by [`crate::Model`] when K_B (N = J) is positive; see [`crate::Model::terms`].
#[derive(Debug, Clone)]
pub struct Bending {
    pub(crate) core: TermCore,
}

impl Bending {
    /// Its modulus K_B (N = J).
    pub fn modulus(&self) -> f64 {
        self.core.moduli.k_b
    }
}

super::impl_energy!(Bending, "E_B");
