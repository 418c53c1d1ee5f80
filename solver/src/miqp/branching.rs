//! Branching: reliability branching on pseudo-costs with strong-branching probes,
//! and the dive/pool split of a node's children.

use super::tree::Branching;
use super::incumbent::Source;
use super::{Current, Decision, MiqpSolver, NodeQp};
use crate::clock::Clock;

impl MiqpSolver {
    /// Index (into the integers) of the most fractional integer of `x_node`, if any.
    pub(super) fn most_fractional(&self) -> Option<usize> {
        let tol = self.settings.int_tol;
        let mut best = None;
        let mut best_f = tol;
        for (k, &j) in self.qcol.iter().enumerate() {
            let v = self.x_node[j];
            let f = (v - libm::floor(v)).min(libm::ceil(v) - v);
            if f > best_f {
                best_f = f;
                best = Some(k);
            }
        }
        best
    }

    pub(super) fn record_pseudocost(&mut self, b: Branching, obj: f64) {
        if !(b.frac > 0.0) || !b.parent_obj.is_finite() {
            return;
        }
        let gain = (obj - b.parent_obj).max(0.0) / b.frac;
        let slot = 2 * b.var + usize::from(b.up);
        self.pc_sum[slot] += gain;
        self.pc_cnt[slot] += 1;
    }

    /// Mean pseudo-cost of integer k in one direction (the mean over all variables
    /// with data when k has none, 1 when nobody has).
    pub(super) fn pseudocost(&self, k: usize, up: bool) -> f64 {
        let slot = 2 * k + usize::from(up);
        if self.pc_cnt[slot] > 0 {
            return self.pc_sum[slot] / self.pc_cnt[slot] as f64;
        }
        let (mut s, mut c) = (0.0, 0u32);
        for t in (usize::from(up)..self.pc_sum.len()).step_by(2) {
            s += self.pc_sum[t];
            c += self.pc_cnt[t];
        }
        if c > 0 { s / c as f64 } else { 1.0 }
    }

    /// Expected objective gains of moving integer k, at fractional part `f`, down
    /// and up (its pseudo-costs times the distances).
    fn expected_gains(&self, k: usize, f: f64) -> (f64, f64) {
        (self.pseudocost(k, false) * f, self.pseudocost(k, true) * (1.0 - f))
    }

    /// Choose the branching variable: pseudo-cost product score, with strong
    /// branching for the variables whose pseudo-costs are not yet reliable.
    pub(super) fn decide(&mut self, obj: f64, clock: &dyn Clock, t0: f64) -> Decision {
        let tol = self.settings.int_tol;
        self.cand.clear();
        for (k, &j) in self.qcol.iter().enumerate() {
            let v = self.x_node[j];
            let f = v - libm::floor(v);
            if f > tol && f < 1.0 - tol {
                self.cand.push(k);
            }
        }
        // Most fractional first (ties: lowest index) decides who is probed.
        let x = &self.x_node;
        let qcol = &self.qcol;
        let frac_dist = |k: usize| {
            let v = x[qcol[k]];
            let f = v - libm::floor(v);
            (f - 0.5).abs()
        };
        self.cand.sort_unstable_by(|&a, &b| frac_dist(a).total_cmp(&frac_dist(b)).then(a.cmp(&b)));
        let rel = self.settings.reliability;
        let mut probes_left = if rel > 0 { self.settings.strong_candidates } else { 0 };
        let mut saved = false;
        let mut best: Option<(usize, f64)> = None;
        let mut best_score = f64::NEG_INFINITY;
        for c in 0..self.cand.len() {
            let k = self.cand[c];
            let j = self.qcol[k];
            let v = self.x_node[j];
            let f = v - libm::floor(v);
            let reliable = self.pc_cnt[2 * k] >= rel && self.pc_cnt[2 * k + 1] >= rel;
            let (down, up) = if !reliable && probes_left > 0 {
                probes_left -= 1;
                if !saved {
                    self.qp.save_warm_state(&mut self.warm_node);
                    saved = true;
                }
                // First the child without the incumbent's value: with a good
                // incumbent it is the one most often cut off, and then the other
                // probe is not needed (the node, re-solved as that child, is it).
                let first_up = self.sol.has_incumbent && self.sol.x[self.ints[k]] <= libm::floor(v);
                let first = self.probe(k, first_up, v, obj, clock, t0);
                let second = if first.is_some() { self.probe(k, !first_up, v, obj, clock, t0) } else { None };
                match (first, second) {
                    (Some(a), Some(b)) => {
                        if first_up { (b - obj, a - obj) } else { (a - obj, b - obj) }
                    }
                    _ => {
                        // One child is dead: the node continues as the other one
                        // (and is pruned when re-solved if that one is dead too).
                        let keep_up = if first.is_none() { !first_up } else { first_up };
                        if keep_up {
                            self.node_lb[j] = libm::ceil(v);
                        } else {
                            self.node_ub[j] = libm::floor(v);
                        }
                        self.sol.stats.strong_fixings += 1;
                        self.restore_node();
                        let unprobed = first.is_none().then_some(Branching::at(k, keep_up, v, obj));
                        return Decision::Resolve(unprobed);
                    }
                }
            } else {
                self.expected_gains(k, f)
            };
            let score = down.max(1e-6) * up.max(1e-6);
            if score > best_score {
                best_score = score;
                best = Some((k, v));
            }
        }
        if saved {
            self.restore_node();
        }
        match best {
            Some((k, value)) => Decision::Branch { k, value },
            None => Decision::Prune,
        }
    }

    /// Solve one strong-branching child of integer k from the node's snapshot.
    /// None when it is infeasible or cannot beat the incumbent; else its objective.
    pub(super) fn probe(&mut self, k: usize, up: bool, v: f64, obj: f64, clock: &dyn Clock, t0: f64) -> Option<f64> {
        let j = self.qcol[k];
        let (old_lb, old_ub) = (self.node_lb[j], self.node_ub[j]);
        if up {
            self.node_lb[j] = libm::ceil(v);
        } else {
            self.node_ub[j] = libm::floor(v);
        }
        let ok = self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub)).is_ok();
        self.node_lb[j] = old_lb;
        self.node_ub[j] = old_ub;
        if !ok {
            return Some(obj);
        }
        self.qp.restore_warm_state(&self.warm_node);
        self.sol.stats.strong_probes += 1;
        // A probe only scores a candidate: a capped first attempt, then straight to
        // the better-conditioned retry (the one stalled probe seen, on Example 1's
        // first problem, was a degenerate infeasible child that only it proved).
        let node_cap = self.qp.settings().max_iter;
        let _ = self.qp.set_max_iter(self.settings.strong_max_iter.min(node_cap));
        let r = self.solve_relaxation_retrying(clock, false);
        let _ = self.qp.set_max_iter(node_cap);
        let out = match r {
            NodeQp::Solved(c) => {
                self.record_pseudocost(Branching::at(k, up, v, obj), c);
                // An integral probe is a feasible point: keep it.
                self.x_probe.copy_from_slice(&self.qp.solution().x);
                if self.is_integral(&self.x_probe) {
                    self.offer_incumbent_from_qp(clock, t0, Source::Tree);
                }
                Some(c)
            }
            NodeQp::Pruned | NodeQp::Infeasible => None,
            // Unknown: no information but what a failure's multipliers bound.
            NodeQp::Unbounded => Some(obj),
            NodeQp::Failed(b) => Some(obj.max(b)),
        };
        // A new incumbent can also cut off the probe's sibling later; that is found
        // when it is solved.
        if let Some(c) = out {
            if c >= self.prune_level() {
                return None;
            }
        }
        out
    }

    /// Whether this solve may take nodes by estimate (see
    /// [`super::MiqpSettings::estimate_search`]).
    pub(super) fn estimates_wanted(&self) -> bool {
        self.settings.estimate_search && self.sol.stats.incumbents_start == 0
    }

    /// Best estimate of the child of the node (objective `obj`, solution `x_node`)
    /// that moves integer k up or down: the bound, the pseudo-cost of that move, and
    /// for each other fractional integer the cheaper of its two moves.
    fn child_estimate(&self, k: usize, up: bool, obj: f64) -> f64 {
        let tol = self.settings.int_tol;
        let mut est = obj;
        for (t, &j) in self.qcol.iter().enumerate() {
            let v = self.x_node[j];
            let f = v - libm::floor(v);
            if t != k && !(f > tol && f < 1.0 - tol) {
                continue;
            }
            let (down, up_gain) = self.expected_gains(t, f);
            est += if t != k { down.min(up_gain) } else if up { up_gain } else { down };
        }
        est
    }

    pub(super) fn is_integral(&self, x: &[f64]) -> bool {
        let tol = self.settings.int_tol;
        self.qcol.iter().all(|&j| (x[j] - libm::round(x[j])).abs() <= tol)
    }

    /// Put the node's bounds and snapshot back after probes and heuristics (the
    /// bounds were valid before, so restoring them cannot fail).
    pub(super) fn restore_node(&mut self) {
        let _ = self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub));
        self.qp.restore_warm_state(&self.warm_node);
    }

    /// Branch on integer k at `value`: the child on the side of the nearer integer is
    /// dived into (hot), the other one goes into the pool with the node's working
    /// set. None when the pool is full.
    pub(super) fn branch(&mut self, cur: Current, k: usize, value: f64, obj: f64) -> Option<Current> {
        let j = self.qcol[k];
        let f = value - libm::floor(value);
        let dive_up = f > 0.5;
        let (lo_val, hi_val) = (libm::floor(value), libm::ceil(value));
        // The pooled child.
        for (t, &jj) in self.qcol.iter().enumerate() {
            self.child_lb[t] = self.node_lb[jj];
            self.child_ub[t] = self.node_ub[jj];
        }
        if dive_up {
            self.child_ub[k] = lo_val;
        } else {
            self.child_lb[k] = hi_val;
        }
        self.qp.working_set(&mut self.ws_buf);
        let other = Branching::at(k, !dive_up, value, obj);
        let estimate = if self.estimates_wanted() { self.child_estimate(k, !dive_up, obj) } else { obj };
        if !self.pool.push(obj, estimate, cur.depth + 1, Some(other), &self.child_lb, &self.child_ub, &self.ws_buf) {
            return None;
        }
        self.node_factors.save(&self.qp, self.pool.last_seq());
        // The dive child, hot.
        if dive_up {
            self.node_lb[j] = hi_val;
        } else {
            self.node_ub[j] = lo_val;
        }
        let _ = self.qp.update_bounds(None, None, Some(&self.node_lb), Some(&self.node_ub));
        let mine = Branching::at(k, dive_up, value, obj);
        Some(Current { depth: cur.depth + 1, bound: obj, branching: Some(mine) })
    }
}
