//! The AVX2 passes of the kernel against the baseline-ISA passes: the same energies,
//! gradients and status to round-off, on meshes whose face and edge counts are not
//! multiples of the block size, term by term, serial and parallel.
//!
//! Its own test binary, because `force_baseline` switches the whole process.

mod common;

use common::{R, icosphere, open_cap, perturbed};
use erythro_energy::{Model, Moduli, Parallelism, Status, force_baseline};
use erythro_mesh::generate::uniform_sphere;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Per-term energies (J), status and gradient (J/m) of one evaluation.
type Outcome = (Vec<(&'static str, f64)>, Status, Vec<Vector3<f64>>);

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
    (ev.energies.named().to_vec(), ev.status, g)
}

#[test]
fn avx2_and_baseline_passes_agree() {
    // 775 nodes: 1546 faces and 2319 edges, so the last blocks hold ghosts; and an open cap,
    // whose boundary edges have one face each.
    for mesh in [uniform_sphere(775, R).unwrap(), open_cap(&icosphere(2, R))] {
        agree_on(&mesh);
    }
}

fn agree_on(mesh: &erythro_mesh::TriMesh) {
    let x = perturbed(mesh, 0.03 * R, 7);
    let paper = Moduli::paper();
    let alone = |f: fn(&mut Moduli)| {
        let mut m = Moduli {
            k_s: 0.0,
            k_b: 0.0,
            k_area: 0.0,
            k_local: 0.0,
            k_v: 0.0,
            ..paper
        };
        f(&mut m);
        m
    };
    let cases = [
        ("all", paper),
        ("E_S", alone(|m| m.k_s = Moduli::paper().k_s)),
        ("E_B", alone(|m| m.k_b = Moduli::paper().k_b)),
        ("E_A", alone(|m| m.k_area = Moduli::paper().k_area)),
        ("E_a", alone(|m| m.k_local = Moduli::paper().k_local)),
        ("E_V", alone(|m| m.k_v = Moduli::paper().k_v)),
    ];
    for (name, moduli) in cases {
        for par in [Parallelism::Serial, Parallelism::Parallel] {
            let model = Model::new(mesh, moduli).unwrap().with_parallelism(par);
            force_baseline(true);
            let (ea, sa, ga) = evaluate(&model, &x);
            force_baseline(false);
            let (eb, sb, gb) = evaluate(&model, &x);
            assert_eq!(sa, Status::Ok, "{name} {par:?}");
            assert_eq!(sa, sb, "{name} {par:?}");
            for ((term, a), (_, b)) in ea.iter().zip(&eb) {
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs(),
                    "{name} {par:?} {term}: {a:e} vs {b:e}"
                );
            }
            let scale = ga.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!(scale > 0.0, "{name}");
            let err = ga
                .iter()
                .zip(&gb)
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max);
            assert!(
                err <= 1e-12 * scale,
                "{name} {par:?}: gradients differ by {err:e} of {scale:e}"
            );
        }
    }
}

#[test]
fn both_paths_report_the_same_failures() {
    let mesh = uniform_sphere(101, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    // A face collapsed onto a line, and a NaN coordinate.
    let [a, b, c] = mesh.faces()[37];
    let mut flat = mesh.positions().to_vec();
    flat[c as usize] = flat[a as usize] + (flat[b as usize] - flat[a as usize]) * 0.5;
    let mut nan = mesh.positions().to_vec();
    nan[5].x = f64::NAN;
    for x in [flat, nan] {
        force_baseline(true);
        let (_, sa, _) = evaluate(&model, &x);
        force_baseline(false);
        let (_, sb, _) = evaluate(&model, &x);
        assert!(!sa.is_ok(), "{sa:?}");
        assert_eq!(sa, sb);
    }
}
