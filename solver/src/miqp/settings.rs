//! Branch-and-bound settings with documented defaults, checked when built.

use crate::{Error, Settings};

/// The order in which the root dive fixes integers (each one rounded to its nearest
/// integer, the other value tried if that is infeasible).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiveOrder {
    /// The integer nearest to integral first (fractional diving).
    NearestIntegral,
    /// First the integers that round up, nearest to integral first; then those that
    /// round down. In big-M rows a binary at its upper value usually switches a row
    /// off, so the dive first lets go of what the relaxation already nearly lets go
    /// of, and keeps the choice among the rest for last.
    UpFirst,
}

/// Settings of [`crate::miqp::MiqpSolver`]. Build them with [`MiqpSettings::builder`],
/// which checks every value:
///
/// ```
/// let s = solver::miqp::MiqpSettings::builder().time_limit(0.05).node_limit(1000).build().unwrap();
/// assert_eq!(s.node_limit, 1000);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MiqpSettings {
    /// Settings of the node QPs. Their `time_limit` is ignored: the tree's limit counts.
    pub qp: Settings,
    /// Wall-clock limit of a solve, in seconds. Default `+inf`.
    pub time_limit: f64,
    /// Largest number of nodes (QP relaxations solved in the tree, strong-branching
    /// probes not counted). Default `1_000_000`.
    pub node_limit: usize,
    /// Stop when incumbent − bound ≤ this. Default `1e-6`.
    pub abs_gap: f64,
    /// Stop when (incumbent − bound) / max(|incumbent|, 1e-10) ≤ this. Default `1e-6`.
    pub rel_gap: f64,
    /// A value within this of an integer counts as integral. Default `1e-6`.
    pub int_tol: f64,
    /// Capacity of the open-node pool, fixed at setup (each node keeps its integer
    /// bounds and its parent's working set). When it runs low the search switches to
    /// depth first; when it is full the solve stops with `NodeLimit`. Default `4096`.
    pub max_open_nodes: usize,
    /// Bound propagation over the rows before the search, which also fixes the
    /// binaries the bounds imply. Default `true`.
    pub presolve: bool,
    /// Eliminate the equality rows over continuous columns before the search
    /// (`x = T y + t`, see the `reduce` module): the QP then works on fewer columns
    /// and its working sets hold no equalities. Default `true`.
    pub eliminate_equalities: bool,
    /// Bound propagation at every node after branching, and at the root after
    /// strong branching's fixings: proves nodes infeasible without a QP and fixes
    /// the binaries the branching implies. Default `true`.
    pub node_propagation: bool,
    /// Reduced-cost fixing at every node with an incumbent: integers at a bound
    /// whose dual proves that moving them cannot beat the incumbent are fixed for
    /// the subtree. Default `true`.
    pub reduced_cost_fixing: bool,
    /// Tighten the big-M coefficient of binaries in one-sided rows to what the
    /// propagated bounds allow. Needs `presolve`. Default `true`.
    pub tighten_big_m: bool,
    /// Probing in presolve: each free binary's two values are propagated in turn,
    /// which fixes binaries, tightens bounds, and tightens big-M coefficients with
    /// the bounds each value implies. Needs `presolve`. Default `true`.
    pub probing: bool,
    /// Rounding heuristic at the root (integers rounded and fixed, one QP). Default `true`.
    pub rounding: bool,
    /// Dive from the root when neither the caller's start nor rounding gave an
    /// incumbent: fix the integer nearest to integral, re-solve, repeat. Default
    /// `true`: on the planner's exported problems (cold) it took Example 1's 33
    /// from 6 721 to 2 339 nodes and their median solve from 35–44 to 20–22 ms,
    /// and the experiment's 76 from 31 399 to 25 242 nodes; in the experiment's
    /// closed loop the one sample whose start is rejected went from 929 nodes
    /// (23 ms) to 185 (10 ms).
    pub diving: bool,
    /// Which integer the dive fixes next. Default [`DiveOrder::UpFirst`]: on the
    /// planner's exported problems (cold) it took Example 1's 33 from 2 141 to 1 142
    /// nodes and from 9.64e9 to 6.55e9 instructions (callgrind, −32 %), and the
    /// experiment's 76 from 25 897 to 25 087 nodes (−2.8 % instructions). On Example
    /// 1's sample 20 its first incumbent was 2.62 against 4.73 (the optimum is
    /// 2.58), and the tree had found no better one until its 497th node.
    pub dive_order: DiveOrder,
    /// Node selection while the incumbent is not the caller's start (it came from
    /// rounding, the dive or the tree): open nodes are taken by best estimate, the
    /// node's bound plus what its parent's other fractional integers are expected to
    /// cost by their pseudo-costs, and every tenth by best bound. Off, or with the
    /// caller's start as incumbent, the search is best bound first: a start that is
    /// already the optimum is proven fastest in bound order (estimate selection
    /// there cost the planner's warm closed loops 3.4 % (Example 1) and 2.0 %
    /// (experiment) more instructions). Default `true`. Measured on the planner's
    /// exported problems, cold (callgrind): the experiment's 76 from 25 090 to
    /// 14 445 nodes and 8.02e9 to 5.79e9 instructions (−28 %), Example 1's 33 from
    /// 1 142 to 1 023 nodes and 6.77e9 to 6.62e9 (−2.2 %); the closed loops within
    /// ±0.3 %. Best estimate alone: 16 364 nodes on the experiment's; a best-bound
    /// pick every 3rd, 5th, 7th or 20th node: −21 %, −23 %, −25 %, −29 %.
    pub estimate_search: bool,
    /// Strong-branching probes per variable and direction before its pseudo-cost is
    /// trusted (reliability branching); `0` branches on pseudo-costs and
    /// fractionality alone. Default `1`.
    pub reliability: u32,
    /// Most candidates probed by strong branching at one node. Default `12`: on the
    /// planner's exported problems (cold) 12 against 8 needs 6 714 against 7 676
    /// nodes for Example 1's 33 samples and 31 399 against 31 868 for the
    /// experiment's 76, and took Example 1's closed loop from 1.81 s to 1.41 s;
    /// 16 needed fewer nodes on Example 1 but more time on both cold sets.
    pub strong_candidates: usize,
    /// Iteration limit of each attempt of a strong-branching probe's QP. A probe
    /// that reaches it skips the cold retry and goes to the better-conditioned one;
    /// if that fails too it scores with its dual bound so far (a dual method's
    /// iterates bound the child from below). Default `150`: on the planner's closed
    /// loops (Example 1 and experiment) no probe that converged took more than 52
    /// iterations, while one infeasible probe of Example 1's first sample
    /// (degenerate, no Farkas certificate) took 1 141 over three attempts. With the
    /// cap that sample's cold solve went from 23–24 to 14–15 ms, same 15 nodes.
    pub strong_max_iter: usize,
    /// Weight ε of the term ε·(x−lb)(x−ub) added to the relaxation for each integer of
    /// width one (binaries), relative to P's largest diagonal entry, or to ten times
    /// its median positive one where that is smaller (a heavy penalty column must not
    /// set ε for all). The term is zero at both integer values and ≤ 0 between them, so
    /// the optimum is unchanged and node bounds stay valid, while a P that is singular
    /// in the binaries becomes definite (no proximal rounds, and the dual bound is
    /// available). `0` switches it off (the node QPs then take the proximal path, and a
    /// degenerate infeasible leaf can stay undecided: the result then says
    /// `NumericalError`). The term pulls free binaries to ½ and charges each fractional
    /// one up to ε/4; node bounds add that back by duality (up to ε/8 stays lost, for a
    /// binary at ¼ or ¾), so ε should be as small as the node QPs' conditioning allows.
    /// Measured with that lift on the planner's closed loops (warm, Example 1 and
    /// experiment, the latter while its scale was still its slack's weight): 1e-7 gave
    /// median / worst sample times of 76 / 505 ms and 15.6 / 166 ms, against 70 / 401
    /// ms and 12 / 69 ms at 1e-6; cold solves were mixed (Example 1 4 % slower,
    /// experiment 17 % faster). The default stays `1e-6`.
    pub binary_regularization: f64,
}

impl Default for MiqpSettings {
    fn default() -> Self {
        Self {
            qp: Settings::default(),
            time_limit: f64::INFINITY,
            node_limit: 1_000_000,
            abs_gap: 1e-6,
            rel_gap: 1e-6,
            int_tol: 1e-6,
            max_open_nodes: 4096,
            presolve: true,
            eliminate_equalities: true,
            node_propagation: true,
            reduced_cost_fixing: true,
            tighten_big_m: true,
            probing: true,
            rounding: true,
            diving: true,
            dive_order: DiveOrder::UpFirst,
            estimate_search: true,
            reliability: 1,
            strong_candidates: 12,
            strong_max_iter: 150,
            binary_regularization: 1e-6,
        }
    }
}

impl MiqpSettings {
    pub fn builder() -> MiqpSettingsBuilder {
        MiqpSettingsBuilder { s: Self::default() }
    }

    /// Check every value; the QP settings are checked too.
    pub fn validate(&self) -> Result<(), Error> {
        self.qp.validate()?;
        let bad = |name: &'static str, reason: &'static str| Err(Error::InvalidSetting { name, reason });
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return bad("time_limit", "must be positive (use +inf for none)");
        }
        if self.node_limit == 0 {
            return bad("node_limit", "must be at least 1");
        }
        for (name, v) in [("abs_gap", self.abs_gap), ("rel_gap", self.rel_gap)] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(name, "must be finite and non-negative");
            }
        }
        if !(self.int_tol > 0.0 && self.int_tol < 0.5) {
            return bad("int_tol", "must be in (0, 0.5)");
        }
        if self.strong_max_iter == 0 {
            return bad("strong_max_iter", "must be at least 1");
        }
        if self.max_open_nodes < 2 {
            return bad("max_open_nodes", "must be at least 2");
        }
        if !(self.binary_regularization >= 0.0 && self.binary_regularization <= 1.0) {
            return bad("binary_regularization", "must be in [0, 1]");
        }
        Ok(())
    }
}

/// Builder of [`MiqpSettings`]; [`MiqpSettingsBuilder::build`] validates.
#[derive(Debug, Clone, Copy)]
pub struct MiqpSettingsBuilder {
    s: MiqpSettings,
}

macro_rules! setters {
    ($($name:ident: $ty:ty),* $(,)?) => {
        impl MiqpSettingsBuilder {
            $(
                pub fn $name(mut self, v: $ty) -> Self {
                    self.s.$name = v;
                    self
                }
            )*
        }
    };
}

setters! {
    qp: Settings, time_limit: f64, node_limit: usize, abs_gap: f64, rel_gap: f64, int_tol: f64,
    max_open_nodes: usize, presolve: bool, eliminate_equalities: bool, node_propagation: bool, reduced_cost_fixing: bool, tighten_big_m: bool, probing: bool, rounding: bool, diving: bool, dive_order: DiveOrder, estimate_search: bool, reliability: u32,
    strong_candidates: usize, strong_max_iter: usize, binary_regularization: f64,
}

impl MiqpSettingsBuilder {
    pub fn build(self) -> Result<MiqpSettings, Error> {
        self.s.validate()?;
        Ok(self.s)
    }
}
