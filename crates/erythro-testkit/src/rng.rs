//! SplitMix64, a seeded generator for reproducible test inputs, and seeded perturbations.
//!
//! Written here rather than taken from `rand`: a test's perturbed mesh must stay the same bit
//! for bit across dependency upgrades.

use erythro_mesh::TriMesh;
use erythro_mesh::nalgebra::{Point3, Vector3};
use std::ops::Range;

/// SplitMix64 (Steele, Lea and Flood 2014): 64 bits of state, one add and two multiplies
/// per number.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), on the grid of 2^-53.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }

    /// Uniform in `range` (`-a..a`, say).
    pub fn uniform(&mut self, range: Range<f64>) -> f64 {
        range.start + (range.end - range.start) * self.next_f64()
    }
}

/// The positions of `mesh` with every coordinate moved by a seeded uniform amount in
/// [-`amplitude_m`, `amplitude_m`) (m).
pub fn perturbed(mesh: &TriMesh, amplitude_m: f64, seed: u64) -> Vec<Point3<f64>> {
    let mut rng = SplitMix64::new(seed);
    mesh.positions()
        .iter()
        .map(|p| p + Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * amplitude_m)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sequence_is_splitmix64() {
        // The first outputs for seed 0 of the reference implementation (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn ranges_are_respected() {
        let mut r = SplitMix64::new(42);
        for _ in 0..10_000 {
            let (u, s, w) = (r.next_f64(), r.symmetric(), r.uniform(-3.0..5.0));
            assert!((0.0..1.0).contains(&u) && (-1.0..1.0).contains(&s));
            assert!((-3.0..5.0).contains(&w));
        }
    }
}
