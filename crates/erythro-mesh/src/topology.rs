//! Connectivity of a triangle mesh, computed once: edges, hinges and vertex adjacency.

/// Marker for "no face" in [`Topology::edge_faces`] (the far side of a boundary edge).
pub const NO_FACE: u32 = u32::MAX;

/// A hinge: an interior edge `(i, j)` with the faces `(i, j, k)` and `(j, i, l)` on its two sides.
///
/// Both faces are counter-clockwise seen from outside, so `n1 = (j - i) x (k - i)` and
/// `n2 = (i - j) x (l - j)` are outward normals. This is the `IJK` / `JIL` pair of the
/// paper's Eq 5 that the bending energy needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Hinge {
    /// The edge's first vertex.
    pub i: u32,
    /// The edge's second vertex.
    pub j: u32,
    /// The vertex opposite the edge in face `(i, j, k)`.
    pub k: u32,
    /// The vertex opposite the edge in face `(j, i, l)`.
    pub l: u32,
}

/// Compressed (CSR) adjacency lists: the items of entry `v` are `items[offsets[v]..offsets[v + 1]]`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Adjacency {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Adjacency {
    fn from_pairs(n: usize, pairs: &mut [(u32, u32)]) -> Self {
        pairs.sort_unstable();
        let mut offsets = vec![0u32; n + 1];
        for &(v, _) in pairs.iter() {
            offsets[v as usize + 1] += 1;
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let items = pairs.iter().map(|&(_, x)| x).collect();
        Self { offsets, items }
    }

    /// The items of entry `v`.
    pub fn get(&self, v: usize) -> &[u32] {
        &self.items[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// Number of entries.
    pub fn n_entries(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The offsets array (length `n_entries + 1`).
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// All items, entry after entry.
    pub fn items(&self) -> &[u32] {
        &self.items
    }
}

/// Edges, hinges and adjacency of a triangle mesh.
///
/// Built once from the faces (see [`Topology::new`]) and never inside a force loop.
/// Edges are unique and undirected, stored with the smaller index first and sorted, so the
/// same faces always give the same edge order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    n_vertices: usize,
    edges: Vec<[u32; 2]>,
    edge_faces: Vec<[u32; 2]>,
    face_edges: Vec<[u32; 3]>,
    hinges: Vec<Hinge>,
    hinge_edges: Vec<u32>,
    boundary_edges: Vec<u32>,
    vertex_faces: Adjacency,
    vertex_neighbours: Adjacency,
}

/// What [`Topology::from_faces`] found wrong with the edge structure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum EdgeDefect {
    /// Edge `(a, b)` is shared by these faces (more than two).
    NonManifold { a: u32, b: u32, faces: Vec<usize> },
}

impl EdgeDefect {
    pub(crate) fn into_error(self) -> crate::MeshError {
        match self {
            EdgeDefect::NonManifold { a, b, faces } => crate::MeshError::NonManifoldEdge {
                a,
                b,
                n_faces: faces.len(),
                faces: faces.into_iter().take(3).collect(),
            },
        }
    }
}

impl Topology {
    /// Builds the topology of consistently oriented `faces` over `n_vertices` vertices.
    ///
    /// Checks that every index is in range and every edge has at most two faces
    /// ([`crate::MeshError::IndexOutOfRange`], [`crate::MeshError::NonManifoldEdge`]); the
    /// rest of the validation is [`crate::TriMesh`]'s.
    pub fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, crate::MeshError> {
        for (f, tri) in faces.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= n_vertices) {
                return Err(crate::MeshError::IndexOutOfRange {
                    face: f,
                    index,
                    n_vertices,
                });
            }
        }
        Self::from_faces(n_vertices, faces).map_err(EdgeDefect::into_error)
    }

    /// Builds the topology of `faces` over `n_vertices` vertices.
    ///
    /// The faces must index existing vertices and be consistently oriented for the hinges to
    /// be meaningful; [`crate::TriMesh`] checks both before it calls this. An edge shared by
    /// more than two faces is reported as an error.
    pub(crate) fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, EdgeDefect> {
        // Half-edges keyed by their sorted vertex pair; sorting groups the two halves of an edge.
        let mut half: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(faces.len() * 3);
        for (f, tri) in faces.iter().enumerate() {
            for c in 0..3 {
                let (a, b) = (tri[c], tri[(c + 1) % 3]);
                half.push((a.min(b), a.max(b), f as u32, c as u8));
            }
        }
        half.sort_unstable();

        let mut edges = Vec::with_capacity(half.len() / 2 + 1);
        let mut edge_faces = Vec::with_capacity(half.len() / 2 + 1);
        let mut face_edges = vec![[0u32; 3]; faces.len()];
        let mut hinges = Vec::with_capacity(half.len() / 2 + 1);
        let mut hinge_edges = Vec::with_capacity(half.len() / 2 + 1);
        let mut boundary_edges = Vec::new();

        let mut s = 0;
        while s < half.len() {
            let (a, b) = (half[s].0, half[s].1);
            let mut e = s + 1;
            while e < half.len() && half[e].0 == a && half[e].1 == b {
                e += 1;
            }
            let group = &half[s..e];
            if group.len() > 2 {
                return Err(EdgeDefect::NonManifold {
                    a,
                    b,
                    faces: group.iter().map(|h| h.2 as usize).collect(),
                });
            }
            let edge_idx = edges.len() as u32;
            edges.push([a, b]);
            for h in group {
                face_edges[h.2 as usize][h.3 as usize] = edge_idx;
            }
            if group.len() == 2 {
                // Orient the hinge so that face 1 runs i -> j.
                let (f1, c1) = (group[0].2, group[0].3 as usize);
                let (f2, c2) = (group[1].2, group[1].3 as usize);
                let t1 = faces[f1 as usize];
                let t2 = faces[f2 as usize];
                let (fa, ca, ta, fb, cb, tb) = if t1[c1] == a {
                    (f1, c1, t1, f2, c2, t2)
                } else {
                    (f2, c2, t2, f1, c1, t1)
                };
                let i = ta[ca];
                let j = ta[(ca + 1) % 3];
                let k = ta[(ca + 2) % 3];
                let l = tb[(cb + 2) % 3];
                edge_faces.push([fa, fb]);
                hinges.push(Hinge { i, j, k, l });
                hinge_edges.push(edge_idx);
            } else {
                edge_faces.push([group[0].2, NO_FACE]);
                boundary_edges.push(edge_idx);
            }
            s = e;
        }

        let mut vf: Vec<(u32, u32)> = Vec::with_capacity(faces.len() * 3);
        for (f, tri) in faces.iter().enumerate() {
            for &v in tri {
                vf.push((v, f as u32));
            }
        }
        let vertex_faces = Adjacency::from_pairs(n_vertices, &mut vf);
        let mut vn: Vec<(u32, u32)> = Vec::with_capacity(edges.len() * 2);
        for &[a, b] in &edges {
            vn.push((a, b));
            vn.push((b, a));
        }
        let vertex_neighbours = Adjacency::from_pairs(n_vertices, &mut vn);

        Ok(Self {
            n_vertices,
            edges,
            edge_faces,
            face_edges,
            hinges,
            hinge_edges,
            boundary_edges,
            vertex_faces,
            vertex_neighbours,
        })
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of unique edges.
    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }

    /// Unique undirected edges `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// For each edge, its two faces; the second is [`NO_FACE`] on a boundary edge.
    ///
    /// For an interior edge the first face is the one that runs `a -> b` or, when the hinge
    /// orientation says so, `i -> j` of [`Topology::hinges`].
    pub fn edge_faces(&self) -> &[[u32; 2]] {
        &self.edge_faces
    }

    /// For each face, the edge indices of its sides `(v0, v1)`, `(v1, v2)`, `(v2, v0)`.
    pub fn face_edges(&self) -> &[[u32; 3]] {
        &self.face_edges
    }

    /// One hinge per interior edge, in edge order.
    pub fn hinges(&self) -> &[Hinge] {
        &self.hinges
    }

    /// For each hinge, the index of its edge in [`Topology::edges`].
    pub fn hinge_edges(&self) -> &[u32] {
        &self.hinge_edges
    }

    /// Indices of the edges that have only one face (empty for a closed surface).
    pub fn boundary_edges(&self) -> &[u32] {
        &self.boundary_edges
    }

    /// Faces around each vertex.
    pub fn vertex_faces(&self) -> &Adjacency {
        &self.vertex_faces
    }

    /// Neighbours of each vertex (the other ends of its edges), sorted.
    pub fn vertex_neighbours(&self) -> &Adjacency {
        &self.vertex_neighbours
    }

    /// `true` when every edge has two faces.
    pub fn is_closed(&self) -> bool {
        self.boundary_edges.is_empty()
    }

    /// Euler characteristic `V - E + F`.
    pub fn euler_characteristic(&self, n_faces: usize) -> i64 {
        self.n_vertices as i64 - self.edges.len() as i64 + n_faces as i64
    }
}
