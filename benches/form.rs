//! Criterion benchmarks of the `form` pipeline: what a scene does not ask for costs nothing.
//!
//! A fixed 300 steps of damped Verlet (dt = 1e-3 s) from the 774-node sphere, so every case does
//! the same number of steps: with the full model and a history sampled every step (energies
//! each step), without history (forces only), and with only bending and volume switched on.

use criterion::{Criterion, criterion_group, criterion_main};
use erythro::Scene;
use erythro::form::{prepare, relax};
use std::hint::black_box;

fn scene(extra: &[&str]) -> Scene {
    let mut set: Vec<String> = [
        "method.name=verlet",
        "method.dt=1e-3",
        "stop.max_steps=300",
        "stop.relative_force=1e-12",
        "output.plots=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    set.extend(extra.iter().map(|s| s.to_string()));
    Scene::load("paper", &set).expect("a valid scene")
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("form");
    group.sample_size(10);
    let cases = [
        ("774/all_terms_history", scene(&["output.history=true"])),
        ("774/all_terms_no_history", scene(&["output.history=false"])),
        (
            "774/bending_volume_no_history",
            scene(&[
                "output.history=false",
                "model.K_S=0",
                "model.K_A=0",
                "model.K_a=0",
            ]),
        ),
    ];
    for (id, scene) in cases {
        let prepared = prepare(&scene).expect("the scene prepares");
        group.bench_function(id, |b| {
            b.iter(|| {
                black_box(
                    relax(&prepared, None)
                        .expect("the run succeeds")
                        .outcome
                        .energy,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
