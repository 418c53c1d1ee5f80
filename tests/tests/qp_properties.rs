//! Property tests of the QP solver on random problems with known answers.

use proptest::prelude::*;
use solver::{QpSolver, Settings, Status, WarmState};
use stepclimb_tests::planted;

/// A hot restart must agree with a cold solve of the changed problem: same status,
/// and when optimal, KKT to 1e-8 and the same objective.
fn matches_cold(warm: &solver::Solution, changed: &solver::QpProblem) -> Result<(), TestCaseError> {
    let mut cold = QpSolver::new(changed, Settings::default()).unwrap();
    let cold = cold.solve();
    prop_assert_eq!(warm.status, cold.status);
    if cold.status == Status::Optimal {
        kkt_ok(warm, 1e-8)?;
        prop_assert!((warm.objective - cold.objective).abs() <= 1e-8 * (1.0 + cold.objective.abs()));
    }
    Ok(())
}

/// The problem with every row bound moved by `shift` (as an MPC's initial state
/// moves them).
fn rows_shifted(p: &solver::QpProblem, shift: f64) -> solver::QpProblem {
    let mut q = p.clone();
    q.l.iter_mut().chain(q.u.iter_mut()).for_each(|v| *v += shift);
    q
}

/// Residuals within `tol`; complementarity (|y_i · slack_i|) and stationarity
/// relative to the largest multiplier (at least 1). A shift that makes the rows
/// nearly inconsistent drives multipliers to 1e5, and a slack of 2e-12 then gives
/// 3.6e-7 on the warm and the cold solve alike (seed 4299500497466771663 of
/// `warm_start_after_bound_update`). Columns fixed where they force multipliers of
/// 3e9 leave Px + q + Aᵀy + z at 2.4e-7 (cold) and 9.5e-7 (warm), a few units of
/// round-off of terms that size (seed 5252725527867534642 of the frozen and held
/// column properties).
fn kkt_ok(sol: &solver::Solution, tol: f64) -> Result<(), TestCaseError> {
    prop_assert!(sol.prim_res <= tol, "primal residual {:e}", sol.prim_res);
    let multipliers = sol.y.iter().chain(&sol.z).fold(1.0f64, |a, v| a.max(v.abs()));
    prop_assert!(sol.dual_res <= tol * multipliers, "dual residual {:e} (largest multiplier {:e})", sol.dual_res, multipliers);
    prop_assert!(sol.comp_res <= tol * multipliers, "complementarity {:e} (largest multiplier {:e})", sol.comp_res, multipliers);
    Ok(())
}

/// Semidefinite P, degenerate exchanges in the proximal rounds: two rows dependent
/// modulo the rest of the working set swap with zero steps, one is set aside, and the
/// rounds settle on a point that violates it by 6e-7. The code before stop 19 spun
/// through all 5 000 rounds and said `max_iterations` (19 of 20 000 draws of
/// `planted_semidefinite`'s generator; 2797327848024657826 had been a known failure
/// since the QP solver's first version). A larger ε conditions H = P + εI well
/// enough to tell the row apart.
#[test]
fn a_degenerate_exchange_in_the_proximal_rounds_is_solved_with_a_larger_eps() {
    for (seed, n, m, rank) in [(2797327848024657826, 8, 12, 3), (1798901368620222174, 7, 5, 4), (13837176441884959880, 5, 9, 2)] {
        let pl = planted::feasible(seed, n, m, rank);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let sol = s.solve().clone();
        assert_eq!(sol.status, Status::Optimal, "seed {seed}");
        kkt_ok(&sol, 1e-8).unwrap();
        assert!((sol.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()), "seed {seed}: objective {} vs planted {}", sol.objective, pl.objective);
        // The raised ε lasts for that solve only: a second solve still agrees.
        s.reset_warm_start();
        let again = s.solve();
        assert_eq!(again.status, Status::Optimal, "seed {seed}, second solve");
        assert!((again.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()), "seed {seed}, second solve");
    }
}

/// A case a random local run found in stop 12: P ≻ 0 (λ_min ≥ 0.1), the solver's
/// point passes KKT at 1e-8 and has the planted objective to 1e-8, but x[9] is
/// 6.6e-6 away from the planted x*, above the 1e-6 that `planted_definite` once
/// asked for. The planted x* is a vertex: 15 constraints active on 15 columns,
/// nearly dependent (their matrix has σ_min = 1.1e-5). The solver leaves one of
/// them, x[13] ≤ ub, out of its working set, violated by 1.2e-10 (inside the
/// primal tolerance), and satisfies the other 14 to round-off. Moving that one
/// bound by 1.2e-10 moves the vertex by up to 5.5e4 times as much, which is all of
/// the difference. The test checks that explanation: the difference is the
/// vertex's sensitivity times that violation, to 1e-9.
#[test]
fn a_nearly_dependent_vertex_pins_x_only_to_the_primal_tolerance() {
    use faer::linalg::solvers::Solve;
    let n = 15;
    let pl = planted::feasible(6675447796486346874, n, 13, n);
    let p = &pl.problem;
    let mut s = QpSolver::new(p, Settings::default()).unwrap();
    let sol = s.solve().clone();
    assert_eq!(sol.status, Status::Optimal);
    kkt_ok(&sol, 1e-8).unwrap();
    assert!((sol.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()), "objective {} vs {}", sol.objective, pl.objective);
    // The planted vertex: the rows and bounds that x* meets exactly.
    let a = p.a.to_dense();
    let mut active: Vec<Vec<f64>> = Vec::new();
    for i in 0..p.l.len() {
        let ax: f64 = (0..n).map(|j| a[(i, j)] * pl.x[j]).sum();
        if ax == p.l[i] || ax == p.u[i] {
            active.push((0..n).map(|j| a[(i, j)]).collect());
        }
    }
    let bound_row = active.len();
    for j in 0..n {
        if pl.x[j] == p.lb[j] || pl.x[j] == p.ub[j] {
            active.push((0..n).map(|c| if c == j { 1.0 } else { 0.0 }).collect());
        }
    }
    assert_eq!(active.len(), n, "the planted optimum is a vertex");
    let c = faer::Mat::<f64>::from_fn(n, n, |r, j| active[r][j]);
    let sigma_min = c.singular_values().unwrap().into_iter().fold(f64::INFINITY, f64::min);
    assert!(sigma_min < 1e-4, "the vertex is nearly dependent (σ_min = {sigma_min:e})");
    // The one bound the solver's point violates, and how x* moves with it.
    let violation = sol.x[13] - p.ub[13];
    assert!(violation > 0.0 && violation <= 1e-9, "x[13] − ub = {violation:e}");
    let t = bound_row + (0..13).filter(|&j| pl.x[j] == p.lb[j] || pl.x[j] == p.ub[j]).count();
    let e = faer::Mat::<f64>::from_fn(n, 1, |r, _| if r == t { 1.0 } else { 0.0 });
    let sensitivity = c.partial_piv_lu().solve(&e);
    for j in 0..n {
        let explained = pl.x[j] + sensitivity[(j, 0)] * violation;
        assert!((sol.x[j] - explained).abs() <= 1e-9, "x[{j}] = {} vs x* + sensitivity × violation = {explained}", sol.x[j]);
    }
}

/// A draw of `warm_start_after_bound_update` (stop 16): the rows shifted by
/// −0.38 are infeasible (CPLEX agrees). The warm restart proved it; the cold solve
/// added a bound with a relative pivot of 3e-10, its multipliers diverged to 5e13,
/// and the Farkas test refused them because a finite part of 20 and 100 left 4e-13
/// on free columns. It said numerical_error.
#[test]
fn a_diverging_ray_with_a_finite_part_proves_infeasibility() {
    let pl = planted::feasible(4785611981100912702, 10, 9, 10);
    let shift = -0.3801756888041512;
    let mut p = pl.problem.clone();
    p.l.iter_mut().for_each(|v| *v += shift);
    p.u.iter_mut().for_each(|v| *v += shift);
    let mut s = QpSolver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
}

/// A draw of `warm_start_after_bound_update` (stop 17): rows shifted by +0.31 make
/// the problem infeasible. The cold solve proves it; the hot restart from the
/// first optimum reached a nearly dependent working set and ended in
/// numerical_error (multipliers 7e6, no certificate). `cold_retry` (the default)
/// solves it again from cold.
#[test]
fn a_hot_restart_that_fails_is_solved_again_cold() {
    let pl = planted::feasible(11070268523621181696, 7, 8, 7);
    let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::Optimal);
    let l: Vec<f64> = pl.problem.l.iter().map(|v| v + 0.31037012653176843).collect();
    let u: Vec<f64> = pl.problem.u.iter().map(|v| v + 0.31037012653176843).collect();
    s.update_bounds(Some(&l), Some(&u), None, None).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
}

/// The rows of a planted problem shifted by 1.6e-6, all bounds clipped to ±10: a
/// row that depends on the working set contradicts it by 3.9e-6 (over a scale of
/// 2.4), below `FARKAS_GAP`. CPLEX (feasibility tolerance 1e-6 and 1e-9) finds it
/// infeasible. The dependency ray, checked on the original data, proves it.
#[test]
fn a_small_contradiction_of_a_dependent_row_proves_infeasibility() {
    let mut p = shifted_rows(11009514863371195742, 6, 5, 1.6e-6);
    p.lb.iter_mut().for_each(|v| *v = v.max(-10.0));
    p.ub.iter_mut().for_each(|v| *v = v.min(10.0));
    let mut s = QpSolver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
}

/// The same problem with its unbounded columns: the ray is no certificate there
/// (rounding in Aᵀy + z over the far range outweighs the gap), and the point
/// violates the dependent row by 3.4e-6, within `ACCEPT_TOL` of a scale of 6.4.
/// Warm (from the unshifted optimum) and cold alike, it must not be called optimal.
#[test]
fn a_point_that_breaks_a_row_set_aside_as_redundant_is_not_optimal() {
    let pl = planted::feasible(11009514863371195742, 6, 5, 6);
    let p = shifted_rows(11009514863371195742, 6, 5, 1.6e-6);
    let mut cold = QpSolver::new(&p, Settings::default()).unwrap();
    let cold = cold.solve().status;
    let mut warm = QpSolver::new(&pl.problem, Settings::default()).unwrap();
    assert_eq!(warm.solve().status, Status::Optimal);
    warm.update_bounds(Some(&p.l), Some(&p.u), None, None).unwrap();
    let warm = warm.solve().status;
    for status in [cold, warm] {
        assert!(matches!(status, Status::PrimalInfeasible | Status::NumericalError), "got {status}");
    }
}

/// Draws of `warm_start_after_q_update` (stop 18) with multipliers of 1e4 and 1e5 on
/// nearly dependent members: the residual of 4e-12 (1e-12) that x kept on them left
/// the hot restart's objective 1.2e-8 (5.5e-8) relative off the cold solve's, and
/// x rebuilt from such multipliers cannot do better.
#[test]
fn a_hot_restart_on_nearly_dependent_members_keeps_the_objective() {
    for (seed, n, m) in [(531331921109464748, 4, 18), (1585541100786663082, 4, 15)] {
        let (first, warm, changed) = hot_restart_after_q_update(seed, n, m);
        assert_eq!((first, warm.status), (Status::Optimal, Status::Optimal));
        let mut cold = QpSolver::new(&changed, Settings::default()).unwrap();
        let cold = cold.solve();
        assert!((warm.objective - cold.objective).abs() <= 1e-10 * (1.0 + cold.objective.abs()), "seed {seed}: warm {} vs cold {}", warm.objective, cold.objective);
    }
}

/// The draw of `warm_start_after_q_update`: solve the planted problem, move q by up
/// to ±0.3 and restart hot. The first solve's status, the restart, the new problem.
fn hot_restart_after_q_update(seed: u64, n: usize, m: usize) -> (Status, solver::Solution, solver::QpProblem) {
    let pl = planted::feasible(seed, n, m, n);
    let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
    let first = s.solve().status;
    let mut rng = planted::Rng::new(seed ^ 7);
    let mut changed = pl.problem.clone();
    changed.q.iter_mut().for_each(|v| *v += rng.range(-0.3, 0.3));
    s.update_q(&changed.q).unwrap();
    (first, s.solve().clone(), changed)
}

/// A draw of `warm_start_after_bound_update` (stop 18): the hot restart proves the
/// shifted rows infeasible (CPLEX agrees at a shift of 0.148); the cold solve
/// cycled through degenerate exchanges, set rows aside and ended in
/// numerical_error. `cold_retry` solves it once more with Bland's rule from the
/// start, which proves it.
#[test]
fn a_cold_solve_stuck_in_a_degenerate_cycle_is_retried_with_blands_rule() {
    let p = shifted_rows(12118579176585913101, 4, 18, 0.14805301413658192);
    let mut s = QpSolver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
    let once = Settings::builder().cold_retry(false).build().unwrap();
    let mut s = QpSolver::new(&p, once).unwrap();
    assert_eq!(s.solve().status, Status::NumericalError, "the first attempt no longer fails: this test no longer covers the retry");
}

/// A planted feasible problem with every row's bounds moved by `shift`.
fn shifted_rows(seed: u64, n: usize, m: usize, shift: f64) -> solver::QpProblem {
    let mut p = planted::feasible(seed, n, m, n).problem;
    p.l.iter_mut().for_each(|v| *v += shift);
    p.u.iter_mut().for_each(|v| *v += shift);
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// P ≻ 0: the planted optimum is the unique one, and x is as close to it as the
    /// residuals allow. With λ the least eigenvalue of P and μ* the planted
    /// multipliers, L(x) = f(x) + μ*ᵀ(Cx − b) is λ-strongly convex with minimiser
    /// x*, so λ/2‖x − x*‖² ≤ f(x) − f* + Σ|μ*_i|·(violation of row i at x). The
    /// generator has λ ≥ 0.1, |μ*_i| ≤ 2 and at most n planted active constraints,
    /// and every violation is at most `prim_res`. A fixed 1e-6 on x is not implied:
    /// at a nearly dependent vertex a violation inside the primal tolerance moves x
    /// 1e5 times as far (seeds 6675447796486346874 and 1566796185850673300; see
    /// `a_nearly_dependent_vertex_pins_x_only_to_the_primal_tolerance`).
    #[test]
    fn planted_definite(seed in any::<u64>(), n in 1usize..25, m in 0usize..30) {
        let pl = planted::feasible(seed, n, m, n);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let sol = s.solve().clone();
        prop_assert_eq!(sol.status, Status::Optimal);
        kkt_ok(&sol, 1e-8)?;
        prop_assert!((sol.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()));
        let (lambda, mu_max) = (0.1, 2.0);
        let roundoff = 1e-14 * (1.0 + pl.objective.abs());
        let excess = (sol.objective - pl.objective + mu_max * n as f64 * sol.prim_res + roundoff).max(0.0);
        let bound = (2.0 / lambda * excess).sqrt();
        let dist = (0..n).map(|j| (sol.x[j] - pl.x[j]).powi(2)).sum::<f64>().sqrt();
        prop_assert!(dist <= bound, "‖x − x*‖ = {:e} above the bound {:e} the residuals give", dist, bound);
    }

    /// The dual objective bounds the optimum from below at every stop of the dual
    /// method, not only at its end (branch and bound relies on that for nodes whose
    /// primal point is rejected), and meets the objective at the optimum.
    #[test]
    fn dual_objective_is_a_lower_bound(seed in any::<u64>(), n in 1usize..25, m in 0usize..30, stop in 1usize..12) {
        let pl = planted::feasible(seed, n, m, n);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let full = s.solve().clone();
        prop_assert_eq!(full.status, Status::Optimal);
        prop_assert!((full.dual_objective - full.objective).abs() <= 1e-7 * (1.0 + full.objective.abs()),
            "dual objective {} vs objective {}", full.dual_objective, full.objective);
        let early = Settings::builder().max_iter(stop).build().unwrap();
        let mut s = QpSolver::new(&pl.problem, early).unwrap();
        let cut = s.solve();
        if cut.dual_objective.is_finite() {
            prop_assert!(cut.dual_objective <= pl.objective + 1e-8 * (1.0 + pl.objective.abs()),
                "stopped after {} iterations ({}): dual objective {} above the optimum {}",
                cut.iterations, cut.status, cut.dual_objective, pl.objective);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// P semidefinite: the optimum value is the planted one and KKT holds.
    #[test]
    fn planted_semidefinite(seed in any::<u64>(), n in 2usize..20, m in 0usize..25, rank_frac in 0.0f64..0.9) {
        let rank = ((n as f64) * rank_frac) as usize;
        let pl = planted::feasible(seed, n, m, rank);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let sol = s.solve().clone();
        prop_assert_eq!(sol.status, Status::Optimal);
        kkt_ok(&sol, 1e-8)?;
        prop_assert!((sol.objective - pl.objective).abs() <= 1e-7 * (1.0 + pl.objective.abs()),
            "objective {} vs planted {}", sol.objective, pl.objective);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn infeasible_detected(seed in any::<u64>(), n in 1usize..20, m in 1usize..20) {
        let prob = planted::infeasible(seed, n, m);
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        prop_assert_eq!(s.solve().status, Status::PrimalInfeasible);
    }

    #[test]
    fn unbounded_detected(seed in any::<u64>(), n in 2usize..15, m in 0usize..15) {
        let prob = planted::unbounded(seed, n, m);
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        prop_assert_eq!(s.solve().status, Status::DualInfeasible);
    }

    /// A hot restart after changing q solves the new problem exactly as a cold solve.
    #[test]
    fn warm_start_after_q_update(seed in any::<u64>(), n in 1usize..20, m in 0usize..20) {
        let (first, warm, changed) = hot_restart_after_q_update(seed, n, m);
        prop_assert_eq!(first, Status::Optimal);
        matches_cold(&warm, &changed)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Warm start from the optimal primal–dual pair of the same problem: same answer,
    /// and no more iterations than the cold solve.
    #[test]
    fn warm_start_from_primal_dual(seed in any::<u64>(), n in 1usize..20, m in 0usize..20) {
        let pl = planted::feasible(seed, n, m, n);
        let mut cold = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let c = cold.solve().clone();
        prop_assert_eq!(c.status, Status::Optimal);
        let mut warm = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        warm.set_primal_dual(&c.x, &c.y, &c.z).unwrap();
        let w = warm.solve().clone();
        prop_assert_eq!(w.status, Status::Optimal);
        kkt_ok(&w, 1e-8)?;
        prop_assert!(w.iterations <= c.iterations, "warm {} vs cold {} iterations", w.iterations, c.iterations);
        prop_assert!((w.objective - c.objective).abs() <= 1e-9 * (1.0 + c.objective.abs()));
    }

    /// Hot restart after moving the bounds (as an MPC's initial state does) matches a
    /// cold solve of the new problem.
    #[test]
    fn warm_start_after_bound_update(seed in any::<u64>(), n in 1usize..20, m in 1usize..20, shift in -0.5f64..0.5) {
        let pl = planted::feasible(seed, n, m, n);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        prop_assert_eq!(s.solve().status, Status::Optimal);
        let changed = rows_shifted(&pl.problem, shift);
        s.update_bounds(Some(&changed.l), Some(&changed.u), None, None).unwrap();
        let warm = s.solve().clone();
        matches_cold(&warm, &changed)?;
    }
}

/// Every entry of A times a factor drawn from [0.5, 2), column `shrunk`'s also
/// times `shrink`. With `keep`, each row's bounds move with that point's
/// activity, so that it stays as feasible as it was.
fn rescale_a_entries(p: &mut solver::QpProblem, rng: &mut planted::Rng, shrunk: usize, shrink: f64, keep: Option<&[f64]>) {
    let (cols, rows) = (p.a.symbolic().col_ptr().to_vec(), p.a.symbolic().row_idx().to_vec());
    let vals = p.a.val_mut();
    for j in 0..cols.len() - 1 {
        for q in cols[j]..cols[j + 1] {
            let new = vals[q] * (rng.range(0.5, 2.0) * if j == shrunk { shrink } else { 1.0 });
            if let Some(x) = keep {
                let moved = (new - vals[q]) * x[j];
                p.l[rows[q]] += moved;
                p.u[rows[q]] += moved;
            }
            vals[q] = new;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// New A values with the rows scaled afresh against the kept column scale (or,
    /// with a column `shrink`-ed out of balance, everything scaled afresh), and
    /// the row bounds moved with the planted x*'s activities so that it stays
    /// feasible (as presolve moves a big-M row's bound with its coefficient): the
    /// solve matches a cold one of the changed problem. (Unmoved, the rows made
    /// draws infeasible that the cold solve left undecided, seed
    /// 160835005523254889: CPLEX says infeasible, and so did the warm solve.)
    /// The shrunk column's row and column of P shrink by the same factor first:
    /// P's entries alone would keep it in balance.
    #[test]
    fn an_a_update_that_rescales_matches_a_cold_solve(
        seed in any::<u64>(), n in 1usize..20, m in 1usize..20, shrink in prop_oneof![Just(1.0f64), Just(1e-3)],
    ) {
        let pl = planted::feasible(seed, n, m, n);
        let mut rng = planted::Rng::new(seed ^ 23);
        let shrunk = rng.below(n);
        let mut base = pl.problem.clone();
        let (pcols, prows) = (base.p.symbolic().col_ptr().to_vec(), base.p.symbolic().row_idx().to_vec());
        for j in 0..n {
            for q in pcols[j]..pcols[j + 1] {
                let hits = usize::from(j == shrunk) + usize::from(prows[q] == shrunk);
                base.p.val_mut()[q] *= shrink.powi(hits as i32);
            }
        }
        let mut s = QpSolver::new(&base, Settings::default()).unwrap();
        prop_assert_eq!(s.solve().status, Status::Optimal);
        let mut changed = base.clone();
        rescale_a_entries(&mut changed, &mut rng, shrunk, shrink, Some(&pl.x));
        // Bounds first: the rescale must move them into the new row scale itself.
        s.update_bounds(Some(&changed.l), Some(&changed.u), None, None).unwrap();
        s.update_a_values_rescaling(changed.a.val()).unwrap();
        let warm = s.solve().clone();
        matches_cold(&warm, &changed)?;
    }
}

/// `frozen_columns_match_a_cold_solve`'s first stage: about half of the columns
/// fixed, most at the first optimum `x0`, some elsewhere. Returns the draw's RNG
/// (the later stages go on with it), the bounds and which columns are fixed.
fn fix_some_columns(prob: &solver::QpProblem, seed: u64, x0: &[f64]) -> (planted::Rng, Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut rng = planted::Rng::new(seed ^ 11);
    let (mut lb, mut ub) = (prob.lb.clone(), prob.ub.clone());
    let mut fixed = vec![false; prob.n()];
    for j in 0..prob.n() {
        if rng.unif() < 0.5 {
            let v = if rng.unif() < 0.7 && x0[j].is_finite() { x0[j] } else { rng.range(-3.0, 3.0) };
            (lb[j], ub[j], fixed[j]) = (v, v, true);
        }
    }
    (rng, lb, ub, fixed)
}

/// A draw of `frozen_columns_match_a_cold_solve` (stop 23's random local runs).
/// With the drawn columns fixed the problem is infeasible (CPLEX, at feasibility
/// tolerances 1e-6 and 1e-9), and the solve that holds them frozen proves it. A
/// cold solve pins their bounds instead: its multipliers stall near 3e9 with a
/// residual of 1e-5 of their size on columns bounded on one side only, no
/// certificate, and before stop 24 `numerical_error` after the retry with Bland's
/// rule. Its last retry now holds the fixed columns frozen. Afterwards the solver
/// is the caller's again: with the same columns fixed at the first optimum (a
/// feasible problem), it finds that optimum with their bounds pinned in the
/// working set, not frozen.
#[test]
fn a_cold_solve_whose_ray_stalls_is_retried_with_the_fixed_columns_frozen() {
    let seed = 15210894455624882694;
    let prob = planted::feasible(seed, 15, 6, 15).problem;
    let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
    let first = s.solve().clone();
    let (_, lb, ub, fixed) = fix_some_columns(&prob, seed, &first.x);
    let mut changed = prob.clone();
    (changed.lb, changed.ub) = (lb, ub);
    let mut cold = QpSolver::new(&changed, Settings::default()).unwrap();
    assert_eq!(cold.solve().status, Status::PrimalInfeasible);
    let no_retry = Settings::builder().cold_retry(false).build().unwrap();
    let mut plain = QpSolver::new(&changed, no_retry).unwrap();
    assert_eq!(plain.solve().status, Status::NumericalError, "the first attempt alone decides now: this test no longer covers the retry");
    let (mut lb, mut ub) = (prob.lb.clone(), prob.ub.clone());
    for j in (0..prob.n()).filter(|&j| fixed[j]) {
        (lb[j], ub[j]) = (first.x[j], first.x[j]);
    }
    cold.update_bounds(None, None, Some(&lb), Some(&ub)).unwrap();
    let again = cold.solve().clone();
    assert_eq!(again.status, Status::Optimal);
    kkt_ok(&again, 1e-8).unwrap();
    assert!((again.objective - first.objective).abs() <= 1e-8 * (1.0 + first.objective.abs()));
    let m = prob.m();
    for j in (0..prob.n()).filter(|&j| fixed[j]) {
        assert!(again.working_set.iter().any(|&(i, _)| i == m + j), "column {j} is fixed but not pinned: still frozen");
    }
}

/// A draw of `planted_semidefinite` and `semidefinite_without_polish` (stop 24's
/// random local runs; the code before that stop fails it the same way): rank 3 of
/// 11, and on the settled working set a direction of curvature 1e-4 of ε. Each
/// proximal round stepped 1 − 1.3e-4 times as far as the last, and 5 000 rounds
/// ended in `max_iterations` with the face solve blocked every time. With the
/// centre moved ahead (`extrapolate_centre`) it takes 22 rounds, polished or not.
#[test]
fn proximal_rounds_that_crawl_move_their_centre_ahead() {
    let seed = 15628946383748619629;
    let pl = planted::feasible(seed, 11, 6, 3);
    for polish in [true, false] {
        let mut s = QpSolver::new(&pl.problem, Settings::builder().polish(polish).build().unwrap()).unwrap();
        let sol = s.solve().clone();
        assert_eq!(sol.status, Status::Optimal, "polish {polish}");
        kkt_ok(&sol, 1e-8).unwrap();
        assert!((sol.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()), "polish {polish}: {} vs {}", sol.objective, pl.objective);
        assert!(s.last_prox_rounds() <= 100, "polish {polish}: {} rounds", s.last_prox_rounds());
    }
}

/// Two LP draws of `planted_semidefinite` (P = 0; stop 24's random local runs, and
/// the code before that stop fails both the same way) whose proximal rounds end
/// at the iteration limit (5 000 rounds) near a degenerate vertex, at objectives
/// 2e-12 and 9e-10 (relative) from the planted ones. On the first, examined: after
/// the centre moves ahead to the first blocking row (`extrapolate_centre`), the
/// rounds alternate between two working sets that differ in one row, each setting
/// a row aside that the point then violates by 2–5 tolerances, with dual
/// residuals of 2.4e-8 and 1.7e-8 against a tolerance of 9e-10. Not a wrong
/// answer, but none. The test fails once a draw converges: then take it out of
/// the list and put it into the regression file.
#[test]
fn known_failure_lps_whose_proximal_rounds_do_not_settle_at_a_degenerate_vertex() {
    for (seed, n, m) in [(491629428493475716, 12, 20), (16929485466084391543, 18, 24)] {
        let pl = planted::feasible(seed, n, m, 0);
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        let sol = s.solve().clone();
        assert_eq!(sol.status, Status::MaxIterations, "seed {seed} converges now: remove it from this known failure");
        assert!((sol.objective - pl.objective).abs() <= 1e-8 * (1.0 + pl.objective.abs()), "seed {seed}");
        println!("KNOWN FAILURE planted-semidefinite seed {seed}: an LP whose proximal rounds do not settle ends in {} after {} rounds", sol.status, s.last_prox_rounds());
    }
}

/// The end of a known failure whose infeasible problem a cold solve leaves
/// undecided (`prover` proved it): fails once the cold solve decides.
fn cold_solve_stays_undecided(changed: &solver::QpProblem, draw: &str, seed: u64, prover: &str) {
    let status = QpSolver::new(changed, Settings::default()).unwrap().solve().status;
    assert_eq!(status, Status::NumericalError, "the cold solve decides now: remove this known failure");
    println!("KNOWN FAILURE {draw} seed {seed}: the cold solve of an infeasible problem ends in {status} ({prover} proves infeasibility)");
}

/// A draw of `warm_start_after_bound_update` (stop 24's random local runs; the
/// code before that stop fails it the same way): with the rows shifted by −0.04
/// the problem is infeasible, and the hot restart proves it, but a cold solve's
/// multipliers diverge to 1.6e14 without a certificate and it ends in
/// `numerical_error` after its retries (no column is fixed, so freezing has
/// nothing to take out). Not a wrong answer, but none. The test fails once the
/// cold solve decides: then remove it, and put the draw into the regression file.
#[test]
fn known_failure_a_cold_solve_whose_ray_diverges_is_undecided() {
    let (seed, n, m, shift) = (7257980555029021361, 6, 11, -0.04041368853621128);
    let pl = planted::feasible(seed, n, m, n);
    let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::Optimal);
    let changed = rows_shifted(&pl.problem, shift);
    s.update_bounds(Some(&changed.l), Some(&changed.u), None, None).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
    cold_solve_stays_undecided(&changed, "bound-update", seed, "the hot restart");
}

/// A first draw of `an_a_update_that_rescales_matches_a_cold_solve`, from before
/// it moved the row bounds with the new coefficients: with one column's entries
/// shrunk a thousandfold the problem is infeasible (CPLEX says so). The update
/// that rescales the rows proves it in 12 iterations; a cold solve, and the same
/// solver after `update_a_values` and a full `rescale` (the same Ruiz scaling),
/// end in `numerical_error` without a certificate. Not a wrong answer, but none.
/// The test fails once the cold solve decides: then remove it.
#[test]
fn known_failure_a_cold_solve_of_a_shrunk_column_is_undecided() {
    let seed = 160835005523254889;
    let (n, m) = (9, 7);
    let pl = planted::feasible(seed, n, m, n);
    let mut rng = planted::Rng::new(seed ^ 23);
    let shrunk = rng.below(n);
    let mut changed = pl.problem.clone();
    rescale_a_entries(&mut changed, &mut rng, shrunk, 1e-3, None);
    let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
    assert_eq!(s.solve().status, Status::Optimal);
    s.update_a_values_rescaling(changed.a.val()).unwrap();
    assert_eq!(s.solve().status, Status::PrimalInfeasible);
    cold_solve_stays_undecided(&changed, "shrunk-column", seed, "the row-rescaled update");
}

/// A draw of `frozen_columns_match_a_cold_solve` (seed 6012675578385464713, n 19,
/// m 9): 10 columns frozen, so at most 9 members can be independent. Rounding left
/// a 10th member a relative pivot of 1e-8, above `eps_pivot`; the multipliers grew
/// to 1e13 and the solve said numerical_error, warm and cold alike, while the
/// same problem without freezing is proven infeasible. The Gram factor now knows
/// its rank (the free columns), and the row past it goes to the Farkas test.
#[test]
fn a_working_set_full_on_the_free_columns_makes_the_next_row_dependent() {
    let seed = 6012675578385464713;
    let prob = planted::feasible(seed, 19, 9, 19).problem;
    let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
    let x0 = s.solve().x.clone();
    let (_, lb, ub, fixed) = fix_some_columns(&prob, seed, &x0);
    assert_eq!(fixed.iter().filter(|&&f| f).count(), 10);
    let mut changed = prob.clone();
    (changed.lb, changed.ub) = (lb, ub);
    let mut plain = QpSolver::new(&changed, Settings::default()).unwrap();
    assert_eq!(plain.solve().status, Status::PrimalInfeasible);
    let mut frozen = QpSolver::new(&changed, Settings::default()).unwrap();
    frozen.freeze_fixed_columns();
    assert_eq!(frozen.solve().status, Status::PrimalInfeasible, "cold, with the fixed columns frozen");
    s.update_bounds(None, None, Some(&changed.lb), Some(&changed.ub)).unwrap();
    s.freeze_fixed_columns();
    assert_eq!(s.solve().status, Status::PrimalInfeasible, "hot restart, with the fixed columns frozen");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Without the exact face solve (`polish = false`) the proximal rounds alone must
    /// still reach the planted optimum, to the solver's acceptance level (1e-6). The
    /// 1e-8 KKT level of the default settings needs the polish: measured without it,
    /// complementarity 1.03e-8 on seed 487385832751851713 (n 7, m 2, rank 1).
    #[test]
    fn semidefinite_without_polish(seed in any::<u64>(), n in 2usize..15, m in 0usize..15, rank_frac in 0.0f64..0.9) {
        let rank = ((n as f64) * rank_frac) as usize;
        let pl = planted::feasible(seed, n, m, rank);
        let settings = Settings::builder().polish(false).build().unwrap();
        let mut s = QpSolver::new(&pl.problem, settings).unwrap();
        let sol = s.solve().clone();
        prop_assert_eq!(sol.status, Status::Optimal);
        kkt_ok(&sol, 1e-6)?;
        prop_assert!((sol.objective - pl.objective).abs() <= 1e-6 * (1.0 + pl.objective.abs()));
    }
}

/// P's diagonal alone: every column uncoupled (the solver's scalar-inverse path,
/// which branch and bound's binaries take).
fn diagonal_part(p: &solver::QpProblem) -> solver::QpProblem {
    let n = p.n();
    let (cp, ri, v) = (p.p.symbolic().col_ptr(), p.p.symbolic().row_idx(), p.p.val());
    let diag: Vec<(usize, usize, f64)> = (0..n).flat_map(|j| (cp[j]..cp[j + 1]).filter(move |&k| ri[k] == j).map(move |k| (j, j, v[k]))).collect();
    let mut out = p.clone();
    out.p = solver::problem::csc_from_triplets(n, n, &diag).unwrap();
    out
}

/// The problems of the frozen-column properties: planted feasible (P definite)
/// or infeasible, with P cut to its diagonal when `diagonal`.
fn frozen_columns_draw(seed: u64, n: usize, m: usize, diagonal: bool, infeasible: bool) -> solver::QpProblem {
    let prob = if infeasible { planted::infeasible(seed, n, m.max(1)) } else { planted::feasible(seed, n, m, n).problem };
    if diagonal { diagonal_part(&prob) } else { prob }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Frozen columns (`freeze_fixed_columns`) change how the solver works, not what
    /// it finds. Each stage matches a cold solve of the same data without freezing:
    /// columns fixed (mostly at the first optimum, some elsewhere), then moved to
    /// other fixed values, then freed again. The frozen ones really leave the
    /// working set.
    #[test]
    fn frozen_columns_match_a_cold_solve(
        seed in any::<u64>(), n in 1usize..20, m in 0usize..20, diagonal in any::<bool>(), infeasible in any::<bool>(),
    ) {
        let prob = frozen_columns_draw(seed, n, m, diagonal, infeasible);
        let m = prob.m();
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        let x0 = s.solve().x.clone();
        let (mut rng, mut lb, mut ub, fixed) = fix_some_columns(&prob, seed, &x0);
        let mut changed = prob.clone();
        for stage in 0..3 {
            if stage == 1 {
                for j in 0..n {
                    if fixed[j] && rng.unif() < 0.5 {
                        let v = lb[j] + rng.range(-0.5, 0.5);
                        (lb[j], ub[j]) = (v, v);
                    }
                }
            }
            if stage == 2 {
                (lb, ub) = (prob.lb.clone(), prob.ub.clone());
            }
            s.update_bounds(None, None, Some(&lb), Some(&ub)).unwrap();
            if stage == 0 {
                s.freeze_fixed_columns();
            }
            let sol = s.solve().clone();
            (changed.lb, changed.ub) = (lb.clone(), ub.clone());
            matches_cold(&sol, &changed)?;
            if stage < 2 && s.diagnostics().0 == 0.0 {
                let pinned = sol.working_set.iter().find(|&&(i, _)| i >= m && fixed[i - m]);
                prop_assert!(pinned.is_none(), "stage {}: frozen column in the working set: {:?}", stage, pinned);
            }
        }
    }

    /// Held columns (`hold_fixed_uncoupled_columns`) freeze and thaw with the
    /// bounds, and a warm state saved under one frozen set restores under another;
    /// none of it changes what the solver finds. Each stage matches a cold solve:
    /// some columns fixed; then some of them freed and others fixed; then the
    /// first stage's warm state restored on the second stage's bounds; then all
    /// freed. With P diagonal, where every column is uncoupled, the fixed ones
    /// leave the working set; with a full P the coupled ones are pinned instead.
    #[test]
    fn held_uncoupled_columns_match_a_cold_solve(
        seed in any::<u64>(), n in 1usize..20, m in 0usize..20, diagonal in any::<bool>(), infeasible in any::<bool>(),
    ) {
        let prob = frozen_columns_draw(seed, n, m, diagonal, infeasible);
        let m = prob.m();
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        s.hold_fixed_uncoupled_columns(true);
        let x0 = s.solve().x.clone();
        let (mut rng, lb0, ub0, fixed0) = fix_some_columns(&prob, seed, &x0);
        let (mut lb1, mut ub1, mut fixed1) = (lb0.clone(), ub0.clone(), fixed0.clone());
        for j in 0..n {
            if rng.unif() < 0.5 {
                if fixed1[j] {
                    (lb1[j], ub1[j], fixed1[j]) = (prob.lb[j], prob.ub[j], false);
                } else {
                    let v = if x0[j].is_finite() { x0[j] + rng.range(-0.5, 0.5) } else { rng.range(-3.0, 3.0) };
                    (lb1[j], ub1[j], fixed1[j]) = (v, v, true);
                }
            }
        }
        let mut saved = WarmState::new(&s);
        let mut changed = prob.clone();
        let stages = [(&lb0, &ub0, Some(&fixed0)), (&lb1, &ub1, Some(&fixed1)), (&lb1, &ub1, Some(&fixed1)), (&prob.lb, &prob.ub, None)];
        for (stage, (lb, ub, fixed)) in stages.into_iter().enumerate() {
            s.update_bounds(None, None, Some(lb), Some(ub)).unwrap();
            if stage == 2 {
                s.restore_warm_state(&saved);
            }
            let sol = s.solve().clone();
            if stage == 0 {
                s.save_warm_state(&mut saved);
            }
            (changed.lb, changed.ub) = (lb.clone(), ub.clone());
            matches_cold(&sol, &changed)?;
            if let (Some(fixed), true) = (fixed, diagonal && s.diagnostics().0 == 0.0) {
                let pinned = sol.working_set.iter().find(|&&(i, _)| i >= m && fixed[i - m]);
                prop_assert!(pinned.is_none(), "stage {}: held column in the working set: {:?}", stage, pinned);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A solve stopped at its cutoff reports a valid bound: at least the cutoff,
    /// at most the optimum; one whose cutoff lies above the optimum cannot stop,
    /// and one whose cutoff lies below it must.
    #[test]
    fn a_cutoff_stop_reports_a_valid_bound(seed in any::<u64>(), n in 1usize..25, m in 0usize..30, below in 0.0f64..1.0, above in any::<bool>()) {
        let pl = planted::feasible(seed, n, m, n);
        let scale = 1.0 + pl.objective.abs();
        let cut = if above { pl.objective + 1e-3 * scale } else { pl.objective - below * scale };
        let mut s = QpSolver::new(&pl.problem, Settings::default()).unwrap();
        s.set_cutoff(Some(cut));
        let sol = s.solve();
        if above {
            prop_assert_eq!(sol.status, Status::Optimal);
        } else if sol.status == Status::Cutoff {
            prop_assert!(sol.objective >= cut && sol.objective <= pl.objective + 1e-8 * scale,
                "bound {} outside [{}, {}]", sol.objective, cut, pl.objective);
            prop_assert!(sol.prim_res.is_nan());
        } else {
            // At the latest the last full step reaches a cutoff below the optimum;
            // one at the optimum may be missed by rounding.
            prop_assert!(below < 1e-6, "not stopped by a cutoff {} below the optimum", below * scale);
            prop_assert_eq!(sol.status, Status::Optimal);
        }
    }
}
