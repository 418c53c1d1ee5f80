//! `stepclimb simulate [--scenario NAME | --config FILE] [--seed N] [--monte-carlo K]
//! [--json] [--out DIR] [--planner miqp|rule] [--budget S]`: the closed-loop climb in
//! simulation (the `snake` crate), one run with a report folder, or K randomised runs.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use serde_json::{json, Value};
use snake::climb::{Fallback, HeadPlanner, MpcPlanner, RulePlanner};
use snake::rng::Rng;
use snake::sim::{run_with, Percentiles, Scenario, Summary};
use snake::world::World;

#[derive(clap::Args, Default)]
pub struct SimulateArgs {
    /// Built-in scenario: experiment, low-step, high-step, far-step, slippery, staircase.
    #[arg(long, conflicts_with = "config")]
    pub scenario: Option<String>,
    /// JSON file: {"step_height", "step_distance", "steps", "tread", "slip", "droop",
    /// "vx_des", "t_max", "seed"} (all optional; the experiment fills the rest).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Noise seed (Monte Carlo: the first case's seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run K randomised cases on all cores instead of one.
    #[arg(long)]
    pub monte_carlo: Option<usize>,
    /// Print one JSON summary object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Report folder (single runs; default `stepclimb-report`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Head planner: `miqp+rule` (default: the paper's MIQP, and the stand-in on the
    /// samples where the MIQP finds no plan in its budget), `miqp` (MIQP only; the head
    /// holds still when it fails), or `rule` (the stand-in only).
    #[arg(long, default_value = "miqp+rule")]
    pub planner: String,
    /// Planner time budget per sample, s.
    #[arg(long)]
    pub budget: Option<f64>,
}

fn planner(name: &str) -> Result<Box<dyn HeadPlanner>, String> {
    match name {
        "miqp" => Ok(Box::new(MpcPlanner::experiment().map_err(|e| e.to_string())?)),
        "rule" => Ok(Box::new(RulePlanner::experiment())),
        // "" is the Default of SimulateArgs (the no-argument run).
        "miqp+rule" | "" => Ok(Box::new(Fallback {
            primary: MpcPlanner::experiment().map_err(|e| e.to_string())?,
            backup: RulePlanner::experiment(),
        })),
        _ => Err(format!("unknown planner {name:?} (miqp, rule, miqp+rule)")),
    }
}

fn scenario(a: &SimulateArgs) -> Result<Scenario, String> {
    let mut sc = match (&a.scenario, &a.config) {
        (_, Some(path)) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            let v: Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            from_config(&v)?
        }
        (Some(name), None) => Scenario::named(name).map_err(|e| e.to_string())?,
        (None, None) => Scenario::experiment(),
    };
    if let Some(s) = a.seed {
        sc.seed = s;
    }
    if let Some(b) = a.budget {
        sc.climb.budget_s = b;
    }
    Ok(sc)
}

fn from_config(v: &Value) -> Result<Scenario, String> {
    let obj = v.as_object().ok_or("config must be a JSON object")?;
    let known = ["name", "step_height", "step_distance", "steps", "tread", "slip", "droop", "vx_des", "t_max", "seed"];
    if let Some(k) = obj.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(format!("unknown config key {k:?} (known: {})", known.join(", ")));
    }
    let num = |k: &str| -> Result<Option<f64>, String> {
        match obj.get(k) {
            None => Ok(None),
            Some(x) => x.as_f64().map(Some).ok_or(format!("{k} must be a number")),
        }
    };
    let mut sc = Scenario::experiment();
    sc.name = obj.get("name").and_then(Value::as_str).unwrap_or("config").to_string();
    let h = num("step_height")?.unwrap_or(0.1);
    let d = num("step_distance")?.unwrap_or(0.8);
    let steps = num("steps")?.unwrap_or(1.0);
    if !(steps >= 1.0 && steps.fract() == 0.0) {
        return Err("steps must be a positive integer".into());
    }
    sc.world = if steps > 1.0 {
        World::staircase(d, h, num("tread")?.unwrap_or(2.2), steps as usize)
    } else {
        World::single_step(d, h)
    }
    .map_err(|e| e.to_string())?;
    if let Some(s) = num("slip")? {
        sc.slip = s;
    }
    if let Some(s) = num("droop")? {
        sc.droop = s;
    }
    if let Some(s) = num("vx_des")? {
        sc.climb.vx_des = s;
    }
    if let Some(s) = num("t_max")? {
        sc.t_max = s;
    }
    // Seeds are 64-bit: through f64 they would lose their low bits.
    if let Some(s) = obj.get("seed") {
        sc.seed = s.as_u64().ok_or("seed must be a non-negative integer")?;
    }
    sc.validate().map_err(|e| e.to_string())?;
    Ok(sc)
}

pub fn run(a: &SimulateArgs) -> Result<ExitCode, String> {
    if let Some(k) = a.monte_carlo {
        return monte_carlo(a, k);
    }
    let sc = scenario(a)?;
    let tty = std::io::stderr().is_terminal() && !a.json;
    let mut last_print = -1e9;
    let p = planner(&a.planner)?;
    let (summary, log) = run_with(&sc, p, |r, _| {
        if tty && r.t - last_print >= 3.0 {
            last_print = r.t;
            let est = r.estimate.map_or("step not found".to_string(), |e| {
                format!("x̃_s {:.3} z̃_s {:.3} ± {:.3}", e.x_s, e.z_s, e.z_err)
            });
            eprintln!(
                "t {:6.1} s  state {}  head ({:.3}, {:.3}) m  m={:2}  {est}  {} {:.1} ms",
                r.t,
                r.state,
                r.head_true[0],
                r.head_true[1],
                r.m,
                r.plan.as_str(),
                1e3 * r.solve_time_s
            );
        }
    })
    .map_err(|e| e.to_string())?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("stepclimb-report"));
    let files = snake::report::write_report(&out, &sc, &summary, &log).map_err(|e| e.to_string())?;
    if a.json {
        println!("{}", snake::report::summary_json(&summary));
    } else {
        print_summary(&summary);
        println!("report: {} ({})", out.display(), files.join(", "));
    }
    Ok(if summary.success { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// A time of the run (landing, body up), or "never".
fn when(v: Option<f64>) -> String {
    v.map_or("never".to_string(), |t| format!("{t:.1} s"))
}

fn print_summary(s: &Summary) {
    println!("scenario {} (seed {}, planner {}, slip {:.2})", s.scenario, s.seed, s.planner, s.slip);
    println!("  success        {}", s.success);
    println!("  collisions     {} (deepest {:.4} m)", s.collisions, s.max_penetration_m);
    println!("  head landed    {}", when(s.head_landed_s));
    println!("  body up        {}", when(s.body_up_s));
    println!("  height         true {:?} estimated {:?} ± {:?} m", s.true_heights, s.final_heights, s.final_z_err);
    println!("  odometry       {:.3} m believed, {:.3} m true", s.odometry_m, s.true_travel_m);
    println!(
        "  solve time     p50 {:.2} ms  p90 {:.2} ms  p99 {:.2} ms  max {:.2} ms  ({} solves)",
        1e3 * s.solve_time.p50,
        1e3 * s.solve_time.p90,
        1e3 * s.solve_time.p99,
        1e3 * s.solve_time.max,
        s.solve_time.count
    );
    println!("  planner        {} failed samples (held still){}", s.planner_failures, s.first_planner_error.as_ref().map_or(String::new(), |e| format!("; first: {e}")));
    println!("  wall time      {:.2} s for {:.1} s simulated ({:.0}× real time)", s.wall_time_s, s.sim_time_s, s.sim_time_s / s.wall_time_s.max(1e-9));
}

/// Case `i` of a Monte Carlo run: height within Assumption 1, distance, seed, slippage.
fn mc_case(base: &Scenario, seed: u64, i: usize) -> Scenario {
    let mut rng = Rng::new(seed ^ (0x5851_F42D_4C95_7F2D_u64.wrapping_mul(i as u64 + 1)));
    let l = base.robot.module_length();
    let h = rng.range(0.02, 0.9 * l);
    let d = rng.range(0.3, 1.5);
    let mut sc = base.clone();
    sc.name = format!("mc-{i}");
    sc.world = World::single_step(d, h).unwrap_or_else(|_| base.world.clone());
    sc.slip = rng.range(1.0, 4.0);
    // A slipping robot is slower in truth: give it the time it needs.
    sc.t_max = base.t_max * sc.slip;
    sc.seed = rng.next_u64();
    sc
}

fn monte_carlo(a: &SimulateArgs, k: usize) -> Result<ExitCode, String> {
    let base = scenario(a)?;
    let seed = a.seed.unwrap_or(1);
    planner(&a.planner)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(k.max(1));
    let t0 = std::time::Instant::now();
    let mut results: Vec<(usize, Result<Summary, String>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let base = &base;
                let name = a.planner.as_str();
                s.spawn(move || {
                    let mut out = Vec::new();
                    for i in (t..k).step_by(threads) {
                        let sc = mc_case(base, seed, i);
                        let r = planner(name)
                            .and_then(|p| run_with(&sc, p, |_, _| {}).map(|(s, _)| s).map_err(|e| e.to_string()));
                        // Always, on stderr: a long run stopped early still says what it did.
                        match &r {
                            Ok(s) => eprintln!(
                                "case {i:4}: {} h {:.3} m, slip {:.2}, landed {}, up {}, {} collisions{}, {:.1} s wall, slowest solve {:.1} ms",
                                if s.success { "ok    " } else { "FAILED" },
                                s.true_heights.first().copied().unwrap_or(0.0),
                                s.slip,
                                when(s.head_landed_s),
                                when(s.body_up_s),
                                s.collisions,
                                if s.passed_early { ", passed the observation edge early" } else { "" },
                                s.wall_time_s,
                                1e3 * s.solve_time.max
                            ),
                            Err(e) => eprintln!("case {i:4}: error {e}"),
                        }
                        out.push((i, r));
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect()
    });
    results.sort_by_key(|r| r.0);
    let wall = t0.elapsed().as_secs_f64();
    let mut ok = 0;
    let mut collisions = 0;
    // Cases whose head passed the edge its last plan was made with while observations
    // were still needed (a success may have them; the report lists them).
    let mut early = Vec::new();
    let mut errors = Vec::new();
    let mut failures = Vec::new();
    let mut solve = Vec::new();
    let mut rtf = Vec::new();
    let mut landed = Vec::new();
    let mut up = Vec::new();
    for (i, r) in &results {
        match r {
            Ok(s) => {
                if s.success {
                    ok += 1;
                } else {
                    failures.push(json!({"case": i, "seed": s.seed, "end": s.end, "collisions": s.collisions, "heights": s.true_heights, "slip": s.slip, "planner_failures": s.planner_failures}));
                }
                collisions += s.collisions;
                if s.passed_early {
                    early.push(json!({"case": i, "seed": s.seed, "heights": s.true_heights, "slip": s.slip}));
                }
                solve.push(s.solve_time.p50);
                solve.push(s.solve_time.max);
                rtf.push(s.sim_time_s / s.wall_time_s.max(1e-9));
                landed.extend(s.head_landed_s);
                up.extend(s.body_up_s);
            }
            Err(e) => errors.push(format!("case {i}: {e}")),
        }
    }
    let rate = ok as f64 / k.max(1) as f64;
    let st = Percentiles::of(&mut solve);
    let rt = Percentiles::of(&mut rtf);
    let hl = Percentiles::of(&mut landed);
    let bu = Percentiles::of(&mut up);
    if a.json {
        println!(
            "{}",
            json!({
                "cases": k, "success": rate, "successes": ok, "collisions": collisions, "passed_edge_before_observing": early,
                "head_landed_s": {"p50": hl.p50, "max": hl.max}, "body_up_s": {"p50": bu.p50, "max": bu.max},
                "solve_time_p50_s": st.p50, "solve_time_p90_s": st.p90, "solve_time_p99_s": st.p99, "solve_time_max_s": st.max,
                "real_time_factor_min": rtf_min(&results), "real_time_factor_p50": rt.p50,
                "wall_time_s": wall, "threads": threads, "failures": failures, "errors": errors,
            })
        );
    } else {
        println!("Monte Carlo: {k} cases on {threads} threads in {wall:.1} s (planner {})", a.planner);
        println!("  success      {ok}/{k} ({:.1} %)", 100.0 * rate);
        println!("  collisions   {collisions}");
        println!("  passed the observation edge early: {} cases {:?}", early.len(), early);
        println!("  head landed  p50 {:.1} s  max {:.1} s;  body up p50 {:.1} s  max {:.1} s", hl.p50, hl.max, bu.p50, bu.max);
        println!(
            "  solve time   (per-case p50 and max) p50 {:.2} ms  p90 {:.2} ms  p99 {:.2} ms  max {:.2} ms",
            1e3 * st.p50,
            1e3 * st.p90,
            1e3 * st.p99,
            1e3 * st.max
        );
        println!("  real time    ×{:.0} median, ×{:.0} slowest case", rt.p50, rtf_min(&results));
        for f in &failures {
            println!("  FAILED {f}");
        }
        for e in &errors {
            println!("  ERROR {e}");
        }
    }
    Ok(if ok == k { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn rtf_min(results: &[(usize, Result<Summary, String>)]) -> f64 {
    results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .map(|s| s.sim_time_s / s.wall_time_s.max(1e-9))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_seed_keeps_all_64_bits_and_must_be_an_integer() {
        let sc = from_config(&json!({"seed": 3530719337237958115u64})).unwrap();
        assert_eq!(sc.seed, 3530719337237958115);
        assert!(from_config(&json!({"seed": 1.5})).unwrap_err().contains("seed"));
        assert!(from_config(&json!({"seed": -1})).unwrap_err().contains("seed"));
    }
}
