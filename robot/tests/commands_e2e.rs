//! The two commands as separate processes, as on the bench: `stepclimb virtual-robot`
//! puts the simulated robot behind an SLCAN adapter and a URG-04LX on pseudo-terminals,
//! and `stepclimb run` opens them by path and climbs the step.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const STEPCLIMB: &str = env!("CARGO_BIN_EXE_stepclimb");

/// Faster than real time, as the in-process loop tests (see `common::SPEEDUP`).
const SPEEDUP: f64 = 2.5;

/// A scratch folder of this test process.
fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stepclimb-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Kills the child when the test ends, passed or not.
struct Reaped(Child);
impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn wait_for_links(paths: &[&Path], timeout: Duration) {
    let t0 = Instant::now();
    while !paths.iter().all(|p| p.exists()) {
        assert!(t0.elapsed() < timeout, "the virtual robot never linked {paths:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn stepclimb_run_climbs_behind_stepclimb_virtual_robot() {
    let dir = scratch();
    let (can, lrf, cfg, log) = (dir.join("can"), dir.join("lrf"), dir.join("loop.json"), dir.join("run.jsonl"));
    let _ = std::fs::remove_file(&log);
    std::fs::write(&cfg, format!("{{\"time_scale\": {SPEEDUP}}}")).unwrap();

    let mut robot = Command::new(STEPCLIMB)
        .args(["virtual-robot", "--bus", &format!("slcan:{}", can.display()), "--lrf"])
        .arg(&lrf)
        .args(["--time-scale", &SPEEDUP.to_string(), "--seconds", "300"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = robot.stderr.take().unwrap();
    let robot = Reaped(robot);
    let (tx, said) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    wait_for_links(&[&can, &lrf], Duration::from_secs(20));

    let run = Command::new(STEPCLIMB)
        .args(["run", "--bus", &format!("slcan:{}", can.display()), "--lrf"])
        .arg(&lrf)
        .arg("--config")
        .arg(&cfg)
        .args(["--planner", "rule", "--log"])
        .arg(&log)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout} / {}", String::from_utf8_lossy(&run.stderr)));
    assert!(run.status.success(), "{summary}");
    assert_eq!(summary["ending"], "completed", "{summary}");
    assert_eq!(summary["safe_stop_sent"], true, "{summary}");
    let samples = summary["samples"].as_u64().unwrap();
    assert!(samples > 100, "{summary}");
    // Isolated misses are the VM's scheduling, not the loop (see common::assert_few_misses).
    assert!(summary["deadline_misses"].as_u64().unwrap() * 50 <= samples, "{summary}");

    // The log on disk: one line per sample and the end record.
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.iter().filter(|l| l["record"] == "sample").count() as u64, samples);
    assert_eq!(lines.last().unwrap()["ending"], "completed");

    // The world behind the wires agrees: the body is up, and never entered the step.
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut body_up = None;
    while body_up.is_none() && Instant::now() < deadline {
        if let Ok(line) = said.recv_timeout(Duration::from_millis(200)) {
            if line.contains("body up after") {
                body_up = Some(line);
            }
        }
    }
    let line = body_up.expect("the virtual robot never reported the body up");
    assert!(line.ends_with("deepest penetration 0 m"), "{line}");
    drop(robot);
    let _ = std::fs::remove_dir_all(&dir);
}
