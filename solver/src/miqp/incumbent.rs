//! Incumbents: checking a point on the original data, and the heuristics that fix
//! the integers and solve for the rest (the caller's start, root rounding).

use super::{DiveOrder, MiqpSolver, NodeQp};
use crate::clock::Clock;
use crate::problem::csc_matvec;

/// Feasibility tolerance for accepting an incumbent on the original data, relative
/// to `max(1, |bound|)`.
const FEAS_TOL: f64 = 1e-6;

/// Where an incumbent came from (for the counters).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Source {
    Start,
    Rounding,
    Diving,
    Tree,
}

impl MiqpSolver {
    /// Offer the QP's current solution (integral within tolerance) as incumbent:
    /// mapped back to the original columns, integers rounded, checked on the
    /// original data. True when it became the incumbent.
    pub(super) fn offer_incumbent_from_qp(&mut self, clock: &dyn Clock, t0: f64, source: Source) -> bool {
        self.elim.expand(&self.qp.solution().x, &mut self.tmp_n);
        for &j in &self.ints {
            self.tmp_n[j] = libm::round(self.tmp_n[j]);
        }
        let Some(obj) = self.check_point() else {
            return false;
        };
        if self.sol.has_incumbent && obj >= self.sol.objective {
            return false;
        }
        self.sol.x.copy_from_slice(&self.tmp_n);
        self.sol.objective = obj;
        if !self.sol.has_incumbent {
            self.sol.stats.first_incumbent_s = clock.now_s() - t0;
        }
        self.sol.has_incumbent = true;
        match source {
            Source::Start => {}
            Source::Rounding => self.sol.stats.incumbents_rounding += 1,
            Source::Diving => self.sol.stats.incumbents_diving += 1,
            Source::Tree => self.sol.stats.incumbents_tree += 1,
        }
        self.cutoff = obj;
        self.pool.prune(self.prune_level());
        true
    }

    /// Objective of `tmp_n` (original columns) on the original data if it meets
    /// every row and bound within tolerance.
    fn check_point(&mut self) -> Option<f64> {
        let x = &self.tmp_n;
        let o = &self.orig;
        let tol = |b: f64| FEAS_TOL * b.abs().max(1.0);
        for j in 0..self.n {
            if !x[j].is_finite() || x[j] < o.lb[j] - tol(o.lb[j]) || x[j] > o.ub[j] + tol(o.ub[j]) {
                return None;
            }
        }
        csc_matvec(&o.a, x, &mut self.tmp_m);
        for i in 0..self.m {
            let r = self.tmp_m[i];
            if r < o.l[i] - tol(o.l[i]) || r > o.u[i] + tol(o.u[i]) {
                return None;
            }
        }
        csc_matvec(&o.p, x, &mut self.tmp_p);
        let mut f = o.c0;
        for j in 0..self.n {
            f += x[j] * (0.5 * self.tmp_p[j] + o.q[j]);
        }
        f.is_finite().then_some(f)
    }

    /// Fix the integers to the rounded values of `tmp_n` (original columns) and solve
    /// for the continuous part from the current node's bounds; offer the result. The
    /// node's bounds and warm state are restored after, except that a caller's
    /// start that gave the incumbent leaves its working set to the root.
    fn fixed_integer_qp(&mut self, clock: &dyn Clock, t0: f64, source: Source) -> bool {
        self.fix_lb.copy_from_slice(&self.node_lb);
        self.fix_ub.copy_from_slice(&self.node_ub);
        for (k, &j) in self.ints.iter().enumerate() {
            let v = libm::round(self.tmp_n[j]);
            if !(v >= self.root_lb[j] && v <= self.root_ub[j]) {
                return false;
            }
            self.fix_lb[self.qcol[k]] = v;
            self.fix_ub[self.qcol[k]] = v;
        }
        self.qp.save_warm_state(&mut self.warm_node);
        let mut found = false;
        if self.qp.update_bounds(None, None, Some(&self.fix_lb), Some(&self.fix_ub)).is_ok() {
            if let NodeQp::Solved(_) = self.solve_relaxation(clock) {
                found = self.offer_incumbent_from_qp(clock, t0, source);
            }
        }
        if found && source == Source::Start {
            // The root goes on from this working set (see `run`): the node's
            // bounds only.
            let _ = self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub));
            return true;
        }
        self.restore_node();
        found
    }

    /// The caller's starting point: integral, inside the root bounds, and with a
    /// feasible continuous part once its integers are fixed.
    pub(super) fn try_start(&mut self, clock: &dyn Clock, t0: f64) -> bool {
        let tol = self.settings.int_tol;
        for &j in &self.ints {
            let v = self.start[j];
            if (v - libm::round(v)).abs() > tol {
                return false;
            }
        }
        self.tmp_n.copy_from_slice(&self.start);
        self.fixed_integer_qp(clock, t0, Source::Start)
    }

    /// Dive from the root's relaxation when nothing else gave an incumbent: fix the
    /// free integer nearest to an integer value to that value and re-solve (hot),
    /// until the relaxation is integral. A child that is infeasible gets the other
    /// value instead; when both are, the dive ends without an incumbent. At most
    /// one round per integer, and none past the time limit. The node's bounds and
    /// warm state are restored after.
    pub(super) fn diving_heuristic(&mut self, clock: &dyn Clock, t0: f64) {
        let tol = self.settings.int_tol;
        let deadline = t0 + self.settings.time_limit;
        self.qp.save_warm_state(&mut self.warm_node);
        self.fix_lb.copy_from_slice(&self.node_lb);
        self.fix_ub.copy_from_slice(&self.node_ub);
        self.x_probe.copy_from_slice(&self.x_node);
        for _ in 0..=self.qcol.len() {
            if clock.now_s() > deadline {
                break;
            }
            let mut pick = None;
            let mut pick_key = f64::INFINITY;
            for &c in &self.qcol {
                if self.fix_lb[c] == self.fix_ub[c] {
                    continue;
                }
                let v = self.x_probe[c];
                let r = libm::round(v);
                let d = (v - r).abs();
                // Smallest key first; rounding down ranks after every rounding up.
                let key = match self.settings.dive_order {
                    DiveOrder::NearestIntegral => d,
                    DiveOrder::UpFirst => if r > v { d } else { 1.0 + d },
                };
                if d > tol && key < pick_key {
                    pick_key = key;
                    pick = Some(c);
                }
            }
            let Some(c) = pick else {
                self.offer_incumbent_from_qp(clock, t0, Source::Diving);
                break;
            };
            let v = self.x_probe[c];
            let r = libm::round(v);
            let (lo, hi) = (self.fix_lb[c], self.fix_ub[c]);
            if !self.dive_fix(c, r, clock) {
                let other = if v > r { r + 1.0 } else { r - 1.0 };
                if !(other >= lo && other <= hi && self.dive_fix(c, other, clock)) {
                    break;
                }
            }
            self.x_probe.copy_from_slice(&self.qp.solution().x);
        }
        self.restore_node();
    }

    /// Fix QP column `c` to `value` in the dive's box and solve; true when solved.
    fn dive_fix(&mut self, c: usize, value: f64, clock: &dyn Clock) -> bool {
        self.fix_lb[c] = value;
        self.fix_ub[c] = value;
        self.qp.update_bounds(None, None, Some(&self.fix_lb), Some(&self.fix_ub)).is_ok()
            && matches!(self.solve_relaxation(clock), NodeQp::Solved(_))
    }

    /// Round the root relaxation's integers and solve for the rest.
    pub(super) fn rounding_heuristic(&mut self, clock: &dyn Clock, t0: f64) {
        self.elim.expand(&self.x_node, &mut self.tmp_n);
        self.fixed_integer_qp(clock, t0, Source::Rounding);
    }
}
