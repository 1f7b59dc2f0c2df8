//! Relaxation of a model's positions in place by one of erythro's minimisers or damped
//! dynamics.

use crate::buffers::{self, finite};
use crate::error::{
    ERYTHRO_ERR_BAD_LENGTH, ERYTHRO_ERR_EVALUATION, ERYTHRO_ERR_INVALID_PARAMETER, Failure, guard,
};
use crate::model::{Model, model_mut};
use erythro_integrate::{
    Executor, ForceTolerance, IntegrateError, Method, MethodSettings, ModelProblem, Stop,
    StopCriteria,
};
use std::ffi::{c_char, c_int};

/// The largest node force fell below the tolerance.
pub const ERYTHRO_STOP_FORCE_TOLERANCE: i32 = 0;
/// The relative energy change fell below its tolerance.
pub const ERYTHRO_STOP_ENERGY_CHANGE: i32 = 1;
/// `max_steps` iterations were done.
pub const ERYTHRO_STOP_MAX_STEPS: i32 = 2;
/// The model time was reached.
pub const ERYTHRO_STOP_MODEL_TIME: i32 = 3;
/// The minimiser could make no further progress at round-off.
pub const ERYTHRO_STOP_ROUND_OFF: i32 = 4;

/// What a relaxation did, all SI.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelaxInfo {
    /// Iterations done.
    pub steps: u64,
    /// Gradient (force) evaluations.
    pub n_gradient_evals: u64,
    /// Energy-only evaluations.
    pub n_energy_evals: u64,
    /// Total energy at the final positions (J).
    pub energy: f64,
    /// Largest node force |F_i| at the final positions (N).
    pub max_force: f64,
    /// Largest node force at the start (N).
    pub initial_max_force: f64,
    /// Why it stopped: one of the `ERYTHRO_STOP_*` constants.
    pub stop: i32,
}

fn stop_code(stop: Stop) -> i32 {
    match stop {
        Stop::ForceTolerance => ERYTHRO_STOP_FORCE_TOLERANCE,
        Stop::EnergyChange => ERYTHRO_STOP_ENERGY_CHANGE,
        Stop::MaxSteps => ERYTHRO_STOP_MAX_STEPS,
        Stop::ModelTime => ERYTHRO_STOP_MODEL_TIME,
        Stop::RoundOff => ERYTHRO_STOP_ROUND_OFF,
    }
}

/// Relaxes `x_inout` (`n * 3` doubles, m) under `model` until the largest node force is
/// below `relative_force_tol` times its starting value, or `max_steps` iterations.
///
/// - `method`: `"lbfgs"` (NULL), `"plbfgs"` (preconditioned, fastest on fine meshes),
///   `"fire"`, `"fire2"`, `"verlet"` or `"euler"` (the paper's damped dynamics, paper mass,
///   default damping, automatic time step).
/// - `relative_force_tol`: finite, >= 0 (0 runs to `max_steps`), e.g. 1e-6.
/// - `max_steps`: iteration bound; 0 means the default, 1,000,000.
/// - `info_out`: NULL, or receives what the run did. Reaching `max_steps` is not an error:
///   check `info_out->stop`.
///
/// On success `x_inout` holds the final positions; on any error it is left unchanged.
/// `ERYTHRO_ERR_EVALUATION` when the method fails (a folded hinge it cannot back away from,
/// a blow-up of the dynamics); the message says which.
///
/// # Safety
/// `model` must be a live handle used by no other thread; `x_inout` must point to `n * 3`
/// readable and writable doubles; `method` must be NULL or a NUL-terminated string;
/// `info_out` must be NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn erythro_relax(
    model: *mut Model,
    x_inout: *mut f64,
    n: usize,
    method: *const c_char,
    relative_force_tol: f64,
    max_steps: u64,
    info_out: *mut RelaxInfo,
) -> c_int {
    guard("erythro_relax", || {
        // SAFETY: forwarded to the caller.
        let h = unsafe { model_mut(model) }?;
        let expected = h.model.n_vertices();
        if n != expected {
            return Err(Failure::new(
                ERYTHRO_ERR_BAD_LENGTH,
                format!("x_inout: {n} vertices given, the model has {expected}"),
            ));
        }
        let method: Method = if method.is_null() {
            Method::Lbfgs
        } else {
            // SAFETY: a non-NULL method is a NUL-terminated string (the caller's promise).
            let name = buffers::utf8("method", unsafe { buffers::c_str("method", method) }?)?;
            name.parse().map_err(|_| {
                let known: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                Failure::new(
                    ERYTHRO_ERR_INVALID_PARAMETER,
                    format!("method {name:?} is unknown (one of {})", known.join(", ")),
                )
            })?
        };
        if !(relative_force_tol.is_finite() && relative_force_tol >= 0.0) {
            return Err(Failure::new(
                ERYTHRO_ERR_INVALID_PARAMETER,
                format!("relative_force_tol {relative_force_tol} must be finite and >= 0"),
            ));
        }
        let info = if info_out.is_null() {
            None
        } else {
            // SAFETY: a non-NULL info_out is one writable struct (the caller's promise).
            Some(unsafe { buffers::slice_mut("info_out", info_out, 1) }?)
        };
        // SAFETY: x_inout holds n * 3 doubles that only this view touches during the run.
        let x = unsafe { buffers::vectors_mut("x_inout", x_inout, n) }?;
        let x0: &[erythro_mesh::nalgebra::Point3<f64>] = bytemuck::cast_slice(&x[..]);
        finite("x_inout", x0)?;
        let mut criteria =
            StopCriteria::default().with_max_force(ForceTolerance::Relative(relative_force_tol));
        if max_steps > 0 {
            criteria = criteria.with_max_steps(max_steps);
        }
        let out = Executor::new(
            ModelProblem::new(&h.model),
            method.solver(&MethodSettings::paper()),
        )
        .with_criteria(criteria)
        .run(x0)
        .map_err(|e| {
            let code = match e {
                IntegrateError::InvalidParameter { .. } => ERYTHRO_ERR_INVALID_PARAMETER,
                _ => ERYTHRO_ERR_EVALUATION,
            };
            Failure::new(code, format!("{} failed: {e}", method.name()))
        })?;
        for (dst, src) in x.iter_mut().zip(&out.state.x) {
            *dst = src.coords;
        }
        if let Some(info) = info {
            info[0] = RelaxInfo {
                steps: out.state.iter,
                n_gradient_evals: out.n_gradient_evals,
                n_energy_evals: out.n_energy_evals,
                energy: out.energy.total,
                max_force: out.max_force,
                initial_max_force: out.initial_max_force,
                stop: stop_code(out.stop),
            };
        }
        Ok(())
    })
}
