//! Criterion benchmarks of mesh file writing and reading (PLY binary/ASCII, COMSOL).
//!
//! Bench ids carry the mesh size (nodes). Files go to a temporary directory, so the numbers
//! include the atomic write (temporary file, sync, rename).
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use erythro_io::{Encoding, WriteOptions, read_mesh, write_mesh_with};
use erythro_mesh::geodesic;
use std::hint::black_box;

fn io(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    for (m, label) in [(8u32, "642"), (32, "10242")] {
        let mesh = geodesic(m, 0, 3.27e-6).unwrap();
        for (name, ext, encoding) in [
            ("ply_binary", "ply", Encoding::Binary),
            ("ply_ascii", "ply", Encoding::Ascii),
            ("mphtxt", "mphtxt", Encoding::Ascii),
        ] {
            let path = dir.path().join(format!("{name}_{label}.{ext}"));
            let options = WriteOptions::default().with_encoding(encoding);
            let mut g = c.benchmark_group(format!("write_{name}"));
            g.sample_size(20);
            g.bench_with_input(BenchmarkId::from_parameter(label), &mesh, |b, mesh| {
                b.iter(|| write_mesh_with(black_box(&path), mesh, &options).unwrap())
            });
            g.finish();
            let mut g = c.benchmark_group(format!("read_{name}"));
            g.sample_size(20);
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| read_mesh(black_box(&path)).unwrap())
            });
            g.finish();
        }
    }
}

criterion_group!(benches, io);
criterion_main!(benches);
