//! Criterion benchmarks of the membrane energy: energy plus forces at 642 to 40,962 nodes,
//! serial and parallel, and each term alone. Bench ids carry the mesh size (nodes).
//!
//! Run with `cargo bench --bench energy`. `serial` and `parallel` take the fastest build of
//! the kernel the CPU has (AVX-512 where it has AVX-512 F and VL, else AVX2 + FMA, else
//! portable); `serial_avx2` is limited to AVX2 and `serial_portable` to the portable code.
//! The 774-node case is the oracle's Fibonacci sphere (`../shared/reference/oracle/fib774`)
//! and is skipped when that folder is absent.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use erythro::energy::{Model, Moduli, Parallelism};
use erythro::mesh::TriMesh;
use erythro::mesh::nalgebra::{Point3, Vector3};
use std::hint::black_box;
use std::path::PathBuf;

const R: f64 = 3.27e-6;

/// An icosahedron subdivided `n` times (the geodesic sphere (2^n, 0)) of radius 3.27 um.
fn icosphere(n: u32) -> TriMesh {
    erythro::mesh::generate::geodesic(1 << n, 0, 3.27e-6).expect("a valid geodesic sphere")
}

/// The oracle's 774-node sphere, if `../shared` is present.
fn fib774() -> Option<TriMesh> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/oracle/fib774");
    let rows = |name: &str| -> Option<Vec<Vec<f64>>> {
        let text = std::fs::read_to_string(dir.join(name)).ok()?;
        Some(
            text.lines()
                .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
                .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
                .collect(),
        )
    };
    let nodes = rows("nodes.txt")?;
    let faces = rows("faces.txt")?;
    TriMesh::new(
        nodes
            .iter()
            .map(|r| Point3::new(r[0], r[1], r[2]))
            .collect(),
        faces
            .iter()
            .map(|r| [r[0] as u32, r[1] as u32, r[2] as u32])
            .collect(),
    )
    .ok()
}

/// A reproducible perturbation of 2 % of R, so no term is at its minimum.
fn perturbed(mesh: &TriMesh) -> Vec<Point3<f64>> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    mesh.positions()
        .iter()
        .map(|p| p + Vector3::new(u(), u(), u()) * 0.02 * R)
        .collect()
}

fn meshes() -> Vec<TriMesh> {
    let mut v = vec![icosphere(3)];
    if let Some(m) = fib774() {
        v.push(m);
    } else {
        eprintln!("skipping the 774-node case: ../shared/reference/oracle is absent");
    }
    v.extend([icosphere(4), icosphere(5), icosphere(6)]);
    v
}

fn bench_total(c: &mut Criterion) {
    let mut g = c.benchmark_group("energy_and_forces");
    for mesh in meshes() {
        let n = mesh.n_vertices();
        let x = perturbed(&mesh);
        for (label, par) in [
            ("serial", Parallelism::Serial),
            ("parallel", Parallelism::Parallel),
        ] {
            let model = Model::new(&mesh, Moduli::paper())
                .unwrap()
                .with_parallelism(par);
            let mut ws = model.workspace();
            let mut grad = vec![Vector3::zeros(); n];
            g.bench_with_input(BenchmarkId::new(label, n), &x, |b, x| {
                b.iter(|| model.energy_and_gradient_into(black_box(x), &mut grad, &mut ws))
            });
        }
        let model = Model::new(&mesh, Moduli::paper())
            .unwrap()
            .with_parallelism(Parallelism::Serial);
        let mut ws = model.workspace();
        g.bench_with_input(BenchmarkId::new("energy_only_serial", n), &x, |b, x| {
            b.iter(|| model.energy(black_box(x), &mut ws))
        });
        // The AVX2 build, as on a CPU without AVX-512, and the portable one, as on a CPU
        // without AVX2 and FMA.
        let mut grad = vec![Vector3::zeros(); n];
        let limits: [(&str, fn()); 2] = [
            ("serial_avx2", || erythro::energy::force_avx2(true)),
            ("serial_portable", || erythro::energy::force_baseline(true)),
        ];
        for (label, limit) in limits {
            limit();
            g.bench_with_input(BenchmarkId::new(label, n), &x, |b, x| {
                b.iter(|| model.energy_and_gradient_into(black_box(x), &mut grad, &mut ws))
            });
            erythro::energy::force_baseline(false);
        }
    }
    g.finish();
}

fn bench_terms(c: &mut Criterion) {
    let mut g = c.benchmark_group("term_alone");
    for mesh in meshes() {
        let n = mesh.n_vertices();
        if n > 3000 {
            continue;
        }
        let x = perturbed(&mesh);
        let model = Model::new(&mesh, Moduli::paper())
            .unwrap()
            .with_parallelism(Parallelism::Serial);
        let mut ws = model.workspace();
        let mut grad = vec![Vector3::zeros(); n];
        for term in model.terms() {
            g.bench_with_input(BenchmarkId::new(term.name(), n), &x, |b, x| {
                b.iter(|| {
                    grad.fill(Vector3::zeros());
                    term.energy_and_accumulate_gradient(black_box(x), &mut grad, &mut ws)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_total, bench_terms);
criterion_main!(benches);
