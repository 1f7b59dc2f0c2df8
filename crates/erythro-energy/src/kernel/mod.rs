//! The fused evaluation kernel: every enabled term in three passes over flat, padded arrays.
//!
//! The chain rule runs through each face's unnormalised normal N_f = (b - a) x (c - a):
//! bending, both area terms and the volume term depend on the positions only through the
//! N_f (and, for bending and volume, the edge lengths and z), so their gradients are first
//! gathered into one vector W_f = dE/dN_f per face and then turned into corner gradients
//! with two cross products. Stretching and the bending prefactor depend on the edge length
//! L_e; their gradient s_e (x_a - x_b) with s_e = (dE/dL_e) / L_e is handed to the faces
//! too (each of an edge's two faces adds half of it, from the side vectors it has anyway),
//! so that only the face pass scatters into the gradient.
//!
//! - Pass 1 (faces): normals, areas, prism-volume pieces and the local-area energy.
//! - Pass 2 (edges): stretching, the bending energy, s_e and dE_B/d(n1.n2) per edge.
//! - Pass 3 (faces): W_f, the corner gradients and the edges' share, added per corner.
//!
//! Layout, for speed (`docs/model.md`, "Kernel"): positions, normals and gradients are
//! copied into 32-byte `[x, y, z, pad]` records so that one vector load fetches a point;
//! faces and edges are padded to blocks of [`LANES`] with zero-geometry ghosts. On x86-64
//! each pass exists twice: the portable code here, and AVX2 + FMA code in `avx2`, chosen
//! at run time when the CPU has those features. The two agree to round-off (tested in
//! `tests/isa.rs`).
//!
//! The parallel path runs the same passes on contiguous block ranges, each range adding
//! into its own gradient buffer, then sums the buffers per vertex.

use crate::reference::ReferenceState;
use crate::status::{Evaluation, Status, TermEnergies};
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{NO_FACE, TriMesh};
use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// A hinge with n1.n2 at or below `-1 + FOLD_TOLERANCE` is folded (Status::FoldedHinge).
///
/// Dimensionless; 1e-6 is a dihedral angle within 1.4e-3 rad of a full fold. The bending
/// energy then uses `1 + n1.n2 = FOLD_TOLERANCE`, so every number stays finite.
pub const FOLD_TOLERANCE: f64 = 1e-6;

/// A face is degenerate when |N|^2 <= DEGENERATE_SIN2 |b - a|^2 |c - a|^2 (sin^2 of its angle
/// at corner a), dimensionless; its normal is then treated as zero.
pub const DEGENERATE_SIN2: f64 = 1e-24;

/// Faces and edges are processed in blocks of this many (the f64 lanes of an AVX2 register).
const LANES: usize = 4;

/// A point or vector as `[x, y, z, pad]`: one aligned 32-byte load.
type V4 = [f64; 4];

#[inline(always)]
fn sub(a: V4, b: V4) -> V4 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

#[inline(always)]
fn add(a: V4, b: V4) -> V4 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

#[inline(always)]
fn scale(a: V4, s: f64) -> V4 {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s]
}

#[inline(always)]
fn cross(a: V4, b: V4) -> V4 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
        0.0,
    ]
}

#[inline(always)]
fn dot3(a: V4, b: V4) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// 32-byte aligned record, so that a load never splits a cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
pub(crate) struct Rec(V4);

/// Topology and reference state in flat arrays, padded to whole blocks, built once per model.
#[derive(Debug)]
pub(crate) struct Prepared {
    pub n_vertices: usize,
    n_faces: usize,
    /// Per face: corners, side edges and neighbours.
    faces: Vec<FaceTopo>,
    /// Reference face areas A_n0 (m^2) and their inverses; 0 for ghosts.
    a0: Vec<f64>,
    inv_a0: Vec<f64>,
    /// The mesh edges `[a, b]` (a < b) in topology order, unpadded (the passes need only
    /// the faces on each side).
    edges: Vec<[u32; 2]>,
    /// Faces on the two sides; f2 = f1 on a boundary edge, (0, 0) for ghosts.
    edge_f: Vec<[u32; 2]>,
    /// Rest lengths L0 (m); 0 for ghosts.
    l0: Vec<f64>,
    /// 1 for an interior edge (a hinge), 0 on the boundary and for ghosts.
    interior: Vec<f64>,
    /// Share of s_e each adjacent face adds: 1/2 inside, 1 on the boundary.
    share: Vec<f64>,
    /// Where pass 1 leaves each edge's squared length: the slot of a side of its first face
    /// in the workspace's `side_l2` (see [`side_slot`]); ghosts name the zero block.
    edge_side: Vec<u32>,
    pub hinge_of_edge: Vec<u32>,
    pub reference: ReferenceState,
}

/// Connectivity of one face.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceTopo {
    /// Corners, CCW; ghosts are (0, 0, 0).
    v: [u32; 3],
    /// Edges of the sides (v0,v1), (v1,v2), (v2,v0); ghosts name the always-zero block.
    e: [u32; 3],
    /// Slot of the face across each side; the face itself on a boundary side (and ghosts).
    nb: [u32; 3],
}

/// Lanes of an edge's record in [`Workspace`]'s `hinges`.
const H_DEDC: usize = 0;
const H_CD: usize = 1;
const H_S: usize = 2;

fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// Slot of side `k` of face `f` in `side_l2`: per block of four faces, the four faces'
/// side 0, then their side 1, then their side 2, so that pass 1 stores three vectors.
/// Sides are (v0,v1), (v1,v2), (v2,v0).
fn side_slot(f: usize, k: usize) -> usize {
    (f / LANES) * 3 * LANES + k * LANES + f % LANES
}

impl Prepared {
    pub fn new(mesh: &TriMesh, reference: ReferenceState) -> Self {
        let topo = mesh.topology();
        let nf = mesh.n_faces();
        let ne = topo.edges().len();
        let (nf_pad, ne_pad) = (padded(nf), padded(ne));
        let zero_slot = ne_pad as u32;

        let mut edge_f = vec![[0u32; 2]; ne_pad];
        let mut l0 = vec![0.0; ne_pad];
        let mut interior = vec![0.0; ne_pad];
        let mut share = vec![0.0; ne_pad];
        for (e, &[f1, f2]) in topo.edge_faces().iter().enumerate() {
            l0[e] = reference.edge_lengths()[e];
            if f2 == NO_FACE {
                edge_f[e] = [f1, f1];
                share[e] = 1.0;
            } else {
                edge_f[e] = [f1, f2];
                interior[e] = 1.0;
                share[e] = 0.5;
            }
        }

        let mut faces: Vec<FaceTopo> = (0..nf_pad as u32)
            .map(|j| FaceTopo {
                v: [0; 3],
                e: [zero_slot; 3],
                nb: [j; 3],
            })
            .collect();
        let mut a0 = vec![0.0; nf_pad];
        let mut inv_a0 = vec![0.0; nf_pad];
        for (f, (&v, &es)) in mesh.faces().iter().zip(topo.face_edges()).enumerate() {
            faces[f] = FaceTopo {
                v,
                e: es,
                nb: es.map(|ei| {
                    let [f1, f2] = edge_f[ei as usize];
                    if f1 == f as u32 { f2 } else { f1 }
                }),
            };
            a0[f] = reference.face_areas()[f];
            inv_a0[f] = 1.0 / a0[f];
        }
        let mut edge_side = vec![(3 * nf_pad) as u32; ne_pad];
        for (f, es) in topo.face_edges().iter().enumerate() {
            for (k, &e) in es.iter().enumerate() {
                if edge_f[e as usize][0] == f as u32 {
                    edge_side[e as usize] = side_slot(f, k) as u32;
                }
            }
        }
        let mut hinge_of_edge = vec![u32::MAX; ne];
        for (h, &e) in topo.hinge_edges().iter().enumerate() {
            hinge_of_edge[e as usize] = h as u32;
        }
        Self {
            n_vertices: mesh.n_vertices(),
            n_faces: nf,
            faces,
            a0,
            inv_a0,
            edges: topo.edges().to_vec(),
            edge_f,
            l0,
            interior,
            share,
            edge_side,
            hinge_of_edge,
            reference,
        }
    }

    /// The mesh edges `[a, b]`, a < b, in topology order.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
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

    fn needs_edges(&self) -> bool {
        self.k_b > 0.0 || self.k_s > 0.0
    }
}

/// Scratch memory of an evaluation, sized for one model: reuse it, so that evaluations
/// allocate nothing.
///
/// Made by [`crate::Model::workspace`]. A workspace of another size is resized on first use.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// Positions (m) as records.
    x4: Vec<Rec>,
    /// Per face (padded): unit normal `[nx, ny, nz, 0]`, zero on degenerate faces and ghosts.
    normals: Vec<Rec>,
    /// 1/|N| (1/m^2), zero on degenerate faces and ghosts.
    inv_len: Vec<f64>,
    /// N_z (m^2).
    nz: Vec<f64>,
    /// Squared side lengths (m^2) of the faces (see [`side_slot`]), then one zero block.
    side_l2: Vec<f64>,
    /// K_a (A_n - A_n0) / A_n0 / 2 (J/m^2): the local-area part of dE/dA_n, halved.
    q: Vec<f64>,
    /// Per edge (padded, then one zero block that ghost faces name): the record
    /// `[dE_B/dc (J), c dE_B/dc (J), (dE/dL)/L times the face's share (J/m^2), 0]`,
    /// c = n1.n2 (lanes H_DEDC, H_CD, H_S).
    hinges: Vec<Rec>,
    /// Scratch of the AVX2 pass 3, which runs as two loops: W_f = dE/dN_f (J/m^2) per face,
    /// then each face's three side values s_e (J/m^2); 2 x faces records.
    wbuf: Vec<Rec>,
    /// Gradient accumulators (J/m): one for the serial path, one per chunk for rayon.
    partials: Vec<Vec<Rec>>,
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
        let (nf, ne, nv) = (prep.faces.len(), prep.edge_f.len(), prep.n_vertices);
        if self.x4.len() != nv {
            self.x4 = vec![Rec::default(); nv];
        }
        if self.normals.len() != nf {
            self.normals = vec![Rec::default(); nf];
            self.inv_len = vec![0.0; nf];
            self.nz = vec![0.0; nf];
            self.side_l2 = vec![0.0; 3 * nf + LANES];
            self.q = vec![0.0; nf];
            self.wbuf = vec![Rec::default(); 2 * nf];
        }
        if self.hinges.len() != ne + LANES {
            self.hinges = vec![Rec::default(); ne + LANES];
        }
        let k = if parallel {
            rayon::current_num_threads().max(2)
        } else {
            1
        };
        if self.partials.len() < k || self.partials.iter().any(|p| p.len() != nv) {
            self.partials = vec![vec![Rec::default(); nv]; k];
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

/// The per-face outputs of pass 1 for one range of faces.
pub(crate) struct FaceOut<'a> {
    pub normals: &'a mut [Rec],
    /// Three entries per face, laid out by [`side_slot`] relative to the range's start.
    pub side_l2: &'a mut [f64],
    pub inv_len: &'a mut [f64],
    pub nz: &'a mut [f64],
    pub q: &'a mut [f64],
}

/// The per-face inputs of pass 3.
#[derive(Clone, Copy)]
pub(crate) struct FaceIn<'a> {
    pub normals: &'a [Rec],
    pub inv_len: &'a [f64],
    pub nz: &'a [f64],
    pub q: &'a [f64],
}

/// The per-edge outputs of pass 2 for one range of edges.
pub(crate) struct EdgeOut<'a> {
    pub hinges: &'a mut [Rec],
}

/// The per-edge inputs of pass 3.
#[derive(Clone, Copy)]
pub(crate) struct EdgeIn<'a> {
    pub hinges: &'a [Rec],
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceSums {
    pub area: f64,
    /// Six times the prism volume.
    pub volume6: f64,
    /// Sum of A_n0 ((A_n - A_n0)/A_n0)^2 (m^2).
    pub local: f64,
    pub degenerate: usize,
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
pub(crate) struct EdgeSums {
    /// Sum of (L - L0)^2 (m^2).
    pub stretch: f64,
    /// Sum of L (1 - c)/(1 + c) (m).
    pub bend: f64,
    pub min_c: f64,
    pub min_c_edge: usize,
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

/// What pass 3 needs besides the per-face and per-edge records.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GradCoeffs {
    /// dE_A/dA / 2 (J/m^2).
    pub half_de_da: f64,
    /// dE_V/dV / 6 (J/m^3).
    pub de_dv6: f64,
    pub area_terms: bool,
    pub bending: bool,
    pub volume: bool,
    pub edges: bool,
}

/// Pass 1 (baseline ISA) over the faces from `start` on: normals, 1/|N|, areas, prism
/// volume pieces and the local-area energy.
fn face_pass_base(
    prep: &Prepared,
    k_local: f64,
    x4: &[Rec],
    start: usize,
    out: FaceOut<'_>,
) -> FaceSums {
    let n = out.normals.len();
    let mut sums = FaceSums::ZERO;
    let it = out
        .normals
        .iter_mut()
        .zip(out.inv_len.iter_mut())
        .zip(out.nz.iter_mut().zip(out.q.iter_mut()))
        .zip(&prep.faces[start..start + n])
        .zip(
            prep.a0[start..start + n]
                .iter()
                .zip(&prep.inv_a0[start..start + n]),
        );
    for (f, ((((o_n, o_inv), (o_nz, o_q)), t), (&a0, &inv_a0))) in it.enumerate() {
        let [ia, ib, ic] = t.v;
        let pa = x4[ia as usize].0;
        let pb = x4[ib as usize].0;
        let pc = x4[ic as usize].0;
        let e1 = sub(pb, pa);
        let e2 = sub(pc, pa);
        let v = cross(e1, e2);
        let len2 = dot3(v, v);
        let (l1, l3) = (dot3(e1, e1), dot3(e2, e2));
        let e3 = sub(e2, e1);
        out.side_l2[side_slot(f, 0)] = l1;
        out.side_l2[side_slot(f, 1)] = dot3(e3, e3);
        out.side_l2[side_slot(f, 2)] = l3;
        let threshold = DEGENERATE_SIN2 * l1 * l3;
        let len = len2.sqrt();
        let inv = if len2 > threshold { 1.0 / len } else { 0.0 };
        // NaN coordinates are not a degenerate face: they surface as Status::NonFinite.
        if len2 <= threshold && start + f < prep.n_faces {
            sums.degenerate = sums.degenerate.min(start + f);
        }
        *o_n = Rec([v[0] * inv, v[1] * inv, v[2] * inv, 0.0]);
        *o_inv = inv;
        *o_nz = v[2];
        let a = 0.5 * len;
        let r = (a - a0) * inv_a0;
        *o_q = 0.5 * k_local * r;
        sums.area += a;
        // Prism construction (Eqs 11-12): signed projected xy area N_z / 2 times mean z.
        sums.volume6 += v[2] * (pa[2] + pb[2] + pc[2]);
        sums.local += a0 * r * r;
    }
    sums
}

/// Pass 2 (baseline ISA) over the edges from `start` on: stretching and bending sums and
/// each edge's s, dE_B/dc and c dE_B/dc.
fn edge_pass_base(
    prep: &Prepared,
    k: &Coeffs,
    side_l2: &[f64],
    normals: &[Rec],
    start: usize,
    out: EdgeOut<'_>,
) -> EdgeSums {
    let n = out.hinges.len();
    let mut sums = EdgeSums::ZERO;
    let it = out
        .hinges
        .iter_mut()
        .zip(
            prep.edge_side[start..start + n]
                .iter()
                .zip(&prep.edge_f[start..start + n]),
        )
        .zip(
            prep.l0[start..start + n]
                .iter()
                .zip(&prep.interior[start..start + n]),
        )
        .zip(&prep.share[start..start + n]);
    for (e, (((o_h, (&side, &[f1, f2])), (&l0, &interior)), &share)) in it.enumerate() {
        let l2 = side_l2[side as usize];
        let c = dot3(normals[f1 as usize].0, normals[f2 as usize].0);
        let len = l2.sqrt();
        let inv_len = if l2 > 0.0 { 1.0 / len } else { 0.0 };
        let dl = len - l0;
        sums.stretch += dl * dl;
        let cp = (1.0 + c).max(FOLD_TOLERANCE);
        let inv_cp = 1.0 / cp;
        // (1 - c)/(1 + c) = (2 - cp)/cp
        let f = (2.0 - cp) * inv_cp * interior;
        sums.bend += len * f;
        let dedl = k.k_s * dl + 0.5 * k.k_b * f;
        // d/dc of 1/2 K_B L (1 - c)/(1 + c) = -K_B L / (1 + c)^2
        let dedc = -k.k_b * len * inv_cp * inv_cp * interior;
        let mut rec = [0.0; 4];
        rec[H_DEDC] = dedc;
        rec[H_CD] = dedc * c;
        rec[H_S] = dedl * inv_len * share;
        *o_h = Rec(rec);
        if interior > 0.0 && c < sums.min_c {
            sums.min_c = c;
            sums.min_c_edge = start + e;
        }
    }
    sums
}

/// Pass 3 (baseline ISA) over faces `range`: W_f, the corner gradients and the edges'
/// share, added to `grad`.
#[allow(clippy::too_many_arguments)]
fn face_grad_pass_base(
    prep: &Prepared,
    gc: &GradCoeffs,
    x4: &[Rec],
    fi: FaceIn<'_>,
    ei: EdgeIn<'_>,
    range: std::ops::Range<usize>,
    // The AVX2 pass's scratch; one loop here needs none.
    _wbuf: &mut [Rec],
    grad: &mut [Rec],
) {
    for f in range {
        let t = &prep.faces[f];
        let [ia, ib, ic] = t.v.map(|v| v as usize);
        let h = t.e.map(|e| ei.hinges[e as usize].0);
        let pa = x4[ia].0;
        let pb = x4[ib].0;
        let pc = x4[ic].0;
        let e1 = sub(pb, pa);
        let e2 = sub(pc, pa);
        let n = fi.normals[f].0;
        let mut w = [0.0; 4];
        if gc.area_terms {
            // dA_f/dN_f = n / 2
            w = scale(n, gc.half_de_da + fi.q[f]);
        }
        if gc.bending {
            // dc/dN_1 = (n_2 - c n_1) / |N_1|, summed over the three sides:
            // sum(dE/dc n_other) - n sum(dE/dc c).
            let nb = t.nb.map(|g| fi.normals[g as usize].0);
            let sum_n = add(
                add(scale(nb[0], h[0][H_DEDC]), scale(nb[1], h[1][H_DEDC])),
                scale(nb[2], h[2][H_DEDC]),
            );
            let sum_c = h[0][H_CD] + h[1][H_CD] + h[2][H_CD];
            w = add(w, scale(sub(sum_n, scale(n, sum_c)), fi.inv_len[f]));
        }
        let mut dz = 0.0;
        if gc.volume {
            // V_f = N_z (z_a + z_b + z_c) / 6
            w[2] += gc.de_dv6 * (pa[2] + pb[2] + pc[2]);
            dz = gc.de_dv6 * fi.nz[f];
        }
        // d(W . (e1 x e2)) = (e2 x W) . de1 + (W x e1) . de2
        let mut gb = cross(e2, w);
        let mut gcc = cross(w, e1);
        let mut ga = scale(add(gb, gcc), -1.0);
        if gc.edges {
            // The face's share of s_e (x_a - x_b) for the sides (v0,v1), (v1,v2), (v2,v0).
            let t0 = scale(e1, h[0][H_S]);
            let t1 = scale(sub(e1, e2), h[1][H_S]);
            let t2 = scale(e2, h[2][H_S]);
            ga = sub(ga, add(t0, t2));
            gb = add(gb, add(t0, t1));
            gcc = sub(add(gcc, t2), t1);
        }
        ga[2] += dz;
        gb[2] += dz;
        gcc[2] += dz;
        grad[ia].0 = add(grad[ia].0, ga);
        grad[ib].0 = add(grad[ib].0, gb);
        grad[ic].0 = add(grad[ic].0, gcc);
    }
}

/// `true` when the AVX2 copies of the passes run: the CPU has AVX2 and FMA, and
/// [`force_baseline`] has not switched them off.
fn use_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !FORCE_BASELINE.load(std::sync::atomic::Ordering::Relaxed)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

static FORCE_BASELINE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Makes every later evaluation in this process use the baseline-ISA passes (`true`) or
/// the fastest the CPU has (`false`, the default), for tests and benchmarks that compare
/// the two. The AVX2 passes use fused multiply-adds and another summation order, so the
/// two agree to round-off (about 1e-15 relative), not bit for bit.
#[doc(hidden)]
pub fn force_baseline(on: bool) {
    FORCE_BASELINE.store(on, std::sync::atomic::Ordering::Relaxed);
}

// The only unsafe code in erythro: calling the `#[target_feature]` passes of `avx2`, which
// is sound exactly when the CPU has those features; `use_avx2` checks them just before.

#[allow(unsafe_code)]
fn face_pass(
    prep: &Prepared,
    k_local: f64,
    x4: &[Rec],
    start: usize,
    out: FaceOut<'_>,
) -> FaceSums {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: the CPU has AVX2 and FMA (use_avx2 checked them).
        return unsafe { avx2::face_pass(prep, k_local, x4, start, out) };
    }
    face_pass_base(prep, k_local, x4, start, out)
}

#[allow(unsafe_code)]
fn edge_pass(
    prep: &Prepared,
    k: &Coeffs,
    side_l2: &[f64],
    normals: &[Rec],
    start: usize,
    out: EdgeOut<'_>,
) -> EdgeSums {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: the CPU has AVX2 and FMA (use_avx2 checked them).
        return unsafe { avx2::edge_pass(prep, k, side_l2, normals, start, out) };
    }
    edge_pass_base(prep, k, side_l2, normals, start, out)
}

#[allow(unsafe_code, clippy::too_many_arguments)]
fn face_grad_pass(
    prep: &Prepared,
    gc: &GradCoeffs,
    x4: &[Rec],
    fi: FaceIn<'_>,
    ei: EdgeIn<'_>,
    range: std::ops::Range<usize>,
    wbuf: &mut [Rec],
    grad: &mut [Rec],
) {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: the CPU has AVX2 and FMA (use_avx2 checked them).
        return unsafe { avx2::face_grad_pass(prep, gc, x4, fi, ei, range, wbuf, grad) };
    }
    face_grad_pass_base(prep, gc, x4, fi, ei, range, wbuf, grad)
}

/// Chunk length (a whole number of blocks) to split `n` padded items into `k` parts.
fn chunk_len(n: usize, k: usize) -> usize {
    padded(n.div_ceil(k).max(1))
}

/// Evaluates the terms of `k` at `x`. With `grad`, adds dE/dx (J/m) into it.
pub(crate) fn evaluate(
    prep: &Prepared,
    k: &Coeffs,
    x: &[Point3<f64>],
    grad: Option<(&mut [Vector3<f64>], GradMode)>,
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
    if let Some((g, _)) = &grad {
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
    let needs_edges = k.needs_edges();
    let nf = prep.faces.len();
    let ne = prep.edge_f.len();
    let np = ws.partials.len();

    for (q, p) in ws.x4.iter_mut().zip(x) {
        *q = Rec([p.x, p.y, p.z, 0.0]);
    }
    let x4 = &ws.x4;

    // Pass 1 also leaves the side lengths that pass 2 needs.
    let fs = if !(needs_faces || needs_edges) {
        FaceSums::ZERO
    } else if parallel {
        let cs = chunk_len(nf, np);
        ws.normals
            .par_chunks_mut(cs)
            .zip(ws.side_l2[..3 * nf].par_chunks_mut(3 * cs))
            .zip(ws.inv_len.par_chunks_mut(cs))
            .zip(ws.nz.par_chunks_mut(cs).zip(ws.q.par_chunks_mut(cs)))
            .enumerate()
            .map(|(c, (((normals, side_l2), inv_len), (nz, q)))| {
                let out = FaceOut {
                    normals,
                    side_l2,
                    inv_len,
                    nz,
                    q,
                };
                face_pass(prep, k.k_local, x4, c * cs, out)
            })
            .reduce(|| FaceSums::ZERO, FaceSums::merge)
    } else {
        let out = FaceOut {
            normals: &mut ws.normals,
            side_l2: &mut ws.side_l2[..3 * nf],
            inv_len: &mut ws.inv_len,
            nz: &mut ws.nz,
            q: &mut ws.q,
        };
        face_pass(prep, k.k_local, x4, 0, out)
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

    let (normals, side_l2) = (&ws.normals, &ws.side_l2);
    let es = if !needs_edges {
        EdgeSums::ZERO
    } else if parallel {
        let cs = chunk_len(ne, np);
        ws.hinges[..ne]
            .par_chunks_mut(cs)
            .enumerate()
            .map(|(c, hinges)| edge_pass(prep, k, side_l2, normals, c * cs, EdgeOut { hinges }))
            .reduce(|| EdgeSums::ZERO, EdgeSums::merge)
    } else {
        let out = EdgeOut {
            hinges: &mut ws.hinges[..ne],
        };
        edge_pass(prep, k, side_l2, normals, 0, out)
    };
    if k.k_s > 0.0 {
        energies.e_s = 0.5 * k.k_s * es.stretch;
    }
    if k.k_b > 0.0 {
        energies.e_b = 0.5 * k.k_b * es.bend;
    }

    let mut gradient_finite = true;
    if let Some((grad, mode)) = grad {
        let gc = GradCoeffs {
            half_de_da: 0.5 * de_da,
            de_dv6: de_dv / 6.0,
            area_terms: k.k_area > 0.0 || k.k_local > 0.0,
            bending: k.k_b > 0.0,
            volume: k.k_v > 0.0,
            edges: needs_edges,
        };
        let fi = FaceIn {
            normals: &ws.normals,
            inv_len: &ws.inv_len,
            nz: &ws.nz,
            q: &ws.q,
        };
        let ei = EdgeIn { hinges: &ws.hinges };
        if parallel {
            let cf = chunk_len(nf, np);
            ws.partials
                .par_iter_mut()
                .zip(ws.wbuf.par_chunks_mut(2 * cf))
                .enumerate()
                .for_each(|(c, (g, wbuf))| {
                    g.fill(Rec::default());
                    let range = c * cf..c * cf + wbuf.len() / 2;
                    face_grad_pass(prep, &gc, x4, fi, ei, range, wbuf, g);
                });
            let partials = &ws.partials;
            let cv = chunk_len(prep.n_vertices, np);
            gradient_finite = grad
                .par_chunks_mut(cv)
                .enumerate()
                .map(|(c, out)| {
                    let s = c * cv;
                    if mode == GradMode::Overwrite {
                        out.fill(Vector3::zeros());
                    }
                    for p in partials {
                        for (o, q) in out.iter_mut().zip(&p[s..]) {
                            *o += Vector3::new(q.0[0], q.0[1], q.0[2]);
                        }
                    }
                    all_finite(out)
                })
                .reduce(|| true, |a, b| a && b);
        } else {
            let g = &mut ws.partials[0];
            g.fill(Rec::default());
            face_grad_pass(prep, &gc, x4, fi, ei, 0..nf, &mut ws.wbuf, g);
            // The write-back also checks that every entry is finite: x * 0 is 0 for a
            // finite x and NaN otherwise, so the probe stays 0 exactly when all are.
            let mut probe = 0.0;
            for (o, q) in grad.iter_mut().zip(g.iter()) {
                let v = Vector3::new(q.0[0], q.0[1], q.0[2]);
                *o = if mode == GradMode::Overwrite {
                    v
                } else {
                    *o + v
                };
                probe += o.x * 0.0 + o.y * 0.0 + o.z * 0.0;
            }
            gradient_finite = probe == 0.0;
        }
    }

    let status = if needs_faces && fs.degenerate != usize::MAX {
        Status::DegenerateFace {
            face: fs.degenerate,
        }
    } else if k.k_b > 0.0 && es.min_c <= -1.0 + FOLD_TOLERANCE {
        Status::FoldedHinge {
            hinge: prep.hinge_of_edge[es.min_c_edge] as usize,
            cos: es.min_c,
        }
    } else if !(energies.total().is_finite() && gradient_finite) {
        Status::NonFinite
    } else {
        Status::Ok
    };
    Evaluation { energies, status }
}

/// Whether [`evaluate`] overwrites the caller's gradient buffer or adds to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GradMode {
    Overwrite,
    Accumulate,
}

/// `true` when every entry of `g` is finite.
fn all_finite(g: &[Vector3<f64>]) -> bool {
    g.iter()
        .all(|v| v.x.is_finite() && v.y.is_finite() && v.z.is_finite())
}
