//! The virtual robot: the snake crate's simulated world behind the robot's real wire
//! protocols — the eight module controllers on CAN (served over SLCAN on a pty by
//! `stepclimb virtual-robot`) and the URG-04LX on SCIP 2.0 over a serial device.
//!
//! * [`world`]: [`VirtualWorld`], the snake crate's body, world and sensors stepped by
//!   the goal sets the firmware applies.
//! * [`firmware`]: [`Firmware`], the module controllers of PROTOCOL.md.
//! * [`serve`]: [`VirtualRobot`] runs both on threads; LRF line faults; the SLCAN
//!   adapter thread.

pub mod firmware;
pub mod serve;
pub mod world;

pub use firmware::{Firmware, FirmwareFaults, FirmwareStats, ServoErrorInjection};
pub use serve::{spawn_slcan_adapter, FaultyLine, LrfLine, VirtualRobot, VirtualRobotConfig, VirtualRobotError, VirtualRobotReport};
pub use world::{Present, VirtualWorld, WorldConfig};
