//! The real-time loop: Algorithm 1 at period δ on the robot's CAN bus and LRF.
//!
//! * [`config`]: [`LoopConfig`] (period, wall-clock speed-up, timeouts, joint limits).
//! * [`runner`]: [`run`] — start-up, the per-sample cycle, the safe stop.
//! * [`stop`]: [`StopReason`], one variant per fault; [`Ending`].
//! * [`timing`]: deadline monitoring and min/median/p99/max statistics.
//! * [`log`]: JSON-lines sample log, flushed every sample.
//! * [`lrf_source`]: the LRF behind [`RangeFinder`]; `lrf::Scan` → `snake::sensors::Scan`.
//! * [`model`]: the PC's internal body model that turns Algorithm 1's decisions into
//!   the 15 joint goals.
//! * [`joints`]: snake joint vectors ↔ wire order; head height from pitch angles.
//! * [`bus_io`]: start-up (HELLO, LIMITS, TorqueOn, Resume) and the safe stop.

pub mod bus_io;
pub mod config;
pub mod joints;
pub mod log;
pub mod lrf_source;
pub mod model;
pub mod runner;
pub mod stop;
pub mod timing;

pub use config::{ConfigError, LoopConfig};
pub use log::SampleLog;
pub use lrf_source::{to_snake_scan, RangeFinder};
pub use runner::{run, ClimbSetup, Counters, RunReport};
pub use stop::{Ending, FrameProblem, SafeStop, StopReason};
pub use timing::{TimingStats, TimingSummary};
