//! E_V, the enclosed-volume penalty by the paper's prism construction (Eqs 10-12),
//! reference implementation.

use super::{Energy, Workspace, add_normal_gradient, check_modulus, face_normal};
use crate::error::EnergyError;
use crate::status::Status;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Volume energy, Eq 10:
///
/// `E_V = 1/2 K_V V0 ((V - V0) / V0)^2`,
///
/// with the enclosed volume `V` by the prism construction of Eqs 11-12: each face is the top
/// (or bottom) of a prism over its projection on the xy plane,
/// `V = sum_faces N_z (z_a + z_b + z_c) / 6`, `N_z` the z component of
/// `N = (b - a) x (c - a)` (twice the signed projected area). Gradient: `dE_V/dV = K_V (V - V0) / V0`,
/// and per face `dV/dN = (0, 0, (z_a + z_b + z_c) / 6)` plus `dV/dz = N_z / 6` at each corner.
#[derive(Debug, Clone)]
pub struct Volume {
    k_v: f64,
    v0: f64,
    faces: Vec<[u32; 3]>,
}

impl Volume {
    /// The volume penalty of `mesh` with coefficient `k_v` = K_V (N/m^2, paper value 2)
    /// towards the target volume `v0` = V0 (m^3, positive; paper scene 94e-18).
    pub fn new(mesh: &TriMesh, k_v: f64, v0: f64) -> Result<Self, EnergyError> {
        if !(v0.is_finite() && v0 > 0.0) {
            return Err(EnergyError::InvalidModulus {
                name: "V0",
                value: v0,
            });
        }
        Ok(Self {
            k_v: check_modulus("K_V", k_v)?,
            v0,
            faces: mesh.faces().to_vec(),
        })
    }

    /// Its coefficient K_V (N/m^2).
    pub fn modulus(&self) -> f64 {
        self.k_v
    }

    /// The target volume V0 (m^3).
    pub fn target(&self) -> f64 {
        self.v0
    }
}

impl Energy for Volume {
    fn name(&self) -> &str {
        "E_V"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        grad: Option<&mut [Vector3<f64>]>,
        _ws: &mut Workspace,
    ) -> (f64, Status) {
        let zsum = |[a, b, c]: [u32; 3]| x[a as usize].z + x[b as usize].z + x[c as usize].z;
        let volume: f64 = (self.faces.iter())
            .map(|&f| face_normal(x, f).0.z * zsum(f))
            .sum::<f64>()
            / 6.0;
        let r = (volume - self.v0) / self.v0;
        if let Some(g) = grad {
            let de_dv6 = self.k_v * r / 6.0;
            for &face in &self.faces {
                let (n, e1, e2) = face_normal(x, face);
                let w = Vector3::new(0.0, 0.0, de_dv6 * zsum(face));
                add_normal_gradient(g, face, &e1, &e2, &w);
                for v in face {
                    g[v as usize].z += de_dv6 * n.z;
                }
            }
        }
        (0.5 * self.k_v * self.v0 * r * r, Status::Ok)
    }
}
