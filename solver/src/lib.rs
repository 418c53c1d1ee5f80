//! `solver`: our own optimisation engine for the step-climbing planner.
//!
//! * [`qp`]: a dense **dual active-set** convex QP solver (Goldfarb–Idnani / DAQP
//!   style) with a proximal-point outer loop for semidefinite `P`, warm starts and a
//!   workspace that is allocated once. See the module docs for why this method.
//! * [`miqp`]: branch and bound for mixed-integer convex QPs on top of [`qp`]:
//!   presolve, equality elimination, reliability branching, warm-started nodes
//!   with a dual-bound cutoff, and a fixed-size node pool.
//! * [`mps`]: MPS/QPS reader and writer (free and fixed format).
//!
//! Problem form (see [`QpProblem`]):
//!
//! ```text
//! minimise ½ xᵀPx + qᵀx + c0   subject to   l ≤ Ax ≤ u,   lb ≤ x ≤ ub
//! ```
//!
//! Conventions borrowed from Clarabel: bad *input* is an [`Error`]; a solve that ran
//! returns a [`Solution`] with a [`Status`], whatever the outcome.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

extern crate alloc;

pub mod clock;
pub mod error;
pub mod miqp;
pub mod mps;
pub mod problem;
pub mod qp;
pub mod settings;
pub mod solution;

pub use clock::Clock;
#[cfg(feature = "std")]
pub use clock::StdClock;
pub use error::Error;
pub use problem::{QpProblem, VarKind};
pub use qp::{QpSolver, WarmState};
pub use settings::{Settings, SettingsBuilder};
pub use solution::{Solution, Status};
