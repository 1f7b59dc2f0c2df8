//! Settle time of the damped Verlet dynamics against the damping rate gamma, from a sphere
//! given as `nodes.txt` / `faces.txt` (the calibration behind `PAPER_DAMPING`).
//!
//! `cargo run --release -p erythro-integrate --example damping -- <dir> [gammas] [t_end]`
//!
//! The settle time is the first model time after which max|F| stays below 1e-3 of its start
//! and E - E_end stays below 1e-4 of E_start - E_end.

mod common;

use erythro_energy::{Model, Moduli};
use erythro_integrate::{
    Dynamics, Executor, History, ModelProblem, PAPER_MASS, Perturbation, StopCriteria, TimeStep,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(args.get(1).expect("usage: damping <dir> [gammas] [t_end]"));
    let gammas: Vec<f64> = args
        .get(2)
        .map_or("0.02,0.05,0.1,1".into(), |s| s.clone())
        .split(',')
        .map(|g| g.parse().unwrap())
        .collect();
    let t_end: f64 = args.get(3).map_or(300.0, |s| s.parse().unwrap());
    let mesh = common::read_sphere(dir);
    let model = Model::new(&mesh, Moduli::paper()).expect("model");
    println!("gamma (1/s) | dt (s) | settle time (s) | E_end (J) | max|F|_end / max|F|_0");
    for gamma in gammas {
        let mut history = History::default();
        let solver = Dynamics::verlet(PAPER_MASS, gamma, TimeStep::auto());
        let out = Executor::new(ModelProblem::new(&model), solver)
            .with_criteria(
                StopCriteria::default()
                    .without_max_force()
                    .with_max_time(t_end),
            )
            .with_perturbation(Some(Perturbation::default()))
            .with_observer(&mut history, 100)
            .run(mesh.positions())
            .expect("run");
        let s = &history.samples;
        let (e0, f0) = (s[0].energy.total, s[0].max_force);
        let e_end = out.energy.total;
        let settled = |k: &erythro_integrate::Sample<_>| {
            k.max_force < 1e-3 * f0 && k.energy.total - e_end < 1e-4 * (e0 - e_end)
        };
        let last_bad = s.iter().rposition(|k| !settled(k));
        let t_settle = match last_bad {
            Some(i) if i + 1 < s.len() => s[i + 1].time,
            Some(_) => f64::NAN,
            None => 0.0,
        };
        println!(
            "{gamma} | {:.3e} | {t_settle:.1} | {e_end:.7e} | {:.2e}",
            out.state.dt,
            out.max_force / f0
        );
    }
}
