//! The robot side of the step climb (paper Sec. II, Algorithm 1, Appendices A and B):
//! the 2-D kinematic snake, its tracking controller, a simulated world and sensors, the
//! step estimation, Algorithm 1, a closed-loop simulation and its reports.
//!
//! Modules: [`model`] (kinematics, modes σ), [`control`] (tracking controller (30)(31)),
//! [`world`] (planes, steps, collision), [`sensors`] (URG-04LX, contacts, odometry),
//! [`estimation`] (Algorithm 2, EKF (28)(29)), [`climb`] (Algorithm 1), [`sim`]
//! (closed loop), [`report`] (logs, SVG plots, summary), [`rng`] (seeded generator).
//!
//! # Design choices where the paper is silent
//!
//! * **Side-view body.** The body is the pitch chain in the x–z plane; heights are
//!   those of the centre line (a module "on" a plane has its centre line at the plane's
//!   height). The lateral wave of the yaw joints propels the robot and is logged (φ),
//!   but its shortening of the modules' forward projection is neglected (≤ 6 % at the
//!   0.35 rad amplitude used). Self-occlusion of the LRF by the body is not modelled.
//! * **Connecting part.** Before landing it is modules 2 and 3 at one common pitch `α`
//!   with the head module level on top: `z_h = 2 l sin α`, so the head reaches `l` at
//!   `α = 30°` (the planner's upper bound) without tilting the LRF. After landing the
//!   bridge morphs to module 2 alone spanning the height, and then modules tip over the
//!   corner one by one (the shape is given in [`model`]). Every shape is continuous in
//!   time, keeps every link at length `l`, and touches the corner without entering the
//!   step; the unit tests check all three.
//! * **Slippage** scales the true propulsion (`v_true = v / slip`); pitch motions do not
//!   slip. Odometry integrates the commanded head velocity (the wheels are passive, so
//!   nothing measures true travel). Head height comes from the pitch joints and does not
//!   drift. The step position is re-measured from every scan in which the LRF sees it,
//!   so the planner works in odometry coordinates without accumulating the drift.
//! * **Head droop.** The raised head is a cantilever: the LRF pitches by `droop`
//!   (default −0.01 rad) while the head is up. The estimator measures the pitch from the
//!   plane lines and filters it with the height (the EKF state `[θ, z_s]`).
//! * **(27).** `h̃_s` is the gap between the two plane lines along the sensor's z_s axis;
//!   for a sensor pitched by θ that is `z_s / cos θ`, so `z̃_s = h̃_s cos θ` (the
//!   converted text prints the division). The EKF's observation function is the paper's
//!   `h(x) = [θ, z_s / cos θ]`.
//! * **Line extraction: split-and-merge** (see [`estimation::lines`] for why).
//! * **Step position.** From the face (Assumption 8) when seen; otherwise from the near
//!   end of the front-plane line unless the field of view cuts it; once placed, a reading
//!   farther than `x̄_s^e` from the current one is ignored unless it is the face seen from
//!   more than 0.1 m away (spurious short vertical lines appear under the head).
//! * **Height bound.** `z̄_s^e = max(3σ_EKF, min(0.03, l − 3 mm − z̃_s))`: the paper's
//!   0.03 m once the EKF has converged, conservative (≈ l) before; the cap keeps region
//!   (iii) non-empty for steps up to 0.9 l. The MIQP needs `z̃_s < l`; the adapter hands
//!   it `l − 1 mm` and widens the bound by the difference.
//! * **m bookkeeping.** An observation counts when the scan saw both planes and the head
//!   was in region (ii) (5 mm tolerance); m never goes below zero.
//! * **Landing** is detected by the head contact sensor (Assumption 7); in the simulation
//!   the head cannot pass through a surface, contact stops it. The whole body is up when
//!   every wheel touches and every pitch joint is level.
//! * **Planner failure.** If the planner returns an error the head decelerates to rest
//!   (`PlanKind::Hold`), which keeps it in its current region.
//! * **Staircase.** One corner at a time: treads must be at least the body length plus
//!   0.6 m, and Algorithm 1 restarts (m = m̄, EKF at l) once the body is up a step.
//!   Steps down are refused with a clear error for now.
#![forbid(unsafe_code)]
// Indexed loops read best where several arrays share the index (the formulation's
// layout, the kinematics); `!(a > b)` is deliberate where it must also be true for
// NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod climb;
pub mod control;
pub mod estimation;
pub mod model;
pub mod report;
pub mod rng;
pub mod sensors;
pub mod sim;
pub mod world;

/// Errors of this crate.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SnakeError {
    /// A world description that cannot be built.
    #[error("invalid world: {0}")]
    InvalidWorld(String),
    /// Robot or controller parameters out of range.
    #[error("invalid parameters: {0}")]
    InvalidParams(String),
    /// A scenario or configuration that cannot be run.
    #[error("invalid scenario: {0}")]
    InvalidScenario(String),
    /// The planner failed.
    #[error("planner: {0}")]
    Planner(String),
    /// Writing a report failed.
    #[error("report: {0}")]
    Io(String),
}
