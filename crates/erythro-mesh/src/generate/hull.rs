//! Incremental 3-D convex hull of points on a sphere: their spherical Delaunay triangulation.
//!
//! Every point on a sphere is a vertex of the convex hull of the set, and the hull's faces are
//! exactly the spherical Delaunay triangles, so this is how the generators triangulate. The
//! points are inserted one by one in index order (deterministic); each new point finds a
//! visible face by walking across the current hull towards its own direction, the visible
//! region is grown by a breadth-first search and replaced by a fan to the new point.

use crate::error::MeshError;
use nalgebra::{Point3, Vector3};

const NONE: u32 = u32::MAX;

/// Hull faces of `points`, which must lie on a sphere centred at the origin (any radius),
/// counter-clockwise seen from outside.
///
/// Fails with [`MeshError::InvalidParameter`] when the points are fewer than 4, not in
/// general enough position to start a tetrahedron, or when a point ends up off the hull
/// (coincident points).
pub(crate) fn sphere_hull(points: &[Point3<f64>]) -> Result<Vec<[u32; 3]>, MeshError> {
    sphere_hull_with_neighbours(points).map(|(f, _)| f)
}

/// Faces and, for each face, its three neighbours.
pub(crate) type Triangulation = (Vec<[u32; 3]>, Vec<[u32; 3]>);

/// [`sphere_hull`] with, for each face, the faces across its edges `(v0, v1)`, `(v1, v2)`,
/// `(v2, v0)`.
pub(crate) fn sphere_hull_with_neighbours(
    points: &[Point3<f64>],
) -> Result<Triangulation, MeshError> {
    let n = points.len();
    let fail = |reason: String| MeshError::InvalidParameter {
        name: "points",
        value: format!("{n} points"),
        reason,
    };
    if n < 4 {
        return Err(fail("a hull needs at least 4 points".into()));
    }
    let p = |i: u32| points[i as usize].coords;
    let orient = |a: u32, b: u32, c: u32, d: Vector3<f64>| {
        let (pa, pb, pc) = (p(a), p(b), p(c));
        (pb - pa).cross(&(pc - pa)).dot(&(d - pa))
    };

    // Start tetrahedron: the points farthest along four regular-tetrahedron directions, so
    // that for points spread over a sphere the origin is well inside it (the walk below
    // needs the origin inside the hull). First index wins ties: deterministic.
    let scale = points.iter().map(|q| q.coords.norm()).fold(0.0, f64::max);
    let flat = |t: [u32; 4]| orient(t[0], t[1], t[2], p(t[3])).abs() <= 1e-9 * scale.powi(3);
    let dirs = [
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, -1.0, -1.0),
        Vector3::new(-1.0, 1.0, -1.0),
        Vector3::new(-1.0, -1.0, 1.0),
    ];
    let mut tet = dirs.map(|t| argmax(n, |i| p(i).dot(&t)));
    let distinct = (0..4).all(|i| (i + 1..4).all(|j| tet[i] != tet[j]));
    if !distinct || flat(tet) {
        // Fallback: a point, the farthest from it, from their line, from their plane.
        let i0 = 0u32;
        let i1 = argmax(n, |i| (p(i) - p(i0)).norm_squared());
        let dir = (p(i1) - p(i0)).normalize();
        let i2 = argmax(n, |i| {
            let d = p(i) - p(i0);
            (d - dir * d.dot(&dir)).norm_squared()
        });
        let i3 = argmax(n, |i| orient(i0, i1, i2, p(i)).abs());
        tet = [i0, i1, i2, i3];
        if i1 == i0 || i2 == i0 || flat(tet) {
            return Err(fail("the points are coplanar".into()));
        }
    }
    let [i0, i1, i2, i3] = tet;
    let (a, b, c, d) = if orient(i0, i1, i2, p(i3)) < 0.0 {
        (i0, i1, i2, i3)
    } else {
        (i0, i2, i1, i3)
    };
    // Faces of the tetrahedron, all seeing d's opposite side as inside.
    let mut faces: Vec<[u32; 3]> = vec![[a, b, c], [a, d, b], [b, d, c], [c, d, a]];
    let mut alive = vec![true; 4];
    let mut nbr: Vec<[u32; 3]> = vec![[NONE; 3]; 4];
    link_all(&faces, &mut nbr, &[0, 1, 2, 3]);

    let mut visible = vec![0u32; 4]; // stamp of the insertion that marked a face visible
    let mut stamp = 0u32;
    let mut region: Vec<u32> = Vec::new();
    let mut horizon: Vec<(u32, u32, u32)> = Vec::new(); // (a, b, outer face)
    let mut last_face = 0u32;
    // A coarse latitude-longitude grid remembers a recent face near each direction, so the
    // walk to a new point starts close to it whatever the insertion order.
    let grid = DirectionGrid::new(n);
    let mut recent = vec![NONE; grid.n_cells()];
    for q in 0..n as u32 {
        if q == a || q == b || q == c || q == d {
            continue;
        }
        let pq = p(q);
        let visible_from = |f: u32| {
            let [x, y, z] = faces[f as usize];
            orient(x, y, z, pq) > 0.0
        };
        // The walk finds the face in q's direction; should rounding or an origin on the start
        // tetrahedron's boundary defeat it, scan for the face most facing q.
        let cell = grid.cell(pq);
        let near = recent[cell];
        let from = if near != NONE && alive[near as usize] {
            near
        } else {
            last_face
        };
        let start = match locate(&faces, &nbr, from, pq, &p) {
            Some(f) if visible_from(f) => f,
            _ => most_visible(&faces, &alive, pq, &p).ok_or_else(|| {
                fail(format!(
                    "point {q} is not outside the hull of the points before it (duplicate point?)"
                ))
            })?,
        };
        stamp += 1;
        region.clear();
        horizon.clear();
        visible[start as usize] = stamp;
        region.push(start);
        let mut s = 0;
        while s < region.len() {
            let f = region[s];
            s += 1;
            for g in nbr[f as usize] {
                if visible[g as usize] == stamp {
                    continue;
                }
                let [x, y, z] = faces[g as usize];
                if orient(x, y, z, pq) > 0.0 {
                    visible[g as usize] = stamp;
                    region.push(g);
                }
            }
        }
        for &f in &region {
            for e in 0..3 {
                let g = nbr[f as usize][e];
                if visible[g as usize] != stamp {
                    let t = faces[f as usize];
                    horizon.push((t[e], t[(e + 1) % 3], g));
                }
            }
            alive[f as usize] = false;
        }
        // New fan faces (a, b, q); link them to the outer faces and to each other.
        let first_new = faces.len() as u32;
        for &(ha, hb, g) in &horizon {
            let nf = faces.len() as u32;
            faces.push([ha, hb, q]);
            alive.push(true);
            visible.push(0);
            nbr.push([g, NONE, NONE]);
            let slot = (0..3)
                .find(|&e| {
                    let t = faces[g as usize];
                    t[e] == hb && t[(e + 1) % 3] == ha
                })
                .ok_or_else(|| fail(format!("hull corrupted while inserting point {q}")))?;
            nbr[g as usize][slot] = nf;
        }
        let n_new = horizon.len() as u32;
        for k in 0..n_new {
            let f = first_new + k;
            let [_, hb, _] = faces[f as usize];
            // The fan face starting at hb shares edge (hb, q).
            let next = (0..n_new)
                .map(|j| first_new + j)
                .find(|&g| faces[g as usize][0] == hb)
                .ok_or_else(|| fail(format!("visible region of point {q} is not a disc")))?;
            nbr[f as usize][1] = next;
            nbr[next as usize][2] = f;
        }
        last_face = first_new;
        recent[cell] = first_new;
    }
    let mut new_index = vec![NONE; faces.len()];
    let mut k = 0u32;
    for (f, &a) in alive.iter().enumerate() {
        if a {
            new_index[f] = k;
            k += 1;
        }
    }
    let mut out_faces = Vec::with_capacity(k as usize);
    let mut out_nbr = Vec::with_capacity(k as usize);
    for (f, &a) in alive.iter().enumerate() {
        if a {
            out_faces.push(faces[f]);
            out_nbr.push(nbr[f].map(|g| new_index[g as usize]));
        }
    }
    Ok((out_faces, out_nbr))
}

/// Restores the Delaunay (locally convex) property of a triangulation of points on a sphere
/// by edge flips, after the points moved a little. `nbr` is updated with `faces`. Returns
/// `false` when it gave up after `max_sweeps` sweeps (the caller then rebuilds the hull).
pub(crate) fn delaunay_flips(
    points: &[Vector3<f64>],
    faces: &mut [[u32; 3]],
    nbr: &mut [[u32; 3]],
    max_sweeps: usize,
) -> bool {
    let above = |t: [u32; 3], q: u32| {
        let (a, b, c) = (
            points[t[0] as usize],
            points[t[1] as usize],
            points[t[2] as usize],
        );
        let scale = (b - a).norm_squared().max((c - a).norm_squared());
        (b - a).cross(&(c - a)).dot(&(points[q as usize] - a)) > 1e-12 * scale * scale.sqrt()
    };
    for _ in 0..max_sweeps {
        let mut flipped = false;
        for f in 0..faces.len() {
            for e in 0..3 {
                let g = nbr[f][e] as usize;
                if g < f {
                    continue; // each edge once, from its lower face
                }
                // Rotate f so the edge is (a, b) and g so it is (b, a, d).
                let t = faces[f];
                let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
                let Some(eg) = (0..3).find(|&k| faces[g][k] == b && faces[g][(k + 1) % 3] == a)
                else {
                    return false;
                };
                let d = faces[g][(eg + 2) % 3];
                if !above([a, b, c], d) {
                    continue;
                }
                let n_bc = nbr[f][(e + 1) % 3];
                let n_ca = nbr[f][(e + 2) % 3];
                let n_ad = nbr[g][(eg + 1) % 3];
                let n_db = nbr[g][(eg + 2) % 3];
                faces[f] = [a, d, c];
                nbr[f] = [n_ad, g as u32, n_ca];
                faces[g] = [d, b, c];
                nbr[g] = [n_db, n_bc, f as u32];
                for (outer, from, to) in [(n_ad, g, f), (n_bc, f, g)] {
                    for slot in nbr[outer as usize].iter_mut() {
                        if *slot == from as u32 {
                            *slot = to as u32;
                        }
                    }
                }
                flipped = true;
                break; // f changed: move on to the next face
            }
        }
        if !flipped {
            return true;
        }
    }
    false
}

/// Cells of roughly equal solid angle (equal steps in z and in longitude) covering the
/// sphere, about one per four points.
struct DirectionGrid {
    n_z: usize,
    n_lon: usize,
}

impl DirectionGrid {
    fn new(n_points: usize) -> Self {
        let n_z = ((n_points as f64 / 8.0).sqrt().ceil() as usize).max(1);
        Self {
            n_z,
            n_lon: 2 * n_z,
        }
    }

    fn n_cells(&self) -> usize {
        self.n_z * self.n_lon
    }

    fn cell(&self, q: Vector3<f64>) -> usize {
        let norm = q.norm();
        let z = if norm > 0.0 { q.z / norm } else { 0.0 };
        let iz = (((z + 1.0) * 0.5 * self.n_z as f64) as usize).min(self.n_z - 1);
        let lon = q.y.atan2(q.x) + std::f64::consts::PI;
        let il = ((lon / std::f64::consts::TAU * self.n_lon as f64) as usize).min(self.n_lon - 1);
        iz * self.n_lon + il
    }
}

fn argmax(n: usize, key: impl Fn(u32) -> f64) -> u32 {
    let mut best = (0u32, f64::NEG_INFINITY);
    for i in 0..n as u32 {
        let k = key(i);
        if k > best.1 {
            best = (i, k);
        }
    }
    best.0
}

/// Links the neighbours of the given faces among themselves (used for the start tetrahedron).
fn link_all(faces: &[[u32; 3]], nbr: &mut [[u32; 3]], ids: &[u32]) {
    for &f in ids {
        for e in 0..3 {
            let (x, y) = (faces[f as usize][e], faces[f as usize][(e + 1) % 3]);
            for &g in ids {
                let t = faces[g as usize];
                if (0..3).any(|k| t[k] == y && t[(k + 1) % 3] == x) {
                    nbr[f as usize][e] = g;
                }
            }
        }
    }
}

/// Finds a live face whose cone from the origin contains direction `q`, by walking from
/// `start` across the edges whose great-circle plane separates the face from `q`. Gives up
/// (`None`) when the walk takes too long: it cannot cycle on a Delaunay triangulation whose
/// hull contains the origin, but rounding could make it.
fn locate(
    faces: &[[u32; 3]],
    nbr: &[[u32; 3]],
    start: u32,
    q: Vector3<f64>,
    p: &impl Fn(u32) -> Vector3<f64>,
) -> Option<u32> {
    let mut f = start;
    let max_steps = 4 * faces.len().max(64);
    'walk: for _ in 0..max_steps {
        let t = faces[f as usize];
        for e in 0..3 {
            let (x, y) = (p(t[e]), p(t[(e + 1) % 3]));
            if x.cross(&y).dot(&q) < 0.0 {
                f = nbr[f as usize][e];
                continue 'walk;
            }
        }
        return Some(f);
    }
    None
}

/// The live face whose plane `q` is farthest above, if any.
fn most_visible(
    faces: &[[u32; 3]],
    alive: &[bool],
    q: Vector3<f64>,
    p: &impl Fn(u32) -> Vector3<f64>,
) -> Option<u32> {
    let mut best = None;
    let mut best_val = 0.0;
    for (g, t) in faces.iter().enumerate() {
        if !alive[g] {
            continue;
        }
        let (pa, pb, pc) = (p(t[0]), p(t[1]), p(t[2]));
        let v = (pb - pa).cross(&(pc - pa)).dot(&(q - pa));
        if v > best_val {
            best_val = v;
            best = Some(g as u32);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedron_hull_has_eight_faces() {
        let p = vec![
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(-1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, 0.0, -1.0),
        ];
        let f = sphere_hull(&p).unwrap();
        assert_eq!(f.len(), 8);
        assert!(crate::TriMesh::new(p, f).is_ok());
    }

    fn canonical(faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
        let mut v: Vec<[u32; 3]> = faces
            .iter()
            .map(|t| {
                let r = (0..3).min_by_key(|&r| t[r]).unwrap();
                [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
            })
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn flips_after_a_move_give_the_new_hull() {
        let mut u = crate::generate::sphere::fibonacci_points(300);
        let pts: Vec<Point3<f64>> = u.iter().map(|v| Point3::from(*v)).collect();
        let (mut faces, mut nbr) = sphere_hull_with_neighbours(&pts).unwrap();
        // A smooth swirl that changes many diagonals but folds nothing.
        for (k, v) in u.iter_mut().enumerate() {
            let w = Vector3::new(-v.y, v.x, 0.0) * (0.02 * (k as f64 * 0.7).sin());
            *v = (*v + w).normalize();
        }
        let before = canonical(&faces);
        assert!(delaunay_flips(&u, &mut faces, &mut nbr, 64));
        let pts: Vec<Point3<f64>> = u.iter().map(|v| Point3::from(*v)).collect();
        let hull = sphere_hull(&pts).unwrap();
        assert_ne!(
            before,
            canonical(&hull),
            "the move should change the triangulation"
        );
        assert_eq!(canonical(&faces), canonical(&hull));
        assert!(crate::TriMesh::new(pts, faces).is_ok());
    }

    #[test]
    fn duplicate_point_is_reported() {
        let p = vec![
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(-1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, 0.0, -1.0),
        ];
        assert!(sphere_hull(&p).is_err());
    }
}
