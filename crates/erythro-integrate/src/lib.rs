//! Damped dynamics and minimisers that move the membrane's nodes: velocity Verlet and
//! semi-implicit Euler (the paper's Eq 14 with damping), FIRE and FIRE 2.0, and L-BFGS.
//!
//! The shape follows argmin: a [`Problem`] (energy and gradient over node positions), a
//! [`Solver`] (`init`, `next_iter`, `terminate`) that advances a separate [`State`], and
//! one driver, the [`Executor`], with the stop criteria ([`StopCriteria`]), observers
//! ([`Observer`]), stability checks and the saddle probe. A method is chosen by name
//! ([`Method`]). [`ModelProblem`] adapts the membrane model of `erythro-energy`.
//!
//! All quantities are SI: positions in m, gradients in J/m (= N), masses in kg, times in s.
//!
//! ```
//! use erythro_integrate::{
//!     Energy, EvalFailure, Executor, ForceTolerance, Method, MethodSettings, Problem, Stop,
//!     StopCriteria,
//! };
//! use erythro_integrate::nalgebra::{Point3, Vector3};
//!
//! /// Each node on a spring of stiffness k (N/m) to the origin.
//! struct Springs { k: f64 }
//! impl Problem for Springs {
//!     type Terms = ();
//!     fn n_vertices(&self) -> usize { 3 }
//!     fn gradient_into(&mut self, x: &[Point3<f64>], g: &mut [Vector3<f64>]) -> Result<(), EvalFailure> {
//!         for (g, x) in g.iter_mut().zip(x) { *g = x.coords * self.k; }
//!         Ok(())
//!     }
//!     fn energy(&mut self, x: &[Point3<f64>]) -> Result<Energy<()>, EvalFailure> {
//!         let total = x.iter().map(|x| 0.5 * self.k * x.coords.norm_squared()).sum();
//!         Ok(Energy { total, terms: () })
//!     }
//! }
//!
//! let x0 = vec![Point3::new(1e-6, 0.0, 0.0), Point3::new(0.0, 2e-6, 0.0), Point3::new(0.0, 0.0, -1e-6)];
//! for method in ["lbfgs", "fire", "verlet"] {
//!     let method: Method = method.parse()?;
//!     let settings = MethodSettings::paper().with_damping(200.0);
//!     let out = Executor::new(Springs { k: 1e-4 }, method.solver(&settings))
//!         .with_criteria(StopCriteria::default().with_max_force(ForceTolerance::Relative(1e-8)))
//!         .run(&x0)?;
//!     assert_eq!(out.stop, Stop::ForceTolerance);
//!     assert!(out.state.x.iter().all(|p| p.coords.norm() < 1e-13));
//! }
//! # Ok::<(), erythro_integrate::IntegrateError>(())
//! ```

mod blas;
pub mod dynamics;
pub mod error;
pub mod executor;
pub mod fire;
pub mod lbfgs;
pub mod method;
pub mod model;
pub mod perturb;
pub mod precond;
pub mod problem;
mod rng;
pub mod solver;
pub mod stability;
pub mod state;
pub mod stop;

pub use dynamics::{
    Adaptive, DEFAULT_MAX_MOVE, Dynamics, Scheme, TimeStep, limit_moves, limit_speed,
};
pub use error::{Instability, IntegrateError};
pub use executor::{Executor, History, Observer, Outcome, SaddleCheck, Sample};
pub use fire::{Fire, FireParams, FireVariant};
pub use lbfgs::{Lbfgs, LbfgsParams};
pub use method::{Method, MethodSettings, PAPER_DAMPING, PAPER_DT, PAPER_MASS};
pub use model::ModelProblem;
pub use nalgebra;
pub use perturb::{Perturbation, rms_radius};
pub use problem::{
    Counting, Energy, EvalFailure, Problem, as_flat, as_flat_mut, force_stats, vectors_as_flat,
    vectors_as_flat_mut,
};
pub use solver::Solver;
pub use state::State;
pub use stop::{ForceTolerance, Stop, StopCriteria};
