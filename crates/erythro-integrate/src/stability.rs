//! Curvature of the energy from Hessian-vector products: the stable time step and the
//! saddle probe.
//!
//! The Hessian is never formed. A product `H v` is a central difference of two gradients,
//! `(g(x + h v) - g(x - h v)) / 2h`, and a Lanczos iteration on those products (with full
//! re-orthogonalisation, which a few tens of steps make cheap) gives both ends of the
//! spectrum: the largest eigenvalue sets the explicit time step, the smallest tells a
//! minimum from a saddle.

use crate::blas::dot;
use crate::error::IntegrateError;
use crate::perturb::rms_radius;
use crate::precond::LaplacianPreconditioner;
use crate::problem::{EvalFailure, Problem, vectors_as_flat, vectors_as_flat_mut};
use crate::rng::SplitMix64;
use nalgebra::{DMatrix, Point3, Vector3};

/// Both ends of the Hessian spectrum as estimated by Lanczos.
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// Largest eigenvalue lambda_max (N/m).
    pub lambda_max: f64,
    /// Smallest eigenvalue lambda_min (N/m); negative at a saddle.
    pub lambda_min: f64,
    /// Unit eigenvector (3N components, dimensionless) of `lambda_min`.
    pub min_direction: Vec<Vector3<f64>>,
    /// Hessian-vector products used (two gradient evaluations each, or one with
    /// [`LanczosOptions::forward`]).
    pub n_products: usize,
    /// Gradient evaluations used.
    pub n_gradient_evals: usize,
}

/// Options of the Lanczos estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LanczosOptions {
    /// Lanczos steps (Hessian-vector products), default 40.
    pub steps: usize,
    /// Finite-difference step h relative to the RMS radius of the configuration
    /// (dimensionless), default `1e-5`.
    pub relative_step: f64,
    /// Seed of the random start vector, default 7.
    pub seed: u64,
    /// Forward differences `(g(x + h v) - g(x)) / h`: one gradient evaluation per product
    /// (and one at `x`) instead of two, at a truncation error of order h instead of h^2, so
    /// they want a smaller `relative_step` (the saddle probe uses `1e-7`). Default `false`.
    pub forward: bool,
}

impl Default for LanczosOptions {
    fn default() -> Self {
        Self {
            steps: 40,
            relative_step: 1e-5,
            seed: 7,
            forward: false,
        }
    }
}

/// Writes `H v` into `out` by central differences of the gradient.
fn hessian_product<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    v: &[Vector3<f64>],
    h: f64,
    xp: &mut [Point3<f64>],
    gp: &mut [Vector3<f64>],
    out: &mut [Vector3<f64>],
) -> Result<(), EvalFailure> {
    for ((p, &x), &v) in xp.iter_mut().zip(x).zip(v) {
        *p = x + v * h;
    }
    problem.gradient_into(xp, gp)?;
    for ((p, &x), &v) in xp.iter_mut().zip(x).zip(v) {
        *p = x - v * h;
    }
    problem.gradient_into(xp, out)?;
    for (o, g) in out.iter_mut().zip(gp.iter()) {
        *o = (g - *o) / (2.0 * h);
    }
    Ok(())
}

/// Writes `H v` into `out` by forward differences from the gradient `g0` at `x`.
fn hessian_product_forward<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    g0: &[Vector3<f64>],
    v: &[Vector3<f64>],
    h: f64,
    xp: &mut [Point3<f64>],
    out: &mut [Vector3<f64>],
) -> Result<(), EvalFailure> {
    for ((p, &x), &v) in xp.iter_mut().zip(x).zip(v) {
        *p = x + v * h;
    }
    problem.gradient_into(xp, out)?;
    for (o, g) in out.iter_mut().zip(g0) {
        *o = (*o - g) / h;
    }
    Ok(())
}

/// Estimates the extreme Hessian eigenvalues at `x` (m) by Lanczos on finite-difference
/// Hessian-vector products.
pub fn curvature<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    options: &LanczosOptions,
) -> Result<Curvature, EvalFailure> {
    lanczos(problem, x, options, None)
}

/// As [`curvature`], but the Lanczos iteration runs on L^-1 H L^-T, P = L L^T the
/// preconditioner `pre` ([`LaplacianPreconditioner::lower_solve`]): the same inertia as H
/// (Sylvester's law), so the same answer to "minimum or saddle", and the spectrum of
/// P^-1 H, far better conditioned (on fib774 15 steps resolve what 60 plain ones do not).
/// The returned eigenvalues are the Rayleigh quotients `z.Hz / z.z` (N/m) of H along the
/// generalised eigenvectors `z = L^-T u` of the extreme Ritz values (two more products), so
/// `lambda_min` is negative exactly when the preconditioned estimate is, and
/// `min_direction` is that `z`, normalised.
pub fn curvature_preconditioned<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    options: &LanczosOptions,
    pre: &mut LaplacianPreconditioner,
) -> Result<Curvature, EvalFailure> {
    lanczos(problem, x, options, Some(pre))
}

/// `H z` into `out` for a direction `z` of any length (the difference step is taken along
/// `z / |z|`); `g0` is the gradient at `x`, used by forward differences.
#[allow(clippy::too_many_arguments)]
fn product<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    g0: &mut [Vector3<f64>],
    z: &mut [Vector3<f64>],
    h: f64,
    forward: bool,
    xp: &mut [Point3<f64>],
    out: &mut [Vector3<f64>],
) -> Result<(), EvalFailure> {
    let nz = dot(vectors_as_flat(z), vectors_as_flat(z)).sqrt();
    if !(nz > 0.0 && nz.is_finite()) {
        out.fill(Vector3::zeros());
        return Ok(());
    }
    for v in z.iter_mut() {
        *v /= nz;
    }
    if forward {
        hessian_product_forward(problem, x, g0, z, h, xp, out)?;
    } else {
        hessian_product(problem, x, z, h, xp, g0, out)?;
    }
    for (o, v) in out.iter_mut().zip(z.iter_mut()) {
        *o *= nz;
        *v *= nz;
    }
    Ok(())
}

fn lanczos<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    options: &LanczosOptions,
    mut pre: Option<&mut LaplacianPreconditioner>,
) -> Result<Curvature, EvalFailure> {
    let n = x.len();
    let k = options.steps.clamp(2, 3 * n);
    let h = options.relative_step * rms_radius(x).max(f64::MIN_POSITIVE);
    let mut rng = SplitMix64::new(options.seed);
    let mut q: Vec<Vec<Vector3<f64>>> = Vec::with_capacity(k);
    let mut v: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()))
        .collect();
    normalise(&mut v);
    let mut xp = x.to_vec();
    let mut gp = vec![Vector3::zeros(); n];
    let mut w = vec![Vector3::zeros(); n];
    let mut alpha = Vec::with_capacity(k);
    let mut beta: Vec<f64> = Vec::with_capacity(k);
    let mut n_evals = 0;
    if options.forward {
        problem.gradient_into(x, &mut gp)?;
        n_evals += 1;
    }
    let per_product = if options.forward { 1 } else { 2 };
    let mut z = vec![Vector3::zeros(); if pre.is_some() { n } else { 0 }];
    for j in 0..k {
        if let Some(pre) = pre.as_deref_mut() {
            z.copy_from_slice(&v);
            pre.upper_solve(vectors_as_flat_mut(&mut z));
            product(
                problem,
                x,
                &mut gp,
                &mut z,
                h,
                options.forward,
                &mut xp,
                &mut w,
            )?;
            pre.lower_solve(vectors_as_flat_mut(&mut w));
        } else if options.forward {
            hessian_product_forward(problem, x, &gp, &v, h, &mut xp, &mut w)?;
        } else {
            hessian_product(problem, x, &v, h, &mut xp, &mut gp, &mut w)?;
        }
        n_evals += per_product;
        let a = dot(vectors_as_flat(&w), vectors_as_flat(&v));
        alpha.push(a);
        q.push(v.clone());
        // Full re-orthogonalisation against every Lanczos vector so far, by modified
        // Gram-Schmidt in fused, vectorised sweeps (each update of w also forms the next
        // product), repeated when a sweep removed most of w (the criterion of Daniel,
        // Gragg, Kaufman and Stewart 1976, Math. Comp. 30): unconditionally repeated, these
        // 60^2 / 2 products and updates per sweep cost as much as the probe's 120 gradient
        // evaluations.
        // The three-term recurrence first, so that the criterion sees only what the
        // re-orthogonalisation removes.
        for (wi, vi) in w.iter_mut().zip(&v) {
            *wi -= vi * a;
        }
        if let (Some(&bp), Some(qp)) = (beta.last(), j.checked_sub(1).map(|p| &q[p])) {
            for (wi, qv) in w.iter_mut().zip(qp) {
                *wi -= qv * bp;
            }
        }
        let mut norm = dot(vectors_as_flat(&w), vectors_as_flat(&w)).sqrt();
        let mut b;
        let mut sweeps = 0;
        loop {
            let wf = vectors_as_flat_mut(&mut w);
            let mut c = dot(wf, vectors_as_flat(&q[0]));
            for i in 0..q.len() {
                let qi = vectors_as_flat(&q[i]);
                match q.get(i + 1) {
                    Some(next) => c = crate::blas::axpy_dot(wf, -c, qi, vectors_as_flat(next)),
                    None => crate::blas::axpy(wf, -c, qi),
                }
            }
            b = dot(vectors_as_flat(&w), vectors_as_flat(&w)).sqrt();
            sweeps += 1;
            if b > std::f64::consts::FRAC_1_SQRT_2 * norm || sweeps == 3 {
                break;
            }
            norm = b;
        }
        if j + 1 == k || b <= 1e-12 * a.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        beta.push(b);
        for (vi, wi) in v.iter_mut().zip(&w) {
            *vi = wi / b;
        }
    }
    let m = alpha.len();
    let mut t = DMatrix::<f64>::zeros(m, m);
    for i in 0..m {
        t[(i, i)] = alpha[i];
        if i + 1 < m {
            t[(i, i + 1)] = beta[i];
            t[(i + 1, i)] = beta[i];
        }
    }
    let eig = t.symmetric_eigen();
    let (mut imin, mut imax) = (0, 0);
    for i in 0..m {
        if eig.eigenvalues[i] < eig.eigenvalues[imin] {
            imin = i;
        }
        if eig.eigenvalues[i] > eig.eigenvalues[imax] {
            imax = i;
        }
    }
    let ritz = |i: usize| {
        let mut dir = vec![Vector3::zeros(); n];
        for (j, qj) in q.iter().enumerate().take(m) {
            let c = eig.eigenvectors[(j, i)];
            for (d, qv) in dir.iter_mut().zip(qj) {
                *d += qv * c;
            }
        }
        dir
    };
    let mut dir = ritz(imin);
    let (mut lambda_min, mut lambda_max) = (eig.eigenvalues[imin], eig.eigenvalues[imax]);
    if let Some(pre) = pre {
        // Back to the original coordinates: z = L^-T u, and H's Rayleigh quotients there.
        let mut rayleigh = |dir: &mut Vec<Vector3<f64>>| -> Result<f64, EvalFailure> {
            pre.upper_solve(vectors_as_flat_mut(dir));
            normalise(dir);
            product(
                problem,
                x,
                &mut gp,
                dir,
                h,
                options.forward,
                &mut xp,
                &mut w,
            )?;
            Ok(dot(vectors_as_flat(&w), vectors_as_flat(dir)))
        };
        lambda_min = rayleigh(&mut dir)?;
        lambda_max = rayleigh(&mut ritz(imax))?;
        n_evals += 2 * per_product;
    }
    normalise(&mut dir);
    if !(lambda_min.is_finite() && lambda_max.is_finite()) {
        return Err(EvalFailure::NonFinite);
    }
    Ok(Curvature {
        lambda_max,
        lambda_min,
        min_direction: dir,
        n_products: m,
        n_gradient_evals: n_evals,
    })
}

fn normalise(v: &mut [Vector3<f64>]) {
    let s = dot(vectors_as_flat(v), vectors_as_flat(v)).sqrt();
    if s > 0.0 {
        for x in vectors_as_flat_mut(v) {
            *x /= s;
        }
    }
}

/// The largest stable step of undamped velocity Verlet (or symplectic Euler) for the
/// stiffest mode, `2 / sqrt(lambda_max / m)` (s), with `lambda_max` in N/m and `m` in kg.
pub fn verlet_limit(lambda_max: f64, mass: f64) -> f64 {
    2.0 / (lambda_max / mass).sqrt()
}

/// `dt = safety * 2 / sqrt(lambda_max / m)` (s) from a Lanczos estimate at `x`; also returns
/// `lambda_max` (N/m).
///
/// `mass` is m per node (kg); `safety` is dimensionless in (0, 1]. The stiffest mode of the
/// membrane stiffens as the sphere becomes a disc (lambda_max 3.3e-4 N/m on the sphere,
/// 5.4e-4 N/m at equilibrium for the paper's model), so a safety near 0.5 stays stable all
/// the way.
pub fn auto_dt<P: Problem>(
    problem: &mut P,
    x: &[Point3<f64>],
    mass: f64,
    safety: f64,
) -> Result<(f64, f64), IntegrateError> {
    crate::error::check_mass(mass)?;
    if !(safety > 0.0 && safety <= 1.0) {
        return Err(IntegrateError::InvalidParameter {
            name: "safety",
            value: safety,
            reason: "must be in (0, 1]",
        });
    }
    let c =
        curvature(problem, x, &LanczosOptions::default()).map_err(IntegrateError::InitialState)?;
    if c.lambda_max <= 0.0 {
        return Err(IntegrateError::InvalidParameter {
            name: "lambda_max",
            value: c.lambda_max,
            reason: "the energy has no positive curvature here, so dt = auto has no scale",
        });
    }
    Ok((safety * verlet_limit(c.lambda_max, mass), c.lambda_max))
}
