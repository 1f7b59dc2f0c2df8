//! The per-term [`Energy`] trait and one type per term of the paper's model.
//!
//! Each term can be evaluated on its own (for tests, per-term force reports, or a solver
//! that wants only some of them); [`crate::Model`] evaluates all enabled terms in one fused
//! pass instead, sharing the face normals and areas between them.

use crate::kernel::{self, GradMode, Prepared, Workspace};
use crate::moduli::Moduli;
use crate::status::Status;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::sync::Arc;

mod bending;
mod global_area;
mod local_area;
mod stretching;
mod volume;

pub use bending::Bending;
pub use global_area::GlobalArea;
pub use local_area::LocalArea;
pub use stretching::Stretching;
pub use volume::Volume;

/// One term of the membrane energy, E(x) with x the vertex positions (m).
///
/// Implementations never fail on geometry: problems come back as a [`Status`]. The
/// workspace is the one made by [`crate::Model::workspace`] of the model the term came from.
pub trait Energy: Send + Sync + std::fmt::Debug {
    /// The paper's symbol of the term: `E_S`, `E_B`, `E_A`, `E_a` or `E_V`.
    fn name(&self) -> &'static str;

    /// The term's energy (J) at `x`.
    fn energy(&self, x: &[Point3<f64>], ws: &mut Workspace) -> (f64, Status);

    /// Adds dE/dx (J/m) at `x` to `grad` (never zeroes it).
    fn accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> Status {
        self.energy_and_accumulate_gradient(x, grad, ws).1
    }

    /// The energy (J) and, added to `grad`, the gradient dE/dx (J/m), in one pass.
    fn energy_and_accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> (f64, Status);
}

/// What every term holds: the model's prepared topology, its own coefficients and the
/// resolved parallelism.
#[derive(Debug, Clone)]
pub(crate) struct TermCore {
    pub prep: Arc<Prepared>,
    /// The model's moduli with every other term's modulus at 0.
    pub moduli: Moduli,
    pub parallel: bool,
}

impl TermCore {
    pub fn energy(&self, x: &[Point3<f64>], ws: &mut Workspace) -> (f64, Status) {
        let ev = kernel::evaluate(&self.prep, &self.moduli, x, None, ws, self.parallel);
        (ev.energies.total(), ev.status)
    }

    pub fn energy_and_accumulate_gradient(
        &self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
        ws: &mut Workspace,
    ) -> (f64, Status) {
        let g = Some((grad, GradMode::Accumulate));
        let ev = kernel::evaluate(&self.prep, &self.moduli, x, g, ws, self.parallel);
        (ev.energies.total(), ev.status)
    }
}

/// Implements [`Energy`] for a term type wrapping a `TermCore` in field `core`.
macro_rules! impl_energy {
    ($ty:ty, $name:literal) => {
        impl $crate::terms::Energy for $ty {
            fn name(&self) -> &'static str {
                $name
            }
            fn energy(
                &self,
                x: &[erythro_mesh::nalgebra::Point3<f64>],
                ws: &mut $crate::Workspace,
            ) -> (f64, $crate::Status) {
                self.core.energy(x, ws)
            }
            fn energy_and_accumulate_gradient(
                &self,
                x: &[erythro_mesh::nalgebra::Point3<f64>],
                grad: &mut [erythro_mesh::nalgebra::Vector3<f64>],
                ws: &mut $crate::Workspace,
            ) -> (f64, $crate::Status) {
                self.core.energy_and_accumulate_gradient(x, grad, ws)
            }
        }
    };
}
pub(crate) use impl_energy;
