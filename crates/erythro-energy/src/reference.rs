//! The reference (rest) state of the membrane: rest lengths and rest areas.

use crate::error::EnergyError;
use erythro_mesh::TriMesh;

/// Reference state computed once from a reference mesh (by default the initial sphere).
///
/// Holds the rest length L0 of every edge (m, in [`erythro_mesh::Topology::edges`] order),
/// the rest area A_n0 of every face (m^2, in face order) and their sum A0 (m^2; the
/// triangulated area, not 4 pi R^2).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceState {
    edge_lengths: Vec<f64>,
    face_areas: Vec<f64>,
    area: f64,
}

impl ReferenceState {
    /// Measures the reference state of `mesh`.
    pub fn from_mesh(mesh: &TriMesh) -> Self {
        Self::from_positions(mesh, mesh.positions())
    }

    /// The reference state of `mesh`'s edges and faces (their order) at the reference
    /// positions `x` (m), one per vertex of `mesh`.
    pub fn from_positions(mesh: &TriMesh, x: &[erythro_mesh::nalgebra::Point3<f64>]) -> Self {
        let edge_lengths = (mesh.topology().edges().iter())
            .map(|&[a, b]| (x[a as usize] - x[b as usize]).norm())
            .collect();
        let face_areas: Vec<f64> = (mesh.faces().iter())
            .map(|f| {
                let [a, b, c] = f.map(|v| x[v as usize]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .collect();
        let area = face_areas.iter().sum();
        Self {
            edge_lengths,
            face_areas,
            area,
        }
    }

    /// Rest length L0 of each edge (m), in topology edge order.
    pub fn edge_lengths(&self) -> &[f64] {
        &self.edge_lengths
    }

    /// Rest area A_n0 of each face (m^2).
    pub fn face_areas(&self) -> &[f64] {
        &self.face_areas
    }

    /// Total rest area A0 = sum of A_n0 (m^2).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Checks that the state has one rest length per edge of a mesh with `n_edges` edges.
    pub(crate) fn check_edges(&self, n_edges: usize) -> Result<(), EnergyError> {
        check_len("edges", n_edges, self.edge_lengths.len())
    }

    /// Checks that the state has one rest area per face of a mesh with `n_faces` faces.
    pub(crate) fn check_faces(&self, n_faces: usize) -> Result<(), EnergyError> {
        check_len("faces", n_faces, self.face_areas.len())
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), EnergyError> {
    if expected == got {
        Ok(())
    } else {
        Err(EnergyError::ReferenceSize {
            what,
            expected,
            got,
        })
    }
}
