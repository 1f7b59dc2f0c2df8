//! Test helpers: small closed meshes, a seeded perturbation and the oracle readers, most of
//! them from erythro-testkit.
#![allow(dead_code)]

use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use erythro_testkit::SplitMix64;
use std::path::{Path, PathBuf};

/// The radius of the paper's initial sphere (m).
pub const R: f64 = erythro_testkit::R;

/// SplitMix64 with numbers in [-1, 1), enough for reproducible perturbations.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0.symmetric()
    }
}

/// An icosahedron subdivided `n` times (the geodesic sphere (2^n, 0)) of radius `r` (m).
pub fn icosphere(n: usize, r: f64) -> TriMesh {
    erythro_mesh::generate::geodesic(1 << n, 0, r).expect("a valid geodesic sphere")
}

/// Every vertex moved by up to `amp` (m) per coordinate, reproducibly from `seed`.
pub fn perturbed(mesh: &TriMesh, amp: f64, seed: u64) -> Vec<Point3<f64>> {
    erythro_testkit::perturbed(mesh, amp, seed)
}

/// The golden copy of the oracle committed with the tests (`tests/data/oracle`, see its
/// README).
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/oracle")
}

/// `../shared/reference/oracle` beside the workspace root, or `None` (the caller prints that it skips).
pub fn oracle_dir() -> Option<PathBuf> {
    let d = erythro_testkit::shared_path("reference/oracle");
    d.is_dir().then_some(d)
}

/// Rows of whitespace-separated numbers, `#` lines skipped.
pub fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    erythro_testkit::read_rows(path).unwrap_or_else(|e| panic!("{e}"))
}

/// Vertices of an ASCII PLY file with x y z as the first vertex properties.
pub fn read_ply_vertices(path: &Path) -> Vec<Point3<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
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

/// The oracle's sphere mesh from `case/nodes.txt` and `case/faces.txt`.
pub fn oracle_sphere(case: &Path) -> TriMesh {
    erythro_testkit::read_nodes_faces(case).unwrap_or_else(|e| panic!("{e}"))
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
