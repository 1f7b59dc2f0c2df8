//! The adapter from the membrane [`Model`] of `erythro-energy` to a [`Problem`].

use crate::problem::{Energy, EvalFailure, Problem};
use erythro_energy::{Evaluation, Model, Status, TermEnergies, Workspace};
use nalgebra::{Point3, Vector3};

/// A [`Model`] with its scratch [`Workspace`], seen as a [`Problem`] whose terms are the
/// model's terms, in the model's order.
///
/// A [`Status`] other than `Ok` (folded hinge, degenerate face, non-finite numbers) becomes
/// an [`EvalFailure`], which the methods answer by backing off or stopping with an error.
pub struct ModelProblem<'m> {
    model: &'m Model,
    ws: Workspace,
    mean_edge: f64,
    edges: Vec<[u32; 2]>,
}

impl<'m> ModelProblem<'m> {
    /// Wraps `model` with a fresh workspace.
    pub fn new(model: &'m Model) -> Self {
        let mean_edge = erythro_energy::physical::mean_edge(model.reference().edge_lengths());
        Self {
            model,
            ws: model.workspace(),
            mean_edge,
            edges: model.edges().collect(),
        }
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.model
    }
}

fn failure(status: Status) -> Result<(), EvalFailure> {
    match status {
        Status::Ok => Ok(()),
        Status::FoldedHinge { hinge, cos } => Err(EvalFailure::FoldedHinge { hinge, cos }),
        Status::DegenerateFace { face } => Err(EvalFailure::DegenerateFace { face }),
        Status::NonFinite => Err(EvalFailure::NonFinite),
    }
}

fn energy(ev: Evaluation) -> Result<Energy<TermEnergies>, EvalFailure> {
    failure(ev.status)?;
    let total = ev.energies.total();
    if !total.is_finite() {
        return Err(EvalFailure::NonFinite);
    }
    Ok(Energy {
        total,
        terms: ev.energies,
    })
}

impl Problem for ModelProblem<'_> {
    type Terms = TermEnergies;

    fn n_vertices(&self) -> usize {
        self.model.n_vertices()
    }

    fn gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<(), EvalFailure> {
        failure(self.model.gradient_into(x, grad, &mut self.ws))
    }

    fn energy_and_gradient_into(
        &mut self,
        x: &[Point3<f64>],
        grad: &mut [Vector3<f64>],
    ) -> Result<Energy<TermEnergies>, EvalFailure> {
        energy(self.model.energy_and_gradient_into(x, grad, &mut self.ws))
    }

    fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<TermEnergies>, EvalFailure> {
        energy(self.model.energy(x, &mut self.ws))
    }

    /// The mean rest edge length L0 (m) of the model's reference state.
    fn length_scale(&self) -> Option<f64> {
        (self.mean_edge > 0.0 && self.mean_edge.is_finite()).then_some(self.mean_edge)
    }

    /// The mesh edges.
    fn graph_edges(&self) -> Option<&[[u32; 2]]> {
        Some(&self.edges)
    }

    /// The model's global stiff mode ([`Model::global_mode_into`]): the direction and the
    /// stiffness of the rank-one part of its global-penalty term's Hessian (the paper's
    /// E_A, Eq 7).
    fn global_mode_into(&mut self, x: &[Point3<f64>], mode: &mut [Vector3<f64>]) -> Option<f64> {
        self.model.global_mode_into(x, mode, &mut self.ws)
    }
}
