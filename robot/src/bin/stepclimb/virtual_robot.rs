//! `stepclimb virtual-robot --bus slcan:PATH --lrf PATH [--scenario NAME] [--seed N]
//! [--time-scale X] [--seconds S]`: the simulated robot behind an SLCAN adapter and a
//! URG-04LX, each on a fresh pseudo-terminal whose slave is linked at PATH.

use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use robot::can::{PtyPair, VirtualBus};
use robot::lrf::SerialPort;
use robot::virtual_robot::{spawn_slcan_adapter, FirmwareFaults, VirtualRobot, VirtualRobotConfig, WorldConfig};
use snake::sim::Scenario;

#[derive(clap::Args)]
pub struct VirtualRobotArgs {
    /// Where to link the SLCAN adapter's device: `slcan:PATH`.
    #[arg(long)]
    pub bus: String,
    /// Where to link the LRF's device.
    #[arg(long)]
    pub lrf: PathBuf,
    /// Built-in single-step scenario (experiment, low-step, high-step, far-step, slippery).
    #[arg(long, default_value = "experiment")]
    pub scenario: String,
    /// Noise seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The loop's wall-clock speed-up (scans come 3 per sample period).
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Exit after this many seconds (default: run until killed).
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// Points `link` at `target`, replacing an old link (never a regular file).
fn link(target: &Path, link: &Path) -> Result<(), String> {
    if let Ok(meta) = std::fs::symlink_metadata(link) {
        if !meta.file_type().is_symlink() {
            return Err(format!("{} exists and is not a symlink", link.display()));
        }
        std::fs::remove_file(link).map_err(|e| format!("{}: {e}", link.display()))?;
    }
    std::os::unix::fs::symlink(target, link).map_err(|e| format!("{}: {e}", link.display()))
}

pub fn run(a: &VirtualRobotArgs) -> Result<ExitCode, String> {
    let Some(("slcan", bus_path)) = a.bus.split_once(':') else {
        return Err(format!("--bus must be slcan:PATH, got {:?}", a.bus));
    };
    if !(a.time_scale.is_finite() && a.time_scale > 0.0) {
        return Err("--time-scale must be positive".into());
    }
    let mut sc = Scenario::named(&a.scenario).map_err(|e| e.to_string())?;
    if let Some(s) = a.seed {
        sc.seed = s;
    }
    let bus = VirtualBus::default();
    let robot_node = bus.node();
    let adapter_node = bus.node();
    let PtyPair { master, slave_path } = PtyPair::open().map_err(|e| e.to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let adapter = spawn_slcan_adapter(master, adapter_node, Arc::clone(&stop)).map_err(|e| e.to_string())?;
    let pty = nix::pty::openpty(None, None).map_err(|e| e.to_string())?;
    let lrf_slave = std::fs::read_link(format!("/proc/self/fd/{}", pty.slave.as_raw_fd())).map_err(|e| e.to_string())?;
    let device = SerialPort::wrap(std::fs::File::from(pty.master)).map_err(|e| e.to_string())?;
    let period = Duration::from_secs_f64(sc.climb.delta / a.time_scale);
    let cfg = VirtualRobotConfig { world: WorldConfig::from_scenario(&sc), lrf_period: period / 3, faults: FirmwareFaults::default() };
    let robot = VirtualRobot::spawn(cfg, robot_node, device).map_err(|e| e.to_string())?;
    link(&slave_path, Path::new(bus_path))?;
    link(&lrf_slave, &a.lrf)?;
    eprintln!("virtual robot ready: bus slcan:{bus_path} -> {}, lrf {} -> {}", slave_path.display(), a.lrf.display(), lrf_slave.display());
    let t0 = Instant::now();
    let world = robot.world();
    let mut reported = false;
    while a.seconds.is_none_or(|s| t0.elapsed().as_secs_f64() < s) {
        std::thread::sleep(Duration::from_millis(100));
        if adapter.is_finished() {
            break;
        }
        let w = world.lock().unwrap_or_else(|e| e.into_inner());
        if w.body_up() && !reported {
            eprintln!("virtual robot: body up after {} goal sets, deepest penetration {} m", w.steps(), w.max_penetration());
            reported = true;
        }
    }
    let report = robot.shutdown().map_err(|e| e.to_string())?;
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = adapter.join();
    drop(pty.slave);
    let _ = std::fs::remove_file(bus_path);
    let _ = std::fs::remove_file(&a.lrf);
    eprintln!("virtual robot: {:?}", report.firmware);
    Ok(ExitCode::SUCCESS)
}
