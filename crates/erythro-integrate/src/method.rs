//! Methods selected by name: `verlet`, `euler`, `fire`, `fire2`, `lbfgs`, `plbfgs`.

use crate::dynamics::{Adaptive, DEFAULT_MAX_MOVE, Dynamics, TimeStep};
use crate::error::IntegrateError;
use crate::fire::{Fire, FireVariant};
use crate::lbfgs::{Lbfgs, LbfgsParams};
use crate::problem::Problem;
use crate::solver::Solver;
use crate::state::State;
use crate::stop::Stop;
use std::fmt;
use std::str::FromStr;

/// Mass m per node of the paper (kg): 5 ug.
pub const PAPER_MASS: f64 = 5e-9;

/// Time step of the paper (s).
pub const PAPER_DT: f64 = 1e-5;

/// Default damping rate gamma (1/s) of the dynamics, chosen so that from the 774-node sphere
/// the forces settle at about 200 s of model time as in the paper's Figure 5 (see
/// `docs/model.md`, "Dynamics and damping").
pub const PAPER_DAMPING: f64 = 0.075;

/// A method, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Damped velocity Verlet (`verlet`), the paper's dynamics.
    Verlet,
    /// Damped semi-implicit Euler (`euler`).
    Euler,
    /// FIRE, Bitzek et al. 2006 (`fire`).
    Fire,
    /// FIRE 2.0, Guénolé et al. 2020 (`fire2`).
    Fire2,
    /// L-BFGS with a strong Wolfe line search (`lbfgs`).
    Lbfgs,
    /// L-BFGS preconditioned by `0.1 L^2 + L + 0.1 I` over the mesh graph and the problem's
    /// global stiff mode (`plbfgs`, [`LbfgsParams::preconditioned`]), the fastest method here
    /// (see `docs/model.md`, "Minimisers").
    Plbfgs,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 6] = [
        Self::Verlet,
        Self::Euler,
        Self::Fire,
        Self::Fire2,
        Self::Lbfgs,
        Self::Plbfgs,
    ];

    /// The method's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Verlet => "verlet",
            Self::Euler => "euler",
            Self::Fire => "fire",
            Self::Fire2 => "fire2",
            Self::Lbfgs => "lbfgs",
            Self::Plbfgs => "plbfgs",
        }
    }

    /// `true` for the time steppers whose trajectory is the model's dynamics.
    pub fn is_dynamics(self) -> bool {
        matches!(self, Self::Verlet | Self::Euler)
    }

    /// A solver for this method.
    pub fn solver<P: Problem>(self, settings: &MethodSettings) -> Box<dyn Solver<P>> {
        match self {
            Self::Verlet => Box::new(
                Dynamics::verlet(settings.mass, settings.damping, settings.dt)
                    .with_adaptive(settings.adaptive)
                    .with_max_move(settings.max_move),
            ),
            Self::Euler => Box::new(
                Dynamics::euler(settings.mass, settings.damping, settings.dt)
                    .with_adaptive(settings.adaptive)
                    .with_max_move(settings.max_move),
            ),
            Self::Fire => Box::new(
                Fire::new(FireVariant::Bitzek2006, settings.mass)
                    .with_dt(settings.fire_dt)
                    .with_max_move(settings.max_move),
            ),
            Self::Fire2 => Box::new(
                Fire::new(FireVariant::Guenole2020, settings.mass)
                    .with_dt(settings.fire_dt)
                    .with_max_move(settings.max_move),
            ),
            Self::Lbfgs => Box::new(Lbfgs::new().with_params(settings.lbfgs)),
            Self::Plbfgs => Box::new(Lbfgs::new().with_params(settings.plbfgs)),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = IntegrateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| IntegrateError::UnknownMethod(s.to_string()))
    }
}

/// The parameters every method may need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodSettings {
    /// Mass m per node (kg); paper [`PAPER_MASS`].
    pub mass: f64,
    /// Damping rate gamma (1/s) of `verlet` and `euler`; default [`PAPER_DAMPING`].
    pub damping: f64,
    /// Step of `verlet` and `euler`; default `Auto { safety: 0.5 }` (the paper used
    /// `Fixed(PAPER_DT)`).
    pub dt: TimeStep,
    /// Adaptive stepping of `verlet` and `euler`; default `None`.
    pub adaptive: Option<Adaptive>,
    /// Starting step of `fire` and `fire2`; default `Auto { safety: 0.05 }`.
    pub fire_dt: TimeStep,
    /// Largest node displacement per step of `verlet`, `euler`, `fire` and `fire2`, as a
    /// fraction of the mean rest edge length (dimensionless); default
    /// `Some(DEFAULT_MAX_MOVE)` = 0.1, `None` for no limit. See [`crate::dynamics::limit_moves`].
    pub max_move: Option<f64>,
    /// Parameters of `lbfgs` (plain: [`LbfgsParams::default`]).
    pub lbfgs: LbfgsParams,
    /// Parameters of `plbfgs` ([`LbfgsParams::preconditioned`]).
    pub plbfgs: LbfgsParams,
}

impl MethodSettings {
    /// The paper's mass, the default damping, `dt = auto`.
    pub fn paper() -> Self {
        Self {
            mass: PAPER_MASS,
            damping: PAPER_DAMPING,
            dt: TimeStep::auto(),
            adaptive: None,
            fire_dt: TimeStep::Auto { safety: 0.05 },
            max_move: Some(DEFAULT_MAX_MOVE),
            lbfgs: LbfgsParams::default(),
            plbfgs: LbfgsParams::preconditioned(),
        }
    }

    /// Sets the step of the dynamics.
    pub fn with_dt(mut self, dt: TimeStep) -> Self {
        self.dt = dt;
        self
    }

    /// Sets the damping rate gamma (1/s).
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    /// Sets the largest node displacement per step (fraction of the mean edge length).
    pub fn with_max_move(mut self, max_move: Option<f64>) -> Self {
        self.max_move = max_move;
        self
    }

    /// Sets adaptive stepping of the dynamics.
    pub fn with_adaptive(mut self, adaptive: Option<Adaptive>) -> Self {
        self.adaptive = adaptive;
        self
    }
}

impl<P: Problem, S: Solver<P> + ?Sized> Solver<P> for Box<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn init(&mut self, problem: &mut P, state: &mut State<P::Terms>) -> Result<(), IntegrateError> {
        (**self).init(problem, state)
    }
    fn next_iter(
        &mut self,
        problem: &mut P,
        state: &mut State<P::Terms>,
    ) -> Result<(), IntegrateError> {
        (**self).next_iter(problem, state)
    }
    fn terminate(&self, state: &State<P::Terms>) -> Option<Stop> {
        (**self).terminate(state)
    }
    fn mass(&self) -> Option<f64> {
        (**self).mass()
    }
}
