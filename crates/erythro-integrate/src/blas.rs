//! Level-1 kernels on flat `f64` slices, written so that LLVM vectorises them: eight partial
//! sums per dot product instead of one long dependency chain, and fused passes (an update
//! and the next dot product in one sweep) so that each vector is read once per use.
//!
//! Their sums are ordered differently from a plain running sum, so results differ from
//! [`crate::problem`]'s `dot` in the last bits; plain L-BFGS (`lbfgs`) keeps the running
//! sum so that its runs stay bit for bit as before (`docs/model.md`, "Minimisers").

/// Lanes of partial sums: two independent 4-lane accumulators hide the latency of the adds.
const LANES: usize = 8;

fn reduce(acc: [f64; LANES]) -> f64 {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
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
    fn the_kernels_agree_with_plain_loops() {
        for n in [0, 3, 8, 13, 17, 2322] {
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
        }
    }
}
