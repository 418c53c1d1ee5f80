//! The solvers allocate nothing once they are set up: repeated solves, data
//! updates of the same pattern, warm starts and every branch-and-bound node run on
//! the memory sized at setup. A counting allocator checks it, per thread (the test
//! harness runs tests on several threads).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mpc::expm::{discretize, double_integrator};
use mpc::planner::CHECK_TOL;
use mpc::{regions_of, HeadState, Params, Planner};
use solver::miqp::{MiqpSettings, MiqpSolver};
use solver::qp::QpSolver;
use solver::{QpProblem, Settings, VarKind};
use stepclimb_tests::miqp_gen::random_miqp;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

fn relaxed(mut p: QpProblem) -> QpProblem {
    p.kinds.iter_mut().for_each(|k| *k = VarKind::Continuous);
    p
}

#[test]
fn qp_solves_and_data_updates_allocate_nothing() {
    for seed in 0..20u64 {
        let prob = relaxed(random_miqp(seed, 4, 6, 8));
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        s.solve();
        let p2: Vec<f64> = prob.p.val().iter().map(|v| 1.5 * v).collect();
        let a2: Vec<f64> = prob.a.val().iter().map(|v| 0.9 * v).collect();
        let q2: Vec<f64> = prob.q.iter().map(|v| v - 0.1).collect();
        let count = allocations(|| {
            s.solve();
            s.update_p_values(&p2).unwrap();
            s.update_a_values(&a2).unwrap();
            s.update_a_values_rescaling(prob.a.val()).unwrap();
            s.update_q(&q2).unwrap();
            s.update_bounds(None, None, Some(&prob.lb), Some(&prob.ub)).unwrap();
            s.rescale().unwrap();
            s.solve();
            s.reset_warm_start();
            s.solve();
        });
        assert_eq!(count, 0, "seed {seed}: {count} allocations");
    }
}

#[test]
fn branch_and_bound_allocates_nothing_after_setup() {
    for seed in 0..20u64 {
        let prob = random_miqp(seed, 4, 10, 8);
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        // The first solve may still size buffers (the node pool's working sets).
        s.solve();
        let q2: Vec<f64> = prob.q.iter().map(|v| v + 0.05).collect();
        // Inequality rows only: new coefficients in an equality row rebuild the
        // equality elimination, which allocates (documented on `update_a_values`).
        let rows = prob.a.symbolic().row_idx();
        let a2: Vec<f64> =
            prob.a.val().iter().zip(rows).map(|(v, &i)| if prob.l[i] == prob.u[i] { *v } else { 1.1 * v }).collect();
        let count = allocations(|| {
            s.solve();
            s.update_q(&q2).unwrap();
            s.update_a_values(&a2).unwrap();
            s.solve();
        });
        let nodes = s.solve().nodes;
        assert_eq!(count, 0, "seed {seed}: {count} allocations ({nodes} nodes)");
    }
}

/// The planner in receding horizon, as `stepclimb plan --closed-loop` runs it: after
/// the first samples (which may still size buffers) no `plan` call allocates, over
/// every phase of the climb (observation, execution, descent).
#[test]
fn the_planner_allocates_nothing_per_sample() {
    for params in [Params::experiment(), Params::example1()] {
        let mut planner = Planner::new(params.clone()).unwrap();
        let (ac, bc) = double_integrator();
        let (ad, bd) = discretize(4, 2, &ac, &bc, params.delta);
        let est = params.scenario.estimate;
        let mut s = params.scenario.start;
        let mut m = params.m_bar;
        let mut per_sample = Vec::with_capacity(200);
        for _ in 0..200 {
            if mpc::sim::landed(&params, &s) {
                break;
            }
            if regions_of(&params, &est, s.x, s.z, CHECK_TOL)[1] {
                m = m.saturating_sub(1);
            }
            let mut u = [0.0; 2];
            let count = allocations(|| {
                let plan = planner.plan(s, m, est, f64::INFINITY).unwrap();
                u = [plan.samples[0].ux, plan.samples[0].uz];
            });
            per_sample.push(count);
            let x = [s.x, s.z, s.vx, s.vz];
            let mut nx = [0.0; 4];
            for (i, v) in nx.iter_mut().enumerate() {
                *v = (0..4).map(|j| ad[i * 4 + j] * x[j]).sum::<f64>() + (0..2).map(|j| bd[i * 2 + j] * u[j]).sum::<f64>();
            }
            s = HeadState { x: nx[0], z: nx[1], vx: nx[2], vz: nx[3] };
        }
        assert!(mpc::sim::landed(&params, &s), "the closed loop did not land");
        let late: usize = per_sample[2..].iter().sum();
        assert_eq!(late, 0, "allocations per sample: {per_sample:?}");
    }
}

/// Algorithm 1 on the robot side (scan processing, the height EKF, the state machine
/// and the MIQP planner) allocates nothing per sample, from the first one. The
/// head follows each period's reference exactly and scans come from the
/// experiment's world, so the run passes through approach, observation, raising
/// and landing.
#[test]
fn the_climb_controller_allocates_nothing_per_sample() {
    use snake::climb::{Climb, HeadState, State};
    use snake::climb::mpc_planner::MpcPlanner;
    use snake::rng::Rng;
    use snake::sensors::{simulate_scan, LrfPose, Scan};
    use snake::sim::Scenario;

    let sc = Scenario::experiment();
    let planner = MpcPlanner::experiment().unwrap();
    let mut climb = Climb::new(sc.climb.clone(), planner, sc.x_head0).unwrap();
    let mut rng = Rng::new(7);
    let mut scan = Scan::with_capacity(sc.lrf.beams);
    let edge = sc.world.edge(0).unwrap();
    let (z_rear, h) = (edge.z_before, edge.z_after - edge.z_before);
    let delta = sc.climb.delta;
    let mut head = HeadState { x: sc.x_head0, z: 0.0, vx: 0.0, vz: 0.0 };
    let mut seen = Vec::with_capacity(8);
    let (mut counted, mut samples) = (0usize, 0usize);
    for k in 0..400 {
        let pose = LrfPose { x: head.x, z: z_rear + head.z + sc.robot.lrf_height, pitch: 0.0 };
        simulate_scan(&sc.world, pose, &sc.lrf, &mut rng, &mut scan);
        let mut decision = None;
        let a = allocations(|| decision = Some(climb.step(k as f64 * delta, &scan, head, 0.0).unwrap()));
        counted += a;
        samples += 1;
        let d = decision.unwrap();
        if !seen.contains(&d.state) {
            seen.push(d.state);
        }
        let r = d.reference(delta);
        head = HeadState { x: r.x, z: r.z, vx: r.vx, vz: r.vz };
        // Landing by contact: over the front plane and down on it.
        if head.x > edge.x && head.z <= h {
            head.z = h;
            head.vz = 0.0;
            climb.landed(head);
        }
        if climb.state() == State::BodyClimbing {
            break;
        }
    }
    for s in [State::Approaching, State::Observation, State::HeadRaising, State::BodyClimbing] {
        assert!(seen.contains(&s) || climb.state() == s, "the run never reached {s:?} (saw {seen:?})");
    }
    assert_eq!(counted, 0, "{counted} allocations in {samples} samples of Algorithm 1");
}
