//! Triangle meshes of closed membranes: validation, topology, sphere generators, COMSOL
//! import and shape measurement.
//!
//! Every length is in metres. A [`TriMesh`] can only be made by a fallible constructor
//! that checks it is a closed, outward, connected genus-0 2-manifold, so downstream code
//! (energies, integrators, writers) can rely on it. Its [`Topology`] (edges, hinges, vertex
//! adjacency) is built once, by that constructor.
//!
//! - [`generate`]: [`uniform_sphere`] (exact node count, near-uniform triangles: the paper's
//!   774-node sphere), [`geodesic`] (icosahedral, any Goldberg-Coxeter pair) and
//!   [`evans_fung`] (the 1972 biconcave disc).
//! - [`measure`](mod@measure): area, volume, reduced volume, principal frame, diameter,
//!   thicknesses, biconcavity and the distance to the Evans-Fung profile.
//!
//! The paper's sphere, measured, and the Evans-Fung disc it should relax towards:
//!
//! ```
//! use erythro_mesh::{EvansFung, evans_fung, measure, uniform_sphere};
//! let sphere = uniform_sphere(774, 3.27e-6)?;
//! assert_eq!((sphere.n_vertices(), sphere.n_faces()), (774, 1544));
//! assert_eq!(sphere.topology().n_edges(), 2316);
//! let s = measure(&sphere)?;
//! assert!((s.reduced_volume - 1.0).abs() < 0.01);
//! assert!(!s.biconcave);
//!
//! let disc = evans_fung(774, &EvansFung::evans_fung_1972())?;
//! let d = measure(&disc)?;
//! assert!(d.biconcave);
//! assert!((d.diameter - 7.82e-6).abs() < 0.05e-6);
//! assert!((d.reduced_volume - 0.644).abs() < 0.01);
//! # Ok::<(), erythro_mesh::MeshError>(())
//! ```
//!
//! A mesh of your own is validated on construction:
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
pub mod generate;
pub mod measure;
pub mod topology;
pub mod trimesh;

pub use error::MeshError;
pub use generate::{
    EvansFung, EvansFungMapping, evans_fung, geodesic, map_to_evans_fung, uniform_sphere,
};
pub use measure::{MeasureOptions, Shape, ThicknessProfile, measure, measure_with};
pub use nalgebra;
pub use topology::{Adjacency, Hinge, NO_FACE, Topology};
pub use trimesh::{MeshOptions, TriMesh, signed_volume};
