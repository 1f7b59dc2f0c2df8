//! Errors raised while building or validating a triangle mesh.

use thiserror::Error;

/// Why a set of positions and faces is not a valid membrane mesh.
///
/// Every variant names the vertex, edge or face at fault so that a user can find it in the
/// file it came from. Indices are 0-based into the positions and faces given to the
/// constructor.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// Fewer vertices or faces than the smallest closed surface (a tetrahedron) needs.
    #[error(
        "mesh too small: {n_vertices} vertices and {n_faces} faces (a closed surface needs at least 4 and 4)"
    )]
    TooSmall {
        /// Number of vertices given.
        n_vertices: usize,
        /// Number of faces given.
        n_faces: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFiniteVertex {
        /// Vertex index.
        vertex: usize,
        /// x coordinate (m).
        x: f64,
        /// y coordinate (m).
        y: f64,
        /// z coordinate (m).
        z: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {n_vertices} vertices")]
    IndexOutOfRange {
        /// Face index.
        face: usize,
        /// The offending vertex index.
        index: u32,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} repeats a vertex: {vertices:?}")]
    RepeatedIndex {
        /// Face index.
        face: usize,
        /// The face's vertices.
        vertices: [u32; 3],
    },
    /// A face has (numerically) zero area.
    #[error(
        "face {face} {vertices:?} is degenerate: area {area:.3e} m^2 against its longest edge squared {longest_edge_sq:.3e} m^2"
    )]
    DegenerateFace {
        /// Face index.
        face: usize,
        /// The face's vertices.
        vertices: [u32; 3],
        /// Its area (m^2).
        area: f64,
        /// The square of its longest edge (m^2).
        longest_edge_sq: f64,
    },
    /// A vertex is used by no face.
    #[error("vertex {vertex} is used by no face")]
    UnreferencedVertex {
        /// Vertex index.
        vertex: usize,
    },
    /// An edge is shared by more than two faces.
    #[error(
        "edge ({a}, {b}) is shared by {n_faces} faces (a 2-manifold allows 2), e.g. faces {faces:?}"
    )]
    NonManifoldEdge {
        /// First vertex of the edge.
        a: u32,
        /// Second vertex of the edge.
        b: u32,
        /// Number of faces sharing it.
        n_faces: usize,
        /// Up to three of those faces.
        faces: Vec<usize>,
    },
    /// The surface has a boundary but a closed membrane was required.
    #[error(
        "the surface is open: {n_boundary_edges} boundary edges, the first ({a}, {b}) of face {face}"
    )]
    OpenSurface {
        /// Number of edges used by only one face.
        n_boundary_edges: usize,
        /// First vertex of the first boundary edge.
        a: u32,
        /// Second vertex of the first boundary edge.
        b: u32,
        /// The face that owns it.
        face: usize,
    },
    /// Two faces sharing an edge traverse it in the same direction.
    #[error(
        "faces {face_a} and {face_b} traverse their shared edge ({a}, {b}) in the same direction: orientation is inconsistent"
    )]
    InconsistentOrientation {
        /// First face.
        face_a: usize,
        /// Second face.
        face_b: usize,
        /// First vertex of the shared edge.
        a: u32,
        /// Second vertex of the shared edge.
        b: u32,
    },
    /// The surface cannot be oriented at all (a Moebius-like surface).
    #[error("the surface is not orientable: face {face} cannot be given a consistent orientation")]
    NonOrientable {
        /// A face where the contradiction was found.
        face: usize,
    },
    /// The faces are ordered clockwise seen from outside (negative enclosed volume).
    #[error(
        "faces are oriented inward (enclosed volume {volume:e} m^3 is negative); call orient_outward() or enable repair"
    )]
    InwardOrientation {
        /// The signed enclosed volume (m^3).
        volume: f64,
    },
    /// Two distinct vertices sit at the same place.
    #[error("vertices {a} and {b} coincide (distance {distance:e} m, tolerance {tolerance:e} m)")]
    DuplicateVertices {
        /// First vertex.
        a: usize,
        /// Second vertex.
        b: usize,
        /// Their distance (m).
        distance: f64,
        /// The tolerance used (m).
        tolerance: f64,
    },
    /// The faces form more than one connected surface.
    #[error(
        "the mesh has {n_components} connected components; vertex {vertex} is not connected to vertex 0"
    )]
    Disconnected {
        /// Number of components.
        n_components: usize,
        /// A vertex outside the component of vertex 0.
        vertex: usize,
    },
    /// The Euler characteristic V - E + F is not that of a sphere.
    #[error(
        "Euler characteristic V - E + F = {n_vertices} - {n_edges} + {n_faces} = {chi}, a closed membrane (genus 0) needs 2"
    )]
    EulerCharacteristic {
        /// V - E + F.
        chi: i64,
        /// Number of vertices.
        n_vertices: usize,
        /// Number of edges.
        n_edges: usize,
        /// Number of faces.
        n_faces: usize,
    },
    /// A new set of positions does not match the mesh.
    #[error("expected {expected} positions, got {got}")]
    PositionCount {
        /// Number of vertices of the mesh.
        expected: usize,
        /// Number of positions given.
        got: usize,
    },
    /// A parameter given to a generator or a measurement is impossible.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
}
