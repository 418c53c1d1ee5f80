//! Branch-and-bound benchmarks on the planner's own problems (built by the `mpc`
//! crate, as `stepclimb plan --export-mps` writes them), sized for 2 cores:
//! * cold: setup (presolve, elimination, factorisation) and solve of the initial
//!   plan of Example 1 and of the experiment;
//! * warm: one closed-loop sample, re-planned from the previous sample's plan
//!   (shifted start, hot relaxation), as the receding horizon runs it;
//! * closed loop: every sample of the ideal closed loop in order, with one planner
//!   (the time per iteration divided by the sample count, printed once, is the mean
//!   per-sample time; the samples' median and worst are in
//!   `benches/peers/miqp_peers.py --warm`).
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

/// The whole closed loop: each iteration re-plans every sample of a recorded run,
/// in order, from a fresh planner (sample 0 cold, the rest warm).
fn whole_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("mpc_closed_loop");
    g.sample_size(10);
    for (name, params) in scenarios() {
        let run = closed_loop(&params, f64::INFINITY, 400, |_, _| {}).expect("closed loop runs");
        let est = params.scenario.estimate;
        let fresh = Planner::new(params.clone()).unwrap();
        eprintln!("mpc_closed_loop/{name}: {} samples per iteration", run.samples.len());
        g.bench_function(name, |b| {
            b.iter_batched(
                || fresh.clone(),
                |mut p| {
                    let mut sum = 0.0;
                    for s in &run.samples {
                        sum += p.plan(s.state, s.m, est, f64::INFINITY).unwrap().objective;
                    }
                    black_box(sum)
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, cold, warm, whole_loop);
criterion_main!(benches);
