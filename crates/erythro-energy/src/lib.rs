//! The membrane energy of the red blood cell and its analytic forces, as an open list of
//! terms.
//!
//! The paper's five terms (Eqs 1-12, SI units throughout) are stretching E_S of the edge
//! springs, bending E_B of the hinges, the global and local area penalties E_A and E_a, and
//! the volume penalty E_V by the paper's prism construction. Each has a readable reference
//! implementation in [`terms`]; the fused kernel evaluates them together in one pass that
//! shares the face normals and areas, their fast twin. A [`Model`] is a list of terms over
//! one mesh: the paper's, built from [`Moduli`], and any other type that implements
//! [`Energy`] ([`Model::with_term`]). Its [`Backend`] says which implementation runs.
//! Evaluations allocate nothing (scratch memory lives in a [`Workspace`]) and never fail:
//! problems come back as a [`Status`]. Forces are `F = -grad`.
//!
//! ```
//! use erythro_energy::{Model, Moduli, Status};
//! use erythro_mesh::{TriMesh, nalgebra::{Point3, Vector3}};
//! // A regular octahedron of radius R = 3.27 um as its own reference.
//! let r = 3.27e-6;
//! let p = vec![
//!     Point3::new(r, 0.0, 0.0), Point3::new(-r, 0.0, 0.0),
//!     Point3::new(0.0, r, 0.0), Point3::new(0.0, -r, 0.0),
//!     Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r),
//! ];
//! let f = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let mesh = TriMesh::new(p, f)?;
//! let model = Model::new(&mesh, Moduli::paper())?;
//! let mut ws = model.workspace();
//! let mut grad = vec![Vector3::zeros(); model.n_vertices()];
//! let ev = model.energy_and_gradient_into(mesh.positions(), &mut grad, &mut ws);
//! assert_eq!(ev.status, Status::Ok);
//! // Neighbouring outward normals meet at 70.53 deg: n1.n2 = 1/3, (1 - c)/(1 + c) = 1/2.
//! let l = r * 2f64.sqrt();
//! let e_b = 0.5 * 1e-11 * 12.0 * l * 0.5;
//! let (name, value) = model.named(&ev.energies).nth(1).unwrap();
//! assert_eq!(name, "E_B");
//! assert!((value - e_b).abs() < 1e-12 * e_b);
//! // Forces on the symmetric octahedron point radially.
//! let f0 = -grad[0];
//! assert!(f0.y.abs() < 1e-9 * f0.x.abs() && f0.z.abs() < 1e-9 * f0.x.abs());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod kernel;
mod model;
mod moduli;
pub mod physical;
mod reference;
mod status;
pub mod terms;
mod workspace;

pub use error::EnergyError;
pub use kernel::isa::Isa;
pub use kernel::{DEGENERATE_SIN2, FOLD_TOLERANCE};
pub use model::{Backend, Model, PARALLEL_THRESHOLD, Parallelism};
pub use moduli::Moduli;
pub use reference::ReferenceState;
pub use status::{Evaluation, MAX_TERMS, Status, TermEnergies};
pub use terms::{
    Bending, Energy, ExternalLoad, GlobalArea, Helfrich, Load, LocalArea, Stretching, Volume,
};
pub use workspace::Workspace;
