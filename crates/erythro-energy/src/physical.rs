//! Physical moduli (shear modulus mu, bending rigidity kappa) and the paper's discrete
//! constants K_S and K_B: the mappings both ways.
//!
//! The paper's Table 1 gives discrete constants, not physical moduli. For a triangulated
//! network of rest edge length a (m) the continuum limit gives:
//!
//! - **Shear modulus.** A network of harmonic springs E = 1/2 K_S sum (L - L0)^2 on an
//!   equilateral triangular lattice has the in-plane shear modulus mu = sqrt(3) K_S / 4
//!   (Seung & Nelson 1988; Dao, Li & Suresh 2006), at any a: `K_S = 4 mu / sqrt(3)`.
//! - **Bending rigidity.** At small angles the paper's Eq 5 is
//!   E_B = 1/2 K_B sum L tan^2(theta / 2) ~ K_B / 8 sum L theta^2. On an equilateral lattice
//!   on a sphere of radius R the angle across an edge is theta = d / R, with d = a / sqrt(3)
//!   the distance between the centroids of its two faces, and there are 3 edges per vertex
//!   of area sqrt(3) a^2 / 2, so sum L theta^2 = (8 pi / sqrt(3)) a and E_B = pi K_B a /
//!   sqrt(3). Helfrich's sphere has 8 pi kappa, so `kappa = K_B a / (8 sqrt(3))` and
//!   `K_B = 8 sqrt(3) kappa / a`: the dihedral constant must grow as 1 / a, as sqrt(N), for
//!   the same membrane.
//!
//! Verified numerically (`tests/physical.rs`): on geodesic spheres of 642 to 10,242 nodes
//! the dihedral energy with K_B from kappa is 8 pi kappa within 1.4 %, and a sheared and a
//! stretched patch of the harmonic network give mu within 2 %. On the near-uniform spheres
//! (`uniform_sphere`, with five- and seven-fold vertices) the dihedral energy is 5 to 9 %
//! above 8 pi kappa: the dihedral form depends on the mesh's regularity; Helfrich's
//! ([`crate::Helfrich`]) does not.

/// K_S (N/m) of the harmonic spring network with shear modulus `mu` (N/m):
/// `K_S = 4 mu / sqrt(3)`.
pub fn k_s_from_mu(mu: f64) -> f64 {
    4.0 * mu / 3f64.sqrt()
}

/// The shear modulus mu (N/m) of the harmonic spring network of constant `k_s` (N/m):
/// `mu = sqrt(3) K_S / 4`.
pub fn mu_from_k_s(k_s: f64) -> f64 {
    3f64.sqrt() * k_s / 4.0
}

/// K_B (N) of the paper's dihedral bending (Eq 5) for bending rigidity `kappa` (J) on a
/// mesh of mean rest edge length `edge` (m): `K_B = 8 sqrt(3) kappa / a`.
pub fn k_b_from_kappa(kappa: f64, edge: f64) -> f64 {
    8.0 * 3f64.sqrt() * kappa / edge
}

/// The bending rigidity kappa (J) of the paper's dihedral constant `k_b` (N) on a mesh of
/// mean rest edge length `edge` (m): `kappa = K_B a / (8 sqrt(3))`.
pub fn kappa_from_k_b(k_b: f64, edge: f64) -> f64 {
    k_b * edge / (8.0 * 3f64.sqrt())
}

/// The mean of rest edge lengths `l` (m), such as [`crate::ReferenceState::edge_lengths`]: the
/// length scale a of the mappings (0 for no edges).
pub fn mean_edge(l: &[f64]) -> f64 {
    l.iter().sum::<f64>() / l.len().max(1) as f64
}
