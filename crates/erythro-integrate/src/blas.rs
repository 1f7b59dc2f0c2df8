//! Level-1 kernels on flat `f64` slices, written so that LLVM vectorises them: eight partial
//! sums per dot product instead of one long dependency chain, and fused passes (an update
//! and the next dot product in one sweep) so that each vector is read once per use.
//!
//! The order of every sum is fixed by the code, not by the instruction set: element `j` of
//! a slice goes to lane `j % 8` (node `j` to lane `j % 8` in the per-node reductions), the
//! elements past the last full block of eight are summed in order into a tail, and the lanes
//! are combined pairwise, `((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7))`, before the
//! tail is added (the single-precision sweeps of `plbfgs` use sixteen lanes, combined in lane
//! order). No multiply-add is fused (Rust never contracts `a * b + c`), so a run gives
//! the same bits whatever vector width LLVM picks, on every x86-64 CPU. The results differ
//! from a plain running sum in the last bits.

/// Lanes of partial sums: two independent 4-lane accumulators hide the latency of the adds.
const LANES: usize = 8;

/// The lanes combined by halving, `((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7))`: the
/// order in which 2-, 4- and 8-wide registers holding consecutive lanes reduce without a
/// shuffle. Pairing lanes otherwise (`(l0 + l4) + (l1 + l5)` first) leads LLVM's SLP
/// vectoriser to gather lanes 0 and 2 into one register, with a shuffle per load, which made
/// the fused sweeps 1.6 times slower.
fn reduce(acc: [f64; LANES]) -> f64 {
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// `(s.y, s.s, y.y)` of the L-BFGS pair `s = a d`, `y = g1 - g0`, without storing it.
pub(crate) fn pair_stats(a: f64, d: &[f64], g0: &[f64], g1: &[f64]) -> (f64, f64, f64) {
    let n = d.len();
    assert!(g0.len() == n && g1.len() == n);
    let (mut sy, mut ss, mut yy) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let split = n - n % LANES;
    for ((dc, g0c), g1c) in d[..split]
        .chunks_exact(LANES)
        .zip(g0.chunks_exact(LANES))
        .zip(g1.chunks_exact(LANES))
    {
        for k in 0..LANES {
            let sv = a * dc[k];
            let yv = g1c[k] - g0c[k];
            sy[k] += sv * yv;
            ss[k] += sv * sv;
            yy[k] += yv * yv;
        }
    }
    let (mut sy_t, mut ss_t, mut yy_t) = (0.0, 0.0, 0.0);
    for j in split..n {
        let sv = a * d[j];
        let yv = g1[j] - g0[j];
        sy_t += sv * yv;
        ss_t += sv * sv;
        yy_t += yv * yv;
    }
    (reduce(sy) + sy_t, reduce(ss) + ss_t, reduce(yy) + yy_t)
}

/// `a . b` of a double- and a single-precision vector, in double precision (`plbfgs`'s
/// global mode against its stored pairs).
pub(crate) fn dot_mixed(a: &[f64], b: &[f32]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(a, b)| a * f64::from(*b))
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..LANES {
            acc[k] += x[k] * f64::from(y[k]);
        }
    }
    reduce(acc) + tail
}

/// Stores `y = f (g1 - g0)` and `w = f (p1 - p0)` in single precision and returns `y . w`
/// of the double-precision values (a pair of `plbfgs`: y scaled to unit length, w = P^-1 y
/// with the same factor).
pub(crate) fn store_pair32(
    f: f64,
    (g1, g0): (&[f64], &[f64]),
    (p1, p0): (&[f64], &[f64]),
    y: &mut [f32],
    w: &mut [f32],
) -> f64 {
    let n = y.len();
    assert!(w.len() == n && g1.len() == n && g0.len() == n && p1.len() == n && p0.len() == n);
    let mut acc = [0.0f64; LANES];
    let split = n - n % LANES;
    let (yh, yt) = y.split_at_mut(split);
    let (wh, wt) = w.split_at_mut(split);
    for ((((yc, wc), (g1c, g0c)), p1c), p0c) in yh
        .chunks_exact_mut(LANES)
        .zip(wh.chunks_exact_mut(LANES))
        .zip(g1.chunks_exact(LANES).zip(g0.chunks_exact(LANES)))
        .zip(p1.chunks_exact(LANES))
        .zip(p0.chunks_exact(LANES))
    {
        let (mut yv, mut wv) = ([0.0; LANES], [0.0; LANES]);
        for k in 0..LANES {
            yv[k] = f * (g1c[k] - g0c[k]);
            wv[k] = f * (p1c[k] - p0c[k]);
        }
        for k in 0..LANES {
            yc[k] = yv[k] as f32;
            wc[k] = wv[k] as f32;
        }
        for k in 0..LANES {
            acc[k] += yv[k] * wv[k];
        }
    }
    let mut tail = 0.0;
    for (k, (y, w)) in yt.iter_mut().zip(wt.iter_mut()).enumerate() {
        let j = split + k;
        let (yv, wv) = (f * (g1[j] - g0[j]), f * (p1[j] - p0[j]));
        *y = yv as f32;
        *w = wv as f32;
        tail += yv * wv;
    }
    reduce(acc) + tail
}

/// Coordinates of one block of [`LANES`] nodes (3-vectors stored flat).
const BLOCK3: usize = 3 * LANES;

/// `max_i |v_i|^2` of the 3-vectors `v` stored flat `[x0, y0, z0, x1, ...]`; NaN entries
/// are passed over, as by `f64::max`. A maximum does not depend on its order, so this is the
/// plain loop's value bit for bit.
pub(crate) fn max_norm_squared(v: &[f64]) -> f64 {
    assert!(v.len().is_multiple_of(3));
    let mut mx = [0.0f64; LANES];
    let blocks = v.chunks_exact(BLOCK3);
    let tail = blocks.remainder();
    for c in blocks {
        for k in 0..LANES {
            let n2 =
                c[3 * k] * c[3 * k] + c[3 * k + 1] * c[3 * k + 1] + c[3 * k + 2] * c[3 * k + 2];
            // `>` rather than `f64::max`: one packed maximum, and a NaN leaves the lane as is.
            if n2 > mx[k] {
                mx[k] = n2;
            }
        }
    }
    let mut m = mx.into_iter().fold(0.0, f64::max);
    for c in tail.chunks_exact(3) {
        m = m.max(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    }
    m
}

/// `(max_i |v_i|, sum_i |v_i|)` of the 3-vectors `v` stored flat, the sum in the lanes and
/// order of the module doc; the maximum is `max_norm_squared(v).sqrt()` bit for bit (the
/// square root is correctly rounded, so monotonic).
pub(crate) fn norm_stats(v: &[f64]) -> (f64, f64) {
    assert!(v.len().is_multiple_of(3));
    let (mut mx, mut sum) = ([0.0f64; LANES], [0.0f64; LANES]);
    let blocks = v.chunks_exact(BLOCK3);
    let tail = blocks.remainder();
    for c in blocks {
        let mut n = [0.0f64; LANES];
        for k in 0..LANES {
            n[k] =
                (c[3 * k] * c[3 * k] + c[3 * k + 1] * c[3 * k + 1] + c[3 * k + 2] * c[3 * k + 2])
                    .sqrt();
        }
        for k in 0..LANES {
            if n[k] > mx[k] {
                mx[k] = n[k];
            }
            sum[k] += n[k];
        }
    }
    let (mut m, mut t) = (mx.into_iter().fold(0.0, f64::max), 0.0);
    for c in tail.chunks_exact(3) {
        let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        m = m.max(n);
        t += n;
    }
    (m, reduce(sum) + t)
}

/// Lanes of the single-precision partial sums (four 4-lane accumulators).
const LANES32: usize = 16;

fn reduce32(acc: [f32; LANES32]) -> f32 {
    acc.iter().sum()
}

/// `q <- q + alpha y` and `r <- r + alpha w`, then returns `z . q` (the new `q`), in one
/// sweep, in single precision (the first loop of the preconditioned two-loop recursion
/// with its `P^-1 q` update).
pub(crate) fn axpy2_dot32(
    q: &mut [f32],
    r: &mut [f32],
    alpha: f32,
    y: &[f32],
    w: &[f32],
    z: &[f32],
) -> f32 {
    let n = q.len();
    assert!(r.len() == n && y.len() == n && w.len() == n && z.len() == n);
    let mut acc = [0.0f32; LANES32];
    let split = n - n % LANES32;
    let (qh, qt) = q.split_at_mut(split);
    let (rh, rt) = r.split_at_mut(split);
    for ((((qc, rc), yc), wc), zc) in qh
        .chunks_exact_mut(LANES32)
        .zip(rh.chunks_exact_mut(LANES32))
        .zip(y.chunks_exact(LANES32))
        .zip(w.chunks_exact(LANES32))
        .zip(z.chunks_exact(LANES32))
    {
        let qc: &mut [f32; LANES32] = qc.try_into().expect("a full chunk");
        let rc: &mut [f32; LANES32] = rc.try_into().expect("a full chunk");
        let yc: &[f32; LANES32] = yc.try_into().expect("a full chunk");
        let wc: &[f32; LANES32] = wc.try_into().expect("a full chunk");
        let zc: &[f32; LANES32] = zc.try_into().expect("a full chunk");
        let mut v = [0.0f32; LANES32];
        let mut u = [0.0f32; LANES32];
        for k in 0..LANES32 {
            v[k] = qc[k] + alpha * yc[k];
            u[k] = rc[k] + alpha * wc[k];
        }
        *qc = v;
        *rc = u;
        for k in 0..LANES32 {
            acc[k] += zc[k] * v[k];
        }
    }
    let mut tail = 0.0;
    for ((((qv, rv), yv), wv), zv) in qt
        .iter_mut()
        .zip(rt.iter_mut())
        .zip(&y[split..])
        .zip(&w[split..])
        .zip(&z[split..])
    {
        *qv += alpha * yv;
        *rv += alpha * wv;
        tail += zv * *qv;
    }
    reduce32(acc) + tail
}

/// The dot product, the fused update-and-dot and the update of one float type, with its
/// number of partial sums and their reduction.
macro_rules! level1 {
    ($t:ty, $lanes:expr, $reduce:ident, $dot:ident, $axpy_dot:ident, $axpy:ident, $prec:literal) => {
        #[doc = concat!("`a . b` over the common length", $prec, ".")]
        pub(crate) fn $dot(a: &[$t], b: &[$t]) -> $t {
            let n = a.len().min(b.len());
            let (a, b) = (&a[..n], &b[..n]);
            let mut acc: [$t; $lanes] = [0.0; $lanes];
            let (ca, cb) = (a.chunks_exact($lanes), b.chunks_exact($lanes));
            let tail: $t = ca
                .remainder()
                .iter()
                .zip(cb.remainder())
                .map(|(a, b)| a * b)
                .sum();
            for (x, y) in ca.zip(cb) {
                for k in 0..$lanes {
                    acc[k] += x[k] * y[k];
                }
            }
            $reduce(acc) + tail
        }

        #[doc = concat!("`d <- d + alpha x`, then returns `z . d` (the new `d`), in one sweep", $prec, ".")]
        pub(crate) fn $axpy_dot(d: &mut [$t], alpha: $t, x: &[$t], z: &[$t]) -> $t {
            let n = d.len();
            assert!(x.len() == n && z.len() == n);
            let mut acc: [$t; $lanes] = [0.0; $lanes];
            let split = n - n % $lanes;
            let (dh, dt) = d.split_at_mut(split);
            for ((dc, xc), zc) in dh
                .chunks_exact_mut($lanes)
                .zip(x.chunks_exact($lanes))
                .zip(z.chunks_exact($lanes))
            {
                // Fixed-size arrays, the update stored before the products are summed: this
                // is the shape LLVM turns into packed instructions without lane shuffles.
                let dc: &mut [$t; $lanes] = dc.try_into().expect("a full chunk");
                let xc: &[$t; $lanes] = xc.try_into().expect("a full chunk");
                let zc: &[$t; $lanes] = zc.try_into().expect("a full chunk");
                let mut v: [$t; $lanes] = [0.0; $lanes];
                for k in 0..$lanes {
                    v[k] = dc[k] + alpha * xc[k];
                }
                *dc = v;
                for k in 0..$lanes {
                    acc[k] += zc[k] * v[k];
                }
            }
            let mut tail = 0.0;
            for ((dv, xv), zv) in dt.iter_mut().zip(&x[split..]).zip(&z[split..]) {
                let v = *dv + alpha * xv;
                *dv = v;
                tail += zv * v;
            }
            $reduce(acc) + tail
        }

        #[doc = concat!("`d <- d + alpha x`", $prec, ".")]
        pub(crate) fn $axpy(d: &mut [$t], alpha: $t, x: &[$t]) {
            for (d, x) in d.iter_mut().zip(x) {
                *d += alpha * x;
            }
        }
    };
}

level1!(f64, LANES, reduce, dot, axpy_dot, axpy, "");
level1!(
    f32,
    LANES32,
    reduce32,
    dot32,
    axpy_dot32,
    axpy32,
    ", in single precision"
);

#[cfg(test)]
mod tests {
    use super::*;

    fn v(n: usize, seed: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (((i + seed) * 37) % 23) as f64 - 11.0)
            .collect()
    }

    #[test]
    fn a_nan_is_passed_over_by_the_maximum_and_kept_by_the_sum() {
        let mut v = vec![1.0; 3 * 30];
        v[3 * 9] = f64::NAN;
        v[3 * 29 + 1] = f64::NAN;
        assert_eq!(max_norm_squared(&v), 3.0);
        let (m, sum) = norm_stats(&v);
        assert_eq!(m, 3.0f64.sqrt());
        assert!(sum.is_nan());
    }

    #[test]
    fn the_kernels_agree_with_plain_loops() {
        for n in [0, 3, 8, 13, 17, 24, 27, 2322] {
            let (a, b, c) = (v(n, 1), v(n, 2), v(n, 3));
            let d2 = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
            let close =
                |got: f64, want: f64, tol: f64| (got - want).abs() <= tol * want.abs().max(1.0);
            assert!(close(dot(&a, &b), d2(&a, &b), 1e-12));
            let mut d = a.clone();
            let r = axpy_dot(&mut d, 0.5, &b, &c);
            let want: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a + 0.5 * b).collect();
            assert_eq!(d, want);
            assert!(close(r, d2(&want, &c), 1e-12));
            let mut d = a.clone();
            axpy(&mut d, 0.5, &b);
            assert_eq!(d, want);
            let s: Vec<f64> = a.iter().map(|a| 0.25 * a).collect();
            let y: Vec<f64> = c.iter().zip(&b).map(|(c, b)| c - b).collect();
            let (sy, ss, yy) = pair_stats(0.25, &a, &b, &c);
            assert!(close(sy, d2(&s, &y), 1e-12));
            assert!(close(ss, d2(&s, &s), 1e-12));
            assert!(close(yy, d2(&y, &y), 1e-12));
            let f = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
            let (af, bf, cf) = (f(&a), f(&b), f(&c));
            assert!(close(dot32(&af, &bf) as f64, d2(&a, &b), 1e-6));
            let mut d = af.clone();
            let r = axpy_dot32(&mut d, 0.5, &bf, &cf);
            let want: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a + 0.5 * b).collect();
            assert_eq!(d, f(&want));
            assert!(close(r as f64, d2(&want, &c), 1e-6));
            let mut d = af.clone();
            axpy32(&mut d, 0.5, &bf);
            assert_eq!(d, f(&want));
            let (mut q, mut r) = (af.clone(), bf.clone());
            let t = axpy2_dot32(&mut q, &mut r, 0.5, &bf, &cf, &cf);
            let want_r: Vec<f64> = b.iter().zip(&c).map(|(b, c)| b + 0.5 * c).collect();
            assert_eq!((&q, &r), (&f(&want), &f(&want_r)));
            assert!(close(t as f64, d2(&want, &c), 1e-6));
            let mixed: f64 = a.iter().zip(&bf).map(|(a, b)| a * f64::from(*b)).sum();
            assert!(close(dot_mixed(&a, &bf), mixed, 1e-12));
            let (mut y, mut w) = (vec![0.0f32; n], vec![0.0f32; n]);
            let yw = store_pair32(0.5, (&c, &b), (&a, &b), &mut y, &mut w);
            let yv: Vec<f64> = c.iter().zip(&b).map(|(c, b)| 0.5 * (c - b)).collect();
            let wv: Vec<f64> = a.iter().zip(&b).map(|(a, b)| 0.5 * (a - b)).collect();
            assert_eq!((&y, &w), (&f(&yv), &f(&wv)));
            assert!(close(yw, d2(&yv, &wv), 1e-12));
            // Whole nodes only: the per-node reductions against the plain loops.
            let v3 = &a[..n - n % 3];
            let norms: Vec<f64> = v3
                .chunks_exact(3)
                .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
                .collect();
            let max = norms.iter().copied().fold(0.0, f64::max);
            assert_eq!(max_norm_squared(v3).sqrt(), max);
            let (m, sum) = norm_stats(v3);
            assert_eq!(m, max);
            assert!(close(sum, norms.iter().sum(), 1e-12));
        }
    }
}
