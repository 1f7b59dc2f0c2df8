//! A small seeded generator (SplitMix64) for reproducible perturbations and probe vectors.
//!
//! Written here rather than taken from `rand` because its output must never change with a
//! dependency upgrade: the perturbed starting mesh of a documented run has to be
//! reproducible bit for bit from its seed.

/// SplitMix64 (Steele, Lea and Flood 2014).
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [-1, 1).
    pub(crate) fn symmetric(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }

    /// A unit vector uniform on the sphere.
    pub(crate) fn unit_vector(&mut self) -> nalgebra::Vector3<f64> {
        let z = self.symmetric();
        let phi = std::f64::consts::TAU * self.next_f64();
        let r = (1.0 - z * z).max(0.0).sqrt();
        nalgebra::Vector3::new(r * phi.cos(), r * phi.sin(), z)
    }
}
