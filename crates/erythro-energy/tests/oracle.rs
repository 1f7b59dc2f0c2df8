//! Reproduces the independent oracle's per-term energies and forces from its golden copy
//! (`tests/data/oracle`, see its README), on the fused and the reference backend; with
//! `../shared/reference/oracle` beside the checkout, also every node's force.
//!
//! The golden copy holds the energies, the positions, the forces of a subset of nodes and
//! checksums of the full force arrays. The checksums are compared at the tolerance that
//! the per-node force tolerance implies for them, so they are necessary conditions of the
//! full comparison that needs `../shared`.

mod common;

use erythro_energy::{Backend, Model, Moduli, Parallelism, Status};
use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use serde_json::Value;
use std::path::Path;

const MESHES: [&str; 2] = ["fib774", "ico642"];
const STATES: [&str; 2] = ["sphere", "perturbed"];
/// The paper's terms in the model's order; the golden arrays are "total" then these.
const TERMS: [&str; 5] = ["E_S", "E_B", "E_A", "E_a", "E_V"];

/// Relative tolerance of the energies.
const ENERGY_TOL: f64 = 1e-10;
/// Tolerance of each node's force, relative to the largest |F| of the array (or of the
/// total force for the round-off terms).
const FORCE_TOL: f64 = 1e-9;
/// Relative tolerance of A0, A, V and the recorded max |F|.
const GEOMETRY_TOL: f64 = 1e-12;

/// One line of `<state>_checksums.txt`: exact sums over the full force array.
#[derive(Debug)]
struct Checksum {
    n: usize,
    /// Sum of |F_i| (N).
    sum_abs: f64,
    /// Largest |F_i| (N).
    max_abs: f64,
    /// Sum of F_i (N).
    sum: Vector3<f64>,
    /// Sum of F_i . x_i (J).
    virial: f64,
}

/// The golden data of one mesh in one state.
struct Golden {
    /// "sphere" or "perturbed".
    state: String,
    /// The sphere: topology and reference state.
    sphere: TriMesh,
    /// The positions of the state (m).
    x: Vec<Point3<f64>>,
    json: Value,
    /// Node index and its forces (N), "total" then [`TERMS`].
    subset: Vec<(usize, Vec<Vector3<f64>>)>,
    /// "total" then [`TERMS`].
    checksums: Vec<Checksum>,
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Rows of words after the `#` lines.
fn words(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| l.split_whitespace().map(str::to_owned).collect())
        .collect()
}

fn num(w: &str) -> f64 {
    w.parse()
        .unwrap_or_else(|_| panic!("{w:?} is not a number"))
}

impl Golden {
    fn read(dir: &Path, state: &str) -> Self {
        let sphere = common::oracle_sphere(dir);
        let x = if state == "sphere" {
            sphere.positions().to_vec()
        } else {
            erythro_testkit::read_points(dir.join(format!("{state}_nodes.txt")))
                .unwrap_or_else(|e| panic!("{e}"))
        };
        assert_eq!(x.len(), sphere.n_vertices());
        let subset_path = dir.join(format!("{state}_forces_subset.txt"));
        let subset: Vec<(usize, Vec<Vector3<f64>>)> = words(&subset_path)
            .iter()
            .map(|r| {
                assert_eq!(
                    r.len(),
                    1 + 3 * (1 + TERMS.len()),
                    "{}",
                    subset_path.display()
                );
                let f = r[1..]
                    .chunks(3)
                    .map(|c| Vector3::new(num(&c[0]), num(&c[1]), num(&c[2])))
                    .collect();
                (r[0].parse().unwrap(), f)
            })
            .collect();
        assert!(
            subset.len() >= 20,
            "{}: a subset of 20 nodes or more",
            subset_path.display()
        );
        let sums_path = dir.join(format!("{state}_checksums.txt"));
        let rows = words(&sums_path);
        let names: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
        assert_eq!(names[0], "total", "{}", sums_path.display());
        assert_eq!(names[1..], TERMS, "{}", sums_path.display());
        let checksums = rows
            .iter()
            .map(|r| Checksum {
                n: r[1].parse().unwrap(),
                sum_abs: num(&r[2]),
                max_abs: num(&r[3]),
                sum: Vector3::new(num(&r[5]), num(&r[6]), num(&r[7])),
                virial: num(&r[8]),
            })
            .collect();
        Self {
            state: state.to_owned(),
            sphere,
            x,
            json: json(&dir.join(format!("{state}.json"))),
            subset,
            checksums,
        }
    }
}

/// The worst |F_i - F_ref_i| (N) over the golden subset, array `k` ("total" is 0).
fn subset_error(forces: &[Vector3<f64>], golden: &Golden, k: usize) -> f64 {
    golden
        .subset
        .iter()
        .map(|(i, f)| (forces[*i] - f[k]).norm())
        .fold(0.0, f64::max)
}

/// Checks the sums of `forces` (N) at positions `x` against the golden ones, given a
/// per-node tolerance `tol` (N): n tol for the sums, tol for the maximum, tol sum |x_i| for
/// the virial, which per-node errors within `tol` guarantee.
fn check_sums(
    label: &str,
    forces: &[Vector3<f64>],
    x: &[Point3<f64>],
    golden: &Checksum,
    tol: f64,
) {
    assert_eq!(forces.len(), golden.n, "{label}: node count");
    let n = forces.len() as f64;
    let sum_abs: f64 = forces.iter().map(|f| f.norm()).sum();
    let max_abs = forces.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let sum: Vector3<f64> = forces.iter().sum();
    let virial: f64 = forces.iter().zip(x).map(|(f, p)| f.dot(&p.coords)).sum();
    let x_abs: f64 = x.iter().map(|p| p.coords.norm()).sum();
    let checks = [
        ("sum |F|", sum_abs, golden.sum_abs, n * tol),
        ("max |F|", max_abs, golden.max_abs, tol),
        ("sum Fx", sum.x, golden.sum.x, n * tol),
        ("sum Fy", sum.y, golden.sum.y, n * tol),
        ("sum Fz", sum.z, golden.sum.z, n * tol),
        ("sum F.x", virial, golden.virial, tol * x_abs),
    ];
    for (what, got, want, within) in checks {
        assert!(
            (got - want).abs() <= within,
            "{label}: {what} {got:e} vs oracle {want:e} (tolerance {within:e})"
        );
    }
}

/// The forces of a full oracle array in `../shared` (N).
fn full_forces(path: &Path) -> Vec<Vector3<f64>> {
    common::read_rows(path)
        .iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect()
}

/// Checks one mesh in one state on one backend; `full` is the mesh's folder in `../shared`
/// when present. Returns (name, energy error, subset force error, full force error) per
/// array, errors relative to their tolerance's scale.
fn check_case(
    label: &str,
    golden: &Golden,
    backend: Backend,
    parallelism: Parallelism,
    full: Option<&Path>,
) -> Vec<(String, f64, f64, Option<f64>)> {
    let (j, x) = (&golden.json, &golden.x[..]);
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
    let model = Model::new(&golden.sphere, moduli)
        .unwrap()
        .with_backend(backend)
        .unwrap()
        .with_parallelism(parallelism);
    assert_eq!(model.term_names().collect::<Vec<_>>(), TERMS);
    let a0 = model.reference().area();
    assert!(
        (a0 - j["A0"].as_f64().unwrap()).abs() <= GEOMETRY_TOL * a0,
        "{label}: A0"
    );

    let mut ws = model.workspace();
    let mut grad = vec![Vector3::zeros(); x.len()];
    let ev = model.energy_and_gradient_into(x, &mut grad, &mut ws);
    assert_eq!(ev.status, Status::Ok, "{label}");
    let e_total = j["E_total"].as_f64().unwrap();
    let total_err = (ev.energies.total() - e_total).abs() / e_total;
    assert!(
        total_err <= ENERGY_TOL,
        "{label}: E_total {:e} J vs oracle {e_total:e} J",
        ev.energies.total()
    );
    // A and V: the kernel's, when it ran, and the mesh's.
    let (a, v) = (j["A"].as_f64().unwrap(), j["V"].as_f64().unwrap());
    let moved = golden.sphere.with_positions(x.to_vec()).unwrap();
    let mut areas = vec![("mesh", moved.area(), moved.volume())];
    if model.uses_fused() {
        areas.push(("kernel", ws.last_area(), ws.last_volume()));
    }
    for (whose, area, volume) in areas {
        assert!(
            (area - a).abs() <= GEOMETRY_TOL * a,
            "{label}: {whose} A {area:e} vs {a:e}"
        );
        assert!(
            (volume - v).abs() <= GEOMETRY_TOL * v,
            "{label}: {whose} V {volume:e} vs {v:e}"
        );
    }

    let f_max = golden.checksums[0].max_abs;
    let recorded = j["max_abs_force"].as_f64().unwrap();
    assert!(
        (f_max - recorded).abs() <= GEOMETRY_TOL * f_max,
        "{label}: max |F|"
    );
    let (worst, worst_full) =
        check_forces(&format!("{label} total"), &grad, golden, 0, f_max, full);
    let mut out = vec![("total".to_owned(), total_err, worst, worst_full)];

    let named: Vec<(&str, f64)> = model.named(&ev.energies).collect();
    let alone = moduli.each_term_alone();
    for (k, (name, e)) in named.into_iter().enumerate() {
        let label = format!("{label} {name}");
        let e_ref = j["energies"][name].as_f64().unwrap();
        let sums = &golden.checksums[k + 1];
        // Round-off terms (on the sphere E_S, E_A, E_a and their forces are ~1e-28 N):
        // absolute tolerances scaled by the largest total force.
        let round_off = sums.max_abs < 1e-9 * f_max;
        // A force of size eps * f_max over a length of ~1e-6 m gives an energy of this order.
        let scale = f_max * 1e-6;
        let (e_err, e_ok) = if round_off {
            ((e - e_ref).abs() / scale, (e - e_ref).abs() <= 1e-9 * scale)
        } else {
            (
                (e - e_ref).abs() / e_ref.abs(),
                (e - e_ref).abs() <= ENERGY_TOL * e_ref.abs(),
            )
        };
        assert!(e_ok, "{label}: energy {e:e} J vs oracle {e_ref:e} J");
        // Round-off terms differ between the kernel and the reference at their own size.
        let parity = 1e-12 * if round_off { scale } else { e.abs() };
        let denom = if round_off { f_max } else { sums.max_abs };

        // The term's force on this backend: a model of that term alone.
        let single = Model::new(&golden.sphere, alone[k])
            .unwrap()
            .with_backend(backend)
            .unwrap()
            .with_parallelism(parallelism);
        assert_eq!(single.term_names().collect::<Vec<_>>(), [name]);
        let ev = single.energy_and_gradient_into(x, &mut grad, &mut single.workspace());
        assert_eq!(ev.status, Status::Ok, "{label}");
        let es = ev.energies.total();
        assert!(
            (es - e).abs() <= parity,
            "{label}: alone {es:e} J vs in the model {e:e} J"
        );
        let (worst, worst_full) = check_forces(&label, &grad, golden, k + 1, denom, full);

        // The term by its reference implementation, which adds to the buffer.
        grad.fill(Vector3::zeros());
        let term = model.term(name).unwrap();
        let (te, ts) = term.energy_and_accumulate_gradient(x, &mut grad, &mut ws);
        assert_eq!(ts, Status::Ok, "{label}");
        assert!(
            (te - e).abs() <= parity,
            "{label}: reference {te:e} J vs in the model {e:e} J"
        );
        check_forces(
            &format!("{label} reference"),
            &grad,
            golden,
            k + 1,
            denom,
            full,
        );
        out.push((name.to_owned(), e_err, worst, worst_full));
    }
    out
}

/// Checks the forces -`grad` of array `k` ("total" is 0) against the golden subset and
/// checksums and, when `full` is given, every node in `../shared`, each node within
/// [`FORCE_TOL`] `denom` (N). Returns the worst error / `denom` on the subset and on all
/// nodes.
fn check_forces(
    label: &str,
    grad: &[Vector3<f64>],
    golden: &Golden,
    k: usize,
    denom: f64,
    full: Option<&Path>,
) -> (f64, Option<f64>) {
    let forces: Vec<Vector3<f64>> = grad.iter().map(|g| -g).collect();
    let tol = FORCE_TOL * denom;
    let worst = subset_error(&forces, golden, k);
    assert!(
        worst <= tol,
        "{label}: force error {worst:e} N vs max {denom:e} N"
    );
    check_sums(label, &forces, &golden.x, &golden.checksums[k], tol);
    let worst_full = full.map(|dir| {
        let suffix = match k {
            0 => String::new(),
            _ => format!("_{}", TERMS[k - 1]),
        };
        let state = &golden.state;
        let reference = full_forces(&dir.join(format!("{state}_forces{suffix}.txt")));
        let worst = common::max_diff(&forces, &reference);
        assert!(
            worst <= tol,
            "{label}: force error {worst:e} N (all nodes) vs max {denom:e} N"
        );
        worst / denom
    });
    (worst / denom, worst_full)
}

/// The golden copy is the oracle in `../shared`, number for number.
fn assert_golden_is_current(golden: &Golden, full: &Path, state: &str) {
    let ply = common::read_ply_vertices(&full.join(format!("{state}.ply")));
    assert_eq!(ply, golden.x, "{}: {state} positions", full.display());
    assert_eq!(
        json(&full.join(format!("{state}.json"))),
        golden.json,
        "{}: {state}.json",
        full.display()
    );
    let shared = common::oracle_sphere(full);
    assert_eq!(shared.positions(), golden.sphere.positions());
    assert_eq!(shared.faces(), golden.sphere.faces());
}

#[test]
fn oracle_energies_and_forces_match_on_every_backend() {
    let shared = common::oracle_dir();
    if shared.is_none() {
        eprintln!("../shared/reference/oracle absent: golden subset and checksums only");
    }
    let runs = [
        (Backend::Auto, Parallelism::Serial),
        (Backend::Auto, Parallelism::Parallel),
        (Backend::Reference, Parallelism::Serial),
    ];
    for mesh in MESHES {
        let Some(dir) = erythro_testkit::require_data(common::golden_dir().join(mesh)) else {
            return;
        };
        let full = shared.as_ref().map(|d| d.join(mesh));
        for state in STATES {
            let golden = Golden::read(&dir, state);
            if let Some(full) = &full {
                assert_golden_is_current(&golden, full, state);
            }
            for (backend, par) in runs {
                let label = format!("{mesh} {state} {} {par:?}", backend.name());
                let rows = check_case(&label, &golden, backend, par, full.as_deref());
                if par == Parallelism::Serial {
                    for (name, e, f, full) in rows {
                        let full = full.map_or("-".to_owned(), |f| format!("{f:.2e}"));
                        println!(
                            "{label} {name}: energy err {e:.2e}, force err {f:.2e} (subset), {full} (all nodes)"
                        );
                    }
                }
            }
        }
    }
}
