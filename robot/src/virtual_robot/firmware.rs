//! The eight module controllers, emulated on one CAN node per PROTOCOL.md: HELLO,
//! LIMITS, commands and modes, goal parts applied on SYNC, telemetry answering every
//! SYNC, heartbeats at 10 Hz, FAULT frames, and the firmware watchdog (PC lost after
//! 350 ms without SYNC or PC heartbeat).
//!
//! The firmware checks goals against the uploaded position limits (defence in depth)
//! but not the speed limit (the PC's check is exact; the servos' profile speed caps
//! it on the real robot).

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::can::{CanBus, CanError, CanFrame};
use crate::module_protocol::{
    AckResult, Angle, AngularVelocity, Command, CommandAck, Contacts, Fault, FaultCode, GoalPart, HardwareError,
    Heartbeat, HelloResponse, JointGoals, JointId, LimitsAck, Message, ModuleId, ModuleStatus, Node, NodeMode,
    ProtocolVersion, ServoComm, ServoHealth, ServoSlot, SupplyVoltage, TelemetryServo, TelemetryState, WireLimit,
    GOAL_PARTS, HEARTBEAT_PERIOD, HEARTBEAT_TIMEOUT, JOINT_COUNT, MODULE_COUNT,
};

use super::world::VirtualWorld;

/// A servo hardware error to inject: from the `at_sync`-th applied SYNC on, `joint`
/// reports `bits` in its Hardware Error Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServoErrorInjection {
    /// SYNC count (1 = the first goal set) at which the error appears.
    pub at_sync: u64,
    /// The servo.
    pub joint: JointId,
    /// Hardware Error Status bits.
    pub bits: u8,
}

/// Faults the firmware itself produces (frame faults are the bus's business).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FirmwareFaults {
    /// A servo that develops a hardware error.
    pub servo_error: Option<ServoErrorInjection>,
}

/// Counts for tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FirmwareStats {
    /// SYNCs answered.
    pub syncs: u64,
    /// Goal sets applied.
    pub applied: u64,
    /// Goal sets not applied (incomplete or rejected).
    pub not_applied: u64,
    /// Hold commands received.
    pub holds: u64,
    /// Distinct hold requests: a resend of the same command (same `cmd_seq`, when
    /// the acknowledgements came late) counts once.
    pub hold_requests: u64,
    /// Torque-off commands or ESTOPs received.
    pub torque_offs: u64,
}

#[derive(Debug, Clone, Copy)]
struct ModuleState {
    mode: NodeMode,
    hello: bool,
    limits: [Option<WireLimit>; 2],
    pc_lost: bool,
    goal_incomplete: bool,
    goal_rejected: bool,
    hb_counter: u8,
}

/// The module controllers.
pub struct Firmware {
    world: Arc<Mutex<VirtualWorld>>,
    faults: FirmwareFaults,
    modules: [ModuleState; MODULE_COUNT],
    parts: [Option<GoalPart>; GOAL_PARTS],
    last_goals: Option<[f64; JOINT_COUNT]>,
    velocity: [f64; JOINT_COUNT],
    pc_seen: Option<Instant>,
    next_heartbeat: Instant,
    stats: FirmwareStats,
    last_hold_seq: Option<u8>,
    hardware: [u8; JOINT_COUNT],
}

fn lock(w: &Mutex<VirtualWorld>) -> MutexGuard<'_, VirtualWorld> {
    // The world holds no invariant a panicking holder could break halfway.
    w.lock().unwrap_or_else(|e| e.into_inner())
}

impl Firmware {
    /// Firmware for the robot in `world`, booted into PreOperational.
    pub fn new(world: Arc<Mutex<VirtualWorld>>, faults: FirmwareFaults) -> Self {
        let m = ModuleState {
            mode: NodeMode::PreOperational,
            hello: false,
            limits: [None, None],
            pc_lost: false,
            goal_incomplete: false,
            goal_rejected: false,
            hb_counter: 0,
        };
        Firmware {
            world,
            faults,
            modules: [m; MODULE_COUNT],
            parts: [None; GOAL_PARTS],
            last_goals: None,
            velocity: [0.0; JOINT_COUNT],
            pc_seen: None,
            next_heartbeat: Instant::now(),
            stats: FirmwareStats::default(),
            last_hold_seq: None,
            hardware: [0; JOINT_COUNT],
        }
    }

    /// What the firmware has done.
    pub fn stats(&self) -> FirmwareStats {
        self.stats
    }

    /// Mode of a module.
    pub fn mode(&self, m: ModuleId) -> Option<NodeMode> {
        self.modules.get(m.index()).map(|s| s.mode)
    }

    /// Serves the bus for up to `wait`: heartbeats, the PC watchdog, and every frame
    /// that arrives. Returns the bus error that ends service (bus-off, closed).
    pub fn step<B: CanBus + ?Sized>(&mut self, bus: &mut B, wait: Duration) -> Result<(), CanError> {
        let until = Instant::now() + wait;
        loop {
            let now = Instant::now();
            if now >= self.next_heartbeat {
                self.next_heartbeat = now + HEARTBEAT_PERIOD;
                self.heartbeats(bus)?;
            }
            self.check_pc(bus, now)?;
            if now >= until {
                return Ok(());
            }
            let w = until.min(self.next_heartbeat).saturating_duration_since(now);
            match bus.recv_timeout(w) {
                Ok(frame) => {
                    if let Ok(msg) = Message::decode(&frame) {
                        self.handle(bus, msg)?;
                    }
                }
                Err(CanError::Timeout) => {}
                Err(e @ (CanError::BusOff | CanError::Closed | CanError::Io(_))) => return Err(e),
                // Error frames, overruns: a real controller counts them and goes on.
                Err(_) => {}
            }
        }
    }

    fn emit<B: CanBus + ?Sized>(bus: &mut B, msg: Message) -> Result<(), CanError> {
        match msg.encode::<CanFrame>() {
            Ok(f) => bus.send_timeout(&f, Duration::from_millis(20)),
            // Our own messages always encode; nothing to send otherwise.
            Err(_) => Ok(()),
        }
    }

    fn heartbeats<B: CanBus + ?Sized>(&mut self, bus: &mut B) -> Result<(), CanError> {
        for (m, st) in ModuleId::all().zip(self.modules.iter_mut()) {
            let hb = Heartbeat { node: Node::Module(m), mode: st.mode, counter: st.hb_counter, version: ProtocolVersion::CURRENT };
            st.hb_counter = st.hb_counter.wrapping_add(1);
            Self::emit(bus, Message::Heartbeat(hb))?;
        }
        Ok(())
    }

    fn check_pc<B: CanBus + ?Sized>(&mut self, bus: &mut B, now: Instant) -> Result<(), CanError> {
        let Some(seen) = self.pc_seen else { return Ok(()) };
        if now.saturating_duration_since(seen) <= HEARTBEAT_TIMEOUT {
            return Ok(());
        }
        for (m, st) in ModuleId::all().zip(self.modules.iter_mut()) {
            if st.mode == NodeMode::Active && !st.pc_lost {
                st.mode = NodeMode::Hold;
                st.pc_lost = true;
                let f = Fault { module: m, code: FaultCode::PcLost, slot: None, detail: 0, mode: st.mode };
                Self::emit(bus, Message::Fault(f))?;
            }
        }
        Ok(())
    }

    fn handle<B: CanBus + ?Sized>(&mut self, bus: &mut B, msg: Message) -> Result<(), CanError> {
        let now = Instant::now();
        match msg {
            Message::HelloRequest(_) => {
                self.pc_seen = Some(now);
                for (m, st) in ModuleId::all().zip(self.modules.iter_mut()) {
                    st.hello = true;
                    let r = HelloResponse {
                        module: m,
                        version: ProtocolVersion::CURRENT,
                        firmware: (1, 0),
                        // MX-64 (2.0) = 311, MX-106 (2.0) = 321.
                        yaw_model: 311,
                        pitch_model: if m.has_pitch() { 321 } else { 0 },
                    };
                    Self::emit(bus, Message::HelloResponse(r))?;
                }
            }
            Message::Limits(f) => {
                let Some(st) = self.modules.get_mut(f.module.index()) else { return Ok(()) };
                let i = usize::from(f.slot.number() & 1);
                if let Some(slot) = st.limits.get_mut(i) {
                    *slot = Some(WireLimit { min: f.min, max: f.max, max_velocity: f.max_velocity });
                }
                let complete = st.limits[0].is_some() && (st.limits[1].is_some() || !f.module.has_pitch());
                if st.mode == NodeMode::PreOperational && st.hello && complete {
                    st.mode = NodeMode::TorqueOff;
                }
                Self::emit(bus, Message::LimitsAck(LimitsAck { module: f.module, slot: f.slot, result: AckResult::Ok }))?;
            }
            Message::Command(c) => {
                self.pc_seen = Some(now);
                for (m, st) in ModuleId::all().zip(self.modules.iter_mut()) {
                    if c.target != Node::Pc && c.target != Node::Module(m) {
                        continue;
                    }
                    let (result, mode) = command(st, c.command);
                    st.mode = mode;
                    let ack = CommandAck { module: m, command: c.command, cmd_seq: c.cmd_seq, result, mode };
                    Self::emit(bus, Message::CommandAck(ack))?;
                }
                match c.command {
                    Command::Hold => {
                        self.stats.holds += 1;
                        if self.last_hold_seq != Some(c.cmd_seq) {
                            self.last_hold_seq = Some(c.cmd_seq);
                            self.stats.hold_requests += 1;
                        }
                    }
                    Command::TorqueOff => self.stats.torque_offs += 1,
                    _ => {}
                }
            }
            Message::EStop(_) => {
                self.stats.torque_offs += 1;
                for st in &mut self.modules {
                    if !matches!(st.mode, NodeMode::Boot | NodeMode::PreOperational) {
                        st.mode = NodeMode::TorqueOff;
                    }
                }
            }
            Message::Heartbeat(hb) if hb.node == Node::Pc => self.pc_seen = Some(now),
            Message::Goal(p) => {
                if let Some(slot) = self.parts.get_mut(usize::from(p.part())) {
                    *slot = Some(p);
                }
            }
            Message::Sync(s) => {
                self.pc_seen = Some(now);
                self.sync(bus, s.seq, s.goals)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// PROTOCOL.md §6: answer with the state as it is, then apply a complete set.
    fn sync<B: CanBus + ?Sized>(&mut self, bus: &mut B, seq: crate::module_protocol::Seq, goals: bool) -> Result<(), CanError> {
        self.stats.syncs += 1;
        let set = goals.then(|| self.complete_set(seq)).flatten();
        let parts_present = goals;
        self.parts = [None; GOAL_PARTS];
        let all_active = self.modules.iter().all(|m| m.mode == NodeMode::Active);
        let apply = set.filter(|g| all_active && self.within_limits(g));
        for st in &mut self.modules {
            st.goal_incomplete = parts_present && set.is_none();
            st.goal_rejected = set.is_some() && apply.is_none() && all_active;
        }
        // Injected servo error: appears with this SYNC and stays.
        if let Some(inj) = self.faults.servo_error {
            if self.stats.applied + 1 >= inj.at_sync {
                if let Some(h) = self.hardware.get_mut(inj.joint.index()) {
                    if *h == 0 {
                        *h = inj.bits;
                        let module = inj.joint.module();
                        if let Some(st) = self.modules.get_mut(module.index()) {
                            st.mode = NodeMode::Fault;
                        }
                        let f = Fault { module, code: FaultCode::ServoHardware, slot: Some(inj.joint.slot()), detail: inj.bits, mode: NodeMode::Fault };
                        Self::emit(bus, Message::Fault(f))?;
                    }
                }
            }
        }
        let present = lock(&self.world).present();
        for m in ModuleId::all() {
            let st = self.modules.get(m.index()).copied().unwrap_or(self.modules[0]);
            let yaw = JointId::of(m, ServoSlot::Yaw);
            let pitch = JointId::of(m, ServoSlot::Pitch);
            let pos = |j: Option<JointId>| j.and_then(|j| present.positions.get(j.index()).copied()).and_then(Angle::from_radians);
            let vel = |j: Option<JointId>| j.and_then(|j| self.velocity.get(j.index()).copied()).and_then(AngularVelocity::from_rad_per_s);
            let health = |j: Option<JointId>| {
                let bits = j.and_then(|j| self.hardware.get(j.index()).copied()).unwrap_or(0);
                ServoHealth { hardware: HardwareError(bits), comm: ServoComm { alert: bits != 0, ..ServoComm::default() } }
            };
            let wheel = present.wheels.get(m.index()).copied().unwrap_or(false);
            let state = TelemetryState {
                module: m,
                seq,
                status: ModuleStatus { mode: st.mode, goal_incomplete: st.goal_incomplete, pc_lost: st.pc_lost, goal_rejected: st.goal_rejected },
                yaw_position: pos(yaw),
                pitch_position: pos(pitch),
                contacts: Contacts { left_wheel: wheel, right_wheel: wheel, head: (m == ModuleId::HEAD).then_some(present.head) },
                supply: SupplyVoltage::from_raw(120),
            };
            let servo = TelemetryServo {
                module: m,
                seq,
                yaw: health(yaw),
                pitch: pitch.map(|p| health(Some(p))),
                yaw_velocity: vel(yaw),
                pitch_velocity: vel(pitch),
            };
            Self::emit(bus, Message::TelemetryState(state))?;
            Self::emit(bus, Message::TelemetryServo(servo))?;
        }
        match apply {
            Some(g) => {
                let t = g.move_time.as_secs_f64().max(1e-3);
                for ((v, new), old) in self.velocity.iter_mut().zip(g.positions).zip(self.last_goals.unwrap_or(g.positions)) {
                    *v = (new - old) / t;
                }
                lock(&self.world).apply(&g.positions, g.move_time.as_secs_f64());
                self.last_goals = Some(g.positions);
                self.stats.applied += 1;
            }
            None => {
                self.velocity = [0.0; JOINT_COUNT];
                if goals {
                    self.stats.not_applied += 1;
                }
            }
        }
        Ok(())
    }

    fn complete_set(&self, seq: crate::module_protocol::Seq) -> Option<JointGoals> {
        let mut parts = [None; GOAL_PARTS];
        for (o, p) in parts.iter_mut().zip(self.parts.iter()) {
            *o = p.filter(|p| p.seq() == seq);
        }
        let [Some(a), Some(b), Some(c), Some(d), Some(e)] = parts else { return None };
        JointGoals::from_parts(&[a, b, c, d, e]).ok()
    }

    fn within_limits(&self, g: &JointGoals) -> bool {
        JointId::all().zip(g.positions.iter()).all(|(j, &v)| {
            let lim = self.modules.get(j.module().index()).and_then(|m| m.limits.get(usize::from(j.slot().number() & 1)).copied().flatten());
            match (lim, Angle::from_radians(v)) {
                (Some(l), Some(a)) => l.min <= a && a <= l.max,
                _ => false,
            }
        })
    }
}

/// PROTOCOL.md §8: the result of a command and the mode after it.
fn command(st: &mut ModuleState, c: Command) -> (AckResult, NodeMode) {
    use NodeMode as M;
    let mode = st.mode;
    match (c, mode) {
        (_, M::Boot | M::PreOperational) => (AckResult::Refused, mode),
        (Command::TorqueOff, _) => (AckResult::Ok, M::TorqueOff),
        (Command::TorqueOn, M::TorqueOff) => (AckResult::Ok, M::Hold),
        (Command::Hold, M::Active | M::Hold) => (AckResult::Ok, M::Hold),
        (Command::Resume, M::Hold) => {
            st.pc_lost = false;
            (AckResult::Ok, M::Active)
        }
        (Command::ClearFault, M::Fault) => {
            st.pc_lost = false;
            (AckResult::Ok, M::TorqueOff)
        }
        _ => (AckResult::Refused, mode),
    }
}
