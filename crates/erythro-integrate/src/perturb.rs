//! Deterministic symmetry breaking: a seeded small displacement of every node.

use crate::rng::SplitMix64;
use nalgebra::Point3;

/// Moves every node by `relative_amplitude * R` in a seeded random direction, where R is the
/// root-mean-square distance of the nodes from their centroid.
///
/// A perfect sphere is a stationary point (a saddle) of the membrane energy: its gradient is
/// radial, so a minimiser can converge to a smaller sphere and stop there. This displacement
/// gives the run a component along the unstable modes; the same seed gives the same
/// displacement bit for bit on every machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Displacement of each node relative to R (dimensionless), default `1e-3`.
    pub relative_amplitude: f64,
    /// Seed of the SplitMix64 generator, default `0x5eed`.
    pub seed: u64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            relative_amplitude: 1e-3,
            seed: 0x5eed,
        }
    }
}

impl Perturbation {
    /// Applies the displacement to `x` (m) in place.
    pub fn apply(&self, x: &mut [Point3<f64>]) {
        let r = rms_radius(x);
        let mut rng = SplitMix64::new(self.seed);
        for p in x.iter_mut() {
            *p += rng.unit_vector() * (self.relative_amplitude * r);
        }
    }
}

/// Root-mean-square distance of the nodes from their centroid (m), the length scale of a
/// configuration.
pub fn rms_radius(x: &[Point3<f64>]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let n = x.len() as f64;
    let c = x.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / n;
    (x.iter().map(|p| (p.coords - c).norm_squared()).sum::<f64>() / n).sqrt()
}
