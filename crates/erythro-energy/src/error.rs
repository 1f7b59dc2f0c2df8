//! Errors raised while building an energy model.

use thiserror::Error;

/// Why a [`crate::Model`] or [`crate::ReferenceState`] could not be built.
///
/// Evaluations never fail: their problems come back as a [`crate::Status`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnergyError {
    /// A modulus (or V0) is negative, NaN or infinite.
    #[error(
        "modulus {name} = {value} is invalid: it must be finite and non-negative (V0 positive)"
    )]
    InvalidModulus {
        /// The paper's symbol of the parameter (`K_S`, `K_B`, `K_A`, `K_a`, `K_V`, `V0`).
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The reference mesh has a different number of vertices from the mesh.
    #[error("reference mesh has {got} vertices but the mesh has {expected}")]
    VertexCount {
        /// Vertices of the mesh.
        expected: usize,
        /// Vertices of the reference mesh.
        got: usize,
    },
    /// The reference mesh's faces differ from the mesh's (same connectivity is required).
    #[error(
        "reference mesh has different connectivity: face {face} is {reference:?} there but {mesh:?} in the mesh (faces: {n_faces_reference} vs {n_faces_mesh})"
    )]
    Connectivity {
        /// First face index that differs.
        face: usize,
        /// The face in the mesh (or `[0; 3]` past its end).
        mesh: [u32; 3],
        /// The face in the reference mesh (or `[0; 3]` past its end).
        reference: [u32; 3],
        /// Faces of the mesh.
        n_faces_mesh: usize,
        /// Faces of the reference mesh.
        n_faces_reference: usize,
    },
    /// A reference triangle has zero area, so its local-area strain is undefined.
    #[error("reference face {face} has area {area} m^2: the local area term needs A_n0 > 0")]
    DegenerateReferenceFace {
        /// Face index.
        face: usize,
        /// Its area (m^2).
        area: f64,
    },
    /// A reference state made for another mesh.
    #[error("the reference state has {got} {what} but the mesh has {expected}")]
    ReferenceSize {
        /// What was counted (`edges`, `faces`).
        what: &'static str,
        /// The mesh's count.
        expected: usize,
        /// The reference state's count.
        got: usize,
    },
    /// Two terms of one model have the same name, so their reports would clash.
    #[error("the model already has a term named {name:?}: term names must be unique")]
    DuplicateTerm {
        /// The name.
        name: String,
    },
    /// More terms than a model holds.
    #[error("a model holds at most {max} terms")]
    TooManyTerms {
        /// [`crate::MAX_TERMS`].
        max: usize,
    },
    /// The fused backend was asked for, but a term has no fused twin.
    #[error(
        "backend fused: the term {name:?} has no fused implementation (use backend auto or reference)"
    )]
    NotFused {
        /// The term's name.
        name: String,
    },
    /// An instruction set this CPU does not have was asked for.
    #[error("instruction set {name} is not available on this CPU (available: {available})")]
    IsaUnavailable {
        /// The instruction set asked for.
        name: &'static str,
        /// Those the CPU has, comma-separated.
        available: String,
    },
    /// An external load that cannot act.
    #[error("load {name:?}: {what}")]
    InvalidLoad {
        /// The load's name.
        name: String,
        /// What is wrong.
        what: String,
    },
}
