//! The driver and every method on toy problems with known answers.

use erythro_integrate::nalgebra::{Point3, Vector3};
use erythro_integrate::stability::{LanczosOptions, auto_dt, curvature, verlet_limit};
use erythro_integrate::{
    Adaptive, Dynamics, Energy, EvalFailure, Executor, ForceTolerance, History, Instability,
    IntegrateError, Lbfgs, Method, MethodSettings, Problem, SaddleCheck, Stop, StopCriteria,
    TimeStep, as_flat,
};
use erythro_testkit::Bowl;

fn start(n: usize) -> Vec<Point3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64;
            Point3::new((0.3 * t).sin(), (0.7 * t).cos(), 0.5 - (t * 0.13).fract()) * 1e-6
        })
        .collect()
}

#[test]
fn every_method_reaches_the_bowl_minimum() {
    let n = 50;
    let x0 = start(n);
    for method in Method::ALL {
        let settings = MethodSettings::paper().with_damping(200.0);
        let out = Executor::new(Bowl::new(n, 1e-4, 5e-4), method.solver(&settings))
            .with_criteria(
                StopCriteria::default()
                    .with_max_force(ForceTolerance::Relative(1e-9))
                    .with_max_steps(200_000),
            )
            .run(&x0)
            .unwrap();
        assert_eq!(out.stop, Stop::ForceTolerance, "{method}");
        let far = out
            .state
            .x
            .iter()
            .map(|p| p.coords.norm())
            .fold(0.0, f64::max);
        assert!(far < 1e-14, "{method}: {far}");
        assert!(out.max_force < 1e-9 * out.initial_max_force);
        assert!(
            out.energy.total < 1e-20 * 1e-4,
            "{method}: {}",
            out.energy.total
        );
    }
}

#[test]
fn lbfgs_converges_superlinearly_on_a_quadratic() {
    let n = 200;
    let out = Executor::new(Bowl::new(n, 1e-4, 1e-2), Lbfgs::new())
        .with_criteria(StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-8)))
        .run(&start(n))
        .unwrap();
    assert_eq!(out.stop, Stop::ForceTolerance);
    // Condition number 100: steepest descent would need thousands of iterations.
    assert!(out.state.iter < 150, "{} iterations", out.state.iter);
}

#[test]
fn lanczos_finds_both_ends_of_the_spectrum_and_auto_dt_follows() {
    let n = 100;
    let mut bowl = Bowl::new(n, 2e-5, 3.3e-4);
    let x = start(n);
    let c = curvature(&mut bowl, &x, &LanczosOptions::default()).unwrap();
    assert!(
        (c.lambda_max - 3.3e-4).abs() < 1e-6 * 3.3e-4,
        "{}",
        c.lambda_max
    );
    assert!(
        (c.lambda_min - 2e-5).abs() < 1e-3 * 2e-5,
        "{}",
        c.lambda_min
    );
    let (dt, lam) = auto_dt(&mut bowl, &x, 5e-9, 0.5).unwrap();
    assert!((dt - 0.5 * verlet_limit(3.3e-4, 5e-9)).abs() < 1e-6 * dt);
    assert!((lam - 3.3e-4).abs() < 1e-6 * lam);
    // The documented limit for lambda_max = 3.28e-4 N/m, m = 5e-9 kg is 7.8e-3 s.
    assert!((verlet_limit(3.28e-4, 5e-9) - 7.8e-3).abs() < 0.05e-3);
}

#[test]
fn an_over_large_dt_is_reported_with_a_suggestion() {
    let n = 20;
    let limit = verlet_limit(5e-4, 5e-9);
    let solver = Dynamics::verlet(5e-9, 0.0, TimeStep::Fixed(1.5 * limit));
    let err = Executor::new(Bowl::new(n, 1e-4, 5e-4), solver)
        .with_criteria(StopCriteria::default().with_max_steps(100_000))
        .run(&start(n))
        .unwrap_err();
    match &err {
        IntegrateError::Unstable {
            method,
            step,
            suggested_dt,
            cause,
            ..
        } => {
            assert_eq!(*method, "verlet");
            assert!(*step > 0);
            assert!(matches!(
                cause,
                Instability::EnergyBlowUp { .. }
                    | Instability::ForceBlowUp { .. }
                    | Instability::Evaluation(_)
            ));
            let s = suggested_dt.expect("a suggested dt");
            assert!((s - 0.5 * limit).abs() < 1e-3 * limit, "{s} vs {limit}");
        }
        other => panic!("unexpected {other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("step") && text.contains("suggested dt"),
        "{text}"
    );
}

#[test]
fn adaptive_verlet_backs_off_instead_of_failing() {
    let n = 20;
    let limit = verlet_limit(5e-4, 5e-9);
    let solver = Dynamics::verlet(5e-9, 200.0, TimeStep::Fixed(1.5 * limit))
        .with_adaptive(Some(Adaptive::default()));
    let out = Executor::new(Bowl::new(n, 1e-4, 5e-4), solver)
        .with_criteria(StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-8)))
        .run(&start(n))
        .unwrap();
    assert_eq!(out.stop, Stop::ForceTolerance);
    assert!(out.state.dt < limit, "{} vs {limit}", out.state.dt);
}

#[test]
fn fire_backs_off_after_a_failed_evaluation() {
    let n = 10;
    let mut bowl = Bowl::new(n, 1e-4, 5e-4);
    // Evaluations fail just outside the start: the first long steps overshoot into it.
    bowl.limit = 1.6e-6;
    let solver = erythro_integrate::Fire::new(erythro_integrate::FireVariant::Guenole2020, 5e-9)
        .with_dt(TimeStep::Fixed(0.6 * verlet_limit(5e-4, 5e-9)));
    let out = Executor::new(bowl, solver)
        .with_criteria(StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-8)))
        .run(&start(n))
        .unwrap();
    assert_eq!(out.stop, Stop::ForceTolerance);
}

/// Damped oscillator x'' = -w^2 x - gamma x' from rest: the exact solution.
fn damped(t: f64, w: f64, gamma: f64, x0: f64) -> f64 {
    let wd = (w * w - 0.25 * gamma * gamma).sqrt();
    x0 * (-0.5 * gamma * t).exp() * ((wd * t).cos() + 0.5 * gamma / wd * (wd * t).sin())
}

fn oscillator_error(method: Method, dt: f64) -> f64 {
    let (k, m, gamma, t_end): (f64, f64, f64, f64) = (1e-4, 5e-9, 20.0, 0.2);
    let w = (k / m).sqrt();
    let x0 = [Point3::new(1e-6, 0.0, 0.0)];
    let settings = MethodSettings::paper()
        .with_damping(gamma)
        .with_dt(TimeStep::Fixed(dt));
    let out = Executor::new(Bowl::new(2, k, k), method.solver(&settings))
        .with_criteria(
            StopCriteria::default()
                .without_max_force()
                .with_max_time(t_end),
        )
        .run(&[x0[0], x0[0]])
        .unwrap();
    assert_eq!(out.stop, Stop::ModelTime);
    assert!((out.state.time - t_end).abs() < 1e-9);
    (out.state.x[0].x - damped(out.state.time, w, gamma, 1e-6)).abs()
}

#[test]
fn verlet_is_second_order_and_euler_first_order() {
    let dt = 2e-4;
    let (v1, v2) = (
        oscillator_error(Method::Verlet, dt),
        oscillator_error(Method::Verlet, dt / 2.0),
    );
    let (e1, e2) = (
        oscillator_error(Method::Euler, dt),
        oscillator_error(Method::Euler, dt / 2.0),
    );
    let (pv, pe) = ((v1 / v2).log2(), (e1 / e2).log2());
    assert!((pv - 2.0).abs() < 0.15, "verlet order {pv}");
    assert!((pe - 1.0).abs() < 0.15, "euler order {pe}");
}

/// E = 1/2 a (x^2 + z^2) - 1/2 b y^2 + 1/4 c y^4 on one node (and a spectator at rest):
/// the origin is a saddle, the minima are at y = +-sqrt(b / c).
struct Saddle;

impl Problem for Saddle {
    type Terms = ();
    fn n_vertices(&self) -> usize {
        2
    }
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        g: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        let (a, b, c) = (1e-4, 1e-6, 1e6);
        let p = x[0];
        g[0] = Vector3::new(a * p.x, -b * p.y + c * p.y.powi(3), a * p.z);
        g[1] = x[1].coords * a;
        Ok(())
    }
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<()>, EvalFailure> {
        let (a, b, c) = (1e-4, 1e-6, 1e6);
        let p = x[0];
        let total = 0.5 * a * (p.x * p.x + p.z * p.z) - 0.5 * b * p.y * p.y
            + 0.25 * c * p.y.powi(4)
            + 0.5 * a * x[1].coords.norm_squared();
        Ok(Energy { total, terms: () })
    }
}

#[test]
fn the_saddle_probe_leaves_a_symmetric_stationary_point() {
    // Starting on the symmetry plane y = 0, the gradient never leaves it.
    let x0 = [Point3::new(1e-6, 0.0, 1e-6), Point3::new(1e-6, 1e-6, 0.0)];
    let criteria = StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-9));
    let stuck = Executor::new(Saddle, Lbfgs::new())
        .with_criteria(criteria)
        .run(&x0)
        .unwrap();
    assert_eq!(stuck.state.x[0].y, 0.0);
    let out = Executor::new(Saddle, Lbfgs::new())
        .with_criteria(criteria)
        .with_saddle_check(Some(SaddleCheck::default()))
        .run(&x0)
        .unwrap();
    assert!(out.saddle_escapes >= 1);
    assert!(out.lambda_min.unwrap() > 0.0);
    let y = out.state.x[0].y.abs();
    assert!((y - 1e-6).abs() < 1e-12, "{y}");
    assert!(out.energy.total < stuck.energy.total);
}

#[test]
fn energies_are_evaluated_only_when_needed() {
    let n = 30;
    let solver = || Dynamics::verlet(5e-9, 200.0, TimeStep::Fixed(1e-3));
    let criteria = StopCriteria::default()
        .without_max_force()
        .with_max_steps(500);
    let plain = Executor::new(Bowl::new(n, 1e-4, 5e-4), solver())
        .with_criteria(criteria)
        .run(&start(n))
        .unwrap();
    assert_eq!(plain.stop, Stop::MaxSteps);
    assert_eq!(plain.n_gradient_evals, 501);
    assert_eq!(plain.n_energy_evals, 1, "only the final energy");
    let mut history = History::default();
    let observed = Executor::new(Bowl::new(n, 1e-4, 5e-4), solver())
        .with_criteria(criteria)
        .with_observer(&mut history, 100)
        .run(&start(n))
        .unwrap();
    assert_eq!(
        observed.n_energy_evals, 5,
        "steps 100..500 (step 0 is known)"
    );
    let iters: Vec<u64> = history.samples.iter().map(|s| s.iter).collect();
    assert_eq!(iters, [0, 100, 200, 300, 400, 500]);
    let s = history.samples[3];
    assert!(s.kinetic > 0.0 && s.max_force >= s.mean_force && s.energy.total > 0.0);
    assert!(
        history
            .samples
            .windows(2)
            .all(|w| w[1].energy.total + w[1].kinetic <= w[0].energy.total + w[0].kinetic)
    );
}

#[test]
fn the_energy_change_criterion_stops_the_run() {
    let n = 30;
    let out = Executor::new(
        Bowl::new(n, 1e-4, 5e-4),
        Dynamics::verlet(5e-9, 200.0, TimeStep::auto()),
    )
    .with_criteria(
        StopCriteria::default()
            .without_max_force()
            .with_energy_change(1e-12, 50),
    )
    .run(&start(n))
    .unwrap();
    assert_eq!(out.stop, Stop::EnergyChange);
}

#[test]
fn methods_are_selected_by_name() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), m);
    }
    assert_eq!(" LBFGS ".parse::<Method>().unwrap(), Method::Lbfgs);
    let err = "newton".parse::<Method>().unwrap_err();
    assert!(err.to_string().contains("newton"));
}

#[test]
fn the_flat_view_does_not_copy() {
    let x = start(4);
    let flat = as_flat(&x);
    assert_eq!(flat.len(), 12);
    assert_eq!(flat.as_ptr(), x.as_ptr() as *const f64);
    assert_eq!(flat[4], x[1].y);
}

#[test]
fn bad_parameters_are_rejected() {
    let r = Executor::new(
        Bowl::new(4, 1e-4, 5e-4),
        Dynamics::verlet(-1.0, 0.0, TimeStep::auto()),
    )
    .run(&start(4));
    assert!(matches!(
        r,
        Err(IntegrateError::InvalidParameter { name: "mass", .. })
    ));
    let r = Executor::new(Bowl::new(4, 1e-4, 5e-4), Lbfgs::new()).run(&start(3));
    assert!(matches!(
        r,
        Err(IntegrateError::PositionCount {
            expected: 4,
            got: 3
        })
    ));
}

#[test]
fn the_perturbation_is_seeded_and_of_the_stated_size() {
    use erythro_integrate::{Perturbation, rms_radius};
    let x = start(40);
    let r = rms_radius(&x);
    let p = Perturbation::default();
    let (mut a, mut b) = (x.clone(), x.clone());
    p.apply(&mut a);
    p.apply(&mut b);
    assert_eq!(a, b, "same seed, same displacement");
    for (moved, orig) in a.iter().zip(&x) {
        let d = (moved - orig).norm();
        assert!((d - 1e-3 * r).abs() < 1e-12 * r, "{d} vs {}", 1e-3 * r);
    }
    let mut c = x.clone();
    Perturbation { seed: 1, ..p }.apply(&mut c);
    assert_ne!(a, c, "another seed, another displacement");
}

#[test]
fn the_move_limit_scales_velocities_only_when_a_node_would_move_too_far() {
    use erythro_integrate::dynamics::limit_moves;
    let mut v = vec![Vector3::new(3.0, 4.0, 0.0), Vector3::new(0.0, 1.0, 0.0)];
    // |v|max dt = 5e-3 m against dmax = 1e-2: untouched.
    assert!(!limit_moves(&mut v, 1e-3, 1e-2));
    assert_eq!(v[0], Vector3::new(3.0, 4.0, 0.0));
    // dmax = 1e-3 m: every velocity scaled by 1/5, so the fastest node moves exactly dmax.
    assert!(limit_moves(&mut v, 1e-3, 1e-3));
    assert!((v[0].norm() * 1e-3 - 1e-3).abs() < 1e-15);
    assert!((v[1] - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-15);
    // No limit.
    assert!(!limit_moves(&mut v, 1e-3, f64::INFINITY));
}

/// Nodes on a ring of springs with one rank-one term: E = 1/2 k sum_edges |x_a - x_b|^2 +
/// 1/2 eps sum |x_i|^2 + 1/2 sigma (u.x)^2 - f.x, so H = k L + eps I + sigma u u^T exactly.
/// It offers its ring as the graph and, with `offer_mode`, (u, sigma) as its global mode.
struct Ring {
    k: f64,
    eps: f64,
    sigma: f64,
    u: Vec<Vector3<f64>>,
    f: Vec<Vector3<f64>>,
    edges: Vec<[u32; 2]>,
    offer_mode: bool,
}

impl Ring {
    fn new(n: usize, sigma: f64, u: Vec<Vector3<f64>>) -> Self {
        let norm = u.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
        Self {
            k: 1.0,
            eps: 1e-3,
            sigma,
            u: u.into_iter().map(|v| v / norm).collect(),
            f: (0..n)
                .map(|i| {
                    let t = i as f64;
                    Vector3::new((0.3 * t).sin(), (0.7 * t).cos(), 0.1 * (1.3 * t).sin())
                })
                .collect(),
            edges: (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect(),
            offer_mode: false,
        }
    }
    fn ux(&self, x: &[Point3<f64>]) -> f64 {
        x.iter().zip(&self.u).map(|(x, u)| x.coords.dot(u)).sum()
    }
}

impl Problem for Ring {
    type Terms = ();
    fn n_vertices(&self) -> usize {
        self.u.len()
    }
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        g: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        let ux = self.ux(x);
        for (i, gi) in g.iter_mut().enumerate() {
            *gi = x[i].coords * self.eps + self.u[i] * (self.sigma * ux) - self.f[i];
        }
        for &[a, b] in &self.edges {
            let d = (x[a as usize] - x[b as usize]) * self.k;
            g[a as usize] += d;
            g[b as usize] -= d;
        }
        Ok(())
    }
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<()>, EvalFailure> {
        let ux = self.ux(x);
        let mut total = 0.5 * self.sigma * ux * ux;
        for (x, f) in x.iter().zip(&self.f) {
            total += 0.5 * self.eps * x.coords.norm_squared() - f.dot(&x.coords);
        }
        for &[a, b] in &self.edges {
            total += 0.5 * self.k * (x[a as usize] - x[b as usize]).norm_squared();
        }
        Ok(Energy { total, terms: () })
    }
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        Some(&self.edges)
    }
    fn global_mode_into(&mut self, _x: &[Point3<f64>], mode: &mut [Vector3<f64>]) -> Option<f64> {
        if !self.offer_mode {
            return None;
        }
        mode.copy_from_slice(&self.u);
        Some(self.sigma)
    }
}

/// The smoothest non-uniform mode of a ring of n nodes, along x, and its Laplacian
/// eigenvalue 2 - 2 cos(2 pi / n).
fn ring_mode(n: usize) -> (Vec<Vector3<f64>>, f64) {
    let w = 2.0 * std::f64::consts::PI / n as f64;
    let u = (0..n)
        .map(|i| Vector3::new((w * i as f64).cos(), 0.0, 0.0))
        .collect();
    (u, 2.0 - 2.0 * w.cos())
}

#[test]
fn the_preconditioned_probe_resolves_a_soft_negative_mode_in_few_steps() {
    use erythro_integrate::precond::LaplacianPreconditioner;
    use erythro_integrate::stability::curvature_preconditioned;
    let n = 300;
    let (u, lambda_u) = ring_mode(n);
    // H has the eigenvalue k lambda_u + eps + sigma = -1e-3 along u, the rest in
    // [1e-3, 4]: a soft negative mode among many soft positive ones.
    let sigma = -(lambda_u + 1e-3) - 1e-3;
    let mut ring = Ring::new(n, sigma, u.clone());
    let x: Vec<Point3<f64>> = (0..n)
        .map(|i| Point3::new(1.0 + 0.01 * i as f64, 0.5, -0.2))
        .collect();
    let options = LanczosOptions {
        steps: 20,
        relative_step: 1e-7,
        forward: true,
        ..LanczosOptions::default()
    };
    let mut pre = LaplacianPreconditioner::new(n, &ring.edges.clone(), 0.1).unwrap();
    let c = curvature_preconditioned(&mut ring, &x, &options, &mut pre).unwrap();
    assert!(
        (c.lambda_min + 1e-3).abs() < 1e-5,
        "lambda_min {}",
        c.lambda_min
    );
    assert_eq!(c.n_gradient_evals, 1 + 20 + 2);
    // The direction is the mode (up to sign).
    let along: f64 = c.min_direction.iter().zip(&u).map(|(d, u)| d.dot(u)).sum();
    let un = u.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
    assert!((along.abs() / un - 1.0).abs() < 1e-3, "{along}");
    // 20 plain steps do not get there.
    let plain = curvature(&mut ring, &x, &options).unwrap();
    assert!(
        plain.lambda_min > c.lambda_min + 1e-4,
        "{}",
        plain.lambda_min
    );
}

#[test]
fn the_global_mode_cuts_plbfgs_iterations_on_a_stiff_rank_one_term() {
    let n = 200;
    // A stiff uniform mode (all nodes along x): P = L + 0.1 I amplifies it tenfold.
    let u = vec![Vector3::new(1.0, 0.0, 0.0); n];
    let run = |weight: f64| {
        let mut ring = Ring::new(n, 50.0, u.clone());
        ring.offer_mode = true;
        let params = erythro_integrate::LbfgsParams {
            preconditioner_square: 0.0,
            global_mode: weight,
            ..erythro_integrate::LbfgsParams::preconditioned()
        };
        Executor::new(ring, Lbfgs::new().with_params(params))
            .with_criteria(StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-8)))
            .run(&start(n))
            .unwrap()
    };
    let (with, without) = (run(1.0), run(0.0));
    assert_eq!(with.stop, Stop::ForceTolerance);
    assert_eq!(without.stop, Stop::ForceTolerance);
    let dx = with
        .state
        .x
        .iter()
        .zip(&without.state.x)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(dx < 1e-6, "{dx}");
    assert!(
        with.state.iter * 3 < without.state.iter * 2,
        "{} vs {}",
        with.state.iter,
        without.state.iter
    );
}
