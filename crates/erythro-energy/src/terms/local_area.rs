//! E_a, the local (per-triangle) area penalty (Eq 8), reference implementation.

use super::{Energy, Workspace, add_normal_gradient, check_modulus, face_normal, is_degenerate};
use crate::error::EnergyError;
use crate::reference::ReferenceState;
use crate::status::Status;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Local area energy, Eq 8:
///
/// `E_a = 1/2 K_a sum_faces A_n0 ((A_n - A_n0) / A_n0)^2`,
///
/// `A_n = |N| / 2` the current and `A_n0` the reference area of each triangle (m^2), with
/// `N = (b - a) x (c - a)`. Gradient through the normal: `dE_a/dA_n = K_a (A_n - A_n0) / A_n0`
/// and `dA_n/dN = n / 2`. A degenerate face (see [`crate::DEGENERATE_SIN2`]) has no normal:
/// it adds its energy but no force, and the status names it.
#[derive(Debug, Clone)]
pub struct LocalArea {
    k_local: f64,
    faces: Vec<[u32; 3]>,
    a0: Vec<f64>,
    /// 1 / A_n0 (1/m^2).
    inv_a0: Vec<f64>,
}

impl LocalArea {
    /// The local area penalty of `mesh`'s faces with rest areas from `reference` (each
    /// positive) and modulus `k_local` = K_a (N/m, paper value 5e-5).
    pub fn new(
        mesh: &TriMesh,
        reference: &ReferenceState,
        k_local: f64,
    ) -> Result<Self, EnergyError> {
        reference.check_faces(mesh.n_faces())?;
        if let Some((face, &area)) =
            (reference.face_areas().iter().enumerate()).find(|&(_, &a)| !(a > 0.0 && a.is_finite()))
        {
            return Err(EnergyError::DegenerateReferenceFace { face, area });
        }
        Ok(Self {
            k_local: check_modulus("K_a", k_local)?,
            faces: mesh.faces().to_vec(),
            a0: reference.face_areas().to_vec(),
            inv_a0: reference.face_areas().iter().map(|a| 1.0 / a).collect(),
        })
    }

    /// Its modulus K_a (N/m).
    pub fn modulus(&self) -> f64 {
        self.k_local
    }
}

impl Energy for LocalArea {
    fn name(&self) -> &str {
        "E_a"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<&mut [Vector3<f64>]>,
        _ws: &mut Workspace,
    ) -> (f64, Status) {
        let mut sum = 0.0;
        let mut status = Status::Ok;
        let rest = self.a0.iter().zip(&self.inv_a0);
        for (f, (&face, (&a0, &inv_a0))) in self.faces.iter().zip(rest).enumerate() {
            let (n, e1, e2) = face_normal(x, face);
            let len = n.norm();
            let r = 0.5 * len * inv_a0 - 1.0;
            sum += a0 * r * r;
            if is_degenerate(&n, &e1, &e2) {
                status = status.and(Status::DegenerateFace { face: f });
            } else if let Some(g) = grad.as_deref_mut() {
                let w = n * (0.5 * self.k_local * r / len);
                add_normal_gradient(g, face, &e1, &e2, &w);
            }
        }
        (0.5 * self.k_local * sum, status)
    }
}
