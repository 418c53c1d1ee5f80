//! The loop against the in-process virtual robot: it climbs, and every fault stops it
//! safely with a reason that says why.

mod common;

use std::time::Duration;

use common::{assert_few_misses, in_process, loop_config, one_loop_at_a_time, run_loop, scenario, SPEEDUP};
use robot::can::{CanError, ErrorFrame, Fault, FaultRule};
use robot::control_loop::{Ending, StopReason};
use robot::module_protocol::{FrameId, HardwareError, JointId, MessageType, ModuleId, Node, TripReason};
use robot::virtual_robot::{FirmwareFaults, LrfLine, ServoErrorInjection};
use snake::climb::RulePlanner;

fn telemetry_id(module: u8, part: u8) -> robot::can::StandardId {
    // id = type << 7 | node << 3 | index (PROTOCOL.md §3).
    let raw = (6u16 << 7) | (u16::from(module) << 3) | u16::from(part);
    let id = FrameId::from_raw(raw).unwrap();
    assert_eq!(id.kind, MessageType::Telemetry);
    assert_eq!(id.node, Node::Module(ModuleId::new(module).unwrap()));
    id.standard_id()
}

#[test]
fn climbs_the_step_in_process() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let t0 = std::time::Instant::now();
    let (report, log) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let wall = t0.elapsed();
    let world = h.robot.world();
    let w = world.lock().unwrap();
    eprintln!("in-process climb: {report:?} in {wall:?}, head {:?}, penetration {}", w.head(), w.max_penetration());
    assert!(matches!(report.ending, Ending::Completed), "{:?}", report.ending);
    assert!(w.body_up(), "the virtual body must be on the front plane: {:?}", w.body().mode);
    assert_eq!(w.max_penetration(), 0.0, "the body entered the step");
    assert!(report.safe_stop.as_ref().is_some_and(|s| s.sent.is_ok()));
    assert_eq!(log.last().unwrap()["record"], "end");
    assert_eq!(log.last().unwrap()["ending"], "completed");
    assert_eq!(log.len() as u64, report.samples + 1);
    assert_eq!(report.timing.samples, report.samples);
    assert_few_misses(&report.timing);
}

fn stopped(report: &robot::control_loop::RunReport) -> &StopReason {
    match &report.ending {
        Ending::Stopped(r) => r,
        other => panic!("expected a safe stop, got {other:?}"),
    }
}

#[test]
fn dropped_telemetry_stops_with_telemetry_lost() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    // Module 3's state frames vanish from the 20th on.
    h.bus.add_fault(FaultRule::new(Fault::Drop).from_node(h.robot_id).with_id(telemetry_id(3, 0)).after(20).always());
    let (report, log) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let r = stopped(&report);
    match r {
        StopReason::Watchdog { trip, .. } => {
            assert!(matches!(trip.reason, TripReason::TelemetryTimeout { module, .. } if module == ModuleId::new(3).unwrap()), "{r}")
        }
        other => panic!("wrong reason: {other}"),
    }
    assert!(report.counters.incomplete_samples >= 1);
    assert!(report.safe_stop.as_ref().unwrap().sent.is_ok());
    assert_eq!(log.last().unwrap()["ending"], "telemetry_lost");
    assert!(h.bus.stats().dropped >= 1);
}

#[test]
fn delayed_telemetry_stops_and_names_the_stale_frames() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    // Module 5's servo frames arrive two periods late: always stale.
    let late = cfg.period() * 2;
    h.bus.add_fault(FaultRule::new(Fault::DelayFor(late)).from_node(h.robot_id).with_id(telemetry_id(5, 1)).after(10).always());
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let r = stopped(&report);
    let StopReason::Watchdog { trip, last_frame_problem } = r else { panic!("wrong reason: {r}") };
    assert!(matches!(trip.reason, TripReason::TelemetryTimeout { module, .. } if module == ModuleId::new(5).unwrap()), "{r}");
    assert!(report.counters.rejected_frames >= 1, "{:?}", report.counters);
    let text = format!("{}", last_frame_problem.as_ref().expect("the stale frames are reported"));
    assert!(text.contains("stale"), "{text}");
}

#[test]
fn corrupted_status_bytes_stop_with_telemetry_lost_and_the_decode_error() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    // Mode Active (4) ^ 2 = 6: no such mode, the frame does not decode.
    let xor = [0, 0x02, 0, 0, 0, 0, 0, 0];
    h.bus.add_fault(FaultRule::new(Fault::Corrupt { xor }).from_node(h.robot_id).with_id(telemetry_id(2, 0)).after(10).always());
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let r = stopped(&report);
    let StopReason::Watchdog { trip, last_frame_problem } = r else { panic!("wrong reason: {r}") };
    assert!(matches!(trip.reason, TripReason::TelemetryTimeout { module, .. } if module == ModuleId::new(2).unwrap()), "{r}");
    assert!(matches!(last_frame_problem, Some(robot::control_loop::FrameProblem::Undecodable(_))), "{r}");
    assert!(report.counters.undecodable_frames >= 1);
}

#[test]
fn corrupted_positions_stop_with_a_tracking_error() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    // The pitch angle of module 4 (ψ4) jumps by 0x40 << 8 steps = 1.6 rad.
    let xor = [0, 0, 0, 0, 0, 0x40, 0, 0];
    h.bus.add_fault(FaultRule::new(Fault::Corrupt { xor }).from_node(h.robot_id).with_id(telemetry_id(4, 0)).after(15).times(1));
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let r = stopped(&report);
    assert!(matches!(r, StopReason::TrackingError { joint, .. } if *joint == JointId::pitch(4).unwrap()), "{r}");
}

#[test]
fn servo_hardware_error_stops_with_servo_fault() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let joint = JointId::yaw(6).unwrap();
    let faults = FirmwareFaults {
        servo_error: Some(ServoErrorInjection { at_sync: 12, joint, bits: HardwareError::OVERHEATING }),
    };
    let mut h = in_process(&sc, &cfg, faults);
    let (report, log) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    let r = stopped(&report);
    match r {
        StopReason::ServoFault { joint: j, health } => {
            assert_eq!(*j, joint);
            assert!(health.hardware.has(HardwareError::OVERHEATING), "{r}");
        }
        other => panic!("wrong reason: {other}"),
    }
    assert!((10..=14).contains(&report.samples), "stopped at sample {}", report.samples);
    assert_eq!(log.last().unwrap()["ending"], "servo_fault");
    // The hold went out (the faulty module refuses it; the others hold).
    let stats = h.robot.shutdown().unwrap().firmware;
    assert!(stats.holds >= 1, "{stats:?}");
}

#[test]
fn bus_off_stops_with_can_bus() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let bus = h.bus.clone();
    let pc = h.pc_id;
    let t = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(1000));
        bus.force_bus_off(pc);
    });
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    t.join().unwrap();
    let r = stopped(&report);
    assert!(matches!(r, StopReason::Can(CanError::BusOff)), "{r}");
    // A bus-off controller cannot send the hold; the report says so.
    assert!(matches!(report.safe_stop.as_ref().unwrap().sent, Err(CanError::BusOff)));
}

#[test]
fn bus_off_error_frame_stops_with_can_bus() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let bus = h.bus.clone();
    let t = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(1000));
        bus.inject_error_frame(ErrorFrame::bus_off());
    });
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment());
    t.join().unwrap();
    let r = stopped(&report);
    assert!(matches!(r, StopReason::Can(CanError::BusOff)), "{r}");
}

#[test]
fn silent_lrf_stops_with_lrf_silent() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let robot = &h.robot;
    let (report, log) = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(Duration::from_millis(1000));
            robot.set_lrf_line(LrfLine::Silent);
        });
        run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment())
    });
    let r = stopped(&report);
    assert!(matches!(r, StopReason::LrfSilent { silent_for, timeout } if silent_for > timeout), "{r}");
    assert_eq!(log.last().unwrap()["ending"], "lrf_silent");
    assert!(report.samples > 5);
}

#[test]
fn lrf_garbage_stops_with_lrf_garbage() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let robot = &h.robot;
    let (report, _) = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(Duration::from_millis(1000));
            robot.set_lrf_line(LrfLine::Garbage);
        });
        run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, RulePlanner::experiment())
    });
    let r = stopped(&report);
    assert!(matches!(r, StopReason::LrfGarbage { count, .. } if *count >= 1), "{r}");
}

/// A planner that never finds a plan.
struct Infeasible;
impl snake::climb::HeadPlanner for Infeasible {
    fn plan(&mut self, _: snake::climb::HeadState, _: u32, _: &snake::estimation::Estimate, _: f64) -> Result<snake::climb::PlanInfo, snake::SnakeError> {
        Err(snake::SnakeError::Planner("no feasible plan (test)".into()))
    }
    fn name(&self) -> &'static str {
        "infeasible"
    }
}

#[test]
fn infeasible_planner_stops_after_its_fallbacks() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let mut cfg = loop_config(SPEEDUP);
    cfg.max_planner_failures = 5;
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, Infeasible);
    let r = stopped(&report);
    assert!(matches!(r, StopReason::PlannerInfeasible { failures: 5, error } if error.contains("no feasible plan")), "{r}");
}

/// A planner too slow for the period.
struct Slow(RulePlanner, Duration);
impl snake::climb::HeadPlanner for Slow {
    fn plan(&mut self, s: snake::climb::HeadState, m: u32, e: &snake::estimation::Estimate, b: f64) -> Result<snake::climb::PlanInfo, snake::SnakeError> {
        std::thread::sleep(self.1);
        self.0.plan(s, m, e, b)
    }
    fn name(&self) -> &'static str {
        "slow"
    }
}

#[test]
fn missed_deadlines_stop_the_loop() {
    let _serial = one_loop_at_a_time();
    let sc = scenario();
    let cfg = loop_config(SPEEDUP);
    let mut h = in_process(&sc, &cfg, FirmwareFaults::default());
    let slow = Slow(RulePlanner::experiment(), cfg.period().mul_f64(0.95));
    let (report, _) = run_loop(&cfg, &sc, &mut h.pc, &mut h.lrf, slow);
    let r = stopped(&report);
    assert!(matches!(r, StopReason::Watchdog { trip, .. } if matches!(trip.reason, TripReason::DeadlinesMissed { consecutive: 3 })), "{r}");
    assert!(report.timing.misses >= 3);
}
