//! Test scaffolding shared by erythro's test suites; a dev-dependency only, never published.
//!
//! - [`octahedron`] and [`octahedron_parts`]: the smallest regular closed mesh, outward.
//! - [`read_nodes_faces`]: a mesh from `nodes.txt` (x y z per line, m) and `faces.txt`
//!   (i j k per line, 0-based), the layout of the oracle data.
//! - [`SplitMix64`] and [`perturbed`]: reproducible random numbers and displaced meshes.
//! - [`workspace_root`], [`shared_dir`], [`require_data`]: test data beside the checkout,
//!   whose absence skips a test loudly, or fails it under `CI=true`.
//! - `Bowl` (feature `integrate`): a quadratic bowl, an `erythro_integrate::Problem` with a
//!   known minimum and spectrum.
//!
//! ```
//! use erythro_testkit::{SplitMix64, octahedron, perturbed};
//! let mesh = octahedron(3.27e-6);
//! assert_eq!((mesh.n_vertices(), mesh.n_faces()), (6, 8));
//! // The same seed gives the same displacement, bit for bit.
//! let a = perturbed(&mesh, 1e-8, 7);
//! assert_eq!(a, perturbed(&mesh, 1e-8, 7));
//! let moved = a.iter().zip(mesh.positions()).map(|(p, q)| (p - q).amax()).fold(0.0, f64::max);
//! assert!(moved > 0.0 && moved <= 1e-8);
//! let u = SplitMix64::new(1).next_f64();
//! assert!((0.0..1.0).contains(&u));
//! ```

#[cfg(feature = "integrate")]
mod bowl;
mod data;
mod mesh;
mod rng;

#[cfg(feature = "integrate")]
pub use bowl::Bowl;
pub use data::{on_ci, require_data, shared_dir, shared_path, skip_or_fail, workspace_root};
pub use mesh::{
    DataError, octahedron, octahedron_parts, read_faces, read_nodes_faces, read_points, read_rows,
};
pub use rng::{SplitMix64, perturbed};

/// The radius R of the paper's initial sphere (m), 3.27 um.
pub const R: f64 = 3.27e-6;
