//! Icosahedral geodesic spheres for any Goldberg-Coxeter pair `(m, n)`.

use super::hull::sphere_hull;
use crate::error::MeshError;
use crate::trimesh::TriMesh;
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;

/// The twelve vertices (unit vectors) and twenty faces of the regular icosahedron.
pub(crate) fn icosahedron() -> (Vec<Vector3<f64>>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let v = raw
        .iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]).normalize())
        .collect();
    let f = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (v, f)
}

/// Icosahedral geodesic sphere of radius `radius` (m) for the Goldberg-Coxeter pair `(m, n)`.
///
/// With the triangulation number `T = m^2 + m n + n^2` the sphere has `10 T + 2` nodes and
/// `20 T` triangles: class I is `(m, 0)`, class II `(m, m)`, class III (chiral) any other pair,
/// e.g. `(8, 0)` gives 642 nodes, `(9, 0)` 812, `(5, 5)` 752 and `(4, 6)` 762. Each face of
/// the icosahedron receives the points of the triangular lattice inside the triangle spanned
/// by the lattice vector `(m, n)`; points on the icosahedron's edges and corners are merged by
/// their exact integer barycentric coordinates, so every node is computed once and bit-exactly
/// from the same formula. The points are pushed radially onto the sphere and triangulated by
/// their convex hull (the spherical Delaunay triangulation, which is the lattice triangulation
/// up to the choice of diagonal in co-circular quadrilaterals).
///
/// `m + n >= 1` and `radius > 0` (finite) are required, else [`MeshError::InvalidParameter`].
pub fn geodesic(m: u32, n: u32, radius: f64) -> Result<TriMesh, MeshError> {
    if m == 0 && n == 0 {
        return Err(MeshError::InvalidParameter {
            name: "(m, n)",
            value: "(0, 0)".into(),
            reason: "at least one of m and n must be positive".into(),
        });
    }
    super::check_radius(radius)?;
    let (m, n) = (i64::from(m), i64::from(n));
    let t = m * m + m * n + n * n;
    if t > 5_000_000 {
        return Err(MeshError::InvalidParameter {
            name: "(m, n)",
            value: format!("({m}, {n})"),
            reason: format!("T = {t} gives more than 50 million nodes"),
        });
    }
    let (corners, ico_faces) = icosahedron();
    // Lattice points (i, j) with barycentric numerators k0, k1, k2 >= 0 (sum T) with respect to
    // the corners 0, (m, n), (-n, m + n) of the face triangle.
    let (i_lo, i_hi) = (-n, m);
    let (j_lo, j_hi) = (0, m + n);
    let mut index: HashMap<[(u32, i64); 3], u32> = HashMap::new();
    let mut points: Vec<Point3<f64>> = Vec::with_capacity((10 * t + 2) as usize);
    for tri in &ico_faces {
        for i in i_lo..=i_hi {
            for j in j_lo..=j_hi {
                let k1 = (m + n) * i + n * j;
                let k2 = -n * i + m * j;
                let k0 = t - k1 - k2;
                if k0 < 0 || k1 < 0 || k2 < 0 {
                    continue;
                }
                // Canonical key: (corner, weight) sorted by corner, zero weights last.
                let mut key = [(tri[0], k0), (tri[1], k1), (tri[2], k2)];
                for e in &mut key {
                    if e.1 == 0 {
                        *e = (u32::MAX, 0);
                    }
                }
                key.sort_unstable();
                if index.contains_key(&key) {
                    continue;
                }
                let mut v = Vector3::zeros();
                for &(c, w) in &key {
                    if w > 0 {
                        v += corners[c as usize] * (w as f64 / t as f64);
                    }
                }
                index.insert(key, points.len() as u32);
                points.push(Point3::from(v.normalize() * radius));
            }
        }
    }
    debug_assert_eq!(points.len() as i64, 10 * t + 2);
    let faces = sphere_hull(&points)?;
    TriMesh::new(points, faces)
}
