//! Criterion benchmarks of the integrators and minimisers: the 774-node sphere to the
//! paper model's equilibrium with every method (single-threaded), and the per-iteration
//! overhead of erythro's L-BFGS on a cheap quadratic (the argmin comparison of
//! docs/model.md).
//!
//! Bench ids carry the mesh size (nodes). The mesh is the oracle's `fib774` when
//! `../shared` is present, else `uniform_sphere(774)`. Tolerance: max |F_i| below 1e-6 of
//! its value on the (perturbed) sphere. Steps and force evaluations are printed once per
//! method before it is timed.
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use erythro::energy::{Model, Moduli, Parallelism};
use erythro::integrate::nalgebra::Point3;
use erythro::integrate::{
    Executor, ForceTolerance, Lbfgs, Method, MethodSettings, ModelProblem, Perturbation,
    SaddleCheck, StopCriteria,
};
use erythro::mesh::{TriMesh, measure, uniform_sphere};
use erythro_testkit::Bowl;
use std::hint::black_box;
use std::path::PathBuf;

const TOL: f64 = 1e-6;

fn sphere_774() -> (TriMesh, &'static str) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/oracle/fib774");
    let rows = |name: &str| -> Option<Vec<Vec<f64>>> {
        let text = std::fs::read_to_string(dir.join(name)).ok()?;
        Some(
            text.lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
                .collect(),
        )
    };
    match (rows("nodes.txt"), rows("faces.txt")) {
        (Some(n), Some(f)) => {
            let x = n.iter().map(|r| Point3::new(r[0], r[1], r[2])).collect();
            let f = f
                .iter()
                .map(|r| [r[0] as u32, r[1] as u32, r[2] as u32])
                .collect();
            (TriMesh::new(x, f).unwrap(), "fib774")
        }
        _ => (uniform_sphere(774, 3.27e-6).unwrap(), "uniform_sphere"),
    }
}

/// The methods timed: every [`Method`] with its defaults (`lbfgs` is plain L-BFGS,
/// `plbfgs` the preconditioned one: 0.1 L^2 + L + 0.1 I and the global area mode).
fn variants() -> Vec<(String, Method, MethodSettings)> {
    Method::ALL
        .into_iter()
        .map(|m| (m.name().to_string(), m, MethodSettings::paper()))
        .collect()
}

fn relax(
    model: &Model,
    mesh: &TriMesh,
    method: Method,
    settings: &MethodSettings,
) -> erythro::integrate::Outcome<erythro::energy::TermEnergies> {
    Executor::new(ModelProblem::new(model), method.solver(settings))
        .with_criteria(
            StopCriteria::default()
                .with_max_force(ForceTolerance::Relative(TOL))
                .with_max_steps(3_000_000),
        )
        .with_perturbation(Some(Perturbation::default()))
        .with_saddle_check(Some(SaddleCheck::default()))
        .run(mesh.positions())
        .unwrap()
}

fn to_equilibrium(c: &mut Criterion) {
    let (mesh, name) = sphere_774();
    let model = Model::new(&mesh, Moduli::paper())
        .unwrap()
        .with_parallelism(Parallelism::Serial);
    let mut g = c.benchmark_group(format!("sphere_to_equilibrium/{name}"));
    g.sample_size(10);
    for (label, method, settings) in variants() {
        let out = relax(&model, &mesh, method, &settings);
        let shape = measure(&mesh.with_positions(out.state.x.clone()).unwrap()).unwrap();
        println!(
            "{label}: stop {:?}, steps {}, gradient evaluations {}, energy evaluations {}, \
             model time {:.1} s, E = {:.7e} J, V = {:.3} um^3, A = {:.3} um^2, D = {:.3} um, \
             h_max = {:.3} um, h_centre = {:.3} um",
            out.stop,
            out.state.iter,
            out.n_gradient_evals,
            out.n_energy_evals,
            out.state.time,
            out.energy.total,
            shape.volume * 1e18,
            shape.area * 1e12,
            shape.diameter * 1e6,
            shape.thickness_max * 1e6,
            shape.thickness_centre * 1e6,
        );
        g.bench_with_input(
            BenchmarkId::new(label, mesh.n_vertices()),
            &method,
            |b, &m| b.iter(|| relax(&model, &mesh, black_box(m), &settings)),
        );
    }
    g.finish();
}

/// L-BFGS on a separable quadratic with 3 x 774 unknowns (erythro-testkit's `Bowl`) whose
/// evaluation is far cheaper than the membrane's: the time per iteration is the method's own.
fn lbfgs_overhead(c: &mut Criterion) {
    let n = 774;
    let k: Vec<f64> = (0..n).map(|i| 1.0 + 999.0 * i as f64 / n as f64).collect();
    let x0: Vec<Point3<f64>> = (0..n)
        .map(|i| Point3::new(((i * 7919) % 101) as f64 / 101.0 - 0.5, 0.3, -0.2))
        .collect();
    let iters = 300;
    let mut g = c.benchmark_group("lbfgs_overhead");
    g.sample_size(20);
    g.bench_function(BenchmarkId::new("bowl_300_iterations", n), |b| {
        b.iter(|| {
            let out = Executor::new(
                Bowl {
                    k: k.clone(),
                    limit: f64::INFINITY,
                },
                Lbfgs::new(),
            )
            .with_criteria(
                StopCriteria::default()
                    .without_max_force()
                    .with_max_steps(iters),
            )
            .run(black_box(&x0))
            .unwrap();
            assert_eq!(out.state.iter, iters);
            out
        })
    });
    g.finish();
}

criterion_group!(benches, lbfgs_overhead, to_equilibrium);
criterion_main!(benches);
