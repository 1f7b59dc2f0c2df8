//! The fused evaluation kernel: every enabled term in three passes over blocks of eight.
//!
//! The chain rule runs through each face's unnormalised normal N_f = (b - a) x (c - a):
//! bending, both area terms and the volume term depend on the positions only through the
//! N_f (and, for bending and volume, the side lengths and z), so their gradients are
//! gathered into one vector W_f = dE/dN_f per face and turned into corner gradients with
//! two cross products. Stretching and the bending prefactor depend on the edge length
//! L_e; their gradient s_e (x_a - x_b) with s_e = (dE/dL_e) / L_e comes from the side
//! vectors the face has anyway.
//!
//! Most faces are grouped into strips of [`K`] = 4 faces in a row (`strips`), one strip per
//! lane: a strip's inner sides are done once, whole, inside the lane. Most strips are pieces
//! of snakes (`snakes`), which continue in the same lane of the next block: the side between
//! two pieces is done once too, and their shared points are read and summed once. Every
//! other edge is handled by the faces on its two sides, each with half its energy: a face
//! needs only its neighbours' normals to finish its own gradient, so no pass works per edge
//! and no pass scatters. The faces no strip takes go through per-face passes of the same
//! structure.
//!
//! - Pass 1 (strips, then faces): normals, side vectors and lengths, areas, prism-volume
//!   pieces and the local-area energy.
//! - Pass 2 (strips, then faces): the neighbours' normals, the bending and stretching energy
//!   of the sides, W_f, and the gradient each strip point or face corner receives.
//! - Pass 3 (vertices, `vertex`): each vertex adds the gradients of its strip points and
//!   corners, in scalar loops sorted by the number of them.
//!
//! Layout, for speed (`docs/model.md`, "Implementation"): strips and faces are processed
//! in blocks of [`W`] = 8 lanes, structure of arrays within a block, with zero-geometry
//! ghosts padding the last block. The passes are written once against [`lanes::Isa`] and compiled
//! per instruction set: AVX-512 or AVX2 with FMA where the CPU has them, portable code
//! otherwise (`lanes`); the variants agree to round-off (tested in `tests/parity.rs`).
//!
//! The parallel path runs the same passes on contiguous block ranges.

use crate::moduli::Moduli;
use crate::reference::ReferenceState;
use crate::status::Status;
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_mesh::{NO_FACE, TriMesh};
use lanes::{Baseline, F8, Isa, W};
use rayon::prelude::*;
use std::ops::{Add, Mul, Sub};

pub(crate) mod isa;
mod lanes;
mod snakes;
mod strips;
mod vertex;

use isa::Isa as Choice;
pub(crate) use isa::has_isa;
use strips::{K, P, StripBlock, StripTmp};
use vertex::{CHUNK, VertexSums};

/// A hinge with n1.n2 at or below `-1 + FOLD_TOLERANCE` is folded (Status::FoldedHinge).
///
/// Dimensionless; 1e-6 is a dihedral angle within 1.4e-3 rad of a full fold. The bending
/// energy then uses `1 + n1.n2 = FOLD_TOLERANCE`, so every number stays finite.
pub const FOLD_TOLERANCE: f64 = 1e-6;

/// A face is degenerate when |N|^2 <= DEGENERATE_SIN2 |b - a|^2 |c - a|^2 (sin^2 of its angle
/// at a corner a, b and c its other corners), dimensionless; its normal is then treated as
/// zero.
pub const DEGENERATE_SIN2: f64 = 1e-24;

/// Three coordinates of eight lanes.
type V3 = [F8; 3];

/// Topology and reference state in blocks of eight, built once per model.
#[derive(Debug)]
pub(crate) struct Prepared {
    pub n_vertices: usize,
    /// The blocks of strips (`strips`), which take most faces.
    strips: Vec<StripBlock>,
    /// `true` when the surface has no boundary.
    closed: bool,
    /// Where each face's normal starts in the flat normals (its x; y and z follow at W
    /// and 2 W).
    nrm_of_face: Vec<u32>,
    /// The faces no strip takes, one per lane, in blocks of eight. Per face block and
    /// corner: 3 v, the index of the corner's x in the flat positions; ghosts name vertex 0.
    corners: Vec<[[u32; W]; 3]>,
    /// Per face block and side (v0,v1), (v1,v2), (v2,v0): where the normal of the face
    /// across the side starts in the flat normals (the face itself on a boundary side and
    /// for ghosts).
    nb: Vec<[[u32; W]; 3]>,
    /// Per face block and side: the rest length L0 (m), 1 for an interior side (a hinge)
    /// and 0 otherwise, and the share of the edge's stretching the face takes (1/2 inside,
    /// 1 on the boundary, 0 for ghosts).
    l0: Vec<V3>,
    interior: Vec<V3>,
    share: Vec<V3>,
    /// Reference face areas A_n0 (m^2) and 1 / (2 A_n0) (1/m^2); 0 for ghosts.
    a0: Vec<F8>,
    half_inv_a0: Vec<F8>,
    /// 0 for a face, +inf for a ghost: lifts ghosts out of the degenerate-face test.
    ghost: Vec<F8>,
    /// Per vertex, its slots (the strip points and face corners at it, as offsets into the
    /// flat corner gradients), for pass 3.
    vertex: VertexSums,
    /// The faces on the two sides of each mesh edge, in topology order.
    edge_faces: Vec<[u32; 2]>,
    pub hinge_of_edge: Vec<u32>,
    /// The longest edge of the reference mesh (m), for [`folded`].
    longest_rest_edge: f64,
    pub reference: ReferenceState,
}

/// The order in which the kernel looks for strips and visits the faces left over
/// (`order[slot]` is a mesh face): sorted by their smallest vertex, so that neighbouring
/// faces of a vertex-ordered mesh sit in nearby blocks.
fn face_order(mesh: &TriMesh) -> Vec<u32> {
    let mut order: Vec<u32> = (0..mesh.n_faces() as u32).collect();
    order.sort_by_key(|&f| {
        let mut v = mesh.faces()[f as usize];
        v.sort_unstable();
        v
    });
    order
}

/// Where row `row` of lane `i % W` of block `i / W` starts in a flat array of blocks of
/// `rows` F8 rows each, the first block at row `base`.
fn lane_offset(base: usize, rows: usize, i: usize, row: usize) -> u32 {
    ((base + (i / W) * rows + row) * W + i % W) as u32
}

/// The face across edge `e` from face `f`, or `NO_FACE` on a boundary edge.
pub(super) fn across(mesh: &TriMesh, e: usize, f: u32) -> u32 {
    let [f1, f2] = mesh.topology().edge_faces()[e];
    if f1 == f { f2 } else { f1 }
}

/// What the kernel keeps of a face side whose other face is in another lane.
pub(super) struct OuterSide {
    /// The face's share of the edge's stretching: 1/2 inside, 1 on the boundary.
    pub share: f64,
    /// 1 for a hinge, 0 on the boundary.
    pub interior: f64,
    /// Where the other face's normal starts in the flat normals (the face's own normal on
    /// the boundary, which has n.n = 1 and so no bending).
    pub nb: u32,
}

impl OuterSide {
    pub fn new(mesh: &TriMesh, nrm_of_face: &[u32], f: u32, e: usize) -> Self {
        match across(mesh, e, f) {
            NO_FACE => Self {
                share: 1.0,
                interior: 0.0,
                nb: nrm_of_face[f as usize],
            },
            other => Self {
                share: 0.5,
                interior: 1.0,
                nb: nrm_of_face[other as usize],
            },
        }
    }
}

impl Prepared {
    pub fn new(mesh: &TriMesh, reference: ReferenceState) -> Self {
        Self::with_layout(mesh, reference, snakes::layout(mesh))
    }

    /// The model of `mesh` with its strips, snakes and left-over faces laid out as `layout`.
    fn with_layout(mesh: &TriMesh, reference: ReferenceState, layout: snakes::Layout) -> Self {
        let topo = mesh.topology();
        let (nv, nf) = (mesh.n_vertices(), mesh.n_faces());
        let snakes::Layout {
            strips: strip_list,
            links,
            left,
        } = layout;
        let nsb = strip_list.len().div_ceil(W);
        let nfb = left.len().div_ceil(W);
        // Flat normals: the strip blocks (3 K rows of eight), then the face blocks (3 rows).
        let nrm_base = nsb * 3 * K;
        let mut nrm_of_face = vec![0u32; nf];
        for (s, st) in strip_list.iter().enumerate() {
            for (i, &f) in st.faces.iter().enumerate() {
                nrm_of_face[f as usize] = lane_offset(0, 3 * K, s, 3 * i);
            }
        }
        let face_nrm = |slot: usize| lane_offset(nrm_base, 3, slot, 0);
        for (slot, &f) in left.iter().enumerate() {
            nrm_of_face[f as usize] = face_nrm(slot);
        }
        let strip_blocks =
            strips::strip_blocks(mesh, &reference, &strip_list, &links, &nrm_of_face);
        let mut corners = vec![[[0u32; W]; 3]; nfb];
        let mut nb = vec![[[0u32; W]; 3]; nfb];
        let mut l0 = vec![[F8::ZERO; 3]; nfb];
        let mut interior = vec![[F8::ZERO; 3]; nfb];
        let mut share = vec![[F8::ZERO; 3]; nfb];
        let mut a0 = vec![F8::ZERO; nfb];
        let mut half_inv_a0 = vec![F8::ZERO; nfb];
        let mut ghost = vec![F8::splat(f64::INFINITY); nfb];
        for f in 0..nfb * W {
            let (b, l) = (f / W, f % W);
            for side in &mut nb[b] {
                side[l] = face_nrm(f);
            }
            let Some(&mf) = left.get(f) else {
                continue;
            };
            let mf = mf as usize;
            let v = mesh.faces()[mf];
            let es = topo.face_edges()[mf];
            for k in 0..3 {
                corners[b][k][l] = 3 * v[k];
                let e = es[k] as usize;
                l0[b][k].0[l] = reference.edge_lengths()[e];
                let side = OuterSide::new(mesh, &nrm_of_face, mf as u32, e);
                (share[b][k].0[l], interior[b][k].0[l], nb[b][k][l]) =
                    (side.share, side.interior, side.nb);
            }
            ghost[b].0[l] = 0.0;
            a0[b].0[l] = reference.face_areas()[mf];
            half_inv_a0[b].0[l] = 0.5 / reference.face_areas()[mf];
        }

        // Flat corner gradients: the strip blocks (3 P rows), then the face blocks (9 rows).
        let corner_base = nsb * 3 * P;
        let mut around: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for (s, st) in strip_list.iter().enumerate() {
            // A piece whose snake goes on hands its last two points to the next piece.
            let n = if links[s / W].to_next { K } else { P };
            for (j, &v) in st.q[..n].iter().enumerate() {
                around[v as usize].push(lane_offset(0, 3 * P, s, 3 * j));
            }
        }
        for (slot, &mf) in left.iter().enumerate() {
            for (k, &vk) in mesh.faces()[mf as usize].iter().enumerate() {
                around[vk as usize].push(lane_offset(corner_base, 9, slot, 3 * k));
            }
        }
        let vertex = VertexSums::new(&around, (corner_base + nfb * 9) * W);

        let mut hinge_of_edge = vec![u32::MAX; topo.edges().len()];
        for (h, &e) in topo.hinge_edges().iter().enumerate() {
            hinge_of_edge[e as usize] = h as u32;
        }
        Self {
            n_vertices: nv,
            strips: strip_blocks,
            closed: topo.is_closed(),
            nrm_of_face,
            corners,
            nb,
            l0,
            interior,
            share,
            a0,
            ghost,
            half_inv_a0,
            vertex,
            edge_faces: topo.edge_faces().to_vec(),
            hinge_of_edge,
            longest_rest_edge: reference.edge_lengths().iter().copied().fold(0.0, f64::max),
            reference,
        }
    }

    fn n_face_blocks(&self) -> usize {
        self.corners.len()
    }

    fn n_strip_blocks(&self) -> usize {
        self.strips.len()
    }

    /// F8 rows of the flat normals and of the flat corner gradients.
    fn normal_rows(&self) -> usize {
        self.n_strip_blocks() * 3 * K + self.n_face_blocks() * 3
    }

    fn corner_rows(&self) -> usize {
        self.n_strip_blocks() * 3 * P + self.n_face_blocks() * 9
    }
}

/// The unit (J/m^2) of the gradients that passes 1 and 2 compute: K_S when it is positive
/// and every other positive modulus over it lies within 1e-100 and 1e100 (so that no ratio
/// overflows or loses precision below the normal range), 1 otherwise. The moduli and the
/// derivatives dE/dA and dE/dV that reach the gradient are divided by it, and so are the
/// corner gradients; pass 3 multiplies their sums back. With K_S as the unit (the `ALL`
/// case) pass 2 multiplies by K_S nowhere, and holds fewer constants in registers.
fn gradient_unit(k: &Moduli) -> f64 {
    let in_range = |m: f64| m == 0.0 || (1e-100..=1e100).contains(&(m / k.k_s));
    if k.k_s > 0.0
        && [k.k_b, k.k_area, k.k_local, k.k_v]
            .into_iter()
            .all(in_range)
    {
        k.k_s
    } else {
        1.0
    }
}

/// The moduli that pass 1 uses, in the unit of [`gradient_unit`]: K_a (J/m^2) for the
/// local area's part of the gradient, and K_B (J), which pass 1 folds into the 1/|N| it
/// hands on, so that pass 2 multiplies by K_B nowhere.
#[derive(Debug, Clone, Copy)]
struct FaceCoeffs {
    k_local: f64,
    k_b: f64,
}

/// `true` when a term that works through the face normals is on (a degenerate face is then
/// a failure).
fn needs_faces(k: &Moduli) -> bool {
    k.k_b > 0.0 || k.k_area > 0.0 || k.k_local > 0.0 || k.k_v > 0.0
}

/// What pass 1 leaves for pass 2, per face block.
#[derive(Debug, Clone, Copy, Default)]
struct FaceTmp {
    /// b - a and c - a (m).
    e1: V3,
    e2: V3,
    /// Side lengths L (m) and 1/L (1/m) of the sides (v0,v1), (v1,v2), (v2,v0); 0 for a
    /// side of zero length.
    len: V3,
    inv_len: V3,
    /// -K_B / |N| (J/m^2, in the unit of [`gradient_unit`]), 0 on degenerate faces and
    /// ghosts.
    inv_n: F8,
    /// K_a (A_n - A_n0) / A_n0 / 2 (J/m^2): the local-area part of dE/dA_n, halved.
    q: F8,
    /// N_z (m^2) and z_a + z_b + z_c (m), for the prism volume.
    nz: F8,
    zsum: F8,
}

/// Scratch memory of the fused kernel, sized for one layout; a workspace of another size
/// is resized on first use.
#[derive(Debug, Clone, Default)]
pub(crate) struct FusedWorkspace {
    /// Unit normals, zero on degenerate faces and ghosts: per strip block K x 3 rows, then
    /// per face block 3 rows.
    normals: Vec<F8>,
    strip_tmp: Vec<StripTmp>,
    tmp: Vec<FaceTmp>,
    /// The gradient (J/m) each strip point (3 P rows per strip block) and each face corner
    /// (9 rows per face block) receives.
    corners: Vec<F8>,
    /// Total area A (m^2) and prism volume V (m^3) of the last evaluation that needed the
    /// faces.
    pub area: f64,
    pub volume: f64,
}

impl FusedWorkspace {
    pub fn new(prep: &Prepared) -> Self {
        let mut ws = Self::default();
        ws.fit(prep);
        ws
    }

    fn fit(&mut self, prep: &Prepared) {
        if self.normals.len() != prep.normal_rows() || self.corners.len() != prep.corner_rows() {
            self.normals = vec![F8::ZERO; prep.normal_rows()];
            self.strip_tmp = vec![StripTmp::default(); prep.n_strip_blocks()];
            self.tmp = vec![FaceTmp::default(); prep.n_face_blocks()];
            self.corners = vec![F8::ZERO; prep.corner_rows()];
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct FaceSums {
    area: F8,
    /// Six times the prism volume.
    volume6: F8,
    /// Sum of A_n0 ((A_n - A_n0)/A_n0)^2 (m^2).
    local: F8,
    /// Smallest |N|^2 - DEGENERATE_SIN2 |b - a|^2 |c - a|^2 (m^4) of a face.
    min_margin: F8,
    /// Largest 1/|N| (1/m^2) of a face, degenerate faces and ghosts left out: the smallest
    /// |N| bounds the bending of a folded hinge from below (`folded`).
    max_inv_n: F8,
}

impl FaceSums {
    const ZERO: Self = Self {
        area: F8::ZERO,
        volume6: F8::ZERO,
        local: F8::ZERO,
        min_margin: F8([f64::INFINITY; W]),
        max_inv_n: F8::ZERO,
    };
    fn merge(self, o: Self) -> Self {
        Self {
            area: self.area + o.area,
            volume6: self.volume6 + o.volume6,
            local: self.local + o.local,
            min_margin: self.min_margin.min(o.min_margin),
            max_inv_n: self.max_inv_n.max(o.max_inv_n),
        }
    }
}

/// [`FaceSums`] while a pass runs, in registers.
struct FaceAcc<I: Isa> {
    isa: I,
    /// Sum of |N| (m^2): twice the area.
    twice_area: I::V,
    volume6: I::V,
    local: I::V,
    min_margin: I::V,
    max_inv_n: I::V,
}

impl<I: Isa> FaceAcc<I> {
    #[inline(always)]
    fn start(isa: I) -> Self {
        let zero = isa.splat(0.0);
        Self {
            isa,
            twice_area: zero,
            volume6: zero,
            local: zero,
            min_margin: isa.splat(f64::INFINITY),
            max_inv_n: zero,
        }
    }

    /// Adds a block of faces: |N|^2 (m^4), the squared lengths of the two sides at the
    /// corner of the degenerate-face test (m^2), the ghost lift, A_n0 (m^2) and
    /// 1 / (2 A_n0), N_z (m^2) and the corners' z summed (m). Returns 1/|N| (0 on a
    /// degenerate face) and r = (A_n - A_n0) / A_n0.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        len2: I::V,
        side2: [I::V; 2],
        ghost: I::V,
        a0: I::V,
        half_inv_a0: I::V,
        nz: I::V,
        zsum: I::V,
    ) -> (I::V, I::V) {
        let isa = self.isa;
        let threshold = isa.splat(DEGENERATE_SIN2) * side2[0] * side2[1];
        let inv = isa.rsqrt_where(isa.gt(len2, threshold), len2);
        // A lane at or below zero is a degenerate face (ghosts are lifted to +inf); NaN
        // coordinates are not degenerate (they surface as Status::NonFinite), and a NaN
        // margin leaves the minimum alone.
        let margin = len2 - threshold + ghost;
        self.min_margin = isa.min(margin, self.min_margin);
        // A NaN leaves the maximum alone; a degenerate face or a ghost has inv = 0.
        self.max_inv_n = isa.max(inv, self.max_inv_n);
        // |N| = 2 A_n, and r = |N| / (2 A_n0) - 1.
        let n2a = len2 * inv;
        let r = isa.fma(n2a, half_inv_a0, -isa.splat(1.0));
        self.twice_area += n2a;
        self.local = isa.fma(a0 * r, r, self.local);
        // Prism construction (Eqs 11-12): signed projected xy area N_z / 2 times mean z.
        self.volume6 = isa.fma(nz, zsum, self.volume6);
        (inv, r)
    }

    #[inline(always)]
    fn finish(self) -> FaceSums {
        let isa = self.isa;
        FaceSums {
            area: isa.store(isa.splat(0.5) * self.twice_area),
            volume6: isa.store(self.volume6),
            local: isa.store(self.local),
            min_margin: isa.store(self.min_margin),
            max_inv_n: isa.store(self.max_inv_n),
        }
    }
}

/// 1/sqrt(x) for x > 0, and 0 otherwise (a side of zero length, a ghost's).
#[inline(always)]
fn inv_sqrt_or_zero<I: Isa>(isa: I, x: I::V) -> I::V {
    isa.rsqrt_where(isa.gt(x, isa.splat(0.0)), x)
}

#[derive(Debug, Clone, Copy)]
struct SideSums {
    /// Sum over face sides of share (L - L0)^2 (m^2).
    stretch: F8,
    /// Sum over interior face sides of L (1 - c)/(1 + c) (m): twice the edges' sum. Every
    /// term is at least 0, and a folded hinge's at least 2 L (2 / FOLD_TOLERANCE - 1)
    /// (`folded`).
    bend: F8,
}

impl SideSums {
    const ZERO: Self = Self {
        stretch: F8::ZERO,
        bend: F8::ZERO,
    };
    fn merge(self, o: Self) -> Self {
        Self {
            stretch: self.stretch + o.stretch,
            bend: self.bend + o.bend,
        }
    }
}

/// [`SideSums`] while a pass runs, in registers.
#[derive(Clone, Copy)]
struct SideAcc<V> {
    stretch: V,
    bend: V,
}

impl<V: Copy> SideAcc<V> {
    #[inline(always)]
    fn start<I: Isa<V = V>>(isa: I) -> Self {
        Self {
            stretch: isa.splat(0.0),
            bend: isa.splat(0.0),
        }
    }

    #[inline(always)]
    fn finish<I: Isa<V = V>>(self, isa: I) -> SideSums {
        SideSums {
            stretch: isa.store(self.stretch),
            bend: isa.store(self.bend),
        }
    }
}

/// The constants of pass 2, splatted; the moduli and the derivatives in the unit of
/// [`gradient_unit`].
struct SideConsts<V> {
    k_s: V,
    half_k_b: V,
    quarter_k_b: V,
    half: V,
    one: V,
    two: V,
    four: V,
    fold: V,
    half_de_da: V,
    de_dv6: V,
}

impl<V> SideConsts<V> {
    #[inline(always)]
    fn new<I: Isa<V = V>>(isa: I, gc: &GradCoeffs) -> Self {
        Self {
            k_s: isa.splat(gc.k_s),
            half_k_b: isa.splat(0.5 * gc.k_b),
            quarter_k_b: isa.splat(0.25 * gc.k_b),
            half: isa.splat(0.5),
            one: isa.splat(1.0),
            two: isa.splat(2.0),
            four: isa.splat(4.0),
            fold: isa.splat(FOLD_TOLERANCE),
            half_de_da: isa.splat(gc.half_de_da),
            de_dv6: isa.splat(gc.de_dv6),
        }
    }
}

/// The bending of a side with n1.n2 = `c` and length `len` (m), `interior` 1 on a hinge and
/// 0 on the boundary: f = (1 - c)/(1 + c) (2 f with `double`) and u = L / (1 + c)^2 (m),
/// both times `interior`, with 1 + c clamped at [`FOLD_TOLERANCE`]. dE/dc = -K_B u: the
/// factor -K_B is applied once per face, to the 1/|N| that pass 1 hands on, instead of once
/// per side. A hinge is not tested for a fold here: [`folded`] finds folds from the
/// bending sum.
#[inline(always)]
fn hinge<I: Isa>(
    isa: I,
    k: &SideConsts<I::V>,
    c: I::V,
    len: I::V,
    interior: I::V,
    double: bool,
) -> (I::V, I::V) {
    let inv_cp = isa.recip(isa.max(k.one + c, k.fold));
    // (1 - c)/(1 + c) = 2/(1 + c) - 1; d/dc of 1/2 K_B L (1 - c)/(1 + c) = -K_B L / (1 + c)^2.
    let masked = inv_cp * interior;
    let f = if double {
        isa.fma(k.four, masked, -(interior + interior))
    } else {
        isa.fma(k.two, masked, -interior)
    };
    (f, len * inv_cp * masked)
}

/// One face side whose other face is in another lane (or none: a boundary side): its share
/// of the edge's stretching and, with `bending`, half the hinge's bending with the other
/// face's normal gathered through `nb`. Adds u n_other and u c to `sum_n` and `sum_c` (with
/// `GRAD`; u from [`hinge`]) and returns s = share (dE/dL) / L.
///
/// `share` and `interior` are the lanes' share of the edge's stretching (1/2 inside, 1 on
/// the boundary) and hinge mask. `halved`: every side of the pass is half of an interior
/// edge and K_S is the unit ([`gradient_unit`]); the two are then constants 1/2 and 1, not
/// loaded, and the half is folded into the constants, two multiplications fewer per side.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn outer_side<I: Isa, const GRAD: bool>(
    isa: I,
    k: &SideConsts<I::V>,
    bending: bool,
    n: [I::V; 3],
    len: I::V,
    inv_len: I::V,
    l0: I::V,
    share: &F8,
    interior: &F8,
    halved: bool,
    ns: [&[f64]; 3],
    nb: &[u32; W],
    acc: &mut SideAcc<I::V>,
    sum_n: &mut [I::V; 3],
    sum_c: &mut I::V,
) -> I::V {
    let (share, interior) = if halved {
        (k.half, k.one)
    } else {
        (isa.load(*share), isa.load(*interior))
    };
    let dl = len - l0;
    // With `halved`, dedl below is share dE/dL.
    let (mut dedl, half_k_b) = if halved {
        let half_dl = k.half * dl;
        acc.stretch = isa.fma(half_dl, dl, acc.stretch);
        (half_dl, k.quarter_k_b)
    } else {
        acc.stretch = isa.fma(share * dl, dl, acc.stretch);
        (k.k_s * dl, k.half_k_b)
    };
    if bending {
        let m = isa.gather3(ns, nb);
        let c = dot3(isa, n, m);
        let (f, dedc) = hinge(isa, k, c, len, interior, false);
        acc.bend = isa.fma(len, f, acc.bend);
        dedl = isa.fma(half_k_b, f, dedl);
        if GRAD {
            for d in 0..3 {
                sum_n[d] = isa.fma(dedc, m[d], sum_n[d]);
            }
            *sum_c = isa.fma(dedc, c, *sum_c);
        }
    }
    if halved {
        dedl * inv_len
    } else {
        dedl * inv_len * share
    }
}

/// What pass 2 needs besides the per-face records, in the unit of [`gradient_unit`].
#[derive(Debug, Clone, Copy)]
struct GradCoeffs {
    /// K_S and K_B over the unit.
    k_s: f64,
    k_b: f64,
    /// dE_A/dA / 2 (J/m^2) over the unit.
    half_de_da: f64,
    /// dE_V/dV / 6 (J/m^3) over the unit.
    de_dv6: f64,
    area_terms: bool,
    bending: bool,
    volume: bool,
    sides: bool,
}

impl GradCoeffs {
    /// `true` when every term is on and K_S is the unit.
    fn all(&self) -> bool {
        self.sides && self.bending && self.area_terms && self.volume && self.k_s == 1.0
    }

    /// The flags, all `true` (constants, so their branches fold away) with `all`.
    #[inline(always)]
    fn terms(&self, all: bool) -> Terms {
        Terms {
            sides: all || self.sides,
            bending: all || self.bending,
            area_terms: all || self.area_terms,
            volume: all || self.volume,
        }
    }
}

/// Which kinds of work pass 2 does: the sides (stretching or bending on), bending, the
/// area terms, the volume term.
#[derive(Clone, Copy)]
struct Terms {
    sides: bool,
    bending: bool,
    area_terms: bool,
    volume: bool,
}

/// W = dE/dN of one face and the prism volume's dz (the same at its three corners), from
/// its unit normal `n`, `area` = (dE/dA_f) / 2 (dA_f/dN_f = n / 2), the bending sums of its
/// sides (u n_other and u c, u = (dE/dc) / (-K_B) from [`hinge`]), `neg_k_b_inv_n` =
/// -K_B / |N| from pass 1, the corners' z summed and N_z. A strip face passes `area`,
/// `neg_k_b_inv_n` and `zsum` times its sigma, for W times sigma.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn face_w<I: Isa>(
    isa: I,
    t: Terms,
    k: &SideConsts<I::V>,
    n: [I::V; 3],
    area: I::V,
    sum_n: [I::V; 3],
    sum_c: I::V,
    neg_k_b_inv_n: I::V,
    zsum: I::V,
    nz: I::V,
) -> ([I::V; 3], I::V) {
    let zero = isa.splat(0.0);
    let mut w = [zero; 3];
    if t.area_terms || t.bending {
        // dc/dN_1 = (n_2 - c n_1) / |N_1|, summed over the sides: W = n (area - sum(dE/dc c)
        // / |N|) + sum(dE/dc n_other) / |N|.
        let mut a = if t.area_terms { area } else { zero };
        // The sums hold u = (dE/dc) / (-K_B) (`hinge`).
        if t.bending {
            a = isa.fma(-sum_c, neg_k_b_inv_n, a);
        }
        w = scale3(n, a);
        if t.bending {
            for d in 0..3 {
                w[d] = isa.fma(sum_n[d], neg_k_b_inv_n, w[d]);
            }
        }
    }
    let mut dz = zero;
    if t.volume {
        // V_f = N_z (z_a + z_b + z_c) / 6
        w[2] = isa.fma(k.de_dv6, zsum, w[2]);
        dz = k.de_dv6 * nz;
    }
    (w, dz)
}

#[inline(always)]
fn sub3<V: Copy + Sub<Output = V>>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn add3<V: Copy + Add<Output = V>>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn scale3<V: Copy + Mul<Output = V>>(a: [V; 3], s: V) -> [V; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
fn dot3<I: Isa>(isa: I, a: [I::V; 3], b: [I::V; 3]) -> I::V {
    isa.fma(a[2], b[2], isa.fma(a[1], b[1], a[0] * b[0]))
}

#[inline(always)]
fn cross3<I: Isa>(isa: I, a: [I::V; 3], b: [I::V; 3]) -> [I::V; 3] {
    [
        isa.fma(a[1], b[2], -(a[2] * b[1])),
        isa.fma(a[2], b[0], -(a[0] * b[2])),
        isa.fma(a[0], b[1], -(a[1] * b[0])),
    ]
}

#[inline(always)]
fn load3<I: Isa>(isa: I, a: &V3) -> [I::V; 3] {
    [isa.load(a[0]), isa.load(a[1]), isa.load(a[2])]
}

#[inline(always)]
fn store3<I: Isa>(isa: I, a: [I::V; 3]) -> V3 {
    [isa.store(a[0]), isa.store(a[1]), isa.store(a[2])]
}

/// `a`, `a[W..]` and `a[2 W..]`: the x, y and z rows of blocked data as flat slices.
fn rows(a: &[f64]) -> [&[f64]; 3] {
    [a, &a[W.min(a.len())..], &a[(2 * W).min(a.len())..]]
}

/// Pass 1 over the face blocks from `b0` on: normals, side vectors and lengths, -K_B/|N|,
/// areas, prism volume pieces and the local-area energy.
#[inline(always)]
fn face_pass<I: Isa>(
    isa: I,
    prep: &Prepared,
    fc: FaceCoeffs,
    x: &[f64],
    b0: usize,
    normals: &mut [V3],
    tmp: &mut [FaceTmp],
) -> FaceSums {
    let half_kl = isa.splat(0.5 * fc.k_local);
    let neg_k_b = isa.splat(-fc.k_b);
    let mut acc = FaceAcc::start(isa);
    let xs = [x, &x[1.min(x.len())..], &x[2.min(x.len())..]];
    for (j, (o_n, o_t)) in normals.iter_mut().zip(tmp.iter_mut()).enumerate() {
        let b = b0 + j;
        let c = &prep.corners[b];
        let pa = isa.gather3(xs, &c[0]);
        let pb = isa.gather3(xs, &c[1]);
        let pc = isa.gather3(xs, &c[2]);
        let e1 = sub3(pb, pa);
        let e2 = sub3(pc, pa);
        let e3 = sub3(e2, e1);
        let n = cross3(isa, e1, e2);
        let l2 = [dot3(isa, e1, e1), dot3(isa, e3, e3), dot3(isa, e2, e2)];
        let zsum = pa[2] + pb[2] + pc[2];
        let (inv, r) = acc.add(
            dot3(isa, n, n),
            [l2[0], l2[2]],
            isa.load(prep.ghost[b]),
            isa.load(prep.a0[b]),
            isa.load(prep.half_inv_a0[b]),
            n[2],
            zsum,
        );
        *o_n = store3(isa, scale3(n, inv));
        // Not `map`: its closure may be compiled without the target features.
        let inv_len = [
            inv_sqrt_or_zero(isa, l2[0]),
            inv_sqrt_or_zero(isa, l2[1]),
            inv_sqrt_or_zero(isa, l2[2]),
        ];
        *o_t = FaceTmp {
            e1: store3(isa, e1),
            e2: store3(isa, e2),
            len: store3(
                isa,
                [l2[0] * inv_len[0], l2[1] * inv_len[1], l2[2] * inv_len[2]],
            ),
            inv_len: store3(isa, inv_len),
            inv_n: isa.store(neg_k_b * inv),
            q: isa.store(half_kl * r),
            nz: isa.store(n[2]),
            zsum: isa.store(zsum),
        };
    }
    acc.finish()
}

/// [`side_pass`] specialised for "with gradient" and for "every term on" (its branches then
/// fold away).
#[inline(always)]
fn side_pass_for<I: Isa>(
    with_grad: bool,
    args: SideArgs<'_, I>,
    corners: &mut [[V3; 3]],
) -> SideSums {
    match (with_grad, args.2.all() && args.1.closed) {
        (true, true) => side_pass::<I, true, true>(args, corners),
        (true, false) => side_pass::<I, true, false>(args, corners),
        (false, true) => side_pass::<I, false, true>(args, corners),
        (false, false) => side_pass::<I, false, false>(args, corners),
    }
}

/// The inputs of [`side_pass`]: the instruction set, the model, the coefficients, all unit
/// normals (flat), and the normals, pass-1 results and first index of the blocks to do.
type SideArgs<'a, I> = (
    I,
    &'a Prepared,
    &'a GradCoeffs,
    &'a [f64],
    &'a [V3],
    &'a [FaceTmp],
    usize,
);

/// Pass 2 over the face blocks from `b0` on: the sides' stretching and bending energies
/// and, with `GRAD`, each corner's gradient from the face into `corners`.
///
/// `ALL`: as for [`strips::strip_side_pass`], every term is on, K_S is the unit and the
/// surface is closed, so every side is half of a hinge.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn side_pass<I: Isa, const GRAD: bool, const ALL: bool>(
    (isa, prep, gc, all_normals, normals, tmp, b0): SideArgs<'_, I>,
    corners: &mut [[V3; 3]],
) -> SideSums {
    let zero = isa.splat(0.0);
    let k = SideConsts::new(isa, gc);
    let mut acc = SideAcc::start(isa);
    // With ALL (the model's usual case) the flags are constants.
    let terms = gc.terms(ALL);
    let ns = rows(all_normals);
    for j in 0..tmp.len() {
        let b = b0 + j;
        let t = &tmp[j];
        let n = load3(isa, &normals[j]);
        let mut s = [zero; 3];
        let mut sum_n = [zero; 3];
        let mut sum_c = zero;
        if terms.sides {
            for k3 in 0..3 {
                s[k3] = outer_side::<I, GRAD>(
                    isa,
                    &k,
                    terms.bending,
                    n,
                    isa.load(t.len[k3]),
                    isa.load(t.inv_len[k3]),
                    isa.load(prep.l0[b][k3]),
                    &prep.share[b][k3],
                    &prep.interior[b][k3],
                    // With ALL every side is half of a hinge.
                    ALL,
                    ns,
                    &prep.nb[b][k3],
                    &mut acc,
                    &mut sum_n,
                    &mut sum_c,
                );
            }
        }
        if !GRAD {
            continue;
        }
        let (w, dz) = face_w(
            isa,
            terms,
            &k,
            n,
            k.half_de_da + isa.load(t.q),
            sum_n,
            sum_c,
            isa.load(t.inv_n),
            isa.load(t.zsum),
            isa.load(t.nz),
        );
        let (e1, e2) = (load3(isa, &t.e1), load3(isa, &t.e2));
        // d(W . (e1 x e2)) = (e2 x W) . de1 + (W x e1) . de2
        let mut gb = cross3(isa, e2, w);
        let mut gcc = cross3(isa, w, e1);
        if terms.sides {
            // The face's share of s_e (x_a - x_b) for the sides (v0,v1), (v1,v2), (v2,v0):
            // e1 = b - a, b - c = e1 - e2 and e2 = c - a.
            let bc = sub3(e1, e2);
            for d in 0..3 {
                gb[d] = isa.fma(e1[d], s[0], isa.fma(bc[d], s[1], gb[d]));
                gcc[d] = isa.fma(e2[d], s[2], isa.fma(-bc[d], s[1], gcc[d]));
            }
        }
        // Both parts above move the three corners by forces that sum to zero (the face's
        // normal and its sides do not change under a translation), so a = -(b + c); the
        // prism-volume part dz moves all three alike.
        let ga = [-(gb[0] + gcc[0]), -(gb[1] + gcc[1]), dz - (gb[2] + gcc[2])];
        gb[2] += dz;
        gcc[2] += dz;
        corners[j] = [store3(isa, ga), store3(isa, gb), store3(isa, gcc)];
    }
    acc.finish(isa)
}

/// Whether [`evaluate`] overwrites the caller's gradient buffer or adds to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GradMode {
    Overwrite,
    Accumulate,
}

/// The slots of the paper's terms in the energies [`evaluate`] returns.
pub(crate) const E_S: usize = 0;
pub(crate) const E_B: usize = 1;
pub(crate) const E_A: usize = 2;
pub(crate) const E_LOCAL: usize = 3;
pub(crate) const E_V: usize = 4;

/// Evaluates the terms of `k` (a modulus of 0 switches its term off) at `x` on instruction
/// set `isa` (one that [`has_isa`]; `Auto` is the fastest). With `grad`, writes or adds
/// dE/dx (J/m) into it. Returns the energies (J) in the slots [`E_S`] ... [`E_V`].
pub(crate) fn evaluate(
    prep: &Prepared,
    k: &Moduli,
    x: &[Point3<f64>],
    grad: Option<(&mut [Vector3<f64>], GradMode)>,
    ws: &mut FusedWorkspace,
    parallel: bool,
    isa: Choice,
) -> ([f64; 5], Status) {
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
    ws.fit(prep);
    let args = Args {
        prep,
        k,
        x,
        grad,
        ws,
        parallel,
    };
    dispatch(args, isa)
}

/// The arguments of [`evaluate`], handed to one instantiation of [`evaluate_with`].
struct Args<'a, 'g> {
    prep: &'a Prepared,
    k: &'a Moduli,
    x: &'a [Point3<f64>],
    grad: Option<(&'g mut [Vector3<f64>], GradMode)>,
    ws: &'a mut FusedWorkspace,
    parallel: bool,
}

/// Runs [`evaluate_with`] on `isa`, or the fastest instruction set the CPU has for `Auto`
/// (portable code when the CPU lacks the one asked for).
fn dispatch(args: Args<'_, '_>, isa: Choice) -> ([f64; 5], Status) {
    #[cfg(target_arch = "x86_64")]
    {
        // The closures are inlined into the target-feature functions of `vectorize`, so
        // that the whole kernel is compiled for that instruction set.
        if matches!(isa, Choice::Auto | Choice::Avx512)
            && let Some(isa) = lanes::Avx512::detect()
        {
            return isa.vectorize(
                #[inline(always)]
                || evaluate_with(isa, args),
            );
        }
        if matches!(isa, Choice::Auto | Choice::Avx2)
            && let Some(isa) = lanes::Avx2::detect()
        {
            return isa.vectorize(
                #[inline(always)]
                || evaluate_with(isa, args),
            );
        }
    }
    let _ = isa;
    evaluate_with(Baseline, args)
}

/// Blocks per rayon task for `n` blocks on the current pool.
fn task_blocks(n: usize) -> usize {
    n.div_ceil(rayon::current_num_threads().max(2)).max(1)
}

/// Strip blocks per rayon task for `n` strip blocks: whole pages, so that no task starts
/// inside a snake.
fn task_pages(n: usize) -> usize {
    task_blocks(n).next_multiple_of(snakes::PAGE)
}

#[inline(always)]
fn evaluate_with<I: Isa>(isa: I, args: Args<'_, '_>) -> ([f64; 5], Status) {
    let Args {
        prep,
        k,
        x,
        grad,
        ws,
        parallel,
    } = args;
    let needs_faces = needs_faces(k);
    let scale = gradient_unit(k);
    // Pass 1 uses K_a only for its part of the gradient, and K_B to scale 1/|N|, in units
    // of `scale`.
    let fc = FaceCoeffs {
        k_local: k.k_local / scale,
        k_b: k.k_b / scale,
    };
    let xf: &[f64] = bytemuck::cast_slice(x);
    let nsb = prep.n_strip_blocks();
    let nfb = prep.n_face_blocks();

    let fs = {
        let (sn, fnm) = ws.normals.split_at_mut(nsb * 3 * K);
        let sn: &mut [[V3; K]] = bytemuck::cast_slice_mut(sn);
        let fnm: &mut [V3] = bytemuck::cast_slice_mut(fnm);
        let (st, ft) = (&mut ws.strip_tmp, &mut ws.tmp);
        let strips = &prep.strips[..];
        if parallel {
            let cs = task_pages(nsb);
            let cf = task_blocks(nfb);
            let s = sn
                .par_chunks_mut(cs)
                .zip(st.par_chunks_mut(cs))
                .enumerate()
                .map(|(c, (normals, tmp))| {
                    let blocks = &strips[c * cs..c * cs + tmp.len()];
                    isa.vectorize(
                        #[inline(always)]
                        || strips::strip_face_pass(isa, blocks, fc, xf, normals, tmp),
                    )
                })
                .reduce(|| FaceSums::ZERO, FaceSums::merge);
            let f = fnm
                .par_chunks_mut(cf)
                .zip(ft.par_chunks_mut(cf))
                .enumerate()
                .map(|(c, (normals, tmp))| {
                    isa.vectorize(
                        #[inline(always)]
                        || face_pass(isa, prep, fc, xf, c * cf, normals, tmp),
                    )
                })
                .reduce(|| FaceSums::ZERO, FaceSums::merge);
            s.merge(f)
        } else {
            strips::strip_face_pass(isa, strips, fc, xf, sn, st)
                .merge(face_pass(isa, prep, fc, xf, 0, fnm, ft))
        }
    };
    let a0 = prep.reference.area();
    let area = fs.area.sum();
    let volume = fs.volume6.sum() / 6.0;
    if needs_faces {
        ws.area = area;
        ws.volume = volume;
    }
    let mut energies = [0.0; 5];
    let mut de_da = 0.0;
    let mut de_dv = 0.0;
    if k.k_area > 0.0 {
        let r = (area - a0) / a0;
        energies[E_A] = 0.5 * k.k_area * a0 * r * r;
        de_da = k.k_area * r;
    }
    if k.k_local > 0.0 {
        energies[E_LOCAL] = 0.5 * k.k_local * fs.local.sum();
    }
    if k.k_v > 0.0 {
        let r = (volume - k.v0) / k.v0;
        energies[E_V] = 0.5 * k.k_v * k.v0 * r * r;
        de_dv = k.k_v * r;
    }

    let gc = GradCoeffs {
        k_s: k.k_s / scale,
        k_b: fc.k_b,
        half_de_da: 0.5 * de_da / scale,
        de_dv6: de_dv / 6.0 / scale,
        area_terms: k.k_area > 0.0 || k.k_local > 0.0,
        bending: k.k_b > 0.0,
        volume: k.k_v > 0.0,
        sides: k.k_s > 0.0 || k.k_b > 0.0,
    };
    let all_normals: &[f64] = bytemuck::cast_slice(&ws.normals);
    let (sn, fnm) = ws.normals.split_at(nsb * 3 * K);
    let sn: &[[V3; K]] = bytemuck::cast_slice(sn);
    let fnm: &[V3] = bytemuck::cast_slice(fnm);
    let (st, ft) = (&ws.strip_tmp[..], &ws.tmp[..]);
    let with_grad = grad.is_some();
    // Without a gradient the passes write no corner gradients (the slices go unused).
    let (sc, fc) = ws.corners.split_at_mut(nsb * 3 * P);
    let sc: &mut [[V3; P]] = bytemuck::cast_slice_mut(sc);
    let fc: &mut [[V3; 3]] = bytemuck::cast_slice_mut(fc);
    let strips = &prep.strips[..];
    let ss = if parallel {
        let cs = task_pages(nsb);
        let cf = task_blocks(nfb);
        let s = sc
            .par_chunks_mut(cs)
            .enumerate()
            .map(|(c, points)| {
                let r = c * cs..c * cs + points.len();
                let a = (
                    isa,
                    &strips[r.clone()],
                    &gc,
                    all_normals,
                    &sn[r.clone()],
                    &st[r],
                );
                isa.vectorize(
                    #[inline(always)]
                    || strip_side_pass_for(with_grad, prep.closed, a, points),
                )
            })
            .reduce(|| SideSums::ZERO, SideSums::merge);
        let f = fc
            .par_chunks_mut(cf)
            .enumerate()
            .map(|(c, corners)| {
                let r = c * cf..c * cf + corners.len();
                let a = (isa, prep, &gc, all_normals, &fnm[r.clone()], &ft[r], c * cf);
                isa.vectorize(
                    #[inline(always)]
                    || side_pass_for(with_grad, a, corners),
                )
            })
            .reduce(|| SideSums::ZERO, SideSums::merge);
        s.merge(f)
    } else {
        strip_side_pass_for(
            with_grad,
            prep.closed,
            (isa, strips, &gc, all_normals, sn, st),
            sc,
        )
        .merge(side_pass_for(
            with_grad,
            (isa, prep, &gc, all_normals, fnm, ft, 0),
            fc,
        ))
    };
    if k.k_s > 0.0 {
        energies[E_S] = 0.5 * k.k_s * ss.stretch.sum();
    }
    if k.k_b > 0.0 {
        // Each hinge was counted by the faces on both its sides.
        energies[E_B] = 0.25 * k.k_b * ss.bend.sum();
    }

    let mut gradient_finite = true;
    if let Some((grad, mode)) = grad {
        let all_corners: &[f64] = bytemuck::cast_slice(&ws.corners);
        let out: &mut [f64] = bytemuck::cast_slice_mut(grad);
        let vs = &prep.vertex;
        gradient_finite = if parallel {
            out.par_chunks_mut(3 * CHUNK)
                .enumerate()
                .map(|(c, out)| {
                    isa.vectorize(
                        #[inline(always)]
                        || vs.sum(c, all_corners, scale, out, mode),
                    )
                })
                .reduce(|| true, |a, b| a && b)
        } else {
            out.chunks_mut(3 * CHUNK)
                .enumerate()
                .fold(true, |ok, (c, out)| {
                    vs.sum(c, all_corners, scale, out, mode) & ok
                })
        };
    }

    let degenerate = if needs_faces && fs.min_margin.min_lane() <= 0.0 {
        first_degenerate(prep, all_normals)
    } else {
        None
    };
    let status = if let Some(face) = degenerate {
        Status::DegenerateFace { face }
    } else if let Some((hinge, cos)) = folded(prep, k, &fs, &ss, all_normals) {
        Status::FoldedHinge { hinge, cos }
    } else if !(energies.iter().sum::<f64>().is_finite() && gradient_finite) {
        Status::NonFinite
    } else {
        Status::Ok
    };
    (energies, status)
}

/// [`strips::strip_side_pass`] specialised like [`side_pass_for`].
#[inline(always)]
fn strip_side_pass_for<I: Isa>(
    with_grad: bool,
    closed: bool,
    (isa, blocks, gc, all_normals, normals, tmp): StripSideArgs<'_, I>,
    points: &mut [[V3; P]],
) -> SideSums {
    use strips::strip_side_pass as pass;
    let (b, n, t) = (blocks, normals, tmp);
    match (with_grad, gc.all() && closed) {
        (true, true) => pass::<I, true, true>(isa, b, gc, all_normals, n, t, points),
        (true, false) => pass::<I, true, false>(isa, b, gc, all_normals, n, t, points),
        (false, true) => pass::<I, false, true>(isa, b, gc, all_normals, n, t, points),
        (false, false) => pass::<I, false, false>(isa, b, gc, all_normals, n, t, points),
    }
}

/// The inputs of the strip pass 2: the instruction set, the strip blocks to do, the
/// coefficients, all unit normals (flat), and those blocks' normals and pass-1 results.
type StripSideArgs<'a, I> = (
    I,
    &'a [StripBlock],
    &'a GradCoeffs,
    &'a [f64],
    &'a [[V3; K]],
    &'a [StripTmp],
);

/// The most folded hinge and its n1.n2 when one is folded (n1.n2 at or below
/// -1 + [`FOLD_TOLERANCE`]) and bending is on.
///
/// The passes do not test each hinge (a minimum per hinge cost 2 % of the evaluation). A
/// folded hinge's 1 + n1.n2 is clamped at FOLD_TOLERANCE, so it adds at least
/// 2 L (2 / FOLD_TOLERANCE - 1) to the bending sum (twice the edges' sum of
/// L (1 - c) / (1 + c), every term at least 0). Its length L is at least |N| / L_max for
/// either of its faces (|N| is at most L times another side), so at least
/// min |N| / L_max; and every side is at most L_max = max L0 + sqrt(sum (L - L0)^2), the
/// stretching sum. A bending sum below half that bound rules every fold out; otherwise
/// [`most_folded`] looks at every hinge. On a mesh that is not nearly folded the sum lies
/// orders of magnitude below the bound.
fn folded(
    prep: &Prepared,
    k: &Moduli,
    fs: &FaceSums,
    ss: &SideSums,
    normals: &[f64],
) -> Option<(usize, f64)> {
    if k.k_b <= 0.0 {
        return None;
    }
    let inv_n = fs.max_inv_n.max_lane();
    if inv_n > 0.0 {
        let longest = prep.longest_rest_edge + ss.stretch.sum().sqrt();
        let bound = 0.5 * (2.0 / FOLD_TOLERANCE - 1.0) / (inv_n * longest);
        if ss.bend.sum() < bound {
            return None;
        }
    }
    let (hinge, cos) = most_folded(prep, normals);
    (cos <= -1.0 + FOLD_TOLERANCE).then_some((hinge, cos))
}

/// The smallest mesh face whose normal pass 1 set to zero: the report of a degenerate
/// face, off the hot path.
fn first_degenerate(prep: &Prepared, normals: &[f64]) -> Option<usize> {
    (0..prep.nrm_of_face.len()).find(|&f| {
        let o = prep.nrm_of_face[f] as usize;
        [normals[o], normals[o + W], normals[o + 2 * W]] == [0.0; 3]
    })
}

/// The hinge with the smallest n1.n2 and that value, from the flat unit normals: the
/// report of a fold, off the hot path.
fn most_folded(prep: &Prepared, normals: &[f64]) -> (usize, f64) {
    let normal = |f: u32| {
        let o = prep.nrm_of_face[f as usize] as usize;
        [normals[o], normals[o + W], normals[o + 2 * W]]
    };
    let mut best = (usize::MAX, f64::INFINITY);
    for (e, &[f1, f2]) in prep.edge_faces.iter().enumerate() {
        if f2 == NO_FACE {
            continue;
        }
        let (a, b) = (normal(f1), normal(f2));
        let c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        if c < best.1 {
            best = (prep.hinge_of_edge[e] as usize, c);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_unit_is_k_s_unless_a_ratio_leaves_the_safe_range() {
        let paper = Moduli::paper();
        assert_eq!(gradient_unit(&paper), paper.k_s);
        // A term that is off does not count.
        assert_eq!(gradient_unit(&Moduli { k_b: 0.0, ..paper }), paper.k_s);
        // No stretching, or a ratio that would overflow or fall below the normal range.
        assert_eq!(gradient_unit(&Moduli { k_s: 0.0, ..paper }), 1.0);
        assert_eq!(
            gradient_unit(&Moduli {
                k_s: 1e-300,
                ..paper
            }),
            1.0
        );
        assert_eq!(
            gradient_unit(&Moduli {
                k_s: 1e300,
                ..paper
            }),
            1.0
        );
    }
}
