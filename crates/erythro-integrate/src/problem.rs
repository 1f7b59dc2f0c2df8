//! The problem an integrator or minimiser works on: energy and gradient over node positions.

use nalgebra::{Point3, Vector3};
use std::fmt;

/// An energy with its per-term breakdown.
///
/// `total` is in joules; `terms` is whatever breakdown the problem offers (for the membrane
/// model, [`erythro_energy::TermEnergies`]; `()` for a problem without terms).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy<T> {
    /// Total energy E (J).
    pub total: f64,
    /// Per-term energies (J).
    pub terms: T,
}

/// Why an evaluation could not give a usable energy or gradient at a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EvalFailure {
    /// The energy or a gradient entry is NaN or infinite.
    NonFinite,
    /// Hinge `hinge` (index into the topology's hinges) folded flat onto itself: its two
    /// normals satisfy `n1 . n2 = cos` close to -1, where the bending energy diverges.
    FoldedHinge {
        /// Index of the hinge.
        hinge: usize,
        /// Cosine of the angle between the two face normals.
        cos: f64,
    },
    /// Face `face` has (nearly) zero area, so its normal is undefined.
    DegenerateFace {
        /// Index of the face.
        face: usize,
    },
}

impl fmt::Display for EvalFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "non-finite energy or force"),
            Self::FoldedHinge { hinge, cos } => {
                write!(f, "hinge {hinge} folded (n1.n2 = {cos:.6})")
            }
            Self::DegenerateFace { face } => write!(f, "face {face} degenerate (zero area)"),
        }
    }
}

/// An energy over node positions, with its gradient.
///
/// Gradients are dE/dx (J/m) per node and are overwritten, never added to; forces are
/// `-gradient`. Methods take `&mut self` so an implementation can keep scratch memory.
/// Implementations must not panic on bad configurations: they return an [`EvalFailure`].
pub trait Problem {
    /// Per-term energies reported with the total (use `()` when there are none).
    type Terms: Copy + fmt::Debug + Default + PartialEq;

    /// Number of nodes.
    fn n_vertices(&self) -> usize;

    /// Writes the gradient dE/dx (J/m) at `x` (m) into `grad`.
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure>;

    /// The energy at `x` and its gradient, written into `grad`. The default evaluates the
    /// two separately; override it when one pass can share work between them.
    fn energy_and_gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<Energy<Self::Terms>, EvalFailure> {
        self.gradient_into(x, grad)?;
        self.energy(x)
    }

    /// The energy at `x`.
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<Self::Terms>, EvalFailure>;

    /// A typical distance between neighbouring nodes (m), the scale of the largest move per
    /// step of the time steppers and FIRE (see [`crate::MethodSettings::max_move`]). `None`
    /// (the default) when the problem has no such scale: then moves are not limited.
    fn length_scale(&self) -> Option<f64> {
        None
    }

    /// The graph of nodes coupled by the energy (mesh edges `[a, b]`), from which L-BFGS
    /// builds its preconditioner ([`crate::LbfgsParams::preconditioner`]). `None` (the
    /// default) when there is none.
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        None
    }

    /// A global stiff mode of the energy at `x`: writes its unit direction (dimensionless,
    /// 3N components) into `mode` and returns its stiffness `mode.H mode` (N/m), for a
    /// term whose Hessian is dominated by a rank-one part `k u u^T` spread over the whole
    /// mesh, which a sparse preconditioner cannot represent (the paper model's global area
    /// constraint, Eq 7: `K_A / A0 grad A grad A^T`). L-BFGS adds it to its preconditioner
    /// ([`crate::LbfgsParams::global_mode`]). `None` (the default) when there is none or it
    /// vanishes at `x`.
    fn global_mode_into(&mut self, _x: &[Point3<f64>], _mode: &mut [Vector3<f64>]) -> Option<f64> {
        None
    }
}

impl<P: Problem + ?Sized> Problem for &mut P {
    type Terms = P::Terms;
    fn n_vertices(&self) -> usize {
        (**self).n_vertices()
    }
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        (**self).gradient_into(x, grad)
    }
    fn energy_and_gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<Energy<Self::Terms>, EvalFailure> {
        (**self).energy_and_gradient_into(x, grad)
    }
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<Self::Terms>, EvalFailure> {
        (**self).energy(x)
    }
    fn length_scale(&self) -> Option<f64> {
        (**self).length_scale()
    }
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        (**self).graph_edges()
    }
    fn global_mode_into(&mut self, x: &[Point3<f64>], mode: &mut [Vector3<f64>]) -> Option<f64> {
        (**self).global_mode_into(x, mode)
    }
}

/// Counts the evaluations of the problem it wraps (the driver's bookkeeping).
#[derive(Debug)]
pub struct Counting<P> {
    inner: P,
    /// Gradient evaluations (with or without the energy).
    pub n_gradient: u64,
    /// Energy-only evaluations.
    pub n_energy: u64,
}

impl<P> Counting<P> {
    /// Wraps `inner` with zero counts.
    pub fn new(inner: P) -> Self {
        Self {
            inner,
            n_gradient: 0,
            n_energy: 0,
        }
    }

    /// The wrapped problem.
    pub fn into_inner(self) -> P {
        self.inner
    }
}

impl<P: Problem> Problem for Counting<P> {
    type Terms = P::Terms;
    fn n_vertices(&self) -> usize {
        self.inner.n_vertices()
    }
    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        self.n_gradient += 1;
        self.inner.gradient_into(x, grad)
    }
    fn energy_and_gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<Energy<Self::Terms>, EvalFailure> {
        self.n_gradient += 1;
        self.inner.energy_and_gradient_into(x, grad)
    }
    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<Self::Terms>, EvalFailure> {
        self.n_energy += 1;
        self.inner.energy(x)
    }
    fn length_scale(&self) -> Option<f64> {
        self.inner.length_scale()
    }
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        self.inner.graph_edges()
    }
    fn global_mode_into(&mut self, x: &[Point3<f64>], mode: &mut [Vector3<f64>]) -> Option<f64> {
        self.inner.global_mode_into(x, mode)
    }
}

/// The positions as one flat slice `[x0, y0, z0, x1, ...]` (m), without copying.
pub fn as_flat(x: &[Point3<f64>]) -> &[f64] {
    bytemuck::cast_slice(x)
}

/// The positions as one flat mutable slice, without copying.
pub fn as_flat_mut(x: &mut [Point3<f64>]) -> &mut [f64] {
    bytemuck::cast_slice_mut(x)
}

/// Vectors (gradients, velocities, directions) as one flat slice, without copying.
pub fn vectors_as_flat(v: &[Vector3<f64>]) -> &[f64] {
    bytemuck::cast_slice(v)
}

/// Vectors as one flat mutable slice, without copying.
pub fn vectors_as_flat_mut(v: &mut [Vector3<f64>]) -> &mut [f64] {
    bytemuck::cast_slice_mut(v)
}

/// Largest and mean node force magnitude |F_i| (N) of a gradient. The sum of the |F_i| runs
/// in eight lanes (the fixed order of `blas.rs`), so that it does not wait on one add per
/// node.
pub fn force_stats(grad: &[Vector3<f64>]) -> (f64, f64) {
    let (max, sum) = crate::blas::norm_stats(vectors_as_flat(grad));
    let mean = if grad.is_empty() {
        0.0
    } else {
        sum / grad.len() as f64
    };
    (max, mean)
}

/// `true` when every entry is finite (without an early exit, so that it vectorises: the
/// driver checks every state).
pub(crate) fn all_finite(a: &[f64]) -> bool {
    a.iter().fold(true, |ok, v| ok & v.is_finite())
}
