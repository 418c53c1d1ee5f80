//! Reports: the per-sample log as CSV and JSON, the summary as JSON, and SVG plots like
//! the paper's Figs. 13–18, written by hand (no plotting dependency).

use crate::sim::{Log, Scenario, Summary};
use crate::SnakeError;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;

/// The summary as one JSON object.
pub fn summary_json(s: &Summary) -> Value {
    json!({
        "scenario": s.scenario,
        "seed": s.seed,
        "planner": s.planner,
        "success": s.success,
        "collisions": s.collisions,
        "max_penetration_m": s.max_penetration_m,
        "head_landed_s": s.head_landed_s,
        "body_up_s": s.body_up_s,
        "sim_time_s": s.sim_time_s,
        "wall_time_s": s.wall_time_s,
        "real_time_factor": if s.wall_time_s > 0.0 { s.sim_time_s / s.wall_time_s } else { f64::INFINITY },
        "solve_time_p50_s": s.solve_time.p50,
        "solve_time_p90_s": s.solve_time.p90,
        "solve_time_p99_s": s.solve_time.p99,
        "solve_time_max_s": s.solve_time.max,
        "solves": s.solve_time.count,
        "true_heights_m": s.true_heights,
        "final_height_estimates_m": s.final_heights,
        "final_height_bounds_m": s.final_z_err,
        "passed_edge_before_observing": s.passed_early,
        "odometry_m": s.odometry_m,
        "true_travel_m": s.true_travel_m,
        "slip": s.slip,
        "end": s.end,
        "planner_failures": s.planner_failures,
        "first_planner_error": s.first_planner_error,
    })
}

/// The log as CSV (one row per sample; φ and ψ columns at the end).
pub fn log_csv(log: &Log) -> String {
    let n = log.modules;
    let mut out = String::with_capacity(log.records.len() * 400);
    out.push_str("t,state,mode,x_true,z_true,x_int,z_int,vx_int,vz_int,x_ref,z_ref,plan,solve_time_s,nodes,m,found,both_planes,x_s,z_s,x_err,z_err,z_sigma,penetration,wheels_down,head_contact,odo_travel,true_travel");
    for i in 1..=n {
        let _ = write!(out, ",phi{i}");
    }
    for i in 1..n {
        let _ = write!(out, ",psi{i}");
    }
    out.push('\n');
    for (k, r) in log.records.iter().enumerate() {
        let e = r.estimate;
        let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
        let _ = write!(
            out,
            "{:.3},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{:.6},{},{},{},{},{},{},{},{},{},{:.6},{},{},{:.6},{:.6}",
            r.t,
            r.state,
            r.mode,
            r.head_true[0],
            r.head_true[1],
            r.head_int.x,
            r.head_int.z,
            r.head_int.vx,
            r.head_int.vz,
            r.reference[0],
            r.reference[1],
            r.plan.as_str(),
            r.solve_time_s,
            r.nodes,
            r.m,
            r.found as u8,
            r.both_planes as u8,
            f(e.map(|e| e.x_s)),
            f(e.map(|e| e.z_s)),
            f(e.map(|e| e.x_err)),
            f(e.map(|e| e.z_err)),
            f(e.map(|e| e.z_sigma)),
            r.penetration,
            r.wheels_down,
            r.head_contact as u8,
            r.odo_travel,
            r.true_travel
        );
        let (phi, psi) = log.angles_of(k);
        for a in phi.iter().chain(psi) {
            let _ = write!(out, ",{a:.5}");
        }
        out.push('\n');
    }
    out
}

/// A line series for [`svg_plot`].
pub struct Series<'a> {
    /// Legend.
    pub name: &'a str,
    /// CSS colour.
    pub color: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Dashed.
    pub dashed: bool,
}

/// A filled polygon drawn behind the series (regions, the step).
pub struct Area<'a> {
    /// Corners in data coordinates.
    pub corners: Vec<(f64, f64)>,
    /// CSS fill.
    pub fill: &'a str,
    /// Label.
    pub label: &'a str,
}

/// A line plot as SVG text.
pub fn svg_plot(title: &str, xlabel: &str, ylabel: &str, series: &[Series], areas: &[Area]) -> String {
    let (w, h, ml, mr, mt, mb) = (720.0, 420.0, 70.0, 150.0, 40.0, 50.0);
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in series.iter().flat_map(|s| s.points.iter().copied()) {
        if x.is_finite() && y.is_finite() {
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    }
    if !xs.0.is_finite() {
        xs = (0.0, 1.0);
        ys = (0.0, 1.0);
    }
    if xs.1 - xs.0 < 1e-9 {
        xs.1 = xs.0 + 1.0;
    }
    let pad = ((ys.1 - ys.0) * 0.08).max(1e-3);
    ys = (ys.0 - pad, ys.1 + pad);
    let sx = |x: f64| ml + (x - xs.0) / (xs.1 - xs.0) * (w - ml - mr);
    let sy = |y: f64| h - mb - (y - ys.0) / (ys.1 - ys.0) * (h - mt - mb);
    let mut o = String::new();
    let _ = write!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/><text x="{}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
        w / 2.0,
        esc(title)
    );
    let _ = write!(o, r#"<clipPath id="c"><rect x="{ml}" y="{mt}" width="{}" height="{}"/></clipPath>"#, w - ml - mr, h - mt - mb);
    for a in areas {
        let pts: Vec<String> =
            a.corners.iter().map(|&(x, y)| format!("{:.1},{:.1}", sx(x.clamp(xs.0 - 1e3, xs.1 + 1e3)), sy(y))).collect();
        let _ = write!(o, r#"<polygon clip-path="url(#c)" points="{}" fill="{}" stroke="none"><title>{}</title></polygon>"#, pts.join(" "), a.fill, esc(a.label));
    }
    // Axes and ticks.
    let _ = write!(o, r#"<rect x="{ml}" y="{mt}" width="{}" height="{}" fill="none" stroke="black"/>"#, w - ml - mr, h - mt - mb);
    for i in 0..=5 {
        let f = i as f64 / 5.0;
        let (xv, yv) = (xs.0 + f * (xs.1 - xs.0), ys.0 + f * (ys.1 - ys.0));
        let _ = write!(o, r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#, sx(xv), h - mb + 16.0, fmt_tick(xv));
        let _ = write!(o, r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#, ml - 6.0, sy(yv) + 4.0, fmt_tick(yv));
        let _ = write!(o, r##"<line x1="{ml}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/>"##, w - mr, sy(yv), sy(yv));
    }
    let _ = write!(o, r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#, ml + (w - ml - mr) / 2.0, h - 12.0, esc(xlabel));
    let _ = write!(o, r#"<text transform="translate(18,{}) rotate(-90)" text-anchor="middle">{}</text>"#, mt + (h - mt - mb) / 2.0, esc(ylabel));
    for (k, s) in series.iter().enumerate() {
        let mut d = String::new();
        let mut pen_up = true;
        for &(x, y) in &s.points {
            if !(x.is_finite() && y.is_finite()) {
                pen_up = true;
                continue;
            }
            let _ = write!(d, "{}{:.1},{:.1} ", if pen_up { "M" } else { "L" }, sx(x), sy(y));
            pen_up = false;
        }
        let dash = if s.dashed { r#" stroke-dasharray="6,4""# } else { "" };
        let _ = write!(o, r#"<path clip-path="url(#c)" d="{d}" fill="none" stroke="{}" stroke-width="1.6"{dash}/>"#, s.color);
        let ly = mt + 14.0 + 18.0 * k as f64;
        let _ = write!(o, r#"<line x1="{}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#, w - mr + 8.0, w - mr + 28.0, s.color, w - mr + 32.0, ly + 4.0, esc(s.name));
    }
    o.push_str("</svg>\n");
    o
}

fn fmt_tick(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

const COLORS: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

/// The plots of one run, as (file name, SVG text).
pub fn plots(sc: &Scenario, log: &Log) -> Vec<(&'static str, String)> {
    let rs = &log.records;
    let mut out = Vec::new();
    // Fig. 13: head trajectory with the step and the regions of the last estimate.
    let mut areas = Vec::new();
    let xmax = rs.iter().map(|r| r.head_true[0]).fold(0.0, f64::max) + 0.2;
    let xmin = rs.first().map_or(0.0, |r| r.head_true[0]) - 0.1;
    for e in sc.world.edges() {
        areas.push(Area {
            corners: vec![(e.x, e.z_before - 0.05), (e.x, e.z_after), (xmax, e.z_after), (xmax, e.z_before - 0.05)],
            fill: "#bbbbbb",
            label: "step",
        });
    }
    let l = sc.climb.l;
    if let Some(e) = rs.iter().rev().find_map(|r| r.estimate) {
        let x1 = e.x_s - e.x_err - sc.climb.x_m;
        let zv = l.min(e.z_s + e.z_err);
        areas.push(Area { corners: vec![(xmin, zv), (x1, zv), (x1, l), (xmin, l)], fill: "rgba(44,160,44,0.18)", label: "region (ii)" });
        areas.push(Area {
            corners: vec![(x1, e.z_s + e.z_err), (e.x_s - e.x_err + l, e.z_s + e.z_err), (e.x_s - e.x_err + l, l), (x1, l)],
            fill: "rgba(31,119,180,0.15)",
            label: "region (iii)",
        });
        areas.push(Area {
            corners: vec![
                (e.x_s + e.x_err, e.z_s - e.z_err),
                (e.x_s - e.x_err + l, e.z_s - e.z_err),
                (e.x_s - e.x_err + l, e.z_s + e.z_err),
                (e.x_s + e.x_err, e.z_s + e.z_err),
            ],
            fill: "rgba(255,127,14,0.2)",
            label: "region (iv)",
        });
    }
    let until_up: Vec<_> = rs.iter().filter(|r| r.state != 1 || r.estimate.is_none() || r.mode == 0).collect();
    out.push((
        "head_trajectory.svg",
        svg_plot(
            "Head trajectory (Fig. 13): true, internal model, reference",
            "x [m]",
            "z [m]",
            &[
                Series { name: "true head", color: COLORS[0], points: until_up.iter().map(|r| (r.head_true[0], r.head_true[1])).collect(), dashed: false },
                Series { name: "internal", color: COLORS[1], points: until_up.iter().map(|r| (r.head_int.x, r.head_int.z)).collect(), dashed: true },
                Series { name: "reference", color: COLORS[2], points: until_up.iter().map(|r| (r.reference[0], r.reference[1])).collect(), dashed: true },
            ],
            &areas,
        ),
    ));
    // Figs. 14, 15: φ and ψ.
    let n = log.modules;
    let phi: Vec<Series> = (0..n)
        .map(|i| Series {
            name: PHI_NAMES.get(i).copied().unwrap_or("phi"),
            color: COLORS[i % COLORS.len()],
            points: rs.iter().enumerate().map(|(k, r)| (r.t, log.angles_of(k).0.get(i).copied().unwrap_or(f64::NAN))).collect(),
            dashed: i >= COLORS.len(),
        })
        .collect();
    out.push(("joint_phi.svg", svg_plot("Yaw joints φ (Fig. 14)", "t [s]", "angle [rad]", &phi, &[])));
    let psi: Vec<Series> = (0..n.saturating_sub(1))
        .map(|i| Series {
            name: PSI_NAMES.get(i).copied().unwrap_or("psi"),
            color: COLORS[i % COLORS.len()],
            points: rs.iter().enumerate().map(|(k, r)| (r.t, log.angles_of(k).1.get(i).copied().unwrap_or(f64::NAN))).collect(),
            dashed: false,
        })
        .collect();
    out.push(("joint_psi.svg", svg_plot("Pitch joints ψ (Fig. 15)", "t [s]", "angle [rad]", &psi, &[])));
    // Fig. 16: height estimate with bounds.
    let h0 = sc.world.edge(0).map_or(0.0, |e| e.z_after - e.z_before);
    let est: Vec<_> = rs.iter().filter_map(|r| r.estimate.map(|e| (r.t, e))).collect();
    out.push((
        "height_estimate.svg",
        svg_plot(
            "Step height estimate (Fig. 16)",
            "t [s]",
            "height [m]",
            &[
                Series { name: "z̃_s", color: COLORS[0], points: est.iter().map(|(t, e)| (*t, e.z_s)).collect(), dashed: false },
                Series { name: "z̃_s + z̄_s^e", color: COLORS[1], points: est.iter().map(|(t, e)| (*t, e.z_s + e.z_err)).collect(), dashed: true },
                Series { name: "z̃_s − z̄_s^e", color: COLORS[1], points: est.iter().map(|(t, e)| (*t, e.z_s - e.z_err)).collect(), dashed: true },
                Series { name: "true h", color: COLORS[2], points: est.iter().map(|(t, _)| (*t, h0)).collect(), dashed: false },
            ],
            &[],
        ),
    ));
    // Fig. 17: head position over time.
    out.push((
        "head_position.svg",
        svg_plot(
            "Head position (Fig. 17)",
            "t [s]",
            "[m]",
            &[
                Series { name: "x true", color: COLORS[0], points: rs.iter().map(|r| (r.t, r.head_true[0])).collect(), dashed: false },
                Series { name: "x internal", color: COLORS[0], points: rs.iter().map(|r| (r.t, r.head_int.x)).collect(), dashed: true },
                Series { name: "z true", color: COLORS[1], points: rs.iter().map(|r| (r.t, r.head_true[1])).collect(), dashed: false },
                Series { name: "z reference", color: COLORS[1], points: rs.iter().map(|r| (r.t, r.reference[1])).collect(), dashed: true },
            ],
            &[],
        ),
    ));
    // Fig. 18: odometry against truth.
    out.push((
        "odometry.svg",
        svg_plot(
            "Odometry (internal model) against truth (Fig. 18)",
            "t [s]",
            "travel [m]",
            &[
                Series { name: "odometry", color: COLORS[1], points: rs.iter().map(|r| (r.t, r.odo_travel)).collect(), dashed: false },
                Series { name: "true", color: COLORS[0], points: rs.iter().map(|r| (r.t, r.true_travel)).collect(), dashed: false },
            ],
            &[],
        ),
    ));
    out
}

const PHI_NAMES: [&str; 16] =
    ["φ1", "φ2", "φ3", "φ4", "φ5", "φ6", "φ7", "φ8", "φ9", "φ10", "φ11", "φ12", "φ13", "φ14", "φ15", "φ16"];
const PSI_NAMES: [&str; 16] =
    ["ψ1", "ψ2", "ψ3", "ψ4", "ψ5", "ψ6", "ψ7", "ψ8", "ψ9", "ψ10", "ψ11", "ψ12", "ψ13", "ψ14", "ψ15", "ψ16"];

/// Writes the report folder: `summary.json`, `log.csv`, `log.json` and the SVG plots.
pub fn write_report(dir: &Path, sc: &Scenario, summary: &Summary, log: &Log) -> Result<Vec<String>, SnakeError> {
    let io = |e: std::io::Error| SnakeError::Io(format!("{}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut files = Vec::new();
    let mut put = |name: &str, text: &str| -> Result<(), SnakeError> {
        std::fs::write(dir.join(name), text).map_err(io)?;
        files.push(name.to_string());
        Ok(())
    };
    let text = serde_json::to_string_pretty(&summary_json(summary)).map_err(|e| SnakeError::Io(e.to_string()))?;
    put("summary.json", &text)?;
    let csv = log_csv(log);
    put("log.csv", &csv)?;
    put("log.json", &log_json(log).to_string())?;
    for (name, svg) in plots(sc, log) {
        put(name, &svg)?;
    }
    Ok(files)
}

/// The log as a JSON array of sample objects.
pub fn log_json(log: &Log) -> Value {
    Value::Array(
        log.records
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let (phi, psi) = log.angles_of(k);
                json!({
                    "t": r.t, "state": r.state, "mode": r.mode,
                    "head_true": r.head_true, "head_int": [r.head_int.x, r.head_int.z, r.head_int.vx, r.head_int.vz],
                    "reference": r.reference, "plan": r.plan.as_str(), "solve_time_s": r.solve_time_s, "nodes": r.nodes,
                    "m": r.m, "found": r.found, "both_planes": r.both_planes,
                    "estimate": r.estimate.map(|e| json!({"x_s": e.x_s, "z_s": e.z_s, "x_err": e.x_err, "z_err": e.z_err, "z_sigma": e.z_sigma})),
                    "penetration": r.penetration, "wheels_down": r.wheels_down, "head_contact": r.head_contact,
                    "odo_travel": r.odo_travel, "true_travel": r.true_travel, "phi": phi, "psi": psi,
                })
            })
            .collect(),
    )
}
