//! The receding-horizon planner: one MIQP per sample, warm-started from the previous
//! plan shifted by one sample, under a time budget, with a checked fallback.

use std::time::Instant;

use solver::miqp::{MiqpSettings, MiqpSolver, MiqpStatus, StartOutcome};
use solver::VarKind;

use crate::formulation::regions_of;
use crate::{Formulation, HeadState, MpcError, Params, StepEstimate};

/// Absolute tolerance of the constraint check of every plan handed out, and of the
/// region membership reported per sample.
pub const CHECK_TOL: f64 = 1e-6;

/// One predicted sample of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanSample {
    /// Seconds from the start of the plan (`τ·δ_c`).
    pub t: f64,
    pub x: f64,
    pub z: f64,
    pub vx: f64,
    pub vz: f64,
    /// Input held from this sample to the next (0 at the last sample).
    pub ux: f64,
    pub uz: f64,
    /// Whether the sample lies in region (i), (ii), (iii), (iv) (geometry, with
    /// tolerance [`CHECK_TOL`]).
    pub regions: [bool; 4],
}

/// How the plan was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanStatus {
    /// The solver proved it optimal (within its gaps).
    Optimal,
    /// A limit was hit; the best feasible point found.
    Incumbent,
    /// The solver had nothing usable: the previous plan shifted by one sample.
    FallbackShifted,
}

impl PlanStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            PlanStatus::Optimal => "optimal",
            PlanStatus::Incumbent => "incumbent",
            PlanStatus::FallbackShifted => "fallback_shifted",
        }
    }
}

/// A trajectory of `N + 1` samples starting at the current state.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub samples: Vec<PlanSample>,
    pub status: PlanStatus,
    /// The cost (8) of this plan on this sample's data.
    pub objective: f64,
    /// Wall time of the solve, seconds.
    pub solve_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// What the solver said (also for a fallback plan).
    pub solver_status: MiqpStatus,
    /// What the solver made of the warm start (the previous plan's binaries).
    pub start: StartOutcome,
}

/// The receding-horizon planner. All buffers are sized in [`Planner::new`]; a call to
/// [`Planner::plan`] does not allocate (except [`Planner::formulation`] users who
/// export).
#[derive(Clone)]
pub struct Planner {
    form: Formulation,
    solver: MiqpSolver,
    plan: Plan,
    /// Inputs (ux, uz per predicted sample) of the last plan handed out.
    prev_inputs: Vec<f64>,
    has_prev: bool,
    shifted_inputs: Vec<f64>,
    candidate: Vec<f64>,
    /// The solver's starting point: the candidate with the previous plan's binaries.
    start: Vec<f64>,
    x: Vec<f64>,
    /// Whether the last call's shifted candidate passed the check.
    candidate_ok: bool,
}

impl Planner {
    /// Validate the parameters, build the problem and the solver.
    pub fn new(params: Params) -> Result<Planner, MpcError> {
        let form = Formulation::new(&params)?;
        let settings = MiqpSettings::builder().abs_gap(1e-6).rel_gap(1e-6).node_limit(100_000).build()?;
        let solver = MiqpSolver::new(&form.problem, settings)?;
        let n = form.problem.n();
        let nh = params.horizon;
        let plan = Plan {
            samples: vec![PlanSample::default(); nh + 1],
            status: PlanStatus::FallbackShifted,
            objective: f64::NAN,
            solve_time_s: 0.0,
            nodes: 0,
            solver_status: MiqpStatus::Infeasible,
            start: StartOutcome::NotGiven,
        };
        Ok(Planner {
            form,
            solver,
            plan,
            prev_inputs: vec![0.0; 2 * nh],
            has_prev: false,
            shifted_inputs: vec![0.0; 2 * nh],
            candidate: vec![0.0; n],
            start: vec![0.0; n],
            x: vec![0.0; n],
            candidate_ok: false,
        })
    }

    pub fn params(&self) -> &Params {
        self.form.params()
    }

    /// The problem of the last call (for export and checks).
    pub fn formulation(&self) -> &Formulation {
        &self.form
    }

    /// The full solution vector of the last plan handed out (layout in
    /// [`Formulation::layout`]).
    pub fn last_vector(&self) -> &[f64] {
        &self.x
    }

    /// Forget the previous plan (no warm start, no fallback for the next call).
    pub fn reset(&mut self) {
        self.has_prev = false;
    }

    /// Plan from `state` with `observations_needed` = m(k) (after the observation at
    /// this sample is counted) and the step estimate `est`, within `budget_s` seconds
    /// of solver time (`+inf`: no limit). The plan handed out always passes the
    /// constraint check; if neither the solver nor the shifted previous plan gives
    /// one, the result is [`MpcError::NoFeasiblePlan`].
    pub fn plan(
        &mut self,
        state: HeadState,
        observations_needed: u32,
        est: StepEstimate,
        budget_s: f64,
    ) -> Result<&Plan, MpcError> {
        if !(budget_s > 0.0) {
            return Err(MpcError::InvalidInput { name: "budget_s", value: budget_s, reason: "must be > 0" });
        }
        self.form.update(state, observations_needed, est)?;
        let prob = &self.form.problem;
        self.solver.update_q(&prob.q)?;
        self.solver.update_c0(prob.c0)?;
        self.solver.update_bounds(Some(&prob.l), Some(&prob.u), Some(&prob.lb), Some(&prob.ub))?;
        self.solver.update_a_values(prob.a.val())?;

        // The previous plan shifted by one sample δ: predicted sample τ now starts
        // δ later, i.e. at old sample τ + δ/δ_c (rounded); past the old horizon the
        // input is 0. Its inputs from the new state make the fallback candidate.
        self.candidate_ok = false;
        if self.has_prev {
            let p = self.form.params();
            let shift = (p.delta / p.prediction_period()).round() as usize;
            let nh = p.horizon;
            for tau in 0..nh {
                let j = tau + shift;
                for i in 0..2 {
                    self.shifted_inputs[2 * tau + i] = if j < nh { self.prev_inputs[2 * j + i] } else { 0.0 };
                }
            }
            self.form.trajectory_from_inputs(&self.shifted_inputs, &mut self.candidate, CHECK_TOL);
            self.candidate_ok = self.form.check(&self.candidate, CHECK_TOL).is_ok();
            // The solver's start takes the previous plan's binaries, shifted the same
            // way, not the candidate's: the solver fixes them and re-optimises the
            // rest from the new state, where the candidate's replayed inputs often
            // leave the regions.
            self.start.copy_from_slice(&self.candidate);
            let lay = &self.form.layout;
            lay.copy_binaries_shifted(&self.x, shift, &mut self.start);
            self.solver.set_start(&self.start)?;
            // Branching gains move with the plan as well (fewer strong-branching
            // probes; see the crate docs for what each part buys).
            self.solver.carry_pseudocosts(lay.binaries_per_sample() * shift);
        }

        self.solver.set_time_limit(budget_s)?;
        let t0 = Instant::now();
        let sol = self.solver.solve();
        let solve_time_s = t0.elapsed().as_secs_f64();
        let solver_status = sol.status;
        let nodes = sol.nodes;
        let start = sol.start;
        let mut status = None;
        if sol.has_incumbent {
            self.x.copy_from_slice(&sol.x);
            for (v, k) in self.x.iter_mut().zip(&self.form.problem.kinds) {
                if *k == VarKind::Integer {
                    *v = v.round();
                }
            }
            if self.form.check(&self.x, CHECK_TOL).is_ok() {
                status = Some(if solver_status == MiqpStatus::Optimal { PlanStatus::Optimal } else { PlanStatus::Incumbent });
            }
        }
        let status = match status {
            Some(s) => s,
            None if self.candidate_ok => {
                self.x.copy_from_slice(&self.candidate);
                PlanStatus::FallbackShifted
            }
            None => {
                self.has_prev = false;
                return Err(MpcError::NoFeasiblePlan(
                    "the solver found no feasible plan and there is no feasible shifted previous plan",
                ));
            }
        };
        let objective = self.form.objective(&self.x);
        self.fill_plan(status, objective, solve_time_s, nodes, solver_status, start);
        Ok(&self.plan)
    }

    fn fill_plan(&mut self, status: PlanStatus, objective: f64, solve_time_s: f64, nodes: usize, st: MiqpStatus, start: StartOutcome) {
        let lay = &self.form.layout;
        let p = self.form.params();
        let dt = p.prediction_period();
        let est = self.form.estimate;
        for tau in 0..=lay.n {
            let (ux, uz) = if tau < lay.n { (self.x[lay.u(tau, 0)], self.x[lay.u(tau, 1)]) } else { (0.0, 0.0) };
            let (x, z) = (self.x[lay.x(tau, 0)], self.x[lay.x(tau, 1)]);
            self.plan.samples[tau] = PlanSample {
                t: dt * tau as f64,
                x,
                z,
                vx: self.x[lay.x(tau, 2)],
                vz: self.x[lay.x(tau, 3)],
                ux,
                uz,
                regions: regions_of(p, &est, x, z, CHECK_TOL),
            };
            if tau < lay.n {
                self.prev_inputs[2 * tau] = ux;
                self.prev_inputs[2 * tau + 1] = uz;
            }
        }
        self.has_prev = true;
        self.plan.status = status;
        self.plan.objective = objective;
        self.plan.solve_time_s = solve_time_s;
        self.plan.nodes = nodes;
        self.plan.solver_status = st;
        self.plan.start = start;
    }
}

/// The simple controller (26), used before the step is found and after landing:
/// `u_x = k_1 (v_x^d − v_x) + k_2 (x^d − x)` with `x^d = x_start + v_x^d t`, clipped
/// to `±ā_x`; `u_z = 0`. Non-finite inputs give `(0, 0)`.
pub fn simple_controller(params: &Params, state: HeadState, t_since_start: f64, x_start: f64) -> (f64, f64) {
    let [k1, k2] = params.gains;
    let xd = x_start + params.vx_des * t_since_start;
    let ux = k1 * (params.vx_des - state.vx) + k2 * (xd - state.x);
    if !ux.is_finite() {
        return (0.0, 0.0);
    }
    (ux.clamp(-params.a_max[0], params.a_max[0]), 0.0)
}
