//! Test meshes shared by the erythro-io integration tests.

#![allow(dead_code)]

use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::collections::HashMap;

/// A sphere of radius `r` (m): an octahedron split `levels` times, projected onto the
/// sphere and then jittered slightly so coordinates use every bit of the mantissa.
pub fn sphere(r: f64, levels: u32) -> TriMesh {
    let (p, mut f) = erythro_testkit::octahedron_parts(1.0);
    let mut p: Vec<Vector3<f64>> = p.into_iter().map(|p| p.coords).collect();
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut nf = Vec::with_capacity(f.len() * 4);
        for t in &f {
            let mut m = [0u32; 3];
            for c in 0..3 {
                let (a, b) = (t[c], t[(c + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[c] = *mid.entry(key).or_insert_with(|| {
                    p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                    (p.len() - 1) as u32
                });
            }
            nf.push([t[0], m[0], m[2]]);
            nf.push([t[1], m[1], m[0]]);
            nf.push([t[2], m[2], m[1]]);
            nf.push([m[0], m[1], m[2]]);
        }
        f = nf;
    }
    let positions = p
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let jitter = 1.0 + 1e-3 * ((i as f64 * 0.7548776662).sin());
            Point3::from(v * (r * jitter))
        })
        .collect();
    TriMesh::new(positions, f).expect("test sphere is valid")
}

/// The paper's sphere radius R = 3.27 um, in metres.
pub const R: f64 = erythro_testkit::R;
