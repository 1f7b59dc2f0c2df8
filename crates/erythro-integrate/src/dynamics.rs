//! Damped Newtonian dynamics m x'' = F - gamma m v: velocity Verlet and semi-implicit Euler,
//! with `dt = auto` and adaptive stepping.

use crate::error::{Instability, IntegrateError};
use crate::problem::{Problem, vectors_as_flat};
use crate::solver::Solver;
use crate::stability::{auto_dt, verlet_limit};
use crate::state::State;
use nalgebra::{Point3, Vector3};

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// A fixed step (s).
    Fixed(f64),
    /// `safety * 2 / sqrt(lambda_max / m)` from a Lanczos estimate of the stiffest mode at
    /// the start (see [`crate::stability::auto_dt`]); `safety` dimensionless in (0, 1].
    Auto {
        /// Fraction of the stability limit, default 0.5.
        safety: f64,
    },
}

impl TimeStep {
    /// `Auto { safety: 0.5 }`.
    pub fn auto() -> Self {
        Self::Auto { safety: 0.5 }
    }
}

/// Adaptive stepping: the step grows while the mechanical energy E + K keeps falling, and a
/// rise (impossible for damped dynamics, so a sign of instability) or a failed evaluation
/// sends the run back to the last checkpoint with the step halved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptive {
    /// Steps between energy checks and checkpoints, default 20.
    pub check_stride: u64,
    /// Allowed rise of E + K between checks, relative to |E + K| (dimensionless), default `1e-6`.
    pub rise_tolerance: f64,
    /// Growth factor of dt after a good check (dimensionless), default 1.05.
    pub grow: f64,
    /// Largest step as a multiple of the starting step (dimensionless), default 1.6.
    pub max_ratio: f64,
    /// Smallest step as a fraction of the starting step before giving up, default `1e-4`.
    pub min_ratio: f64,
}

impl Default for Adaptive {
    fn default() -> Self {
        Self {
            check_stride: 20,
            rise_tolerance: 1e-6,
            grow: 1.05,
            max_ratio: 1.6,
            min_ratio: 1e-4,
        }
    }
}

/// Default largest node displacement per step of the time steppers and FIRE, as a fraction
/// of the mean rest edge length (dimensionless): 0.1.
pub const DEFAULT_MAX_MOVE: f64 = 0.1;

/// Scales all velocities `v` (m/s) by one factor so that no node moves more than `dmax` (m)
/// in a step `dt` (s); returns `true` when it did. FIRE's move limit (LAMMPS `dmax`, ASE
/// `maxstep`); see [`limit_speed`].
pub fn limit_moves(v: &mut [Vector3<f64>], dt: f64, dmax: f64) -> bool {
    limit_speed(v, dmax / dt)
}

/// Scales all velocities `v` (m/s) by one factor so that no node is faster than `vmax`
/// (m/s); returns `true` when it did.
///
/// It takes kinetic energy out of the system and never adds any, so a dissipative run stays
/// dissipative, and it keeps the direction of motion. It acts only when a node would move by
/// a sizeable fraction of an edge per step, which happens far from equilibrium (for example
/// the volume penalty K_V = 2000 N/m^2 pulling the sphere to V0 = 94 um^3 with forces of
/// 1e-9 N), never in the paper's dynamics.
pub fn limit_speed(v: &mut [Vector3<f64>], vmax: f64) -> bool {
    if !vmax.is_finite() {
        return false;
    }
    let v2 = crate::blas::max_norm_squared(vectors_as_flat(v));
    if v2 > vmax * vmax {
        let c = vmax / v2.sqrt();
        for v in v.iter_mut() {
            *v *= c;
        }
        true
    } else {
        false
    }
}

/// The move limit (m) of `max_move` (fraction of the problem's length scale); infinite when
/// either is `None`.
pub(crate) fn resolve_max_move<P: Problem>(
    problem: &P,
    max_move: Option<f64>,
) -> Result<f64, IntegrateError> {
    let Some(f) = max_move else {
        return Ok(f64::INFINITY);
    };
    if !(f > 0.0 && f.is_finite()) {
        return Err(IntegrateError::InvalidParameter {
            name: "max_move",
            value: f,
            reason: "must be positive and finite (fraction of the mean edge length)",
        });
    }
    Ok(problem.length_scale().map_or(f64::INFINITY, |l| f * l))
}

/// The update rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Velocity Verlet with the damping split implicitly over the half steps (2nd order):
    /// `v' = v + dt/2 (F/m - gamma v)`, `x += dt v'`, `v = (v' + dt/2 F(x)/m) / (1 + gamma dt/2)`.
    Verlet,
    /// Semi-implicit (symplectic) Euler (1st order):
    /// `v = (v + dt F/m) / (1 + gamma dt)`, `x += dt v`.
    Euler,
}

/// Damped dynamics of point masses under the problem's forces: the paper's Eq 14 with
/// linear damping, m x'' = F - gamma m v.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// The update rule.
    pub scheme: Scheme,
    /// Mass m per node (kg); paper 5e-9 (5 ug).
    pub mass: f64,
    /// Damping rate gamma (1/s); see [`crate::PAPER_DAMPING`] for the default choice.
    pub damping: f64,
    /// The time step; paper `Fixed(1e-5)`.
    pub dt: TimeStep,
    /// Adaptive stepping, default `None`.
    pub adaptive: Option<Adaptive>,
    /// The move limit: largest node displacement per step at the reference step
    /// `dt_ref = 1 / sqrt(lambda_max / m)` (half the Verlet limit at the start, the default
    /// `dt = auto`), as a fraction of the problem's [`Problem::length_scale`] (the mean rest
    /// edge length of the membrane model), dimensionless. It is enforced as a speed limit
    /// `v_max = max_move * L / dt_ref` ([`limit_speed`]), so it is the same for every dt and
    /// the trajectory still converges as dt shrinks. Default `None` here,
    /// [`DEFAULT_MAX_MOVE`] through [`crate::MethodSettings`].
    pub max_move: Option<f64>,
    dt0: f64,
    vmax: f64,
    capped: u64,
    checkpoint: Checkpoint,
    good_checks: u32,
}

#[derive(Debug, Clone, Default)]
struct Checkpoint {
    x: Vec<Point3<f64>>,
    v: Vec<Vector3<f64>>,
    g: Vec<Vector3<f64>>,
    time: f64,
    mech: Option<f64>,
}

impl Dynamics {
    /// Damped velocity Verlet with mass m (kg), damping gamma (1/s) and step `dt`.
    pub fn verlet(mass: f64, damping: f64, dt: TimeStep) -> Self {
        Self::new(Scheme::Verlet, mass, damping, dt)
    }

    /// Damped semi-implicit Euler with mass m (kg), damping gamma (1/s) and step `dt`.
    pub fn euler(mass: f64, damping: f64, dt: TimeStep) -> Self {
        Self::new(Scheme::Euler, mass, damping, dt)
    }

    fn new(scheme: Scheme, mass: f64, damping: f64, dt: TimeStep) -> Self {
        Self {
            scheme,
            mass,
            damping,
            dt,
            adaptive: None,
            max_move: None,
            dt0: 0.0,
            vmax: f64::INFINITY,
            capped: 0,
            checkpoint: Checkpoint::default(),
            good_checks: 0,
        }
    }

    /// Turns adaptive stepping on (`Some`) or off.
    pub fn with_adaptive(mut self, adaptive: Option<Adaptive>) -> Self {
        self.adaptive = adaptive;
        self
    }

    /// Limits each step's largest node displacement to `max_move` times the problem's
    /// length scale (`None`: no limit).
    pub fn with_max_move(mut self, max_move: Option<f64>) -> Self {
        self.max_move = max_move;
        self
    }

    /// The starting step resolved by `init` (s).
    pub fn initial_dt(&self) -> f64 {
        self.dt0
    }

    /// The speed limit v_max (m/s) resolved by `init` from `max_move` (infinite: none).
    pub fn speed_limit(&self) -> f64 {
        self.vmax
    }

    /// Steps whose speeds were limited by `max_move` so far.
    pub fn limited_steps(&self) -> u64 {
        self.capped
    }

    fn step<P: Problem>(
        &mut self,
        problem: &mut P,
        s: &mut State<P::Terms>,
    ) -> Result<(), crate::EvalFailure> {
        let (dt, m, gamma) = (s.dt, self.mass, self.damping);
        match self.scheme {
            Scheme::Verlet => {
                let h = 0.5 * dt;
                for (v, g) in s.v.iter_mut().zip(&s.grad) {
                    *v += (-g / m - *v * gamma) * h;
                }
                if limit_speed(&mut s.v, self.vmax) {
                    self.capped += 1;
                }
                for (x, v) in s.x.iter_mut().zip(&s.v) {
                    *x += *v * dt;
                }
                problem.gradient_into(&s.x, &mut s.grad)?;
                let c = 1.0 / (1.0 + gamma * h);
                for (v, g) in s.v.iter_mut().zip(&s.grad) {
                    *v = (*v - g * (h / m)) * c;
                }
            }
            Scheme::Euler => {
                let c = 1.0 / (1.0 + gamma * dt);
                for (v, g) in s.v.iter_mut().zip(&s.grad) {
                    *v = (*v - g * (dt / m)) * c;
                }
                if limit_speed(&mut s.v, self.vmax) {
                    self.capped += 1;
                }
                for (x, v) in s.x.iter_mut().zip(&s.v) {
                    *x += *v * dt;
                }
                problem.gradient_into(&s.x, &mut s.grad)?;
            }
        }
        s.energy = None;
        s.time += dt;
        Ok(())
    }

    fn save<T: Copy>(&mut self, s: &State<T>, mech: Option<f64>) {
        let c = &mut self.checkpoint;
        c.x.clone_from(&s.x);
        c.v.clone_from(&s.v);
        c.g.clone_from(&s.grad);
        c.time = s.time;
        c.mech = mech;
    }

    fn restore<T: Copy>(&self, s: &mut State<T>) {
        let c = &self.checkpoint;
        s.x.clone_from(&c.x);
        s.v.clone_from(&c.v);
        s.grad.clone_from(&c.g);
        s.time = c.time;
        s.energy = None;
    }

    fn back_off<T: Copy>(
        &mut self,
        s: &mut State<T>,
        a: &Adaptive,
        cause: Instability,
    ) -> Result<(), IntegrateError> {
        self.restore(s);
        s.dt *= 0.5;
        self.good_checks = 0;
        if s.dt < a.min_ratio * self.dt0 {
            return Err(IntegrateError::unstable(
                self.name(),
                s.iter,
                s.time,
                s.dt,
                cause,
            ));
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        match self.scheme {
            Scheme::Verlet => "verlet",
            Scheme::Euler => "euler",
        }
    }
}

impl<P: Problem> Solver<P> for Dynamics {
    fn name(&self) -> &'static str {
        Dynamics::name(self)
    }

    fn init(&mut self, problem: &mut P, state: &mut State<P::Terms>) -> Result<(), IntegrateError> {
        crate::error::check_mass(self.mass)?;
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return Err(IntegrateError::InvalidParameter {
                name: "damping",
                value: self.damping,
                reason: "must be non-negative and finite (1/s)",
            });
        }
        if self.dt0 == 0.0 {
            let mut dt_ref = None;
            self.dt0 = match self.dt {
                TimeStep::Fixed(dt) => {
                    if !(dt > 0.0 && dt.is_finite()) {
                        return Err(IntegrateError::InvalidParameter {
                            name: "dt",
                            value: dt,
                            reason: "must be positive and finite (s)",
                        });
                    }
                    dt
                }
                TimeStep::Auto { safety } => {
                    let (dt, lambda) = auto_dt(problem, &state.x, self.mass, safety)?;
                    dt_ref = Some(0.5 * verlet_limit(lambda, self.mass));
                    dt
                }
            };
            state.dt = self.dt0;
            let dmax = resolve_max_move(problem, self.max_move)?;
            self.vmax = if dmax.is_finite() {
                let dt_ref = dt_ref.unwrap_or_else(|| {
                    // A fixed dt: the reference step from the stiffness at the start all the
                    // same (the dt itself if the estimate fails).
                    auto_dt(problem, &state.x, self.mass, 0.5).map_or(self.dt0, |r| r.0)
                });
                dmax / dt_ref
            } else {
                f64::INFINITY
            };
        }
        state.mass = Some(self.mass);
        let mech = state.energy.map(|e| e.total + state.kinetic_energy());
        self.save(state, mech);
        self.good_checks = 0;
        Ok(())
    }

    fn next_iter(
        &mut self,
        problem: &mut P,
        state: &mut State<P::Terms>,
    ) -> Result<(), IntegrateError> {
        let Some(a) = self.adaptive else {
            return self.step(problem, state).map_err(|f| {
                IntegrateError::unstable(
                    self.name(),
                    state.iter + 1,
                    state.time,
                    state.dt,
                    Instability::Evaluation(f),
                )
            });
        };
        if let Err(f) = self.step(problem, state) {
            return self.back_off(state, &a, Instability::Evaluation(f));
        }
        // Between checks, a cheap guard: the membrane energies are non-negative, so the
        // kinetic energy of a dissipative run can never exceed the checkpoint's E + K.
        if let Some(mech) = self.checkpoint.mech {
            let ke = state.kinetic_energy();
            if ke.is_nan() || ke > 2.0 * mech.abs() {
                let ratio = ke / mech.abs();
                return self.back_off(state, &a, Instability::EnergyBlowUp { ratio });
            }
        }
        if (state.iter + 1) % a.check_stride != 0 {
            return Ok(());
        }
        let e = match problem.energy(&state.x) {
            Ok(e) => e,
            Err(f) => return self.back_off(state, &a, Instability::Evaluation(f)),
        };
        let mech = e.total + state.kinetic_energy();
        let finite = mech.is_finite() && vectors_as_flat(&state.v).iter().all(|v| v.is_finite());
        let rose = match self.checkpoint.mech {
            Some(prev) => mech > prev + a.rise_tolerance * prev.abs(),
            None => false,
        };
        if !finite || rose {
            let ratio = self.checkpoint.mech.map_or(f64::INFINITY, |p| mech / p);
            return self.back_off(state, &a, Instability::EnergyBlowUp { ratio });
        }
        state.energy = Some(e);
        self.save(state, Some(mech));
        self.good_checks += 1;
        if self.good_checks >= 2 {
            state.dt = (state.dt * a.grow).min(a.max_ratio * self.dt0);
        }
        Ok(())
    }

    fn mass(&self) -> Option<f64> {
        Some(self.mass)
    }
}
