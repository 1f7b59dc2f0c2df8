//! Near-uniform sphere meshes with an exact node count (a stand-in for COMSOL's sphere mesh).

use super::hull::{delaunay_flips, sphere_hull, sphere_hull_with_neighbours};
use crate::error::MeshError;
use crate::trimesh::TriMesh;
use nalgebra::{Point3, Vector3};

/// Spring-relaxation iterations of [`uniform_sphere`]; each is followed by Delaunay edge flips.
pub const RELAX_ITERATIONS: usize = 40;

/// A sphere of radius `radius` (m) with exactly `n_nodes` nodes and `2 n_nodes - 4`
/// near-uniform triangles, standing in for the paper's COMSOL mesh (equal minimum and maximum
/// element size). `uniform_sphere(774, 3.27e-6)` is the paper's sphere: 774 nodes, 1544
/// triangles.
///
/// How: `n_nodes` points of the Fibonacci (golden-angle) spiral, which covers the sphere
/// evenly but leaves uneven triangles near the poles, are relaxed by
/// [`RELAX_ITERATIONS`] explicit steps (step 0.2) of a linear spring network, in the manner of
/// Persson & Strang's DistMesh: every edge of the current spherical Delaunay triangulation
/// pulls or pushes its ends toward a rest length of 1.05 times the equilateral edge for the
/// mean triangle area, the points are put back onto the sphere, and the triangulation is
/// made Delaunay again by edge flips (a new hull only if the flips give up). The final
/// triangulation is the convex hull of the final points. (Repulsion-only springs, as DistMesh uses, plateaued at an edge
/// ratio of 1.52 at 774 nodes; two-sided springs reach 1.48 and turn 12 nodes into an
/// icosahedron.) At 774 nodes the longest edge is 1.48 times the shortest and the angles lie
/// in 44-84 degrees; at 10,000 nodes 1.62 and 41-88 degrees.
/// Everything runs serially in a fixed order, so the same inputs give the same bits.
///
/// `n_nodes >= 4` (4 gives a tetrahedron) and a finite `radius > 0` are required, else
/// [`MeshError::InvalidParameter`].
pub fn uniform_sphere(n_nodes: usize, radius: f64) -> Result<TriMesh, MeshError> {
    if n_nodes < 4 {
        return Err(MeshError::InvalidParameter {
            name: "n_nodes",
            value: n_nodes.to_string(),
            reason: "a closed triangulated sphere needs at least 4 nodes".into(),
        });
    }
    if n_nodes > 50_000_000 {
        return Err(MeshError::InvalidParameter {
            name: "n_nodes",
            value: n_nodes.to_string(),
            reason: "more than 50 million nodes".into(),
        });
    }
    super::check_radius(radius)?;
    let mut u = fibonacci_points(n_nodes);
    let (mut faces, mut nbr) = sphere_hull_with_neighbours(&to_points(&u))?;
    // Ideal edge of an equilateral triangle of area 4 pi / (2 n - 4) on the unit sphere.
    let area = 4.0 * std::f64::consts::PI / (2 * n_nodes - 4) as f64;
    let l0 = 1.05 * (4.0 * area / 3f64.sqrt()).sqrt();
    let mut disp = vec![Vector3::zeros(); n_nodes];
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * n_nodes);
    for _ in 0..RELAX_ITERATIONS {
        edges.clear();
        for f in &faces {
            for c in 0..3 {
                let (a, b) = (f[c], f[(c + 1) % 3]);
                // Each undirected edge appears twice (once per face); keep one direction.
                if a < b {
                    edges.push((a, b));
                }
            }
        }
        disp.iter_mut().for_each(|d| *d = Vector3::zeros());
        for &(a, b) in &edges {
            let d = u[b as usize] - u[a as usize];
            let len = d.norm();
            let push = (l0 - len) / len;
            disp[a as usize] -= d * push;
            disp[b as usize] += d * push;
        }
        for (p, d) in u.iter_mut().zip(&disp) {
            *p = (*p + d * 0.2).normalize();
        }
        // The points moved a little: edge flips restore the Delaunay triangulation far
        // faster than a new hull; rebuild the hull only if the flips give up.
        if !delaunay_flips(&u, &mut faces, &mut nbr, 64) {
            (faces, nbr) = sphere_hull_with_neighbours(&to_points(&u))?;
        }
    }
    // The final triangulation is the exact hull of the final points.
    let faces = sphere_hull(&to_points(&u))?;
    let positions = u.iter().map(|v| Point3::from(v * radius)).collect();
    TriMesh::new(positions, faces)
}

/// `n` points of the golden-angle spiral on the unit sphere, z from near 1 to near -1.
pub(crate) fn fibonacci_points(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            Vector3::new(s * phi.cos(), s * phi.sin(), z)
        })
        .collect()
}

fn to_points(u: &[Vector3<f64>]) -> Vec<Point3<f64>> {
    u.iter().map(|v| Point3::from(*v)).collect()
}
