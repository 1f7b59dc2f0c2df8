//! E_B, the dihedral bending of the hinges in the paper's working form (Eq 5), reference
//! implementation.

use super::{
    Energy, Workspace, add_normal_gradient, check_modulus, face_normal, face_sides, is_degenerate,
};
use crate::FOLD_TOLERANCE;
use crate::error::EnergyError;
use crate::status::Status;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Bending energy, Eq 5:
///
/// `E_B = 1/2 K_B sum_hinges L_e (1 - n1.n2) / (1 + n1.n2)`,
///
/// `n1`, `n2` the unit outward normals of the two faces (i, j, k) and (j, i, l) of interior
/// edge e and `L_e` its current length (m). `(1 - c) / (1 + c) = tan^2(t / 2)` with t the
/// angle between the normals: this is the paper's working form Eq 5, not the tan^2(t) of
/// Eq 4, and the reference angle is 0 (`docs/model.md`).
///
/// Gradient, with c = n1.n2: `dE_B/dL_e = 1/2 K_B (1 - c) / (1 + c)` along the edge, and
/// `dE_B/dc = -K_B L_e / (1 + c)^2` through the unnormalised normals,
/// `dc/dN_1 = (n_2 - c n_1) / |N_1|`. The factors 1 - c and 1 + c are computed as
/// |n1 - n2|^2 / 2 and |n1 + n2|^2 / 2, which do not cancel near a flat or a folded hinge. A
/// hinge with `1 + c <= FOLD_TOLERANCE` is folded: 1 + c is clamped there, so every number
/// stays finite, and the status reports the most folded hinge. A degenerate face has no normal: its hinges see n = 0, and the status
/// names the face.
#[derive(Debug, Clone)]
pub struct Bending {
    k_b: f64,
    faces: Vec<[u32; 3]>,
    /// Per hinge (in `Topology::hinges` order): its edge's vertices i, j and its two faces.
    hinges: Vec<[u32; 4]>,
}

/// Per face, what the hinge loop reads and writes: the unit normal n, 1/|N| (1/m^2) and
/// dE/dN (J/m^2).
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct FaceScratch {
    n: [f64; 3],
    inv_len: f64,
    w: [f64; 3],
}

const SCRATCH: usize = std::mem::size_of::<FaceScratch>() / std::mem::size_of::<f64>();

impl Bending {
    /// The hinges of `mesh` with bending constant `k_b` = K_B (N = J/m per unit hinge
    /// length, paper value 1e-11).
    pub fn new(mesh: &TriMesh, k_b: f64) -> Result<Self, EnergyError> {
        let topo = mesh.topology();
        let hinges = (topo.hinge_edges().iter())
            .map(|&e| {
                let [i, j] = topo.edges()[e as usize];
                let [f1, f2] = topo.edge_faces()[e as usize];
                [i, j, f1, f2]
            })
            .collect();
        Ok(Self {
            k_b: check_modulus("K_B", k_b)?,
            faces: mesh.faces().to_vec(),
            hinges,
        })
    }

    /// Its modulus K_B (N = J/m).
    pub fn modulus(&self) -> f64 {
        self.k_b
    }
}

impl Energy for Bending {
    fn name(&self) -> &str {
        "E_B"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<&mut [Vector3<f64>]>,
        ws: &mut Workspace,
    ) -> (f64, Status) {
        let scratch: &mut [FaceScratch] =
            bytemuck::cast_slice_mut(ws.scratch(SCRATCH * self.faces.len()));
        let mut status = Status::Ok;
        for (f, (s, &face)) in scratch.iter_mut().zip(&self.faces).enumerate() {
            let (n, e1, e2) = face_normal(x, face);
            let inv_len = if is_degenerate(&n, &e1, &e2) {
                status = status.and(Status::DegenerateFace { face: f });
                0.0
            } else {
                1.0 / n.norm()
            };
            *s = FaceScratch {
                n: (n * inv_len).into(),
                inv_len,
                w: [0.0; 3],
            };
        }
        let mut sum = 0.0;
        let mut most_folded = (usize::MAX, f64::INFINITY);
        for (h, &[i, j, f1, f2]) in self.hinges.iter().enumerate() {
            let (n1, n2) = (
                Vector3::from(scratch[f1 as usize].n),
                Vector3::from(scratch[f2 as usize].n),
            );
            let c = n1.dot(&n2);
            if c < most_folded.1 {
                most_folded = (h, c);
            }
            let d = x[i as usize] - x[j as usize];
            let l = d.norm();
            // 1 - c = |n1 - n2|^2 / 2 and 1 + c = |n1 + n2|^2 / 2 for unit normals: each
            // is exact where c itself would cancel (a flat or a folded hinge).
            let one_plus_c = (0.5 * (n1 + n2).norm_squared()).max(FOLD_TOLERANCE);
            // One division for 1/(1 + c) and 1/L.
            let inv = 1.0 / (one_plus_c * l);
            let inv_cp = if l > 0.0 { inv * l } else { 1.0 / one_plus_c };
            let f = 0.5 * (n1 - n2).norm_squared() * inv_cp;
            sum += l * f;
            if let Some(g) = grad.as_deref_mut() {
                if l > 0.0 {
                    let dl = d * (0.5 * self.k_b * f * inv * one_plus_c);
                    g[i as usize] += dl;
                    g[j as usize] -= dl;
                }
                let de_dc = -self.k_b * l * inv_cp * inv_cp;
                for (f, n, m) in [(f1, n1, n2), (f2, n2, n1)] {
                    let s = &mut scratch[f as usize];
                    let w = (m - n * c) * (de_dc * s.inv_len);
                    s.w = (Vector3::from(s.w) + w).into();
                }
            }
        }
        if let Some(g) = grad {
            for (s, &face) in scratch.iter().zip(&self.faces) {
                let (e1, e2) = face_sides(x, face);
                add_normal_gradient(g, face, &e1, &e2, &Vector3::from(s.w));
            }
        }
        if status.is_ok() && most_folded.1 <= -1.0 + FOLD_TOLERANCE {
            let (hinge, cos) = most_folded;
            status = Status::FoldedHinge { hinge, cos };
        }
        (0.5 * self.k_b * sum, status)
    }
}
