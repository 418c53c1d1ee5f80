//! Algorithm 1: the semi-autonomous climb. The operator's desired forward speed is its
//! only input; each sample it takes a scan, runs Algorithm 2, plans the head with a
//! [`HeadPlanner`] once the step is found (the simple controller (26) before that and
//! after landing), and hands the tracking controller a reference for the next period.

pub mod mpc_planner;
pub mod rule;

use crate::estimation::{DetectorParams, Detection, Estimate, StepEstimator};
use crate::sensors::Scan;
use crate::SnakeError;

pub use mpc_planner::MpcPlanner;
pub use rule::RulePlanner;

/// Head state `[x, z, v_x, v_z]` in the internal frame (x from odometry, z above the
/// rear plane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadState {
    /// m
    pub x: f64,
    /// m
    pub z: f64,
    /// m/s
    pub vx: f64,
    /// m/s
    pub vz: f64,
}

/// Where a reference came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanKind {
    /// The simple controller (26).
    Simple,
    /// MIQP solved to optimality.
    Optimal,
    /// MIQP stopped at its budget with a feasible incumbent.
    Incumbent,
    /// The previous plan shifted by one sample.
    FallbackShifted,
    /// The rule-based planner ([`RulePlanner`]).
    Rule,
    /// The planner failed: stop where we are (always safe, the head stays in its region).
    Hold,
}

impl PlanKind {
    /// Name for logs.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanKind::Simple => "simple",
            PlanKind::Optimal => "optimal",
            PlanKind::Incumbent => "incumbent",
            PlanKind::FallbackShifted => "fallback_shifted",
            PlanKind::Rule => "rule",
            PlanKind::Hold => "hold",
        }
    }
}

/// The part of a plan the loop uses: the first input and the solve statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanInfo {
    /// Where it came from.
    pub kind: PlanKind,
    /// First input `u(k)`, m/s².
    pub ux: f64,
    /// First input `u(k)`, m/s².
    pub uz: f64,
    /// Head state of the plan after one sample, if the planner gives it.
    pub next: Option<HeadState>,
    /// Wall-clock solve time, s.
    pub solve_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// Objective value.
    pub objective: f64,
}

/// Something that plans the head once the step is found (the MPC, or a stand-in).
pub trait HeadPlanner {
    /// Plans from `state` with `m` observations still needed and the step estimate `est`,
    /// within `budget_s` seconds.
    fn plan(&mut self, state: HeadState, m: u32, est: &Estimate, budget_s: f64) -> Result<PlanInfo, SnakeError>;
    /// Name for logs.
    fn name(&self) -> &'static str;
}

impl<P: HeadPlanner + ?Sized> HeadPlanner for Box<P> {
    fn plan(&mut self, state: HeadState, m: u32, est: &Estimate, budget_s: f64) -> Result<PlanInfo, SnakeError> {
        (**self).plan(state, m, est, budget_s)
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}

/// Tries `primary`; if it fails, plans with `backup` for that sample (e.g. the MIQP
/// backed by the [`RulePlanner`], so a slow solve never stalls the robot).
pub struct Fallback<A, B> {
    /// Tried first.
    pub primary: A,
    /// Used when the primary fails.
    pub backup: B,
}

impl<A: HeadPlanner, B: HeadPlanner> HeadPlanner for Fallback<A, B> {
    fn plan(&mut self, state: HeadState, m: u32, est: &Estimate, budget_s: f64) -> Result<PlanInfo, SnakeError> {
        match self.primary.plan(state, m, est, budget_s) {
            Ok(p) => Ok(p),
            Err(_) => self.backup.plan(state, m, est, budget_s),
        }
    }
    fn name(&self) -> &'static str {
        self.primary.name()
    }
}

/// Parameters of Algorithm 1 (the planner's own live in the planner).
#[derive(Debug, Clone, PartialEq)]
pub struct ClimbParams {
    /// Sample period δ, s.
    pub delta: f64,
    /// Highest head position / module length `l`, m.
    pub l: f64,
    /// Observations needed, `m̄`.
    pub m_bar: u32,
    /// Margin `x_m`, m.
    pub x_m: f64,
    /// Operator's desired forward speed `v_x^d`, m/s.
    pub vx_des: f64,
    /// Gains `k_1`, `k_2` of (26).
    pub gains26: [f64; 2],
    /// Tolerance of every region test, m (NOTES: a head parked on a boundary is inside).
    pub region_tol: f64,
    /// Planner time budget per sample, s.
    pub budget_s: f64,
    /// Step detection.
    pub detector: DetectorParams,
}

impl ClimbParams {
    /// The paper's experiment: `m = 10`, `δ = 0.3 s`, `v_x^d = 0.04 m/s`, `x_m = 0.05 m`,
    /// `x̄_s^e = z̄_s^e = 0.03 m`, `l = 0.176 m`.
    pub fn experiment() -> Self {
        ClimbParams {
            delta: 0.3,
            l: 0.176,
            m_bar: 10,
            x_m: 0.05,
            vx_des: 0.04,
            gains26: [1.0, 0.5],
            region_tol: 0.005,
            budget_s: 0.25,
            detector: DetectorParams::experiment(),
        }
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), SnakeError> {
        for (n, v) in [("delta", self.delta), ("l", self.l), ("budget_s", self.budget_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SnakeError::InvalidParams(format!("{n} must be positive")));
            }
        }
        if !(self.vx_des.is_finite() && self.x_m.is_finite() && self.x_m >= 0.0 && self.region_tol >= 0.0) {
            return Err(SnakeError::InvalidParams("vx_des, x_m, region_tol must be finite, x_m ≥ 0".into()));
        }
        Ok(())
    }
}

/// The states of Fig. 5, plus what follows landing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// State 1 on the rear plane (before the step is found, or head low in region (i)).
    Landed,
    /// State 2.
    HeadRaising,
    /// State 3.
    Observation,
    /// State 4.
    Approaching,
    /// State 5.
    Landing,
    /// State 1 on the front plane: the body climbs behind the head.
    BodyClimbing,
    /// The whole body is on the front plane.
    Done,
}

impl State {
    /// The paper's state number (1–5).
    pub fn number(&self) -> u32 {
        match self {
            State::Landed | State::BodyClimbing | State::Done => 1,
            State::HeadRaising => 2,
            State::Observation => 3,
            State::Approaching => 4,
            State::Landing => 5,
        }
    }
}

/// What Algorithm 1 decided for the coming period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// State after this sample.
    pub state: State,
    /// Observations still needed.
    pub m: u32,
    /// The scan's detection.
    pub detection: Detection,
    /// The estimate handed to the planner.
    pub estimate: Option<Estimate>,
    /// The plan.
    pub plan: PlanInfo,
    /// Reference start state (the internal head state).
    pub start: HeadState,
}

impl Decision {
    /// The reference `τ` seconds into the period: the double integrator driven by `u(k)`.
    pub fn reference(&self, tau: f64) -> crate::control::Reference {
        let s = self.start;
        let (ux, uz) = (self.plan.ux, self.plan.uz);
        crate::control::Reference {
            x: s.x + s.vx * tau + 0.5 * ux * tau * tau,
            z: s.z + s.vz * tau + 0.5 * uz * tau * tau,
            vx: s.vx + ux * tau,
            vz: s.vz + uz * tau,
        }
    }
}

/// Algorithm 1 with its state.
pub struct Climb<P: HeadPlanner> {
    /// Parameters.
    pub params: ClimbParams,
    /// The planner.
    pub planner: P,
    /// Algorithm 2.
    pub estimator: StepEstimator,
    state: State,
    m: u32,
    t: f64,
    x_start: f64,
    t_start: f64,
    /// Samples on which the planner failed (the head held still instead).
    pub planner_failures: usize,
    /// The first planner error, for the summary.
    pub first_planner_error: Option<String>,
    /// Consecutive samples in region (ii) whose scan missed the front plane.
    blind_samples: u32,
}

/// Samples in region (ii) without seeing the front plane after which the height
/// estimate is distrusted: the viewing height it gives is too low (seen in a
/// property-test case: one mispaired observation put the estimate at 0.075 m for a
/// 0.139 m step, and the head waited below the edge forever).
const BLIND_SAMPLES: u32 = 5;

impl<P: HeadPlanner> Climb<P> {
    /// Starts Algorithm 1 with `m = m̄`, the head at internal x `x0`.
    pub fn new(params: ClimbParams, planner: P, x0: f64) -> Result<Self, SnakeError> {
        params.validate()?;
        let estimator = StepEstimator::new(params.detector, params.l);
        let m = params.m_bar;
        Ok(Climb { params, planner, estimator, state: State::Landed, m, t: 0.0, x_start: x0, t_start: 0.0, planner_failures: 0, first_planner_error: None, blind_samples: 0 })
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Observations still needed.
    pub fn m(&self) -> u32 {
        self.m
    }

    /// Starts over for the next step (staircase): the current front plane is the rear
    /// plane now.
    pub fn next_step(&mut self, x0: f64) {
        self.estimator.reset();
        self.blind_samples = 0;
        self.m = self.params.m_bar;
        self.state = State::Landed;
        self.x_start = x0;
        self.t_start = self.t;
    }

    /// The simple controller (26): `u_x = k_1 (v_x^d − v_x) + k_2 (x^d − x)`, `u_z = 0`.
    fn simple(&self, s: HeadState) -> PlanInfo {
        let [k1, k2] = self.params.gains26;
        let xd = self.x_start + self.params.vx_des * (self.t - self.t_start);
        PlanInfo {
            kind: PlanKind::Simple,
            ux: k1 * (self.params.vx_des - s.vx) + k2 * (xd - s.x),
            uz: 0.0,
            next: None,
            solve_time_s: 0.0,
            nodes: 0,
            objective: 0.0,
        }
    }

    /// The head landed on the front plane (contact); from now on the body climbs.
    pub fn landed(&mut self, head: HeadState) {
        if matches!(self.state, State::Approaching | State::Landing | State::Observation | State::HeadRaising) {
            self.state = State::BodyClimbing;
            self.x_start = head.x;
            self.t_start = self.t;
        }
    }

    /// The whole body is on the front plane.
    pub fn body_up(&mut self) {
        if self.state == State::BodyClimbing {
            self.state = State::Done;
        }
    }

    /// One sample of Algorithm 1 at time `t`: `scan` from the head, `head` the internal
    /// model's head state, `theta_model` its head pitch.
    pub fn step(&mut self, t: f64, scan: &Scan, head: HeadState, theta_model: f64) -> Result<Decision, SnakeError> {
        self.t = t;
        if matches!(self.state, State::BodyClimbing | State::Done) {
            // The step is behind the head: (26) only. Heads stays on the plane.
            let plan = self.simple(HeadState { vz: 0.0, ..head });
            return Ok(Decision {
                state: self.state,
                m: self.m,
                detection: Detection::default(),
                estimate: self.estimator.estimate(),
                plan,
                start: HeadState { vz: 0.0, ..head },
            });
        }
        let detection = self.estimator.process(scan, head.x, theta_model);
        let estimate = self.estimator.estimate();
        let Some(est) = estimate else {
            let plan = self.simple(head);
            return Ok(Decision { state: State::Landed, m: self.m, detection, estimate, plan, start: head });
        };
        let p = &self.params;
        let tol = p.region_tol;
        let mut est = est;
        let lowest_step = (est.z_s - est.z_err).max(self.estimator.params.min_step);
        if self.state == State::Landing && head.z < lowest_step - tol && head.vz.abs() < 1e-4 {
            // Settled below the lowest height the step can have, and not landed: the
            // head came down short of the step (odometry over-read the travel, as
            // with slippage). The step is ahead: place it so that the head stands at
            // region (i)'s front edge, and raise again.
            self.estimator.place_step(head.x + est.x_err + p.x_m, head.x);
            est = self.estimator.estimate().unwrap_or(est);
        }
        let x1 = est.x_s - est.x_err - p.x_m;
        let zv = p.l.min(est.z_s + est.z_err);
        let in_ii = head.x <= x1 + tol && head.z >= zv - tol;
        // Count an observation only when both planes were seen from region (ii); m ≥ 0.
        if detection.both_planes() && in_ii && self.m > 0 {
            self.m -= 1;
        }
        self.blind_samples = if in_ii && !detection.both_planes() && self.m > 0 { self.blind_samples + 1 } else { 0 };
        if self.blind_samples >= BLIND_SAMPLES {
            self.blind_samples = 0;
            self.estimator.distrust_height();
            // Only the height changes: the step's place, and so x1, stay.
            est = self.estimator.estimate().unwrap_or(est);
        }
        self.state = if head.x <= x1 + tol {
            if in_ii {
                State::Observation
            } else if head.z > tol || head.vz > 1e-4 {
                State::HeadRaising
            } else {
                State::Landed
            }
        } else if head.x >= est.x_s + est.x_err - tol && (head.vz < -1e-4 || head.z < est.z_s + est.z_err - tol) {
            State::Landing
        } else {
            State::Approaching
        };
        let plan = match self.planner.plan(head, self.m, &est, p.budget_s) {
            Ok(plan) => plan,
            Err(e) => {
                self.planner_failures += 1;
                if self.first_planner_error.is_none() {
                    self.first_planner_error = Some(e.to_string());
                }
                let d = p.delta;
                PlanInfo {
                    kind: PlanKind::Hold,
                    ux: -head.vx / d,
                    uz: -head.vz / d,
                    next: None,
                    solve_time_s: 0.0,
                    nodes: 0,
                    objective: f64::NAN,
                }
            }
        };
        Ok(Decision { state: self.state, m: self.m, detection, estimate, plan, start: head })
    }
}
