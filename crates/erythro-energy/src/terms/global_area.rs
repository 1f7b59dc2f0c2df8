//! E_A, the global area penalty (Eq 7), reference implementation.

use super::{Energy, Workspace, add_normal_gradient, check_modulus, face_normal, is_degenerate};
use crate::error::EnergyError;
use crate::reference::ReferenceState;
use crate::status::Status;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Global area energy, Eq 7:
///
/// `E_A = 1/2 K_A A0 ((A - A0) / A0)^2`,
///
/// `A = sum_faces |N| / 2` the current triangulated area and `A0` the reference mesh's (m^2).
/// Gradient: `dE_A/dA = K_A (A - A0) / A0`, and through each face's normal
/// `dA/dN = n / 2`. Degenerate faces add no force, and the status names the first one.
#[derive(Debug, Clone)]
pub struct GlobalArea {
    k_area: f64,
    faces: Vec<[u32; 3]>,
    a0: f64,
}

impl GlobalArea {
    /// The global area penalty of `mesh` towards `reference`'s total area A0 (positive),
    /// with modulus `k_area` = K_A (N/m, paper value 5e-3).
    pub fn new(
        mesh: &TriMesh,
        reference: &ReferenceState,
        k_area: f64,
    ) -> Result<Self, EnergyError> {
        reference.check_faces(mesh.n_faces())?;
        let a0 = reference.area();
        if !(a0 > 0.0 && a0.is_finite()) {
            return Err(EnergyError::InvalidModulus {
                name: "A0",
                value: a0,
            });
        }
        Ok(Self {
            k_area: check_modulus("K_A", k_area)?,
            faces: mesh.faces().to_vec(),
            a0,
        })
    }

    /// Its modulus K_A (N/m).
    pub fn modulus(&self) -> f64 {
        self.k_area
    }

    /// The target area A0 (m^2).
    pub fn target(&self) -> f64 {
        self.a0
    }
}

impl Energy for GlobalArea {
    fn name(&self) -> &str {
        "E_A"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        grad: Option<&mut [Vector3<f64>]>,
        ws: &mut Workspace,
    ) -> (f64, Status) {
        // 1/|N| of each face, kept for the gradient pass.
        let inv_len = ws.scratch(self.faces.len());
        let mut area = 0.0;
        let mut status = Status::Ok;
        for (f, (&face, inv)) in self.faces.iter().zip(inv_len.iter_mut()).enumerate() {
            let (n, e1, e2) = face_normal(x, face);
            let len = n.norm();
            area += 0.5 * len;
            *inv = if is_degenerate(&n, &e1, &e2) {
                status = status.and(Status::DegenerateFace { face: f });
                0.0
            } else {
                1.0 / len
            };
        }
        let r = (area - self.a0) / self.a0;
        let energy = 0.5 * self.k_area * self.a0 * r * r;
        // dE/dN = dE/dA n / 2 on each face.
        let half_de_da = 0.5 * self.k_area * r;
        if let Some(g) = grad {
            for (&face, &inv) in self.faces.iter().zip(inv_len.iter()) {
                let (n, e1, e2) = face_normal(x, face);
                add_normal_gradient(g, face, &e1, &e2, &(n * (half_de_da * inv)));
            }
        }
        (energy, status)
    }

    fn is_global_penalty(&self) -> bool {
        true
    }
}
