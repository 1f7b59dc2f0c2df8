//! Parity of the twins: the fused kernel against the reference terms, for every term alone
//! and for the total, on every instruction set this CPU has, serial and parallel.

mod common;

use common::{R, icosphere, max_diff, max_norm, open_cap, perturbed};
use erythro_energy::{
    Backend, ExternalLoad, Helfrich, Isa, Load, Model, Moduli, Parallelism, Status,
};
use erythro_mesh::TriMesh;
use erythro_mesh::generate::uniform_sphere;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Relative tolerance of the parity of energies, and of gradients against the largest.
const TOL: f64 = 1e-11;

/// Per-term energies (J), status and gradient (J/m) of one evaluation.
type Outcome = (Vec<f64>, Status, Vec<Vector3<f64>>);

fn evaluate(model: &Model, x: &[Point3<f64>]) -> Outcome {
    let mut ws = model.workspace();
    let mut g = vec![Vector3::new(1.0, -2.0, 3.0); x.len()];
    let ev = model.energy_and_gradient_into(x, &mut g, &mut ws);
    let only = model.energy(x, &mut ws);
    assert_eq!(only.status, ev.status);
    if ev.status.is_ok() {
        let (a, b) = (only.energies.total(), ev.energies.total());
        assert!(
            (a - b).abs() <= 1e-13 * b.abs(),
            "energy alone {a:e}, with gradient {b:e}"
        );
    }
    (ev.energies.as_slice().to_vec(), ev.status, g)
}

/// The meshes of the parity tests: geodesic spheres of 162, 642 and 2,562 nodes, a
/// 777-node sphere (its last strip and face blocks hold ghost lanes) and an open cap
/// (boundary edges with one face each), each node moved by up to 10 % of the mean edge
/// length per coordinate from its seed: dihedral angles well away from a fold, where
/// n1.n2 = -1 + 1e-2 would cost the fused kernel's 1/(1 + c) two digits to cancellation.
fn meshes() -> Vec<(String, TriMesh, Vec<Point3<f64>>)> {
    let mut v: Vec<(String, TriMesh)> = (2..=4)
        .map(|n| {
            let m = icosphere(n, R);
            (format!("{} nodes", m.n_vertices()), m)
        })
        .collect();
    v.push(("777 nodes".into(), uniform_sphere(777, R).unwrap()));
    v.push(("open cap".into(), open_cap(&icosphere(2, R))));
    v.into_iter()
        .enumerate()
        .map(|(i, (name, m))| {
            let edge = m.edge_lengths().iter().sum::<f64>() / m.topology().n_edges() as f64;
            let x = perturbed(&m, 0.1 * edge, 17 + i as u64);
            (name, m, x)
        })
        .collect()
}

/// The fused path (on each instruction set, serial and parallel) against the reference
/// path of the model that `make` builds on each mesh.
fn check_parity(label: &str, make: fn(&TriMesh) -> Model) {
    for (mesh_name, mesh, x) in meshes() {
        let model = make(&mesh);
        let reference = model.clone().with_backend(Backend::Reference).unwrap();
        assert!(!reference.uses_fused());
        let (er, sr, gr) = evaluate(&reference, &x);
        assert_eq!(sr, Status::Ok, "{label} on {mesh_name}: reference");
        let scale = max_norm(&gr);
        assert!(scale > 0.0, "{label} on {mesh_name}: no force");
        for isa in Isa::available() {
            for par in [Parallelism::Serial, Parallelism::Parallel] {
                let fused = model
                    .clone()
                    .with_backend(Backend::Auto)
                    .and_then(|m| m.with_isa(isa))
                    .unwrap()
                    .with_parallelism(par);
                let case = format!("{label} on {mesh_name}, {} {par:?}", isa.name());
                let (ef, sf, gf) = evaluate(&fused, &x);
                assert_eq!(sf, Status::Ok, "{case}");
                for ((name, a), b) in model.term_names().zip(&er).zip(&ef) {
                    assert!(
                        (a - b).abs() <= TOL * a.abs(),
                        "{case}, {name}: reference {a:e}, fused {b:e}"
                    );
                }
                let err = max_diff(&gr, &gf);
                assert!(
                    err <= TOL * scale,
                    "{case}: gradients differ by {err:e} of {scale:e}"
                );
            }
        }
    }
}

/// The paper's model with only the term `i` (in the order S, B, A, a, V) on.
fn paper_alone(i: usize) -> impl Fn(&TriMesh) -> Model {
    move |mesh| Model::new(mesh, Moduli::paper().each_term_alone()[i]).unwrap()
}

/// One parity test per term and for the total: the name of the test and a function that
/// builds the model on a mesh.
macro_rules! parity_tests {
    ($($test:ident => $make:expr),* $(,)?) => {$(
        #[test]
        fn $test() {
            check_parity(stringify!($test), $make);
        }
    )*};
}

parity_tests! {
    parity_stretching => |m| paper_alone(0)(m),
    parity_bending => |m| paper_alone(1)(m),
    parity_global_area => |m| paper_alone(2)(m),
    parity_local_area => |m| paper_alone(3)(m),
    parity_volume => |m| paper_alone(4)(m),
    parity_total => |m| Model::new(m, Moduli::paper()).unwrap(),
    parity_helfrich => |m| Model::new(m, Moduli::paper())
        .and_then(|p| p.with_term(Helfrich::new(m, 2e-19, 1.0 / R)?))
        .unwrap(),
    parity_external_load => |m| {
        let load = Load::Trap { k: 1e-6, p: Point3::origin() };
        Model::new(m, Moduli::paper())
            .and_then(|p| p.with_term(ExternalLoad::new("E_trap", vec![0, 3], m.n_vertices(), load)?))
            .unwrap()
    },
}

/// Every instruction set and the reference terms report the same failure at the same
/// place: a face collapsed onto a line, a NaN coordinate, a hinge folded flat.
#[test]
fn every_path_reports_the_same_failures() {
    let mesh = uniform_sphere(101, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    let [a, b, c] = mesh.faces()[37];
    let mut flat = mesh.positions().to_vec();
    flat[c as usize] = flat[a as usize] + (flat[b as usize] - flat[a as usize]) * 0.5;
    let mut nan = mesh.positions().to_vec();
    nan[5].x = f64::NAN;
    let hinge = mesh.topology().hinges()[12];
    let mut folded = mesh.positions().to_vec();
    folded[hinge.l as usize] = folded[hinge.k as usize];
    let reference = model.clone().with_backend(Backend::Reference).unwrap();
    for x in [flat, nan, folded] {
        let (_, sa, _) = evaluate(&reference, &x);
        assert!(!sa.is_ok(), "{sa:?}");
        for isa in Isa::available() {
            let (_, sb, _) = evaluate(&model.clone().with_isa(isa).unwrap(), &x);
            match (sa, sb) {
                (
                    Status::FoldedHinge { hinge: h, cos: c },
                    Status::FoldedHinge { hinge: k, cos: d },
                ) => assert!(
                    h == k && (c - d).abs() <= 1e-12,
                    "{}: {sa:?} vs {sb:?}",
                    isa.name()
                ),
                _ => assert_eq!(sa, sb, "{}", isa.name()),
            }
        }
    }
}

/// The choice of path is a value: two models on different instruction sets and backends
/// evaluate side by side in one process, each on its own.
#[test]
fn backends_and_instruction_sets_are_values_not_global_state() {
    let mesh = icosphere(2, R);
    let x = perturbed(&mesh, 0.03 * R, 3);
    let fast = Model::new(&mesh, Moduli::paper()).unwrap();
    let portable = fast.clone().with_isa(Isa::Portable).unwrap();
    let reference = fast.clone().with_backend(Backend::Reference).unwrap();
    assert_eq!(portable.isa(), Isa::Portable);
    assert_eq!(fast.isa(), Isa::available()[0]);
    let (e1, _, _) = evaluate(&portable, &x);
    let (e2, _, _) = evaluate(&fast, &x);
    let (e3, _, _) = evaluate(&reference, &x);
    assert_eq!(
        fast.isa(),
        Isa::available()[0],
        "unchanged by another model"
    );
    for ((a, b), c) in e1.iter().zip(&e2).zip(&e3) {
        assert!((a - b).abs() <= TOL * a.abs() && (a - c).abs() <= TOL * a.abs());
    }
}

/// A CPU without an instruction set refuses it with a message naming those it has; the
/// fused backend refuses a term it has no twin for.
#[test]
fn impossible_choices_are_clear_errors() {
    let mesh = icosphere(1, R);
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    for isa in [Isa::Avx512, Isa::Avx2] {
        if !Isa::available().contains(&isa) {
            let err = model.clone().with_isa(isa).unwrap_err().to_string();
            assert!(
                err.contains(isa.name()) && err.contains("portable"),
                "{err}"
            );
        }
    }
    #[derive(Debug)]
    struct Zero;
    impl erythro_energy::Energy for Zero {
        fn name(&self) -> &str {
            "zero"
        }
        fn evaluate(
            &self,
            _: &[Point3<f64>],
            _: Option<&mut [Vector3<f64>]>,
            _: &mut erythro_energy::Workspace,
        ) -> (f64, Status) {
            (0.0, Status::Ok)
        }
    }
    let err = model
        .clone()
        .with_term(Zero)
        .and_then(|m| m.with_backend(Backend::Fused))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("\"zero\"") && err.contains("no fused"),
        "{err}"
    );
    let err = model.with_term(Zero).unwrap().with_term(Zero).unwrap_err();
    assert!(
        err.to_string().contains("already has a term named"),
        "{err}"
    );
}
