//! `stepclimb solve FILE [--time-limit S] [--repeat K] [--json]`: a QP with our
//! active-set solver, a problem with integer columns with our branch and bound.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::{json, Map, Value};
use solver::miqp::{DiveOrder, MiqpSettings, MiqpSolution, MiqpSolver};
use solver::{mps, QpSolver, Settings, Solution};

#[derive(clap::Args)]
pub struct SolveArgs {
    /// The MPS/QPS file.
    pub file: PathBuf,
    /// Wall-clock limit for each solve, in seconds.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Solve K times from cold and report the median time.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Branch and bound: node limit.
    #[arg(long)]
    pub node_limit: Option<usize>,
    /// Branch and bound: switch off presolve (bound propagation, big-M tightening).
    #[arg(long)]
    pub no_presolve: bool,
    /// Branch and bound: switch off big-M tightening only.
    #[arg(long)]
    pub no_big_m: bool,
    /// Branch and bound: switch off probing in presolve.
    #[arg(long)]
    pub no_probing: bool,
    /// Branch and bound: switch off node propagation.
    #[arg(long)]
    pub no_node_propagation: bool,
    /// Branch and bound: strong-branching reliability (0 = pseudo-costs only).
    #[arg(long)]
    pub reliability: Option<u32>,
    /// Branch and bound: most candidates probed by strong branching at a node.
    #[arg(long)]
    pub strong_candidates: Option<usize>,
    /// Branch and bound: iteration limit of one strong-branching probe.
    #[arg(long)]
    pub strong_max_iter: Option<usize>,
    /// Branch and bound: switch off the equality elimination.
    #[arg(long)]
    pub no_elimination: bool,
    /// Branch and bound: weight of the binary regularisation (relative to max diag P, at most 10 × its median).
    #[arg(long)]
    pub binary_regularization: Option<f64>,
    /// Branch and bound: switch off the rounding heuristic.
    #[arg(long)]
    pub no_rounding: bool,
    /// Branch and bound: switch off the diving heuristic at the root.
    #[arg(long)]
    pub no_diving: bool,
    /// Branch and bound: take nodes by best bound only (no best-estimate picks).
    #[arg(long)]
    pub no_estimate_search: bool,
    /// Branch and bound: the order in which the root dive fixes integers.
    #[arg(long, value_enum, default_value_t = DiveOrderArg::UpFirst)]
    pub dive_order: DiveOrderArg,
}

/// [`DiveOrder`] on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum DiveOrderArg {
    /// The integer nearest to integral first.
    Nearest,
    /// The integers that round up first, then those that round down.
    UpFirst,
}

/// Median of the solve times; each solve includes setup (scaling, factorisation) but
/// not parsing.
pub fn timed_solves(model: &mps::MpsModel, settings: Settings, repeat: usize) -> Result<(Solution, f64), String> {
    let (s, t) = median_time(repeat, || {
        let mut s = QpSolver::new(&model.problem, settings).map_err(|e| e.to_string())?;
        s.solve();
        Ok(s)
    })?;
    Ok((s.solution().clone(), t))
}

/// Runs `solve` `repeat` times (at least once); the last solver and the median time
/// (the previous solver is dropped outside the timed part).
fn median_time<T>(repeat: usize, mut solve: impl FnMut() -> Result<T, String>) -> Result<(T, f64), String> {
    let mut times = Vec::with_capacity(repeat.max(1));
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let solved = solve()?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(solved);
    }
    times.sort_by(f64::total_cmp);
    let sol = last.ok_or("no solve ran")?;
    Ok((sol, times[times.len() / 2]))
}

pub fn run(a: &SolveArgs) -> Result<ExitCode, String> {
    if a.repeat == 0 {
        return Err("--repeat must be at least 1".into());
    }
    let mut settings = Settings::builder();
    if let Some(t) = a.time_limit {
        settings = settings.time_limit(t);
    }
    let settings = settings.build().map_err(|e| e.to_string())?;
    let model = mps::read_file(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    if model.problem.num_integers() > 0 {
        return run_miqp(a, &model, settings);
    }
    let (sol, time) = timed_solves(&model, settings, a.repeat)?;
    if a.json {
        let out = json!({
            "file": a.file.display().to_string(),
            "status": sol.status.as_str(),
            "objective": finite_or_null(sol.objective),
            "solve_time_s": time,
            "iterations": sol.iterations,
            "prim_res": finite_or_null(sol.prim_res),
            "dual_res": finite_or_null(sol.dual_res),
            "comp_res": finite_or_null(sol.comp_res),
            "n": model.problem.n(),
            "m": model.problem.m(),
            "x": named_values(&model, &sol.x),
        });
        println!("{out}");
    } else {
        println!("problem     {} ({} columns, {} rows)", model.name, model.problem.n(), model.problem.m());
        println!("status      {}", sol.status);
        println!("objective   {:.12e}", sol.objective);
        println!("iterations  {}", sol.iterations);
        println!("solve time  {:.6} s (median of {})", time, a.repeat);
        println!("residuals   primal {:.2e}  dual {:.2e}  complementarity {:.2e}", sol.prim_res, sol.dual_res, sol.comp_res);
    }
    Ok(ExitCode::SUCCESS)
}

/// Median of K cold branch-and-bound solves (setup included, parsing excluded).
pub fn timed_miqp_solves(model: &mps::MpsModel, settings: MiqpSettings, repeat: usize) -> Result<(MiqpSolution, f64), String> {
    let (s, t) = median_time(repeat, || {
        let mut s = MiqpSolver::new(&model.problem, settings).map_err(|e| e.to_string())?;
        s.solve();
        Ok(s)
    })?;
    Ok((s.solution().clone(), t))
}

fn miqp_settings(a: &SolveArgs, qp: Settings) -> Result<MiqpSettings, String> {
    let mut b = MiqpSettings::builder().qp(qp);
    if let Some(t) = a.time_limit {
        b = b.time_limit(t);
    }
    if let Some(k) = a.node_limit {
        b = b.node_limit(k);
    }
    if let Some(r) = a.reliability {
        b = b.reliability(r);
    }
    if let Some(k) = a.strong_candidates {
        b = b.strong_candidates(k);
    }
    if let Some(k) = a.strong_max_iter {
        b = b.strong_max_iter(k);
    }
    if let Some(e) = a.binary_regularization {
        b = b.binary_regularization(e);
    }
    b = b.eliminate_equalities(!a.no_elimination).estimate_search(!a.no_estimate_search);
    b = b.dive_order(match a.dive_order {
        DiveOrderArg::Nearest => DiveOrder::NearestIntegral,
        DiveOrderArg::UpFirst => DiveOrder::UpFirst,
    });
    b = b.presolve(!a.no_presolve).tighten_big_m(!a.no_big_m).probing(!a.no_probing).node_propagation(!a.no_node_propagation).rounding(!a.no_rounding).diving(!a.no_diving);
    b.build().map_err(|e| e.to_string())
}

fn run_miqp(a: &SolveArgs, model: &mps::MpsModel, qp: Settings) -> Result<ExitCode, String> {
    let settings = miqp_settings(a, qp)?;
    let (sol, time) = timed_miqp_solves(model, settings, a.repeat)?;
    let st = &sol.stats;
    if a.json {
        let out = json!({
            "file": a.file.display().to_string(),
            "status": sol.status.as_str(),
            "has_incumbent": sol.has_incumbent,
            "objective": finite_or_null(sol.objective),
            "bound": finite_or_null(sol.bound),
            "gap": finite_or_null(sol.gap),
            "abs_gap": finite_or_null(sol.abs_gap),
            "solve_time_s": time,
            "nodes": sol.nodes,
            "qp_iterations": sol.qp_iterations,
            "n": model.problem.n(),
            "m": model.problem.m(),
            "integers": model.problem.num_integers(),
            "stats": {
                "fixed_by_presolve": st.fixed_by_presolve,
                "bounds_tightened": st.bounds_tightened,
                "big_m_tightened": st.big_m_tightened,
                "fixed_by_probing": st.fixed_by_probing,
                "big_m_probed": st.big_m_probed,
                "covers_probed": st.covers_probed,
                "root_bound": finite_or_null(st.root_bound),
                "propagation_prunes": st.propagation_prunes,
                "node_fixings": st.node_fixings,
                "strong_probes": st.strong_probes,
                "strong_fixings": st.strong_fixings,
                "cutoffs": st.cutoffs,
                "node_factors_reused": st.node_factors_reused,
                "incumbents_start": st.incumbents_start,
                "incumbents_rounding": st.incumbents_rounding,
                "incumbents_diving": st.incumbents_diving,
                "incumbents_tree": st.incumbents_tree,
                "unresolved": st.unresolved,
                "regularization_raised": st.regularization_raised,
                "reduced_cost_fixings": st.reduced_cost_fixings,
                "first_incumbent_s": finite_or_null(st.first_incumbent_s),
            },
            "x": named_values(model, &sol.x),
        });
        println!("{out}");
    } else {
        let p = &model.problem;
        println!("problem     {} ({} columns, {} integer, {} rows)", model.name, p.n(), p.num_integers(), p.m());
        println!("status      {}", sol.status);
        println!("objective   {:.12e}", sol.objective);
        println!("bound       {:.12e}  (gap {:.2e} relative, {:.2e} absolute)", sol.bound, sol.gap, sol.abs_gap);
        println!("nodes       {}  ({} QP iterations)", sol.nodes, sol.qp_iterations);
        println!("solve time  {:.6} s (median of {})", time, a.repeat);
        println!("{st:?}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The solution as an object keyed by the MPS column names.
fn named_values(model: &mps::MpsModel, x: &[f64]) -> Value {
    let map: Map<String, Value> = model.col_names.iter().zip(x).map(|(name, v)| (name.clone(), json!(v))).collect();
    Value::Object(map)
}

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}
