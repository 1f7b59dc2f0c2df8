//! Test helpers: small closed meshes, a seeded perturbation and the oracle reader.
#![allow(dead_code)]

use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::path::PathBuf;

/// The radius of the paper's initial sphere (m).
pub const R: f64 = 3.27e-6;

/// SplitMix64: a tiny seeded generator, enough for reproducible perturbations.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// An icosahedron subdivided `n` times (the geodesic sphere (2^n, 0)) of radius `r` (m).
pub fn icosphere(n: usize, r: f64) -> TriMesh {
    erythro_mesh::generate::geodesic(1 << n, 0, r).expect("a valid geodesic sphere")
}

/// Every vertex moved by up to `amp` (m) per coordinate, reproducibly from `seed`.
pub fn perturbed(mesh: &TriMesh, amp: f64, seed: u64) -> Vec<Point3<f64>> {
    let mut rng = Rng::new(seed);
    mesh.positions()
        .iter()
        .map(|p| p + Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * amp)
        .collect()
}

/// `../shared/reference/oracle` beside the workspace root, or `None` (the caller prints that it skips).
pub fn oracle_dir() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/oracle");
    d.is_dir().then_some(d)
}

/// Rows of whitespace-separated numbers, `#` lines skipped.
pub fn read_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect()
}

/// Vertices of an ASCII PLY file with x y z as the first vertex properties.
pub fn read_ply_vertices(path: &std::path::Path) -> Vec<Point3<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut n = 0usize;
    for l in lines.by_ref() {
        if let Some(rest) = l.strip_prefix("element vertex ") {
            n = rest.trim().parse().unwrap();
        }
        if l.trim() == "end_header" {
            break;
        }
    }
    lines
        .take(n)
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .take(3)
                .map(|w| w.parse().unwrap())
                .collect();
            Point3::new(v[0], v[1], v[2])
        })
        .collect()
}

/// The oracle's sphere mesh from nodes.txt and faces.txt.
pub fn oracle_sphere(case: &std::path::Path) -> TriMesh {
    let nodes = read_rows(&case.join("nodes.txt"));
    let faces = read_rows(&case.join("faces.txt"));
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
    .unwrap()
}

/// The faces of `mesh` whose centroid lies above z = -R/3, reindexed: an open cap whose
/// boundary edges have one face each.
pub fn open_cap(mesh: &TriMesh) -> TriMesh {
    let p = mesh.positions();
    let kept: Vec<[u32; 3]> = mesh
        .faces()
        .iter()
        .copied()
        .filter(|f| f.iter().map(|&v| p[v as usize].z).sum::<f64>() / 3.0 > -R / 3.0)
        .collect();
    let mut index = vec![u32::MAX; p.len()];
    let mut positions = Vec::new();
    for &v in kept.iter().flatten() {
        if index[v as usize] == u32::MAX {
            index[v as usize] = positions.len() as u32;
            positions.push(p[v as usize]);
        }
    }
    let faces = kept.iter().map(|f| f.map(|v| index[v as usize])).collect();
    let options = erythro_mesh::MeshOptions::default().with_allow_open(true);
    TriMesh::with_options(positions, faces, &options).unwrap()
}

/// The largest |g_i| (J/m).
pub fn max_norm(g: &[Vector3<f64>]) -> f64 {
    g.iter().map(|v| v.norm()).fold(0.0, f64::max)
}

/// The largest |a_i - b_i| (J/m).
pub fn max_diff(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}
