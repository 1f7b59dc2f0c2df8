//! The [`Energy`] trait and the reference implementation of each of the paper's terms.
//!
//! Each term is a plain loop over edges, hinges or faces in scalar Rust, written to be read
//! against the paper's equation in its doc comment: stretching (Eq 1), bending (Eq 5),
//! global area (Eq 7), local area (Eq 8) and volume (Eqs 10-12). A [`crate::Model`] is a
//! list of such terms, and any type that implements [`Energy`], in this crate or another,
//! can join it. For the terms it knows, the model runs the fused kernel instead, their
//! fast twin ([`crate::Backend`]); parity tests tie the two together.

use crate::status::Status;
pub use crate::workspace::Workspace;
use erythro_mesh::nalgebra::{Point3, Vector3};

mod bending;
mod global_area;
mod helfrich;
mod load;
mod local_area;
mod stretching;
mod volume;

pub use bending::Bending;
pub use global_area::GlobalArea;
pub use helfrich::Helfrich;
pub use load::{ExternalLoad, Load};
pub use local_area::LocalArea;
pub use stretching::Stretching;
pub use volume::Volume;

/// One term of the membrane energy, E(x) with x the vertex positions (m).
///
/// Implementations never fail on geometry: problems come back as a [`Status`]. They write
/// nothing but `grad`, and allocate nothing per call: scratch memory comes from the
/// [`Workspace`] ([`Workspace::scratch`]), which the caller reuses across calls.
///
/// A term of another crate joins a model with [`crate::Model::with_term`]; the minimisers,
/// the dynamics and the CLI then use it unchanged, and report it under its [`Energy::name`].
pub trait Energy: Send + Sync + std::fmt::Debug {
    /// The term's name, the key of its column in histories and JSON reports: the paper's
    /// symbol for the paper's terms (`E_S`, `E_B`, `E_A`, `E_a`, `E_V`).
    fn name(&self) -> &str;

    /// The energy (J) at `x` and, with `grad`, its gradient dE/dx (J/m) added to `grad`
    /// (never zeroed), in one pass. The one method a term must implement.
    fn evaluate(
        &self,
        x: &[Point3<f64>],
        grad: Option<&mut [Vector3<f64>]>,
        ws: &mut Workspace,
    ) -> (f64, Status);

    /// The term's energy (J) at `x`.
    fn energy(&self, x: &[Point3<f64>], ws: &mut Workspace) -> (f64, Status) {
        self.evaluate(x, None, ws)
    }

    /// The energy (J) and, added to `grad`, the gradient dE/dx (J/m), in one pass.
    fn energy_and_accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> (f64, Status) {
        self.evaluate(x, Some(grad), ws)
    }

    /// Adds dE/dx (J/m) at `x` to `grad` (never zeroes it).
    fn accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Status {
        self.evaluate(x, Some(grad), ws).1
    }

    /// `true` for a penalty E = 1/2 k q(x)^2 on one global scalar q (the total area, say).
    /// Its Hessian then has the rank-one part g g^T / (2 E), g = dE/dx, spread over the whole
    /// mesh, which a sparse preconditioner cannot represent: see
    /// [`crate::Model::global_mode_into`]. `false` by default.
    fn is_global_penalty(&self) -> bool {
        false
    }
}

/// The sides b - a and c - a (m) of the face with corners `[a, b, c]`.
#[inline]
pub(crate) fn face_sides(x: &[Point3<f64>], face: [u32; 3]) -> (Vector3<f64>, Vector3<f64>) {
    let [a, b, c] = face.map(|v| x[v as usize]);
    (b - a, c - a)
}

/// The unnormalised normal N = (b - a) x (c - a) (m^2) of the face with corners
/// `[a, b, c]`, and its sides b - a and c - a (m).
#[inline]
pub(crate) fn face_normal(
    x: &[Point3<f64>],
    face: [u32; 3],
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (e1, e2) = face_sides(x, face);
    (e1.cross(&e2), e1, e2)
}

/// `true` when a face with normal `n` and corner sides `e1`, `e2` is degenerate:
/// |N|^2 <= [`crate::DEGENERATE_SIN2`] |e1|^2 |e2|^2, the same test as the fused kernel.
#[inline]
pub(crate) fn is_degenerate(n: &Vector3<f64>, e1: &Vector3<f64>, e2: &Vector3<f64>) -> bool {
    n.norm_squared() <= crate::DEGENERATE_SIN2 * e1.norm_squared() * e2.norm_squared()
}

/// Adds the corner gradients of a face to `grad`, given `w` = dE/dN (J/m^2) through its
/// normal N = (b - a) x (c - a): dE/db = (c - a) x w, dE/dc = w x (b - a), and
/// dE/da = -(dE/db + dE/dc).
#[inline]
pub(crate) fn add_normal_gradient(
    grad: &mut [Vector3<f64>],
    face: [u32; 3],
    e1: &Vector3<f64>,
    e2: &Vector3<f64>,
    w: &Vector3<f64>,
) {
    let gb = e2.cross(w);
    let gc = w.cross(e1);
    grad[face[0] as usize] -= gb + gc;
    grad[face[1] as usize] += gb;
    grad[face[2] as usize] += gc;
}

/// Checks a modulus for a term's constructor: finite and non-negative.
pub(crate) fn check_modulus(
    name: &'static str,
    value: f64,
) -> Result<f64, crate::error::EnergyError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(crate::error::EnergyError::InvalidModulus { name, value })
    }
}
