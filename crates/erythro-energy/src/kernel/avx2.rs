//! AVX2 + FMA copies of the kernel's three passes (x86-64), chosen at run time.
//!
//! Same layout and same formulas as the baseline passes in `mod.rs`, with these choices:
//! - Pass 1 loads the corners of four faces as records, transposes them into x, y and z
//!   lanes (one face per lane) and does everything else, square root and division
//!   included, four faces at a time.
//! - Pass 2 forms the two dot products of four edges at once from the records
//!   (a transposed horizontal sum), then one square root and one division serve four
//!   edges: with q = 1 / (L (1 + c)), 1/L = q (1 + c) and 1/(1 + c) = q L.
//! - Pass 3 keeps one face per iteration with x, y and z in the lanes of one register,
//!   which needs no transposes for the gathers and the scatter. It runs as two loops, the
//!   first gathering W_f and the sides' s_e into scratch, the second turning them into
//!   corner gradients: two short dependency chains per face instead of one long one.
//!
//! Every intrinsic used is a safe function inside these `#[target_feature]` functions;
//! records become registers through `bytemuck::cast`.

use super::Coeffs;
use super::{
    DEGENERATE_SIN2, EdgeIn, EdgeOut, EdgeSums, FOLD_TOLERANCE, FaceIn, FaceOut, FaceSums,
    GradCoeffs, H_CD, H_DEDC, H_S, Prepared, Rec,
};
use bytemuck::cast;
use std::arch::x86_64::*;

/// `s` as blocks of four (its length is a multiple of four).
fn blocks<T>(s: &[T]) -> impl Iterator<Item = &[T; 4]> {
    s.chunks_exact(4)
        .map(|c| c.try_into().expect("chunks_exact gives blocks of four"))
}

/// `s` as mutable blocks of four (its length is a multiple of four).
fn blocks_mut<T>(s: &mut [T]) -> impl Iterator<Item = &mut [T; 4]> {
    s.chunks_exact_mut(4)
        .map(|c| c.try_into().expect("chunks_exact gives blocks of four"))
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn ld(r: &Rec) -> __m256d {
    cast(r.0)
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn ld4(a: &[f64; 4]) -> __m256d {
    cast(*a)
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn set1(x: f64) -> __m256d {
    _mm256_set1_pd(x)
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn lanes(v: __m256d) -> [f64; 4] {
    cast(v)
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn hsum(v: __m256d) -> f64 {
    let a = lanes(v);
    (a[0] + a[1]) + (a[2] + a[3])
}

/// The x, y and z lanes of four records: `[x0 x1 x2 x3]`, `[y0 ..]`, `[z0 ..]`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn transpose3(p: [__m256d; 4]) -> [__m256d; 3] {
    let t0 = _mm256_unpacklo_pd(p[0], p[1]); // x0 x1 z0 z1
    let t1 = _mm256_unpackhi_pd(p[0], p[1]); // y0 y1 w0 w1
    let t2 = _mm256_unpacklo_pd(p[2], p[3]); // x2 x3 z2 z3
    let t3 = _mm256_unpackhi_pd(p[2], p[3]); // y2 y3 w2 w3
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
    ]
}

/// Four records `[x_i, y_i, z_i, w_i]` from the lanes x, y, z and w.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn transpose4(x: __m256d, y: __m256d, z: __m256d, w: __m256d) -> [__m256d; 4] {
    let t0 = _mm256_unpacklo_pd(x, y); // x0 y0 x2 y2
    let t1 = _mm256_unpackhi_pd(x, y); // x1 y1 x3 y3
    let t2 = _mm256_unpacklo_pd(z, w); // z0 w0 z2 w2
    let t3 = _mm256_unpackhi_pd(z, w); // z1 w1 z3 w3
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
        _mm256_permute2f128_pd::<0x31>(t1, t3),
    ]
}

/// `[sum(v0), sum(v1), sum(v2), sum(v3)]`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn hsum4(v: [__m256d; 4]) -> __m256d {
    let h01 = _mm256_hadd_pd(v[0], v[1]); // v0_01 v1_01 v0_23 v1_23
    let h23 = _mm256_hadd_pd(v[2], v[3]); // v2_01 v3_01 v2_23 v3_23
    let straight = _mm256_blend_pd::<0b1100>(h01, h23); // v0_01 v1_01 v2_23 v3_23
    let swapped = _mm256_permute2f128_pd::<0x21>(h01, h23); // v0_23 v1_23 v2_01 v3_01
    _mm256_add_pd(straight, swapped)
}

/// The cross product of the x, y, z lanes; the w lane is 0 when either w lane is 0.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cross(a: __m256d, b: __m256d) -> __m256d {
    const YZX: i32 = 0b11_00_10_01;
    let a_yzx = _mm256_permute4x64_pd::<YZX>(a);
    let b_yzx = _mm256_permute4x64_pd::<YZX>(b);
    // [a0 b1 - a1 b0, a1 b2 - a2 b1, a2 b0 - a0 b2, .] = (z, x, y) of a x b
    let c = _mm256_fmsub_pd(a, b_yzx, _mm256_mul_pd(a_yzx, b));
    _mm256_permute4x64_pd::<YZX>(c)
}

#[target_feature(enable = "avx2,fma")]
pub(super) fn face_pass(
    prep: &Prepared,
    k_local: f64,
    x4: &[Rec],
    start: usize,
    out: FaceOut<'_>,
) -> FaceSums {
    let n = out.normals.len();
    let fv = blocks(&prep.faces[start..start + n]);
    let a0s = blocks(&prep.a0[start..start + n]);
    let inv_a0s = blocks(&prep.inv_a0[start..start + n]);
    let o_n = blocks_mut(out.normals);
    let o_sides = out.side_l2.chunks_exact_mut(3 * 4);
    let o_inv = blocks_mut(out.inv_len);
    let o_nz = blocks_mut(out.nz);
    let o_q = blocks_mut(out.q);
    let zero = _mm256_setzero_pd();
    let one = set1(1.0);
    let half = set1(0.5);
    let tol = set1(DEGENERATE_SIN2);
    let kq = set1(0.5 * k_local);
    let mut area = zero;
    let mut volume6 = zero;
    let mut local = zero;
    let mut degenerate = usize::MAX;
    let it = fv
        .zip(a0s.zip(inv_a0s))
        .zip(o_n.zip(o_sides))
        .zip(o_inv.zip(o_nz.zip(o_q)));
    for (b, (((f, (a0, inv_a0)), (on, sides)), (oi, (onz, oq)))) in it.enumerate() {
        let corner = |k: usize| {
            transpose3([
                ld(&x4[f[0].v[k] as usize]),
                ld(&x4[f[1].v[k] as usize]),
                ld(&x4[f[2].v[k] as usize]),
                ld(&x4[f[3].v[k] as usize]),
            ])
        };
        let [ax, ay, az] = corner(0);
        let [bx, by, bz] = corner(1);
        let [cx, cy, cz] = corner(2);
        let (e1x, e1y, e1z) = (
            _mm256_sub_pd(bx, ax),
            _mm256_sub_pd(by, ay),
            _mm256_sub_pd(bz, az),
        );
        let (e2x, e2y, e2z) = (
            _mm256_sub_pd(cx, ax),
            _mm256_sub_pd(cy, ay),
            _mm256_sub_pd(cz, az),
        );
        let nx = _mm256_fmsub_pd(e1y, e2z, _mm256_mul_pd(e1z, e2y));
        let ny = _mm256_fmsub_pd(e1z, e2x, _mm256_mul_pd(e1x, e2z));
        let nz = _mm256_fmsub_pd(e1x, e2y, _mm256_mul_pd(e1y, e2x));
        let len2 = _mm256_fmadd_pd(nz, nz, _mm256_fmadd_pd(ny, ny, _mm256_mul_pd(nx, nx)));
        let l1 = _mm256_fmadd_pd(e1z, e1z, _mm256_fmadd_pd(e1y, e1y, _mm256_mul_pd(e1x, e1x)));
        let l2 = _mm256_fmadd_pd(e2z, e2z, _mm256_fmadd_pd(e2y, e2y, _mm256_mul_pd(e2x, e2x)));
        let (e3x, e3y, e3z) = (
            _mm256_sub_pd(e2x, e1x),
            _mm256_sub_pd(e2y, e1y),
            _mm256_sub_pd(e2z, e1z),
        );
        let l3 = _mm256_fmadd_pd(e3z, e3z, _mm256_fmadd_pd(e3y, e3y, _mm256_mul_pd(e3x, e3x)));
        // Sides (v0,v1), (v1,v2), (v2,v0), four faces each (see side_slot).
        for (o, v) in sides.chunks_exact_mut(4).zip([l1, l3, l2]) {
            o.copy_from_slice(&lanes(v));
        }
        let threshold = _mm256_mul_pd(tol, _mm256_mul_pd(l1, l2));
        let len = _mm256_sqrt_pd(len2);
        let ok = _mm256_cmp_pd::<_CMP_GT_OQ>(len2, threshold);
        let inv = _mm256_and_pd(ok, _mm256_div_pd(one, len));
        let a = _mm256_mul_pd(half, len);
        let a0 = ld4(a0);
        let r = _mm256_mul_pd(_mm256_sub_pd(a, a0), ld4(inv_a0));
        *oi = lanes(inv);
        *onz = lanes(nz);
        *oq = lanes(_mm256_mul_pd(kq, r));
        area = _mm256_add_pd(area, a);
        // Prism construction (Eqs 11-12): signed projected xy area N_z / 2 times mean z.
        let zsum = _mm256_add_pd(_mm256_add_pd(az, bz), cz);
        volume6 = _mm256_fmadd_pd(nz, zsum, volume6);
        local = _mm256_fmadd_pd(_mm256_mul_pd(a0, r), r, local);
        let recs = transpose4(
            _mm256_mul_pd(nx, inv),
            _mm256_mul_pd(ny, inv),
            _mm256_mul_pd(nz, inv),
            zero,
        );
        for (o, r) in on.iter_mut().zip(recs) {
            o.0 = lanes(r);
        }
        // NaN coordinates are not a degenerate face: they surface as Status::NonFinite.
        let bad = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(len2, threshold));
        if bad != 0 && degenerate == usize::MAX {
            degenerate = (0..4)
                .filter(|&l| bad & (1 << l) != 0)
                .map(|l| start + 4 * b + l)
                .find(|&face| face < prep.n_faces)
                .unwrap_or(usize::MAX);
        }
    }
    FaceSums {
        area: hsum(area),
        volume6: hsum(volume6),
        local: hsum(local),
        degenerate,
    }
}

#[target_feature(enable = "avx2,fma")]
pub(super) fn edge_pass(
    prep: &Prepared,
    k: &Coeffs,
    side_l2: &[f64],
    normals: &[Rec],
    start: usize,
    out: EdgeOut<'_>,
) -> EdgeSums {
    let n = out.hinges.len();
    let es = blocks(&prep.edge_side[start..start + n]);
    let ef = blocks(&prep.edge_f[start..start + n]);
    let l0s = blocks(&prep.l0[start..start + n]);
    let ints = blocks(&prep.interior[start..start + n]);
    let shares = blocks(&prep.share[start..start + n]);
    let o_h = blocks_mut(out.hinges);
    let zero = _mm256_setzero_pd();
    let one = set1(1.0);
    let two = set1(2.0);
    let fold = set1(FOLD_TOLERANCE);
    // Keeps q = 1 / (L (1 + c)) finite on zero-length edges.
    let tiny = set1(1e-150);
    let inf = set1(f64::INFINITY);
    let k_s = set1(k.k_s);
    let k_b = set1(k.k_b);
    let half_k_b = set1(0.5 * k.k_b);
    let mut stretch = zero;
    let mut bend = zero;
    let mut min_c = inf;
    let mut min_e = zero;
    let mut idx = _mm256_add_pd(set1(start as f64), _mm256_setr_pd(0.0, 1.0, 2.0, 3.0));
    let four = set1(4.0);
    let it = es.zip(ef).zip(l0s.zip(ints).zip(shares)).zip(o_h);
    for (((es, ef), ((l0, interior), share)), oh) in it {
        let mut nn = [zero; 4];
        for l in 0..4 {
            nn[l] = _mm256_mul_pd(
                ld(&normals[ef[l][0] as usize]),
                ld(&normals[ef[l][1] as usize]),
            );
        }
        let l2 = _mm256_setr_pd(
            side_l2[es[0] as usize],
            side_l2[es[1] as usize],
            side_l2[es[2] as usize],
            side_l2[es[3] as usize],
        );
        let c = hsum4(nn);
        let interior = ld4(interior);
        let len = _mm256_sqrt_pd(l2);
        let cp = _mm256_max_pd(_mm256_add_pd(one, c), fold);
        let len_safe = _mm256_max_pd(len, tiny);
        let q = _mm256_div_pd(one, _mm256_mul_pd(len_safe, cp));
        let has_len = _mm256_cmp_pd::<_CMP_GT_OQ>(l2, zero);
        let inv_len = _mm256_and_pd(has_len, _mm256_mul_pd(q, cp));
        let inv_cp = _mm256_mul_pd(q, len_safe);
        let dl = _mm256_sub_pd(len, ld4(l0));
        stretch = _mm256_fmadd_pd(dl, dl, stretch);
        // (1 - c)/(1 + c) = (2 - cp)/cp
        let f = _mm256_mul_pd(_mm256_mul_pd(_mm256_sub_pd(two, cp), inv_cp), interior);
        bend = _mm256_fmadd_pd(len, f, bend);
        let dedl = _mm256_fmadd_pd(k_s, dl, _mm256_mul_pd(half_k_b, f));
        // d/dc of 1/2 K_B L (1 - c)/(1 + c) = -K_B L / (1 + c)^2
        let dedc = _mm256_mul_pd(
            _mm256_mul_pd(_mm256_mul_pd(k_b, len), _mm256_mul_pd(inv_cp, inv_cp)),
            interior,
        );
        let dedc = _mm256_sub_pd(zero, dedc);
        let s = _mm256_mul_pd(_mm256_mul_pd(dedl, inv_len), ld4(share));
        // Lanes H_DEDC, H_CD, H_S.
        let recs = transpose4(dedc, _mm256_mul_pd(dedc, c), s, zero);
        for (o, r) in oh.iter_mut().zip(recs) {
            o.0 = lanes(r);
        }
        let is_hinge = _mm256_cmp_pd::<_CMP_GT_OQ>(interior, zero);
        let cm = _mm256_blendv_pd(inf, c, is_hinge);
        let lower = _mm256_cmp_pd::<_CMP_LT_OQ>(cm, min_c);
        min_c = _mm256_blendv_pd(min_c, cm, lower);
        min_e = _mm256_blendv_pd(min_e, idx, lower);
        idx = _mm256_add_pd(idx, four);
    }
    let mut sums = EdgeSums {
        stretch: hsum(stretch),
        bend: hsum(bend),
        ..EdgeSums::ZERO
    };
    for (c, e) in lanes(min_c).into_iter().zip(lanes(min_e)) {
        if c < sums.min_c {
            sums.min_c = c;
            sums.min_c_edge = e as usize;
        }
    }
    sums
}

#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) fn face_grad_pass(
    prep: &Prepared,
    gc: &GradCoeffs,
    x4: &[Rec],
    fi: FaceIn<'_>,
    ei: EdgeIn<'_>,
    range: std::ops::Range<usize>,
    wbuf: &mut [Rec],
    grad: &mut [Rec],
) {
    let (wbuf, sbuf) = wbuf.split_at_mut(wbuf.len() / 2);
    let zero = _mm256_setzero_pd();
    let half_de_da = set1(gc.half_de_da);
    // Only z carries the volume term.
    let dv6_z = _mm256_setr_pd(0.0, 0.0, gc.de_dv6, 0.0);
    // Part A: W_f = dE/dN_f per face, without the volume term's z part (short chains).
    for (f, (wf, sf)) in range.clone().zip(wbuf.iter_mut().zip(sbuf.iter_mut())) {
        let n = ld(&fi.normals[f]);
        let t = &prep.faces[f];
        let h = t.e.map(|e| &ei.hinges[e as usize].0);
        sf.0 = [h[0][H_S], h[1][H_S], h[2][H_S], 0.0];
        let mut w = zero;
        if gc.area_terms {
            // dA_f/dN_f = n / 2
            w = _mm256_mul_pd(n, _mm256_add_pd(half_de_da, set1(fi.q[f])));
        }
        if gc.bending {
            // dc/dN_1 = (n_2 - c n_1) / |N_1|, summed over the three sides:
            // sum(dE/dc n_other) - n sum(dE/dc c).
            let s0 = _mm256_mul_pd(ld(&fi.normals[t.nb[0] as usize]), set1(h[0][H_DEDC]));
            let s1 = _mm256_mul_pd(ld(&fi.normals[t.nb[1] as usize]), set1(h[1][H_DEDC]));
            let s2 = _mm256_fnmadd_pd(
                n,
                set1(h[0][H_CD] + h[1][H_CD] + h[2][H_CD]),
                _mm256_mul_pd(ld(&fi.normals[t.nb[2] as usize]), set1(h[2][H_DEDC])),
            );
            let dn = _mm256_add_pd(_mm256_add_pd(s0, s1), s2);
            w = _mm256_fmadd_pd(dn, set1(fi.inv_len[f]), w);
        }
        wf.0 = lanes(w);
    }
    // Part B: corner gradients and the scatter.
    for (f, (w, sf)) in range.zip(wbuf.iter().zip(sbuf.iter())) {
        let t = &prep.faces[f];
        let [ia, ib, ic] = t.v.map(|v| v as usize);
        let pa = ld(&x4[ia]);
        let pb = ld(&x4[ib]);
        let pc = ld(&x4[ic]);
        let e1 = _mm256_sub_pd(pb, pa);
        let e2 = _mm256_sub_pd(pc, pa);
        let mut w = ld(w);
        let mut dz = zero;
        if gc.volume {
            // V_f = N_z (z_a + z_b + z_c) / 6
            let psum = _mm256_add_pd(_mm256_add_pd(pa, pb), pc);
            w = _mm256_fmadd_pd(psum, dv6_z, w);
            dz = _mm256_mul_pd(set1(fi.nz[f]), dv6_z);
        }
        // d(W . (e1 x e2)) = (e2 x W) . de1 + (W x e1) . de2
        let mut gb = cross(e2, w);
        let mut gcc = cross(w, e1);
        let mut ga = _mm256_sub_pd(dz, _mm256_add_pd(gb, gcc));
        gb = _mm256_add_pd(gb, dz);
        gcc = _mm256_add_pd(gcc, dz);
        if gc.edges {
            // The face's share of s_e (x_a - x_b) for the sides (v0,v1), (v1,v2), (v2,v0).
            let s = &sf.0;
            let t0 = _mm256_mul_pd(e1, set1(s[0]));
            let t1 = _mm256_mul_pd(_mm256_sub_pd(e1, e2), set1(s[1]));
            let t2 = _mm256_mul_pd(e2, set1(s[2]));
            ga = _mm256_sub_pd(ga, _mm256_add_pd(t0, t2));
            gb = _mm256_add_pd(gb, _mm256_add_pd(t0, t1));
            gcc = _mm256_sub_pd(_mm256_add_pd(gcc, t2), t1);
        }
        grad[ia].0 = lanes(_mm256_add_pd(ld(&grad[ia]), ga));
        grad[ib].0 = lanes(_mm256_add_pd(ld(&grad[ib]), gb));
        grad[ic].0 = lanes(_mm256_add_pd(ld(&grad[ic]), gcc));
    }
}
