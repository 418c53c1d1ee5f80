//! The relaxation: presolve on the original data, the reduced and regularised QP it
//! becomes, node propagation, and node QP solves with the cutoff.

use super::presolve::{self, ProbeLog, Propagation, Reach, Rows, Seed};
use super::reduce::Elimination;
use super::tree::Pick;
use super::{Current, MiqpSolver, NodeQp, BEST_BOUND_EVERY, COVER_PROBE_REACH, NODE_PROPAGATION_PASSES, NODE_QP_ITER_PER_ROW, PROBING_PASSES, PROPAGATION_PASSES};
use crate::clock::Clock;
use crate::solution::Status;
use crate::{Error, QpSolver, VarKind};

impl MiqpSolver {
    /// Round the integer bounds inward, propagate, tighten big-M, all in the
    /// original columns. False: infeasible.
    pub(super) fn presolve(&mut self) -> bool {
        let tol = self.settings.int_tol;
        for j in 0..self.n {
            let (mut lo, mut hi) = (self.orig.lb[j], self.orig.ub[j]);
            if self.is_int[j] {
                lo = libm::ceil(lo - tol);
                hi = libm::floor(hi + tol);
            }
            if lo > hi {
                return false;
            }
            self.root_lb[j] = lo;
            self.root_ub[j] = hi;
        }
        self.rel_a.copy_from_slice(self.orig.a.val());
        self.rel_l.copy_from_slice(&self.orig.l);
        self.rel_u.copy_from_slice(&self.orig.u);
        if !self.settings.presolve {
            self.root_prop_lb.copy_from_slice(&self.root_lb);
            self.root_prop_ub.copy_from_slice(&self.root_ub);
            self.start_node_propagation();
            return true;
        }
        self.prop_lb.copy_from_slice(&self.root_lb);
        self.prop_ub.copy_from_slice(&self.root_ub);
        let rows = Rows { index: &self.rows, vals: self.orig.a.val(), l: &self.orig.l, u: &self.orig.u };
        let r = presolve::propagate(
            rows,
            &mut self.prop_lb,
            &mut self.prop_ub,
            &self.is_int,
            tol,
            Reach::Passes(PROPAGATION_PASSES),
            &mut self.queue,
            Seed::All,
            None,
        );
        match r {
            Propagation::Infeasible => return false,
            Propagation::Tightened(count) => self.sol.stats.bounds_tightened = count,
        }
        for &j in &self.ints {
            if self.prop_lb[j] == self.prop_ub[j] && self.root_lb[j] < self.root_ub[j] {
                self.sol.stats.fixed_by_presolve += 1;
            }
        }
        if self.settings.tighten_big_m {
            self.sol.stats.big_m_tightened = presolve::tighten_big_m(
                &self.rows,
                &mut self.rel_a,
                &mut self.rel_l,
                &mut self.rel_u,
                &self.prop_lb,
                &self.prop_ub,
                &self.is_int,
            );
        }
        if self.settings.probing && !self.probe_presolve() {
            return false;
        }
        // The propagated (and probed) box: where node propagation starts, and the
        // integer bounds of the root.
        self.root_prop_lb.copy_from_slice(&self.prop_lb);
        self.root_prop_ub.copy_from_slice(&self.prop_ub);
        for &j in &self.ints {
            self.root_lb[j] = self.prop_lb[j];
            self.root_ub[j] = self.prop_ub[j];
        }
        self.start_node_propagation();
        true
    }

    /// Node propagation starts from the root's propagated box, with its rows'
    /// activities summed once here.
    fn start_node_propagation(&mut self) {
        self.prop_lb.copy_from_slice(&self.root_prop_lb);
        self.prop_ub.copy_from_slice(&self.root_prop_ub);
        self.node_log.clear();
        self.node_acts.compute(&self.rows, &self.rel_a, &self.prop_lb, &self.prop_ub);
    }

    /// Cover probing, then probing on each free binary (which starts from the box
    /// the covers left). A second round found nothing more on the planner's
    /// problems. False: infeasible.
    fn probe_presolve(&mut self) -> bool {
        match presolve::probe_covers(
            Rows { index: &self.rows, vals: &self.rel_a, l: &self.rel_l, u: &self.rel_u },
            &mut self.prop_lb,
            &mut self.prop_ub,
            &self.is_int,
            self.settings.int_tol,
            COVER_PROBE_REACH,
            &mut self.probe,
        ) {
            None => return false,
            Some(c) => self.sol.stats.covers_probed = c,
        }
        let r = presolve::probe_binaries(
            &self.orig.a,
            &self.rows,
            &mut self.rel_a,
            &mut self.rel_l,
            &mut self.rel_u,
            &mut self.prop_lb,
            &mut self.prop_ub,
            &self.is_int,
            &self.ints,
            self.settings.int_tol,
            Reach::Passes(PROBING_PASSES),
            &mut self.probe,
        );
        self.sol.stats.fixed_by_probing = r.fixed;
        self.sol.stats.big_m_probed = r.coefficients;
        !r.infeasible
    }

    /// Map the presolved data through the elimination, add the regularisation, and
    /// load the result into the QP solver: values only, unless the equality rows'
    /// coefficients changed (then the elimination and the QP are rebuilt).
    pub(super) fn load_relaxation(&mut self) -> Result<(), Error> {
        let changed = match self.elim.refresh(&self.orig, &self.rel_a, &self.rel_l, &self.rel_u, &self.root_lb, &self.root_ub) {
            Some(c) => c,
            None => return self.rebuild_relaxation(),
        };
        let a_changed = changed.a && self.elim.reduced.a.val() != self.qp.problem().a.val();
        let p_changed = self.regularise() || changed.p;
        if a_changed || p_changed {
            // Each update refactors the working set's Gram matrix, and the
            // rescale below drops the working set anyway: drop it first.
            self.qp.reset_warm_start();
            // The saved root Gram factor belongs to the old data.
            self.have_root_warm = false;
            self.rescale_due |= p_changed;
        }
        if a_changed {
            // Presolve cuts big-M values anew each solve. A change of A alone
            // rescales the rows against the kept column scale, which keeps H's
            // factorisation (closed loops: Example 1 −5.1 % instructions, the
            // experiment −0.7 %, the six simulated climbs −4.0 %).
            if self.rescale_due {
                self.qp.update_a_values(self.elim.reduced.a.val())?;
            } else {
                self.qp.update_a_values_rescaling(self.elim.reduced.a.val())?;
            }
        }
        if p_changed {
            self.qp.update_p_values(&self.rel_p)?;
        }
        let red = &self.elim.reduced;
        self.qp.update_q(&self.rel_q)?;
        self.obj_shift = red.c0 + self.reg_const - self.qp.problem().c0;
        self.qp.update_bounds(Some(&red.l), Some(&red.u), Some(&red.lb), Some(&red.ub))?;
        // What presolve fixed stays fixed in every node of this solve: held as
        // constants, out of the node working sets.
        self.qp.freeze_fixed_columns();
        if self.rescale_due {
            // P changed (with the regularisation): its column scale no longer fits.
            self.qp.rescale()?;
            self.rescale_due = false;
        }
        Ok(())
    }

    /// The reduced P and q plus ε(x − lo)(x − hi) for every integer of width at most
    /// one: at width one the term vanishes at both values, at width zero (fixed) it
    /// is ε(x − v)², zero at the only feasible value, and a fixed column without cost
    /// no longer leaves P singular. Fills `rel_p`, `rel_q`, `reg_const`; returns
    /// whether P's values differ from what the QP has.
    pub(super) fn regularise(&mut self) -> bool {
        let red = &self.elim.reduced;
        self.rel_p.copy_from_slice(red.p.val());
        self.rel_q.copy_from_slice(&red.q);
        self.reg_const = 0.0;
        for (k, &c) in self.qcol.iter().enumerate() {
            let (lo, hi) = (red.lb[c], red.ub[c]);
            let eps = if hi - lo <= 1.0 { self.reg_eps } else { 0.0 };
            self.reg[k] = eps;
            if eps > 0.0 {
                // ε(x − lo)(x − hi) = ε x² − ε(lo + hi) x + ε lo hi.
                self.rel_p[self.p_diag[k]] += 2.0 * eps;
                self.rel_q[c] -= eps * (lo + hi);
                self.reg_const += eps * lo * hi;
            }
        }
        self.rel_p.as_slice() != self.qp.problem().p.val()
    }

    /// Build the elimination and the QP solver afresh (setup, or after the equality
    /// rows' coefficients changed). Allocates.
    pub(super) fn rebuild_relaxation(&mut self) -> Result<(), Error> {
        self.elim = Elimination::new(&self.orig, &self.rel_a, &self.rel_l, &self.rel_u, self.settings.eliminate_equalities)?;
        if self.elim.refresh(&self.orig, &self.rel_a, &self.rel_l, &self.rel_u, &self.root_lb, &self.root_ub).is_none() {
            return Err(Error::InvalidSetting { name: "eliminate_equalities", reason: "the elimination failed on this data" });
        }
        let nq = self.elim.nr();
        self.qcol = self.ints.iter().map(|&j| self.elim.reduced_col(j).unwrap_or(usize::MAX)).collect();
        let red = &self.elim.reduced;
        let (cp, ri) = (red.p.symbolic().col_ptr(), red.p.symbolic().row_idx());
        self.p_diag = self.qcol.iter().map(|&c| (cp[c]..cp[c + 1]).find(|&q| ri[q] == c).unwrap_or(usize::MAX)).collect();
        self.rel_p = red.p.val().to_vec();
        self.rel_q = red.q.clone();
        self.regularise();
        let mut relax = self.elim.reduced.clone();
        relax.p.val_mut().copy_from_slice(&self.rel_p);
        relax.q.copy_from_slice(&self.rel_q);
        relax.kinds = alloc::vec![VarKind::Continuous; nq];
        let mut qp_settings = self.settings.qp;
        qp_settings.time_limit = f64::INFINITY;
        // The node QPs' retries are `solve_relaxation_retrying`'s.
        qp_settings.cold_retry = false;
        // A node QP that has not converged after as many iterations as it has
        // columns and rows is stalling on round-off (small ε): stop it early and
        // let the retries (cold, then a larger ε) take over. Uncapped, one such node
        // of the experiment's plan spent 100 000 iterations (1.3 s).
        let cap = NODE_QP_ITER_PER_ROW * (relax.n() + relax.m()) + 100;
        qp_settings.max_iter = qp_settings.max_iter.min(cap);
        self.qp = QpSolver::new_relaxation(&relax, qp_settings)?;
        // The binaries' only curvature is the regularisation, so the relaxation
        // couples them to nothing: fixed ones stay out of every working set.
        self.qp.hold_fixed_uncoupled_columns(true);
        self.obj_shift = self.elim.reduced.c0 + self.reg_const - self.qp.problem().c0;
        self.resize_qp_buffers(nq);
        self.have_root_warm = false;
        // Equilibrated on this very data just now.
        self.rescale_due = false;
        Ok(())
    }

    /// Propagate the node's integer bounds over the original rows (a couple of
    /// passes, from the root's propagated box) and load any tightening into the QP.
    /// False: the node is infeasible.
    pub(super) fn propagate_node(&mut self) -> bool {
        let r = self.propagate_from_node(NODE_PROPAGATION_PASSES);
        // A dive child of this node starts from its box.
        self.prop_from_parent = !matches!(r, Propagation::Infeasible);
        match r {
            Propagation::Infeasible => {
                self.sol.stats.propagation_prunes += 1;
                false
            }
            Propagation::Tightened(0) => true,
            Propagation::Tightened(_) => {
                for (k, &j) in self.ints.iter().enumerate() {
                    self.node_lb[self.qcol[k]] = self.prop_lb[j];
                    self.node_ub[self.qcol[k]] = self.prop_ub[j];
                }
                self.sol.stats.node_fixings += 1;
                self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub)).is_ok()
            }
        }
    }

    /// Reduced-cost fixing with the node's bound duals. By convexity, with
    /// `Px + q + Aᵀy + z = 0` at the node optimum x* (objective `obj`), every point x
    /// of the node has f(x) ≥ obj + |z_j|·|x_j − x*_j| for an integer at its bound. So
    /// an integer at its lower bound cannot rise by more than (level − obj)/|z_j|
    /// without losing to the incumbent, and likewise at its upper bound. The
    /// tightened bounds hold for the whole subtree; they are loaded into the QP.
    pub(super) fn reduced_cost_fixing(&mut self, obj: f64) {
        let level = self.prune_level();
        if !level.is_finite() || !self.settings.reduced_cost_fixing {
            return;
        }
        let room = level - obj;
        let mut changed = false;
        let sol = self.qp.solution();
        for &c in &self.qcol {
            let (lo, hi, x, z) = (self.node_lb[c], self.node_ub[c], self.x_node[c], sol.z[c]);
            if lo == hi || z == 0.0 {
                continue;
            }
            if z < 0.0 && (x - lo).abs() <= self.settings.int_tol {
                let new_hi = libm::floor(lo + room / -z + self.settings.int_tol);
                if new_hi < hi {
                    self.node_ub[c] = new_hi.max(lo);
                    changed = true;
                }
            } else if z > 0.0 && (hi - x).abs() <= self.settings.int_tol {
                let new_lo = libm::ceil(hi - room / z - self.settings.int_tol);
                if new_lo > lo {
                    self.node_lb[c] = new_lo.min(hi);
                    changed = true;
                }
            }
        }
        if changed {
            self.sol.stats.reduced_cost_fixings += 1;
            let _ = self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub));
        }
    }

    /// Whether propagation to a fixed point proves the current (leaf) node
    /// infeasible.
    pub(super) fn leaf_infeasible_by_propagation(&mut self) -> bool {
        matches!(self.propagate_from_node(4 * PROPAGATION_PASSES), Propagation::Infeasible)
    }

    /// Propagate over the presolved rows (valid for every feasible point, and
    /// tighter than the original ones) with the current node's integer bounds,
    /// into `prop_lb` / `prop_ub`. A dive child starts from its parent's propagated
    /// box (its own box lies inside it), any other node from the root's; only the
    /// rows of the integers whose bounds differ from that start are visited first.
    /// The box and its activities go back to the root's on the columns logged
    /// since it was left (its activities exactly, so that round-off never
    /// carries from one node to the next); a dive child keeps its parent's.
    fn propagate_from_node(&mut self, passes: usize) -> Propagation {
        if !self.prop_from_parent {
            self.node_acts.restore(&self.rows, &self.node_log);
            for &k in &self.node_log.cols {
                self.prop_lb[k] = self.root_prop_lb[k];
                self.prop_ub[k] = self.root_prop_ub[k];
            }
            self.node_log.clear();
        }
        self.seed_cols.clear();
        for (k, &j) in self.ints.iter().enumerate() {
            let (lo, hi) = (self.node_lb[self.qcol[k]], self.node_ub[self.qcol[k]]);
            if lo != self.prop_lb[j] || hi != self.prop_ub[j] {
                self.node_acts.moved(&self.rows, &self.rel_a, j, (self.prop_lb[j], self.prop_ub[j]), (lo, hi));
                self.node_log.mark(j);
                self.prop_lb[j] = lo;
                self.prop_ub[j] = hi;
                self.seed_cols.push(j);
            }
        }
        let r = presolve::propagate(
            Rows { index: &self.rows, vals: &self.rel_a, l: &self.rel_l, u: &self.rel_u },
            &mut self.prop_lb,
            &mut self.prop_ub,
            &self.is_int,
            self.settings.int_tol,
            Reach::Passes(passes),
            &mut self.queue,
            Seed::Columns(&self.seed_cols),
            Some(ProbeLog { log: &mut self.node_log, acts: &mut self.node_acts }),
        );
        if matches!(r, Propagation::Infeasible) {
            // Its last change did not reach the activities: the next node
            // restores the root's box.
            self.prop_from_parent = false;
        }
        r
    }

    /// The incumbent's objective less the gap tolerance (+inf without one): a node
    /// whose bound reaches it cannot improve the incumbent by more than the gap.
    pub(super) fn prune_level(&self) -> f64 {
        if !self.cutoff.is_finite() {
            return f64::INFINITY;
        }
        let allow = self.settings.abs_gap.max(self.settings.rel_gap * self.cutoff.abs().max(1e-10));
        self.cutoff - allow
    }

    /// Solve the QP of the current bounds with the cutoff; retry cold on failure.
    /// Objectives are in the original problem's units.
    pub(super) fn solve_relaxation(&mut self, clock: &dyn Clock) -> NodeQp {
        self.solve_relaxation_retrying(clock, true)
    }

    /// [`Self::solve_relaxation`]; `cold_retry` false skips its second attempt (the
    /// same QP from cold) and goes straight to the larger regularisation.
    pub(super) fn solve_relaxation_retrying(&mut self, clock: &dyn Clock, cold_retry: bool) -> NodeQp {
        let level = self.prune_level();
        let cut = if level.is_finite() { Some(level - self.obj_shift) } else { None };
        let base_eps = self.reg_eps;
        // A failed attempt whose multipliers are dual feasible still bounds the node
        // (its primal point was rejected, typically a dependent row that sat out by
        // a gap too small for a Farkas certificate). Without it such a node took
        // its parent's bound and was split down to its leaves: 1 292 nodes and
        // 196 ms on the worst sample of the simulated Monte Carlo.
        let mut failed_bound = f64::NEG_INFINITY;
        for attempt in 0..3 {
            if attempt == 1 && !cold_retry {
                continue;
            }
            if attempt == 2 && !self.set_regularization(base_eps * 100.0) {
                break;
            }
            let cut = if attempt == 2 && level.is_finite() { Some(level - self.obj_shift) } else { cut };
            self.qp.set_cutoff(cut);
            let sol = self.qp.solve_with_clock(clock);
            self.sol.qp_iterations += sol.iterations;
            let status = sol.status;
            let objective = sol.objective;
            let dual_objective = sol.dual_objective;
            if matches!(status, Status::MaxIterations | Status::TimeLimit | Status::NumericalError) && dual_objective.is_finite() {
                failed_bound = failed_bound.max(dual_objective + self.obj_shift + self.regularisation_lift());
            }
            if attempt == 2 {
                // The bound just computed is valid whatever the weight; the rest of
                // the search goes back to the setting (which prunes better).
                let (shift, lift) = (self.obj_shift, self.regularisation_lift());
                self.set_regularization(base_eps);
                if status == Status::Optimal {
                    self.node_reg_obj = objective + shift;
                    let bound = self.node_reg_obj + lift;
                    return if bound >= level { NodeQp::Pruned } else { NodeQp::Solved(bound) };
                }
            }
            match status {
                Status::Optimal => {
                    self.node_reg_obj = objective + self.obj_shift;
                    let bound = self.node_reg_obj + self.regularisation_lift();
                    return if bound >= level { NodeQp::Pruned } else { NodeQp::Solved(bound) };
                }
                Status::Cutoff => {
                    self.sol.stats.cutoffs += 1;
                    return NodeQp::Pruned;
                }
                Status::PrimalInfeasible => return NodeQp::Infeasible,
                Status::DualInfeasible => return NodeQp::Unbounded,
                Status::MaxIterations | Status::TimeLimit | Status::NumericalError => {
                    if attempt == 0 && cold_retry {
                        self.qp.reset_warm_start();
                    }
                }
            }
        }
        if failed_bound >= level {
            return NodeQp::Pruned;
        }
        NodeQp::Failed(failed_bound)
    }

    /// How far the true relaxation's optimum lies above the regularised one at the
    /// QP's solution x*, by Lagrangian duality. With R(x) = Σ ε(x_j − lo)(x_j − hi),
    /// x* minimises the regularised Lagrangian L + R, so the plain Lagrangian L has
    /// gradient −∇R(x*) = −r there and, P being semidefinite, L(x) ≥ L(x*) − rᵀ(x − x*)
    /// on the node's box. Every feasible point of the node therefore has
    /// f(x) ≥ f(x*) − Σ max over [node lb, node ub] of r_j (x_j − x*_j): the
    /// regularised objective f(x*) + R(x*) plus the lift −R(x*) − Σ max(…) ≥ 0.
    /// A binary at ½ (where the term drives free ones) costs nothing, where R
    /// charged it ε/4; at an integer value both terms vanish.
    fn regularisation_lift(&self) -> f64 {
        let x = &self.qp.solution().x;
        let red = &self.elim.reduced;
        let mut lift = 0.0;
        for (k, &c) in self.qcol.iter().enumerate() {
            let eps = self.reg[k];
            if eps == 0.0 {
                continue;
            }
            let (lo, hi, v) = (red.lb[c], red.ub[c], x[c]);
            let r = eps * (2.0 * v - lo - hi);
            let worst = if r > 0.0 { r * (self.node_ub[c] - v) } else { r * (self.node_lb[c] - v) };
            // −R(x*) ≥ 0 inside [lo, hi]; `worst` ≥ 0 inside the node's box.
            lift += -eps * (v - lo) * (v - hi) - worst.max(0.0);
        }
        lift.max(0.0)
    }

    /// Load regularisation weight `eps` (up to 1e-3 of the curvature scale, see
    /// `curvature_scale`) into the relaxation; refactorises. After a node QP
    /// failed twice a weight 100× larger conditions it better: each node's bound
    /// is valid for any weight, a larger one only weakens it by ε/4 per fractional
    /// binary. False when nothing changed or the refactorisation failed.
    fn set_regularization(&mut self, eps: f64) -> bool {
        let eps = eps.min(1e-3 * self.reg_scale);
        if eps == self.reg_eps || self.reg_eps == 0.0 {
            return false;
        }
        let raising = eps > self.reg_eps;
        self.reg_eps = eps;
        self.regularise();
        if self.qp.update_p_values(&self.rel_p).is_err() || self.qp.update_q(&self.rel_q).is_err() {
            return false;
        }
        self.obj_shift = self.elim.reduced.c0 + self.reg_const - self.qp.problem().c0;
        self.have_root_warm = false;
        self.rescale_due = true;
        if raising {
            self.sol.stats.regularization_raised += 1;
        }
        true
    }

    /// Whether the next node is taken by estimate (counting the picks that could
    /// be, so that every `BEST_BOUND_EVERY`-th goes by bound).
    fn estimate_picks_now(&mut self) -> bool {
        if !(self.sol.has_incumbent && self.estimates_wanted()) {
            return false;
        }
        self.picks += 1;
        self.picks % BEST_BOUND_EVERY != 0
    }

    /// Take the next node off the pool (by bound or estimate, or the deepest when
    /// the pool runs low) and load its bounds and working set. None when the tree
    /// is done.
    pub(super) fn next_node(&mut self) -> Option<Current> {
        let ni = self.ints.len();
        loop {
            let pick = if self.pool.free_slots() < 2 * (ni + 2) {
                Pick::Deepest
            } else if self.estimate_picks_now() {
                Pick::Estimate
            } else {
                Pick::BestBound
            };
            let slot = self.pool.pop(pick)?;
            self.prop_from_parent = false;
            let meta = *self.pool.meta(slot);
            if meta.bound >= self.prune_level() {
                continue;
            }
            let (ilb, iub) = self.pool.int_bounds(slot);
            for (k, &c) in self.qcol.iter().enumerate() {
                self.node_lb[c] = ilb[k];
                self.node_ub[c] = iub[k];
            }
            self.pool.working_set(slot, &mut self.ws_buf);
            if self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub)).is_err() {
                continue;
            }
            if self.node_factors.restore(&mut self.qp, meta.seq) {
                self.sol.stats.node_factors_reused += 1;
            } else if self.qp.set_working_set(&self.ws_buf).is_err() {
                self.qp.reset_warm_start();
            }
            return Some(Current { depth: meta.depth, bound: meta.bound, branching: meta.branching });
        }
    }
}
