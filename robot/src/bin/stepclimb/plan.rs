//! `stepclimb plan`: one MIQP plan (Figs. 9/10) or the receding horizon on the ideal
//! double integrator, with JSON, SVG and MPS output.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mpc::sim::{closed_loop, ClosedLoop};
use mpc::{Formulation, Params, Plan, Planner};
use serde_json::{json, Value};
use solver::mps::{write_file, Format};

#[derive(clap::Args)]
pub struct PlanArgs {
    /// Built-in parameter set.
    #[arg(long, value_parser = ["example1", "experiment"], default_value = "example1")]
    pub scenario: String,
    /// Parameters from a .json or .toml file instead of the built-in set.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Impose the transition constraints (Remark 1).
    #[arg(long)]
    pub transition: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Draw the plan (and the closed-loop path) as SVG, like Figs. 9/10.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Run the receding horizon until the head has landed.
    #[arg(long)]
    pub closed_loop: bool,
    /// Write every problem solved as MPS (free format) into this directory.
    #[arg(long)]
    pub export_mps: Option<PathBuf>,
    /// Solver budget per sample, seconds (default: none for one plan, δ in closed loop).
    #[arg(long)]
    pub budget: Option<f64>,
    /// Closed loop: stop after this many samples.
    #[arg(long, default_value_t = 500)]
    pub max_samples: usize,
}

pub fn run(a: &PlanArgs) -> Result<ExitCode, String> {
    let mut p = match &a.params {
        Some(f) => Params::from_file(f).map_err(|e| e.to_string())?,
        None if a.scenario == "experiment" => Params::experiment(),
        None => Params::example1(),
    };
    p.transition |= a.transition;
    p.validate().map_err(|e| e.to_string())?;
    let name = format!("{}{}", a.scenario, if p.transition { "_transition" } else { "" });
    if let Some(d) = &a.export_mps {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    if a.closed_loop {
        run_closed_loop(a, &p, &name)
    } else {
        run_single(a, &p, &name)
    }
}

fn export(dir: &Path, file: &str, f: &Formulation) -> Result<(), String> {
    let path = dir.join(file);
    write_file(&path, &f.mps_model(file.trim_end_matches(".mps")), Format::Free).map_err(|e| e.to_string())
}

fn plan_json(plan: &Plan) -> Value {
    let samples: Vec<Value> = plan
        .samples
        .iter()
        .map(|s| {
            let names = ["i", "ii", "iii", "iv"];
            let regions: Vec<&str> = (0..4).filter(|&r| s.regions[r]).map(|r| names[r]).collect();
            json!({"t": s.t, "x": s.x, "z": s.z, "vx": s.vx, "vz": s.vz, "ux": s.ux, "uz": s.uz, "regions": regions})
        })
        .collect();
    json!({
        "status": plan.status.as_str(),
        "solver_status": plan.solver_status.as_str(),
        "start": plan.start.as_str(),
        "objective": plan.objective,
        "solve_time_s": plan.solve_time_s,
        "nodes": plan.nodes,
        "samples": samples,
    })
}

fn run_single(a: &PlanArgs, p: &Params, name: &str) -> Result<ExitCode, String> {
    let mut planner = Planner::new(p.clone()).map_err(|e| e.to_string())?;
    let sc = p.scenario;
    let budget = a.budget.unwrap_or(f64::INFINITY);
    let plan = planner.plan(sc.start, p.m_bar, sc.estimate, budget).map_err(|e| e.to_string())?.clone();
    if let Some(d) = &a.export_mps {
        export(d, &format!("{name}.mps"), planner.formulation())?;
    }
    if let Some(f) = &a.svg {
        std::fs::write(f, svg(p, &plan, None)).map_err(|e| format!("{}: {e}", f.display()))?;
    }
    let pr = &planner.formulation().problem;
    if a.json {
        let mut v = plan_json(&plan);
        v["scenario"] = json!(name);
        v["problem"] = json!({"columns": pr.n(), "binaries": pr.num_integers(), "rows": pr.m()});
        println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
    } else {
        println!(
            "{name}: {} columns ({} binaries), {} rows; status {} (solver {}), objective {:.9}, {:.2} ms, {} nodes",
            pr.n(),
            pr.num_integers(),
            pr.m(),
            plan.status.as_str(),
            plan.solver_status.as_str(),
            plan.objective,
            1e3 * plan.solve_time_s,
            plan.nodes
        );
        println!("{:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}  regions", "t", "x", "z", "vx", "vz", "ux", "uz");
        for s in &plan.samples {
            let r: String = (0..4).map(|i| if s.regions[i] { ['1', '2', '3', '4'][i] } else { '.' }).collect();
            println!(
                "{:6.2} {:8.4} {:8.4} {:+8.4} {:+8.4} {:+8.4} {:+8.4}  {r}",
                s.t, s.x, s.z, s.vx, s.vz, s.ux, s.uz
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn run_closed_loop(a: &PlanArgs, p: &Params, name: &str) -> Result<ExitCode, String> {
    let budget = a.budget.unwrap_or(p.delta);
    let mut first: Option<Plan> = None;
    let mut export_err = None;
    let run: ClosedLoop = closed_loop(p, budget, a.max_samples, |s, planner| {
        if first.is_none() {
            // The planner's last plan is this sample's; rebuild it for the figure.
            first = Some(first_plan(planner));
        }
        if let Some(d) = &a.export_mps {
            if let Err(e) = export(d, &format!("{name}_k{:04}.mps", s.k), planner.formulation()) {
                export_err.get_or_insert(e);
            }
        }
    })
    .map_err(|e| e.to_string())?;
    if let Some(e) = export_err {
        return Err(e);
    }
    if let Some(f) = &a.svg {
        if let Some(pl) = &first {
            std::fs::write(f, svg(p, pl, Some(&run))).map_err(|e| format!("{}: {e}", f.display()))?;
        }
    }
    let times: Vec<f64> = run.samples.iter().map(|s| s.solve_time_s).collect();
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
    let worst = sorted.last().copied().unwrap_or(f64::NAN);
    if a.json {
        let samples: Vec<Value> = run
            .samples
            .iter()
            .map(|s| {
                json!({"k": s.k, "t": s.t, "x": s.state.x, "z": s.state.z, "vx": s.state.vx, "vz": s.state.vz,
                       "ux": s.ux, "uz": s.uz, "m": s.m, "observed": s.observed, "status": s.status.as_str(),
                       "objective": s.objective, "solve_time_s": s.solve_time_s, "nodes": s.nodes,
                       "start": s.start.as_str()})
            })
            .collect();
        let v = json!({"scenario": name, "landed": run.landed, "budget_s": budget,
                       "median_solve_time_s": median, "worst_solve_time_s": worst, "samples": samples});
        println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
    } else {
        println!("{:>4} {:>6} {:>8} {:>8} {:>8} {:>8} {:>3} {:>16} {:>14} {:>9} {:>7} {:>9}", "k", "t", "x", "z", "vx", "vz", "m", "status", "objective", "time_ms", "nodes", "start");
        for s in &run.samples {
            println!(
                "{:4} {:6.2} {:8.4} {:8.4} {:+8.4} {:+8.4} {:3} {:>16} {:14.9} {:9.2} {:7} {:>9}",
                s.k, s.t, s.state.x, s.state.z, s.state.vx, s.state.vz, s.m, s.status.as_str(), s.objective,
                1e3 * s.solve_time_s, s.nodes, s.start.as_str()
            );
        }
        println!(
            "{name}: landed={} after {} samples ({:.1} s); solve time median {:.2} ms, worst {:.2} ms",
            run.landed,
            run.samples.len(),
            run.samples.len() as f64 * p.delta,
            1e3 * median,
            1e3 * worst
        );
    }
    Ok(if run.landed { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// The plan last handed out by `planner`, rebuilt from its solution vector.
fn first_plan(planner: &Planner) -> Plan {
    let f = planner.formulation();
    let lay = &f.layout;
    let x = planner.last_vector();
    let p = planner.params();
    let samples = (0..=lay.n)
        .map(|tau| {
            let (px, pz) = (x[lay.x(tau, 0)], x[lay.x(tau, 1)]);
            mpc::PlanSample {
                t: tau as f64 * p.prediction_period(),
                x: px,
                z: pz,
                vx: x[lay.x(tau, 2)],
                vz: x[lay.x(tau, 3)],
                ux: if tau < lay.n { x[lay.u(tau, 0)] } else { 0.0 },
                uz: if tau < lay.n { x[lay.u(tau, 1)] } else { 0.0 },
                regions: mpc::regions_of(p, &f.estimate, px, pz, mpc::planner::CHECK_TOL),
            }
        })
        .collect();
    Plan {
        samples,
        status: mpc::PlanStatus::Optimal,
        objective: f64::NAN,
        solve_time_s: 0.0,
        nodes: 0,
        solver_status: solver::miqp::MiqpStatus::Optimal,
        start: solver::miqp::StartOutcome::NotGiven,
    }
}

/// A hand-written SVG in the manner of Figs. 9/10: the step, the box of uncertainty,
/// the four regions, the plan and (closed loop) the executed path.
fn svg(p: &Params, plan: &Plan, run: Option<&ClosedLoop>) -> String {
    let e = p.scenario.estimate;
    let sc = p.scenario;
    let mut xs: Vec<f64> = plan.samples.iter().map(|s| s.x).collect();
    if let Some(r) = run {
        xs.extend(r.samples.iter().map(|s| s.state.x));
    }
    let x_lo = xs.iter().copied().fold(e.x_s - e.x_err - p.x_m, f64::min) - 0.05;
    let x_hi = (e.x_s - e.x_err + p.l).max(xs.iter().copied().fold(f64::MIN, f64::max)) + 0.05;
    let (z_lo, z_hi) = (-0.02, p.l + 0.03);
    let (w, h, pad) = (800.0, 800.0 * (z_hi - z_lo) / (x_hi - x_lo) + 60.0, 40.0);
    let sx = |x: f64| pad + (x - x_lo) / (x_hi - x_lo) * (w - 2.0 * pad);
    let sz = |z: f64| h - pad - (z - z_lo) / (z_hi - z_lo) * (h - 2.0 * pad);
    let mut s = String::new();
    let _ = writeln!(s, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" font-family="sans-serif" font-size="12">"#);
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let rect = |s: &mut String, x0: f64, x1: f64, z0: f64, z1: f64, style: &str| {
        let _ = writeln!(
            s,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" {style}/>"#,
            sx(x0),
            sz(z1),
            (sx(x1) - sx(x0)).max(0.0),
            (sz(z0) - sz(z1)).max(0.0)
        );
    };
    let a1 = e.x_s - e.x_err - p.x_m;
    let a3 = e.x_s - e.x_err + p.l;
    let regions = [
        ("(i)", x_lo, a1, 0.0, p.l, "#1f77b4"),
        ("(ii)", x_lo, a1, p.l.min(e.z_s + e.z_err), p.l, "#2ca02c"),
        ("(iii)", x_lo, a3, e.z_s + e.z_err, p.l, "#ff7f0e"),
        ("(iv)", e.x_s + e.x_err, a3, e.z_s - e.z_err, p.l, "#9467bd"),
    ];
    for (i, (label, x0, x1, z0, z1, c)) in regions.iter().enumerate() {
        rect(&mut s, *x0, *x1, *z0, *z1, &format!(r#"fill="{c}" fill-opacity="0.12" stroke="{c}" stroke-dasharray="4 3""#));
        let _ = writeln!(s, r#"<text x="{:.1}" y="{:.1}" fill="{c}">{label}</text>"#, sx(*x1) - 34.0, sz(*z1) + 14.0 + 14.0 * i as f64);
    }
    // The true step: rear plane, face, front plane.
    let _ = writeln!(
        s,
        r##"<path d="M{:.2},{:.2} L{:.2},{:.2} L{:.2},{:.2} L{:.2},{:.2} L{:.2},{:.2} L{:.2},{:.2} Z" fill="#999" fill-opacity="0.5" stroke="black"/>"##,
        sx(x_lo), sz(0.0), sx(sc.step_x), sz(0.0), sx(sc.step_x), sz(sc.step_h), sx(x_hi), sz(sc.step_h), sx(x_hi), sz(z_lo), sx(x_lo), sz(z_lo)
    );
    rect(&mut s, e.x_s - e.x_err, e.x_s + e.x_err, e.z_s - e.z_err, e.z_s + e.z_err, r#"fill="red" fill-opacity="0.25" stroke="red""#);
    let poly = |pts: Vec<(f64, f64)>, style: &str| -> String {
        let d: Vec<String> = pts.iter().map(|(x, z)| format!("{:.2},{:.2}", sx(*x), sz(*z))).collect();
        format!(r#"<polyline points="{}" fill="none" {style}/>"#, d.join(" "))
    };
    if let Some(r) = run {
        let _ = writeln!(s, "{}", poly(r.samples.iter().map(|q| (q.state.x, q.state.z)).collect(), r#"stroke="black" stroke-width="2""#));
    }
    let _ = writeln!(s, "{}", poly(plan.samples.iter().map(|q| (q.x, q.z)).collect(), r#"stroke="blue" stroke-width="1.5""#));
    for q in &plan.samples {
        let _ = writeln!(s, r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="blue"/>"#, sx(q.x), sz(q.z));
    }
    let _ = writeln!(
        s,
        r#"<text x="{pad}" y="20">blue: plan from the start{}; red: box of uncertainty; grey: step</text>"#,
        if run.is_some() { "; black: closed loop" } else { "" }
    );
    let _ = writeln!(s, "</svg>");
    s
}
