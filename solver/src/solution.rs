//! The outcome of a solve.

use alloc::vec::Vec;

/// How a solve ended. Only `Optimal` comes with a certified `x`; the limits come with
/// the last iterate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Optimal,
    PrimalInfeasible,
    /// Unbounded below (the dual is infeasible).
    DualInfeasible,
    MaxIterations,
    TimeLimit,
    NumericalError,
    /// Only with a cutoff set ([`crate::QpSolver::set_cutoff`]): the dual bound reached
    /// the cutoff, so the optimum is at least that; `x` is not a solution. The
    /// objective and dual objective are that bound (f at `x`); the residuals are
    /// not measured (NaN).
    Cutoff,
}

impl Status {
    /// The snake_case name used in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::PrimalInfeasible => "primal_infeasible",
            Status::DualInfeasible => "dual_infeasible",
            Status::MaxIterations => "max_iterations",
            Status::TimeLimit => "time_limit",
            Status::NumericalError => "numerical_error",
            Status::Cutoff => "cutoff",
        }
    }
}

impl core::fmt::Display for Status {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which bound of a constraint is in the working set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActiveBound {
    Lower,
    Upper,
    /// An equality row (`l == u`) or a fixed column.
    Equality,
}

/// A solve's result. Duals follow the OSQP/Clarabel sign convention:
/// `Px + q + Aᵀy + z = 0`, with `y_i ≥ 0` when row `i` is at its upper bound and
/// `y_i ≤ 0` at its lower bound; `z` likewise for the variable bounds.
#[derive(Debug, Clone)]
pub struct Solution {
    pub status: Status,
    pub x: Vec<f64>,
    /// Row duals (m).
    pub y: Vec<f64>,
    /// Bound duals (n).
    pub z: Vec<f64>,
    /// ½xᵀPx + qᵀx + c0 at `x`.
    pub objective: f64,
    /// The Lagrangian dual function at the final multipliers, a lower bound on the
    /// optimum whatever the status, when they are dual feasible (`dual_res` within
    /// the acceptance tolerance, signs consistent with finite bounds); NaN
    /// otherwise, and not computed (NaN) for `cutoff` and the infeasibility
    /// statuses. Equal to `objective` at an optimum, up to `comp_res`. Branch and
    /// bound keeps it as the bound of a node whose primal point was rejected.
    pub dual_objective: f64,
    /// Active-set iterations over all proximal rounds.
    pub iterations: usize,
    /// Time inside the solver, by the caller's clock.
    pub solve_time_s: f64,
    /// max violation of l ≤ Ax ≤ u and lb ≤ x ≤ ub, measured on the original data.
    pub prim_res: f64,
    /// ‖Px + q + Aᵀy + z‖∞ on the original data.
    pub dual_res: f64,
    /// max |y_i · slack_i| and |z_j · slack_j| (slack to the bound the dual's sign picks).
    pub comp_res: f64,
    /// The final working set: rows first (index < m), then columns (m + j).
    pub working_set: Vec<(usize, ActiveBound)>,
}
