//! Errors of the integrators and minimisers.

use crate::problem::EvalFailure;
use std::fmt;
use thiserror::Error;

/// What went wrong in an unstable step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Instability {
    /// The problem could not be evaluated (non-finite, folded hinge, degenerate face).
    Evaluation(EvalFailure),
    /// The kinetic plus potential energy grew to `ratio` times its starting value, which a
    /// damped (dissipative) dynamics cannot do.
    EnergyBlowUp {
        /// E(t) / E(0), dimensionless.
        ratio: f64,
    },
    /// The largest node force grew to `ratio` times its starting value.
    ForceBlowUp {
        /// max|F|(t) / max|F|(0), dimensionless.
        ratio: f64,
    },
}

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Evaluation(e) => write!(f, "{e}"),
            Self::EnergyBlowUp { ratio } => write!(f, "energy blew up ({ratio:.3e} x its start)"),
            Self::ForceBlowUp { ratio } => {
                write!(f, "largest force blew up ({ratio:.3e} x its start)")
            }
        }
    }
}

/// Error of a run. Never carries a non-finite state.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrateError {
    /// The starting configuration cannot be evaluated.
    #[error("the starting configuration cannot be evaluated: {0}")]
    InitialState(EvalFailure),
    /// The starting positions do not match the problem.
    #[error("{got} starting positions for a problem with {expected} nodes")]
    PositionCount {
        /// Nodes of the problem.
        expected: usize,
        /// Positions given.
        got: usize,
    },
    /// A parameter is out of its range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// An unknown method name.
    #[error("unknown method '{0}' (expected verlet, euler, fire, fire2, lbfgs or plbfgs)")]
    UnknownMethod(String),
    /// The run became unstable and could not recover.
    #[error(
        "{method}: unstable at step {step} (t = {time:.6e} s, dt = {dt:.3e} s): {cause}; \
         likely cause: {hint}{}",
        suggested_dt.map(|s| format!("; suggested dt <= {s:.3e} s")).unwrap_or_default()
    )]
    Unstable {
        /// The method.
        method: &'static str,
        /// The step at which it failed.
        step: u64,
        /// Model time at the failure (s).
        time: f64,
        /// The step in use (s).
        dt: f64,
        /// What was detected.
        cause: Instability,
        /// The most likely reason, in words.
        hint: &'static str,
        /// A step (s) expected to be stable, when known: at most half of `dt`, and no more
        /// than half the Verlet limit from Lanczos estimates at the start and at the last
        /// state that passed the checks (see [`crate::Executor`]).
        suggested_dt: Option<f64>,
    },
    /// The line search could not find an acceptable step.
    #[error("{method}: line search failed at iteration {step}: {reason}")]
    LineSearch {
        /// The method.
        method: &'static str,
        /// The iteration.
        step: u64,
        /// Why.
        reason: &'static str,
    },
}

impl IntegrateError {
    /// An [`IntegrateError::Unstable`] with a hint chosen from the cause.
    pub(crate) fn unstable(
        method: &'static str,
        step: u64,
        time: f64,
        dt: f64,
        cause: Instability,
    ) -> Self {
        let hint = match cause {
            Instability::Evaluation(EvalFailure::FoldedHinge { .. })
            | Instability::Evaluation(EvalFailure::DegenerateFace { .. }) => {
                "a step too large for the stiffest mode (or a mesh tangled by it)"
            }
            _ => "the time step exceeds the stability limit 2/sqrt(lambda_max/m)",
        };
        Self::Unstable {
            method,
            step,
            time,
            dt,
            cause,
            hint,
            suggested_dt: None,
        }
    }
}

/// Checks a particle mass m (kg): it must be positive and finite.
pub(crate) fn check_mass(mass: f64) -> Result<(), IntegrateError> {
    if mass > 0.0 && mass.is_finite() {
        Ok(())
    } else {
        Err(IntegrateError::InvalidParameter {
            name: "mass",
            value: mass,
            reason: "must be positive and finite (kg)",
        })
    }
}
