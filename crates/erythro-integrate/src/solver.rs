//! The solver interface (argmin's shape): `init`, `next_iter`, `terminate`.

use crate::error::IntegrateError;
use crate::problem::Problem;
use crate::state::State;
use crate::stop::Stop;

/// One method: it owns its parameters and memory, and advances a separate [`State`].
///
/// The driver ([`crate::Executor`]) evaluates the gradient (and energy) at the starting
/// positions, calls [`Solver::init`] once, then [`Solver::next_iter`] until a stop criterion
/// or [`Solver::terminate`] says stop. After each call `state.grad` must be the gradient at
/// `state.x`, and `state.energy` is `Some` only if evaluated at this `state.x`.
pub trait Solver<P: Problem> {
    /// The method's name as selected by [`crate::Method`] (`"verlet"`, `"fire"`, ...).
    fn name(&self) -> &'static str;

    /// Prepares the solver at the starting state (for example resolves `dt = auto`).
    /// Called again after a saddle escape: it must reset the method's memory.
    fn init(&mut self, problem: &mut P, state: &mut State<P::Terms>) -> Result<(), IntegrateError>;

    /// Advances one iteration (one time step, or one line-search iteration).
    fn next_iter(
        &mut self,
        problem: &mut P,
        state: &mut State<P::Terms>,
    ) -> Result<(), IntegrateError>;

    /// A method-specific reason to stop (for example L-BFGS at round-off), checked after
    /// each iteration.
    fn terminate(&self, _state: &State<P::Terms>) -> Option<Stop> {
        None
    }

    /// Mass m per node (kg) of a time stepper, used by the driver for the kinetic energy
    /// and for suggesting a stable dt. `None` for minimisers without a mass.
    fn mass(&self) -> Option<f64> {
        None
    }
}
