//! erythro: the three-dimensional geometry of the red blood cell membrane and the mechanics
//! behind it.
//!
//! This facade re-exports the workspace crates so that one dependency brings them all:
//! [`mesh`] (triangle meshes, generators, measurement), [`energy`] (the membrane model),
//! [`integrate`] (dynamics and minimisers) and [`io`] (file formats).

pub use erythro_energy as energy;
pub use erythro_integrate as integrate;
pub use erythro_io as io;
pub use erythro_mesh as mesh;

pub mod scene;

pub use scene::{Scene, SceneError};

pub mod form;

pub use form::{FormError, Summary, form};
