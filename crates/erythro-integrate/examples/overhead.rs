//! Splits a minimiser's wall time into energy evaluations and the method's own work, from
//! the 774-node oracle sphere (or any `nodes.txt` / `faces.txt` directory) to 1e-6 of the
//! initial max |F|, single-threaded, as the `integrate` bench runs it.
//!
//! `cargo run --release -p erythro-integrate --example overhead -- <dir> [methods] [repeats]
//! [plbfgs_memory] [plbfgs_shift] [perturbation_seed | none] [plbfgs_drop] [plbfgs_square]`
//!
//! Environment knobs for experiments: `ERY_MODE=weight,refresh` sets the plbfgs global mode,
//! `ERY_KA`, `ERY_KB`, `ERY_KV` override K_A, K_B, K_V; `ERY_PROBE` and `ERY_PPROBE` print
//! the plain and the preconditioned saddle probe for several step counts at the minimum,
//! the sphere and the perturbed sphere.

mod common;

use erythro_energy::{Model, Moduli, Parallelism};
use erythro_integrate::nalgebra::{Point3, Vector3};
use erythro_integrate::stability::curvature;
use erythro_integrate::{
    Energy, EvalFailure, Executor, ForceTolerance, Method, MethodSettings, ModelProblem,
    Perturbation, Problem, SaddleCheck, StopCriteria,
};
use erythro_mesh::measure;
use std::time::{Duration, Instant};

/// A problem that adds up the time spent in its evaluations.
struct Timed<P> {
    inner: P,
    spent: Duration,
}

impl<P: Problem> Problem for Timed<P> {
    type Terms = P::Terms;
    fn n_vertices(&self) -> usize {
        self.inner.n_vertices()
    }
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        g: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        let t = Instant::now();
        let r = self.inner.gradient_into(x, g);
        self.spent += t.elapsed();
        r
    }
    fn energy_and_gradient_into(
        &mut self,
        x: &[Point3<f64>],
        g: &mut [Vector3<f64>],
    ) -> Result<Energy<P::Terms>, EvalFailure> {
        let t = Instant::now();
        let r = self.inner.energy_and_gradient_into(x, g);
        self.spent += t.elapsed();
        r
    }
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<P::Terms>, EvalFailure> {
        let t = Instant::now();
        let r = self.inner.energy(x);
        self.spent += t.elapsed();
        r
    }
    fn length_scale(&self) -> Option<f64> {
        self.inner.length_scale()
    }
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        self.inner.graph_edges()
    }
    fn global_mode_into(&mut self, x: &[Point3<f64>], mode: &mut [Vector3<f64>]) -> Option<f64> {
        self.inner.global_mode_into(x, mode)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(
        args.get(1)
            .expect("usage: overhead <dir> [methods] [repeats]"),
    );
    let methods: Vec<Method> = match args.get(2) {
        Some(s) => s.split(',').map(|m| m.parse().unwrap()).collect(),
        None => vec![Method::Plbfgs, Method::Lbfgs, Method::Fire],
    };
    let repeats: usize = args.get(3).map_or(5, |s| s.parse().unwrap());
    let mesh = common::read_sphere(dir);
    let mut moduli = Moduli::paper();
    if let Ok(v) = std::env::var("ERY_KA") {
        moduli.k_area = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("ERY_KB") {
        moduli.k_b = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("ERY_KV") {
        moduli.k_v = v.parse().unwrap();
    }
    let model = Model::new(&mesh, moduli)
        .expect("model")
        .with_parallelism(Parallelism::Serial);
    println!(
        "method | steps | grad evals | wall (ms) | in evals (ms) | per eval (us) | own per step (us) | E (J) | D (um) | h_max (um) | h_centre (um)"
    );
    for method in methods {
        let mut settings = MethodSettings::paper();
        if let Some(m) = args.get(4) {
            settings.plbfgs.memory = m.parse().unwrap();
        }
        if let Some(c) = args.get(5) {
            settings.plbfgs.preconditioner = Some(c.parse().unwrap());
        }
        if let Some(t) = args.get(7) {
            settings.plbfgs.preconditioner_drop = t.parse().unwrap();
        }
        if let Some(b) = args.get(8) {
            settings.plbfgs.preconditioner_square = b.parse().unwrap();
        }
        if let Ok(v) = std::env::var("ERY_MODE") {
            let v: Vec<f64> = v.split(',').map(|t| t.parse().unwrap()).collect();
            settings.plbfgs.global_mode = v[0];
            settings.plbfgs.global_mode_refresh = v[1] as usize;
        }
        let mut best = None::<(f64, f64)>;
        let mut last = None;
        for _ in 0..repeats {
            let mut problem = Timed {
                inner: ModelProblem::new(&model),
                spent: Duration::ZERO,
            };
            let t = Instant::now();
            let out = Executor::new(&mut problem, method.solver(&settings))
                .with_criteria(
                    StopCriteria::default()
                        .with_max_force(ForceTolerance::Relative(1e-6))
                        .with_max_steps(3_000_000),
                )
                .with_perturbation(match args.get(6).map(String::as_str) {
                    Some("none") => None,
                    s => Some(Perturbation {
                        seed: s.map_or(Perturbation::default().seed, |s| s.parse().unwrap()),
                        ..Perturbation::default()
                    }),
                })
                .with_saddle_check(Some(SaddleCheck::default()))
                .run(mesh.positions())
                .expect("run");
            let wall = t.elapsed().as_secs_f64();
            let spent = problem.spent.as_secs_f64();
            if best.is_none_or(|(w, _)| wall < w) {
                best = Some((wall, spent));
            }
            last = Some(out);
        }
        let (wall, spent) = best.unwrap();
        let out = last.unwrap();
        // The final saddle probe alone, at the end state.
        let mut problem = Timed {
            inner: ModelProblem::new(&model),
            spent: Duration::ZERO,
        };
        let t = Instant::now();
        let c = curvature(&mut problem, &out.state.x, &SaddleCheck::default().lanczos).unwrap();
        if std::env::var("ERY_PPROBE").is_ok() {
            let edges = problem.graph_edges().unwrap().to_vec();
            let n = mesh.n_vertices();
            for (shift, drop, square) in [(0.1, 0.0, 0.0), (0.1, 0.01, 0.0), (0.1, 0.01, 0.1)] {
                let mut pre = erythro_integrate::precond::LaplacianPreconditioner::biharmonic(
                    n, &edges, square, shift, drop,
                )
                .unwrap();
                for steps in [8, 10, 15, 20, 30] {
                    let o = erythro_integrate::stability::LanczosOptions {
                        steps,
                        relative_step: 1e-7,
                        forward: true,
                        ..Default::default()
                    };
                    let pc = erythro_integrate::stability::curvature_preconditioned;
                    let c = pc(&mut problem, &out.state.x, &o, &mut pre).unwrap();
                    let mut x0 = mesh.positions().to_vec();
                    let c0 = pc(&mut problem, &x0, &o, &mut pre).unwrap();
                    Perturbation::default().apply(&mut x0);
                    let c1 = pc(&mut problem, &x0, &o, &mut pre).unwrap();
                    println!(
                        "  pprobe shift {shift} drop {drop} square {square} steps {steps}: minimum {:.4e} / {:.4e}, sphere {:.4e}, perturbed sphere {:.4e}",
                        c.lambda_min, c.lambda_max, c0.lambda_min, c1.lambda_min
                    );
                }
            }
        }
        if std::env::var("ERY_PROBE").is_ok() {
            for (forward, h) in [
                (false, 1e-5),
                (true, 1e-5),
                (true, 1e-6),
                (true, 1e-7),
                (true, 1e-8),
            ] {
                for steps in [20, 30, 40, 60] {
                    let o = erythro_integrate::stability::LanczosOptions {
                        steps,
                        relative_step: h,
                        forward,
                        ..Default::default()
                    };
                    let c = curvature(&mut problem, &out.state.x, &o).unwrap();
                    let mut x0 = mesh.positions().to_vec();
                    let c0 = curvature(&mut problem, &x0, &o).unwrap();
                    Perturbation::default().apply(&mut x0);
                    let c1 = curvature(&mut problem, &x0, &o).unwrap();
                    println!(
                        "  probe forward {forward} h {h:e} steps {steps}: minimum {:.4e} / {:.4e}, sphere {:.4e}, perturbed sphere {:.4e}",
                        c.lambda_min, c.lambda_max, c0.lambda_min, c1.lambda_min
                    );
                }
            }
        }
        let probe = t.elapsed().as_secs_f64();
        println!(
            "  saddle probe: {:.2} ms, of which {:.2} ms in {} evaluations (lambda_min {:.3e} N/m)",
            probe * 1e3,
            problem.spent.as_secs_f64() * 1e3,
            c.n_gradient_evals,
            c.lambda_min
        );
        println!(
            "  {} saddle escapes, final lambda_min {:.3e} N/m, stop {:?}",
            out.saddle_escapes,
            out.lambda_min.unwrap_or(f64::NAN),
            out.stop
        );
        let s = measure(&mesh.with_positions(out.state.x.clone()).unwrap()).unwrap();
        let evals = out.n_gradient_evals + out.n_energy_evals;
        println!(
            "{method} | {} | {} (+{} energy) | {:.1} | {:.1} | {:.1} | {:.1} | {:.7e} | {:.3} | {:.3} | {:.3}",
            out.state.iter,
            out.n_gradient_evals,
            out.n_energy_evals,
            wall * 1e3,
            spent * 1e3,
            spent / evals as f64 * 1e6,
            (wall - spent) / out.state.iter as f64 * 1e6,
            out.energy.total,
            s.diameter * 1e6,
            s.thickness_max * 1e6,
            s.thickness_centre * 1e6,
        );
    }
}
