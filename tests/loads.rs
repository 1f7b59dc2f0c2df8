//! External loads (`ExternalLoad`): a balanced pair of forces on two contact patches
//! stretches the cell under every minimiser and the damped dynamics, and the loads report
//! under their names.

use erythro::Scene;
use erythro::energy::{ExternalLoad, Load};
use erythro::form::{prepare, relax, write_outputs};
use erythro::mesh::nalgebra::Vector3;

/// The paper cell on 162 nodes with `f` (N) pulling its 5 % of nodes of largest x outwards
/// and as much pulling those of smallest x the other way; returns the stretch along x (m)
/// and the relaxed run's per-term energy names.
fn stretch(method: &[&str], f: f64) -> (f64, Vec<String>, f64) {
    let mut set = vec!["mesh.nodes=162".to_string()];
    set.extend(method.iter().map(|s| s.to_string()));
    let scene = Scene::load("paper", &set).unwrap();
    let mut p = prepare(&scene).unwrap();
    let x = p.mesh.positions();
    let mut order: Vec<u32> = (0..x.len() as u32).collect();
    order.sort_by(|&a, &b| x[a as usize].x.total_cmp(&x[b as usize].x));
    let patch = x.len() / 20;
    let (left, right) = (order[..patch].to_vec(), order[x.len() - patch..].to_vec());
    let n = x.len();
    let push = Vector3::new(f, 0.0, 0.0);
    p.model = p
        .model
        .with_term(ExternalLoad::new("E_left", left.clone(), n, Load::Force(-push)).unwrap())
        .unwrap()
        .with_term(ExternalLoad::new("E_right", right.clone(), n, Load::Force(push)).unwrap())
        .unwrap();
    let r = relax(&p, None).unwrap();
    let y = r.mesh.positions();
    let mean = |s: &[u32]| s.iter().map(|&i| y[i as usize].x).sum::<f64>() / s.len() as f64;
    let names = p.model.term_names().map(str::to_owned).collect();
    let dir = tempfile::tempdir().unwrap();
    let (summary, _) = write_outputs(&p, &r, dir.path()).unwrap();
    (
        mean(&right) - mean(&left),
        names,
        summary.energy.get("E_right").unwrap(),
    )
}

#[test]
fn a_balanced_pull_stretches_the_cell_with_every_method() {
    for method in [
        vec!["method.name=lbfgs"],
        vec!["method.name=fire", "stop.max_steps=20000"],
        vec![
            "method.name=verlet",
            "method.dt=2e-3",
            "method.damping=2.0",
            "stop.max_steps=4000",
        ],
    ] {
        let (free, _, _) = stretch(&method, 0.0);
        let (pulled, names, e_right) = stretch(&method, 2e-12);
        assert_eq!(names[5..], ["E_left", "E_right"], "{method:?}");
        assert!(
            e_right < 0.0,
            "{method:?}: a pull that did work has negative energy"
        );
        assert!(
            pulled > 1.02 * free,
            "{method:?}: {pulled:e} m against {free:e} m unloaded"
        );
    }
}
