//! E_load, external loads on chosen nodes: a constant force, or a harmonic trap on a point.

use super::{Energy, Workspace};
use crate::error::EnergyError;
use crate::status::Status;
use erythro_mesh::nalgebra::{Point3, Vector3};

/// How an [`ExternalLoad`] acts on each of its nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// A constant force `f` (N) shared equally by the nodes: `E = -sum_i (f / n) . x_i`, so
    /// each of the n nodes feels `f / n` (an optical tweezer's pull spread over a contact
    /// patch).
    Force(Vector3<f64>),
    /// A harmonic trap of stiffness `k` (N/m) on the point `p` (m), on each node:
    /// `E = 1/2 k sum_i |x_i - p|^2`.
    Trap {
        /// Stiffness k (N/m).
        k: f64,
        /// Trap centre p (m).
        p: Point3<f64>,
    },
}

/// An external load on a set of nodes (Dao, Lim & Suresh 2003; Mills et al. 2004: the
/// pull of optical tweezers on a contact patch). Its name is chosen by the caller (a model's
/// terms need distinct names, so two patches are two loads), and it reports under it.
///
/// A constant force makes the energy unbounded below unless an opposite load balances it:
/// apply loads in pairs that sum to zero, as the tweezers do.
#[derive(Debug, Clone)]
pub struct ExternalLoad {
    name: String,
    nodes: Vec<u32>,
    load: Load,
}

impl ExternalLoad {
    /// The load `load` on `nodes` (vertex indices, at least one, each below `n_vertices`),
    /// reported as `name`. Refuses an empty node set, an index out of range, and a
    /// non-finite force, stiffness or centre, or a negative stiffness, naming what is wrong.
    pub fn new(
        name: impl Into<String>,
        nodes: Vec<u32>,
        n_vertices: usize,
        load: Load,
    ) -> Result<Self, EnergyError> {
        let name = name.into();
        let bad = |what: String| EnergyError::InvalidLoad {
            name: name.clone(),
            what,
        };
        if nodes.is_empty() {
            return Err(bad("its node set is empty".into()));
        }
        if let Some(&v) = nodes.iter().find(|&&v| v as usize >= n_vertices) {
            return Err(bad(format!(
                "node {v} is out of range (the mesh has {n_vertices})"
            )));
        }
        match load {
            Load::Force(f) if !f.iter().all(|c| c.is_finite()) => {
                return Err(bad(format!("the force {f:?} N is not finite")));
            }
            Load::Trap { k, p }
                if !(k >= 0.0 && k.is_finite() && p.iter().all(|c| c.is_finite())) =>
            {
                return Err(bad(format!(
                    "the trap k = {k} N/m at {p:?} m must be finite, k >= 0"
                )));
            }
            _ => {}
        }
        Ok(Self { name, nodes, load })
    }

    /// The loaded nodes.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes
    }

    /// The load.
    pub fn load(&self) -> Load {
        self.load
    }
}

impl Energy for ExternalLoad {
    fn name(&self) -> &str {
        &self.name
    }

    fn evaluate(
        &self,
        x: &[Point3<f64>],
        mut grad: Option<&mut [Vector3<f64>]>,
        _ws: &mut Workspace,
    ) -> (f64, Status) {
        let mut e = 0.0;
        for &i in &self.nodes {
            let (ei, gi) = match self.load {
                Load::Force(f) => {
                    let share = f / self.nodes.len() as f64;
                    (-share.dot(&x[i as usize].coords), -share)
                }
                Load::Trap { k, p } => {
                    let d = x[i as usize] - p;
                    (0.5 * k * d.norm_squared(), d * k)
                }
            };
            e += ei;
            if let Some(g) = grad.as_deref_mut() {
                g[i as usize] += gi;
            }
        }
        (e, Status::Ok)
    }
}
