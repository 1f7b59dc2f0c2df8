//! What one evaluation returns: per-term energies and a status.

/// The most terms a [`crate::Model`] holds: the capacity of [`TermEnergies`], which stays
/// `Copy` and allocation-free so that every history row can keep one.
pub const MAX_TERMS: usize = 16;

/// Per-term energies (J), in the order of the model's terms ([`crate::Model::terms`]).
///
/// The names are the model's ([`crate::Model::term_names`], [`crate::Model::named`]); this
/// type holds only the numbers, so that it is `Copy` and costs no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermEnergies {
    len: u8,
    values: [f64; MAX_TERMS],
}

impl Default for TermEnergies {
    fn default() -> Self {
        Self::zeros(0)
    }
}

impl TermEnergies {
    /// `n` energies of 0 J. Panics when `n` exceeds [`MAX_TERMS`].
    pub fn zeros(n: usize) -> Self {
        assert!(n <= MAX_TERMS, "at most {MAX_TERMS} energy terms, not {n}");
        Self {
            len: n as u8,
            values: [0.0; MAX_TERMS],
        }
    }

    /// Total energy, the sum of the terms (J).
    pub fn total(&self) -> f64 {
        self.as_slice().iter().sum()
    }

    /// The energies (J), in term order.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len as usize]
    }

    /// The energies (J), in term order, to write into.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values[..self.len as usize]
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// `true` for a model without terms.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The energy of term `i` (J). Panics when `i` is out of range.
    pub fn get(&self, i: usize) -> f64 {
        self.as_slice()[i]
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

    /// The first of two statuses that is not `Ok` (`self` when both are).
    pub fn and(self, other: Status) -> Status {
        if self.is_ok() { other } else { self }
    }
}

/// Result of one evaluation of a [`crate::Model`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Per-term energies (J), in the model's term order.
    pub energies: TermEnergies,
    /// Whether the numbers are valid.
    pub status: Status,
}
