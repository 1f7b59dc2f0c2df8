//! The fused evaluation kernel: every enabled term in three passes over flat arrays.
//!
//! The chain rule runs through each face's unnormalised normal N_f = (b - a) x (c - a):
//! bending, both area terms and the volume term all depend on the positions only through
//! the N_f (and, for bending and volume, the edge lengths and z), so their gradients are
//! first gathered into one vector W_f = dE/dN_f per face and then turned into vertex
//! gradients with two cross products per face. Pass 1 (faces) computes the normals, areas
//! and volume pieces once; pass 2 (edges) does stretching, the bending energy and dE/dL,
//! and stores dE/dc per hinge; pass 3 (faces) gathers W_f and scatters it to the corners.
//! The parallel path runs the same passes on contiguous chunks, each chunk adding into its
//! own gradient buffer, then sums the buffers per vertex.

use crate::reference::ReferenceState;
use crate::status::{Evaluation, Status, TermEnergies};
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{NO_FACE, TriMesh};
use rayon::prelude::*;

/// A hinge with n1.n2 at or below `-1 + FOLD_TOLERANCE` is folded (Status::FoldedHinge).
///
/// Dimensionless; 1e-6 is a dihedral angle within 1.4e-3 rad of a full fold. The bending
/// energy then uses `1 + n1.n2 = FOLD_TOLERANCE`, so every number stays finite.
pub const FOLD_TOLERANCE: f64 = 1e-6;

/// A face is degenerate when |N|^2 <= DEGENERATE_SIN2 |b - a|^2 |c - a|^2 (sin^2 of its angle
/// at corner a), dimensionless; its normal is then treated as zero.
pub const DEGENERATE_SIN2: f64 = 1e-24;

/// Connectivity of one edge: its ends and the faces on its two sides.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EdgeTopo {
    pub a: u32,
    pub b: u32,
    pub f1: u32,
    /// `NO_FACE` on a boundary edge.
    pub f2: u32,
}

/// Connectivity of one face: corners, side edges and the face across each side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceTopo {
    pub v: [u32; 3],
    /// Edges of the sides (v0,v1), (v1,v2), (v2,v0).
    pub e: [u32; 3],
    /// Face across each side; the face itself on a boundary side.
    pub nb: [u32; 3],
}

/// Topology and reference state in flat arrays, built once per model.
#[derive(Debug)]
pub(crate) struct Prepared {
    pub n_vertices: usize,
    pub faces: Vec<FaceTopo>,
    pub edges: Vec<EdgeTopo>,
    pub l0: Vec<f64>,
    pub a0: Vec<f64>,
    pub inv_a0: Vec<f64>,
    pub hinge_of_edge: Vec<u32>,
    pub reference: ReferenceState,
}

impl Prepared {
    pub fn new(mesh: &TriMesh, reference: ReferenceState) -> Self {
        let topo = mesh.topology();
        let edges: Vec<EdgeTopo> = topo
            .edges()
            .iter()
            .zip(topo.edge_faces())
            .map(|(&[a, b], &[f1, f2])| EdgeTopo { a, b, f1, f2 })
            .collect();
        let faces = mesh
            .faces()
            .iter()
            .zip(topo.face_edges())
            .enumerate()
            .map(|(f, (&v, &e))| {
                let nb = e.map(|ei| {
                    let et = edges[ei as usize];
                    if et.f2 == NO_FACE {
                        f as u32
                    } else if et.f1 == f as u32 {
                        et.f2
                    } else {
                        et.f1
                    }
                });
                FaceTopo { v, e, nb }
            })
            .collect();
        let mut hinge_of_edge = vec![u32::MAX; edges.len()];
        for (h, &e) in topo.hinge_edges().iter().enumerate() {
            hinge_of_edge[e as usize] = h as u32;
        }
        let a0 = reference.face_areas().to_vec();
        let inv_a0 = a0.iter().map(|&a| 1.0 / a).collect();
        Self {
            n_vertices: mesh.n_vertices(),
            faces,
            edges,
            l0: reference.edge_lengths().to_vec(),
            a0,
            inv_a0,
            hinge_of_edge,
            reference,
        }
    }
}

/// The moduli of the terms one evaluation includes; 0 switches a term off.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Coeffs {
    pub k_s: f64,
    pub k_b: f64,
    pub k_area: f64,
    pub k_local: f64,
    pub k_v: f64,
    pub v0: f64,
}

impl Coeffs {
    fn needs_faces(&self) -> bool {
        self.k_b > 0.0 || self.k_area > 0.0 || self.k_local > 0.0 || self.k_v > 0.0
    }
}

/// Per-evaluation geometry of one face.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FaceGeo {
    /// Unit outward normal (zero on a degenerate face).
    n: Vector3<f64>,
    /// |N| = twice the area (m^2).
    len: f64,
    /// 1 / |N| (zero on a degenerate face).
    inv_len: f64,
}

/// Per-evaluation bending data of one edge: n1.n2 and dE_B/d(n1.n2).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct HingeGeo {
    c: f64,
    dedc: f64,
}

/// Scratch memory of an evaluation, sized for one model: reuse it, so that evaluations
/// allocate nothing.
///
/// Made by [`crate::Model::workspace`]. A workspace of another size is resized on first use.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    faces: Vec<FaceGeo>,
    hinges: Vec<HingeGeo>,
    partials: Vec<Vec<Vector3<f64>>>,
    area: f64,
    volume: f64,
}

impl Workspace {
    pub(crate) fn new(prep: &Prepared, parallel: bool) -> Self {
        let mut ws = Self::default();
        ws.fit(prep, parallel);
        ws
    }

    fn fit(&mut self, prep: &Prepared, parallel: bool) {
        if self.faces.len() != prep.faces.len() {
            self.faces = vec![FaceGeo::default(); prep.faces.len()];
        }
        if self.hinges.len() != prep.edges.len() {
            self.hinges = vec![HingeGeo::default(); prep.edges.len()];
        }
        if parallel {
            let k = rayon::current_num_threads().max(2);
            if self.partials.len() != k || self.partials.iter().any(|p| p.len() != prep.n_vertices)
            {
                self.partials = vec![vec![Vector3::zeros(); prep.n_vertices]; k];
            }
        }
    }

    /// Total area A (m^2) of the last evaluation that needed the faces (0 otherwise).
    pub fn last_area(&self) -> f64 {
        self.area
    }

    /// Prism volume V (m^3) of the last evaluation that needed the faces (0 otherwise).
    pub fn last_volume(&self) -> f64 {
        self.volume
    }
}

#[derive(Debug, Clone, Copy)]
struct FaceSums {
    area: f64,
    /// Six times the prism volume.
    volume6: f64,
    /// Sum of A_n0 ((A_n - A_n0)/A_n0)^2 (m^2).
    local: f64,
    degenerate: usize,
}

impl FaceSums {
    const ZERO: Self = Self {
        area: 0.0,
        volume6: 0.0,
        local: 0.0,
        degenerate: usize::MAX,
    };
    fn merge(self, o: Self) -> Self {
        Self {
            area: self.area + o.area,
            volume6: self.volume6 + o.volume6,
            local: self.local + o.local,
            degenerate: self.degenerate.min(o.degenerate),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct EdgeSums {
    /// Sum of (L - L0)^2 (m^2).
    stretch: f64,
    /// Sum of L (1 - c)/(1 + c) (m).
    bend: f64,
    min_c: f64,
    min_c_edge: usize,
}

impl EdgeSums {
    const ZERO: Self = Self {
        stretch: 0.0,
        bend: 0.0,
        min_c: f64::INFINITY,
        min_c_edge: usize::MAX,
    };
    fn merge(self, o: Self) -> Self {
        let (min_c, min_c_edge) = if o.min_c < self.min_c {
            (o.min_c, o.min_c_edge)
        } else {
            (self.min_c, self.min_c_edge)
        };
        Self {
            stretch: self.stretch + o.stretch,
            bend: self.bend + o.bend,
            min_c,
            min_c_edge,
        }
    }
}

/// Pass 1: normals, areas, prism volume pieces and the local-area energy of faces
/// `start..start + out.len()`.
fn face_pass(
    prep: &Prepared,
    k: &Coeffs,
    x: &[Point3<f64>],
    start: usize,
    out: &mut [FaceGeo],
) -> FaceSums {
    let mut s = FaceSums::ZERO;
    let tops = &prep.faces[start..start + out.len()];
    let a0s = &prep.a0[start..start + out.len()];
    let inv_a0s = &prep.inv_a0[start..start + out.len()];
    for (i, ((g, t), (&a0, &inv_a0))) in out
        .iter_mut()
        .zip(tops)
        .zip(a0s.iter().zip(inv_a0s))
        .enumerate()
    {
        let pa = x[t.v[0] as usize].coords;
        let pb = x[t.v[1] as usize].coords;
        let pc = x[t.v[2] as usize].coords;
        let e1 = pb - pa;
        let e2 = pc - pa;
        let nn = e1.cross(&e2);
        let len2 = nn.norm_squared();
        let len = len2.sqrt();
        let area = 0.5 * len;
        let threshold = DEGENERATE_SIN2 * e1.norm_squared() * e2.norm_squared();
        if len2 > threshold {
            let inv = 1.0 / len;
            *g = FaceGeo {
                n: nn * inv,
                len,
                inv_len: inv,
            };
        } else {
            *g = FaceGeo {
                n: Vector3::zeros(),
                len,
                inv_len: 0.0,
            };
            // NaN coordinates are not a degenerate face: they surface as Status::NonFinite.
            if len2 <= threshold {
                s.degenerate = s.degenerate.min(start + i);
            }
        }
        s.area += area;
        // Prism construction (Eqs 11-12): signed projected xy area N_z / 2 times mean z.
        s.volume6 += nn.z * (pa.z + pb.z + pc.z);
        if k.k_local > 0.0 {
            let r = (area - a0) * inv_a0;
            s.local += a0 * r * r;
        }
    }
    s
}

/// Pass 2: stretching and bending over edges `start..start + out.len()`; with `GRAD` it adds
/// the dE/dL forces to `grad` and stores dE_B/dc per hinge.
fn edge_pass<const GRAD: bool>(
    prep: &Prepared,
    k: &Coeffs,
    x: &[Point3<f64>],
    faces: &[FaceGeo],
    start: usize,
    out: &mut [HingeGeo],
    grad: &mut [Vector3<f64>],
) -> EdgeSums {
    let mut s = EdgeSums::ZERO;
    let tops = &prep.edges[start..start + out.len()];
    let l0s = &prep.l0[start..start + out.len()];
    let bending = k.k_b > 0.0;
    let stretching = k.k_s > 0.0;
    if !(bending || stretching) {
        // Only the face terms are on: the edges contribute nothing.
        return s;
    }
    for (i, ((h, t), &l0)) in out.iter_mut().zip(tops).zip(l0s).enumerate() {
        let d = x[t.a as usize] - x[t.b as usize];
        let l2 = d.norm_squared();
        let l = l2.sqrt();
        let mut dedl = 0.0;
        if stretching {
            let dl = l - l0;
            s.stretch += dl * dl;
            dedl += k.k_s * dl;
        }
        if bending && t.f2 != NO_FACE {
            let c = faces[t.f1 as usize].n.dot(&faces[t.f2 as usize].n);
            if c < s.min_c {
                s.min_c = c;
                s.min_c_edge = start + i;
            }
            let cp = (1.0 + c).max(FOLD_TOLERANCE);
            let inv_cp = 1.0 / cp;
            // (1 - c)/(1 + c) = (2 - cp)/cp
            let f = (2.0 - cp) * inv_cp;
            s.bend += l * f;
            if GRAD {
                dedl += 0.5 * k.k_b * f;
                // d/dc of 1/2 K_B L (1 - c)/(1 + c) = -K_B L / (1 + c)^2
                *h = HingeGeo {
                    c,
                    dedc: -k.k_b * l * inv_cp * inv_cp,
                };
            }
        } else if GRAD && bending {
            *h = HingeGeo::default();
        }
        if GRAD && l > 0.0 {
            let g = d * (dedl / l);
            grad[t.a as usize] += g;
            grad[t.b as usize] -= g;
        }
    }
    s
}

/// Pass 3: gathers W_f = dE/dN_f for faces `range` and adds its corner gradients to `grad`.
#[allow(clippy::too_many_arguments)]
fn face_grad_pass(
    prep: &Prepared,
    k: &Coeffs,
    x: &[Point3<f64>],
    faces: &[FaceGeo],
    hinges: &[HingeGeo],
    range: std::ops::Range<usize>,
    de_da: f64,
    de_dv: f64,
    grad: &mut [Vector3<f64>],
) {
    let area_terms = k.k_area > 0.0 || k.k_local > 0.0;
    let bending = k.k_b > 0.0;
    let volume = k.k_v > 0.0;
    let de_dv6 = de_dv / 6.0;
    for f in range {
        let t = &prep.faces[f];
        let g = &faces[f];
        let mut w = Vector3::zeros();
        if area_terms {
            let de_daf = de_da + k.k_local * (0.5 * g.len - prep.a0[f]) * prep.inv_a0[f];
            // dA_f/dN_f = n / 2
            w += g.n * (0.5 * de_daf);
        }
        if bending {
            // dc/dN_1 = (n_2 - c n_1) / |N_1|
            // sum over sides of dE/dc (n_other - c n) = sum(dE/dc n_other) - n sum(dE/dc c)
            let mut sum_n = Vector3::zeros();
            let mut sum_c = 0.0;
            for side in 0..3 {
                let h = hinges[t.e[side] as usize];
                sum_n += faces[t.nb[side] as usize].n * h.dedc;
                sum_c += h.dedc * h.c;
            }
            w += (sum_n - g.n * sum_c) * g.inv_len;
        }
        let [ia, ib, ic] = t.v.map(|v| v as usize);
        let pa = x[ia].coords;
        let pb = x[ib].coords;
        let pc = x[ic].coords;
        let mut dz = 0.0;
        if volume {
            // V_f = N_z (z_a + z_b + z_c) / 6
            w.z += de_dv6 * (pa.z + pb.z + pc.z);
            dz = de_dv6 * g.n.z * g.len;
        }
        let e1 = pb - pa;
        let e2 = pc - pa;
        // d(W . (e1 x e2)) = (e2 x W) . de1 + (W x e1) . de2
        let gb = e2.cross(&w);
        let gc = w.cross(&e1);
        let ga = -(gb + gc);
        grad[ia] += Vector3::new(ga.x, ga.y, ga.z + dz);
        grad[ib] += Vector3::new(gb.x, gb.y, gb.z + dz);
        grad[ic] += Vector3::new(gc.x, gc.y, gc.z + dz);
    }
}

fn chunk_len(n: usize, k: usize) -> usize {
    n.div_ceil(k).max(1)
}

/// Evaluates the terms of `k` at `x`. With `grad`, adds dE/dx (J/m) into it.
pub(crate) fn evaluate(
    prep: &Prepared,
    k: &Coeffs,
    x: &[Point3<f64>],
    grad: Option<&mut [Vector3<f64>]>,
    ws: &mut Workspace,
    parallel: bool,
) -> Evaluation {
    assert_eq!(
        x.len(),
        prep.n_vertices,
        "erythro-energy: {} positions given for a model of {} vertices",
        x.len(),
        prep.n_vertices
    );
    if let Some(g) = grad.as_deref() {
        assert_eq!(
            g.len(),
            prep.n_vertices,
            "erythro-energy: gradient buffer of {} for a model of {} vertices",
            g.len(),
            prep.n_vertices
        );
    }
    ws.fit(prep, parallel);
    let needs_faces = k.needs_faces();
    let nf = prep.faces.len();
    let ne = prep.edges.len();

    let fs = if !needs_faces {
        FaceSums::ZERO
    } else if parallel {
        let cs = chunk_len(nf, ws.partials.len());
        ws.faces
            .par_chunks_mut(cs)
            .enumerate()
            .map(|(c, out)| face_pass(prep, k, x, c * cs, out))
            .reduce(|| FaceSums::ZERO, FaceSums::merge)
    } else {
        face_pass(prep, k, x, 0, &mut ws.faces)
    };
    let a0 = prep.reference.area();
    let area = fs.area;
    let volume = fs.volume6 / 6.0;
    if needs_faces {
        ws.area = area;
        ws.volume = volume;
    }
    let mut energies = TermEnergies::default();
    let mut de_da = 0.0;
    let mut de_dv = 0.0;
    if k.k_area > 0.0 {
        let r = (area - a0) / a0;
        energies.e_area = 0.5 * k.k_area * a0 * r * r;
        de_da = k.k_area * r;
    }
    if k.k_local > 0.0 {
        energies.e_local = 0.5 * k.k_local * fs.local;
    }
    if k.k_v > 0.0 {
        let r = (volume - k.v0) / k.v0;
        energies.e_v = 0.5 * k.k_v * k.v0 * r * r;
        de_dv = k.k_v * r;
    }

    let es = match grad {
        None => {
            if parallel {
                let cs = chunk_len(ne, ws.partials.len());
                let faces = &ws.faces;
                ws.hinges
                    .par_chunks_mut(cs)
                    .enumerate()
                    .map(|(c, out)| edge_pass::<false>(prep, k, x, faces, c * cs, out, &mut []))
                    .reduce(|| EdgeSums::ZERO, EdgeSums::merge)
            } else {
                edge_pass::<false>(prep, k, x, &ws.faces, 0, &mut ws.hinges, &mut [])
            }
        }
        Some(grad) if parallel => {
            let np = ws.partials.len();
            let cs = chunk_len(ne, np);
            let faces = &ws.faces;
            let es = ws
                .hinges
                .par_chunks_mut(cs)
                .zip(ws.partials.par_iter_mut())
                .enumerate()
                .map(|(c, (out, g))| {
                    g.fill(Vector3::zeros());
                    edge_pass::<true>(prep, k, x, faces, c * cs, out, g)
                })
                .reduce(|| EdgeSums::ZERO, EdgeSums::merge);
            if needs_faces {
                let hinges = &ws.hinges;
                let cf = chunk_len(nf, np);
                ws.partials.par_iter_mut().enumerate().for_each(|(c, g)| {
                    let range = (c * cf).min(nf)..((c + 1) * cf).min(nf);
                    face_grad_pass(prep, k, x, faces, hinges, range, de_da, de_dv, g);
                });
            }
            let partials = &ws.partials;
            let cv = chunk_len(prep.n_vertices, np);
            grad.par_chunks_mut(cv).enumerate().for_each(|(c, out)| {
                let s = c * cv;
                let n = out.len();
                for p in partials {
                    for (o, q) in out.iter_mut().zip(&p[s..s + n]) {
                        *o += q;
                    }
                }
            });
            es
        }
        Some(grad) => {
            let es = edge_pass::<true>(prep, k, x, &ws.faces, 0, &mut ws.hinges, grad);
            if needs_faces {
                face_grad_pass(prep, k, x, &ws.faces, &ws.hinges, 0..nf, de_da, de_dv, grad);
            }
            es
        }
    };
    energies.e_s = 0.5 * k.k_s * es.stretch;
    energies.e_b = 0.5 * k.k_b * es.bend;

    let status = if fs.degenerate != usize::MAX {
        Status::DegenerateFace {
            face: fs.degenerate,
        }
    } else if k.k_b > 0.0 && es.min_c <= -1.0 + FOLD_TOLERANCE {
        Status::FoldedHinge {
            hinge: prep.hinge_of_edge[es.min_c_edge] as usize,
            cos: es.min_c,
        }
    } else if !energies.total().is_finite() {
        Status::NonFinite
    } else {
        Status::Ok
    };
    Evaluation { energies, status }
}

/// `NonFinite` when any gradient entry is NaN or infinite, else `status`.
pub(crate) fn check_gradient(status: Status, grad: &[Vector3<f64>]) -> Status {
    if status.is_ok()
        && !grad
            .iter()
            .all(|g| g.x.is_finite() && g.y.is_finite() && g.z.is_finite())
    {
        Status::NonFinite
    } else {
        status
    }
}
