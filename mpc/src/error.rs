//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `mpc`. Bad input is always an error, never a panic.
#[derive(Debug, Error)]
pub enum MpcError {
    /// A parameter is out of its range; `name` is the field, `reason` says why.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParam { name: &'static str, value: f64, reason: &'static str },
    /// A per-sample input (state, step estimate, budget) is out of range.
    #[error("invalid input `{name}` = {value}: {reason}")]
    InvalidInput { name: &'static str, value: f64, reason: &'static str },
    /// A parameter file could not be parsed.
    #[error("cannot parse parameters ({format}): {message}")]
    Parse { format: &'static str, message: String },
    /// A parameter file could not be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    /// The solver refused the problem data (a bug in the builder if it happens).
    #[error("solver: {0}")]
    Solver(#[from] solver::Error),
    /// Neither the solver nor the shifted previous plan gave a trajectory that meets
    /// the constraints; the caller must fall back (e.g. stop or use eq. (26)).
    #[error("no feasible plan: {0}")]
    NoFeasiblePlan(&'static str),
}
