//! Why the loop stopped: every fault has its own variant, so callers and tests can
//! tell a silent LRF from lost telemetry without parsing text.

use std::time::Duration;

use crate::can::CanError;
use crate::lrf::{DecodeError, DriverError};
use crate::module_protocol::{JointId, ProtocolError, SafeAction, ServoHealth, TelemetryError, Trip, TripReason};

/// A reason to bring the robot to its safe state.
#[derive(Debug, thiserror::Error)]
pub enum StopReason {
    /// The PC watchdog tripped: telemetry or heartbeats lost, a module fault, deadlines
    /// missed. The last frame problem seen (if any) says what happened to the frames.
    #[error("watchdog: {}{}", .trip.reason, .last_frame_problem.as_ref().map(|p| format!(" (last frame problem: {p})")).unwrap_or_default())]
    Watchdog {
        /// The latched trip.
        trip: Trip,
        /// The last undecodable, stale or out-of-order telemetry frame before it.
        last_frame_problem: Option<FrameProblem>,
    },
    /// A servo reported a hardware error bit, an alert, or no response.
    #[error("servo fault on joint {joint}: {health}")]
    ServoFault {
        /// The joint.
        joint: JointId,
        /// What it reported.
        health: ServoHealth,
    },
    /// The CAN bus went bus-off, error-passive, or its backend failed.
    #[error("CAN bus: {0}")]
    Can(CanError),
    /// No LRF scan arrived for too long.
    #[error("LRF silent for {silent_for:?} (timeout {timeout:?})")]
    LrfSilent {
        /// Since the last scan (or since start).
        silent_for: Duration,
        /// The configured timeout.
        timeout: Duration,
    },
    /// The LRF sent only undecodable bytes.
    #[error("LRF sends garbage: {count} undecodable replies in a row (last: {last:?})")]
    LrfGarbage {
        /// Undecodable replies since the last good scan.
        count: u64,
        /// The last decode error.
        last: Option<DecodeError>,
    },
    /// The LRF reported an error status or its port failed.
    #[error("LRF: {0}")]
    Lrf(DriverError),
    /// The planner failed this many samples in a row (each held the head still).
    #[error("planner infeasible for {failures} samples in a row, no safe fallback left: {error}")]
    PlannerInfeasible {
        /// Consecutive failures.
        failures: u32,
        /// The last planner error.
        error: String,
    },
    /// A goal set failed the joint or velocity limit check; nothing was sent.
    #[error("goal set refused by the limit check: {0}")]
    LimitViolation(ProtocolError),
    /// A measured joint angle is far from the goal it should have reached.
    #[error("joint {joint} tracking error: measured {measured:.4} rad, goal {goal:.4} rad")]
    TrackingError {
        /// The joint.
        joint: JointId,
        /// Measured angle, rad.
        measured: f64,
        /// Goal, rad.
        goal: f64,
    },
    /// Algorithm 1 or the model refused its inputs.
    #[error("climb: {0}")]
    Climb(String),
    /// Start-up did not complete (a module did not answer, or refused).
    #[error("start-up: {0}")]
    Startup(String),
    /// Writing the log failed.
    #[error("log: {0}")]
    Log(std::io::Error),
}

/// The last telemetry frame that was not accepted.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameProblem {
    /// The frame did not decode.
    Undecodable(ProtocolError),
    /// Decoded, but stale, out of order or a duplicate.
    Rejected(TelemetryError),
}

impl core::fmt::Display for FrameProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FrameProblem::Undecodable(e) => write!(f, "undecodable frame: {e}"),
            FrameProblem::Rejected(e) => write!(f, "{e}"),
        }
    }
}

impl StopReason {
    /// A short machine-readable name (logs, exit status).
    pub fn kind(&self) -> &'static str {
        match self {
            StopReason::Watchdog { trip, .. } => match trip.reason {
                TripReason::TelemetryTimeout { .. } => "telemetry_lost",
                TripReason::HeartbeatTimeout { .. } => "heartbeat_lost",
                TripReason::GoalsStalled { .. } => "goals_stalled",
                TripReason::DeadlinesMissed { .. } => "deadlines_missed",
                TripReason::ServoFault { .. } => "servo_fault",
                TripReason::ModuleFault { .. } | TripReason::ModuleInFault { .. } => "module_fault",
                TripReason::ClockWentBackwards { .. } => "clock",
            },
            StopReason::ServoFault { .. } => "servo_fault",
            StopReason::Can(_) => "can_bus",
            StopReason::LrfSilent { .. } => "lrf_silent",
            StopReason::LrfGarbage { .. } => "lrf_garbage",
            StopReason::Lrf(_) => "lrf_error",
            StopReason::PlannerInfeasible { .. } => "planner_infeasible",
            StopReason::LimitViolation(_) => "limit_violation",
            StopReason::TrackingError { .. } => "tracking_error",
            StopReason::Climb(_) => "climb",
            StopReason::Startup(_) => "startup",
            StopReason::Log(_) => "log",
        }
    }
}

/// How a run ended.
#[derive(Debug)]
pub enum Ending {
    /// The whole body is on the front plane.
    Completed,
    /// `max_samples` reached.
    SampleLimit,
    /// A fault: the robot was brought to its safe state.
    Stopped(StopReason),
}

/// How the safe stop went out on the bus.
#[derive(Debug)]
pub struct SafeStop {
    /// Hold or torque off.
    pub action: SafeAction,
    /// Whether the stop frames were queued on the bus (a bus-off bus cannot take them;
    /// the modules' own watchdog then holds within 350 ms, PROTOCOL.md §7).
    pub sent: Result<(), CanError>,
}
