//! What one evaluation returns: per-term energies and a status.

/// Per-term energies (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TermEnergies {
    /// Stretching energy E_S (J), Eq 1.
    pub e_s: f64,
    /// Bending energy E_B (J), Eq 5.
    pub e_b: f64,
    /// Global area energy E_A (J), Eq 7.
    pub e_area: f64,
    /// Local area energy E_a (J), Eq 8.
    pub e_local: f64,
    /// Volume energy E_V (J), Eq 10.
    pub e_v: f64,
}

impl TermEnergies {
    /// Total energy E_S + E_B + E_A + E_a + E_V (J).
    pub fn total(&self) -> f64 {
        self.e_s + self.e_b + self.e_area + self.e_local + self.e_v
    }

    /// The energies with the paper's names, in the order S, B, A, a, V.
    pub fn named(&self) -> [(&'static str, f64); 5] {
        [
            ("E_S", self.e_s),
            ("E_B", self.e_b),
            ("E_A", self.e_area),
            ("E_a", self.e_local),
            ("E_V", self.e_v),
        ]
    }
}

/// Outcome of one evaluation: kernels never fail or panic on geometry; problems come back here.
///
/// When the status is not [`Status::Ok`] every returned number is still finite unless the
/// status is [`Status::NonFinite`], but it is not the model's value: stop or step back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    /// The energies and the gradient are valid.
    Ok,
    /// Hinge `hinge` (index into `Topology::hinges`) has n1.n2 <= -1 + tol: bending diverges.
    ///
    /// The reported hinge is the most folded one; `cos` is its n1.n2.
    FoldedHinge {
        /// Hinge index into `Topology::hinges`.
        hinge: usize,
        /// Its cosine n1.n2.
        cos: f64,
    },
    /// Face `face` has (near) zero area: its normal is undefined.
    DegenerateFace {
        /// Face index.
        face: usize,
    },
    /// The energy or a gradient entry is NaN or infinite.
    NonFinite,
}

impl Status {
    /// `true` for [`Status::Ok`].
    pub fn is_ok(&self) -> bool {
        matches!(self, Status::Ok)
    }
}

/// Result of one evaluation of a [`crate::Model`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Per-term energies (J); disabled terms are `0`.
    pub energies: TermEnergies,
    /// Whether the numbers are valid.
    pub status: Status,
}
