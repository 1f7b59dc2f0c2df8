//! erythro: the three-dimensional geometry of the red blood cell membrane and the mechanics
//! behind it.
//!
//! This facade re-exports the workspace crates so that one dependency brings them all:
//! [`mesh`] (triangle meshes, generators, measurement), [`energy`] (the membrane model),
//! [`integrate`] (dynamics and minimisers) and [`io`] (file formats). It also holds the
//! [`scene`]s and the [`form`](mod@form) pipeline behind `erythro form`.
//!
//! ```
//! use erythro::energy::{Model, Moduli};
//! use erythro::mesh::{generate::uniform_sphere, measure::measure};
//! use erythro::mesh::nalgebra::Vector3;
//!
//! let sphere = uniform_sphere(774, 3.27e-6)?;           // m
//! let model = Model::new(&sphere, Moduli::paper())?;     // the sphere is the reference state
//! let mut ws = model.workspace();
//! let mut grad = vec![Vector3::zeros(); model.n_vertices()];
//! let ev = model.energy_and_gradient_into(sphere.positions(), &mut grad, &mut ws); // J, J/m
//! assert!(ev.energies.total() > 0.0);
//! let shape = measure(&sphere)?;
//! assert!((shape.reduced_volume - 1.0).abs() < 0.01);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use erythro_energy as energy;
pub use erythro_integrate as integrate;
pub use erythro_io as io;
pub use erythro_mesh as mesh;

pub mod scene;

pub use scene::{Scene, SceneError};

pub mod form;
pub mod physics;

pub use form::{FormError, Summary, form};
