//! The paper's head-trajectory MIQP planner (Sec. III), in receding horizon.
//!
//! * [`Params`]: typed parameters with the paper's sets ([`Params::example1`],
//!   [`Params::experiment`]), loaded from JSON or TOML and validated.
//! * [`Formulation`]: the MIQP of Sec. III-E as a sparse [`solver::QpProblem`] with a
//!   fixed pattern; [`Formulation::update`] rewrites what changes per sample.
//! * [`Planner`]: the receding horizon with warm starts, time
//!   budget, fallback and a constraint check of every plan handed out.
//!
//! # The formulation, and the choices where the paper and NOTES.md are silent
//!
//! Columns: `X(0..=N)` (`x, z, vx, vz` each), `U(0..N)` (`ux, uz`), `κ_1..κ_5(1..=N)`
//! (binaries), `W(1..=N)`, and with `δ_c > δ` one slack `σ ≥ 0`. Predicted samples
//! are `δ_c` apart (`δ_c = δ` unless `delta_c` is given). Rows, in this order:
//!
//! | rows | eq. | form |
//! |---|---|---|
//! | `init_*` | (18) | `X(0) = x(k)` (rows, so x0 changes only row bounds) |
//! | `dyn_*_τ` | (17) | `X(τ) − A_d X(τ−1) − B_d U(τ−1) = 0` |
//! | `wdef_τ` | (21) | `W − z − l κ_1 − l κ_2 = −2l` |
//! | `reg{r}_*_τ` | (22) | `C_r X(τ) − M κ_r(τ) ≤ D_r`, r = 1..4, 8 rows |
//! | `trans{r}_*_τ` | Remark 1 | `C_r X(τ−1) − M κ_r(τ) ≤ D_r` (only with `transition`) |
//! | `onereg_τ` | (23) | `κ_1 + … + κ_4 ≤ 3` |
//! | `obs_τ` | (24) | `Σ_{j=1..τ} κ_2(j) − M κ_5(τ) ≤ τ − m(k)` |
//! | `gate_τ` | (25) | `κ_1 + κ_2 + κ_5 ≤ 2` (M = 1) |
//! | `exec_obs` | ours | `x(0) + δ v_x(0) + δ²/2 u_x(0) − σ ≤ x̃ − x̄ − x_m` while `m > 0` (only with `δ_c > δ`) |
//!
//! * **Model.** A double integrator per axis (NOTES), discretised exactly by a matrix
//!   exponential of the augmented `[[A_c, B_c], [0, 0]]·δ_c` ([`expm`]).
//! * **Simple bounds.** (19), (20) and `C_0` (`0 ≤ z ≤ l`) hold in every region, so
//!   they are column bounds on `X(1..=N)` and `U`, not rows. `X(0)` is free: it is the
//!   measured state and may break the bounds slightly. `W` gets its implied range
//!   `[−2l, l]`. `x(τ)` gets the range reachable from x0 under the velocity and input
//!   bounds (interval propagation of the dynamics); it is implied by the other
//!   constraints, so it cuts nothing off, and it gives the x-rows a finite big-M.
//! * **Big-M per row.** For `s·X ≤ d + M κ`: `M = max(0, max_{box} s·X − d)` over the
//!   reachable box of that sample, the largest violation the bounds allow; with
//!   transition rows on `X(0)` the box is the point x0. For (24) `M = m(k)` (the left
//!   side exceeds `τ − m` by at most `m`); for (25) `M = 1` (NOTES). They change per
//!   sample as A values in a fixed pattern.
//! * **Counting (24).** The sum runs over the predicted samples `1..τ` (NOTES), and
//!   `m(k)` is the number still needed *after* the observation at `k` (Algorithm 1
//!   decrements before solving). The caller keeps `m`; it never goes below 0.
//! * **Cost.** `Σ_{τ=0..N} ‖X − X^d‖_Q + Σ_{τ<N} ‖U‖_{R_u} + Σ_{τ≥1} r_w W²` with
//!   `x^d(τ) = x(k) + v_x^d τ δ_c`, `z^d = z̃_s − z̄_s^e`, `v^d = (v_x^d, 0)`. `‖·‖_Q`
//!   is `vᵀQv` (no ½), so `P = 2Q`, `q = −2QX^d`, `c0 = ΣX^dᵀQX^d`: the objective is
//!   the paper's cost. `U(N)` does not act within the horizon and is left out.
//!   **`κ` is not in the quadratic cost**: with `R = 0.1 I` on `κ` too, staying in
//!   region (iii) is cheaper than descending into (iv) and the closed loop hovers
//!   (NOTES). But with no weight on `κ` at all nothing draws the head into region
//!   (ii): with `Q_z = 1` towards `z̃ − z̄^e` against `r_w = 0.1` towards `l`, the
//!   best height in (i) is below the viewing height, and when `m(k)` observations
//!   cannot fit in the horizon (Example 1: raising takes 7 samples, so 7 + 15 > 20)
//!   (24) is met by `κ_5 = 1` and the plan stays in (i) forever: `m` never drops.
//!   So we keep one piece of R: a linear cost `r_kappa2 · κ_2(τ)` (= the paper's
//!   `0.1 κ_2²` for a binary), **only while `m(k) > 0`**. It rewards each predicted
//!   sample in (ii) while observations are missing; once `m = 0` it is switched off
//!   (a q entry), so it cannot hold the head in (ii), and `κ_1, κ_3, κ_4` carry no
//!   weight, so nothing rewards hovering in (iii). The closed-loop tests check
//!   that the head observes and lands.
//! * **Transition constraints.** For each segment `X(τ−1) → X(τ)`, `τ = 1..N`, the
//!   start must lie in the region chosen for the end (`κ_r(τ) = 0`). By (23) at
//!   least one region is chosen, the regions are convex, so the whole segment of the
//!   predicted path lies in one region. No extra binaries. The first segment starts
//!   at the measured state: the segment the robot is about to execute is covered too.
//! * **Regions**, with `x̃, z̃, x̄, z̄` the estimate and its error bounds:
//!   (i) `x ≤ x̃ − x̄ − x_m`; (ii) (i) and `z ≥ min(l, z̃ + z̄)`;
//!   (iii) `x ≤ x̃ − x̄ + l`, `z ≥ z̃ + z̄`; (iv) `x̃ + x̄ ≤ x ≤ x̃ − x̄ + l`, `z ≥ z̃ − z̄`;
//!   all with `0 ≤ z ≤ l`. Membership tests use an absolute tolerance.
//! * **Prediction period δ_c > δ (the experiment).** The predicted samples (and,
//!   with `transition`, the chords between them) are `δ_c` apart, but the robot
//!   re-plans every δ, so the state it really reaches lies inside the first
//!   prediction period, on a parabola that can leave the region both ends are in.
//!   Seen: a head waiting in region (ii) for observations crept 6 mm past its front
//!   edge, and the head cut the corner of the edge band (x = 0.809, z = 0.1265 <
//!   z̃ + z̄ = 0.13). The `exec_obs` row fixes the first: while `m > 0` no predicted
//!   sample before the first may be past that edge, so neither may the state after
//!   δ. It is soft (σ at 10³ per metre, plus 10³ σ²): a new estimate can move the
//!   edge behind the head, and with the input held for δ_c the head cannot always
//!   get back within δ; then the plan brakes as hard as it may. Putting the state
//!   after δ in the region of `κ(1)` in general was tried and deadlocks: a head below
//!   the viewing height at the edge of (i) cannot reach (iii) within δ while its
//!   input is held for δ_c, and the closed loop of the experiment hovered there for
//!   400 s. The corner cut stays; use `transition` there (the chords).
//! * **Warm start and fallback.** The previous plan, shifted by `round(δ/δ_c)`
//!   predicted samples, warm-starts the solver in two ways. Its binaries (the last
//!   sample's repeated past the old horizon) are the start: the solver fixes them,
//!   re-optimises the continuous part from the new state and uses the result as its
//!   first incumbent if it is feasible. Its pseudo-costs carry over, shifted the
//!   same way ([`solver::miqp::MiqpSolver::carry_pseudocosts`]). Separately, its
//!   inputs (0 past the old horizon) are simulated from the new state, with
//!   binaries as in [`Formulation::trajectory_from_inputs`]; if that candidate
//!   passes the check it is the fallback. Handing the solver that candidate as the
//!   start instead gave it a start on 10 of Example 1's 32 later samples and 19 of
//!   the experiment's 75 (replayed inputs leave the regions, and with δ_c = 4δ the
//!   shift rounds to 0); the binaries are used on all 32 and on 74 of 75. The
//!   carried pseudo-costs then cut the experiment loop's solve time by half again
//!   (Example 1's by about 20 %). The time budget is the solver's time limit for
//!   the sample.
//! * **Experiment `l`.** Not printed for the experiment; Assumption 1 defines it as
//!   `l_f0 + l_b0 = 0.176 m`.
//! * **Simple controller (26)** has two gains `k_1` (velocity) and `k_2`
//!   (position); defaults `k_1 = 2, k_2 = 1` (critically damped, ω = 1 rad/s), output
//!   clipped to `±ā_x`, `u_z = 0`.
#![forbid(unsafe_code)]
// Indexed loops read best where several arrays share the index (the formulation's
// layout, the kinematics); `!(a > b)` is deliberate where it must also be true for
// NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod expm;
pub mod formulation;
pub mod params;
pub mod planner;
pub mod sim;

pub use error::MpcError;
pub use formulation::{regions_of, Formulation, Layout, Violation, ViolationAt};
pub use params::{HeadState, Params, Scenario, StepEstimate};
pub use planner::{simple_controller, Plan, PlanSample, PlanStatus, Planner};
