//! Receding horizon on the ideal double integrator (the nominal model), for the
//! `stepclimb plan --closed-loop` command, the tests and the benchmarks.
//!
//! * The step is known from the start: the estimate is the scenario's and does not
//!   change (the ideal case: Assumption 3 holds from the first scan).
//! * **Observation model**: a sample counts as an observation when the head lies in
//!   region (ii) (with tolerance [`CHECK_TOL`]): from there the sensor sees over the
//!   edge, both planes. Algorithm 1 order: count, then plan; `m` never goes below 0.
//! * The first input of each plan is held for one sample period δ (also when the
//!   prediction period δ_c is longer), and the state advances exactly.
//! * **Landing criterion**: the head is over the front plane for every step the
//!   estimate allows (`x ≥ x̃_s + x̄_s^e`) and down at the true front plane
//!   (`z ≤ h + 1 mm`, the scenario's true height; Assumption 3 puts it at or above
//!   the landing reference `z̃_s − z̄_s^e` the plan descends to). Head contact is
//!   not modelled, so the run stops there.

use crate::expm::{discretize, double_integrator};
use crate::formulation::regions_of;
use crate::planner::{PlanStatus, Planner, CHECK_TOL};
use crate::{HeadState, MpcError, Params};
use solver::miqp::StartOutcome;

/// Landing tolerance above the true front plane (m).
pub const LAND_TOL: f64 = 1e-3;

/// One closed-loop sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSample {
    pub k: usize,
    pub t: f64,
    pub state: HeadState,
    /// Observation counted at this sample (head in region (ii)).
    pub observed: bool,
    /// Observations made so far, this one included.
    pub observations: u32,
    /// m(k) given to the planner.
    pub m: u32,
    pub status: PlanStatus,
    pub objective: f64,
    pub solve_time_s: f64,
    pub nodes: usize,
    /// What the solver made of the warm start.
    pub start: StartOutcome,
    /// Input applied over the next δ.
    pub ux: f64,
    pub uz: f64,
}

/// A closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    pub samples: Vec<LoopSample>,
    /// Whether the landing criterion was met (else the sample limit stopped it).
    pub landed: bool,
    /// The final state (after the last input).
    pub final_state: HeadState,
}

/// Whether `s` meets the landing criterion of the module docs.
pub fn landed(p: &Params, s: &HeadState) -> bool {
    let e = &p.scenario.estimate;
    s.x >= e.x_s + e.x_err - CHECK_TOL && s.z <= p.scenario.step_h + LAND_TOL
}

/// Run from the scenario's start until landing or `max_samples`, each solve within
/// `budget_s`. `on_sample` sees every sample with the planner (e.g. to export the
/// problem just solved).
pub fn closed_loop(
    params: &Params,
    budget_s: f64,
    max_samples: usize,
    mut on_sample: impl FnMut(&LoopSample, &Planner),
) -> Result<ClosedLoop, MpcError> {
    let mut planner = Planner::new(params.clone())?;
    let (ac, bc) = double_integrator();
    let (ad, bd) = discretize(4, 2, &ac, &bc, params.delta);
    let est = params.scenario.estimate;
    let mut s = params.scenario.start;
    let mut m = params.m_bar;
    let mut observations = 0;
    let mut samples = Vec::new();
    for k in 0..max_samples {
        if landed(params, &s) {
            return Ok(ClosedLoop { samples, landed: true, final_state: s });
        }
        let observed = regions_of(params, &est, s.x, s.z, CHECK_TOL)[1];
        if observed {
            m = m.saturating_sub(1);
            observations += 1;
        }
        let plan = planner.plan(s, m, est, budget_s)?;
        let (ux, uz) = (plan.samples[0].ux, plan.samples[0].uz);
        let rec = LoopSample {
            k,
            t: k as f64 * params.delta,
            state: s,
            observed,
            observations,
            m,
            status: plan.status,
            objective: plan.objective,
            solve_time_s: plan.solve_time_s,
            nodes: plan.nodes,
            start: plan.start,
            ux,
            uz,
        };
        on_sample(&rec, &planner);
        samples.push(rec);
        let x = [s.x, s.z, s.vx, s.vz];
        let u = [ux, uz];
        let mut nx = [0.0; 4];
        for (i, v) in nx.iter_mut().enumerate() {
            *v = (0..4).map(|j| ad[i * 4 + j] * x[j]).sum::<f64>() + (0..2).map(|j| bd[i * 2 + j] * u[j]).sum::<f64>();
        }
        s = HeadState { x: nx[0], z: nx[1], vx: nx[2], vz: nx[3] };
    }
    let landed = landed(params, &s);
    Ok(ClosedLoop { samples, landed, final_state: s })
}
