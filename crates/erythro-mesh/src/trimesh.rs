//! The validated triangle mesh of a membrane.

use crate::error::MeshError;
use crate::topology::{EdgeDefect, Topology};
use nalgebra::{Point3, Vector3};

/// What [`TriMesh::with_options`] accepts and what it repairs.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshOptions {
    /// Accept a surface with a boundary (its edges are listed in
    /// [`Topology::boundary_edges`]); the Euler and outward checks are then skipped.
    /// Default `false`: a membrane is closed.
    pub allow_open: bool,
    /// Re-orient the faces consistently and outward instead of failing. Default `false`.
    pub repair_orientation: bool,
    /// Two vertices closer than this fraction of the bounding-box diagonal are duplicates.
    /// Dimensionless, default `1e-9`; `0` disables the check.
    pub duplicate_tolerance: f64,
    /// A face whose area is below this fraction of its longest edge squared is degenerate.
    /// Dimensionless, default `1e-12`.
    pub degenerate_tolerance: f64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            allow_open: false,
            repair_orientation: false,
            duplicate_tolerance: 1e-9,
            degenerate_tolerance: 1e-12,
        }
    }
}

impl MeshOptions {
    /// Accepts open surfaces (see [`MeshOptions::allow_open`]).
    pub fn with_allow_open(mut self, allow: bool) -> Self {
        self.allow_open = allow;
        self
    }

    /// Repairs the orientation (see [`MeshOptions::repair_orientation`]).
    pub fn with_repair_orientation(mut self, repair: bool) -> Self {
        self.repair_orientation = repair;
        self
    }

    /// Sets the duplicate-vertex tolerance (see [`MeshOptions::duplicate_tolerance`]).
    pub fn with_duplicate_tolerance(mut self, tolerance: f64) -> Self {
        self.duplicate_tolerance = tolerance;
        self
    }
}

/// A validated triangle mesh: vertex positions in metres and counter-clockwise faces.
///
/// A `TriMesh` is only made by a fallible constructor, so every `TriMesh` a function receives
/// is a closed, consistently and outwardly oriented, connected genus-0 2-manifold without
/// degenerate faces or duplicate vertices (unless it was built with
/// [`MeshOptions::allow_open`], see [`TriMesh::is_closed`]). Its [`Topology`] is built once,
/// by the constructor.
///
/// ```
/// use erythro_mesh::{TriMesh, nalgebra::Point3};
/// let p = vec![
///     Point3::new(0.0, 0.0, 0.0),
///     Point3::new(1.0, 0.0, 0.0),
///     Point3::new(0.0, 1.0, 0.0),
///     Point3::new(0.0, 0.0, 1.0),
/// ];
/// let f = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
/// let tet = TriMesh::new(p, f).unwrap();
/// assert_eq!(tet.topology().n_edges(), 6);
/// assert!((tet.volume() - 1.0 / 6.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
    topology: Topology,
}

impl TriMesh {
    /// Validates a closed membrane mesh with the default [`MeshOptions`].
    ///
    /// `positions` are in metres; `faces` index them and run counter-clockwise seen from
    /// outside.
    pub fn new(positions: Vec<Point3<f64>>, faces: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        Self::with_options(positions, faces, &MeshOptions::default())
    }

    /// Validates a mesh, repairing the orientation when it is inconsistent or inward.
    pub fn new_oriented(
        positions: Vec<Point3<f64>>,
        faces: Vec<[u32; 3]>,
    ) -> Result<Self, MeshError> {
        Self::with_options(
            positions,
            faces,
            &MeshOptions::default().with_repair_orientation(true),
        )
    }

    /// Validates a mesh with the given options.
    pub fn with_options(
        positions: Vec<Point3<f64>>,
        mut faces: Vec<[u32; 3]>,
        options: &MeshOptions,
    ) -> Result<Self, MeshError> {
        let n = positions.len();
        if n < 3 || faces.is_empty() || (!options.allow_open && (n < 4 || faces.len() < 4)) {
            return Err(MeshError::TooSmall {
                n_vertices: n,
                n_faces: faces.len(),
            });
        }
        check_finite(&positions)?;
        check_indices(&faces, n)?;
        check_degenerate(&positions, &faces, options.degenerate_tolerance)?;
        check_referenced(&faces, n)?;
        // Before the topology: a seam of duplicated vertices is then reported as such rather
        // than as an open surface.
        check_duplicates(&positions, options.duplicate_tolerance)?;

        orient_consistently(&mut faces, options.repair_orientation)?;
        let topology = Topology::from_faces(n, &faces).map_err(EdgeDefect::into_error)?;
        check_connected(&topology)?;

        if let Some(&e) = topology.boundary_edges().first() {
            if !options.allow_open {
                let [a, b] = topology.edges()[e as usize];
                return Err(MeshError::OpenSurface {
                    n_boundary_edges: topology.boundary_edges().len(),
                    a,
                    b,
                    face: topology.edge_faces()[e as usize][0] as usize,
                });
            }
        } else {
            let chi = topology.euler_characteristic(faces.len());
            if chi != 2 {
                return Err(MeshError::EulerCharacteristic {
                    chi,
                    n_vertices: n,
                    n_edges: topology.n_edges(),
                    n_faces: faces.len(),
                });
            }
        }

        let mut mesh = Self {
            positions,
            faces,
            topology,
        };
        if mesh.is_closed() {
            let volume = mesh.volume();
            if volume < 0.0 {
                if options.repair_orientation {
                    mesh.orient_outward();
                } else {
                    return Err(MeshError::InwardOrientation { volume });
                }
            }
        }
        Ok(mesh)
    }

    /// Flips every face when the enclosed volume is negative, so the faces run
    /// counter-clockwise seen from outside. Returns `true` when it flipped them.
    pub fn orient_outward(&mut self) -> bool {
        if self.volume() >= 0.0 {
            return false;
        }
        for f in &mut self.faces {
            f.swap(1, 2);
        }
        self.topology = Topology::from_faces(self.positions.len(), &self.faces)
            .expect("flipping every face keeps the edge structure");
        true
    }

    /// The same connectivity with new positions (m), for example a relaxed state.
    ///
    /// The topology is reused, not rebuilt; the positions must be finite and as many as the
    /// vertices. Orientation and degeneracy are checked again, since moving nodes can break them.
    pub fn with_positions(&self, positions: Vec<Point3<f64>>) -> Result<Self, MeshError> {
        if positions.len() != self.positions.len() {
            return Err(MeshError::PositionCount {
                expected: self.positions.len(),
                got: positions.len(),
            });
        }
        check_finite(&positions)?;
        check_degenerate(
            &positions,
            &self.faces,
            MeshOptions::default().degenerate_tolerance,
        )?;
        let mesh = Self {
            positions,
            faces: self.faces.clone(),
            topology: self.topology.clone(),
        };
        if mesh.is_closed() {
            let volume = mesh.volume();
            if volume <= 0.0 {
                return Err(MeshError::InwardOrientation { volume });
            }
        }
        Ok(mesh)
    }

    /// Vertex positions (m).
    pub fn positions(&self) -> &[Point3<f64>] {
        &self.positions
    }

    /// Faces, counter-clockwise seen from outside.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The connectivity, built once by the constructor.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Number of vertices (the paper's nodes).
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// `true` when the surface has no boundary.
    pub fn is_closed(&self) -> bool {
        self.topology.is_closed()
    }

    /// Takes the positions and faces apart.
    pub fn into_parts(self) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        (self.positions, self.faces)
    }

    /// Corner positions of face `f`.
    pub fn triangle(&self, f: usize) -> [Point3<f64>; 3] {
        let [a, b, c] = self.faces[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Total surface area (m^2).
    pub fn area(&self) -> f64 {
        (0..self.n_faces())
            .map(|f| {
                let [a, b, c] = self.triangle(f);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }

    /// Signed enclosed volume by the divergence theorem (m^3); positive when outward.
    pub fn volume(&self) -> f64 {
        signed_volume(&self.positions, &self.faces)
    }

    /// Edge lengths (m), in [`Topology::edges`] order.
    pub fn edge_lengths(&self) -> Vec<f64> {
        self.topology
            .edges()
            .iter()
            .map(|&[a, b]| (self.positions[a as usize] - self.positions[b as usize]).norm())
            .collect()
    }

    /// Smallest and largest interior angle over all faces (degrees).
    pub fn angle_range_deg(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = 0.0f64;
        for f in 0..self.n_faces() {
            let p = self.triangle(f);
            for c in 0..3 {
                let u = p[(c + 1) % 3] - p[c];
                let v = p[(c + 2) % 3] - p[c];
                let ang = u.angle(&v).to_degrees();
                lo = lo.min(ang);
                hi = hi.max(ang);
            }
        }
        (lo, hi)
    }

    /// Centroid of the vertices (m).
    pub fn vertex_centroid(&self) -> Point3<f64> {
        let s: Vector3<f64> = self.positions.iter().map(|p| p.coords).sum();
        Point3::from(s / self.positions.len() as f64)
    }
}

/// Signed volume enclosed by `faces` (m^3), by the divergence theorem.
pub fn signed_volume(positions: &[Point3<f64>], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&[a, b, c]| {
            let (a, b, c) = (
                positions[a as usize].coords,
                positions[b as usize].coords,
                positions[c as usize].coords,
            );
            a.dot(&b.cross(&c))
        })
        .sum::<f64>()
        / 6.0
}

fn check_finite(positions: &[Point3<f64>]) -> Result<(), MeshError> {
    match positions
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        Some(v) => Err(MeshError::NonFiniteVertex {
            vertex: v,
            x: positions[v].x,
            y: positions[v].y,
            z: positions[v].z,
        }),
        None => Ok(()),
    }
}

fn check_indices(faces: &[[u32; 3]], n: usize) -> Result<(), MeshError> {
    for (f, tri) in faces.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(MeshError::IndexOutOfRange {
                face: f,
                index,
                n_vertices: n,
            });
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(MeshError::RepeatedIndex {
                face: f,
                vertices: *tri,
            });
        }
    }
    Ok(())
}

fn check_degenerate(
    positions: &[Point3<f64>],
    faces: &[[u32; 3]],
    tolerance: f64,
) -> Result<(), MeshError> {
    for (f, tri) in faces.iter().enumerate() {
        let [a, b, c] = tri.map(|i| positions[i as usize]);
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        let longest_edge_sq = (b - a)
            .norm_squared()
            .max((c - b).norm_squared())
            .max((a - c).norm_squared());
        if area.is_nan() || area <= tolerance * longest_edge_sq {
            return Err(MeshError::DegenerateFace {
                face: f,
                vertices: *tri,
                area,
                longest_edge_sq,
            });
        }
    }
    Ok(())
}

fn check_referenced(faces: &[[u32; 3]], n: usize) -> Result<(), MeshError> {
    let mut used = vec![false; n];
    for tri in faces {
        for &v in tri {
            used[v as usize] = true;
        }
    }
    match used.iter().position(|&u| !u) {
        Some(vertex) => Err(MeshError::UnreferencedVertex { vertex }),
        None => Ok(()),
    }
}

/// Makes every pair of faces that share an edge traverse it in opposite directions, by a
/// breadth-first walk over each connected patch, or reports the first conflict.
fn orient_consistently(faces: &mut [[u32; 3]], repair: bool) -> Result<(), MeshError> {
    // Directed half-edges sorted by their undirected key, so neighbours are found by search.
    let mut half: Vec<(u32, u32, u32)> = Vec::with_capacity(faces.len() * 3);
    for (f, tri) in faces.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (tri[c], tri[(c + 1) % 3]);
            half.push((a.min(b), a.max(b), f as u32));
        }
    }
    half.sort_unstable();
    let neighbours = |a: u32, b: u32| {
        let key = (a.min(b), a.max(b));
        let start = half.partition_point(|h| (h.0, h.1) < key);
        half[start..]
            .iter()
            .take_while(move |h| (h.0, h.1) == key)
            .map(|h| h.2 as usize)
    };

    let mut state = vec![0u8; faces.len()]; // 0 unvisited, 1 visited
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..faces.len() {
        if state[seed] != 0 {
            continue;
        }
        state[seed] = 1;
        queue.push_back(seed);
        while let Some(f) = queue.pop_front() {
            let tri = faces[f];
            for c in 0..3 {
                let (a, b) = (tri[c], tri[(c + 1) % 3]);
                let others: Vec<usize> = neighbours(a, b).filter(|&g| g != f).collect();
                if others.len() != 1 {
                    continue; // boundary or non-manifold: reported by the topology
                }
                let g = others[0];
                let same_direction = runs(&faces[g], a, b);
                if state[g] == 0 {
                    if same_direction {
                        if !repair {
                            return Err(MeshError::InconsistentOrientation {
                                face_a: f.min(g),
                                face_b: f.max(g),
                                a,
                                b,
                            });
                        }
                        faces[g].swap(1, 2);
                    }
                    state[g] = 1;
                    queue.push_back(g);
                } else if same_direction {
                    return Err(if repair {
                        MeshError::NonOrientable { face: g }
                    } else {
                        MeshError::InconsistentOrientation {
                            face_a: f.min(g),
                            face_b: f.max(g),
                            a,
                            b,
                        }
                    });
                }
            }
        }
    }
    Ok(())
}

/// Whether the face traverses the directed edge `a -> b`.
fn runs(tri: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|c| tri[c] == a && tri[(c + 1) % 3] == b)
}

fn check_connected(topology: &Topology) -> Result<(), MeshError> {
    let n = topology.n_vertices();
    let nb = topology.vertex_neighbours();
    let mut comp = vec![u32::MAX; n];
    let mut n_components = 0u32;
    let mut first_outside = None;
    let mut stack = Vec::new();
    for s in 0..n {
        if comp[s] != u32::MAX {
            continue;
        }
        if n_components == 1 && first_outside.is_none() {
            first_outside = Some(s);
        }
        comp[s] = n_components;
        stack.push(s);
        while let Some(v) = stack.pop() {
            for &w in nb.get(v) {
                if comp[w as usize] == u32::MAX {
                    comp[w as usize] = n_components;
                    stack.push(w as usize);
                }
            }
        }
        n_components += 1;
    }
    match first_outside {
        Some(vertex) => Err(MeshError::Disconnected {
            n_components: n_components as usize,
            vertex,
        }),
        None => Ok(()),
    }
}

fn check_duplicates(positions: &[Point3<f64>], tolerance: f64) -> Result<(), MeshError> {
    if tolerance <= 0.0 {
        return Ok(());
    }
    let (mut lo, mut hi) = (positions[0].coords, positions[0].coords);
    for p in positions {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let tol = tolerance * (hi - lo).norm();
    // Sweep along x: only points within tol in x can coincide.
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_unstable_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x));
    for (s, &a) in order.iter().enumerate() {
        for &b in &order[s + 1..] {
            if positions[b].x - positions[a].x > tol {
                break;
            }
            let distance = (positions[b] - positions[a]).norm();
            if distance <= tol {
                return Err(MeshError::DuplicateVertices {
                    a: a.min(b),
                    b: a.max(b),
                    distance,
                    tolerance: tol,
                });
            }
        }
    }
    Ok(())
}
