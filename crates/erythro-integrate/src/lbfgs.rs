//! L-BFGS (Nocedal 1980; Liu and Nocedal 1989) with a line search meeting the strong Wolfe
//! conditions (Nocedal and Wright, Numerical Optimization, 2nd ed., Algorithms 3.5, 3.6 and
//! 7.4).
//!
//! Written here rather than taken from argmin: on this problem (3N = 2322 unknowns, one
//! force evaluation 10-50 us) argmin's L-BFGS costs about 70 us per iteration of its own
//! (it allocates a new `Vec<f64>` per vector operation), more than the evaluation itself;
//! this one allocates nothing after `init`. The numbers are in `docs/model.md`.
//!
//! With [`LbfgsParams::preconditioner`] (method `plbfgs`) the initial inverse Hessian of the
//! two-loop recursion is `gamma P_k^-1`, P = b L^2 + L + c I over the mesh graph
//! ([`crate::precond`]) plus, by Sherman-Morrison, the problem's global stiff mode
//! ([`Problem::global_mode_into`], [`LbfgsParams::global_mode`]), with
//! `gamma = s.y / y.P_k^-1 y`; `P^-1 y` of each pair is kept (one solve per accepted step), so
//! the recursion itself needs no solve. Its pairs are stored normalised in single precision and swept in fused,
//! vectorised passes (`blas.rs`), which halves the memory traffic that bounds the
//! recursion. `None` (the default, method `lbfgs`) gives plain L-BFGS, in double precision,
//! in the same kind of fused sweeps.

use crate::blas;
use crate::error::IntegrateError;
use crate::perturb::rms_radius;
use crate::precond::LaplacianPreconditioner;
use crate::problem::{Energy, Problem, as_flat, as_flat_mut, vectors_as_flat};
use crate::solver::Solver;
use crate::state::State;
use crate::stop::Stop;
use nalgebra::{Point3, Vector3};

/// L-BFGS parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsParams {
    /// Pairs (s, y) kept, default 10 (30 in [`LbfgsParams::preconditioned`]).
    pub memory: usize,
    /// Sufficient-decrease constant c1 of the Wolfe conditions, default `1e-4`.
    pub c1: f64,
    /// Curvature constant c2 of the strong Wolfe conditions, default 0.9.
    pub c2: f64,
    /// Evaluations allowed per line search, default 30.
    pub max_evals: u32,
    /// Largest node displacement of the first (steepest-descent) trial step, relative to
    /// the RMS radius (dimensionless), default `1e-3`.
    pub initial_step: f64,
    /// Energy differences below this fraction of |E| are round-off (dimensionless),
    /// default `1e-13`: below it the sufficient-decrease test is relaxed to the curvature test.
    pub noise: f64,
    /// Shift c (dimensionless) of the graph-Laplacian preconditioner P = L + c I over the
    /// problem's [`Problem::graph_edges`] (see [`crate::precond`]); `None` for plain
    /// L-BFGS (initial inverse Hessian gamma I). Default `None`; `Some(0.1)` in
    /// [`LbfgsParams::preconditioned`] (method `plbfgs`). Problems without a graph run plain
    /// L-BFGS.
    pub preconditioner: Option<f64>,
    /// Drop tolerance of the preconditioner's Cholesky factor (dimensionless, see
    /// [`LaplacianPreconditioner::truncated`]): entries below `drop sqrt(L_ii L_kk)` are
    /// dropped. Default `0.01` (2.5 times fewer entries at 774 nodes for about 4 % more
    /// iterations); 0 keeps the exact factor. Unused without a preconditioner.
    pub preconditioner_drop: f64,
    /// Weight b (dimensionless) of the biharmonic term of the preconditioner,
    /// P = b L^2 + L + c I ([`LaplacianPreconditioner::biharmonic`]), default 0 (P = L + c I).
    /// Unused without a preconditioner.
    pub preconditioner_square: f64,
    /// Weight (dimensionless) of the problem's global stiff mode
    /// ([`Problem::global_mode_into`]) in the preconditioner: P_k = P + beta u u^T, u the
    /// mode's unit direction, beta = weight * gamma * k its stiffness k (N/m) in the units
    /// of P (gamma the current scaling of the initial inverse Hessian `gamma P^-1`), applied
    /// by Sherman-Morrison (one more solve per refresh). 0 switches it off. Default 0.
    pub global_mode: f64,
    /// Accepted steps between recomputations of the global mode (at least 1), default 1.
    pub global_mode_refresh: usize,
}

impl Default for LbfgsParams {
    fn default() -> Self {
        Self {
            memory: 10,
            c1: 1e-4,
            c2: 0.9,
            max_evals: 30,
            initial_step: 1e-3,
            noise: 1e-13,
            preconditioner: None,
            preconditioner_drop: 0.01,
            preconditioner_square: 0.0,
            global_mode: 0.0,
            global_mode_refresh: 1,
        }
    }
}

impl LbfgsParams {
    /// The parameters of `plbfgs`: the preconditioner P = 0.1 L^2 + L + 0.1 I, its factor
    /// thinned at drop tolerance 0.01, the global mode at weight 2 refreshed every 10 steps,
    /// and memory 30 (the fastest of the measured combinations, `docs/model.md`,
    /// "Minimisers": 327 steps and 38.6 ms on fib774).
    pub fn preconditioned() -> Self {
        Self {
            memory: 30,
            preconditioner: Some(0.1),
            preconditioner_square: 0.1,
            global_mode: 2.0,
            global_mode_refresh: 10,
            ..Self::default()
        }
    }
}

/// Limited-memory BFGS over the flat 3N coordinates.
#[derive(Debug, Clone, Default)]
pub struct Lbfgs {
    /// Parameters.
    pub params: LbfgsParams,
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    /// gamma = s.y / y.y of the newest pair (plain L-BFGS), set when the pair is stored.
    gamma: f64,
    a: Vec<f64>,
    len: usize,
    head: usize,
    d: Vec<f64>,
    xt: Vec<Point3<f64>>,
    gt: Vec<Vector3<f64>>,
    scale: f64,
    stalled: bool,
    precond: Option<LaplacianPreconditioner>,
    /// The pair memory of preconditioned runs.
    scaled: Scaled,
}

/// The pair memory of the preconditioned method: s_i, y_i and w_i = P^-1 y_i normalised
/// (s_i / |s_i|, y_i / |y_i|, w_i / |y_i|) and stored in single precision, which halves
/// the memory traffic and doubles the lanes of the recursion's sweeps. The scale factors
/// and the coefficients stay in double precision; the recursion is invariant to the
/// scaling (see `Lbfgs::direction_preconditioned`). Rounding the direction to about 1e-7
/// changes neither the line search nor the convergence test, which use the double-precision
/// positions and gradients.
#[derive(Debug, Clone, Default)]
struct Scaled {
    s: Vec<Vec<f32>>,
    y: Vec<Vec<f32>>,
    w: Vec<Vec<f32>>,
    /// 1 / (s_i . y_i) of the normalised pair.
    rho: Vec<f64>,
    /// |s_i| / |y_i|.
    tau: Vec<f64>,
    /// y_i . w_i of the normalised pair.
    yw: Vec<f64>,
    /// Coefficients of the first loop.
    a: Vec<f64>,
    /// The first loop's running vector q^ (scaled by 1 / |g|).
    q: Vec<f32>,
    /// r^: P^-1 q^, then the second loop's running vector.
    r: Vec<f32>,
    /// P^-1 g at the current point.
    pg: Vec<f64>,
    /// P^-1 g at the trial point being accepted.
    pg_new: Vec<f64>,
    /// The global mode u (unit), empty when off.
    mode: Vec<f64>,
    /// v = P^-1 u.
    pmode: Vec<f64>,
    /// Sherman-Morrison coefficient c: P_k^-1 = P^-1 - c v v^T; 0 when no mode is known.
    mode_c: f64,
    /// Accepted steps since the mode was computed.
    since_mode: usize,
}

/// A line-search point: step, energy, directional derivative.
#[derive(Debug, Clone, Copy)]
struct Pt {
    a: f64,
    f: f64,
    d: f64,
}

impl Lbfgs {
    /// L-BFGS with the default parameters.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the parameters.
    pub fn with_params(mut self, params: LbfgsParams) -> Self {
        self.params = params;
        self
    }

    /// `true` when `init` built the preconditioner (it needs
    /// [`LbfgsParams::preconditioner`] and the problem's [`Problem::graph_edges`]).
    pub fn is_preconditioned(&self) -> bool {
        self.precond.is_some()
    }

    /// Direction d = -H g by the two-loop recursion. With a preconditioner the initial
    /// inverse Hessian is `gamma P^-1`, applied without a solve: P^-1 q = P^-1 g -
    /// sum a_i P^-1 y_i from the stored `pg` and `w` (one solve per accepted step instead).
    ///
    /// Without one it is `gamma I`, in fused sweeps ([`crate::blas`]): each update of the
    /// running vector q also forms the next dot product, and the second loop runs on
    /// r = d / gamma, r += (a_i / gamma - rho_i y_i.r) s_i, so that gamma and the final sign
    /// cost no sweep of their own (d = -gamma r, in the last update).
    fn direction(&mut self, g: &[f64]) {
        if self.precond.is_some() {
            self.direction_preconditioned(g);
            return;
        }
        let (m, len, head) = (self.s.len(), self.len, self.head);
        if len == 0 {
            for (d, g) in self.d.iter_mut().zip(g) {
                *d = -g;
            }
            return;
        }
        let newest = |k: usize| (head + m - 1 - k) % m;
        self.d.copy_from_slice(g);
        // First loop, newest pair first; its last sweep forms y.q of the oldest pair, where
        // the second loop starts.
        let mut t = blas::dot(&self.s[newest(0)], &self.d);
        for k in 0..len {
            let i = newest(k);
            let ai = self.rho[i] * t;
            self.a[i] = ai;
            let next = if k + 1 < len {
                &self.s[newest(k + 1)]
            } else {
                &self.y[i]
            };
            t = blas::axpy_dot(&mut self.d, -ai, &self.y[i], next);
        }
        let gamma = self.gamma;
        for k in (0..len).rev() {
            let i = newest(k);
            let c = self.a[i] / gamma - self.rho[i] * t;
            if k > 0 {
                t = blas::axpy_dot(&mut self.d, c, &self.s[i], &self.y[newest(k - 1)]);
            } else {
                for (d, s) in self.d.iter_mut().zip(&self.s[i]) {
                    *d = -gamma * (*d + c * s);
                }
            }
        }
    }

    /// The two-loop recursion with the initial inverse Hessian `gamma P^-1`, on the
    /// normalised single-precision pairs of [`Scaled`], in fused sweeps ([`crate::blas`]):
    /// each update of the running vector also forms the next dot product.
    ///
    /// With s = sigma s^, y = eta y^, w = eta w^, q = |g| q^ the first loop is
    /// a^_i = rho^_i s^_i.q^, q^ -= a^_i y^_i (rho^ = 1 / s^.y^); only the a^_i are kept,
    /// because P^-1 q = |g| (P^-1 g / |g| - sum a^_i w^_i) comes from the stored vectors.
    /// With gamma = tau s^.y^ / y^.w^ (tau = sigma / eta) and r = gamma |g| r^, the second
    /// loop is r^ += (a^_i tau_i / gamma - rho^_i y^_i.r^) s^_i, and d = -gamma |g| r^.
    fn direction_preconditioned(&mut self, g: &[f64]) {
        let (m, len) = (self.scaled.s.len(), self.len);
        let head = self.head;
        let newest = |k: usize| (head + m - 1 - k) % m;
        let sc = &mut self.scaled;
        let gn = blas::dot(g, g).sqrt();
        if len == 0 || !(gn > 0.0 && gn.is_finite()) {
            let c = if sc.mode_c > 0.0 {
                sc.mode_c * blas::dot(&sc.mode, &sc.pg)
            } else {
                0.0
            };
            for ((d, pg), v) in self
                .d
                .iter_mut()
                .zip(&sc.pg)
                .zip(sc.pmode.iter().chain(std::iter::repeat(&0.0)))
            {
                *d = -(pg - c * v);
            }
            return;
        }
        let inv = 1.0 / gn;
        for ((q, r), (g, p)) in
            sc.q.iter_mut()
                .zip(sc.r.iter_mut())
                .zip(g.iter().zip(&sc.pg))
        {
            *q = (g * inv) as f32;
            *r = (p * inv) as f32;
        }
        // First loop, with r^ = P^-1 g / |g| - sum a^_i w^_i updated in the same sweeps.
        let mut t = blas::dot32(&sc.s[newest(0)], &sc.q);
        for k in 0..len {
            let i = newest(k);
            let ai = sc.rho[i] * t as f64;
            sc.a[i] = ai;
            if k + 1 < len {
                t = blas::axpy2_dot32(
                    &mut sc.q,
                    &mut sc.r,
                    -ai as f32,
                    &sc.y[i],
                    &sc.w[i],
                    &sc.s[newest(k + 1)],
                );
            }
        }
        let i0 = newest(0);
        let last = newest(len - 1);
        let (gamma, mut t);
        if sc.mode_c > 0.0 {
            // P_k^-1 q = P^-1 q - c v (u . P^-1 q), and y.P_k^-1 y for gamma likewise.
            blas::axpy32(&mut sc.r, -sc.a[last] as f32, &sc.w[last]);
            let ur = blas::dot_mixed(&sc.mode, &sc.r);
            let f = (sc.mode_c * ur) as f32;
            for (r, v) in sc.r.iter_mut().zip(&sc.pmode) {
                *r -= f * *v as f32;
            }
            let uw = blas::dot_mixed(&sc.mode, &sc.w[i0]);
            gamma = sc.tau[i0] / (sc.rho[i0] * (sc.yw[i0] - sc.mode_c * uw * uw));
            t = blas::dot32(&sc.y[last], &sc.r);
        } else {
            gamma = sc.tau[i0] / (sc.rho[i0] * sc.yw[i0]);
            t = blas::axpy_dot32(&mut sc.r, -sc.a[last] as f32, &sc.w[last], &sc.y[last]);
        }
        for k in (0..len).rev() {
            let i = newest(k);
            let c = (sc.a[i] * sc.tau[i] / gamma - sc.rho[i] * t as f64) as f32;
            if k > 0 {
                t = blas::axpy_dot32(&mut sc.r, c, &sc.s[i], &sc.y[newest(k - 1)]);
            } else {
                blas::axpy32(&mut sc.r, c, &sc.s[i]);
            }
        }
        let f = -gamma * gn;
        for (d, q) in self.d.iter_mut().zip(&sc.r) {
            *d = f * *q as f64;
        }
    }

    /// Evaluates phi(a) into the trial buffers; a failed evaluation is +infinity.
    fn eval<P: Problem>(
        &mut self,
        problem: &mut P,
        x: &[Point3<f64>],
        a: f64,
        last: &mut Option<Energy<P::Terms>>,
    ) -> Pt {
        for ((t, x), d) in as_flat_mut(&mut self.xt)
            .iter_mut()
            .zip(as_flat(x))
            .zip(&self.d)
        {
            *t = x + a * d;
        }
        match problem.energy_and_gradient_into(&self.xt, &mut self.gt) {
            Ok(e) if e.total.is_finite() => {
                *last = Some(e);
                Pt {
                    a,
                    f: e.total,
                    d: blas::dot(vectors_as_flat(&self.gt), &self.d),
                }
            }
            _ => {
                *last = None;
                Pt {
                    a,
                    f: f64::INFINITY,
                    d: f64::NAN,
                }
            }
        }
    }

    /// A step meeting the strong Wolfe conditions from `alpha`, left in the trial buffers;
    /// `None` when none was found within `max_evals`.
    fn line_search<P: Problem>(
        &mut self,
        problem: &mut P,
        x: &[Point3<f64>],
        f0: f64,
        d0: f64,
        alpha: f64,
    ) -> Option<(Pt, Energy<P::Terms>)> {
        let mut last = None;
        let p = self.params;
        let noise = p.noise * f0.abs();
        let armijo = |q: &Pt| q.f <= f0 + p.c1 * q.a * d0 || (q.f - f0).abs() <= noise;
        let curvature = |q: &Pt| q.d.abs() <= -p.c2 * d0;
        let mut prev = Pt {
            a: 0.0,
            f: f0,
            d: d0,
        };
        let mut a = alpha;
        let mut evals = 0;
        let (mut lo, mut hi);
        loop {
            let q = self.eval(problem, x, a, &mut last);
            evals += 1;
            if !armijo(&q) || !q.d.is_finite() || (evals > 1 && q.f >= prev.f) {
                (lo, hi) = (prev, q);
                break;
            }
            if curvature(&q) {
                return last.map(|e| (q, e));
            }
            if q.d >= 0.0 {
                (lo, hi) = (q, prev);
                break;
            }
            if evals >= p.max_evals {
                return None;
            }
            prev = q;
            a *= 2.0;
        }
        // Zoom between lo (satisfies sufficient decrease, lowest so far) and hi.
        while evals < p.max_evals {
            let a = interpolate(&lo, &hi);
            let q = self.eval(problem, x, a, &mut last);
            evals += 1;
            if !armijo(&q) || !q.d.is_finite() || q.f >= lo.f && (q.f - lo.f).abs() > noise {
                hi = q;
            } else {
                if curvature(&q) {
                    return last.map(|e| (q, e));
                }
                if q.d * (hi.a - lo.a) >= 0.0 {
                    hi = lo;
                }
                lo = q;
            }
            if (hi.a - lo.a).abs() <= 1e-14 * lo.a.abs().max(hi.a.abs()) {
                break;
            }
        }
        None
    }

    /// Recomputes the global mode u at `x`, v = P^-1 u and the Sherman-Morrison
    /// coefficient for the current gamma (none before the first pair).
    fn refresh_mode<P: Problem>(&mut self, problem: &mut P, x: &[Point3<f64>]) {
        let sc = &mut self.scaled;
        sc.since_mode = 0;
        sc.mode_c = 0.0;
        let (Some(pre), true) = (&mut self.precond, self.params.global_mode > 0.0) else {
            return;
        };
        let Some(k) = problem.global_mode_into(x, &mut self.gt) else {
            return;
        };
        let m = sc.s.len();
        if !(k > 0.0 && k.is_finite()) {
            return;
        }
        let i0 = (self.head + m - 1) % m;
        let gamma = sc.tau[i0] / (sc.rho[i0] * sc.yw[i0]);
        sc.mode.copy_from_slice(vectors_as_flat(&self.gt));
        sc.pmode.copy_from_slice(&sc.mode);
        pre.solve(&mut sc.pmode);
        let beta = self.params.global_mode * gamma * k;
        let uv = blas::dot(&sc.mode, &sc.pmode);
        if beta > 0.0 && beta.is_finite() && uv > 0.0 {
            sc.mode_c = beta / (1.0 + beta * uv);
        }
    }

    fn reset(&mut self) {
        self.len = 0;
        self.head = 0;
        // The mode's coefficient depends on gamma, which the next pair sets anew.
        self.scaled.mode_c = 0.0;
        self.scaled.since_mode = usize::MAX;
    }
}

/// Minimiser of the cubic through two line-search points, kept inside the middle 80 % of
/// the bracket (bisection when the cubic is not usable).
fn interpolate(lo: &Pt, hi: &Pt) -> f64 {
    let (a, b) = (lo.a.min(hi.a), lo.a.max(hi.a));
    let w = b - a;
    let mid = 0.5 * (lo.a + hi.a);
    let t = if hi.f.is_finite() && hi.d.is_finite() {
        let d1 = lo.d + hi.d - 3.0 * (lo.f - hi.f) / (lo.a - hi.a);
        let disc = d1 * d1 - lo.d * hi.d;
        if disc >= 0.0 {
            let d2 = (hi.a - lo.a).signum() * disc.sqrt();
            hi.a - (hi.a - lo.a) * (hi.d + d2 - d1) / (hi.d - lo.d + 2.0 * d2)
        } else {
            mid
        }
    } else {
        // No usable information at hi (failed evaluation): pull back towards lo.
        lo.a + 0.3 * (hi.a - lo.a)
    };
    if t.is_finite() {
        t.clamp(a + 0.1 * w, b - 0.1 * w)
    } else {
        mid
    }
}

impl<P: Problem> Solver<P> for Lbfgs {
    fn name(&self) -> &'static str {
        "lbfgs"
    }

    fn init(&mut self, problem: &mut P, state: &mut State<P::Terms>) -> Result<(), IntegrateError> {
        let p = self.params;
        if p.memory == 0 || !(0.0 < p.c1 && p.c1 < p.c2 && p.c2 < 1.0) {
            return Err(IntegrateError::InvalidParameter {
                name: "lbfgs memory / c1 / c2",
                value: p.c1,
                reason: "need memory >= 1 and 0 < c1 < c2 < 1",
            });
        }
        let n3 = 3 * state.x.len();
        self.s = vec![vec![0.0; n3]; p.memory];
        self.y = vec![vec![0.0; n3]; p.memory];
        self.rho = vec![0.0; p.memory];
        self.a = vec![0.0; p.memory];
        self.d = vec![0.0; n3];
        let n = state.x.len();
        if self.precond.as_ref().is_none_or(|p| p.n() != n) {
            self.precond = match (p.preconditioner, problem.graph_edges()) {
                (Some(shift), Some(edges)) => {
                    let pre = LaplacianPreconditioner::biharmonic(
                        n,
                        edges,
                        p.preconditioner_square,
                        shift,
                        p.preconditioner_drop,
                    );
                    if pre.is_none() {
                        return Err(IntegrateError::InvalidParameter {
                            name: "lbfgs preconditioner shift / drop",
                            value: shift,
                            reason: "the shift must be positive and finite, the drop tolerance \
                                     non-negative and finite, with edges between existing nodes",
                        });
                    }
                    pre
                }
                _ => None,
            };
        }
        if self.precond.is_some() {
            let m = p.memory;
            self.s = Vec::new();
            self.y = Vec::new();
            self.scaled = Scaled {
                s: vec![vec![0.0; n3]; m],
                y: vec![vec![0.0; n3]; m],
                w: vec![vec![0.0; n3]; m],
                rho: vec![0.0; m],
                tau: vec![0.0; m],
                yw: vec![0.0; m],
                a: vec![0.0; m],
                q: vec![0.0; n3],
                r: vec![0.0; n3],
                pg: vec![0.0; n3],
                pg_new: vec![0.0; n3],
                mode: if p.global_mode > 0.0 {
                    vec![0.0; n3]
                } else {
                    Vec::new()
                },
                pmode: if p.global_mode > 0.0 {
                    vec![0.0; n3]
                } else {
                    Vec::new()
                },
                mode_c: 0.0,
                since_mode: 0,
            };
        }
        self.xt = state.x.clone();
        self.gt = vec![Vector3::zeros(); state.x.len()];
        self.scale = rms_radius(&state.x);
        self.stalled = false;
        self.reset();
        if state.energy.is_none() {
            let e = problem
                .energy_and_gradient_into(&state.x, &mut state.grad)
                .map_err(IntegrateError::InitialState)?;
            state.energy = Some(e);
        }
        state.mass = None;
        if let Some(pre) = &mut self.precond {
            self.scaled.pg.copy_from_slice(vectors_as_flat(&state.grad));
            pre.solve(&mut self.scaled.pg);
        }
        Ok(())
    }

    fn next_iter(
        &mut self,
        problem: &mut P,
        state: &mut State<P::Terms>,
    ) -> Result<(), IntegrateError> {
        let f0 = match state.energy {
            Some(e) => e.total,
            None => {
                let e = problem
                    .energy_and_gradient_into(&state.x, &mut state.grad)
                    .map_err(IntegrateError::InitialState)?;
                state.energy = Some(e);
                e.total
            }
        };
        if self.precond.is_some()
            && self.params.global_mode > 0.0
            && self.len > 0
            && self.scaled.since_mode >= self.params.global_mode_refresh.max(1)
        {
            self.refresh_mode(problem, &state.x);
        }
        let mut tries = 0;
        let (q, energy) = loop {
            self.direction(vectors_as_flat(&state.grad));
            let mut d0 = blas::dot(vectors_as_flat(&state.grad), &self.d);
            if d0.is_nan() || d0 >= 0.0 {
                self.reset();
                self.direction(vectors_as_flat(&state.grad));
                d0 = blas::dot(vectors_as_flat(&state.grad), &self.d);
            }
            let alpha = if self.len == 0 {
                let dmax = self
                    .d
                    .chunks_exact(3)
                    .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
                    .fold(0.0, f64::max);
                self.params.initial_step * self.scale / dmax.max(f64::MIN_POSITIVE)
            } else {
                1.0
            };
            if let Some(found) = self.line_search(problem, &state.x, f0, d0, alpha) {
                break found;
            }
            tries += 1;
            if self.len == 0 || tries > 1 {
                // Steepest descent found no acceptable step either: round-off.
                self.stalled = true;
                return Ok(());
            }
            self.reset();
        };
        // Accept: s = a d, y = g_new - g_old.
        let g_old = vectors_as_flat(&state.grad);
        let g_new = vectors_as_flat(&self.gt);
        let (sy, ss, yy) = blas::pair_stats(q.a, &self.d, g_old, g_new);
        if let Some(pre) = &mut self.precond {
            let sc = &mut self.scaled;
            let m = sc.s.len();
            sc.pg_new.copy_from_slice(g_new);
            pre.solve(&mut sc.pg_new);

            let (sigma, eta) = (ss.sqrt(), yy.sqrt());
            if sy > 1e-12 * sigma * eta {
                let i = self.head;
                let (fs, fy) = (q.a / sigma, 1.0 / eta);
                for (s, d) in sc.s[i].iter_mut().zip(&self.d) {
                    *s = (fs * d) as f32;
                }
                let yw = blas::store_pair32(
                    fy,
                    (g_new, g_old),
                    (&sc.pg_new, &sc.pg),
                    &mut sc.y[i],
                    &mut sc.w[i],
                );
                sc.rho[i] = sigma * eta / sy;
                sc.tau[i] = sigma / eta;
                sc.yw[i] = yw;
                self.head = (self.head + 1) % m;
                self.len = (self.len + 1).min(m);
            }
            std::mem::swap(&mut sc.pg, &mut sc.pg_new);
            sc.since_mode = sc.since_mode.saturating_add(1);
        } else {
            let m = self.s.len();
            let i = self.head;
            if sy > 1e-12 * ss.sqrt() * yy.sqrt() {
                for (s, d) in self.s[i].iter_mut().zip(&self.d) {
                    *s = q.a * d;
                }
                for ((y, gn), go) in self.y[i].iter_mut().zip(g_new).zip(g_old) {
                    *y = gn - go;
                }
                self.rho[i] = 1.0 / sy;
                self.gamma = sy / yy;
                self.head = (self.head + 1) % m;
                self.len = (self.len + 1).min(m);
            }
        }
        std::mem::swap(&mut state.x, &mut self.xt);
        std::mem::swap(&mut state.grad, &mut self.gt);
        state.energy = Some(energy);
        state.dt = q.a;
        Ok(())
    }

    fn terminate(&self, _state: &State<P::Terms>) -> Option<Stop> {
        self.stalled.then_some(Stop::RoundOff)
    }
}
