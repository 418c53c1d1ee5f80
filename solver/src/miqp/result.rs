//! The outcome of a branch-and-bound solve.

use alloc::vec::Vec;

/// How a branch-and-bound solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MiqpStatus {
    /// The incumbent is optimal within the gap tolerances.
    Optimal,
    /// Proven: no point satisfies the constraints and the integrality.
    Infeasible,
    /// The continuous relaxation is unbounded below.
    Unbounded,
    /// Time limit: the best incumbent (if any) with the proven bound.
    TimeLimit,
    /// Node limit, or the open-node pool (fixed at setup) is full.
    NodeLimit,
    /// A relaxation that could not be solved even from a cold start left part of
    /// the tree unproven; the incumbent (if any) is feasible, not proven optimal.
    NumericalError,
}

impl MiqpStatus {
    /// The snake_case name used in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            MiqpStatus::Optimal => "optimal",
            MiqpStatus::Infeasible => "infeasible",
            MiqpStatus::Unbounded => "unbounded",
            MiqpStatus::TimeLimit => "time_limit",
            MiqpStatus::NodeLimit => "node_limit",
            MiqpStatus::NumericalError => "numerical_error",
        }
    }
}

impl core::fmt::Display for MiqpStatus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What became of the caller's starting point ([`crate::miqp::MiqpSolver::set_start`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartOutcome {
    /// No starting point was given.
    NotGiven,
    /// Its integer values, with the continuous part re-optimised, gave the first
    /// incumbent.
    Used,
    /// Ignored: its integer values are not integral, outside the bounds, or admit
    /// no feasible continuous part.
    Rejected,
}

impl StartOutcome {
    /// The snake_case name used in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            StartOutcome::NotGiven => "not_given",
            StartOutcome::Used => "used",
            StartOutcome::Rejected => "rejected",
        }
    }
}

/// Counters of one solve, for tuning and the benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MiqpStats {
    /// Integer columns fixed by presolve (bounds implied by the rows).
    pub fixed_by_presolve: usize,
    /// Integer bounds tightened by presolve (fixings included).
    pub bounds_tightened: usize,
    /// Big-M coefficients tightened with the root's propagated bounds.
    pub big_m_tightened: usize,
    /// Binaries fixed by probing (one value propagates to a contradiction).
    pub fixed_by_probing: usize,
    /// Rows whose cover probing tightened the root box.
    pub covers_probed: usize,
    /// Coefficients tightened with the bounds that probing a binary implies.
    pub big_m_probed: usize,
    /// Nodes proven infeasible by bound propagation (no QP solved).
    pub propagation_prunes: usize,
    /// Nodes whose integer bounds propagation tightened.
    pub node_fixings: usize,
    /// Nodes where reduced-cost fixing tightened integer bounds.
    pub reduced_cost_fixings: usize,
    /// QP solves of strong-branching probes.
    pub strong_probes: usize,
    /// Variables fixed at a node because one strong-branching child was pruned.
    pub strong_fixings: usize,
    /// Node QPs stopped early by the dual bound.
    pub cutoffs: usize,
    /// Pooled nodes that started from their parent's saved factorisation (the
    /// others rebuild it from the parent's working set).
    pub node_factors_reused: usize,
    /// Incumbents found, by source.
    pub incumbents_start: usize,
    pub incumbents_rounding: usize,
    /// Incumbents from the diving heuristic at the root.
    pub incumbents_diving: usize,
    pub incumbents_tree: usize,
    /// Times the binary regularisation was raised after a node QP failed twice.
    pub regularization_raised: usize,
    /// Nodes whose relaxation failed even from a cold start.
    pub unresolved: usize,
    /// Objective of the root relaxation, in the original units (NaN if it was not
    /// solved).
    pub root_bound: f64,
    /// Time to the first incumbent (NaN if none), seconds.
    pub first_incumbent_s: f64,
}

impl MiqpStats {
    /// Take presolve's counters from `other` (a solve that skips presolve on
    /// unchanged data reports what it found).
    pub(crate) fn copy_presolve_from(&mut self, other: &MiqpStats) {
        self.fixed_by_presolve = other.fixed_by_presolve;
        self.bounds_tightened = other.bounds_tightened;
        self.big_m_tightened = other.big_m_tightened;
        self.fixed_by_probing = other.fixed_by_probing;
        self.covers_probed = other.covers_probed;
        self.big_m_probed = other.big_m_probed;
    }
}

/// A branch-and-bound result.
#[derive(Debug, Clone)]
pub struct MiqpSolution {
    pub status: MiqpStatus,
    /// Whether `x` holds a feasible point (integral, constraints met).
    pub has_incumbent: bool,
    /// The incumbent, or zeros without one.
    pub x: Vec<f64>,
    /// Objective of the incumbent on the original data, constant included (NaN
    /// without one).
    pub objective: f64,
    /// Proven lower bound on the optimum (−inf if none; +inf when infeasible).
    pub bound: f64,
    /// Relative gap (objective − bound) / max(|objective|, 1e-10); +inf without an
    /// incumbent.
    pub gap: f64,
    /// Absolute gap objective − bound.
    pub abs_gap: f64,
    /// Nodes solved.
    pub nodes: usize,
    /// Active-set iterations over all node QPs and probes.
    pub qp_iterations: usize,
    /// Wall time of the solve by the caller's clock, seconds.
    pub solve_time_s: f64,
    pub start: StartOutcome,
    pub stats: MiqpStats,
}
