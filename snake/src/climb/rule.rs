//! A rule-based stand-in for the MIQP planner: it walks the head through regions
//! (i) → (ii) → (iii) → (iv) with the same velocity and acceleration bounds. It is not
//! the paper's method; it lets the rest of the loop run and be tested without the MIQP,
//! and serves as a reference for the planner's closed loop.

use super::{HeadPlanner, HeadState, PlanInfo, PlanKind};
use crate::estimation::Estimate;
use crate::SnakeError;

/// The stand-in planner.
#[derive(Debug, Clone, PartialEq)]
pub struct RulePlanner {
    /// Sample period δ, s.
    pub delta: f64,
    /// Highest head position `l`, m.
    pub l: f64,
    /// Margin `x_m`, m.
    pub x_m: f64,
    /// Desired forward speed, m/s.
    pub vx_des: f64,
    /// Velocity bounds, m/s.
    pub v_max: [f64; 2],
    /// Acceleration bounds, m/s².
    pub a_max: [f64; 2],
    /// How far inside a region the head aims, m.
    pub inset: f64,
}

impl RulePlanner {
    /// The experiment's bounds (`v̄ = 0.05 m/s`, `ā = 0.25 m/s²`, `δ = 0.3 s`).
    pub fn experiment() -> Self {
        RulePlanner { delta: 0.3, l: 0.176, x_m: 0.05, vx_des: 0.04, v_max: [0.05, 0.05], a_max: [0.25, 0.25], inset: 0.004 }
    }

    /// Acceleration that brings `pos` to `target` without exceeding `v_cap`, braking in time.
    fn axis(&self, pos: f64, vel: f64, target: f64, v_cap: f64, a: f64) -> f64 {
        let e = target - pos;
        // Speed from which we can still stop within e at a/2 (margin for sampling).
        let brake = (a * e.abs()).sqrt();
        let v_des = e.signum() * v_cap.min(brake).min(e.abs() / self.delta);
        ((v_des - vel) / self.delta).clamp(-a, a)
    }
}

impl HeadPlanner for RulePlanner {
    fn plan(&mut self, s: HeadState, m: u32, est: &Estimate, _budget_s: f64) -> Result<PlanInfo, SnakeError> {
        if !(s.x.is_finite() && s.z.is_finite() && est.x_s.is_finite() && est.z_s.is_finite()) {
            return Err(SnakeError::Planner("non-finite state or estimate".into()));
        }
        let x1 = est.x_s - est.x_err - self.x_m;
        let z_hi = est.z_s + est.z_err;
        let zv = self.l.min(z_hi);
        let x_iv = est.x_s + est.x_err;
        let x_mid = est.x_s + 0.5 * self.l;
        let vcap_x = self.vx_des.abs().min(self.v_max[0]);
        let (xt, zt) = if m > 0 || z_hi > self.l {
            // Observe from region (ii): wait at its front edge, head at the viewing height.
            (x1 - self.inset, (zv + self.inset).min(self.l))
        } else if s.x <= x1 && s.z < z_hi {
            (x1 - self.inset, (z_hi + self.inset).min(self.l))
        } else if s.x < x_iv + self.inset {
            (x_mid, (z_hi + self.inset).min(self.l))
        } else {
            // Region (iv): go down where we are (the edge may be out of sight now, and
            // odometry drifts), until the head touches the front plane.
            ((x_iv + 2.0 * self.inset).min(x_mid), (est.z_s - est.z_err - 0.02).max(0.0))
        };
        let ux = self.axis(s.x, s.vx, xt, vcap_x, self.a_max[0]);
        let uz = self.axis(s.z, s.vz, zt, self.v_max[1], self.a_max[1]);
        Ok(PlanInfo { kind: PlanKind::Rule, ux, uz, next: None, solve_time_s: 0.0, nodes: 0, objective: 0.0 })
    }

    fn name(&self) -> &'static str {
        "rule"
    }
}
