//! Times the preconditioner of `plbfgs` on a mesh directory: build, factor size, one solve.
//!
//! `cargo run --release -p erythro-integrate --example precond_solve -- <dir> [shift] [drop] [square]`

mod common;

use erythro_energy::{Model, Moduli};
use erythro_integrate::precond::LaplacianPreconditioner;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(
        args.get(1)
            .expect("usage: precond_solve <dir> [shift] [drop] [square]"),
    );
    let shift: f64 = args.get(2).map_or(0.1, |s| s.parse().unwrap());
    let drop: f64 = args.get(3).map_or(0.01, |s| s.parse().unwrap());
    let square: f64 = args.get(4).map_or(0.0, |s| s.parse().unwrap());
    let mesh = common::read_sphere(&dir);
    let model = Model::new(&mesh, Moduli::paper()).expect("model");
    let edges: Vec<[u32; 2]> = model.edges().collect();
    let t = Instant::now();
    let mut p = LaplacianPreconditioner::biharmonic(mesh.n_vertices(), &edges, square, shift, drop)
        .expect("factor");
    let build = t.elapsed();
    let mut v: Vec<f64> = (0..3 * mesh.n_vertices())
        .map(|i| (i % 7) as f64 - 3.0)
        .collect();
    // The fastest of 50 batches of 100 solves (the machine may be shared).
    let reps = 100;
    let mut best = f64::INFINITY;
    for _ in 0..50 {
        let t = Instant::now();
        for _ in 0..reps {
            p.solve(&mut v);
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "{} nodes, {} edges, shift {shift}, square {square}, drop {drop}: build {:.2} ms, factor {} entries, solve {:.1} us",
        mesh.n_vertices(),
        edges.len(),
        build.as_secs_f64() * 1e3,
        p.factor_size(),
        best / reps as f64 * 1e6
    );
}
