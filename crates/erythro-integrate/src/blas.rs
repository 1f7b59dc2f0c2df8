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

/// `a . b` over the common length.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..LANES {
            acc[k] += x[k] * y[k];
        }
    }
    reduce(acc) + tail
}

/// `d <- beta (d + alpha x)`, then returns `z . d` (the new `d`), in one sweep.
pub(crate) fn axpy_scale_dot(d: &mut [f64], alpha: f64, x: &[f64], beta: f64, z: &[f64]) -> f64 {
    let n = d.len();
    assert!(x.len() == n && z.len() == n);
    let mut acc = [0.0; LANES];
    let split = n - n % LANES;
    let (dh, dt) = d.split_at_mut(split);
    for ((dc, xc), zc) in dh
        .chunks_exact_mut(LANES)
        .zip(x.chunks_exact(LANES))
        .zip(z.chunks_exact(LANES))
    {
        for k in 0..LANES {
            let v = beta * (dc[k] + alpha * xc[k]);
            dc[k] = v;
            acc[k] += zc[k] * v;
        }
    }
    let mut tail = 0.0;
    for ((dv, xv), zv) in dt.iter_mut().zip(&x[split..]).zip(&z[split..]) {
        let v = beta * (*dv + alpha * xv);
        *dv = v;
        tail += zv * v;
    }
    reduce(acc) + tail
}

/// `d <- d + alpha x`.
pub(crate) fn axpy(d: &mut [f64], alpha: f64, x: &[f64]) {
    for (d, x) in d.iter_mut().zip(x) {
        *d += alpha * x;
    }
}

/// The new L-BFGS pair from a step `a d` and the gradients before (`g0`) and after (`g1`):
/// writes `s = a d` and `y = g1 - g0` and returns `(s.y, s.s, y.y)`, in one sweep.
pub(crate) fn pair(
    s: &mut [f64],
    y: &mut [f64],
    a: f64,
    d: &[f64],
    g0: &[f64],
    g1: &[f64],
) -> (f64, f64, f64) {
    let n = s.len();
    assert!(y.len() == n && d.len() == n && g0.len() == n && g1.len() == n);
    let (mut sy, mut ss, mut yy) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let split = n - n % LANES;
    for ((((sc, yc), dc), g0c), g1c) in s[..split]
        .chunks_exact_mut(LANES)
        .zip(y[..split].chunks_exact_mut(LANES))
        .zip(d.chunks_exact(LANES))
        .zip(g0.chunks_exact(LANES))
        .zip(g1.chunks_exact(LANES))
    {
        for k in 0..LANES {
            let sv = a * dc[k];
            let yv = g1c[k] - g0c[k];
            sc[k] = sv;
            yc[k] = yv;
            sy[k] += sv * yv;
            ss[k] += sv * sv;
            yy[k] += yv * yv;
        }
    }
    let (mut sy_t, mut ss_t, mut yy_t) = (0.0, 0.0, 0.0);
    for j in split..n {
        let sv = a * d[j];
        let yv = g1[j] - g0[j];
        s[j] = sv;
        y[j] = yv;
        sy_t += sv * yv;
        ss_t += sv * sv;
        yy_t += yv * yv;
    }
    (reduce(sy) + sy_t, reduce(ss) + ss_t, reduce(yy) + yy_t)
}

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
        for n in [0, 3, 8, 13, 2322] {
            let (a, b, c) = (v(n, 1), v(n, 2), v(n, 3));
            let plain: f64 = a.iter().zip(&b).map(|(a, b)| a * b).sum();
            assert!((dot(&a, &b) - plain).abs() <= 1e-12 * plain.abs().max(1.0));
            let mut d = a.clone();
            let r = axpy_scale_dot(&mut d, 0.5, &b, -2.0, &c);
            let want: Vec<f64> = a
                .iter()
                .zip(&b)
                .map(|(a, b)| -2.0 * (a + 0.5 * b))
                .collect();
            assert_eq!(d, want);
            let rw: f64 = want.iter().zip(&c).map(|(a, b)| a * b).sum();
            assert!((r - rw).abs() <= 1e-12 * rw.abs().max(1.0));
            let (mut s, mut y) = (vec![0.0; n], vec![0.0; n]);
            let (sy, ss, yy) = pair(&mut s, &mut y, 0.25, &a, &b, &c);
            let sw: Vec<f64> = a.iter().map(|a| 0.25 * a).collect();
            let yw: Vec<f64> = c.iter().zip(&b).map(|(c, b)| c - b).collect();
            assert_eq!((&s, &y), (&sw, &yw));
            let d2 = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
            for (got, want) in [(sy, d2(&sw, &yw)), (ss, d2(&sw, &sw)), (yy, d2(&yw, &yw))] {
                assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0));
            }
        }
    }
}
