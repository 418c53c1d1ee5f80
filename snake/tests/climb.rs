//! Closed-loop tests: the paper's experiment and randomised cases.

use proptest::prelude::*;
use snake::climb::{MpcPlanner, RulePlanner};
use snake::sim::{run, Log, Scenario, Summary};
use snake::world::World;

/// Checks every claim about one run; returns a message naming the first that fails.
fn check(sc: &Scenario, s: &Summary, log: &Log) -> Result<(), String> {
    if s.collisions != 0 {
        return Err(format!("{} collision sub-steps, deepest {} m", s.collisions, s.max_penetration_m));
    }
    if !s.success || s.body_up_s.is_none() {
        return Err(format!("no success: {}", s.end));
    }
    if s.passed_early {
        return Err("head left regions (i)/(ii) with observations still needed".into());
    }
    // Observation count: never below zero, only ever decreasing within a step, and zero
    // whenever the internal head is past region (ii)'s front edge before landing.
    for w in log.records.windows(2) {
        if w[1].m > w[0].m && w[1].state == 1 && w[1].estimate.is_some() {
            return Err(format!("m rose from {} to {} at t = {}", w[0].m, w[1].m, w[1].t));
        }
    }
    // Checked against the estimate each move was planned with (the sample before).
    for w in log.records.windows(2) {
        if let (Some(e), true) = (w[0].estimate, w[0].m > 0) {
            let x1 = e.x_s - e.x_err - sc.climb.x_m;
            if w[1].mode == 0 && w[1].head_int.x > x1 + sc.climb.region_tol + 1e-9 {
                return Err(format!("head at {} past {x1} with m = {} at t = {}", w[1].head_int.x, w[0].m, w[1].t));
            }
        }
    }
    // Assumption 3: the final estimate holds the true height within its bound.
    for ((h, z), e) in s.true_heights.iter().zip(&s.final_heights).zip(&s.final_z_err) {
        if (z - h).abs() > *e {
            return Err(format!("estimate {z} not within ±{e} of the true {h}"));
        }
    }
    if s.final_heights.len() != s.true_heights.len() {
        return Err(format!("{} estimates for {} steps", s.final_heights.len(), s.true_heights.len()));
    }
    Ok(())
}

#[test]
fn paper_experiment_with_the_miqp() {
    let sc = Scenario::experiment();
    let (s, log) = run(&sc, MpcPlanner::experiment().unwrap()).unwrap();
    check(&sc, &s, &log).unwrap();
    // The height estimate converged to within the paper's bound of 0.03 m.
    assert!((s.final_heights[0] - 0.1).abs() <= 0.03 && s.final_z_err[0] <= 0.03 + 1e-12, "{s:?}");
}

#[test]
fn paper_experiment_with_the_stand_in_planner_and_slippage() {
    let mut sc = Scenario::experiment();
    sc.slip = 3.75; // the paper's 3 m believed for 0.8 m travelled
    let (s, log) = run(&sc, RulePlanner::experiment()).unwrap();
    check(&sc, &s, &log).unwrap();
    assert!(s.odometry_m > 2.5 * s.true_travel_m, "odometry {} true {}", s.odometry_m, s.true_travel_m);
}

#[test]
fn staircase_of_three_steps() {
    let sc = Scenario::named("staircase").unwrap();
    let (s, log) = run(&sc, RulePlanner::experiment()).unwrap();
    check(&sc, &s, &log).unwrap();
    assert_eq!(s.final_heights.len(), 3);
}

#[test]
fn same_seed_same_run() {
    let sc = Scenario::experiment();
    let (a, la) = run(&sc, RulePlanner::experiment()).unwrap();
    let (b, lb) = run(&sc, RulePlanner::experiment()).unwrap();
    assert_eq!(la, lb);
    assert_eq!(a.body_up_s, b.body_up_s);
}

#[test]
fn bad_scenarios_are_refused() {
    let mut sc = Scenario::experiment();
    sc.slip = 0.5;
    assert!(run(&sc, RulePlanner::experiment()).is_err());
    let mut sc = Scenario::experiment();
    sc.world = World::single_step(0.8, 0.2).unwrap(); // h > l
    assert!(run(&sc, RulePlanner::experiment()).is_err());
    let mut sc = Scenario::experiment();
    sc.world = World::step_down(0.8, 0.1).unwrap();
    assert!(run(&sc, RulePlanner::experiment()).is_err());
    assert!(Scenario::named("nope").is_err());
}

#[test]
fn a_head_that_came_down_short_of_the_step_raises_again() {
    // Heavy slippage from close: odometry ran 3.8× ahead, the head descended at the
    // rear plane 1 cm before the face and used to stay there until the time limit.
    let sc = case(0.0472, 0.3, 1138793507066769486, 3.7675);
    let (s, log) = run(&sc, RulePlanner::experiment()).unwrap();
    check(&sc, &s, &log).unwrap();
    // It did come down short once: state 5 (landing) with the head on the rear plane.
    assert!(log.records.iter().any(|r| r.state == 5 && r.head_int.z < 0.005 && r.mode == 0), "no short landing in this case any more");
}

fn case(h: f64, d: f64, seed: u64, slip: f64) -> Scenario {
    let mut sc = Scenario::experiment();
    sc.world = World::single_step(d, h).unwrap();
    sc.seed = seed;
    sc.slip = slip;
    sc
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_step_within_assumption_1_is_climbed(
        h in 0.02f64..(0.9 * 0.176), d in 0.3f64..1.5, seed in any::<u64>(), slip in 1.0f64..4.0,
    ) {
        let sc = case(h, d, seed, slip);
        let (s, log) = run(&sc, RulePlanner::experiment()).unwrap();
        if let Err(e) = check(&sc, &s, &log) {
            return Err(TestCaseError::fail(format!("h {h} d {d} seed {seed} slip {slip}: {e}")));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_step_within_assumption_1_is_climbed_with_the_miqp(
        h in 0.02f64..(0.9 * 0.176), d in 0.3f64..1.5, seed in any::<u64>(), slip in 1.0f64..4.0,
    ) {
        let sc = case(h, d, seed, slip);
        let (s, log) = run(&sc, MpcPlanner::experiment().unwrap()).unwrap();
        if let Err(e) = check(&sc, &s, &log) {
            return Err(TestCaseError::fail(format!("h {h} d {d} seed {seed} slip {slip}: {e}")));
        }
    }
}
