//! What the examples share: reading a sphere given as `nodes.txt` (x y z in m per line) and
//! `faces.txt` (0-based i j k per line), the layout of `../shared/reference/oracle/*`.

use erythro_integrate::nalgebra::Point3;
use erythro_mesh::TriMesh;
use std::path::Path;

fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect()
}

/// The mesh of `dir/nodes.txt` and `dir/faces.txt`; panics on a missing or invalid file.
pub fn read_sphere(dir: &Path) -> TriMesh {
    let x: Vec<Point3<f64>> = read_rows(&dir.join("nodes.txt"))
        .into_iter()
        .map(|r| Point3::new(r[0], r[1], r[2]))
        .collect();
    let f: Vec<[u32; 3]> = read_rows(&dir.join("faces.txt"))
        .into_iter()
        .map(|r| [r[0] as u32, r[1] as u32, r[2] as u32])
        .collect();
    TriMesh::new(x, f).expect("valid mesh")
}
