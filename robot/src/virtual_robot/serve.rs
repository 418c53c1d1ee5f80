//! Running the virtual robot: the firmware on a CAN bus, the URG-04LX on a byte
//! transport, each on its own thread; and the pty plumbing of `stepclimb virtual-robot`.

use std::io;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::can::{CanBus, CanError};
use crate::lrf::simulated::{serve, VirtualUrg};
use crate::lrf::Transport;

use super::firmware::{Firmware, FirmwareFaults, FirmwareStats};
use super::world::{VirtualWorld, WorldConfig};

/// How the virtual LRF's line behaves (switchable while running, for fault tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum LrfLine {
    /// Bytes pass.
    Normal = 0,
    /// Everything the sensor sends is lost (a silent LRF).
    Silent = 1,
    /// Every byte but line feeds is flipped (checksums fail: garbage).
    Garbage = 2,
}

/// A transport whose sending side can be made silent or garbled.
pub struct FaultyLine<T> {
    inner: T,
    mode: Arc<AtomicU8>,
    buf: Vec<u8>,
}

impl<T: Transport> Transport for FaultyLine<T> {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self.mode.load(Ordering::Relaxed) {
            1 => Ok(()),
            2 => {
                self.buf.clear();
                self.buf.extend(bytes.iter().map(|&b| if b == b'\n' { b } else { b ^ 0x01 }));
                self.inner.write_all(&self.buf)
            }
            _ => self.inner.write_all(bytes),
        }
    }
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.inner.read_timeout(buf, timeout)
    }
}

/// Settings of the virtual robot.
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualRobotConfig {
    /// The world.
    pub world: WorldConfig,
    /// Wall time between LRF scans (the sensor's 100 ms, shorter when the loop runs
    /// faster than real time).
    pub lrf_period: Duration,
    /// Firmware-level faults to inject.
    pub faults: FirmwareFaults,
}

/// Errors of the virtual robot's threads.
#[derive(Debug, thiserror::Error)]
pub enum VirtualRobotError {
    /// The world could not be built.
    #[error("world: {0}")]
    World(#[from] snake::SnakeError),
    /// The CAN side failed.
    #[error("CAN: {0}")]
    Can(#[from] CanError),
    /// The LRF line failed.
    #[error("LRF: {0}")]
    Lrf(#[from] io::Error),
    /// A thread panicked.
    #[error("a virtual robot thread panicked")]
    Panicked,
}

/// A running virtual robot.
pub struct VirtualRobot {
    stop: Arc<AtomicBool>,
    line: Arc<AtomicU8>,
    world: Arc<Mutex<VirtualWorld>>,
    firmware: Option<JoinHandle<(FirmwareStats, Result<(), CanError>)>>,
    lrf: Option<JoinHandle<io::Result<()>>>,
}

/// What the virtual robot did, after shutdown.
#[derive(Debug)]
pub struct VirtualRobotReport {
    /// Firmware counts.
    pub firmware: FirmwareStats,
    /// How the firmware thread ended.
    pub can: Result<(), CanError>,
    /// How the LRF thread ended.
    pub lrf: io::Result<()>,
}

impl VirtualRobot {
    /// Starts the firmware on `bus` and the LRF on `lrf`.
    pub fn spawn<B, T>(cfg: VirtualRobotConfig, mut bus: B, lrf: T) -> Result<Self, VirtualRobotError>
    where
        B: CanBus + Send + 'static,
        T: Transport + Send + 'static,
    {
        let world = Arc::new(Mutex::new(VirtualWorld::new(cfg.world.clone())?));
        let stop = Arc::new(AtomicBool::new(false));
        let line = Arc::new(AtomicU8::new(LrfLine::Normal as u8));
        let fw_world = Arc::clone(&world);
        let fw_stop = Arc::clone(&stop);
        let faults = cfg.faults;
        let firmware = std::thread::Builder::new().name("vr-firmware".into()).spawn(move || {
            let mut fw = Firmware::new(fw_world, faults);
            let mut result = Ok(());
            while !fw_stop.load(Ordering::Relaxed) {
                match fw.step(&mut bus, Duration::from_millis(20)) {
                    Ok(()) => {}
                    // A bus-off controller restarts after a while, like a real one.
                    Err(CanError::BusOff) => std::thread::sleep(Duration::from_millis(20)),
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                }
            }
            (fw.stats(), result)
        })?;
        let lrf_world = Arc::clone(&world);
        let lrf_stop = Arc::clone(&stop);
        let mut transport = FaultyLine { inner: lrf, mode: Arc::clone(&line), buf: Vec::with_capacity(8192) };
        let period = cfg.lrf_period;
        let lrf = std::thread::Builder::new().name("vr-lrf".into()).spawn(move || {
            let mut device = VirtualUrg::urg_04lx();
            // Beam 0 of the simulated LRF is this sensor step (44 on the URG-04LX).
            let first = (cfg.world.lrf.angle_min_rad / cfg.world.lrf.angle_step_rad + 384.0).round().max(0.0) as usize;
            let scene = move |_ts: u32, ranges: &mut Vec<u32>| {
                let mut w = lrf_world.lock().unwrap_or_else(|e| e.into_inner());
                w.render_lrf(first, ranges, 769);
            };
            serve(&mut device, &mut transport, scene, period, 0, &lrf_stop)
        })?;
        Ok(VirtualRobot { stop, line, world, firmware: Some(firmware), lrf: Some(lrf) })
    }

    /// The simulated world (lock it to look at the body).
    pub fn world(&self) -> Arc<Mutex<VirtualWorld>> {
        Arc::clone(&self.world)
    }

    /// Makes the LRF line silent, garbled or normal.
    pub fn set_lrf_line(&self, mode: LrfLine) {
        self.line.store(mode as u8, Ordering::Relaxed);
    }

    /// Stops both threads and reports.
    pub fn shutdown(mut self) -> Result<VirtualRobotReport, VirtualRobotError> {
        self.stop.store(true, Ordering::Relaxed);
        let (firmware, can) = self.firmware.take().ok_or(VirtualRobotError::Panicked)?.join().map_err(|_| VirtualRobotError::Panicked)?;
        let lrf = self.lrf.take().ok_or(VirtualRobotError::Panicked)?.join().map_err(|_| VirtualRobotError::Panicked)?;
        Ok(VirtualRobotReport { firmware, can, lrf })
    }
}

impl Drop for VirtualRobot {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.firmware.take() {
            let _ = h.join();
        }
        if let Some(h) = self.lrf.take() {
            let _ = h.join();
        }
    }
}

/// Runs an SLCAN adapter on `tty` (a pty master) bridged to `bus` until `stop`:
/// the host (our `SlcanPort`, python-can) sees a USB–CAN adapter on the pty slave.
pub fn spawn_slcan_adapter<B>(tty: crate::can::Tty, bus: B, stop: Arc<AtomicBool>) -> io::Result<JoinHandle<Result<(), CanError>>>
where
    B: CanBus + Send + 'static,
{
    std::thread::Builder::new().name("vr-slcan".into()).spawn(move || {
        let mut bridge = crate::can::SlcanBridge::new(tty, bus);
        while !stop.load(Ordering::Relaxed) {
            bridge.step(Duration::from_millis(2))?;
        }
        Ok(())
    })
}
