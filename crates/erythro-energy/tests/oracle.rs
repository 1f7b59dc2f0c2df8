//! Reproduces the independent oracle's per-term energies and forces
//! (`../shared/reference/oracle`, see its README).

mod common;

use erythro_energy::{Model, Moduli, Parallelism, Status};
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::path::Path;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn forces(path: &Path) -> Vec<Vector3<f64>> {
    common::read_rows(path)
        .iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect()
}

/// Checks one case; returns (worst relative energy error, worst force error / max |F|) per term.
fn check_case(case: &Path, state: &str, parallelism: Parallelism) -> Vec<(String, f64, f64)> {
    let sphere = common::oracle_sphere(case);
    let x: Vec<Point3<f64>> = if state == "sphere" {
        let ply = common::read_ply_vertices(&case.join("sphere.ply"));
        assert_eq!(ply, sphere.positions(), "sphere.ply equals nodes.txt");
        ply
    } else {
        common::read_ply_vertices(&case.join(format!("{state}.ply")))
    };
    let j = json(&case.join(format!("{state}.json")));
    let p = &j["params"];
    let moduli = Moduli {
        k_s: p["K_S"].as_f64().unwrap(),
        k_b: p["K_B"].as_f64().unwrap(),
        k_area: p["K_A"].as_f64().unwrap(),
        k_local: p["K_a"].as_f64().unwrap(),
        k_v: p["K_V"].as_f64().unwrap(),
        v0: p["V0"].as_f64().unwrap(),
    };
    assert_eq!(moduli, Moduli::paper());
    let model = Model::new(&sphere, moduli)
        .unwrap()
        .with_parallelism(parallelism);
    assert!(
        (model.reference().area() - j["A0"].as_f64().unwrap()).abs()
            <= 1e-12 * model.reference().area()
    );
    let mut ws = model.workspace();
    let mut grad = vec![Vector3::zeros(); x.len()];
    let ev = model.energy_and_gradient_into(&x, &mut grad, &mut ws);
    assert_eq!(ev.status, Status::Ok);
    let total_ref = forces(&case.join(format!("{state}_forces.txt")));
    let f_max = total_ref.iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!((f_max - j["max_abs_force"].as_f64().unwrap()).abs() <= 1e-12 * f_max);
    let e_total = j["E_total"].as_f64().unwrap();
    assert!((ev.energies.total() - e_total).abs() <= 1e-10 * e_total);
    let worst_total = grad
        .iter()
        .zip(&total_ref)
        .map(|(g, f)| (-g - f).norm())
        .fold(0.0, f64::max);
    assert!(
        worst_total <= 1e-9 * f_max,
        "{state}: total force error {worst_total:e} N vs max {f_max:e} N"
    );
    assert!((ws.last_area() - j["A"].as_f64().unwrap()).abs() <= 1e-12 * ws.last_area());
    assert!((ws.last_volume() - j["V"].as_f64().unwrap()).abs() <= 1e-12 * ws.last_volume());

    let mut out = vec![(
        "total".to_string(),
        (ev.energies.total() - e_total).abs() / e_total,
        worst_total / f_max,
    )];
    for ((name, e), term) in ev.energies.named().into_iter().zip(model.terms()) {
        assert_eq!(term.name(), name);
        let e_ref = j["energies"][name].as_f64().unwrap();
        let f_ref = forces(&case.join(format!("{state}_forces_{name}.txt")));
        let term_f_max = f_ref.iter().map(|f| f.norm()).fold(0.0, f64::max);
        // Round-off terms (on the sphere E_S, E_A, E_a and their forces are ~1e-28 N):
        // absolute tolerances scaled by the largest total force.
        let round_off = term_f_max < 1e-9 * f_max;
        let (e_err, e_ok) = if round_off {
            // A force of size eps * f_max over a length of ~1e-6 m gives an energy of this order.
            let scale = f_max * 1e-6;
            ((e - e_ref).abs() / scale, (e - e_ref).abs() <= 1e-9 * scale)
        } else {
            (
                (e - e_ref).abs() / e_ref.abs(),
                (e - e_ref).abs() <= 1e-10 * e_ref.abs(),
            )
        };
        assert!(e_ok, "{state} {name}: energy {e:e} J vs oracle {e_ref:e} J");
        let (te, ts) = term.energy(&x, &mut ws);
        assert_eq!(ts, Status::Ok);
        assert!(
            (te - e).abs() <= 1e-12 * e.abs().max(1e-30),
            "{name} alone {te:e} vs fused {e:e}"
        );
        grad.fill(Vector3::zeros());
        term.accumulate_gradient(&x, &mut grad, &mut ws);
        let worst = grad
            .iter()
            .zip(&f_ref)
            .map(|(g, f)| (-g - f).norm())
            .fold(0.0, f64::max);
        let denom = if round_off { f_max } else { term_f_max };
        assert!(
            worst <= 1e-9 * denom,
            "{state} {name}: force error {worst:e} N vs max {denom:e} N"
        );
        out.push((name.to_string(), e_err, worst / denom));
    }
    out
}

#[test]
fn oracle_energies_and_forces_match() {
    let Some(dir) = common::oracle_dir() else {
        eprintln!("skipping: ../shared/reference/oracle is absent");
        return;
    };
    for mesh in ["fib774", "ico642"] {
        for state in ["sphere", "perturbed"] {
            for par in [Parallelism::Serial, Parallelism::Parallel] {
                let rows = check_case(&dir.join(mesh), state, par);
                if par == Parallelism::Serial {
                    for (name, e, f) in rows {
                        println!("{mesh} {state} {name}: energy err {e:.2e}, force err {f:.2e}");
                    }
                }
            }
        }
    }
}
