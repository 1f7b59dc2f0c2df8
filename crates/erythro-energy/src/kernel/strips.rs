//! Strips: [`K`] faces in a row, each sharing a side with the next, as one lane.
//!
//! A strip runs through the points Q_0, ..., Q_{K+1}; its face i is {Q_i, Q_{i+1}, Q_{i+2}}.
//! The sides Q_j Q_{j+1} are its chain (the K - 1 inner ones are the hinges between
//! consecutive faces), the sides Q_i Q_{i+2} its long sides. A lane that holds a whole
//! strip reads K + 2 points instead of 3 K corners, computes its K - 1 inner hinges once
//! and without a gather, and hands K + 2 point gradients to the vertex pass instead of
//! 3 K corner gradients. The faces that no strip takes go through the per-face passes.
//!
//! The unnormalised normal of face i is N_i = sigma_i (Q_{i+1} - Q_i) x (Q_{i+2} - Q_{i+1}),
//! with sigma_i = +1 when the mesh lists the face in the order (Q_i, Q_{i+1}, Q_{i+2}) (up to
//! rotation) and -1 otherwise: the same N_f = (b - a) x (c - a) as the per-face passes.

use super::lanes::{F8, Isa, W};
use super::{
    FaceAcc, FaceCoeffs, FaceSums, GradCoeffs, OuterSide, SideAcc, SideConsts, SideSums, V3,
    across, add3, cross3, dot3, face_w, hinge, inv_sqrt_or_zero, load3, outer_side, scale3, store3,
    sub3,
};
use crate::reference::ReferenceState;
use erythro_mesh::{NO_FACE, TriMesh};

/// How a block of pieces joins its neighbours in a snake (`snakes`): `from_prev` when every
/// lane continues the snake of the previous block, `to_next` when every lane continues in
/// the next.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Link {
    pub from_prev: bool,
    pub to_next: bool,
}

/// Faces per strip.
pub(crate) const K: usize = 4;

/// Runs `$body` once per listed index, `$i` a constant: the passes' loops over a strip's
/// points, sides and faces are unrolled, so that their arrays stay in registers. The lists
/// are written for K = 4.
macro_rules! unroll {
    ($i:ident in [$($n:literal),*] $body:block) => {
        $( { let $i: usize = $n; $body } )*
    };
}
const _: () = assert!(K == 4, "the unroll! lists are written for K = 4");
/// Points per strip.
pub(crate) const P: usize = K + 2;

/// One strip: its points and its faces (mesh indices).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Strip {
    pub q: [u32; P],
    pub faces: [u32; K],
}

/// The points Q_0..Q_{m+1} of the faces `path` (m = path.len() <= K) as a strip, into
/// `q[..m + 2]`; `false` when the faces do not form one (each shares a side with the next,
/// every three consecutive ones share a point, no point twice).
fn points(faces: &[[u32; 3]], path: &[u32], q: &mut [u32; P]) -> bool {
    let m = path.len();
    let f = |i: usize| faces[path[i] as usize];
    let f0 = f(0);
    if m == 1 {
        q[..3].copy_from_slice(&f0);
        return true;
    }
    let Some(&q0) = f0.iter().find(|v| !f(1).contains(v)) else {
        return false;
    };
    let mut shared = [0u32; 2];
    let mut n = 0;
    for v in f0 {
        if v != q0 && n < 2 {
            shared[n] = v;
            n += 1;
        }
    }
    let (q1, q2) = if m >= 3 {
        match (f(2).contains(&shared[0]), f(2).contains(&shared[1])) {
            (false, true) => (shared[0], shared[1]),
            (true, false) => (shared[1], shared[0]),
            _ => return false,
        }
    } else {
        (shared[0], shared[1])
    };
    q[..3].copy_from_slice(&[q0, q1, q2]);
    for i in 1..m {
        let fi = f(i);
        if !(fi.contains(&q[i]) && fi.contains(&q[i + 1])) {
            return false;
        }
        let Some(&r) = fi.iter().find(|&&v| v != q[i] && v != q[i + 1]) else {
            return false;
        };
        q[i + 2] = r;
    }
    (1..m + 2).all(|a| !q[..a].contains(&q[a]))
}

/// Grows `path[..m]` to K faces through unused neighbours of its last face (or, with
/// `front`, of its first), fewest free neighbours first.
fn grow(
    faces: &[[u32; 3]],
    adj: &[[u32; 3]],
    used: &[bool],
    path: &mut [u32; K],
    m: usize,
    q: &mut [u32; P],
) -> bool {
    if m == K {
        return true;
    }
    let free = |g: u32, path: &[u32]| g != NO_FACE && !used[g as usize] && !path.contains(&g);
    let degree = |g: u32, path: &[u32]| {
        if free(g, path) {
            adj[g as usize].iter().filter(|&&h| free(h, path)).count()
        } else {
            usize::MAX
        }
    };
    for front in [false, true] {
        let end = if front { path[0] } else { path[m - 1] };
        let mut cands = adj[end as usize];
        cands.sort_by_key(|&g| degree(g, &path[..m]));
        for g in cands {
            if !free(g, &path[..m]) {
                continue;
            }
            if front {
                path.copy_within(0..m, 1);
                path[0] = g;
            } else {
                path[m] = g;
            }
            if points(faces, &path[..=m], q) && grow(faces, adj, used, path, m + 1, q) {
                return true;
            }
            if front {
                path.copy_within(1..=m, 0);
            }
        }
    }
    false
}

/// Which side k of a face with vertices `fv`, (v_k, v_k+1), is {u, v}.
pub(crate) fn side_of(fv: [u32; 3], u: u32, v: u32) -> Option<usize> {
    (0..3).find(|&k| {
        let (a, b) = (fv[k], fv[(k + 1) % 3]);
        (a == u && b == v) || (a == v && b == u)
    })
}

/// Per face and side (v0,v1), (v1,v2), (v2,v0): the face across, or `NO_FACE`.
pub(crate) fn adjacency(mesh: &TriMesh) -> Vec<[u32; 3]> {
    let topo = mesh.topology();
    (0..mesh.n_faces())
        .map(|f| topo.face_edges()[f].map(|e| across(mesh, e as usize, f as u32)))
        .collect()
}

/// A strip of K faces through face `f` and faces not yet `used`, grown greedily from `f`
/// (`adj` from [`adjacency`]).
pub(crate) fn grow_strip(
    faces: &[[u32; 3]],
    adj: &[[u32; 3]],
    used: &[bool],
    f: u32,
) -> Option<Strip> {
    let mut path = [f; K];
    let mut q = [0u32; P];
    grow(faces, adj, used, &mut path, 1, &mut q).then(|| {
        points(faces, &path, &mut q);
        Strip { q, faces: path }
    })
}

/// The model's data for one block of eight strips (ghost lanes: every point vertex 0,
/// every share and reference quantity 0).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StripBlock {
    /// Per point: 3 v, the index of its x in the flat positions.
    pub pts: [[u32; W]; P],
    /// Where the normal of the face across the chain's two end sides (Q_0 Q_1 and
    /// Q_K Q_{K+1}) and across each long side starts in the flat normals; the strip's own
    /// face on a boundary side.
    pub end_nb: [[u32; W]; 2],
    pub long_nb: [[u32; W]; K],
    /// sigma_i (+1 or -1).
    pub sigma: [F8; K],
    /// Rest lengths L0 (m) of the chain sides and the long sides.
    pub chain_l0: [F8; K + 1],
    pub long_l0: [F8; K],
    /// Share of the edge's stretching (1/2 inside, 1 on the boundary) and 1 for a hinge,
    /// 0 otherwise, for the two end sides and the long sides.
    pub end_share: [F8; 2],
    pub end_interior: [F8; 2],
    pub long_share: [F8; K],
    pub long_interior: [F8; K],
    /// Reference areas A_n0 (m^2) and 1 / (2 A_n0) (1/m^2), and the ghost lift of the
    /// degenerate-face test, per face.
    pub a0: [F8; K],
    pub half_inv_a0: [F8; K],
    pub ghost: [F8; K],
    /// How the block joins the blocks before and after it (`snakes`).
    pub link: Link,
}

/// Builds the strip blocks; `nrm_of_face` gives the flat offset of each face's normal.
/// Ghost lanes gather normal 0: their own normal is zero, so nothing they read counts.
pub(crate) fn strip_blocks(
    mesh: &TriMesh,
    reference: &ReferenceState,
    strips: &[Strip],
    links: &[Link],
    nrm_of_face: &[u32],
) -> Vec<StripBlock> {
    let topo = mesh.topology();
    let faces = mesh.faces();
    let edge_of = |f: u32, u: u32, v: u32| -> usize {
        let k = side_of(faces[f as usize], u, v).expect("the side belongs to the face");
        topo.face_edges()[f as usize][k] as usize
    };
    let outer = |f: u32, u: u32, v: u32| OuterSide::new(mesh, nrm_of_face, f, edge_of(f, u, v));
    let ghost_block = StripBlock {
        pts: [[0; W]; P],
        end_nb: [[0; W]; 2],
        long_nb: [[0; W]; K],
        sigma: [F8::splat(1.0); K],
        chain_l0: [F8::ZERO; K + 1],
        long_l0: [F8::ZERO; K],
        end_share: [F8::ZERO; 2],
        end_interior: [F8::ZERO; 2],
        long_share: [F8::ZERO; K],
        long_interior: [F8::ZERO; K],
        a0: [F8::ZERO; K],
        half_inv_a0: [F8::ZERO; K],
        ghost: [F8::splat(f64::INFINITY); K],
        link: Link::default(),
    };
    let mut blocks = vec![ghost_block; strips.len().div_ceil(W)];
    for (b, &link) in blocks.iter_mut().zip(links) {
        b.link = link;
    }
    for (s, st) in strips.iter().enumerate() {
        let (b, l) = (&mut blocks[s / W], s % W);
        let q = st.q;
        for (pt, &v) in b.pts.iter_mut().zip(&q) {
            pt[l] = 3 * v;
        }
        for i in 0..K {
            let f = st.faces[i];
            let fv = faces[f as usize];
            let tri = [q[i], q[i + 1], q[i + 2]];
            let same = (0..3).any(|r| (0..3).all(|k| fv[(k + r) % 3] == tri[k]));
            b.sigma[i].0[l] = if same { 1.0 } else { -1.0 };
            b.a0[i].0[l] = reference.face_areas()[f as usize];
            b.half_inv_a0[i].0[l] = 0.5 / reference.face_areas()[f as usize];
            b.ghost[i].0[l] = 0.0;
            let e = edge_of(f, q[i], q[i + 2]);
            b.long_l0[i].0[l] = reference.edge_lengths()[e];
            let side = outer(f, q[i], q[i + 2]);
            b.long_share[i].0[l] = side.share;
            b.long_interior[i].0[l] = side.interior;
            b.long_nb[i][l] = side.nb;
        }
        for j in 0..=K {
            let f = st.faces[j.min(K - 1)];
            b.chain_l0[j].0[l] = reference.edge_lengths()[edge_of(f, q[j], q[j + 1])];
        }
        for (end, (f, j)) in [(st.faces[0], 0), (st.faces[K - 1], K)]
            .into_iter()
            .enumerate()
        {
            let side = outer(f, q[j], q[j + 1]);
            b.end_share[end].0[l] = side.share;
            b.end_interior[end].0[l] = side.interior;
            b.end_nb[end][l] = side.nb;
        }
    }
    blocks
}

/// What strip pass 1 leaves for strip pass 2, per block.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StripTmp {
    /// Chain vectors Q_{j+1} - Q_j (m).
    c: [V3; K + 1],
    /// Lengths (m) and inverse lengths (1/m) of the chain and the long sides; 0 for a
    /// side of zero length.
    chain_len: [F8; K + 1],
    chain_inv: [F8; K + 1],
    long_len: [F8; K],
    long_inv: [F8; K],
    /// -K_B sigma_i / |N_i| (J/m^2, in the unit of [`super::gradient_unit`]), 0 on
    /// degenerate faces and ghosts.
    inv_n: [F8; K],
    /// K_a (A_n - A_n0) / A_n0 / 2 (J/m^2).
    q: [F8; K],
    /// N_z (m^2) and sigma_i (z of the three corners summed) (m).
    nz: [F8; K],
    zsum: [F8; K],
}

/// Strip pass 1: normals, side vectors and lengths, areas, volume pieces, local area.
#[inline(always)]
pub(crate) fn strip_face_pass<I: Isa>(
    isa: I,
    blocks: &[StripBlock],
    fc: FaceCoeffs,
    x: &[f64],
    normals: &mut [[V3; K]],
    tmp: &mut [StripTmp],
) -> FaceSums {
    let half_kl = isa.splat(0.5 * fc.k_local);
    let neg_k_b = isa.splat(-fc.k_b);
    let zero = isa.splat(0.0);
    let mut acc = FaceAcc::start(isa);
    let xs = [x, &x[1.min(x.len())..], &x[2.min(x.len())..]];
    // What a piece hands to the next piece of its snake: its last point, the z of the one
    // before, and its last chain side with its squared length.
    let mut carry_p = [zero; 3];
    let mut carry_z = zero;
    let mut carry_c = [zero; 3];
    let mut carry_cl2 = zero;
    for ((sb, o_n), o_t) in blocks.iter().zip(normals.iter_mut()).zip(tmp.iter_mut()) {
        // In streaming order, point by point, so that few values are live at a time.
        let mut p = [[zero; 3]; P];
        let mut c = [[zero; 3]; K + 1];
        let mut cl2 = [zero; K + 1];
        // A macro, not a closure: a closure may be compiled as a call without the target
        // features.
        macro_rules! chain {
            ($j:expr) => {{
                let j = $j;
                c[j] = sub3(p[j + 1], p[j]);
                cl2[j] = dot3(isa, c[j], c[j]);
                let inv = inv_sqrt_or_zero(isa, cl2[j]);
                o_t.c[j] = store3(isa, c[j]);
                o_t.chain_inv[j] = isa.store(inv);
                o_t.chain_len[j] = isa.store(cl2[j] * inv);
            }};
        }
        if sb.link.from_prev {
            // Pass 2 carries the first chain side itself: nothing of it is stored.
            (p[0][2], p[1], c[0], cl2[0]) = (carry_z, carry_p, carry_c, carry_cl2);
        } else {
            p[0] = isa.gather3(xs, &sb.pts[0]);
            p[1] = isa.gather3(xs, &sb.pts[1]);
            chain!(0);
        }
        unroll!(i in [0, 1, 2, 3] {
            p[i + 2] = isa.gather3(xs, &sb.pts[i + 2]);
            chain!(i + 1);
            let m = cross3(isa, c[i], c[i + 1]);
            let d = add3(c[i], c[i + 1]);
            let dl2 = dot3(isa, d, d);
            let dinv = inv_sqrt_or_zero(isa, dl2);
            o_t.long_inv[i] = isa.store(dinv);
            o_t.long_len[i] = isa.store(dl2 * dinv);
            let sigma = isa.load(sb.sigma[i]);
            let nz = sigma * m[2];
            let zsum = p[i][2] + p[i + 1][2] + p[i + 2][2];
            // The degenerate-face test at corner Q_i, between c_i and the long side.
            let (inv, r) = acc.add(
                dot3(isa, m, m),
                [cl2[i], dl2],
                isa.load(sb.ghost[i]),
                isa.load(sb.a0[i]),
                isa.load(sb.half_inv_a0[i]),
                nz,
                zsum,
            );
            let sinv = sigma * inv;
            o_n[i] = store3(isa, scale3(m, sinv));
            o_t.inv_n[i] = isa.store(neg_k_b * sinv);
            o_t.q[i] = isa.store(half_kl * r);
            o_t.nz[i] = isa.store(nz);
            o_t.zsum[i] = isa.store(sigma * zsum);
        });
        (carry_z, carry_p, carry_c, carry_cl2) = (p[K][2], p[K + 1], c[K], cl2[K]);
    }
    acc.finish()
}

/// The sum of `dz` over the faces at point `j` (faces j - 2, j - 1 and j of the strip):
/// the prism volume's dz moves the three corners of its face alike.
#[inline(always)]
fn point_dz<V: Copy + std::ops::Add<Output = V>>(dz: &[V; K], j: usize) -> V {
    let faces = j.saturating_sub(2)..(j + 1).min(K);
    let mut sum = dz[faces.start];
    for f in faces.skip(1) {
        sum = sum + dz[f];
    }
    sum
}

/// `acc + a x b`, with fused multiply-adds.
#[inline(always)]
fn cross_add<I: Isa>(isa: I, a: [I::V; 3], b: [I::V; 3], acc: [I::V; 3]) -> [I::V; 3] {
    [
        isa.fma(-a[2], b[1], isa.fma(a[1], b[2], acc[0])),
        isa.fma(-a[0], b[2], isa.fma(a[2], b[0], acc[1])),
        isa.fma(-a[1], b[0], isa.fma(a[0], b[1], acc[2])),
    ]
}

/// Strip pass 2: the sides' stretching and bending and, with `GRAD`, the gradient of each
/// strip point into `points`.
///
/// `ALL`: every term is on, K_S is the gradient's unit (`gradient_unit`) and the surface is
/// closed (the model's usual case), so the flags are constants, K_S drops out and every
/// outer side is half of a hinge.
#[inline(always)]
#[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
pub(crate) fn strip_side_pass<I: Isa, const GRAD: bool, const ALL: bool>(
    isa: I,
    blocks: &[StripBlock],
    gc: &GradCoeffs,
    all_normals: &[f64],
    normals: &[[V3; K]],
    tmp: &[StripTmp],
    points: &mut [[V3; P]],
) -> SideSums {
    let zero = isa.splat(0.0);
    let k = SideConsts::new(isa, gc);
    let mut acc = SideAcc::start(isa);
    let terms = gc.terms(ALL);
    let (sides, bending, volume) = (terms.sides, terms.bending, terms.volume);
    let ns = super::rows(all_normals);
    // What a piece hands to the next piece of its snake (`snakes`): the gradient h and the
    // vector of the chain side between them, the bending sums that side gives the next
    // piece's first face, the gradient of the point they share so far, and the volume's
    // dz at the next one.
    let mut carry_h = [zero; 3];
    let mut carry_c = [zero; 3];
    let mut carry_sum_n = [zero; 3];
    let mut carry_sum_c = zero;
    let mut carry_g = [zero; 3];
    let mut carry_dz = zero;
    for j in 0..tmp.len() {
        let (sb, t) = (&blocks[j], &tmp[j]);
        let link = sb.link;
        // Face by face, in streaming order, so that few values are live at a time: face i
        // is complete once the hinge to face i + 1 is done, and point i once face i is.
        let mut n = [[zero; 3]; K];
        let mut sum_n = [[zero; 3]; K];
        let mut sum_c = [zero; K];
        let mut s_chain = [zero; K + 1];
        let mut s_long = [zero; K];
        let mut c = [[zero; 3]; K + 1];
        // h_j = dE/dc_j, the gradient with respect to the chain vectors; point j then gets
        // h_{j-1} - h_j (c_j = Q_{j+1} - Q_j). A long side is c_i + c_{i+1}.
        let mut h = [[zero; 3]; K + 1];
        let mut dz = [zero; K];
        n[0] = load3(isa, &normals[j][0]);
        // A macro, not a closure (see the chain of pass 1).
        macro_rules! outer {
            ($i:expr, $len:expr, $inv:expr, $l0:expr, $share:expr, $interior:expr, $nb:expr) => {{
                outer_side::<I, GRAD>(
                    isa,
                    &k,
                    bending,
                    n[$i],
                    isa.load($len),
                    isa.load($inv),
                    isa.load($l0),
                    &$share,
                    &$interior,
                    // With ALL every outer side is half of a hinge.
                    ALL,
                    ns,
                    $nb,
                    &mut acc,
                    &mut sum_n[$i],
                    &mut sum_c[$i],
                )
            }};
        }
        // The hinge between face i and the face with normal $nb (the next face of the
        // strip, or the first of the next piece), whole: both faces are in the lane.
        macro_rules! inner {
            ($i:expr, $jc:expr, $nb:expr, $sum_n:expr, $sum_c:expr) => {{
                let (i, jc) = ($i, $jc);
                let len = isa.load(t.chain_len[jc]);
                let dl = len - isa.load(sb.chain_l0[jc]);
                acc.stretch = isa.fma(dl, dl, acc.stretch);
                // With ALL, K_S is the unit (`gradient_unit`).
                let mut dedl = if ALL { dl } else { k.k_s * dl };
                if bending {
                    let nb = $nb;
                    let c = dot3(isa, n[i], nb);
                    // 2 f: the hinge counts as the two face sides the per-face sums expect.
                    let (f2, dedc) = hinge(isa, &k, c, len, k.one, true);
                    acc.bend = isa.fma(len, f2, acc.bend);
                    dedl = isa.fma(k.quarter_k_b, f2, dedl);
                    if GRAD {
                        for d in 0..3 {
                            sum_n[i][d] = isa.fma(dedc, nb[d], sum_n[i][d]);
                            $sum_n[d] = isa.fma(dedc, n[i][d], $sum_n[d]);
                        }
                        let dc = dedc * c;
                        sum_c[i] += dc;
                        $sum_c += dc;
                    }
                }
                dedl * isa.load(t.chain_inv[jc])
            }};
        }
        if link.from_prev {
            // The previous piece did the chain side Q_0 Q_1 (its last).
            sum_n[0] = carry_sum_n;
            sum_c[0] = carry_sum_c;
            if GRAD {
                (c[0], h[0]) = (carry_c, carry_h);
            }
        } else {
            if sides {
                s_chain[0] = outer!(
                    0,
                    t.chain_len[0],
                    t.chain_inv[0],
                    sb.chain_l0[0],
                    sb.end_share[0],
                    sb.end_interior[0],
                    &sb.end_nb[0]
                );
            }
            if GRAD {
                c[0] = load3(isa, &t.c[0]);
                if sides {
                    h[0] = scale3(c[0], s_chain[0]);
                }
            }
        }
        unroll!(i in [0, 1, 2, 3] {
            if sides {
                s_long[i] = outer!(
                    i,
                    t.long_len[i],
                    t.long_inv[i],
                    sb.long_l0[i],
                    sb.long_share[i],
                    sb.long_interior[i],
                    &sb.long_nb[i]
                );
            }
            if i + 1 < K {
                n[i + 1] = load3(isa, &normals[j][i + 1]);
                if sides {
                    s_chain[i + 1] = inner!(i, i + 1, n[i + 1], sum_n[i + 1], sum_c[i + 1]);
                }
            } else if sides {
                if link.to_next {
                    carry_sum_n = [zero; 3];
                    carry_sum_c = zero;
                    s_chain[K] = inner!(
                        K - 1,
                        K,
                        load3(isa, &normals[j + 1][0]),
                        carry_sum_n,
                        carry_sum_c
                    );
                } else {
                    // Nothing to hand on: the old sums die here instead of living through
                    // the block (and the registers they would hold).
                    carry_sum_n = [zero; 3];
                    carry_sum_c = zero;
                    s_chain[K] = outer!(
                        K - 1,
                        t.chain_len[K],
                        t.chain_inv[K],
                        sb.chain_l0[K],
                        sb.end_share[1],
                        sb.end_interior[1],
                        &sb.end_nb[1]
                    );
                }
            }
            if GRAD {
                c[i + 1] = load3(isa, &t.c[i + 1]);
                if sides {
                    h[i + 1] = scale3(c[i + 1], s_chain[i + 1]);
                    for d in 0..3 {
                        let long = c[i][d] + c[i + 1][d];
                        h[i][d] = isa.fma(s_long[i], long, h[i][d]);
                        h[i + 1][d] = isa.fma(s_long[i], long, h[i + 1][d]);
                    }
                }
                // W times sigma: the gradients below go through the unsigned cross
                // product.
                let (w, dz_i) = face_w(
                    isa,
                    terms,
                    &k,
                    n[i],
                    (k.half_de_da + isa.load(t.q[i])) * isa.load(sb.sigma[i]),
                    sum_n[i],
                    sum_c[i],
                    isa.load(t.inv_n[i]),
                    isa.load(t.zsum[i]),
                    isa.load(t.nz[i]),
                );
                dz[i] = dz_i;
                // d(w . (c_i x c_{i+1})) = (c_{i+1} x w) . dc_i + (w x c_i) . dc_{i+1}
                h[i] = cross_add(isa, c[i + 1], w, h[i]);
                h[i + 1] = cross_add(isa, w, c[i], h[i + 1]);
                // Point i is complete.
                let mut g = if i == 0 {
                    if link.from_prev {
                        sub3(carry_g, h[0])
                    } else {
                        [-h[0][0], -h[0][1], -h[0][2]]
                    }
                } else {
                    sub3(h[i - 1], h[i])
                };
                if volume {
                    g[2] += point_dz(&dz, i);
                    if i == 1 && link.from_prev {
                        g[2] += carry_dz;
                    }
                }
                points[j][i] = store3(isa, g);
            }
        });
        if GRAD {
            let mut g = h[K - 1];
            let mut dz_last = zero;
            if volume {
                g[2] += point_dz(&dz, K);
                dz_last = point_dz(&dz, K + 1);
            }
            if link.to_next {
                // Points K and K + 1 are the next piece's points 0 and 1.
                (carry_g, carry_dz, carry_h, carry_c) = (g, dz_last, h[K], c[K]);
            } else {
                let mut last = h[K];
                last[2] += dz_last;
                points[j][K] = store3(isa, sub3(g, h[K]));
                points[j][K + 1] = store3(isa, last);
                (carry_g, carry_dz, carry_h, carry_c) = ([zero; 3], zero, [zero; 3], [zero; 3]);
            }
        }
    }
    acc.finish(isa)
}
