//! When a run stops ([`StopCriteria`]) and why it stopped ([`Stop`]), shared by the driver
//! and the solvers (a solver may give its own reason through [`crate::Solver::terminate`]).

/// Tolerance on the largest node force max_i |F_i|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceTolerance {
    /// Stop when max |F_i| < this (N).
    Absolute(f64),
    /// Stop when max |F_i| < this times max |F_i| at the start (dimensionless).
    Relative(f64),
}

/// When to stop. Every criterion that is set is checked; the first met stops the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopCriteria {
    /// Largest node force below a tolerance. Default `Relative(1e-6)`.
    pub max_force: Option<ForceTolerance>,
    /// Relative change of the energy (potential plus kinetic) between two checks
    /// `|E_k - E_(k-1)| <= tol * |E_k|`, checked every `energy_stride` iterations.
    /// Default `None` (it costs an energy evaluation per check for the time steppers).
    pub energy_change: Option<f64>,
    /// Iterations between energy-change checks, default 100.
    pub energy_stride: u64,
    /// Iteration count, default 1,000,000.
    pub max_steps: u64,
    /// Model time (s), default `None`.
    pub max_time: Option<f64>,
}

impl Default for StopCriteria {
    fn default() -> Self {
        Self {
            max_force: Some(ForceTolerance::Relative(1e-6)),
            energy_change: None,
            energy_stride: 100,
            max_steps: 1_000_000,
            max_time: None,
        }
    }
}

impl StopCriteria {
    /// Sets the force tolerance.
    pub fn with_max_force(mut self, tol: ForceTolerance) -> Self {
        self.max_force = Some(tol);
        self
    }
    /// Removes the force tolerance.
    pub fn without_max_force(mut self) -> Self {
        self.max_force = None;
        self
    }
    /// Sets the relative energy change and its stride.
    pub fn with_energy_change(mut self, tol: f64, stride: u64) -> Self {
        self.energy_change = Some(tol);
        self.energy_stride = stride.max(1);
        self
    }
    /// Sets the iteration count.
    pub fn with_max_steps(mut self, n: u64) -> Self {
        self.max_steps = n;
        self
    }
    /// Sets the model time (s).
    pub fn with_max_time(mut self, t: f64) -> Self {
        self.max_time = Some(t);
        self
    }
}

/// Which criterion stopped a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// max |F_i| fell below the tolerance.
    ForceTolerance,
    /// The relative energy change fell below its tolerance.
    EnergyChange,
    /// The iteration count was reached.
    MaxSteps,
    /// The model time was reached.
    ModelTime,
    /// The solver could make no further progress at round-off (a minimiser whose line
    /// search can no longer resolve an energy decrease); `state.grad` tells how close.
    RoundOff,
}
