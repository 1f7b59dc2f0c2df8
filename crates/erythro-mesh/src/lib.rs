//! Triangle meshes of closed membranes: validation, topology, sphere generators, COMSOL
//! import and shape measurement.
//!
//! Every length is in metres. A [`TriMesh`] can only be made by a fallible constructor
//! that checks it is a closed, outward, connected genus-0 2-manifold, so downstream code
//! (energies, integrators, writers) can rely on it.
//!
//! ```
//! use erythro_mesh::TriMesh;
//! use erythro_mesh::nalgebra::Point3;
//! // An octahedron of radius 1 um.
//! let r = 1e-6;
//! let p = vec![
//!     Point3::new(r, 0.0, 0.0), Point3::new(-r, 0.0, 0.0),
//!     Point3::new(0.0, r, 0.0), Point3::new(0.0, -r, 0.0),
//!     Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r),
//! ];
//! let f = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let mesh = TriMesh::new(p, f)?;
//! assert_eq!(mesh.topology().n_edges(), 12);
//! assert_eq!(mesh.topology().hinges().len(), 12);
//! # Ok::<(), erythro_mesh::MeshError>(())
//! ```

pub mod comsol;
pub mod error;
pub mod topology;
pub mod trimesh;

pub use error::MeshError;
pub use nalgebra;
pub use topology::{Adjacency, Hinge, NO_FACE, Topology};
pub use trimesh::{MeshOptions, TriMesh, signed_volume};
