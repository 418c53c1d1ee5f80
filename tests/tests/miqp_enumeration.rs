//! Branch and bound against enumeration: random MIQPs with up to 12 binaries, where
//! every assignment's QP is solved. The optimum and the status must agree.

use proptest::prelude::*;
use solver::miqp::{DiveOrder, MiqpSettings, MiqpSolver, MiqpStatus, StartOutcome};
use solver::problem::csc_from_triplets;
use solver::{QpProblem, VarKind};
use stepclimb_tests::miqp_gen::{enumerate, random_miqp};

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn check(seed: u64, nc: usize, nb: usize, rows: usize, settings: MiqpSettings) -> Result<(), TestCaseError> {
    let prob = random_miqp(seed, nc, nb, rows);
    let truth = enumerate(&prob);
    let mut s = MiqpSolver::new(&prob, settings).expect("valid problem");
    let sol = s.solve();
    match truth {
        None => prop_assert_eq!(sol.status, MiqpStatus::Infeasible, "enumeration found no feasible assignment"),
        Some((f, _)) => {
            prop_assert_eq!(sol.status, MiqpStatus::Optimal);
            prop_assert!(sol.has_incumbent);
            prop_assert!(rel_err(sol.objective, f) <= 1e-6, "b&b {} vs enumeration {}", sol.objective, f);
            // Optimal means within the absolute or the relative gap (1e-6 each).
            prop_assert!(sol.bound <= sol.objective + 1e-12);
            prop_assert!(sol.abs_gap <= 1e-6 + 1e-12 || sol.gap <= 1e-6 + 1e-12, "gap {} / {}", sol.abs_gap, sol.gap);
            prop_assert!(sol.bound <= f + 1e-9 * f.abs().max(1.0), "bound {} above the optimum {}", sol.bound, f);
            let root = sol.stats.root_bound;
            prop_assert!(root <= f + 1e-7 * f.abs().max(1.0), "root bound {} above the optimum {}", root, f);
            // The incumbent is integral and its objective is what it says.
            for j in 0..prob.n() {
                if prob.kinds[j] == solver::VarKind::Integer {
                    prop_assert_eq!(sol.x[j], sol.x[j].round());
                }
            }
            prop_assert!(rel_err(prob.objective(&sol.x), sol.objective) <= 1e-12);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn matches_enumeration(seed in any::<u64>(), nc in 1usize..6, nb in 1usize..=12, rows in 0usize..10) {
        check(seed, nc, nb, rows, MiqpSettings::default())?;
    }

    /// The search must be exact without its aids too: each of them is an
    /// optimisation, never a condition for the right answer.
    #[test]
    fn matches_enumeration_without_presolve_heuristics_or_strong_branching(
        seed in any::<u64>(), nc in 1usize..5, nb in 1usize..=10, rows in 0usize..8,
    ) {
        // The binary regularisation stays: it is a reformulation that keeps the node
        // QPs definite, not a search aid (without it they take the proximal path).
        let s = MiqpSettings::builder()
            .presolve(false).node_propagation(false).eliminate_equalities(false).rounding(false).diving(false).reliability(0)
            .estimate_search(false)
            .build().unwrap();
        check(seed, nc, nb, rows, s)?;
    }

    /// A feasible start is used, and the answer does not change.
    /// A heavy binary regularisation weakens the regularised node bounds by up to
    /// ε/4 per fractional binary; the Lagrangian lift must win that back without
    /// ever lifting a node above its true relaxation (which would prune optima).
    #[test]
    fn matches_enumeration_with_a_heavy_regularisation(seed in any::<u64>(), nc in 1usize..5, nb in 1usize..=10, rows in 0usize..8) {
        let s = MiqpSettings::builder().binary_regularization(0.05).build().unwrap();
        check(seed, nc, nb, rows, s)?;
    }

    /// Strong-branching probes stopped by their iteration limit score, and may fix
    /// a variable, by their dual bound so far: a bound that overstated the child
    /// would prune optima.
    #[test]
    fn matches_enumeration_with_capped_probes(
        seed in any::<u64>(), nc in 1usize..5, nb in 1usize..=10, rows in 0usize..8, cap in 1usize..4,
    ) {
        let s = MiqpSettings::builder().strong_max_iter(cap).build().unwrap();
        check(seed, nc, nb, rows, s)?;
    }

    /// The root dive, in either order (here without rounding before it, so that it
    /// runs wherever rounding finds nothing), must hand the search back the root's
    /// bounds and warm state unchanged.
    #[test]
    fn matches_enumeration_after_the_root_dive(seed in any::<u64>(), nc in 1usize..5, nb in 1usize..=12, rows in 0usize..10, up_first in any::<bool>()) {
        let order = if up_first { DiveOrder::UpFirst } else { DiveOrder::NearestIntegral };
        let s = MiqpSettings::builder().rounding(false).dive_order(order).build().unwrap();
        check(seed, nc, nb, rows, s)?;
    }

    #[test]
    fn a_feasible_start_is_used(seed in any::<u64>(), nc in 1usize..5, nb in 1usize..=8, rows in 0usize..8) {
        let prob = random_miqp(seed, nc, nb, rows);
        let Some((f, x)) = enumerate(&prob) else { return Ok(()) };
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        s.set_start(&x).unwrap();
        let sol = s.solve();
        prop_assert_eq!(sol.start, StartOutcome::Used);
        prop_assert_eq!(sol.status, MiqpStatus::Optimal);
        prop_assert!(rel_err(sol.objective, f) <= 1e-6);
    }

    /// Pseudo-costs carried from one solve to the next, moved by any shift, steer
    /// the search of the next problem but never change its answer.
    #[test]
    fn carried_pseudocosts_keep_the_optimum(
        seed in any::<u64>(), nb in 2usize..=10, rows in 0usize..8, shift in 0usize..12, tilt in -2.0f64..2.0,
    ) {
        let prob = random_miqp(seed, 3, nb, rows);
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        s.solve();
        let mut next = prob.clone();
        for (j, q) in next.q.iter_mut().enumerate() {
            *q += tilt * (j as f64 - 2.0);
        }
        s.update_q(&next.q).unwrap();
        s.carry_pseudocosts(shift);
        let sol = s.solve().clone();
        match enumerate(&next) {
            None => prop_assert_eq!(sol.status, MiqpStatus::Infeasible),
            Some((f, _)) => {
                prop_assert_eq!(sol.status, MiqpStatus::Optimal);
                prop_assert!(rel_err(sol.objective, f) <= 1e-6, "b&b {} vs enumeration {}", sol.objective, f);
            }
        }
        // And the carried search is as deterministic as a fresh one.
        let mut t = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        t.solve();
        t.update_q(&next.q).unwrap();
        t.carry_pseudocosts(shift);
        let again = t.solve();
        prop_assert_eq!(again.nodes, sol.nodes);
        prop_assert_eq!(again.objective.to_bits(), sol.objective.to_bits());
    }

    /// Same input, same answer: bit for bit, nodes included.
    #[test]
    fn deterministic(seed in any::<u64>(), nb in 4usize..=12) {
        let prob = random_miqp(seed, 3, nb, 8);
        let mut a = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        let mut b = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        let (sa, sb) = (a.solve().clone(), b.solve().clone());
        prop_assert_eq!(sa.status, sb.status);
        prop_assert_eq!(sa.nodes, sb.nodes);
        prop_assert_eq!(sa.objective.to_bits(), sb.objective.to_bits());
        prop_assert_eq!(sa.x, sb.x);
    }
}

#[test]
fn an_infeasible_start_is_rejected_and_said_so() {
    // Find a case where some assignment is infeasible, start from it.
    for seed in 0..200u64 {
        let prob = random_miqp(seed, 2, 4, 6);
        let Some((f, _)) = enumerate(&prob) else { continue };
        // All-ones binaries, often infeasible with the cardinality row.
        let mut x = vec![0.0; prob.n()];
        x[2..6].fill(1.0);
        let mut fixed = prob.clone();
        for j in 2..6 {
            fixed.lb[j] = 1.0;
            fixed.ub[j] = 1.0;
        }
        if enumerate(&fixed).is_some() {
            continue;
        }
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        s.set_start(&x).unwrap();
        let sol = s.solve();
        assert_eq!(sol.start, StartOutcome::Rejected);
        assert_eq!(sol.status, MiqpStatus::Optimal);
        assert!(rel_err(sol.objective, f) <= 1e-6);
        return;
    }
    panic!("no seed gave an infeasible all-ones start");
}

#[test]
fn node_limit_returns_incumbent_and_bound() {
    for seed in 0..100u64 {
        let prob = random_miqp(seed, 4, 12, 10);
        let settings = MiqpSettings::builder().node_limit(3).reliability(0).rounding(false).diving(false).build().unwrap();
        let mut s = MiqpSolver::new(&prob, settings).unwrap();
        let sol = s.solve().clone();
        if sol.status != MiqpStatus::NodeLimit {
            continue;
        }
        assert_eq!(sol.nodes, 3);
        let truth = enumerate(&prob).expect("a node limit means the tree was not done");
        assert!(sol.bound <= truth.0 + 1e-9, "bound {} above optimum {}", sol.bound, truth.0);
        if sol.has_incumbent {
            assert!(sol.objective >= truth.0 - 1e-9);
            assert!(sol.gap.is_finite());
        } else {
            assert!(sol.objective.is_nan() && sol.gap.is_infinite());
        }
        return;
    }
    panic!("no seed hit the node limit");
}

/// min (x − 0.3)² with a binary y that costs nothing and binds nothing
/// (x − y ≤ 0.9). The regularised root puts y at ½ and is ε/4 below the true
/// relaxation (0); the root bound must still be 0, and the root proves optimality.
#[test]
fn a_free_binary_costs_the_root_bound_nothing() {
    let p = csc_from_triplets(2, 2, &[(0, 0, 2.0)]).unwrap();
    let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, -1.0)]).unwrap();
    let mut prob = QpProblem::new(p, vec![-0.6, 0.0], 0.09, a, vec![f64::NEG_INFINITY], vec![0.9], vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
    prob.kinds[1] = VarKind::Integer;
    // ε = 0.1 · max diag P = 0.2: the regularised root would be −0.05.
    let settings = MiqpSettings::builder().binary_regularization(0.1).presolve(false).rounding(false).build().unwrap();
    let mut s = MiqpSolver::new(&prob, settings).unwrap();
    let sol = s.solve();
    assert_eq!(sol.status, MiqpStatus::Optimal);
    assert!(sol.objective.abs() <= 1e-9, "objective {}", sol.objective);
    assert!(sol.stats.root_bound.abs() <= 1e-9, "root bound {}", sol.stats.root_bound);
}

/// A child that a branching puts into the pool starts from its parent's saved
/// Gram factor and multipliers while its slot lasts, and otherwise rebuilds the
/// factor from the parent's working set. Either start must give the same answer as
/// enumeration; over these trees (strong branching off, so that they branch), some
/// pooled nodes reuse a factor, and never more than the nodes after the root.
#[test]
fn pooled_nodes_reuse_their_parents_factorisation() {
    let settings = MiqpSettings::builder().reliability(0).rounding(false).diving(false).build().unwrap();
    let mut reused = 0;
    for seed in 0..40u64 {
        let prob = random_miqp(seed, 4, 10, 8);
        check(seed, 4, 10, 8, settings).unwrap();
        let mut s = MiqpSolver::new(&prob, settings).unwrap();
        let sol = s.solve();
        assert!(sol.stats.node_factors_reused < sol.nodes.max(1), "seed {seed}: {} reused of {} nodes", sol.stats.node_factors_reused, sol.nodes);
        reused += sol.stats.node_factors_reused;
    }
    assert!(reused > 0, "no pooled node started from its parent's factorisation");
}
