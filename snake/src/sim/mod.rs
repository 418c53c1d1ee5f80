//! Closed-loop simulation: world + robot + sensors + Algorithm 1. Deterministic given
//! the scenario's seed.

use crate::climb::{Climb, ClimbParams, HeadPlanner, HeadState, PlanKind, State};
use crate::control::{track, yaw_reference, Gains};
use crate::estimation::Estimate;
use crate::model::{pitch_angles, Body, Mode, RobotParams};
use crate::rng::Rng;
use crate::sensors::{simulate_scan, Contacts, LrfParams, LrfPose, Odometry, Scan};
use crate::world::World;
use crate::SnakeError;

/// Everything that defines one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name for reports.
    pub name: String,
    /// The world.
    pub world: World,
    /// Head tip x at the start (the robot lies flat on the first plane), m.
    pub x_head0: f64,
    /// Robot.
    pub robot: RobotParams,
    /// Algorithm 1.
    pub climb: ClimbParams,
    /// LRF.
    pub lrf: LrfParams,
    /// Wheel slippage: odometry travel / true travel (≥ 1).
    pub slip: f64,
    /// Cantilever droop of the raised head (tilts the LRF, nose down negative), rad.
    pub droop: f64,
    /// Noise seed.
    pub seed: u64,
    /// Give up after this long, s.
    pub t_max: f64,
    /// Controller sub-steps per sample.
    pub substeps: usize,
    /// Tracking gains.
    pub gains: Gains,
}

impl Scenario {
    /// The paper's experiment: a 0.1 m step, the head 0.8 m in front of it.
    pub fn experiment() -> Self {
        Scenario::single_step("experiment", 0.1, 0.8)
    }

    /// One step of height `h`, its face `dist` ahead of the head.
    pub fn single_step(name: &str, h: f64, dist: f64) -> Self {
        Scenario {
            name: name.to_string(),
            // A bad height gives flat ground, which `validate` then reports as no step.
            world: World::single_step(dist, h).unwrap_or_else(|_| World::flat(0.0)),
            x_head0: 0.0,
            robot: RobotParams::paper(),
            climb: ClimbParams::experiment(),
            lrf: LrfParams::urg_04lx(),
            slip: 1.0,
            droop: -0.01,
            seed: 1,
            t_max: 400.0,
            substeps: 6,
            gains: Gains::default(),
        }
    }

    /// A built-in scenario by name.
    pub fn named(name: &str) -> Result<Scenario, SnakeError> {
        let mut s = match name {
            "experiment" => Scenario::experiment(),
            "low-step" => Scenario::single_step(name, 0.03, 0.6),
            "high-step" => Scenario::single_step(name, 0.15, 1.0),
            "far-step" => Scenario::single_step(name, 0.1, 1.5),
            "slippery" => {
                let mut s = Scenario::experiment();
                s.name = name.into();
                s.slip = 3.75;
                s
            }
            "staircase" => {
                let mut s = Scenario::single_step(name, 0.08, 0.8);
                s.world = World::staircase(0.8, 0.08, 2.2, 3)?;
                s.t_max = 900.0;
                s
            }
            _ => {
                return Err(SnakeError::InvalidScenario(format!(
                    "unknown scenario {name:?}; known: {}",
                    SCENARIOS.join(", ")
                )))
            }
        };
        s.name = name.to_string();
        Ok(s)
    }

    /// Checks the scenario.
    pub fn validate(&self) -> Result<(), SnakeError> {
        self.robot.validate()?;
        self.climb.validate()?;
        let bad = |m: String| Err(SnakeError::InvalidScenario(m));
        if !(self.slip.is_finite() && self.slip >= 1.0) {
            return bad(format!("slip must be ≥ 1, got {}", self.slip));
        }
        if !(self.t_max > 0.0) || self.substeps == 0 || !self.droop.is_finite() || !self.x_head0.is_finite() {
            return bad("t_max > 0, substeps ≥ 1, finite droop and start".into());
        }
        let l = self.robot.module_length();
        if self.world.edge_count() == 0 {
            return bad("the world has no step".into());
        }
        let mut prev: Option<f64> = None;
        for e in self.world.edges() {
            let dh = e.z_after - e.z_before;
            if dh <= 0.0 {
                return bad("steps down are not supported by the climb yet".into());
            }
            if dh >= l {
                return bad(format!("step of {dh} m breaks Assumption 1 (h < l = {l} m)"));
            }
            if let Some(p) = prev {
                // One corner at a time: the tail must be up before the head meets the next.
                if e.x - p < self.robot.body_length() + 0.6 {
                    return bad(format!("treads must be at least the body length + 0.6 m ({} m)", self.robot.body_length() + 0.6));
                }
            } else if e.x - self.x_head0 < 0.25 {
                return bad("the first step must be at least 0.25 m ahead of the head".into());
            }
            prev = Some(e.x);
        }
        Ok(())
    }
}

/// Names of the built-in scenarios.
pub const SCENARIOS: &[&str] = &["experiment", "low-step", "high-step", "far-step", "slippery", "staircase"];

/// One sample of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// s
    pub t: f64,
    /// Algorithm 1 state (1–5).
    pub state: u32,
    /// Mode σ of the true body.
    pub mode: u32,
    /// True head tip.
    pub head_true: [f64; 2],
    /// Internal head state.
    pub head_int: HeadState,
    /// Reference at the end of the period.
    pub reference: [f64; 2],
    /// Plan kind.
    pub plan: PlanKind,
    /// Planner solve time, s.
    pub solve_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// Observations still needed.
    pub m: u32,
    /// Estimate, if the step was found.
    pub estimate: Option<Estimate>,
    /// Step seen in this scan / both planes seen.
    pub found: bool,
    /// Both planes seen.
    pub both_planes: bool,
    /// Largest penetration of the body into the solid during the period, m.
    pub penetration: f64,
    /// Wheels in contact.
    pub wheels_down: usize,
    /// Head contact.
    pub head_contact: bool,
    /// Odometry's travel, m.
    pub odo_travel: f64,
    /// True travel of the head, m.
    pub true_travel: f64,
}

/// The log: records plus the joint angles (φ then ψ per sample, flat).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Log {
    /// Per-sample records.
    pub records: Vec<Record>,
    /// `2n − 1` angles per record: φ_1..φ_n, ψ_1..ψ_{n−1}, rad.
    pub angles: Vec<f64>,
    /// Modules.
    pub modules: usize,
}

impl Log {
    /// φ and ψ of record `i`.
    pub fn angles_of(&self, i: usize) -> (&[f64], &[f64]) {
        let s = 2 * self.modules - 1;
        let a = self.angles.get(i * s..(i + 1) * s).unwrap_or_default();
        a.split_at(self.modules.min(a.len()))
    }
}

/// Percentiles of the solve times, s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 90th.
    pub p90: f64,
    /// 99th.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Number of solves.
    pub count: usize,
}

impl Percentiles {
    /// From samples (sorted in place).
    pub fn of(v: &mut [f64]) -> Self {
        if v.is_empty() {
            return Percentiles::default();
        }
        v.sort_by(|a, b| a.total_cmp(b));
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        Percentiles { p50: q(0.5), p90: q(0.9), p99: q(0.99), max: v[v.len() - 1], count: v.len() }
    }
}

/// What a run achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Planner name.
    pub planner: String,
    /// Whole body on the last front plane, without collision.
    pub success: bool,
    /// Controller sub-steps with the body inside the solid.
    pub collisions: usize,
    /// Deepest penetration, m.
    pub max_penetration_m: f64,
    /// When the head landed on the (first) front plane, s.
    pub head_landed_s: Option<f64>,
    /// When the whole body was on the (last) front plane, s.
    pub body_up_s: Option<f64>,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Planner solve times.
    pub solve_time: Percentiles,
    /// True step heights.
    pub true_heights: Vec<f64>,
    /// Final height estimates (one per step climbed).
    pub final_heights: Vec<f64>,
    /// Height bounds used at the end of each observation phase.
    pub final_z_err: Vec<f64>,
    /// With observations still needed, the head passed (by more than the region
    /// tolerance) the front edge of region (ii) that its last plan was made with.
    pub passed_early: bool,
    /// Odometry's travel and the true travel at the end, m.
    pub odometry_m: f64,
    /// True travel, m.
    pub true_travel_m: f64,
    /// Slip used.
    pub slip: f64,
    /// Why the run ended.
    pub end: String,
    /// Samples on which the planner failed (the head held still).
    pub planner_failures: usize,
    /// The first planner error.
    pub first_planner_error: Option<String>,
}

/// Runs a scenario to the end with a planner.
pub fn run<P: HeadPlanner>(sc: &Scenario, planner: P) -> Result<(Summary, Log), SnakeError> {
    run_with(sc, planner, |_, _| {})
}

/// As [`run`], calling `progress(record, summary-so-far time)` after every sample.
pub fn run_with<P: HeadPlanner, F: FnMut(&Record, usize)>(
    sc: &Scenario,
    planner: P,
    mut progress: F,
) -> Result<(Summary, Log), SnakeError> {
    sc.validate()?;
    let wall = std::time::Instant::now();
    let p = &sc.robot;
    let n = p.modules;
    let l = p.module_length();
    let planner_name = planner.name().to_string();
    let mut rng = Rng::new(sc.seed);
    let mut climb = Climb::new(sc.climb.clone(), planner, sc.x_head0)?;
    let z0 = sc.world.height(sc.x_head0);
    let mut body = Body::flat(p, sc.x_head0, z0);
    let mut odo = Odometry { x: sc.x_head0, z: 0.0, travelled: 0.0 };
    let mut head_vel = [0.0f64; 2];
    let mut edge_k = 0usize;
    let mut z_base = z0;
    let mut joints = vec![[0.0f64; 2]; n + 1];
    let mut psi = vec![0.0f64; n - 1];
    let mut phi = vec![0.0f64; n];
    let mut scan = Scan::with_capacity(sc.lrf.beams);
    let mut contacts = Contacts::new(n);
    let delta = sc.climb.delta;
    let dt = delta / sc.substeps as f64;
    let samples = (sc.t_max / delta).ceil() as usize;
    let mut log = Log { records: Vec::with_capacity(samples.min(20_000)), angles: Vec::new(), modules: n };
    log.angles.reserve(samples.min(20_000) * (2 * n - 1));
    let mut solve_times = Vec::with_capacity(samples.min(20_000));
    let mut collisions = 0usize;
    let mut max_pen = 0.0f64;
    let mut head_landed_s = None;
    let mut body_up_s = None;
    let mut final_heights = Vec::new();
    let mut final_z_err = Vec::new();
    let mut passed_early = false;
    let mut observe_limit: Option<f64> = None;
    let mut gait_s = 0.0;
    let x_true0 = body.head(p)[0];
    let mut end = String::from("time limit");
    let mut t = 0.0;
    for k in 0..samples {
        t = k as f64 * delta;
        body.joints(p, &mut joints);
        let head = joints[0];
        contacts.read(&sc.world, p, &joints);
        let raised = matches!(body.mode, Mode::Raised) && body.a2 > 1e-6;
        let pitch = if raised { sc.droop } else { 0.0 };
        let pose = LrfPose { x: head[0] - p.lrf_height * pitch.sin(), z: head[1] + p.lrf_height * pitch.cos(), pitch };
        simulate_scan(&sc.world, pose, &sc.lrf, &mut rng, &mut scan);
        // Internal model: x from odometry, z from the pitch joints (exact).
        let z_int = if body.head_landed() { body.z_front - z_base } else { 2.0 * l * body.a2.sin() };
        let hs = HeadState { x: odo.x, z: z_int, vx: head_vel[0], vz: head_vel[1] };
        // Landing by contact (Assumption 7).
        if contacts.head && body.head_landed() && head_landed_s.is_none() {
            head_landed_s = Some(t);
        }
        if contacts.head && body.head_landed() {
            if let Some(e) = climb.estimator.estimate() {
                if matches!(climb.state(), State::Approaching | State::Landing | State::Observation | State::HeadRaising) {
                    final_heights.push(e.z_s);
                    final_z_err.push(e.z_err);
                }
            }
            climb.landed(hs);
        }
        pitch_angles(&joints, &mut psi);
        if climb.state() == State::BodyClimbing
            && contacts.wheels.iter().all(|&w| w)
            && psi.iter().all(|a| a.abs() < 0.5f64.to_radians())
        {
            climb.body_up();
            edge_k += 1;
            if edge_k >= sc.world.edge_count() {
                body_up_s = Some(t);
                end = "body up".into();
            } else {
                // Next step of the staircase: this plane is the rear plane now.
                z_base = body.z_front;
                body = Body::flat(p, head[0], z_base);
                climb.next_step(odo.x);
            }
        }
        // The head must not have passed the front edge of region (ii) that the last
        // plan was made against while observations were still needed. (Against this
        // sample's estimate it may have: a new estimate can move the edge behind a
        // head that obeyed the old one, and the plan then backs the head off.)
        if observe_limit.is_some_and(|x1| hs.x > x1 + sc.climb.region_tol) && !body.head_landed() {
            passed_early = true;
        }
        let d = climb.step(t, &scan, hs, 0.0)?;
        observe_limit = d.estimate.filter(|_| d.m > 0).map(|e| e.x_s - e.x_err - sc.climb.x_m);
        if !matches!(d.plan.kind, PlanKind::Simple | PlanKind::Hold) {
            solve_times.push(d.plan.solve_time_s);
        }
        // Track the reference over the period.
        let mut pen = 0.0f64;
        for s in 0..sc.substeps {
            let tau = s as f64 * dt;
            let r = d.reference(tau);
            let raised_now = !body.head_landed();
            let zh = if raised_now { 2.0 * l * body.a2.sin() } else { body.z_front - z_base };
            let cmd = track(p, sc.gains, raised_now, body.a2, [odo.x, zh], r);
            body.advance(p, cmd.v / sc.slip, cmd.pitch_rate, dt);
            odo.integrate(cmd.head_vx, zh, dt);
            gait_s += cmd.v * dt;
            head_vel = [cmd.head_vx, cmd.head_vz];
            // The head cannot go through a surface: contact stops it.
            if matches!(body.mode, Mode::Raised) {
                let h = body.head(p);
                let surf = sc.world.height(h[0]);
                if h[1] <= surf + 1e-9 {
                    if surf > body.z_rear + 1e-6 {
                        let e = sc.world.edge(edge_k).map_or(h[0], |e| e.x);
                        body.land(p, surf, e);
                        head_vel[1] = 0.0;
                    } else if body.a2 < 0.0 {
                        body.a2 = 0.0;
                        body.a3 = 0.0;
                    }
                }
            }
            body.joints(p, &mut joints);
            for w in joints.windows(2) {
                for q in 0..=8 {
                    let f = q as f64 / 8.0;
                    let (x, z) = (w[0][0] + f * (w[1][0] - w[0][0]), w[0][1] + f * (w[1][1] - w[0][1]));
                    pen = pen.max(sc.world.penetration(x, z));
                }
            }
            if pen > 0.0 {
                collisions += 1;
            }
        }
        max_pen = max_pen.max(pen);
        yaw_reference(p, gait_s, body.head_landed(), &mut phi);
        let rec = Record {
            t,
            state: d.state.number(),
            mode: body.mode.number(),
            head_true: head,
            head_int: hs,
            reference: {
                let r = d.reference(delta);
                [r.x, r.z]
            },
            plan: d.plan.kind,
            solve_time_s: d.plan.solve_time_s,
            nodes: d.plan.nodes,
            m: d.m,
            estimate: d.estimate,
            found: d.detection.step_found(),
            both_planes: d.detection.both_planes(),
            penetration: pen,
            wheels_down: contacts.wheels_down(),
            head_contact: contacts.head,
            odo_travel: odo.travelled,
            true_travel: head[0] - x_true0,
        };
        log.records.push(rec);
        log.angles.extend_from_slice(&phi);
        log.angles.extend_from_slice(&psi);
        progress(&rec, k);
        if body_up_s.is_some() {
            break;
        }
    }
    let true_heights = sc.world.edges().map(|e| e.z_after - e.z_before).collect();
    let summary = Summary {
        scenario: sc.name.clone(),
        seed: sc.seed,
        planner: planner_name,
        success: body_up_s.is_some() && collisions == 0,
        collisions,
        max_penetration_m: max_pen,
        head_landed_s,
        body_up_s,
        sim_time_s: t,
        wall_time_s: wall.elapsed().as_secs_f64(),
        solve_time: Percentiles::of(&mut solve_times),
        true_heights,
        final_heights,
        final_z_err,
        passed_early,
        odometry_m: odo.travelled,
        true_travel_m: body.head(p)[0] - x_true0,
        slip: sc.slip,
        end,
        planner_failures: climb.planner_failures,
        first_planner_error: climb.first_planner_error.clone(),
    };
    Ok((summary, log))
}
