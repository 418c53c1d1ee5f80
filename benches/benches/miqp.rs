//! Branch-and-bound benchmarks on the planner's own problems (built by the `mpc`
//! crate, as `stepclimb plan --export-mps` writes them), sized for 2 cores:
//! * cold: setup (presolve, elimination, factorisation) and solve of the initial
//!   plan of Example 1 and of the experiment;
//! * warm: one closed-loop sample, re-planned from the previous sample's plan
//!   (shifted start, hot relaxation), as the receding horizon runs it.
//!
//! One thread only: the solver does not split its tree (see `solver::miqp`). The peer
//! comparison (CPLEX, Gurobi, SCIP, DAQP) is `benches/peers/miqp_peers.py`.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use mpc::sim::closed_loop;
use mpc::{Formulation, Params, Planner};
use solver::miqp::{MiqpSettings, MiqpSolver, MiqpStatus};

fn scenarios() -> [(&'static str, Params); 2] {
    [("example1", Params::example1()), ("experiment", Params::experiment())]
}

fn cold(c: &mut Criterion) {
    let mut g = c.benchmark_group("miqp_cold");
    g.sample_size(10);
    for (name, params) in scenarios() {
        let form = Formulation::new(&params).expect("built-in parameters are valid");
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = MiqpSolver::new(&form.problem, MiqpSettings::default()).unwrap();
                assert_eq!(s.solve().status, MiqpStatus::Optimal);
                black_box(s.solution().objective)
            })
        });
    }
    g.finish();
}

/// Sample `k` of the closed loop, planned by a planner that has planned samples
/// 0..k (so it holds the previous plan and a hot relaxation).
fn warm(c: &mut Criterion) {
    let mut g = c.benchmark_group("mpc_sample_warm");
    g.sample_size(10);
    for (name, params) in scenarios() {
        let k = 1;
        let run = closed_loop(&params, f64::INFINITY, k + 1, |_, _| {}).expect("closed loop runs");
        let est = params.scenario.estimate;
        let mut planner = Planner::new(params.clone()).unwrap();
        for s in &run.samples[..k] {
            planner.plan(s.state, s.m, est, f64::INFINITY).unwrap();
        }
        let target = run.samples[k];
        g.bench_function(format!("{name}_k{k}"), |b| {
            b.iter_batched(
                || planner.clone(),
                |mut p| black_box(p.plan(target.state, target.m, est, f64::INFINITY).unwrap().objective),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, cold, warm);
criterion_main!(benches);
