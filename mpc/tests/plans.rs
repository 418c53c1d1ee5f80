//! Plans from the solver: the paper's examples against CPLEX, random instances, and
//! the closed loop on the ideal double integrator.

mod common;

use common::{check_plan, in_regions};
use mpc::sim::{closed_loop, ClosedLoop};
use solver::miqp::StartOutcome;
use mpc::{simple_controller, HeadState, Params, PlanStatus, Planner, StepEstimate};
use proptest::prelude::*;

/// Objectives CPLEX 22.1 (1 thread, gaps 1e-6) reported on the exported initial
/// problems (benches/peers/mpc_cplex.py on `stepclimb plan --export-mps`).
const CPLEX_EXAMPLE1: f64 = 5.266025629722609;
const CPLEX_EXAMPLE1_TRANSITION: f64 = 5.3660256297226105;
const CPLEX_EXPERIMENT: f64 = 0.24879268762964524;

fn initial_plan(p: &Params, reference: f64) {
    let mut pl = Planner::new(p.clone()).unwrap();
    let sc = p.scenario;
    let plan = pl.plan(sc.start, p.m_bar, sc.estimate, f64::INFINITY).unwrap().clone();
    assert_eq!(plan.status, PlanStatus::Optimal);
    assert!((plan.objective - reference).abs() <= 1e-6 * reference.abs(), "{} vs CPLEX {reference}", plan.objective);
    check_plan(p, sc.start, &sc.estimate, &plan).unwrap();
    // It raises the head into region (ii) to observe (the r_kappa2 choice).
    assert!(plan.samples.iter().any(|s| s.regions[1]), "the plan never enters region (ii)");
}

#[test]
fn example1_matches_cplex() {
    initial_plan(&Params::example1(), CPLEX_EXAMPLE1);
}

#[test]
fn example1_transition_matches_cplex() {
    let mut p = Params::example1();
    p.transition = true;
    initial_plan(&p, CPLEX_EXAMPLE1_TRANSITION);
}

#[test]
fn experiment_matches_cplex() {
    initial_plan(&Params::experiment(), CPLEX_EXPERIMENT);
}

/// Example 1's first problem, solved cold: rounding the root finds nothing, the
/// root dive finds the first incumbent, and without the dive the answer is the same.
#[test]
fn the_root_dive_finds_example1s_first_incumbent() {
    use mpc::Formulation;
    use solver::miqp::{MiqpSettings, MiqpSolver, MiqpStatus};
    let p = Params::example1();
    let mut form = Formulation::new(&p).unwrap();
    form.update(p.scenario.start, p.m_bar, p.scenario.estimate).unwrap();
    for diving in [true, false] {
        let settings = MiqpSettings::builder().diving(diving).build().unwrap();
        let sol = MiqpSolver::new(&form.problem, settings).unwrap().solve().clone();
        assert_eq!(sol.status, MiqpStatus::Optimal);
        assert!((sol.objective - CPLEX_EXAMPLE1).abs() <= 1e-6 * CPLEX_EXAMPLE1, "{} vs CPLEX {CPLEX_EXAMPLE1}", sol.objective);
        assert_eq!(sol.stats.incumbents_rounding, 0);
        assert_eq!(sol.stats.incumbents_diving, usize::from(diving));
    }
}

#[test]
fn bad_budget_and_inputs_are_errors() {
    let p = Params::example1();
    let mut pl = Planner::new(p.clone()).unwrap();
    let sc = p.scenario;
    assert!(pl.plan(sc.start, 3, sc.estimate, 0.0).is_err());
    assert!(pl.plan(sc.start, 3, sc.estimate, f64::NAN).is_err());
    assert!(pl.plan(HeadState { vx: f64::INFINITY, ..sc.start }, 3, sc.estimate, 1.0).is_err());
    assert!(pl.plan(sc.start, 3, StepEstimate { z_s: 0.5, ..sc.estimate }, 1.0).is_err());
}

#[test]
fn simple_controller_is_eq_26() {
    let p = Params::example1();
    let s = HeadState { x: 0.1, z: 0.0, vx: 0.05, vz: 0.0 };
    let (ux, uz) = simple_controller(&p, s, 1.0, 0.0);
    let want = p.gains[0] * (p.vx_des - s.vx) + p.gains[1] * (0.0 + p.vx_des - s.x);
    assert!((ux - want.clamp(-p.a_max[0], p.a_max[0])).abs() < 1e-15);
    assert_eq!(uz, 0.0);
    let (ux, _) = simple_controller(&p, HeadState { x: -5.0, ..s }, 0.0, 0.0);
    assert_eq!(ux, p.a_max[0]);
}

/// A small random scenario: the head at rest in region (i) on the rear plane.
fn scenario() -> impl Strategy<Value = Params> {
    (
        (0.5f64..1.5, 0.04f64..0.2, 0.0f64..0.04, 0.0f64..0.04), // x̃, h (< l), x̄, z̄
        (0.1f64..0.3, 0.02f64..0.1),                            // start distance, x_m
        (0.05f64..0.3, 0.05f64..0.3, 0.05f64..0.3, 0.05f64..0.3), // v̄x, v̄z, āx, āz
        (0.02f64..0.3, 2usize..7, 0u32..5, any::<bool>()),      // v_x^d, N, m̄, transition
    )
        .prop_map(|((xs, h, xe, ze), (dist, xm), (vx, vz, ax, az), (vd, n, m, tr))| {
            let mut p = Params::example1();
            p.l = 0.25;
            p.scenario.step_x = xs;
            p.scenario.step_h = h;
            p.scenario.estimate = StepEstimate { x_s: xs, z_s: h, x_err: xe, z_err: ze };
            p.x_m = xm;
            p.scenario.start = HeadState { x: xs - xe - xm - dist, z: 0.0, vx: 0.0, vz: 0.0 };
            p.v_max = [vx, vz];
            p.a_max = [ax, az];
            p.vx_des = vd;
            p.horizon = n;
            p.m_bar = m;
            p.transition = tr;
            p
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Every plan handed out obeys the dynamics, the bounds, the regions, the edge
    /// band and (if on) the transition constraints.
    #[test]
    fn random_plans_keep_every_constraint(p in scenario()) {
        let mut pl = Planner::new(p.clone()).unwrap();
        let sc = p.scenario;
        // At rest in region (i), staying put is feasible, so a plan must come back.
        let plan = pl.plan(sc.start, p.m_bar, sc.estimate, 5.0).unwrap().clone();
        prop_assert!(check_plan(&p, sc.start, &sc.estimate, &plan).is_ok(), "{:?}", check_plan(&p, sc.start, &sc.estimate, &plan));
    }
}

/// Closed-loop properties: no passing of the margin line before m̄ observations, a
/// real landing, every executed sample in a region. Returns the run.
fn closed_loop_properties(p: &Params, budget: f64, max_samples: usize) -> ClosedLoop {
    let e = p.scenario.estimate;
    let a1 = e.x_s - e.x_err - p.x_m;
    let run = closed_loop(p, budget, max_samples, |_, _| {}).unwrap();
    assert!(run.landed, "did not land in {max_samples} samples; final {:?}", run.final_state);
    let fin = run.final_state;
    assert!(fin.x >= e.x_s + e.x_err - 1e-6 && fin.z <= p.scenario.step_h + mpc::sim::LAND_TOL);
    for s in &run.samples {
        if s.state.x > a1 + 1e-6 {
            assert!(s.observations >= p.m_bar, "passed x = {a1} at k = {} after {} of {} observations", s.k, s.observations, p.m_bar);
        }
        if p.prediction_period() == p.delta {
            let r = in_regions(p, &e, s.state.x, s.state.z);
            assert!(r.iter().any(|&v| v), "executed sample {} ({}, {}) in no region", s.k, s.state.x, s.state.z);
        }
    }
    run
}

fn statuses(run: &ClosedLoop) -> Vec<PlanStatus> {
    run.samples.iter().map(|s| s.status).collect()
}

/// Every sample after the first is offered the previous plan's binaries; on the
/// ideal double integrator they stay feasible nearly always (the solver re-optimises
/// the continuous part). Replaying the shifted inputs instead gave a start on only
/// 10 of Example 1's 32 samples and 19 of the experiment's 75.
fn assert_warm_starts_used(run: &ClosedLoop, at_least: f64) {
    let later = &run.samples[1..];
    assert_eq!(run.samples[0].start, StartOutcome::NotGiven);
    let used = later.iter().filter(|s| s.start == StartOutcome::Used).count();
    assert!(
        used as f64 >= at_least * later.len() as f64,
        "the warm start was used on {used} of {} samples",
        later.len()
    );
}

#[test]
fn small_closed_loop_lands_after_observing() {
    let mut p = Params::example1();
    p.horizon = 8;
    p.m_bar = 3;
    p.delta = 0.3;
    p.scenario.start.x = 0.6;
    let run = closed_loop_properties(&p, f64::INFINITY, 200);
    assert!(statuses(&run).iter().all(|s| *s == PlanStatus::Optimal));
}

/// Example 1 in closed loop: every sample proven optimal, warm-started.
#[test]
fn example1_closed_loop_all_optimal() {
    let run = closed_loop_properties(&Params::example1(), f64::INFINITY, 400);
    assert!(statuses(&run).iter().all(|s| *s == PlanStatus::Optimal));
    assert_warm_starts_used(&run, 0.95);
}

#[test]
fn experiment_closed_loop_lands() {
    let run = closed_loop_properties(&Params::experiment(), f64::INFINITY, 400);
    assert!(statuses(&run).iter().all(|s| *s == PlanStatus::Optimal));
    assert_warm_starts_used(&run, 0.95);
}

/// With δ_c = 4δ the state the robot reaches after one sample lies inside the first
/// prediction period. A head in region (ii), 1 mm behind its front edge and moving
/// at 1 cm/s with observations to make, must still be behind that edge then: the
/// ends of the period alone (x(0), x(δ_c)) would let it coast 1.3 mm past.
#[test]
fn the_state_after_one_sample_stays_behind_the_edge_while_observing() {
    let p = Params::experiment();
    assert!(p.prediction_period() > p.delta);
    let est = p.scenario.estimate;
    let edge = est.x_s - est.x_err - p.x_m;
    let view = p.l.min(est.z_s + est.z_err);
    let s0 = HeadState { x: edge - 0.001, z: view + 0.01, vx: 0.01, vz: 0.0 };
    let mut pl = Planner::new(p.clone()).unwrap();
    let plan = pl.plan(s0, 2, est, f64::INFINITY).unwrap().clone();
    assert_eq!(plan.status, PlanStatus::Optimal, "{:?} after {} nodes", plan.solver_status, plan.nodes);
    check_plan(&p, s0, &est, &plan).unwrap();
    let ux = plan.samples[0].ux;
    let x_after = s0.x + s0.vx * p.delta + ux * p.delta * p.delta / 2.0;
    assert!(x_after <= edge + 1e-6, "after one sample the head is at {x_after}, past the edge {edge}");
    let slack = pl.last_vector()[pl.formulation().layout.exec_slack().unwrap()];
    assert!(slack.abs() <= 1e-6, "slack {slack} where none is needed");

    // Already 3 mm past (a new estimate moved the edge): the slack is what the
    // fastest allowed braking leaves, and the plan uses that braking.
    let s1 = HeadState { x: edge + 0.003, vx: 0.01, ..s0 };
    let plan = pl.plan(s1, 2, est, f64::INFINITY).unwrap().clone();
    let ux_min = (-p.v_max[0] - s1.vx) / p.prediction_period();
    assert!((plan.samples[0].ux - ux_min).abs() <= 1e-6, "ux {} vs the hardest braking {ux_min}", plan.samples[0].ux);
    let slack = pl.last_vector()[pl.formulation().layout.exec_slack().unwrap()];
    let x_after = s1.x + s1.vx * p.delta + ux_min * p.delta * p.delta / 2.0;
    assert!((slack - (x_after - edge)).abs() <= 1e-6, "slack {slack}, overshoot {}", x_after - edge);
}
