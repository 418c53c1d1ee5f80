//! `robot`: what runs on the real snake.
//!
//! * [`can`]: CAN frames and IDs, the bus trait (embedded-can compatible), and the
//!   SocketCAN, SLCAN and in-process virtual backends.
//! * [`module_protocol`]: our module firmware protocol on CAN (see `PROTOCOL.md`).
//! * [`dynamixel`]: the Dynamixel Protocol 2.0 codec and the MX-64/MX-106 control table.
//! * [`lrf`]: the Hokuyo URG-04LX SCIP 2.0 codec and driver.
//! * [`control_loop`]: Algorithm 1 at period δ on the bus and the LRF, with deadline
//!   monitoring, typed safe stops and a JSON-lines log.
//! * [`virtual_robot`]: the snake crate's simulated world behind the same wires.
#![forbid(unsafe_code)]

pub mod can;
pub mod control_loop;
pub mod dynamixel;
pub mod lrf;
pub mod module_protocol;
pub mod virtual_robot;
