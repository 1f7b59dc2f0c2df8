//! Relaxes a sphere given as `nodes.txt` (x y z in m per line) and `faces.txt` (0-based
//! i j k per line) with every method and prints one table row per method.
//!
//! `cargo run --release -p erythro-integrate --example relax -- <dir> [rel_tol] [methods] [lbfgs_memory]`
//! (`<dir>` may be `geodesic:M` for a generated class-I geodesic sphere of radius 3.27 um).

mod common;

use erythro_energy::{Model, Moduli};
use erythro_integrate::{
    Executor, ForceTolerance, Method, MethodSettings, ModelProblem, Perturbation, SaddleCheck,
    StopCriteria,
};
use erythro_mesh::measure;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(args.get(1).expect("usage: relax <dir> [rel_tol] [methods]"));
    let tol: f64 = args.get(2).map_or(1e-6, |s| s.parse().unwrap());
    let methods: Vec<Method> = match args.get(3) {
        Some(s) => s.split(',').map(|m| m.parse().unwrap()).collect(),
        None => Method::ALL.to_vec(),
    };
    let mesh = match dir.to_str().and_then(|d| d.strip_prefix("geodesic:")) {
        Some(m) => erythro_mesh::generate::geodesic(m.parse().unwrap(), 0, 3.27e-6).unwrap(),
        None => common::read_sphere(dir),
    };
    let model = Model::new(&mesh, Moduli::paper()).expect("model");
    println!(
        "method | stop | steps | grad evals | energy evals | escapes | wall (s) | E (J) | V (um^3) | A (um^2) | D (um) | h_max (um) | h_centre (um)"
    );
    for method in methods {
        let mut settings = MethodSettings::paper();
        if let Some(m) = args.get(4) {
            settings.lbfgs.memory = m.parse().unwrap();
        }
        let t = Instant::now();
        let out = Executor::new(ModelProblem::new(&model), method.solver(&settings))
            .with_criteria(
                StopCriteria::default()
                    .with_max_force(ForceTolerance::Relative(tol))
                    .with_max_steps(2_000_000),
            )
            .with_perturbation(Some(Perturbation::default()))
            .with_saddle_check(Some(SaddleCheck::default()))
            .run(mesh.positions());
        let wall = t.elapsed().as_secs_f64();
        match out {
            Ok(out) => {
                let m = mesh
                    .with_positions(out.state.x.clone())
                    .expect("relaxed mesh");
                let s = measure(&m).expect("measure");
                println!(
                    "{method} | {:?} | {} | {} | {} | {} | {wall:.3} | {:.7e} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | t={:.1} s, lambda_min={:?}",
                    out.stop,
                    out.state.iter,
                    out.n_gradient_evals,
                    out.n_energy_evals,
                    out.saddle_escapes,
                    out.energy.total,
                    s.volume * 1e18,
                    s.area * 1e12,
                    s.diameter * 1e6,
                    s.thickness_max * 1e6,
                    s.thickness_centre * 1e6,
                    out.state.time,
                    out.lambda_min,
                );
            }
            Err(e) => println!("{method} | error: {e}"),
        }
    }
}
