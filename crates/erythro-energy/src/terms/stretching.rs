//! E_S, the edge springs (Eq 1), reference implementation.

use super::{Energy, Workspace, check_modulus};
use crate::error::EnergyError;
use crate::reference::ReferenceState;
use crate::status::Status;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Stretching energy of the edge springs, Eq 1:
///
/// `E_S = 1/2 K_S sum_edges (L - L0)^2`,
///
/// `L` the current and `L0` the reference length of each edge (m). Gradient (Eq 3) on edge
/// `(a, b)`: `dE_S/dx_a = K_S (L - L0) (x_a - x_b) / L = -dE_S/dx_b`; an edge of zero length
/// has no direction and contributes no force.
#[derive(Debug, Clone)]
pub struct Stretching {
    k_s: f64,
    edges: Vec<[u32; 2]>,
    l0: Vec<f64>,
}

impl Stretching {
    /// The springs of `mesh`'s edges with rest lengths from `reference` and spring
    /// constant `k_s` = K_S (N/m, paper value 1e-6).
    pub fn new(mesh: &TriMesh, reference: &ReferenceState, k_s: f64) -> Result<Self, EnergyError> {
        let edges = mesh.topology().edges().to_vec();
        reference.check_edges(edges.len())?;
        Ok(Self {
            k_s: check_modulus("K_S", k_s)?,
            edges,
            l0: reference.edge_lengths().to_vec(),
        })
    }

    /// Its modulus K_S (N/m).
    pub fn modulus(&self) -> f64 {
        self.k_s
    }
}

impl Energy for Stretching {
    fn name(&self) -> &str {
        "E_S"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<&mut [Vector3<f64>]>,
        _ws: &mut Workspace,
    ) -> (f64, Status) {
        let mut sum = 0.0;
        for (&[a, b], &l0) in self.edges.iter().zip(&self.l0) {
            let d = x[a as usize] - x[b as usize];
            let l = d.norm();
            sum += (l - l0) * (l - l0);
            if let Some(g) = grad.as_deref_mut()
                && l > 0.0
            {
                let f = d * (self.k_s * (l - l0) / l);
                g[a as usize] += f;
                g[b as usize] -= f;
            }
        }
        (0.5 * self.k_s * sum, Status::Ok)
    }
}
