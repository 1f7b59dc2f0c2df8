//! Criterion benchmarks of the mesh crate: sphere generation, topology, measurement.
//!
//! Bench ids carry the mesh size (nodes).
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use erythro::mesh::{EvansFung, Topology, evans_fung, geodesic, measure, uniform_sphere};
use std::hint::black_box;

fn generators(c: &mut Criterion) {
    let mut g = c.benchmark_group("uniform_sphere");
    g.sample_size(20);
    for n in [774usize, 10_000] {
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| uniform_sphere(black_box(n), 3.27e-6).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("geodesic");
    g.sample_size(20);
    for (m, n) in [(9u32, 0u32), (4, 6)] {
        let nodes = 10 * (m * m + m * n + n * n) + 2;
        g.bench_with_input(BenchmarkId::from_parameter(nodes), &(m, n), |b, &(m, n)| {
            b.iter(|| geodesic(black_box(m), n, 3.27e-6).unwrap())
        });
    }
    g.finish();
}

fn topology(c: &mut Criterion) {
    let mut g = c.benchmark_group("topology");
    for n in [774usize, 10_000] {
        let mesh = uniform_sphere(n, 3.27e-6).unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(n), mesh.faces(), |b, faces| {
            b.iter(|| Topology::new(n, black_box(faces)).unwrap())
        });
    }
    g.finish();
}

fn measurement(c: &mut Criterion) {
    let mut g = c.benchmark_group("measure_evans_fung");
    g.sample_size(20);
    for n in [774usize, 10_000] {
        let mesh = evans_fung(n, &EvansFung::evans_fung_1972()).unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(n), &mesh, |b, mesh| {
            b.iter(|| measure(black_box(mesh)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, generators, topology, measurement);
criterion_main!(benches);
