//! The paper's MIQP planner (the `mpc` crate) as a [`HeadPlanner`].

use super::{HeadPlanner, HeadState, PlanInfo, PlanKind};
use crate::estimation::Estimate;
use crate::SnakeError;

/// `mpc::Planner` behind the [`HeadPlanner`] trait.
pub struct MpcPlanner {
    inner: mpc::Planner,
}

impl MpcPlanner {
    /// Builds the planner.
    pub fn new(params: mpc::Params) -> Result<Self, SnakeError> {
        let inner = mpc::Planner::new(params).map_err(|e| SnakeError::Planner(e.to_string()))?;
        Ok(MpcPlanner { inner })
    }

    /// The paper's experiment parameters.
    pub fn experiment() -> Result<Self, SnakeError> {
        MpcPlanner::new(mpc::Params::experiment())
    }

    /// The planner's parameters.
    pub fn params(&self) -> &mpc::Params {
        self.inner.params()
    }
}

impl HeadPlanner for MpcPlanner {
    fn plan(&mut self, s: HeadState, m: u32, est: &Estimate, budget_s: f64) -> Result<PlanInfo, SnakeError> {
        let state = mpc::HeadState { x: s.x, z: s.z, vx: s.vx, vz: s.vz };
        // The planner wants z̃_s < l (Assumption 1) but the EKF starts at l: hand it
        // l − 1 mm and widen the bound by the same amount, which keeps it conservative.
        let l = self.inner.params().l;
        let z_s = est.z_s.min(l - 1e-3);
        let e = mpc::StepEstimate { x_s: est.x_s, z_s, x_err: est.x_err, z_err: est.z_err + (est.z_s - z_s) };
        let plan = self.inner.plan(state, m, e, budget_s).map_err(|e| SnakeError::Planner(e.to_string()))?;
        let first = plan.samples.first().ok_or_else(|| SnakeError::Planner("empty plan".into()))?;
        let kind = match plan.status {
            mpc::PlanStatus::Optimal => PlanKind::Optimal,
            mpc::PlanStatus::Incumbent => PlanKind::Incumbent,
            mpc::PlanStatus::FallbackShifted => PlanKind::FallbackShifted,
        };
        let next = plan.samples.get(1).map(|q| HeadState { x: q.x, z: q.z, vx: q.vx, vz: q.vz });
        Ok(PlanInfo {
            kind,
            ux: first.ux,
            uz: first.uz,
            next,
            solve_time_s: plan.solve_time_s,
            nodes: plan.nodes,
            objective: plan.objective,
        })
    }

    fn name(&self) -> &'static str {
        "miqp"
    }
}
