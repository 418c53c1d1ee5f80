//! `stepclimb run --bus socketcan:IFACE|slcan:PATH --lrf PATH [--config FILE]
//! [--planner miqp|rule] [--budget S] [--log FILE]`: Algorithm 1 on the robot.

use std::path::PathBuf;
use std::process::ExitCode;

use robot::can::{CanBus, SlcanConfig, SlcanPort};
use robot::control_loop::{run as run_loop, ClimbSetup, Ending, LoopConfig, SampleLog};
use robot::lrf::protocol::CommandKind;
use robot::lrf::{Driver, SerialPort};
use serde_json::json;
use snake::climb::{HeadPlanner, MpcPlanner, RulePlanner};

#[derive(clap::Args)]
pub struct RunArgs {
    /// CAN bus: `socketcan:IFACE` (feature `socketcan`) or `slcan:PATH`.
    #[arg(long)]
    pub bus: String,
    /// The URG-04LX serial device.
    #[arg(long)]
    pub lrf: PathBuf,
    /// JSON file with loop settings (keys of `LoopConfig::apply_json`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Head planner: `miqp` (default) or `rule`.
    #[arg(long, default_value = "miqp")]
    pub planner: String,
    /// Planner time budget per sample, s (model time).
    #[arg(long)]
    pub budget: Option<f64>,
    /// Sample log (JSON lines, appended).
    #[arg(long, default_value = "stepclimb-run.jsonl")]
    pub log: PathBuf,
}

fn open_bus(spec: &str) -> Result<Box<dyn CanBus>, String> {
    match spec.split_once(':') {
        Some(("slcan", path)) => Ok(Box::new(SlcanPort::open(path, SlcanConfig::default()).map_err(|e| format!("{path}: {e}"))?)),
        #[cfg(feature = "socketcan")]
        Some(("socketcan", iface)) => Ok(Box::new(robot::can::SocketCanBus::open(iface).map_err(|e| format!("{iface}: {e}"))?)),
        #[cfg(not(feature = "socketcan"))]
        Some(("socketcan", _)) => Err("this stepclimb was built without the `socketcan` feature".into()),
        _ => Err(format!("--bus must be socketcan:IFACE or slcan:PATH, got {spec:?}")),
    }
}

pub fn run(a: &RunArgs) -> Result<ExitCode, String> {
    let mut cfg = LoopConfig::experiment();
    if let Some(path) = &a.config {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        cfg.apply_json(&v).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let mut setup = ClimbSetup::experiment();
    setup.climb.delta = cfg.delta_s;
    if let Some(b) = a.budget {
        setup.climb.budget_s = b;
    }
    let planner: Box<dyn HeadPlanner> = match a.planner.as_str() {
        "miqp" => Box::new(MpcPlanner::experiment().map_err(|e| e.to_string())?),
        "rule" => Box::new(RulePlanner::experiment()),
        p => return Err(format!("unknown planner {p:?} (miqp, rule)")),
    };
    let mut bus = open_bus(&a.bus)?;
    let port = SerialPort::open(&a.lrf).map_err(|e| format!("{}: {e}", a.lrf.display()))?;
    let mut lrf = Driver::new(port);
    lrf.connect().map_err(|e| format!("LRF: {e}"))?;
    lrf.laser_on().map_err(|e| format!("LRF: {e}"))?;
    let md = lrf.full_scan_request(CommandKind::Md);
    lrf.start_streaming(md).map_err(|e| format!("LRF: {e}"))?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&a.log)
        .map_err(|e| format!("{}: {e}", a.log.display()))?;
    let mut log = SampleLog::new(file);
    let report = run_loop(&cfg, &setup, &mut *bus, &mut lrf, planner, &mut log);
    let _ = lrf.stop();
    let (ending, reason, code) = match &report.ending {
        Ending::Completed => ("completed", String::new(), 0),
        Ending::SampleLimit => ("sample_limit", String::new(), 0),
        Ending::Stopped(r) => (r.kind(), r.to_string(), 1),
    };
    let t = report.timing;
    let summary = json!({
        "ending": ending, "reason": reason, "samples": report.samples,
        "work_min_s": t.min_s, "work_median_s": t.median_s, "work_p99_s": t.p99_s, "work_max_s": t.max_s,
        "deadline_misses": t.misses, "late_starts": t.late_starts,
        "safe_stop_sent": report.safe_stop.as_ref().map(|s| s.sent.is_ok()),
        "rejected_frames": report.counters.rejected_frames, "undecodable_frames": report.counters.undecodable_frames,
        "incomplete_samples": report.counters.incomplete_samples, "planner_failures": report.counters.planner_failures,
        "log": a.log.display().to_string(),
    });
    println!("{summary}");
    Ok(ExitCode::from(code))
}
