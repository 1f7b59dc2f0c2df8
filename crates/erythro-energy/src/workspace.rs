//! Scratch memory of evaluations, for the fused kernel and the terms.

use crate::kernel::FusedWorkspace;

/// Scratch memory of evaluations: reuse one per thread, so that evaluations allocate
/// nothing after the first.
///
/// Made by [`crate::Model::workspace`] (sized for that model) or `Workspace::default()`
/// (sized on first use). Terms take their scratch from [`Workspace::scratch`].
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub(crate) fused: FusedWorkspace,
    scratch: Vec<f64>,
}

impl Workspace {
    pub(crate) fn with_fused(fused: FusedWorkspace) -> Self {
        Self {
            fused,
            scratch: Vec::new(),
        }
    }

    /// `n` numbers of scratch memory for one call of a term; their values are left over
    /// from earlier calls. Grows (allocates) only when `n` exceeds every earlier request.
    pub fn scratch(&mut self, n: usize) -> &mut [f64] {
        if self.scratch.len() < n {
            self.scratch.resize(n, 0.0);
        }
        &mut self.scratch[..n]
    }

    /// Total area A (m^2) of the last evaluation on the fused path that needed the faces
    /// (0 otherwise).
    pub fn last_area(&self) -> f64 {
        self.fused.area
    }

    /// Prism volume V (m^3) of the last evaluation on the fused path that needed the faces
    /// (0 otherwise).
    pub fn last_volume(&self) -> f64 {
        self.fused.volume
    }
}
