//! Every problem of `../shared/data/{mpc_qpbenchmark,maros_meszaros}` against its
//! reference objective (|f − f_ref| ≤ 1e-6·max(1, |f_ref|), status optimal).
//!
//! Problems we cannot solve yet sit in [`KNOWN_FAILURES`] with their reason; the test
//! prints them as known failures. A problem that fails and is not listed fails the
//! test, and so does a listed problem that now passes (so the list stays true).

use std::path::{Path, PathBuf};

use solver::{mps, QpSolver, Settings, Status};

const REL_TOL: f64 = 1e-6;
/// Per-problem iteration limit (deterministic, unlike a time limit): the problems
/// need at most 9 277 (QFORPLAN; next QBORE3D, ~3 900).
const MAX_ITER: usize = 20_000;

/// (name, reason). Keep reasons concrete; remove an entry as soon as it passes.
/// Where these stop at the iteration limit moves with round-off (any change to the
/// order of floating-point operations), so the printed line gives the objective
/// reached, not the reason.
/// Empty since QFORPLAN was solved (it had stopped at the iteration limit near the
/// optimum: see the unclean rounds in the solver's `run_rounds`).
const KNOWN_FAILURES: &[(&str, &str)] = &[];

/// Problems whose reference status is not "optimal" for a convex solver: VALUES is
/// nonconvex (P has negative eigenvalues), and we must refuse it as such.
const EXPECT_NOT_CONVEX: &[&str] = &["VALUES"];

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data")
}

fn reference(set: &str) -> Vec<(String, f64)> {
    let path = data_dir().join(set).join("reference.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ci = header.iter().position(|h| *h == "name").unwrap();
    let co = header.iter().position(|h| *h == "optimal_objective").unwrap();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[ci].to_string(), f[co].parse().unwrap())
        })
        .collect()
}

enum Outcome {
    Pass,
    Fail(String),
}

fn solve_one(set: &str, name: &str, fref: f64) -> Outcome {
    let path = data_dir().join(set).join(format!("{name}.qps"));
    let model = match mps::read_file(&path) {
        Ok(m) => m,
        Err(e) => return Outcome::Fail(format!("read error: {e}")),
    };
    let settings = Settings::builder().max_iter(MAX_ITER).build().unwrap();
    let mut s = match QpSolver::new(&model.problem, settings) {
        Ok(s) => s,
        Err(solver::Error::NotConvex { .. }) if EXPECT_NOT_CONVEX.contains(&name) => return Outcome::Pass,
        Err(e) => return Outcome::Fail(format!("setup error: {e}")),
    };
    if EXPECT_NOT_CONVEX.contains(&name) {
        return Outcome::Fail("nonconvex P was not detected".into());
    }
    let sol = s.solve();
    let rel = (sol.objective - fref).abs() / fref.abs().max(1.0);
    if sol.status == Status::Optimal && rel <= REL_TOL {
        Outcome::Pass
    } else {
        Outcome::Fail(format!(
            "status {}, objective {:.10e} vs reference {:.10e} (rel {:.2e}), {} iterations, {:.2} s",
            sol.status, sol.objective, fref, rel, sol.iterations, sol.solve_time_s
        ))
    }
}

/// Solve the problems of `set` whose index is `part` mod `parts`.
fn check_set(set: &str, part: usize, parts: usize) {
    let mut unexpected = Vec::new();
    let mut stale = Vec::new();
    let (mut passed, mut total) = (0, 0);
    for (k, (name, fref)) in reference(set).into_iter().enumerate() {
        if k % parts != part {
            continue;
        }
        total += 1;
        let known = KNOWN_FAILURES.iter().find(|(n, _)| *n == name);
        match (solve_one(set, &name, fref), known) {
            (Outcome::Pass, None) => passed += 1,
            (Outcome::Pass, Some(_)) => stale.push(name),
            (Outcome::Fail(why), Some((_, reason))) => {
                println!("KNOWN FAILURE {set}/{name}: {} [{why}]", reason);
            }
            (Outcome::Fail(why), None) => unexpected.push(format!("{name}: {why}")),
        }
    }
    println!("{set} part {part}/{parts}: {passed}/{total} passed");
    assert!(unexpected.is_empty(), "unexpected failures in {set}:\n{}", unexpected.join("\n"));
    assert!(stale.is_empty(), "listed as known failures but now pass (remove them): {stale:?}");
}

#[test]
fn mpc_qpbenchmark_reference() {
    check_set("mpc_qpbenchmark", 0, 1);
}

#[test]
fn maros_meszaros_reference_even() {
    check_set("maros_meszaros", 0, 2);
}

#[test]
fn maros_meszaros_reference_odd() {
    check_set("maros_meszaros", 1, 2);
}
