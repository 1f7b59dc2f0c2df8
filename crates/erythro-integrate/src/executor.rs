//! The one driver: stop criteria, observers, safety checks and saddle escapes around any
//! [`Solver`].

use crate::error::{Instability, IntegrateError};
use crate::perturb::{Perturbation, rms_radius};
use crate::precond::LaplacianPreconditioner;
use crate::problem::{Counting, Energy, EvalFailure, Problem, all_finite, as_flat};
use crate::solver::Solver;
use crate::stability::{
    Curvature, LanczosOptions, curvature, curvature_preconditioned, verlet_limit,
};
use crate::state::State;
use crate::stop::{ForceTolerance, Stop, StopCriteria};
use nalgebra::Point3;

/// A failing step that moved a node by more than this many mean edge lengths (the
/// problem's [`Problem::length_scale`]) was a large move, not a linear instability.
pub const LARGE_MOVE: f64 = 0.25;

const LARGE_MOVE_HINT: &str = "far from equilibrium the steps moved nodes by a large fraction \
    of an edge (a smaller dt does not cure this); keep the move limit max_move on (default \
    0.1 of the mean edge length) or raise the damping";

/// Shift c (dimensionless) of the saddle probe's preconditioner L + c I over the problem's
/// graph ([`SaddleCheck::preconditioned`]).
pub const PROBE_SHIFT: f64 = 0.1;

/// Drop tolerance (dimensionless) of the saddle probe's factor
/// ([`LaplacianPreconditioner::truncated`]).
pub const PROBE_DROP: f64 = 0.01;

/// What observers see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<T> {
    /// Iteration.
    pub iter: u64,
    /// Model time (s).
    pub time: f64,
    /// Time step (s).
    pub dt: f64,
    /// Potential energy and its terms (J).
    pub energy: Energy<T>,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Largest node force (N).
    pub max_force: f64,
    /// Mean node force magnitude (N).
    pub mean_force: f64,
}

/// Receives samples at its stride (and at the final state).
pub trait Observer<T> {
    /// Called with a sample of the state.
    fn observe(&mut self, sample: &Sample<T>);
}

/// An observer that keeps every sample.
#[derive(Debug, Clone, Default)]
pub struct History<T> {
    /// The samples, in order.
    pub samples: Vec<Sample<T>>,
}

impl<T: Copy> Observer<T> for History<T> {
    fn observe(&mut self, sample: &Sample<T>) {
        self.samples.push(*sample);
    }
}

/// The saddle probe run when a stop criterion is met: a Lanczos estimate of the lowest
/// Hessian eigenvalue; if it is clearly negative the run steps along its eigenvector and
/// goes on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaddleCheck {
    /// Lanczos options of the probe (its start vector is random and seeded).
    pub lanczos: LanczosOptions,
    /// A saddle is `lambda_min < -threshold * lambda_max` (dimensionless), default `1e-5`.
    pub threshold: f64,
    /// Escape step: largest node displacement relative to the RMS radius of the starting
    /// configuration, default `1e-2`.
    pub relative_step: f64,
    /// Escapes allowed before the run stops where it is, default 10.
    pub max_escapes: u32,
    /// Lanczos options of the preconditioned probe
    /// ([`crate::stability::curvature_preconditioned`]), used instead of `lanczos` when the
    /// problem has [`Problem::graph_edges`]: on L^-1 H L^-T, P = L L^T the shifted graph
    /// Laplacian (shift [`PROBE_SHIFT`], drop tolerance [`PROBE_DROP`]), which the driver
    /// factors once per run, for every method alike. Default 30 steps of forward
    /// differences with relative step `1e-7` (31 + 2 evaluations). On fib774 it finds the
    /// sphere's negative curvature (-1.6e-8 N/m), which 60 plain steps (120 evaluations) do
    /// not (+5.9e-8); `docs/model.md`, "Minimisers". `None` for the plain probe always.
    pub preconditioned: Option<LanczosOptions>,
}

impl Default for SaddleCheck {
    fn default() -> Self {
        Self {
            lanczos: LanczosOptions {
                steps: 60,
                ..LanczosOptions::default()
            },
            threshold: 1e-5,
            relative_step: 1e-2,
            max_escapes: 10,
            preconditioned: Some(LanczosOptions {
                steps: 30,
                relative_step: 1e-7,
                forward: true,
                ..LanczosOptions::default()
            }),
        }
    }
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct Outcome<T> {
    /// The final state (finite by construction).
    pub state: State<T>,
    /// Potential energy at the final positions (J).
    pub energy: Energy<T>,
    /// What stopped the run.
    pub stop: Stop,
    /// Largest node force at the end (N).
    pub max_force: f64,
    /// Mean node force magnitude at the end (N).
    pub mean_force: f64,
    /// Largest node force at the start (N).
    pub initial_max_force: f64,
    /// Gradient evaluations, including those of stability estimates and probes.
    pub n_gradient_evals: u64,
    /// Energy-only evaluations.
    pub n_energy_evals: u64,
    /// Saddles left along a negative-curvature direction.
    pub saddle_escapes: u32,
    /// Lowest Hessian eigenvalue at the end (N/m), when the saddle probe ran.
    pub lambda_min: Option<f64>,
}

/// Drives a [`Solver`] on a [`Problem`] from starting positions to a stop criterion.
///
/// Each iteration: the solver advances the state; the driver checks that it is finite and
/// that a time stepper's energy has not blown up (kinetic energy above
/// `blow_up` times the starting energy, or max |F| above `blow_up^3` times its start);
/// observers get samples at their stride; the criteria are checked. Energies are
/// evaluated only when an observer or criterion needs them.
pub struct Executor<'o, P: Problem, S> {
    problem: Counting<P>,
    solver: S,
    criteria: StopCriteria,
    observers: Vec<(&'o mut dyn Observer<P::Terms>, u64)>,
    perturbation: Option<Perturbation>,
    saddle: Option<SaddleCheck>,
    blow_up: f64,
    /// The saddle probe's preconditioner (built at the first probe).
    probe_pre: Option<LaplacianPreconditioner>,
}

impl<'o, P: Problem, S: Solver<Counting<P>>> Executor<'o, P, S> {
    /// A driver with the default [`StopCriteria`], no observers, no perturbation and no
    /// saddle probe.
    pub fn new(problem: P, solver: S) -> Self {
        Self {
            problem: Counting::new(problem),
            solver,
            criteria: StopCriteria::default(),
            observers: Vec::new(),
            perturbation: None,
            saddle: None,
            blow_up: 100.0,
            probe_pre: None,
        }
    }

    /// Sets the stop criteria.
    pub fn with_criteria(mut self, criteria: StopCriteria) -> Self {
        self.criteria = criteria;
        self
    }

    /// Adds an observer called every `stride` iterations (and at the end).
    pub fn with_observer(mut self, observer: &'o mut dyn Observer<P::Terms>, stride: u64) -> Self {
        self.observers.push((observer, stride.max(1)));
        self
    }

    /// Perturbs the starting positions (symmetry breaking) before the run.
    pub fn with_perturbation(mut self, perturbation: Option<Perturbation>) -> Self {
        self.perturbation = perturbation;
        self
    }

    /// Runs the saddle probe whenever a stop criterion is met.
    pub fn with_saddle_check(mut self, check: Option<SaddleCheck>) -> Self {
        self.saddle = check;
        self
    }

    /// The saddle probe at `x`: preconditioned when the check asks for it and the problem
    /// has a graph, else plain. The preconditioner is the driver's own, whatever the solver
    /// keeps: factored at the first probe of a run and reused by the probes after escapes.
    fn probe(&mut self, x: &[Point3<f64>], check: &SaddleCheck) -> Result<Curvature, EvalFailure> {
        if let Some(options) = &check.preconditioned {
            let n = x.len();
            if self.probe_pre.as_ref().is_none_or(|p| p.n() != n) {
                self.probe_pre = self.problem.graph_edges().and_then(|e| {
                    LaplacianPreconditioner::truncated(n, e, PROBE_SHIFT, PROBE_DROP)
                });
            }
            if let Some(pre) = &mut self.probe_pre {
                return curvature_preconditioned(&mut self.problem, x, options, pre);
            }
        }
        curvature(&mut self.problem, x, &check.lanczos)
    }

    /// Runs from `x0` (m).
    pub fn run(mut self, x0: &[Point3<f64>]) -> Result<Outcome<P::Terms>, IntegrateError> {
        let n = self.problem.n_vertices();
        if x0.len() != n {
            return Err(IntegrateError::PositionCount {
                expected: n,
                got: x0.len(),
            });
        }
        let mut state = State::new(x0.to_vec());
        if let Some(p) = &self.perturbation {
            p.apply(&mut state.x);
        }
        let start = state.x.clone();
        let scale = rms_radius(&start);
        let e0 = self
            .problem
            .energy_and_gradient_into(&state.x, &mut state.grad)
            .map_err(IntegrateError::InitialState)?;
        state.energy = Some(e0);
        state.mass = self.solver.mass();
        self.solver.init(&mut self.problem, &mut state)?;
        let f0 = state.max_force();
        let e_ref = e0.total.abs() + state.kinetic_energy();
        let mut last_energy: Option<f64> = None;
        let mut escapes = 0u32;
        let mut lambda_min = None;
        // The last state that passed the safety checks (time steppers only), where a failed
        // run's suggested dt is estimated.
        let timed = self.solver.mass().is_some();
        let mut last_good = start.clone();
        self.observe(&mut state, true)?;
        // max |F_i| of the current state once a pass has computed it, so that no other pass
        // computes it again.
        let mut fmax = Some(f0);
        let stop = loop {
            let mut stop = self.check(&mut state, fmax, f0, &mut last_energy)?;
            if stop.is_none() {
                stop = self.solver.terminate(&state);
            }
            if let Some(stop) = stop {
                let converged = matches!(
                    stop,
                    Stop::ForceTolerance | Stop::EnergyChange | Stop::RoundOff
                );
                if let (true, Some(check)) = (converged, self.saddle) {
                    let c = self
                        .probe(&state.x, &check)
                        .map_err(|e| self.unstable(&state, Instability::Evaluation(e)))?;
                    lambda_min = Some(c.lambda_min);
                    if c.lambda_min < -check.threshold * c.lambda_max.abs()
                        && escapes < check.max_escapes
                    {
                        escape(
                            &mut self.problem,
                            &mut state,
                            &c.min_direction,
                            check.relative_step * scale,
                        )
                        .map_err(|e| self.unstable(&state, Instability::Evaluation(e)))?;
                        escapes += 1;
                        last_energy = None;
                        fmax = None;
                        self.solver.init(&mut self.problem, &mut state)?;
                        continue;
                    }
                }
                break stop;
            }
            self.solver
                .next_iter(&mut self.problem, &mut state)
                .map_err(|e| self.suggest_dt(e, &state, &start, &last_good))?;
            state.iter += 1;
            fmax = self
                .safety(&state, f0, e_ref)
                .map_err(|e| self.suggest_dt(e, &state, &start, &last_good))?;
            if timed {
                last_good.copy_from_slice(&state.x);
            }
            if let Some(f) = self.observe(&mut state, false)? {
                fmax = Some(f);
            }
        };
        self.observe_final(&mut state)?;
        let energy = self.ensure_energy(&mut state)?;
        let (max_force, mean_force) = state.force_stats();
        Ok(Outcome {
            energy,
            stop,
            max_force,
            mean_force,
            initial_max_force: f0,
            n_gradient_evals: self.problem.n_gradient,
            n_energy_evals: self.problem.n_energy,
            saddle_escapes: escapes,
            lambda_min,
            state,
        })
    }

    /// The criteria at `state`; `fmax` is its max |F_i| when already known.
    fn check(
        &mut self,
        state: &mut State<P::Terms>,
        fmax: Option<f64>,
        f0: f64,
        last_energy: &mut Option<f64>,
    ) -> Result<Option<Stop>, IntegrateError> {
        let c = self.criteria;
        if let Some(tol) = c.max_force {
            let limit = match tol {
                ForceTolerance::Absolute(a) => a,
                ForceTolerance::Relative(r) => r * f0,
            };
            if fmax.unwrap_or_else(|| state.max_force()) < limit {
                return Ok(Some(Stop::ForceTolerance));
            }
        }
        if let Some(tol) = c.energy_change
            && state.iter % c.energy_stride == 0
            && state.iter > 0
        {
            let e = self.ensure_energy(state)?.total + state.kinetic_energy();
            if let Some(prev) = *last_energy
                && (e - prev).abs() <= tol * e.abs()
            {
                return Ok(Some(Stop::EnergyChange));
            }
            *last_energy = Some(e);
        }
        if state.iter >= c.max_steps {
            return Ok(Some(Stop::MaxSteps));
        }
        if let Some(t) = c.max_time {
            // A small allowance so that round-off in the accumulated time does not add a step.
            if state.time >= t * (1.0 - 1e-12) {
                return Ok(Some(Stop::ModelTime));
            }
        }
        Ok(None)
    }

    /// The safety checks after a step; returns max |F_i| when it computed it (time steppers).
    fn safety(
        &self,
        state: &State<P::Terms>,
        f0: f64,
        e_ref: f64,
    ) -> Result<Option<f64>, IntegrateError> {
        if !all_finite(as_flat(&state.x))
            || !all_finite(crate::problem::vectors_as_flat(&state.grad))
        {
            return Err(self.unstable(
                state,
                Instability::Evaluation(crate::EvalFailure::NonFinite),
            ));
        }
        if state.mass.is_some() {
            let ke = state.kinetic_energy();
            if !ke.is_finite() {
                return Err(self.unstable(
                    state,
                    Instability::Evaluation(crate::EvalFailure::NonFinite),
                ));
            }
            if e_ref > 0.0 && ke > self.blow_up * e_ref {
                return Err(self.unstable(state, Instability::EnergyBlowUp { ratio: ke / e_ref }));
            }
            let fmax = state.max_force();
            let limit = self.blow_up.powi(3) * f0;
            if f0 > 0.0 && fmax > limit {
                return Err(self.unstable(state, Instability::ForceBlowUp { ratio: fmax / f0 }));
            }
            return Ok(Some(fmax));
        }
        Ok(None)
    }

    fn unstable(&self, state: &State<P::Terms>, cause: Instability) -> IntegrateError {
        IntegrateError::unstable(self.solver.name(), state.iter, state.time, state.dt, cause)
    }

    /// Fills in a suggested dt, the smallest of half the Verlet limit from fresh Lanczos
    /// estimates at the start and at the last state that passed the checks, and half the
    /// step that failed; and names large moves as the likely cause when the failing step
    /// moved a node by more than [`LARGE_MOVE`] mean edge lengths at a dt inside the Verlet
    /// limit at the start.
    fn suggest_dt(
        &mut self,
        mut e: IntegrateError,
        state: &State<P::Terms>,
        start: &[Point3<f64>],
        last_good: &[Point3<f64>],
    ) -> IntegrateError {
        let IntegrateError::Unstable {
            dt,
            suggested_dt,
            hint,
            ..
        } = &mut e
        else {
            return e;
        };
        let Some(m) = self.solver.mass() else {
            return e;
        };
        let failed = *dt;
        let mut best = if failed > 0.0 && failed.is_finite() {
            0.5 * failed
        } else {
            f64::INFINITY
        };
        // Verlet limits at the start and at the last good state.
        let mut limits = [f64::INFINITY; 2];
        for (x, limit) in [start, last_good].into_iter().zip(&mut limits) {
            if let Ok(c) = curvature(&mut self.problem, x, &LanczosOptions::default())
                && c.lambda_max > 0.0
            {
                *limit = verlet_limit(c.lambda_max, m);
            }
        }
        best = best.min(0.5 * limits[0].min(limits[1]));
        if best.is_finite() && best > 0.0 {
            *suggested_dt = Some(best);
        }
        if let Some(l) = self.problem.length_scale() {
            let moved = state
                .x
                .iter()
                .zip(last_good)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            // Large moves at a dt inside the start's linear stability limit: not a dt
            // problem (the last good state may already be tangled, so its limit is not used).
            if moved > LARGE_MOVE * l && failed < limits[0] {
                *hint = LARGE_MOVE_HINT;
            }
        }
        e
    }

    fn ensure_energy(
        &mut self,
        state: &mut State<P::Terms>,
    ) -> Result<Energy<P::Terms>, IntegrateError> {
        if let Some(e) = state.energy {
            return Ok(e);
        }
        let e = self
            .problem
            .energy(&state.x)
            .map_err(|f| self.unstable(state, Instability::Evaluation(f)))?;
        state.energy = Some(e);
        Ok(e)
    }

    /// Samples the state for the observers due at this iteration; returns the sample's
    /// max |F_i| when it took one.
    fn observe(
        &mut self,
        state: &mut State<P::Terms>,
        first: bool,
    ) -> Result<Option<f64>, IntegrateError> {
        let due = first || self.observers.iter().any(|(_, s)| state.iter % s == 0);
        if self.observers.is_empty() || !due {
            return Ok(None);
        }
        let sample = self.sample(state)?;
        for (o, s) in &mut self.observers {
            if first || state.iter % *s == 0 {
                o.observe(&sample);
            }
        }
        Ok(Some(sample.max_force))
    }

    fn observe_final(&mut self, state: &mut State<P::Terms>) -> Result<(), IntegrateError> {
        if self.observers.is_empty() {
            return Ok(());
        }
        let sample = self.sample(state)?;
        for (o, s) in &mut self.observers {
            if state.iter % *s != 0 {
                o.observe(&sample);
            }
        }
        Ok(())
    }

    fn sample(&mut self, state: &mut State<P::Terms>) -> Result<Sample<P::Terms>, IntegrateError> {
        let energy = self.ensure_energy(state)?;
        let (max_force, mean_force) = state.force_stats();
        Ok(Sample {
            iter: state.iter,
            time: state.time,
            dt: state.dt,
            energy,
            kinetic: state.kinetic_energy(),
            max_force,
            mean_force,
        })
    }
}

/// Steps from a saddle along the unit direction `u`, the sign and length (largest node
/// displacement `step` in m, halved up to seven times) chosen to lower the energy; leaves
/// the nodes at rest.
fn escape<P: Problem>(
    problem: &mut P,
    state: &mut State<P::Terms>,
    u: &[nalgebra::Vector3<f64>],
    step: f64,
) -> Result<(), crate::EvalFailure> {
    let umax = u
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let e0 = match state.energy {
        Some(e) => e.total,
        None => problem.energy(&state.x)?.total,
    };
    let mut s = step / umax;
    let mut trial = state.x.clone();
    let mut best: Option<(f64, f64)> = None;
    for _ in 0..8 {
        for sign in [1.0, -1.0] {
            for ((t, x), d) in trial.iter_mut().zip(&state.x).zip(u) {
                *t = x + d * (sign * s);
            }
            if let Ok(e) = problem.energy(&trial)
                && e.total < e0
                && best.is_none_or(|(_, b)| e.total < b)
            {
                best = Some((sign * s, e.total));
            }
        }
        if best.is_some() {
            break;
        }
        s *= 0.5;
    }
    let step = best.map(|(s, _)| s).unwrap_or(s);
    for (x, d) in state.x.iter_mut().zip(u) {
        *x += d * step;
    }
    for v in &mut state.v {
        *v = nalgebra::Vector3::zeros();
    }
    let e = problem.energy_and_gradient_into(&state.x, &mut state.grad)?;
    state.energy = Some(e);
    Ok(())
}
