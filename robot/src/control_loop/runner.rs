//! The loop: Algorithm 1 at period δ on a CAN bus and an LRF.
//!
//! One sample, at the start of period k:
//! 1. take the telemetry of SYNC(k−1) (collected while waiting) and check it: servo
//!    errors, module faults, the watchdog's timeouts, joint tracking;
//! 2. read the newest LRF scan (none for `lrf_timeout`, or only garbage: stop);
//! 3. run Algorithm 1 (estimator, state machine, planner) and the tracking controller
//!    on the internal model, giving the goal set for the end of this period;
//! 4. check it against the joint and velocity limits, send the five GOAL frames and
//!    SYNC(k) — the modules apply it at once and answer with telemetry k;
//! 5. record the work time against the deadline, append the log line;
//! 6. until the next period: receive frames (telemetry, heartbeats, faults) and send
//!    the PC heartbeat.
//!
//! Any fault ends the run with a typed [`StopReason`] after the safe state was
//! broadcast ([`bus_io::safe_stop`]).
//!
//! Allocation: buffers (scans, telemetry, timing samples, log line) are set up before
//! the first sample. Algorithm 1 itself (the snake crate's estimator, state machine
//! and MIQP planner) allocates nothing per sample (`tests/tests/no_allocation.rs`);
//! a planner error allocates its message.

use std::io::Write;
use std::time::{Duration, Instant};

use snake::climb::{Climb, ClimbParams, HeadPlanner, HeadState, PlanInfo, PlanKind, State};
use snake::control::Gains;
use snake::estimation::Estimate;
use snake::model::RobotParams;
use snake::SnakeError;

use crate::can::{CanBus, CanError, CanFrame};
use crate::lrf::Scan as LrfScan;
use crate::module_protocol::{
    FaultCode, GoalEncoder, HardwareError, Heartbeat, JointGoals, JointId, Message, NodeMode, ProtocolVersion, Progress,
    Seq, ServoComm, ServoHealth, Sync, Telemetry, TelemetryAssembler, TelemetryError, Watchdog, WatchdogConfig,
    HEARTBEAT_PERIOD, JOINT_COUNT,
};

use super::bus_io::{self, is_fatal, send, SEND_TIMEOUT};
use super::config::LoopConfig;
use super::joints::{from_wire, head_height, PITCH};
use super::log::SampleLog;
use super::lrf_source::{to_snake_scan, RangeFinder};
use super::model::CommandModel;
use super::stop::{Ending, FrameProblem, SafeStop, StopReason};
use super::timing::{TimingStats, TimingSummary};

/// What Algorithm 1 runs with.
#[derive(Debug, Clone, PartialEq)]
pub struct ClimbSetup {
    /// Robot geometry and limits (8 modules).
    pub robot: RobotParams,
    /// Algorithm 1 (its `delta` must equal the loop's `delta_s`).
    pub climb: ClimbParams,
    /// Tracking gains.
    pub gains: Gains,
    /// Controller sub-steps per sample.
    pub substeps: usize,
}

impl ClimbSetup {
    /// The paper's experiment.
    pub fn experiment() -> Self {
        ClimbSetup { robot: RobotParams::paper(), climb: ClimbParams::experiment(), gains: Gains::default(), substeps: 6 }
    }
}

/// Counts of things that went wrong without stopping the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Frames that did not decode.
    pub undecodable_frames: u64,
    /// Telemetry frames stale, out of order or duplicated.
    pub rejected_frames: u64,
    /// Samples whose telemetry was incomplete at the next period.
    pub incomplete_samples: u64,
    /// Non-fatal CAN errors (error frames, overruns, warnings).
    pub bus_errors: u64,
    /// LRF scans received.
    pub scans: u64,
    /// Samples on which the planner failed (the head was held).
    pub planner_failures: u64,
}

/// The result of a run.
#[derive(Debug)]
pub struct RunReport {
    /// How it ended.
    pub ending: Ending,
    /// The safe state sent at the end (`None` if start-up never reached the modules).
    pub safe_stop: Option<SafeStop>,
    /// Samples run.
    pub samples: u64,
    /// Per-sample work time statistics.
    pub timing: TimingSummary,
    /// Non-fatal problems.
    pub counters: Counters,
    /// Algorithm 1's state at the end.
    pub state: State,
}

/// Records the planner's last error so a run of failures can be reported.
struct Recording<P> {
    inner: P,
    last_error: Option<String>,
}

impl<P: HeadPlanner> HeadPlanner for Recording<P> {
    fn plan(&mut self, state: HeadState, m: u32, est: &Estimate, budget_s: f64) -> Result<PlanInfo, SnakeError> {
        let r = self.inner.plan(state, m, est, budget_s);
        if let Err(e) = &r {
            self.last_error = Some(e.to_string());
        }
        r
    }
    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

struct Loop<'a, B: ?Sized, L: ?Sized, W: Write> {
    cfg: &'a LoopConfig,
    bus: &'a mut B,
    lrf: &'a mut L,
    log: &'a mut SampleLog<W>,
    epoch: Instant,
    watchdog: Watchdog,
    assembler: TelemetryAssembler,
    encoder: GoalEncoder,
    model: CommandModel,
    timing: TimingStats,
    counters: Counters,
    last_problem: Option<FrameProblem>,
    lrf_scan: LrfScan,
    snake_scan: snake::sensors::Scan,
    last_scan_at: Instant,
    garbage_base: u64,
    next_heartbeat: Instant,
    hb_counter: u8,
    /// Goal sets by sequence number of the last two samples (for tracking checks).
    sent: [Option<(Seq, [f64; JOINT_COUNT])>; 2],
    consecutive_planner_failures: u32,
    /// This sample's plan: where it came from and its solve time (for the log).
    plan_kind: PlanKind,
    plan_solve_s: f64,
    delta: f64,
}

/// A head in contact this high above the rear plane (m) touches the step, not the
/// ground (Assumption 7's landing).
const LANDED_HEAD_HEIGHT: f64 = 0.01;

/// Frames one drain handles at most: a sample's telemetry and heartbeats are about
/// 30; the rest waits for the next receive.
const MAX_DRAIN_FRAMES: usize = 1024;

/// Share of the sample deadline the planner may use (measured: at 0.25 s of a
/// 0.27 s deadline the MIQP overran it once in 189 samples).
const PLANNER_SHARE_OF_DEADLINE: f64 = 0.6;

/// Runs the climb: start-up, samples until done, the sample limit, or a fault; then
/// the safe state. Never panics on anything the bus or the LRF deliver.
pub fn run<B, L, P, W>(
    cfg: &LoopConfig,
    setup: &ClimbSetup,
    bus: &mut B,
    lrf: &mut L,
    planner: P,
    log: &mut SampleLog<W>,
) -> RunReport
where
    B: CanBus + ?Sized,
    L: RangeFinder + ?Sized,
    P: HeadPlanner,
    W: Write,
{
    let early = |reason: StopReason, safe_stop: Option<SafeStop>| RunReport {
        ending: Ending::Stopped(reason),
        safe_stop,
        samples: 0,
        timing: TimingSummary::default(),
        counters: Counters::default(),
        state: State::Landed,
    };
    let limits = match cfg.validate() {
        Ok(l) => l,
        Err(e) => return early(StopReason::Startup(e.to_string()), None),
    };
    if (setup.climb.delta - cfg.delta_s).abs() > 1e-9 {
        let msg = format!("climb delta {} s differs from the loop's delta_s {} s", setup.climb.delta, cfg.delta_s);
        return early(StopReason::Startup(msg), None);
    }
    let Some(model) = CommandModel::new(setup.robot.clone(), setup.gains, setup.substeps, 0.0) else {
        return early(StopReason::Startup("the wire protocol needs an 8-module robot".into()), None);
    };
    // The planner's budget must leave the rest of the sample room inside the
    // deadline (wall time of the loop): at most 60 % of it.
    let mut climb_params = setup.climb.clone();
    let deadline_s = cfg.period().as_secs_f64() * cfg.deadline_fraction;
    climb_params.budget_s = climb_params.budget_s.min(PLANNER_SHARE_OF_DEADLINE * deadline_s);
    let mut climb = match Climb::new(climb_params, Recording { inner: planner, last_error: None }, 0.0) {
        Ok(c) => c,
        Err(e) => return early(StopReason::Startup(e.to_string()), None),
    };
    let (present, first_seq) = match bus_io::startup(bus, &limits, cfg.startup_timeout) {
        Ok(v) => v,
        Err(e) => {
            let sent = bus_io::safe_stop(bus, cfg.safe_action, 0x7F).map(drop);
            return early(e, Some(SafeStop { action: cfg.safe_action, sent }));
        }
    };
    let epoch = Instant::now();
    let encoder = match GoalEncoder::new(limits, &present) {
        Ok(e) => e,
        Err(e) => {
            let sent = bus_io::safe_stop(bus, cfg.safe_action, 0x7F).map(drop);
            return early(StopReason::LimitViolation(e), Some(SafeStop { action: cfg.safe_action, sent }));
        }
    };
    let mut wd_cfg = WatchdogConfig::for_period(cfg.period());
    wd_cfg.action = cfg.safe_action;
    let watchdog = match Watchdog::new(wd_cfg, Duration::ZERO) {
        Ok(w) => w,
        Err(e) => return early(StopReason::Startup(e.to_string()), None),
    };
    let capacity = if cfg.max_samples > 0 { cfg.max_samples.min(100_000) as usize } else { 20_000 };
    let geometry = crate::lrf::SensorGeometry::URG_04LX;
    let mut lp = Loop {
        cfg,
        bus,
        lrf,
        log,
        epoch,
        watchdog,
        assembler: TelemetryAssembler::new(),
        encoder,
        model,
        timing: TimingStats::with_capacity(capacity),
        counters: Counters::default(),
        last_problem: None,
        lrf_scan: LrfScan::new(geometry),
        snake_scan: snake::sensors::Scan::with_capacity(geometry.step_count() as usize),
        last_scan_at: epoch,
        garbage_base: 0,
        next_heartbeat: epoch,
        hb_counter: 0,
        sent: [None, None],
        consecutive_planner_failures: 0,
        plan_kind: PlanKind::Simple,
        plan_solve_s: 0.0,
        delta: cfg.delta_s,
    };
    lp.garbage_base = lp.lrf.decode_errors().0;
    let result = lp.run(&mut climb, first_seq);
    let counters = Counters { planner_failures: climb.planner_failures as u64, ..lp.counters };
    let (ending, samples) = match result {
        Ok((ending, samples)) => (ending, samples),
        Err((reason, samples)) => (Ending::Stopped(reason), samples),
    };
    let sent = bus_io::safe_stop(lp.bus, cfg.safe_action, 0x7E).map(drop);
    let safe_stop = Some(SafeStop { action: cfg.safe_action, sent });
    let timing = lp.timing.summary();
    lp.log_end(&ending, &safe_stop, &timing, samples);
    RunReport { ending, safe_stop, samples, timing, counters, state: climb.state() }
}

impl<B, L, W> Loop<'_, B, L, W>
where
    B: CanBus + ?Sized,
    L: RangeFinder + ?Sized,
    W: Write,
{
    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn run<P: HeadPlanner>(&mut self, climb: &mut Climb<Recording<P>>, first: Seq) -> Result<(Ending, u64), (StopReason, u64)> {
        let period = self.cfg.period();
        let deadline = period.mul_f64(self.cfg.deadline_fraction);
        // The first scan must be there before the first sample.
        self.wait_first_scan().map_err(|e| (e, 0))?;
        let mut seq = first;
        let mut samples = 0u64;
        let mut next = Instant::now();
        loop {
            self.receive_until(next).map_err(|e| (e, samples))?;
            let start = Instant::now();
            next += period;
            if next < start {
                // Overran a whole period: re-anchor instead of bursting samples.
                self.timing.late_start();
                next = start + period;
            }
            let t_model = samples as f64 * self.delta;
            let step = self.sample(climb, seq, t_model);
            let work = start.elapsed();
            let met = self.timing.record(work, deadline);
            let now = self.now();
            let trip = if met { self.watchdog.deadline_met(now) } else { self.watchdog.deadline_missed(now) };
            samples += 1;
            let done = match step {
                Ok(done) => done,
                Err(e) => return Err((e, samples)),
            };
            if let Some(trip) = trip {
                return Err((StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() }, samples));
            }
            self.log_sample(climb, samples, t_model, work, met).map_err(|e| (StopReason::Log(e), samples))?;
            if done {
                return Ok((Ending::Completed, samples));
            }
            if self.cfg.max_samples > 0 && samples >= self.cfg.max_samples {
                return Ok((Ending::SampleLimit, samples));
            }
            seq = seq.next();
        }
    }

    fn wait_first_scan(&mut self) -> Result<(), StopReason> {
        let start = Instant::now();
        loop {
            if self.lrf.poll_latest(&mut self.lrf_scan).map_err(StopReason::Lrf)? {
                self.scan_arrived();
                return Ok(());
            }
            self.check_lrf()?;
            // Keep the modules' watchdogs fed while we wait.
            self.receive_until(Instant::now() + Duration::from_millis(5))?;
            if start.elapsed() > self.cfg.lrf_timeout {
                return Err(StopReason::LrfSilent { silent_for: start.elapsed(), timeout: self.cfg.lrf_timeout });
            }
        }
    }

    fn scan_arrived(&mut self) {
        self.counters.scans += 1;
        self.last_scan_at = Instant::now();
        self.garbage_base = self.lrf.decode_errors().0;
        to_snake_scan(&self.lrf_scan, &mut self.snake_scan);
    }

    fn check_lrf(&mut self) -> Result<(), StopReason> {
        let (errors, last) = self.lrf.decode_errors();
        let garbage = errors.saturating_sub(self.garbage_base);
        if garbage >= u64::from(self.cfg.lrf_max_garbage.max(1)) {
            return Err(StopReason::LrfGarbage { count: garbage, last });
        }
        let silent_for = self.last_scan_at.elapsed();
        if silent_for > self.cfg.lrf_timeout {
            if garbage > 0 {
                return Err(StopReason::LrfGarbage { count: garbage, last });
            }
            return Err(StopReason::LrfSilent { silent_for, timeout: self.cfg.lrf_timeout });
        }
        Ok(())
    }

    /// One sample; `Ok(true)` when the climb is done.
    fn sample<P: HeadPlanner>(&mut self, climb: &mut Climb<Recording<P>>, seq: Seq, t: f64) -> Result<bool, StopReason> {
        // 1. Telemetry of the previous SYNC.
        let tel = self.take_telemetry()?;
        let now = self.now();
        if let Some(trip) = self.watchdog.poll(now) {
            return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
        }
        // 2. The newest scan.
        if self.lrf.poll_latest(&mut self.lrf_scan).map_err(StopReason::Lrf)? {
            self.scan_arrived();
        }
        self.check_lrf()?;
        // 3. Algorithm 1 and the tracking controller.
        let mut body_up = false;
        if let Some(tel) = &tel {
            let (height, psi) = self.measured_head_height(tel);
            let raising = matches!(climb.state(), State::Approaching | State::Landing | State::Observation | State::HeadRaising);
            // Landing (Assumption 7): head contact with the head well above the rear plane.
            if tel.head_contact() && height > LANDED_HEAD_HEIGHT && !self.model.head_landed() && raising {
                let corner = climb.estimator.estimate().map_or(self.model.head_state().x, |e| e.x_s);
                climb.landed(self.model.head_state());
                self.model.land(height, corner);
            }
            let wheels = tel.modules.iter().all(|m| m.contacts.left_wheel && m.contacts.right_wheel);
            let level = psi.iter().all(|a| a.abs() < 0.5f64.to_radians());
            if climb.state() == State::BodyClimbing && wheels && level {
                climb.body_up();
                body_up = true;
            }
        }
        let hs = self.model.head_state();
        // Planning can take most of the period and the bus is not read meanwhile:
        // send the PC heartbeat just before (the modules' watchdog sees a gap of at
        // most the planning time), and handle what queued up just after, before any
        // watchdog judgement (those heartbeats are unread, not late).
        self.next_heartbeat = Instant::now();
        self.drain()?;
        let d = climb.step(t, &self.snake_scan, hs, 0.0).map_err(|e| StopReason::Climb(e.to_string()))?;
        self.drain()?;
        (self.plan_kind, self.plan_solve_s) = (d.plan.kind, d.plan.solve_time_s);
        if d.plan.kind == PlanKind::Hold {
            self.consecutive_planner_failures += 1;
            if self.consecutive_planner_failures >= self.cfg.max_planner_failures.max(1) {
                let error = climb.planner.last_error.clone().unwrap_or_default();
                return Err(StopReason::PlannerInfeasible { failures: self.consecutive_planner_failures, error });
            }
        } else {
            self.consecutive_planner_failures = 0;
        }
        self.model.advance(&d, self.delta);
        // 4. Limits, then the frames.
        let goals = JointGoals { seq, move_time: self.cfg.move_time(), positions: self.model.goals() };
        let frames: [CanFrame; 5] = self.encoder.encode(&goals).map_err(StopReason::LimitViolation)?;
        for f in &frames {
            self.bus.send_timeout(f, SEND_TIMEOUT).map_err(StopReason::Can)?;
        }
        send(self.bus, Message::Sync(Sync { seq, goals: true }))?;
        let now = self.now();
        if let Some(trip) = self.watchdog.goal_sent(now) {
            return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
        }
        if self.assembler.begin(seq).is_some() {
            self.counters.incomplete_samples += 1;
        }
        self.sent = [Some((seq, goals.positions)), self.sent[0]];
        Ok(body_up || climb.state() == State::Done)
    }

    /// Takes the previous sample's telemetry if complete, and checks it.
    fn take_telemetry(&mut self) -> Result<Option<Telemetry>, StopReason> {
        // Frames still in the adapter's queue: a short grace before giving up on them.
        if !self.assembler.missing().is_empty() && self.assembler.current().is_some() {
            let grace = (self.cfg.period() / 10).min(Duration::from_millis(5));
            let until = Instant::now() + grace;
            while !self.assembler.missing().is_empty() && Instant::now() < until {
                self.receive_until(Instant::now() + Duration::from_millis(1))?;
            }
        }
        let now = self.now();
        let tel = match self.assembler.take() {
            Ok(t) => t,
            Err(TelemetryError::NotStarted) => return Ok(None),
            Err(_) => {
                // Modules that did answer fully are alive; the others age in the watchdog.
                let missing = self.assembler.missing();
                for m in crate::module_protocol::ModuleId::all() {
                    if !missing.contains(m, 0) && !missing.contains(m, 1) {
                        if let Some(trip) = self.watchdog.telemetry_received(now, m) {
                            return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
                        }
                    }
                }
                return Ok(None);
            }
        };
        if let Some((joint, health)) = tel.servo_faults().next() {
            return Err(StopReason::ServoFault { joint, health });
        }
        if let Some(trip) = self.watchdog.telemetry(now, &tel) {
            return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
        }
        // The telemetry of SYNC(s) shows the robot after goal set s−1.
        let before = Seq(tel.seq.0.wrapping_sub(1));
        if let Some((_, goals)) = self.sent.iter().flatten().find(|(s, _)| *s == before) {
            // After landing the body's pitch shape follows the corner, which the PC
            // models only approximately (corner from the estimate, landing seen a
            // sample late): pitch joints are checked while the head is raised and
            // free. A raised head in contact is held by the step, away from its goal,
            // in the very telemetry that lands the model (on the rear plane the head
            // touches the ground: that contact is no reason to skip).
            let on_step = tel.head_contact() && self.measured_head_height(&tel).0 > LANDED_HEAD_HEIGHT;
            let pitch_checked = !self.model.head_landed() && !on_step;
            for ((joint, measured), goal) in JointId::all().zip(tel.positions()).zip(goals.iter()) {
                let Some(measured) = measured else { continue };
                if joint.slot() == crate::module_protocol::ServoSlot::Pitch && !pitch_checked {
                    continue;
                }
                if (measured - goal).abs() > self.cfg.max_tracking_error {
                    return Err(StopReason::TrackingError { joint, measured, goal: *goal });
                }
            }
        }
        Ok(Some(tel))
    }

    /// The head's height above the rear plane from measured pitch angles, and those
    /// angles (a missing reading is NaN).
    fn measured_head_height(&self, tel: &Telemetry) -> (f64, [f64; PITCH]) {
        let mut wire = [0.0; JOINT_COUNT];
        for (o, p) in wire.iter_mut().zip(tel.positions()) {
            *o = p.unwrap_or(f64::NAN);
        }
        let (_, psi) = from_wire(&wire);
        (head_height(&psi, self.model.params().module_length()), psi)
    }

    /// Handles the frames already queued (at most `MAX_DRAIN_FRAMES`, so a babbling
    /// node cannot hold the loop here), and sends the PC heartbeat if it is due.
    fn drain(&mut self) -> Result<(), StopReason> {
        self.receive_until(Instant::now())?;
        for _ in 0..MAX_DRAIN_FRAMES {
            match self.bus.recv_timeout(Duration::ZERO) {
                Ok(frame) => self.handle(&frame)?,
                Err(CanError::Timeout) => return Ok(()),
                Err(e) if is_fatal(&e) => return Err(StopReason::Can(e)),
                Err(_) => {
                    self.counters.bus_errors += 1;
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// Receives and handles frames until `until`, sending the PC heartbeat on time.
    fn receive_until(&mut self, until: Instant) -> Result<(), StopReason> {
        loop {
            let now = Instant::now();
            if now >= self.next_heartbeat {
                self.next_heartbeat = now + HEARTBEAT_PERIOD;
                let hb = Heartbeat { node: crate::module_protocol::Node::Pc, mode: NodeMode::Active, counter: self.hb_counter, version: ProtocolVersion::CURRENT };
                self.hb_counter = self.hb_counter.wrapping_add(1);
                send(self.bus, Message::Heartbeat(hb))?;
            }
            if now >= until {
                return Ok(());
            }
            let wait = until.min(self.next_heartbeat).saturating_duration_since(now);
            match self.bus.recv_timeout(wait) {
                Ok(frame) => self.handle(&frame)?,
                Err(CanError::Timeout) => {}
                Err(e) if is_fatal(&e) => return Err(StopReason::Can(e)),
                Err(_) => self.counters.bus_errors += 1,
            }
        }
    }

    fn handle(&mut self, frame: &CanFrame) -> Result<(), StopReason> {
        let msg = match Message::decode(frame) {
            Ok(m) => m,
            Err(e) => {
                self.counters.undecodable_frames += 1;
                self.last_problem = Some(FrameProblem::Undecodable(e));
                return Ok(());
            }
        };
        let now = self.now();
        match &msg {
            Message::TelemetryState(_) | Message::TelemetryServo(_) => match self.assembler.push(&msg) {
                Ok(Progress::Complete | Progress::Pending(_)) => {
                    // Stamp a module alive as soon as both of its frames are in.
                    let module = match &msg {
                        Message::TelemetryState(s) => Some(s.module),
                        Message::TelemetryServo(s) => Some(s.module),
                        _ => None,
                    };
                    if let Some(m) = module {
                        let missing = self.assembler.missing();
                        if !missing.contains(m, 0) && !missing.contains(m, 1) {
                            if let Some(trip) = self.watchdog.telemetry_received(now, m) {
                                return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
                            }
                        }
                    }
                    if let Message::TelemetryServo(s) = &msg {
                        let pitch = s.pitch.zip(JointId::of(s.module, crate::module_protocol::ServoSlot::Pitch));
                        let yaw = JointId::of(s.module, crate::module_protocol::ServoSlot::Yaw).map(|j| (s.yaw, j));
                        for (health, joint) in yaw.into_iter().chain(pitch) {
                            if health.is_fault() {
                                return Err(StopReason::ServoFault { joint, health });
                            }
                        }
                    }
                }
                Ok(Progress::NotTelemetry) => {}
                Err(e) => {
                    self.counters.rejected_frames += 1;
                    self.last_problem = Some(FrameProblem::Rejected(e));
                }
            },
            Message::Fault(f) if matches!(f.code, FaultCode::ServoHardware | FaultCode::ServoNoResponse) => {
                if let Some(joint) = f.joint() {
                    let health = if f.code == FaultCode::ServoHardware {
                        ServoHealth { hardware: HardwareError(f.detail), comm: ServoComm::default() }
                    } else {
                        ServoHealth { hardware: HardwareError(0), comm: ServoComm { no_response: true, ..ServoComm::default() } }
                    };
                    return Err(StopReason::ServoFault { joint, health });
                }
                if let Some(trip) = self.watchdog.observe(now, &msg) {
                    return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
                }
            }
            // Our own frames never come back; other PC-sent types are ignored.
            Message::Heartbeat(_) | Message::Fault(_) => {
                if let Some(trip) = self.watchdog.observe(now, &msg) {
                    return Err(StopReason::Watchdog { trip, last_frame_problem: self.last_problem.clone() });
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn log_sample<P: HeadPlanner>(&mut self, climb: &Climb<Recording<P>>, k: u64, t: f64, work: Duration, met: bool) -> std::io::Result<()> {
        let hs = self.model.head_state();
        let est = climb.estimator.estimate();
        let goals = self.sent[0].map(|(_, g)| g).unwrap_or([f64::NAN; JOINT_COUNT]);
        let wall = self.now().as_secs_f64();
        self.log
            .begin("sample")
            .int("k", k)
            .num("t", t)
            .num("wall_s", wall)
            .num("work_s", work.as_secs_f64())
            .bool("deadline_met", met)
            .int("state", u64::from(climb.state().number()))
            .int("m", u64::from(climb.m()))
            .str("plan", self.plan_kind.as_str())
            .num("solve_s", self.plan_solve_s)
            .num("head_x", hs.x)
            .num("head_z", hs.z)
            .num("head_vx", hs.vx)
            .num("head_vz", hs.vz)
            .num("x_s", est.map_or(f64::NAN, |e| e.x_s))
            .num("z_s", est.map_or(f64::NAN, |e| e.z_s))
            .int("scans", self.counters.scans)
            .int("planner_failures", climb.planner_failures as u64)
            .nums("goals", &goals)
            .end()
    }

    fn log_end(&mut self, ending: &Ending, safe: &Option<SafeStop>, t: &TimingSummary, samples: u64) {
        let (kind, why): (&str, String) = match ending {
            Ending::Completed => ("completed", String::new()),
            Ending::SampleLimit => ("sample_limit", String::new()),
            Ending::Stopped(r) => (r.kind(), r.to_string()),
        };
        let l = self.log.begin("end");
        l.str("ending", kind).str("reason", &why).int("samples", samples);
        l.num("work_min_s", t.min_s).num("work_median_s", t.median_s).num("work_p99_s", t.p99_s).num("work_max_s", t.max_s);
        l.int("deadline_misses", t.misses).int("late_starts", t.late_starts);
        if let Some(s) = safe {
            l.str("safe_action", if s.action == crate::module_protocol::SafeAction::Hold { "hold" } else { "torque_off" });
            l.bool("safe_stop_sent", s.sent.is_ok());
        }
        // The log is best effort at the very end: the run's result is returned anyway.
        let _ = l.end();
    }
}
