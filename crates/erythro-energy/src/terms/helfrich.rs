//! E_H, Helfrich bending with spontaneous curvature in Juelicher's discretisation,
//! reference implementation.

use super::{
    Energy, Workspace, add_normal_gradient, check_modulus, face_normal, face_sides, is_degenerate,
};
use crate::error::EnergyError;
use crate::status::Status;
use bytemuck::Zeroable;
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Helfrich bending energy with spontaneous curvature C0 (Helfrich 1973), discretised after
/// Juelicher (1996) as in Mirheo and Mem3DG:
///
/// `E_H = 2 kappa sum_v A_v (H_v - C0/2)^2`, with `H_v = M_v / A_v`,
///
/// `M_v = 1/4 sum_{edges e at v} l_e theta_e` the integrated mean curvature of vertex v
/// (each edge's `1/2 l_e theta_e` shared by its two vertices), `theta_e` the signed dihedral
/// angle between the outward normals of the edge's two faces (positive where the surface is
/// convex), `l_e` the edge's length, and `A_v = 1/3 sum_{faces f at v} A_f` the barycentric
/// vertex area. `kappa` is the bending rigidity (J), `C0` the spontaneous curvature (1/m;
/// H = 1/R on a sphere of radius R, so a sphere has `E_H = 8 pi kappa (1 - C0 R/2)^2`).
///
/// Gradient: with `c = C0/2`, `dE/dM_v = 4 kappa (M_v - c A_v) / A_v` and
/// `dE/dA_v = -2 kappa (M_v^2 - c^2 A_v^2) / A_v^2`. The angle depends on the positions only
/// through the unit normals (both are perpendicular to the edge): rotating n2 about the unit
/// edge vector e by d turns theta by d, so `dtheta/dN_2 = (e x n_2) / |N_2|` and
/// `dtheta/dN_1 = -(e x n_1) / |N_1|`. A degenerate face has no normal: its hinges see
/// n = 0 and its area term no force, and the status names it.
#[derive(Debug, Clone)]
pub struct Helfrich {
    kappa: f64,
    c0: f64,
    faces: Vec<[u32; 3]>,
    /// Per hinge (in `Topology::hinges` order): its edge's vertices i, j and the faces
    /// (i, j, k) and (j, i, l) on its two sides.
    hinges: Vec<[u32; 4]>,
    n_vertices: usize,
}

/// Per face: the unit normal, 1/|N| (1/m^2) and dE/dN (J/m^2).
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct FaceScratch {
    n: [f64; 3],
    inv_len: f64,
    w: [f64; 3],
}

/// Per vertex: A_v (m^2) and M_v (m), then dE/dA_v (J/m^2) and dE/dM_v (J/m).
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct VertexScratch {
    area: f64,
    m: f64,
}

/// Per hinge, from the curvature pass for the gradient pass: the unit edge vector e (from i
/// to j), the length l (m) and the dihedral angle theta (rad); all 0 for an edge of zero
/// length, which has no direction.
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct HingeScratch {
    e: [f64; 3],
    l: f64,
    theta: f64,
}

const FACE: usize = size_of::<FaceScratch>() / size_of::<f64>();
const VERTEX: usize = size_of::<VertexScratch>() / size_of::<f64>();
const HINGE: usize = size_of::<HingeScratch>() / size_of::<f64>();

impl Helfrich {
    /// The Helfrich energy of `mesh` (closed or not; only interior edges bend) with bending
    /// rigidity `kappa` (J, positive; a red cell's about 2e-19) and spontaneous curvature
    /// `c0` (1/m, finite; 0 for a symmetric bilayer).
    pub fn new(mesh: &TriMesh, kappa: f64, c0: f64) -> Result<Self, EnergyError> {
        if !(kappa > 0.0 && kappa.is_finite()) {
            return Err(EnergyError::InvalidModulus {
                name: "kappa",
                value: kappa,
            });
        }
        if !c0.is_finite() {
            return Err(EnergyError::InvalidModulus {
                name: "C0",
                value: c0,
            });
        }
        let topo = mesh.topology();
        let hinges = (topo.hinge_edges().iter().zip(topo.hinges()))
            .map(|(&e, h)| {
                let [f1, f2] = topo.edge_faces()[e as usize];
                // Which of the edge's faces is (i, j, k): the one with k as a corner.
                let has_k = mesh.faces()[f1 as usize].contains(&h.k);
                let (f1, f2) = if has_k { (f1, f2) } else { (f2, f1) };
                [h.i, h.j, f1, f2]
            })
            .collect();
        Ok(Self {
            kappa: check_modulus("kappa", kappa)?,
            c0,
            faces: mesh.faces().to_vec(),
            hinges,
            n_vertices: mesh.n_vertices(),
        })
    }

    /// The bending rigidity kappa (J).
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// The spontaneous curvature C0 (1/m).
    pub fn c0(&self) -> f64 {
        self.c0
    }

    /// The signed dihedral angle theta (rad) of a hinge from its unit normals and the unit
    /// vector along its edge, from i to j.
    fn angle(n1: &Vector3<f64>, n2: &Vector3<f64>, e: &Vector3<f64>) -> f64 {
        n1.cross(n2).dot(e).atan2(n1.dot(n2))
    }
}

impl Energy for Helfrich {
    fn name(&self) -> &str {
        "E_H"
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        grad: Option<&mut [Vector3<f64>]>,
        ws: &mut Workspace,
    ) -> (f64, Status) {
        let (nf, nv) = (self.faces.len(), self.n_vertices);
        let nh = self.hinges.len();
        let scratch = ws.scratch(FACE * nf + VERTEX * nv + HINGE * nh);
        let (fs, rest) = scratch.split_at_mut(FACE * nf);
        let (vs, hs) = rest.split_at_mut(VERTEX * nv);
        let fs: &mut [FaceScratch] = bytemuck::cast_slice_mut(fs);
        let vs: &mut [VertexScratch] = bytemuck::cast_slice_mut(vs);
        let hs: &mut [HingeScratch] = bytemuck::cast_slice_mut(hs);
        vs.fill(VertexScratch { area: 0.0, m: 0.0 });
        let mut status = Status::Ok;
        // Faces: unit normals and the barycentric vertex areas.
        for (f, (s, &face)) in fs.iter_mut().zip(&self.faces).enumerate() {
            let (n, e1, e2) = face_normal(x, face);
            let len = n.norm();
            let inv_len = if is_degenerate(&n, &e1, &e2) {
                status = status.and(Status::DegenerateFace { face: f });
                0.0
            } else {
                1.0 / len
            };
            *s = FaceScratch {
                n: (n * inv_len).into(),
                inv_len,
                w: [0.0; 3],
            };
            for v in face {
                vs[v as usize].area += len / 6.0;
            }
        }
        // Hinges: the integrated mean curvature of their two vertices.
        let normals = |fs: &[FaceScratch], f1: u32, f2: u32| {
            (
                Vector3::from(fs[f1 as usize].n),
                Vector3::from(fs[f2 as usize].n),
            )
        };
        for (h, &[i, j, f1, f2]) in hs.iter_mut().zip(&self.hinges) {
            let d = x[j as usize] - x[i as usize];
            let l = d.norm();
            *h = if l > 0.0 {
                let e = d / l;
                let (n1, n2) = normals(fs, f1, f2);
                let theta = Self::angle(&n1, &n2, &e);
                HingeScratch {
                    e: e.into(),
                    l,
                    theta,
                }
            } else {
                HingeScratch::zeroed()
            };
            let m = 0.25 * h.l * h.theta;
            vs[i as usize].m += m;
            vs[j as usize].m += m;
        }
        // Vertices: the energy, and its derivatives by A_v and M_v in their place.
        let c = 0.5 * self.c0;
        let mut energy = 0.0;
        for v in vs.iter_mut() {
            let (a, m) = (v.area, v.m);
            if a > 0.0 {
                energy += 2.0 * self.kappa * (m - c * a) * (m - c * a) / a;
                *v = VertexScratch {
                    area: -2.0 * self.kappa * (m * m - c * c * a * a) / (a * a),
                    m: 4.0 * self.kappa * (m - c * a) / a,
                };
            } else {
                *v = VertexScratch { area: 0.0, m: 0.0 };
            }
        }
        let Some(g) = grad else {
            return (energy, status);
        };
        // Hinges again: d(l theta)/dx through the edge length and the two normals.
        for (h, &[i, j, f1, f2]) in hs.iter().zip(&self.hinges) {
            let (e, l) = (Vector3::from(h.e), h.l);
            let (n1, n2) = normals(fs, f1, f2);
            let w = 0.25 * (vs[i as usize].m + vs[j as usize].m);
            let dl = e * (w * h.theta);
            g[j as usize] += dl;
            g[i as usize] -= dl;
            let (s1, s2) = (fs[f1 as usize].inv_len, fs[f2 as usize].inv_len);
            let w1 = e.cross(&n1) * (-w * l * s1);
            let w2 = e.cross(&n2) * (w * l * s2);
            for (f, dw) in [(f1, w1), (f2, w2)] {
                let s = &mut fs[f as usize];
                s.w = (Vector3::from(s.w) + dw).into();
            }
        }
        // Faces: the area part, dE/dA_f = 1/3 sum dE/dA_v and dA_f/dN = n / 2, then the
        // corner gradients of dE/dN.
        for (s, &face) in fs.iter().zip(&self.faces) {
            let de_da: f64 = face.iter().map(|&v| vs[v as usize].area).sum::<f64>() / 3.0;
            let w = Vector3::from(s.w) + Vector3::from(s.n) * (0.5 * de_da);
            let (e1, e2) = face_sides(x, face);
            add_normal_gradient(g, face, &e1, &e2, &w);
        }
        (energy, status)
    }
}
