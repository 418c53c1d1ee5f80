//! Bus chores of the loop: sending messages, the start-up sequence of PROTOCOL.md §10,
//! and the safe stop of §7.

use std::time::{Duration, Instant};

use crate::can::{CanBus, CanError, CanFrame};
use crate::module_protocol::{
    AckResult, Command, CommandFrame, EStop, Handshake, HelloRequest, JointLimits, Message, Node,
    ProtocolVersion, SafeAction, Seq, Sync, TelemetryAssembler, JOINT_COUNT, MODULE_COUNT,
};

use super::stop::StopReason;

/// How long a single frame may wait for room in the transmit path.
pub const SEND_TIMEOUT: Duration = Duration::from_millis(20);

/// Encodes and queues one message.
pub fn send<B: CanBus + ?Sized>(bus: &mut B, msg: Message) -> Result<(), StopReason> {
    let frame: CanFrame = msg.encode().map_err(|e| StopReason::Startup(format!("encoding {msg:?}: {e}")))?;
    bus.send_timeout(&frame, SEND_TIMEOUT).map_err(StopReason::Can)
}

/// CAN errors after which the bus cannot be trusted; the others (one error frame,
/// an overrun, error-warning) are counted and the loop goes on — lost frames then
/// show up as missing telemetry.
pub fn is_fatal(e: &CanError) -> bool {
    matches!(e, CanError::BusOff | CanError::ErrorPassive { .. } | CanError::Closed | CanError::Io(_))
}

/// Receives until `deadline`, handing every decoded message to `f` (which returns
/// `true` when it has what it waits for). Non-fatal bus errors are skipped.
fn collect<B: CanBus + ?Sized>(
    bus: &mut B,
    deadline: Instant,
    mut f: impl FnMut(Message) -> Result<bool, StopReason>,
) -> Result<bool, StopReason> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(false);
        }
        match bus.recv_timeout(left) {
            Ok(frame) => {
                if let Ok(msg) = Message::decode(&frame) {
                    if f(msg)? {
                        return Ok(true);
                    }
                }
            }
            Err(CanError::Timeout) => return Ok(false),
            Err(e) if is_fatal(&e) => return Err(StopReason::Can(e)),
            Err(_) => {}
        }
    }
}

/// Sends a broadcast command and waits for every module's ack (one retry with the
/// same command sequence number, §5). Returns how many modules acknowledged `Ok`.
pub fn command_all<B: CanBus + ?Sized>(bus: &mut B, command: Command, cmd_seq: u8, wait: Duration) -> Result<usize, StopReason> {
    let mut acked = [false; MODULE_COUNT];
    for _attempt in 0..2 {
        send(bus, Message::Command(CommandFrame { target: Node::Pc, command, cmd_seq }))?;
        let done = collect(bus, Instant::now() + wait, |msg| {
            if let Message::CommandAck(a) = msg {
                if a.command == command && a.cmd_seq == cmd_seq && a.result == AckResult::Ok {
                    if let Some(s) = acked.get_mut(a.module.index()) {
                        *s = true;
                    }
                }
            }
            Ok(acked.iter().all(|&a| a))
        })?;
        if done {
            break;
        }
    }
    Ok(acked.iter().filter(|&&a| a).count())
}

/// PROTOCOL.md §10: HELLO, LIMITS, TorqueOn, Resume, then one SYNC without goals to
/// read the present positions. Returns them (wire order) and the next sample number.
pub fn startup<B: CanBus + ?Sized>(
    bus: &mut B,
    limits: &JointLimits,
    timeout: Duration,
) -> Result<([f64; JOINT_COUNT], Seq), StopReason> {
    let fail = |what: String| StopReason::Startup(what);
    // HELLO.
    let mut hs = Handshake::new(ProtocolVersion::CURRENT);
    send(bus, Message::HelloRequest(HelloRequest { version: ProtocolVersion::CURRENT }))?;
    let mut mismatch = None;
    collect(bus, Instant::now() + timeout, |msg| {
        if let Message::HelloResponse(r) = msg {
            if let Err(e) = hs.record(&r) {
                mismatch = Some(e);
                return Ok(true);
            }
        }
        Ok(hs.is_complete())
    })?;
    if let Some(e) = mismatch {
        return Err(fail(format!("{e}")));
    }
    if !hs.is_complete() {
        let missing: Vec<String> = hs.missing().map(|m| m.to_string()).collect();
        return Err(fail(format!("no HELLO reply from {}", missing.join(", "))));
    }
    // LIMITS, one frame per servo, all acknowledged.
    let mut acked = [false; JOINT_COUNT];
    for f in limits.frames() {
        send(bus, Message::Limits(f))?;
    }
    let mut refused = None;
    collect(bus, Instant::now() + timeout, |msg| {
        if let Message::LimitsAck(a) = msg {
            let Some(j) = crate::module_protocol::JointId::of(a.module, a.slot) else { return Ok(false) };
            if a.result != AckResult::Ok {
                refused = Some((j, a.result));
                return Ok(true);
            }
            if let Some(s) = acked.get_mut(j.index()) {
                *s = true;
            }
        }
        Ok(acked.iter().all(|&a| a))
    })?;
    if let Some((j, r)) = refused {
        return Err(fail(format!("joint {j} refused its limits ({r:?})")));
    }
    if let Some(j) = acked.iter().position(|&a| !a) {
        return Err(fail(format!("no LIMITS ack for joint index {j}")));
    }
    for (i, cmd) in [Command::TorqueOn, Command::Resume].into_iter().enumerate() {
        let n = command_all(bus, cmd, i as u8, timeout.min(Duration::from_millis(200)))?;
        if n != MODULE_COUNT {
            return Err(fail(format!("{cmd:?} acknowledged by {n} of {MODULE_COUNT} modules")));
        }
    }
    // One sample without goals: the present positions.
    let seq = Seq(0);
    let mut asm = TelemetryAssembler::new();
    let _ = asm.begin(seq);
    send(bus, Message::Sync(Sync { seq, goals: false }))?;
    let complete = collect(bus, Instant::now() + timeout, |msg| Ok(matches!(asm.push(&msg), Ok(crate::module_protocol::Progress::Complete))))?;
    if !complete {
        return Err(fail(format!("no complete telemetry for the first SYNC, missing: {}", asm.missing())));
    }
    let t = asm.take().map_err(|e| fail(e.to_string()))?;
    let mut present = [0.0; JOINT_COUNT];
    for (out, p) in present.iter_mut().zip(t.positions()) {
        *out = p.ok_or_else(|| fail("a servo did not report its position at start-up".into()))?;
    }
    Ok((present, seq.next()))
}

/// Broadcasts the safe state (Hold, or TorqueOff plus ESTOP) and waits briefly for
/// the acks. `Err` if the frames could not be queued at all (e.g. bus-off).
pub fn safe_stop<B: CanBus + ?Sized>(bus: &mut B, action: SafeAction, cmd_seq: u8) -> Result<usize, CanError> {
    if action == SafeAction::TorqueOff {
        let f: Result<CanFrame, _> = Message::EStop(EStop { reason: EStop::REASON_WATCHDOG }).encode();
        if let Ok(f) = f {
            bus.send_timeout(&f, SEND_TIMEOUT)?;
        }
    }
    match command_all(bus, action.command(), cmd_seq, Duration::from_millis(50)) {
        Ok(n) => Ok(n),
        Err(StopReason::Can(e)) => Err(e),
        Err(_) => Ok(0),
    }
}
