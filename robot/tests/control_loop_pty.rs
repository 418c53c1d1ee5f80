//! End to end over real pseudo-terminals: the loop opens an SLCAN adapter and the
//! URG-04LX by their device paths, as on the robot; behind them the virtual robot
//! (the SLCAN adapter bridged to the emulated module controllers, the virtual URG on
//! SCIP 2.0) runs the snake crate's world. The loop must climb the step.

mod common;

use std::os::fd::AsRawFd;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use common::{assert_few_misses, loop_config, one_loop_at_a_time, robot_config, run_loop, scenario, start_lrf, SPEEDUP};
use robot::can::{PtyPair, SlcanConfig, SlcanPort, VirtualBus};
use robot::control_loop::Ending;
use robot::lrf::SerialPort;
use robot::virtual_robot::{spawn_slcan_adapter, FirmwareFaults, VirtualRobot};
use snake::climb::{HeadPlanner, MpcPlanner, RulePlanner};

/// The stand-in planner, faster than real time.
#[test]
fn climbs_the_step_over_slcan_and_scip_ptys() {
    climb_over_ptys(SPEEDUP, RulePlanner::experiment());
}

/// Algorithm 1 as on the robot: the paper's MIQP planner within its budget (at
/// most 60 % of the sample deadline), so the loop runs in real time (δ = 0.3 s); about a minute.
#[test]
fn climbs_the_step_with_the_miqp_planner_in_real_time() {
    climb_over_ptys(1.0, MpcPlanner::experiment().unwrap());
}

fn climb_over_ptys<P: HeadPlanner>(speedup: f64, planner: P) {
    let planner_name = planner.name();
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(speedup);
    // The robot side: module controllers on a virtual bus, an SLCAN adapter on a pty.
    let bus = VirtualBus::default();
    let robot_node = bus.node();
    let adapter_node = bus.node();
    let PtyPair { master, slave_path } = PtyPair::open().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let adapter = spawn_slcan_adapter(master, adapter_node, Arc::clone(&stop)).unwrap();
    // The LRF on a second pty; the slave stays open so the master never reads EOF.
    let pty = nix::pty::openpty(None, None).unwrap();
    let lrf_path = std::fs::read_link(format!("/proc/self/fd/{}", pty.slave.as_raw_fd())).unwrap();
    let device = SerialPort::wrap(std::fs::File::from(pty.master)).unwrap();
    let robot = VirtualRobot::spawn(robot_config(&sc, &cfg, FirmwareFaults::default()), robot_node, device).unwrap();

    // The PC side, by path.
    let mut can = SlcanPort::open(&slave_path, SlcanConfig::default()).unwrap();
    let mut lrf = start_lrf(SerialPort::open(&lrf_path).unwrap());
    let t0 = Instant::now();
    let (report, log) = run_loop(&cfg, &sc, &mut can, &mut lrf, planner);
    let wall = t0.elapsed();
    let world = robot.world();
    let (up, pen, head) = {
        let w = world.lock().unwrap();
        (w.body_up(), w.max_penetration(), w.head())
    };
    eprintln!("pty climb: {:?}, {} samples in {wall:?}, timing {:?}, counters {:?}, head {head:?}", report.ending, report.samples, report.timing, report.counters);
    assert!(matches!(report.ending, Ending::Completed), "{:?}", report.ending);
    assert!(up, "the virtual body is not on the front plane");
    assert_eq!(pen, 0.0, "the body entered the step");
    assert!(report.safe_stop.as_ref().is_some_and(|s| s.sent.is_ok()));
    assert_few_misses(&report.timing);
    assert_eq!(log.last().unwrap()["ending"], "completed");
    // Every sample is in the log, and the head went up and came down on the step.
    let max_z = log.iter().filter_map(|l| l["head_z"].as_f64()).fold(0.0, f64::max);
    assert!(max_z > 0.1, "head never rose above the step: {max_z}");
    let plans = |kind: &str| log.iter().filter(|l| l["plan"] == kind).count();
    eprintln!("plans: {:?}", ["simple", "optimal", "incumbent", "fallback_shifted", "rule", "hold"].map(|k| (k, plans(k))));
    assert_eq!(plans("hold"), 0, "the planner failed");
    if planner_name == "miqp" {
        // Within budget the MIQP's own plans dominate; the shifted fallback is rare.
        let miqp = plans("optimal") + plans("incumbent");
        assert!(miqp > 0 && plans("fallback_shifted") * 10 <= miqp, "the MIQP seldom planned");
    }
    let fw = robot.shutdown().unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    adapter.join().unwrap().unwrap();
    assert_eq!(fw.firmware.applied, report.samples, "{:?}", fw.firmware);
    // One safe stop at the end. The loop resends it once when the modules'
    // acknowledgements are late (50 ms; a VM stall does that), with the same cmd_seq.
    assert_eq!(fw.firmware.hold_requests, 1, "{:?}", fw.firmware);
    assert!((1..=2).contains(&fw.firmware.holds), "{:?}", fw.firmware);
    drop(pty.slave);
}
