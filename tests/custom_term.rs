//! A term defined outside erythro-energy (`examples/custom_term.rs`) joins the model, and the
//! minimisers, the dynamics and the `form` outputs use it unchanged, under its own name.

#[path = "../examples/custom_term.rs"]
#[allow(dead_code)]
mod example;

use erythro::energy::{Backend, Energy, Model, Moduli, Status};
use erythro::form::write_outputs;
use erythro::mesh::nalgebra::Point3;
use erythro::mesh::nalgebra::Vector3;
use example::{Traps, stretched_cell};

/// The paper scene on a 162-node sphere, with `extra` overrides.
fn overrides(extra: &[&str]) -> Vec<String> {
    let mut v = vec!["mesh.nodes=162".to_owned()];
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

/// The distance (m) between the two trapped nodes after relaxing with traps of stiffness k.
fn span(extra: &[&str], k: f64) -> (f64, f64) {
    let (prepared, [a, b], relaxed) = stretched_cell("paper", &overrides(extra), k, 1e-6).unwrap();
    let names: Vec<&str> = prepared.model.term_names().collect();
    assert_eq!(names, ["E_S", "E_B", "E_A", "E_a", "E_V", "E_trap"]);
    let x = relaxed.mesh.positions();
    let e_trap = relaxed.outcome.energy.terms.get(5);
    ((x[b as usize] - x[a as usize]).norm(), e_trap)
}

/// Every minimiser and the damped dynamics feel the traps: the trapped nodes end further
/// apart than without them (k = 0), and the trap's energy is reported.
#[test]
fn every_method_relaxes_a_model_with_a_term_of_another_crate() {
    for (method, extra) in [
        ("lbfgs", vec![]),
        ("plbfgs", vec![]),
        ("fire", vec!["stop.max_steps=20000"]),
        (
            "verlet",
            vec![
                "method.dt=2e-3",
                "method.damping=2.0",
                "stop.max_steps=4000",
            ],
        ),
    ] {
        let mut set = vec![format!("method.name={method}")];
        set.extend(extra.iter().map(|s| s.to_string()));
        let set: Vec<&str> = set.iter().map(|s| s.as_str()).collect();
        let (free, e0) = span(&set, 0.0);
        let (pulled, e1) = span(&set, 1e-6);
        assert_eq!(e0, 0.0, "{method}");
        assert!(e1 > 0.0, "{method}: no trap energy");
        assert!(
            pulled > 1.01 * free,
            "{method}: trapped nodes {pulled:e} m apart, {free:e} m without the traps"
        );
    }
}

/// The outputs of `form` carry the term under its own name: a history column, a key of
/// summary.json and a force magnitude in cell.vtu.
#[test]
fn form_outputs_report_the_term_by_its_name() {
    let (prepared, _, relaxed) = stretched_cell("paper", &overrides(&[]), 1e-6, 1e-6).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (summary, _) = write_outputs(&prepared, &relaxed, dir.path()).unwrap();
    assert!(summary.energy.get("E_trap").unwrap() > 0.0);
    let history = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
    let header = history.lines().next().unwrap();
    assert!(header.contains(",E_V,E_trap,E_total,"), "{header}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert!(json["E_trap"].as_f64().unwrap() > 0.0, "{json}");
    let total: f64 = ["E_S", "E_B", "E_A", "E_a", "E_V", "E_trap"]
        .iter()
        .map(|k| json[k].as_f64().unwrap())
        .sum();
    assert!((total - json["E_total"].as_f64().unwrap()).abs() <= 1e-12 * total);
    let vtu = std::fs::read_to_string(dir.path().join("cell.vtu")).unwrap();
    assert!(vtu.contains("force_E_trap"), "cell.vtu has no force_E_trap");
}

/// The traps' gradient agrees with central differences of their energy, and a model with them
/// gives the same numbers on every backend.
#[test]
fn the_example_term_is_a_correct_energy_on_every_backend() {
    let mesh = erythro::mesh::generate::uniform_sphere(162, 3.27e-6).unwrap();
    let traps = Traps {
        traps: vec![(3, Point3::new(1e-6, 0.0, 0.0)), (70, Point3::origin())],
        k: 1e-6,
    };
    let x = erythro_testkit::perturbed(&mesh, 0.1e-6, 5);
    let mut ws = erythro::energy::Workspace::default();
    let mut g = vec![Vector3::zeros(); x.len()];
    let (_, status) = traps.energy_and_accumulate_gradient(&x, &mut g, &mut ws);
    assert_eq!(status, Status::Ok);
    let h = 1e-12;
    for (v, c) in [(3, 0), (3, 2), (70, 1)] {
        let mut xp = x.clone();
        xp[v][c] += h;
        let ep = traps.energy(&xp, &mut ws).0;
        xp[v][c] -= 2.0 * h;
        let em = traps.energy(&xp, &mut ws).0;
        let fd = (ep - em) / (2.0 * h);
        assert!(
            (fd - g[v][c]).abs() <= 1e-6 * g[v][c].abs().max(1e-12),
            "{v} {c}"
        );
    }
    let auto = Model::new(&mesh, Moduli::paper())
        .unwrap()
        .with_term(traps)
        .unwrap();
    assert!(
        auto.uses_fused(),
        "the paper's terms stay on the fused kernel"
    );
    let reference = auto.clone().with_backend(Backend::Reference).unwrap();
    let run = |m: &Model| {
        let mut g = vec![Vector3::zeros(); x.len()];
        let ev = m.energy_and_gradient_into(&x, &mut g, &mut m.workspace());
        assert!(ev.status.is_ok());
        (ev.energies, g)
    };
    let ((ea, ga), (er, gr)) = (run(&auto), run(&reference));
    for (a, b) in ea.as_slice().iter().zip(er.as_slice()) {
        assert!((a - b).abs() <= 1e-11 * a.abs(), "{a:e} vs {b:e}");
    }
    let scale = gr.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let diff = ga
        .iter()
        .zip(&gr)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(diff <= 1e-11 * scale);
}
