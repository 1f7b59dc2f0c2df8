//! A quadratic bowl: a toy [`Problem`] whose minimum, spectrum and dynamics are known.

use erythro_integrate::nalgebra::{Point3, Vector3};
use erythro_integrate::{Energy, EvalFailure, Problem};

/// Node i on an isotropic spring to the origin, E = 1/2 sum_i k_i |x_i|^2, with k_i
/// (N/m) spaced evenly from `k_min` to `k_max`.
///
/// The minimum is x = 0 with E = 0; the Hessian is diagonal with the eigenvalues k_i, each
/// three times. Evaluations fail with [`EvalFailure::NonFinite`] (like a tangled mesh) when
/// a node is farther than `limit` from the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Bowl {
    /// Spring constant k_i of each node (N/m).
    pub k: Vec<f64>,
    /// Distance from the origin (m) beyond which an evaluation fails, default 1 m.
    pub limit: f64,
}

impl Bowl {
    /// `n` nodes with k from `k_min` to `k_max` (N/m); one node gets `k_min`.
    pub fn new(n: usize, k_min: f64, k_max: f64) -> Self {
        let k = (0..n)
            .map(|i| match n {
                1 => k_min,
                _ => k_min + (k_max - k_min) * i as f64 / (n - 1) as f64,
            })
            .collect();
        Self { k, limit: 1.0 }
    }
}

impl Problem for Bowl {
    type Terms = ();

    fn n_vertices(&self) -> usize {
        self.k.len()
    }

    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        g: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        for ((g, x), k) in g.iter_mut().zip(x).zip(&self.k) {
            if x.coords.norm_squared() > self.limit * self.limit {
                return Err(EvalFailure::NonFinite);
            }
            *g = x.coords * *k;
        }
        Ok(())
    }

    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<()>, EvalFailure> {
        let total = x
            .iter()
            .zip(&self.k)
            .map(|(x, k)| 0.5 * k * x.coords.norm_squared())
            .sum();
        Ok(Energy { total, terms: () })
    }
}
