//! Criterion benchmarks of the membrane energy: energy plus forces at 642 to 40,962 nodes,
//! serial and parallel, and each term alone. Bench ids carry the mesh size (nodes).
//!
//! Run with `cargo bench --bench energy`. `serial` and `parallel` take the fused kernel on
//! the fastest instruction set the CPU has (AVX-512 where it has AVX-512 F and VL, else
//! AVX2 + FMA, else portable); `serial_avx512`, `serial_avx2` and `serial_portable` pin one
//! ([`Isa`], those the CPU has), and `reference_serial` evaluates every term by its
//! reference implementation. In `term_alone`, `E_X` is the reference term and `fused_E_X`
//! the fused kernel with only that term on. The 774-node case is the oracle's Fibonacci
//! sphere (`../shared/reference/oracle/fib774`), or the paper scene's sphere when that
//! folder is absent.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use erythro::energy::{Backend, Isa, Model, Moduli, Parallelism};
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
    v.push(fib774().unwrap_or_else(|| {
        eprintln!("../shared/reference/oracle is absent: the 774-node case is the paper's sphere");
        erythro::mesh::generate::uniform_sphere(774, R).expect("the paper's sphere")
    }));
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
        // Each instruction set the CPU has, as on a CPU without the faster ones.
        let mut grad = vec![Vector3::zeros(); n];
        for isa in Isa::available() {
            let model = model.clone().with_isa(isa).unwrap();
            let label = format!("serial_{}", isa.name());
            g.bench_with_input(BenchmarkId::new(label, n), &x, |b, x| {
                b.iter(|| model.energy_and_gradient_into(black_box(x), &mut grad, &mut ws))
            });
        }
        let reference = model.clone().with_backend(Backend::Reference).unwrap();
        let mut ws = reference.workspace();
        g.bench_with_input(BenchmarkId::new("reference_serial", n), &x, |b, x| {
            b.iter(|| reference.energy_and_gradient_into(black_box(x), &mut grad, &mut ws))
        });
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
        for (alone, name) in Moduli::paper()
            .each_term_alone()
            .into_iter()
            .zip(model.term_names())
        {
            let fused = Model::new(&mesh, alone)
                .unwrap()
                .with_parallelism(Parallelism::Serial);
            let mut ws = fused.workspace();
            g.bench_with_input(BenchmarkId::new(format!("fused_{name}"), n), &x, |b, x| {
                b.iter(|| fused.energy_and_gradient_into(black_box(x), &mut grad, &mut ws))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_total, bench_terms);
criterion_main!(benches);
