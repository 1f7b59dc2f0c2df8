//! Mesh generators: geodesic and near-uniform spheres, and the Evans-Fung biconcave disc.
//!
//! Every generator returns a validated, outward [`crate::TriMesh`] and is deterministic: the
//! same inputs give the same bits.

mod evans_fung;
mod geodesic;
pub(crate) mod hull;
mod sphere;

pub use evans_fung::{EvansFung, EvansFungMapping, evans_fung, map_to_evans_fung};
pub use geodesic::geodesic;
pub use sphere::{RELAX_ITERATIONS, uniform_sphere};

use crate::error::MeshError;

fn check_radius(radius: f64) -> Result<(), MeshError> {
    if radius.is_finite() && radius > 0.0 {
        Ok(())
    } else {
        Err(MeshError::InvalidParameter {
            name: "radius",
            value: radius.to_string(),
            reason: "the radius must be finite and positive (m)".into(),
        })
    }
}
