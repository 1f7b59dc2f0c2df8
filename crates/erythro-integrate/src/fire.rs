//! FIRE, the fast inertial relaxation engine (Bitzek et al. 2006) and FIRE 2.0 (Guénolé et
//! al. 2020).
//!
//! Bitzek, Koskinen, Gähler, Moseler, Gumbsch, "Structural relaxation made simple",
//! Phys. Rev. Lett. 97, 170201 (2006). Guénolé, Nöhring, Vaid, Houllé, Xie, Prakash,
//! Bitzek, "Assessment and optimization of the fast inertial relaxation engine (FIRE) for
//! energy minimization in atomistic simulations and its implementation in LAMMPS",
//! Comput. Mater. Sci. 175, 109584 (2020).

use crate::blas::dot;
use crate::dynamics::{TimeStep, limit_moves, resolve_max_move};
use crate::error::{Instability, IntegrateError};
use crate::problem::{Problem, vectors_as_flat};
use crate::solver::Solver;
use crate::stability::auto_dt;
use crate::state::State;
use nalgebra::{Point3, Vector3};

/// Which FIRE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FireVariant {
    /// Bitzek et al. 2006: velocity Verlet, then mixing; on P <= 0 the velocities are zeroed.
    Bitzek2006,
    /// Guénolé et al. 2020 (FIRE 2.0): semi-implicit Euler with the mixing inside the step,
    /// an initial delay, a half step back on P <= 0 and a lower bound on dt.
    Guenole2020,
}

/// FIRE parameters, with the published values of each variant
/// ([`FireParams::bitzek2006`], [`FireParams::guenole2020`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FireParams {
    /// N_delay (N_min in 2006): steps with P > 0 before dt may grow; 5 (2006), 20 (2020).
    pub n_delay: u32,
    /// f_inc: dt growth factor, default 1.1.
    pub f_inc: f64,
    /// f_dec: dt reduction factor on P <= 0, default 0.5.
    pub f_dec: f64,
    /// alpha_start: initial mixing; 0.1 (2006), 0.25 (2020).
    pub alpha_start: f64,
    /// f_alpha: mixing decay, default 0.99.
    pub f_alpha: f64,
    /// dt_max as a multiple of the starting dt, default 10.
    pub dt_max_ratio: f64,
    /// dt_min as a multiple of the starting dt (FIRE 2.0), default 0.02.
    pub dt_min_ratio: f64,
    /// Largest number of consecutive P <= 0 steps before failing (FIRE 2.0), default 2000.
    pub n_negative_max: u32,
}

impl FireParams {
    /// Bitzek et al. 2006: N_min 5, f_inc 1.1, f_dec 0.5, alpha_start 0.1, f_alpha 0.99,
    /// dt_max = 10 dt (no dt_min; the FIRE 2.0 fields are unused).
    pub fn bitzek2006() -> Self {
        Self {
            n_delay: 5,
            f_inc: 1.1,
            f_dec: 0.5,
            alpha_start: 0.1,
            f_alpha: 0.99,
            dt_max_ratio: 10.0,
            dt_min_ratio: 0.02,
            n_negative_max: 2000,
        }
    }

    /// Guénolé et al. 2020 (Table 1, as in LAMMPS `min_style fire`): N_delay 20, f_inc 1.1,
    /// f_dec 0.5, alpha_start 0.25, f_alpha 0.99, dt_max = 10 dt, dt_min = 0.02 dt,
    /// N_(P<0),max 2000.
    pub fn guenole2020() -> Self {
        Self {
            n_delay: 20,
            alpha_start: 0.25,
            ..Self::bitzek2006()
        }
    }

    /// The published parameters of `variant`.
    pub fn published(variant: FireVariant) -> Self {
        match variant {
            FireVariant::Bitzek2006 => Self::bitzek2006(),
            FireVariant::Guenole2020 => Self::guenole2020(),
        }
    }
}

/// The FIRE minimiser: damped dynamics whose velocity is steered towards the force and
/// whose step grows while the power P = F . v stays positive.
#[derive(Debug, Clone)]
pub struct Fire {
    /// The variant.
    pub variant: FireVariant,
    /// Mass m per node (kg); paper 5e-9. It only sets the time scale.
    pub mass: f64,
    /// The starting step dt_start. Default `Auto { safety: 0.05 }`, so that
    /// dt_max = 10 dt_start is half the Verlet limit at the start (the stiffest mode
    /// stiffens by 1.7x on the way to the disc).
    pub dt: TimeStep,
    /// The published parameters.
    pub params: FireParams,
    /// Largest node displacement per step as a fraction of the problem's length scale
    /// (FIRE's `maxmove`, dimensionless); default `None` here,
    /// [`crate::dynamics::DEFAULT_MAX_MOVE`] through [`crate::MethodSettings`].
    pub max_move: Option<f64>,
    dt0: f64,
    dmax: f64,
    alpha: f64,
    n_positive: u32,
    n_negative: u32,
    steps: u64,
    retries: u32,
    prev_x: Vec<Point3<f64>>,
    prev_g: Vec<Vector3<f64>>,
    e_ref: f64,
}

impl Fire {
    /// FIRE with mass m (kg) and the default step.
    pub fn new(variant: FireVariant, mass: f64) -> Self {
        Self {
            variant,
            mass,
            dt: TimeStep::Auto { safety: 0.05 },
            params: FireParams::published(variant),
            max_move: None,
            dt0: 0.0,
            dmax: f64::INFINITY,
            alpha: 0.0,
            n_positive: 0,
            n_negative: 0,
            steps: 0,
            retries: 0,
            prev_x: Vec::new(),
            prev_g: Vec::new(),
            e_ref: f64::INFINITY,
        }
    }

    /// Sets the starting step.
    pub fn with_dt(mut self, dt: TimeStep) -> Self {
        self.dt = dt;
        self
    }

    /// Limits each step's largest node displacement to `max_move` times the problem's
    /// length scale (`None`: no limit).
    pub fn with_max_move(mut self, max_move: Option<f64>) -> Self {
        self.max_move = max_move;
        self
    }

    fn name(&self) -> &'static str {
        match self.variant {
            FireVariant::Bitzek2006 => "fire",
            FireVariant::Guenole2020 => "fire2",
        }
    }

    /// v <- (1 - alpha) v + alpha |v| F/|F|.
    fn mix<T>(&self, s: &mut State<T>) {
        let vnorm = dot(vectors_as_flat(&s.v), vectors_as_flat(&s.v)).sqrt();
        let fnorm = dot(vectors_as_flat(&s.grad), vectors_as_flat(&s.grad)).sqrt();
        if fnorm > 0.0 {
            let c = self.alpha * vnorm / fnorm;
            for (v, g) in s.v.iter_mut().zip(&s.grad) {
                *v = *v * (1.0 - self.alpha) - g * c;
            }
        }
    }

    fn power<T>(s: &State<T>) -> f64 {
        -dot(vectors_as_flat(&s.grad), vectors_as_flat(&s.v))
    }
}

impl<P: Problem> Solver<P> for Fire {
    fn name(&self) -> &'static str {
        Fire::name(self)
    }

    fn init(&mut self, problem: &mut P, state: &mut State<P::Terms>) -> Result<(), IntegrateError> {
        crate::error::check_mass(self.mass)?;
        if self.dt0 == 0.0 {
            self.dt0 = match self.dt {
                TimeStep::Fixed(dt) if dt > 0.0 && dt.is_finite() => dt,
                TimeStep::Fixed(dt) => {
                    return Err(IntegrateError::InvalidParameter {
                        name: "dt",
                        value: dt,
                        reason: "must be positive and finite (s)",
                    });
                }
                TimeStep::Auto { safety } => auto_dt(problem, &state.x, self.mass, safety)?.0,
            };
            state.dt = self.dt0;
        }
        self.dmax = resolve_max_move(problem, self.max_move)?;
        state.mass = Some(self.mass);
        for v in &mut state.v {
            *v = Vector3::zeros();
        }
        self.alpha = self.params.alpha_start;
        self.n_positive = 0;
        self.n_negative = 0;
        self.steps = 0;
        self.retries = 0;
        self.prev_x.clone_from(&state.x);
        self.prev_g.clone_from(&state.grad);
        self.e_ref = state.energy.map_or(f64::INFINITY, |e| e.total.abs());
        Ok(())
    }

    fn next_iter(
        &mut self,
        problem: &mut P,
        s: &mut State<P::Terms>,
    ) -> Result<(), IntegrateError> {
        let p = self.params;
        let (dt_max, dt_min) = (p.dt_max_ratio * self.dt0, p.dt_min_ratio * self.dt0);
        let m = self.mass;
        self.prev_x.clone_from(&s.x);
        self.prev_g.clone_from(&s.grad);
        let result = match self.variant {
            FireVariant::Guenole2020 => {
                let power = Self::power(s);
                if power > 0.0 {
                    self.n_positive += 1;
                    self.n_negative = 0;
                    if self.n_positive > p.n_delay {
                        s.dt = (s.dt * p.f_inc).min(dt_max);
                        self.alpha *= p.f_alpha;
                    }
                } else {
                    self.n_positive = 0;
                    self.n_negative += 1;
                    if self.n_negative > p.n_negative_max {
                        return Err(IntegrateError::unstable(
                            "fire2",
                            s.iter + 1,
                            s.time,
                            s.dt,
                            Instability::EnergyBlowUp { ratio: f64::NAN },
                        ));
                    }
                    if self.steps >= u64::from(p.n_delay) {
                        if s.dt * p.f_dec >= dt_min {
                            s.dt *= p.f_dec;
                        }
                        self.alpha = p.alpha_start;
                    }
                    let h = 0.5 * s.dt;
                    for (x, v) in s.x.iter_mut().zip(&mut s.v) {
                        *x -= *v * h;
                        *v = Vector3::zeros();
                    }
                }
                let dt = s.dt;
                for (v, g) in s.v.iter_mut().zip(&s.grad) {
                    *v -= g * (dt / m);
                }
                self.mix(s);
                limit_moves(&mut s.v, dt, self.dmax);
                for (x, v) in s.x.iter_mut().zip(&s.v) {
                    *x += *v * dt;
                }
                problem.gradient_into(&s.x, &mut s.grad)
            }
            FireVariant::Bitzek2006 => {
                let (dt, h) = (s.dt, 0.5 * s.dt);
                for (v, g) in s.v.iter_mut().zip(&s.grad) {
                    *v -= g * (h / m);
                }
                limit_moves(&mut s.v, dt, self.dmax);
                for (x, v) in s.x.iter_mut().zip(&s.v) {
                    *x += *v * dt;
                }
                let r = problem.gradient_into(&s.x, &mut s.grad);
                if r.is_ok() {
                    for (v, g) in s.v.iter_mut().zip(&s.grad) {
                        *v -= g * (h / m);
                    }
                    let power = Self::power(s);
                    self.mix(s);
                    if power > 0.0 {
                        self.n_positive += 1;
                        if self.n_positive > p.n_delay {
                            s.dt = (s.dt * p.f_inc).min(dt_max);
                            self.alpha *= p.f_alpha;
                        }
                    } else {
                        self.n_positive = 0;
                        s.dt *= p.f_dec;
                        self.alpha = p.alpha_start;
                        for v in &mut s.v {
                            *v = Vector3::zeros();
                        }
                    }
                }
                r
            }
        };
        s.energy = None;
        // The membrane energies are non-negative and FIRE only removes energy, so a kinetic
        // energy above twice the starting energy means an unstable step: back off too.
        let ke = 0.5 * m * dot(vectors_as_flat(&s.v), vectors_as_flat(&s.v));
        let result = match result {
            Ok(()) if ke.is_nan() || ke > 2.0 * self.e_ref => Err(Instability::EnergyBlowUp {
                ratio: ke / self.e_ref,
            }),
            r => r.map_err(Instability::Evaluation),
        };
        match result {
            Ok(()) => {
                s.time += s.dt;
                self.steps += 1;
                self.retries = 0;
                Ok(())
            }
            Err(cause) => {
                // Back off: return to the last good positions at rest with a smaller step.
                self.retries += 1;
                s.x.clone_from(&self.prev_x);
                s.grad.clone_from(&self.prev_g);
                for v in &mut s.v {
                    *v = Vector3::zeros();
                }
                s.dt *= p.f_dec;
                self.alpha = p.alpha_start;
                self.n_positive = 0;
                if self.retries > 30 {
                    Err(IntegrateError::unstable(
                        Fire::name(self),
                        s.iter + 1,
                        s.time,
                        s.dt,
                        cause,
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }

    fn mass(&self) -> Option<f64> {
        Some(self.mass)
    }
}
