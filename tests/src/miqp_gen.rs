//! Random small MIQPs for checking branch and bound against enumeration.
//!
//! The generator mixes what the planner's problems have: binaries that switch rows
//! on and off through big-M coefficients (with loose M's for presolve to tighten),
//! a cardinality row on the binaries, binaries with no cost (a semidefinite P), and
//! continuous variables with a convex cost.

use crate::planted::Rng;
use solver::problem::csc_from_triplets;
use solver::qp::QpSolver;
use solver::{QpProblem, Settings, Status, VarKind};

/// A random MIQP: `nc` continuous columns first, then `nb` binaries.
pub fn random_miqp(seed: u64, nc: usize, nb: usize, rows: usize) -> QpProblem {
    let mut r = Rng::new(seed);
    let n = nc + nb;
    // P = BᵀB over the continuous part plus (sometimes) a small cost on binaries.
    let mut p = vec![0.0; n * n];
    let rank = 1 + r.below(nc.max(1));
    for _ in 0..rank {
        let b: Vec<f64> = (0..nc).map(|_| r.range(-1.0, 1.0)).collect();
        for i in 0..nc {
            for j in 0..nc {
                p[i * n + j] += b[i] * b[j];
            }
        }
    }
    for i in 0..nc {
        p[i * n + i] += 0.1;
    }
    for k in 0..nb {
        if r.unif() < 0.3 {
            p[(nc + k) * n + nc + k] += r.range(0.0, 0.5);
        }
    }
    let mut pt = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if p[i * n + j] != 0.0 {
                pt.push((i, j, p[i * n + j]));
            }
        }
    }
    let q: Vec<f64> = (0..n).map(|_| r.range(-2.0, 2.0)).collect();
    let mut at = Vec::new();
    let (mut l, mut u) = (Vec::new(), Vec::new());
    for i in 0..rows {
        // a row over a few continuous columns, switched by one binary with a big M.
        for j in 0..nc {
            if r.unif() < 0.6 {
                at.push((i, j, r.range(-1.0, 1.0)));
            }
        }
        if nb > 0 {
            let k = nc + r.below(nb);
            let big_m = r.range(5.0, 50.0);
            if r.unif() < 0.5 {
                at.push((i, k, -big_m));
                l.push(f64::NEG_INFINITY);
                u.push(r.range(-1.5, 0.5));
            } else {
                at.push((i, k, big_m));
                l.push(r.range(-0.5, 1.5));
                u.push(f64::INFINITY);
            }
        } else {
            l.push(f64::NEG_INFINITY);
            u.push(r.range(0.0, 1.0));
        }
    }
    // Cardinality: at most (or at least) some of the binaries.
    if nb > 1 {
        let i = rows;
        for k in 0..nb {
            at.push((i, nc + k, 1.0));
        }
        let c = r.below(nb) as f64;
        if r.unif() < 0.5 {
            l.push(f64::NEG_INFINITY);
            u.push(c.max(1.0));
        } else {
            l.push(c);
            u.push(f64::INFINITY);
        }
    }
    // Equality rows, as the planner's dynamics are: over continuous columns (these
    // get eliminated) with a right-hand side some point of the box meets, and now
    // and then "exactly one of these binaries" (an equality over integers only,
    // which stays a row).
    let neq = r.below(3).min(nc.saturating_sub(1));
    for _ in 0..neq {
        let i = l.len();
        let mut rhs = 0.0;
        for j in 0..nc {
            if r.unif() < 0.7 {
                let a = r.range(-1.0, 1.0);
                at.push((i, j, a));
                rhs += a * r.range(-2.0, 2.0);
            }
        }
        l.push(rhs);
        u.push(rhs);
    }
    if nb >= 2 && r.unif() < 0.3 {
        let i = l.len();
        at.push((i, nc, 1.0));
        at.push((i, nc + 1, 1.0));
        l.push(1.0);
        u.push(1.0);
    }
    let m = l.len();
    let mut lb = vec![-3.0; n];
    let mut ub = vec![3.0; n];
    for k in 0..nb {
        lb[nc + k] = 0.0;
        ub[nc + k] = 1.0;
    }
    let mut kinds = vec![VarKind::Continuous; n];
    for k in 0..nb {
        kinds[nc + k] = VarKind::Integer;
    }
    QpProblem {
        p: csc_from_triplets(n, n, &pt).expect("valid"),
        q,
        c0: r.range(-1.0, 1.0),
        a: csc_from_triplets(m, n, &at).expect("valid"),
        l,
        u,
        lb,
        ub,
        kinds,
    }
}

/// The optimum by enumeration: every assignment of the integer columns (each
/// within its bounds, so binaries give 2^nb cases) fixed, and its QP solved.
/// None when no assignment is feasible. Panics (test helper) if a QP fails.
pub fn enumerate(problem: &QpProblem) -> Option<(f64, Vec<f64>)> {
    let ints: Vec<usize> = (0..problem.n()).filter(|&j| problem.kinds[j] == VarKind::Integer).collect();
    let mut relax = problem.clone();
    relax.kinds = vec![VarKind::Continuous; problem.n()];
    // Fixed columns without cost make P singular for no reason: give each integer a
    // unit diagonal, and take its (constant, since the column is fixed) value ½v²
    // back out of c0 below.
    let n = problem.n();
    let mut pt = Vec::new();
    let (cp, ri, pv) = (problem.p.symbolic().col_ptr(), problem.p.symbolic().row_idx(), problem.p.val());
    for j in 0..n {
        for k in cp[j]..cp[j + 1] {
            pt.push((ri[k], j, pv[k]));
        }
    }
    for &j in &ints {
        pt.push((j, j, 1.0));
    }
    relax.p = csc_from_triplets(n, n, &pt).expect("valid");
    let mut best: Option<(f64, Vec<f64>)> = None;
    let ranges: Vec<(i64, i64)> =
        ints.iter().map(|&j| (problem.lb[j].ceil() as i64, problem.ub[j].floor() as i64)).collect();
    let mut value: Vec<i64> = ranges.iter().map(|r| r.0).collect();
    if ranges.iter().any(|r| r.0 > r.1) {
        return None;
    }
    loop {
        relax.c0 = problem.c0;
        for (t, &j) in ints.iter().enumerate() {
            relax.lb[j] = value[t] as f64;
            relax.ub[j] = value[t] as f64;
            relax.c0 -= 0.5 * (value[t] * value[t]) as f64;
        }
        let mut s = QpSolver::new(&relax, Settings::default()).expect("valid relaxation");
        let sol = s.solve();
        match sol.status {
            Status::Optimal => {
                if best.as_ref().is_none_or(|b| sol.objective < b.0) {
                    best = Some((sol.objective, sol.x.clone()));
                }
            }
            Status::PrimalInfeasible => {}
            // The dual active-set method can end without a verdict on degenerate
            // infeasible QPs (a dependent row and bounds exchanged with zero steps).
            // Decide feasibility independently, by the always-feasible penalty QP.
            other => {
                if is_feasible_by_penalty(&relax) {
                    panic!("enumeration QP ended {other} on a feasible problem");
                }
            }
        }
        // Next assignment (odometer).
        let mut t = 0;
        loop {
            if t == ints.len() {
                return best;
            }
            if value[t] < ranges[t].1 {
                value[t] += 1;
                break;
            }
            value[t] = ranges[t].0;
            t += 1;
        }
    }
}

/// Feasibility by `min ½‖s‖² + ½·1e-8‖x‖²  s.t.  l ≤ Ax + s ≤ u, lb ≤ x ≤ ub`, which is
/// always feasible and strictly convex: feasible when the optimal slack is tiny.
pub fn is_feasible_by_penalty(problem: &QpProblem) -> bool {
    let (n, m) = (problem.n(), problem.m());
    let mut pt: Vec<(usize, usize, f64)> = (0..n).map(|j| (j, j, 1e-8)).collect();
    pt.extend((0..m).map(|i| (n + i, n + i, 1.0)));
    let mut at = Vec::new();
    let (cp, ri, av) = (problem.a.symbolic().col_ptr(), problem.a.symbolic().row_idx(), problem.a.val());
    for j in 0..n {
        for k in cp[j]..cp[j + 1] {
            at.push((ri[k], j, av[k]));
        }
    }
    at.extend((0..m).map(|i| (i, n + i, 1.0)));
    let mut lb = problem.lb.clone();
    let mut ub = problem.ub.clone();
    lb.extend(std::iter::repeat_n(f64::NEG_INFINITY, m));
    ub.extend(std::iter::repeat_n(f64::INFINITY, m));
    let pen = QpProblem::new(
        csc_from_triplets(n + m, n + m, &pt).expect("valid"),
        vec![0.0; n + m],
        0.0,
        csc_from_triplets(m, n + m, &at).expect("valid"),
        problem.l.clone(),
        problem.u.clone(),
        lb,
        ub,
    )
    .expect("valid penalty problem");
    // The tiny weight on x makes the proximal rounds slow: give them room.
    let settings = Settings::builder().max_iter(2_000_000).max_prox_iter(1_000_000).build().expect("valid");
    let mut s = QpSolver::new(&pen, settings).expect("valid");
    let sol = s.solve();
    assert_eq!(sol.status, Status::Optimal, "the penalty QP is feasible and strictly convex");
    sol.x[n..].iter().all(|v| v.abs() <= 1e-6)
}
