//! Shared set-up for the control-loop tests: the loop against the virtual robot,
//! in process (VirtualBus + in-memory LRF line) or over pseudo-terminals.
#![allow(dead_code)]

use std::time::Duration;

use robot::can::{NodeId, VirtualBus, VirtualNode};
use robot::control_loop::{run, ClimbSetup, LoopConfig, RunReport, SampleLog};
use robot::lrf::protocol::CommandKind;
use robot::lrf::{duplex, Driver, DriverConfig, MemoryTransport};
use robot::virtual_robot::{FirmwareFaults, VirtualRobot, VirtualRobotConfig, WorldConfig};
use snake::climb::HeadPlanner;
use snake::sim::Scenario;

/// The loops here run on a time-shared VM, not a real-time kernel: an idle machine
/// of ours overshot a 1 ms sleep by up to 114 ms (90 s of sampling, 11 stalls past
/// 50 ms). The tests run at 2.5× (120 ms periods, watchdog gaps of 360 ms) so one
/// stall cannot trip a watchdog, and allow isolated deadline misses (1 in 50);
/// a planner or loop that overruns systematically still fails.
pub const SPEEDUP: f64 = 2.5;

/// Deadline misses are rare, as on a loaded but sound machine.
pub fn assert_few_misses(timing: &robot::control_loop::TimingSummary) {
    assert!(timing.misses * 50 <= timing.samples, "too many missed deadlines: {timing:?}");
}

/// Serialises the loops of one test binary. Each loop keeps a wall-clock deadline
/// and its own goal watchdog (three periods); two loops and their virtual robots on
/// our two cores starve each other past that, which is load, not a fault.
pub fn one_loop_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOOPS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A failed test poisons the lock; the next one must still run.
    LOOPS.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The paper's experiment (0.1 m step, 0.8 m ahead).
pub fn scenario() -> Scenario {
    Scenario::experiment()
}

/// The loop `speedup` times faster than real time (the virtual robot keeps model time).
pub fn loop_config(speedup: f64) -> LoopConfig {
    let mut c = LoopConfig::experiment();
    c.time_scale = speedup;
    // Scans come every period / 3; a silent LRF is one missing for 4 periods.
    c.lrf_timeout = c.period() * 4;
    c
}

pub fn robot_config(sc: &Scenario, cfg: &LoopConfig, faults: FirmwareFaults) -> VirtualRobotConfig {
    VirtualRobotConfig { world: WorldConfig::from_scenario(sc), lrf_period: cfg.period() / 3, faults }
}

/// Connects the LRF driver and starts the `MD` stream.
pub fn start_lrf<T: robot::lrf::Transport>(t: T) -> Driver<T> {
    let mut d = Driver::with_config(t, DriverConfig { reply_timeout: Duration::from_secs(2), ..DriverConfig::default() });
    d.connect().expect("LRF connect");
    d.laser_on().expect("laser on");
    let md = d.full_scan_request(CommandKind::Md);
    d.start_streaming(md).expect("MD stream");
    d
}

/// The loop and the virtual robot in one process.
pub struct InProcess {
    pub bus: VirtualBus,
    pub pc: VirtualNode,
    pub pc_id: NodeId,
    pub robot_id: NodeId,
    pub robot: VirtualRobot,
    pub lrf: Driver<MemoryTransport>,
}

pub fn in_process(sc: &Scenario, cfg: &LoopConfig, faults: FirmwareFaults) -> InProcess {
    let bus = VirtualBus::default();
    let pc = bus.node();
    let robot_node = bus.node();
    let (pc_id, robot_id) = (pc.id(), robot_node.id());
    let (host, device) = duplex();
    let robot = VirtualRobot::spawn(robot_config(sc, cfg, faults), robot_node, device).expect("virtual robot");
    let lrf = start_lrf(host);
    InProcess { bus, pc, pc_id, robot_id, robot, lrf }
}

/// Runs the loop; returns the report and the parsed log lines.
pub fn run_loop<B: robot::can::CanBus, L: robot::control_loop::RangeFinder, P: HeadPlanner>(
    cfg: &LoopConfig,
    sc: &Scenario,
    bus: &mut B,
    lrf: &mut L,
    planner: P,
) -> (RunReport, Vec<serde_json::Value>) {
    let mut setup = ClimbSetup::experiment();
    setup.robot = sc.robot.clone();
    setup.climb = sc.climb.clone();
    setup.substeps = sc.substeps;
    let mut log = SampleLog::new(Vec::new());
    let report = run(cfg, &setup, bus, lrf, planner, &mut log);
    let text = String::from_utf8(log.into_inner()).expect("utf-8 log");
    let lines = text.lines().map(|l| serde_json::from_str(l).expect("every log line is JSON")).collect();
    (report, lines)
}
