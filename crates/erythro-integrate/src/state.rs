//! The iteration state a solver advances: positions, velocities, gradient, counters.

use crate::blas;
use crate::problem::{Energy, force_stats, vectors_as_flat};
use nalgebra::{Point3, Vector3};

/// The state of a run, separate from the solver (which holds only its own memory).
///
/// Invariant after [`crate::Solver::init`] and every [`crate::Solver::next_iter`]: `grad` is
/// the gradient at `x`, and `energy` is `Some` only when it was evaluated at this `x`.
#[derive(Debug, Clone)]
pub struct State<T> {
    /// Node positions x (m).
    pub x: Vec<Point3<f64>>,
    /// Node velocities v (m/s); zero for the minimisers.
    pub v: Vec<Vector3<f64>>,
    /// Gradient dE/dx at `x` (J/m = N); the force is its negative.
    pub grad: Vec<Vector3<f64>>,
    /// The energy at `x` when known.
    pub energy: Option<Energy<T>>,
    /// Iterations completed.
    pub iter: u64,
    /// Model time t (s) for the dynamics; pseudo-time for FIRE; 0 for L-BFGS.
    pub time: f64,
    /// Current time step dt (s) for the time steppers, or last line-search step for L-BFGS
    /// (dimension m/N).
    pub dt: f64,
    /// Mass m per node (kg) when the method has one, for the kinetic energy.
    pub mass: Option<f64>,
}

impl<T: Copy> State<T> {
    /// A state at rest at `x`, with a zero gradient until the driver evaluates it.
    pub fn new(x: Vec<Point3<f64>>) -> Self {
        let n = x.len();
        Self {
            x,
            v: vec![Vector3::zeros(); n],
            grad: vec![Vector3::zeros(); n],
            energy: None,
            iter: 0,
            time: 0.0,
            dt: 0.0,
            mass: None,
        }
    }

    /// Largest and mean node force |F_i| (N).
    pub fn force_stats(&self) -> (f64, f64) {
        force_stats(&self.grad)
    }

    /// Largest node force max_i |F_i| (N), the first value of [`State::force_stats`] bit for
    /// bit (the square root is monotonic, so it is taken once, of the largest |F_i|^2).
    pub fn max_force(&self) -> f64 {
        blas::max_norm_squared(vectors_as_flat(&self.grad)).sqrt()
    }

    /// Kinetic energy 1/2 m sum |v_i|^2 (J); 0 without a mass.
    pub fn kinetic_energy(&self) -> f64 {
        match self.mass {
            Some(m) => {
                let v = vectors_as_flat(&self.v);
                0.5 * m * blas::dot(v, v)
            }
            None => 0.0,
        }
    }
}
