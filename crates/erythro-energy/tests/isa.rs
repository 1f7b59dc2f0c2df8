//! The kernel compiled for each instruction set this CPU has (AVX-512, AVX2) against the
//! portable build: the same energies, gradients and status to round-off, on meshes whose
//! face and vertex counts are not multiples of the block size, term by term, serial and
//! parallel.
//!
//! Its own test binary, because `force_baseline` and `force_avx2` switch the whole process.

mod common;

use common::{R, icosphere, max_diff, max_norm, open_cap, perturbed};
use erythro_energy::{Model, Moduli, Parallelism, Status, active_isa, force_avx2, force_baseline};
use erythro_mesh::generate::uniform_sphere;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// Per-term energies (J), status and gradient (J/m) of one evaluation.
type Outcome = (Vec<(&'static str, f64)>, Status, Vec<Vector3<f64>>);

/// The vector builds to compare with the portable one: the best the CPU has, and at most
/// AVX2 (on a CPU without them, these run the portable code and the test is trivial).
const VECTOR: [fn(); 2] = [|| force_baseline(false), || force_avx2(true)];

/// `evaluate` with the instruction sets that `select` allows, and the one that ran.
fn under(select: fn(), model: &Model, x: &[Point3<f64>]) -> (&'static str, Outcome) {
    select();
    let isa = active_isa();
    let outcome = evaluate(model, x);
    force_baseline(false);
    (isa, outcome)
}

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
fn vector_and_baseline_passes_agree() {
    // 777 nodes: 1550 faces, so the last strip and face blocks hold ghosts; and an open cap,
    // whose boundary edges have one face each.
    for mesh in [uniform_sphere(777, R).unwrap(), open_cap(&icosphere(2, R))] {
        agree_on(&mesh);
    }
}

fn agree_on(mesh: &erythro_mesh::TriMesh) {
    let x = perturbed(mesh, 0.03 * R, 7);
    let paper = Moduli::paper();
    let [s, b, a, l, v] = paper.each_term_alone();
    let cases = [
        ("all", paper),
        ("E_S", s),
        ("E_B", b),
        ("E_A", a),
        ("E_a", l),
        ("E_V", v),
    ];
    for (name, moduli) in cases {
        for par in [Parallelism::Serial, Parallelism::Parallel] {
            let model = Model::new(mesh, moduli).unwrap().with_parallelism(par);
            let (base, (ea, sa, ga)) = under(|| force_baseline(true), &model, &x);
            assert_eq!(base, "baseline");
            assert_eq!(sa, Status::Ok, "{name} {par:?}");
            for select in VECTOR {
                let (isa, (eb, sb, gb)) = under(select, &model, &x);
                let name = format!("{name} {isa}");
                assert_eq!(sa, sb, "{name} {par:?}");
                for ((term, a), (_, b)) in ea.iter().zip(&eb) {
                    assert!(
                        (a - b).abs() <= 1e-12 * a.abs(),
                        "{name} {par:?} {term}: {a:e} vs {b:e}"
                    );
                }
                let scale = max_norm(&ga);
                assert!(scale > 0.0, "{name}");
                let err = max_diff(&ga, &gb);
                assert!(
                    err <= 1e-12 * scale,
                    "{name} {par:?}: gradients differ by {err:e} of {scale:e}"
                );
            }
        }
    }
}

#[test]
fn every_build_reports_the_same_failures() {
    let mesh = uniform_sphere(101, R).unwrap();
    let model = Model::new(&mesh, Moduli::paper()).unwrap();
    // A face collapsed onto a line, and a NaN coordinate.
    let [a, b, c] = mesh.faces()[37];
    let mut flat = mesh.positions().to_vec();
    flat[c as usize] = flat[a as usize] + (flat[b as usize] - flat[a as usize]) * 0.5;
    let mut nan = mesh.positions().to_vec();
    nan[5].x = f64::NAN;
    // The two tips of a hinge moved onto each other fold it flat.
    let hinge = mesh.topology().hinges()[12];
    let mut folded = mesh.positions().to_vec();
    folded[hinge.l as usize] = folded[hinge.k as usize];
    for x in [flat, nan, folded] {
        let (_, (_, sa, _)) = under(|| force_baseline(true), &model, &x);
        assert!(!sa.is_ok(), "{sa:?}");
        for select in VECTOR {
            let (isa, (_, sb, _)) = under(select, &model, &x);
            // The same failure at the same place; a fold's cosine to round-off.
            match (sa, sb) {
                (
                    Status::FoldedHinge { hinge: h, cos: c },
                    Status::FoldedHinge { hinge: k, cos: d },
                ) => assert!(h == k && (c - d).abs() <= 1e-12, "{isa}: {sa:?} vs {sb:?}"),
                _ => assert_eq!(sa, sb, "{isa}"),
            }
        }
    }
}
