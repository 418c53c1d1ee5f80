//! The MIQP of Sec. III-E in sparse form, with a fixed pattern and in-place updates
//! of everything that changes from one sample to the next.

use solver::mps::MpsModel;
use solver::problem::{csc_from_triplets, csc_matvec};
use solver::{QpProblem, VarKind};

use crate::expm::{discretize, double_integrator};
use crate::params::{validate_estimate, validate_state};
use crate::{HeadState, MpcError, Params, StepEstimate};

const NX: usize = 4;
const NU: usize = 2;
const NK: usize = 5;
/// Region rows per sample: (i) 1, (ii) 2, (iii) 2, (iv) 3.
pub const REGION_ROWS: usize = 8;

/// Cost per metre of the slack σ of the executed-state row ([`Layout::executed`]).
/// The row is soft: a new estimate can move the edge behind the head, and with the
/// input held for δ_c the head cannot always get back within δ. The cost is far
/// above any multiplier of a position row (the objective is O(1) per metre), so
/// σ > 0 only when no plan keeps the head behind the edge (an exact penalty; a σ²
/// term of the same weight keeps P definite).
pub const EXEC_SLACK_COST: f64 = 1e3;

/// Right-hand side of the executed-state row once no observation is needed: far
/// beyond any reachable position (metres), so the row is inactive. Finite, because
/// an MPS file then states it as an ordinary number: CPLEX refuses an `Inf` RHS.
const EXEC_ROW_OFF: f64 = 1e6;

/// One row of `C_r X ≤ D_r` (r = 1..4, without `C_0`): `sign·X[comp] ≤ rhs`.
#[derive(Debug, Clone, Copy)]
struct HalfPlane {
    /// Region index 0..4 for (i)..(iv).
    region: usize,
    /// 0 for x, 1 for z.
    comp: usize,
    sign: f64,
    /// Short name for rows: `x`, `z`, `xlo`, `xhi`.
    tag: &'static str,
}

const HALF_PLANES: [HalfPlane; REGION_ROWS] = [
    HalfPlane { region: 0, comp: 0, sign: 1.0, tag: "x" },
    HalfPlane { region: 1, comp: 0, sign: 1.0, tag: "x" },
    HalfPlane { region: 1, comp: 1, sign: -1.0, tag: "z" },
    HalfPlane { region: 2, comp: 0, sign: 1.0, tag: "x" },
    HalfPlane { region: 2, comp: 1, sign: -1.0, tag: "z" },
    HalfPlane { region: 3, comp: 0, sign: -1.0, tag: "xlo" },
    HalfPlane { region: 3, comp: 0, sign: 1.0, tag: "xhi" },
    HalfPlane { region: 3, comp: 1, sign: -1.0, tag: "z" },
];

/// Right-hand sides `D_1..D_4` for the current estimate, in `HALF_PLANES` order.
fn region_rhs(p: &Params, e: &StepEstimate) -> [f64; REGION_ROWS] {
    let a1 = e.x_s - e.x_err - p.x_m;
    let b2 = p.l.min(e.z_s + e.z_err);
    let a3 = e.x_s - e.x_err + p.l;
    let b3 = e.z_s + e.z_err;
    let a4lo = e.x_s + e.x_err;
    let b4 = e.z_s - e.z_err;
    [a1, a1, -b2, a3, -b3, -a4lo, a3, -b4]
}

/// Which of the regions (i)..(iv) contain the point (x, z), each tested with an
/// absolute tolerance `tol` (NOTES: a head parked on a boundary is inside).
pub fn regions_of(p: &Params, e: &StepEstimate, x: f64, z: f64, tol: f64) -> [bool; 4] {
    let rhs = region_rhs(p, e);
    let in_c0 = z >= -tol && z <= p.l + tol;
    let mut inside = [in_c0; 4];
    for (h, d) in HALF_PLANES.iter().zip(rhs) {
        let v = if h.comp == 0 { x } else { z };
        if h.sign * v > d + tol {
            inside[h.region] = false;
        }
    }
    inside
}

/// Where each block of columns and rows starts.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Horizon N.
    pub n: usize,
    pub transition: bool,
    col_u: usize,
    col_k: usize,
    col_w: usize,
    /// The slack σ of the executed-state row (present with it).
    col_s: usize,
    pub ncols: usize,
    row_dyn: usize,
    row_w: usize,
    row_reg: usize,
    row_trans: usize,
    row_one: usize,
    row_obs: usize,
    row_gate: usize,
    /// The executed-state row, if any (see [`Layout::executed`]).
    row_exec: usize,
    pub nrows: usize,
}

impl Layout {
    fn new(n: usize, transition: bool, executed: bool) -> Layout {
        let col_u = NX * (n + 1);
        let col_k = col_u + NU * n;
        let col_w = col_k + NK * n;
        let col_s = col_w + n;
        let ncols = col_s + usize::from(executed);
        let row_dyn = NX;
        let row_w = row_dyn + NX * n;
        let row_reg = row_w + n;
        let row_trans = row_reg + REGION_ROWS * n;
        let row_one = row_trans + if transition { REGION_ROWS * n } else { 0 };
        let row_obs = row_one + n;
        let row_gate = row_obs + n;
        let row_exec = row_gate + n;
        let nrows = row_exec + usize::from(executed);
        Layout { n, transition, col_u, col_k, col_w, col_s, ncols, row_dyn, row_w, row_reg, row_trans, row_one, row_obs, row_gate, row_exec, nrows }
    }
    /// Whether the problem has the executed-state row. With δ_c > δ the state the
    /// robot reaches after one sample lies inside the first prediction period, on a
    /// parabola that can leave the region both ends are in: a head waiting in
    /// region (ii) for observations crept 6 mm past its front edge that way. While
    /// observations are needed (m > 0) no predicted sample before the first may pass
    /// that edge, so the row keeps `x(δ) = x(0) + δ v_x(0) + δ²/2 u_x(0)` behind it,
    /// up to the slack σ ([`EXEC_SLACK_COST`]).
    pub fn executed(&self) -> bool {
        self.nrows > self.row_exec
    }
    /// Column of the slack σ of the executed-state row, if there is one.
    pub fn exec_slack(&self) -> Option<usize> {
        self.executed().then_some(self.col_s)
    }
    /// Column of state component `i` (x, z, vx, vz) at predicted sample `tau` (0..=N).
    pub fn x(&self, tau: usize, i: usize) -> usize {
        NX * tau + i
    }
    /// Column of input `i` (ux, uz) applied from sample `tau` (0..N).
    pub fn u(&self, tau: usize, i: usize) -> usize {
        self.col_u + NU * tau + i
    }
    /// Column of `κ_r(τ)`, `r` in 1..=5, `tau` in 1..=N.
    pub fn kappa(&self, tau: usize, r: usize) -> usize {
        self.col_k + NK * (tau - 1) + (r - 1)
    }
    /// Column of `W(τ)`, `tau` in 1..=N.
    pub fn w(&self, tau: usize) -> usize {
        self.col_w + tau - 1
    }
    /// Binaries per predicted sample (κ_1..κ_5); they are the problem's only
    /// integers, in column order sample by sample.
    pub fn binaries_per_sample(&self) -> usize {
        NK
    }
    /// Copy the binaries κ_1..κ_5 of every predicted sample from `src` to `dst`,
    /// `shift` samples earlier (sample τ gets those of τ + shift); past the horizon
    /// the last sample's are repeated. Both slices have [`Layout::ncols`] entries.
    pub fn copy_binaries_shifted(&self, src: &[f64], shift: usize, dst: &mut [f64]) {
        for tau in 1..=self.n {
            let (from, to) = (self.kappa((tau + shift).min(self.n), 1), self.kappa(tau, 1));
            dst[to..to + NK].copy_from_slice(&src[from..from + NK]);
        }
    }
}

/// Where [`Formulation::check`] found its worst violation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViolationAt {
    /// Row index if `is_row`, else column index.
    pub index: usize,
    pub is_row: bool,
    pub amount: f64,
}

/// A violation with the row or column name.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Row or column name.
    pub name: String,
    /// By how much (≥ 0).
    pub amount: f64,
}

/// The big-M entries of the region and transition rows.
#[derive(Debug, Clone, Copy)]
struct BigM {
    /// Position in A's CSC values.
    pos: usize,
    /// Row index.
    row: usize,
    /// Which half-plane.
    h: usize,
    /// Predicted sample whose state the row constrains.
    tau_state: usize,
}

/// The problem of Sec. III-E with its per-sample data. Build once with [`new`],
/// then per sample call [`update`] and read the changed vectors.
///
/// [`new`]: Formulation::new
/// [`update`]: Formulation::update
#[derive(Debug, Clone)]
pub struct Formulation {
    params: Params,
    pub layout: Layout,
    /// `A_d`, `B_d` (row-major) for the prediction period.
    pub a_d: [f64; 16],
    pub b_d: [f64; 8],
    /// The current problem; its vectors and A's values are rewritten by `update`.
    pub problem: QpProblem,
    /// `c0` of the problem built for the current sample (the solver keeps the one it
    /// was built with; see `objective_offset`).
    c0_built: f64,
    pub col_names: Vec<String>,
    pub row_names: Vec<String>,
    bigm: Vec<BigM>,
    /// A positions of `−M` on `κ_5(τ)` in the rows (24), τ = 1..N.
    obs_pos: Vec<usize>,
    /// Reachable boxes of X(τ), τ = 0..N (lo, hi), for the big-M values.
    box_lo: Vec<f64>,
    box_hi: Vec<f64>,
    /// Scratch for A·x in `check` and P·x in `objective`.
    ax: Vec<f64>,
    px: Vec<f64>,
    /// The sample data last given to `update`.
    pub state: HeadState,
    pub m: u32,
    pub estimate: StepEstimate,
}

impl Formulation {
    /// Build the problem for the parameters' scenario (start state, first estimate,
    /// `m = m̄`). Validates the parameters.
    pub fn new(params: &Params) -> Result<Formulation, MpcError> {
        params.validate()?;
        let p = params.clone();
        let n = p.horizon;
        // Within 1e-9 s, δ_c = δ: the state after one sample is X(1), already constrained.
        let lay = Layout::new(n, p.transition, p.prediction_period() > p.delta + 1e-9);
        let (ac, bc) = double_integrator();
        let (ad, bd) = discretize(NX, NU, &ac, &bc, p.prediction_period());
        let mut a_d = [0.0; 16];
        let mut b_d = [0.0; 8];
        a_d.copy_from_slice(&ad);
        b_d.copy_from_slice(&bd);

        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        let mut row_names = vec![String::new(); lay.nrows];
        let sx = ["x", "z", "vx", "vz"];
        // (18) initial state.
        for i in 0..NX {
            trip.push((i, lay.x(0, i), 1.0));
            row_names[i] = format!("init_{}", sx[i]);
        }
        // (17) dynamics: X(τ+1) − A_d X(τ) − B_d U(τ) = 0.
        for tau in 0..n {
            for i in 0..NX {
                let r = lay.row_dyn + NX * tau + i;
                row_names[r] = format!("dyn_{}_{}", sx[i], tau + 1);
                trip.push((r, lay.x(tau + 1, i), 1.0));
                for j in 0..NX {
                    let v = a_d[i * NX + j];
                    if v != 0.0 {
                        trip.push((r, lay.x(tau, j), -v));
                    }
                }
                for j in 0..NU {
                    let v = b_d[i * NU + j];
                    if v != 0.0 {
                        trip.push((r, lay.u(tau, j), -v));
                    }
                }
            }
        }
        // (21) W(τ) − z(τ) − l κ1 − l κ2 = −2l.
        for tau in 1..=n {
            let r = lay.row_w + tau - 1;
            row_names[r] = format!("wdef_{tau}");
            trip.push((r, lay.w(tau), 1.0));
            trip.push((r, lay.x(tau, 1), -1.0));
            trip.push((r, lay.kappa(tau, 1), -p.l));
            trip.push((r, lay.kappa(tau, 2), -p.l));
        }
        // (22) region rows and, optionally, transition rows (the previous sample in
        // the region chosen for this one). The κ coefficient (−M) is set by `update`.
        let mut bigm_rows = Vec::new();
        for tau in 1..=n {
            for (h, hp) in HALF_PLANES.iter().enumerate() {
                let r = lay.row_reg + REGION_ROWS * (tau - 1) + h;
                row_names[r] = format!("reg{}_{}_{}", hp.region + 1, hp.tag, tau);
                trip.push((r, lay.x(tau, hp.comp), hp.sign));
                trip.push((r, lay.kappa(tau, hp.region + 1), 0.0));
                bigm_rows.push((r, h, tau, lay.kappa(tau, hp.region + 1)));
                if lay.transition {
                    let r = lay.row_trans + REGION_ROWS * (tau - 1) + h;
                    row_names[r] = format!("trans{}_{}_{}", hp.region + 1, hp.tag, tau);
                    trip.push((r, lay.x(tau - 1, hp.comp), hp.sign));
                    trip.push((r, lay.kappa(tau, hp.region + 1), 0.0));
                    bigm_rows.push((r, h, tau - 1, lay.kappa(tau, hp.region + 1)));
                }
            }
        }
        // (23) Σ κ1..4 ≤ 3; (24) Σ_{j≤τ} κ2(j) − M κ5(τ) ≤ τ − m; (25) κ1 + κ2 + κ5 ≤ 2.
        for tau in 1..=n {
            let r = lay.row_one + tau - 1;
            row_names[r] = format!("onereg_{tau}");
            for k in 1..=4 {
                trip.push((r, lay.kappa(tau, k), 1.0));
            }
            let r = lay.row_obs + tau - 1;
            row_names[r] = format!("obs_{tau}");
            for j in 1..=tau {
                trip.push((r, lay.kappa(j, 2), 1.0));
            }
            trip.push((r, lay.kappa(tau, 5), 0.0));
            let r = lay.row_gate + tau - 1;
            row_names[r] = format!("gate_{tau}");
            trip.push((r, lay.kappa(tau, 1), 1.0));
            trip.push((r, lay.kappa(tau, 2), 1.0));
            trip.push((r, lay.kappa(tau, 5), 1.0));
        }
        // x(δ) − σ ≤ x̃ − x̄ − x_m while m > 0 (the rhs is set by `update`).
        if let Some(cs) = lay.exec_slack() {
            let (r, d) = (lay.row_exec, p.delta);
            row_names[r] = "exec_obs".into();
            trip.push((r, lay.x(0, 0), 1.0));
            trip.push((r, lay.x(0, 2), d));
            trip.push((r, lay.u(0, 0), d * d / 2.0));
            trip.push((r, cs, -1.0));
        }
        let a = csc_from_triplets(lay.nrows, lay.ncols, &trip)?;
        if a.val().len() != trip.len() {
            // Duplicates or dropped zeros would break the fixed pattern.
            return Err(MpcError::NoFeasiblePlan("internal: A pattern lost entries"));
        }
        let find = |row: usize, col: usize| -> Result<usize, MpcError> {
            let cp = a.symbolic().col_ptr();
            let ri = &a.symbolic().row_idx()[cp[col]..cp[col + 1]];
            ri.binary_search(&row)
                .map(|k| cp[col] + k)
                .map_err(|_| MpcError::NoFeasiblePlan("internal: big-M entry missing"))
        };
        let mut bigm = Vec::with_capacity(bigm_rows.len());
        for &(row, h, tau_state, col) in &bigm_rows {
            bigm.push(BigM { pos: find(row, col)?, row, h, tau_state });
        }
        let mut obs_pos = Vec::with_capacity(n);
        for tau in 1..=n {
            obs_pos.push(find(lay.row_obs + tau - 1, lay.kappa(tau, 5))?);
        }

        // Cost (8): Σ_{τ=0..N} (X−X^d)ᵀQ(X−X^d) + Σ UᵀR_uU + Σ r_w W², P = 2·diag.
        let mut pt = Vec::new();
        for tau in 0..=n {
            for i in 0..NX {
                pt.push((lay.x(tau, i), lay.x(tau, i), 2.0 * p.q[i]));
            }
        }
        for tau in 0..n {
            for i in 0..NU {
                pt.push((lay.u(tau, i), lay.u(tau, i), 2.0 * p.r_u[i]));
            }
        }
        for tau in 1..=n {
            pt.push((lay.w(tau), lay.w(tau), 2.0 * p.r_w));
        }
        if let Some(cs) = lay.exec_slack() {
            pt.push((cs, cs, 2.0 * EXEC_SLACK_COST));
        }
        let pm = csc_from_triplets(lay.ncols, lay.ncols, &pt)?;

        // Simple bounds: (19), (20), C_0 (0 ≤ z ≤ l), binaries, the implied range of W.
        let inf = f64::INFINITY;
        let mut lb = vec![-inf; lay.ncols];
        let mut ub = vec![inf; lay.ncols];
        let mut kinds = vec![VarKind::Continuous; lay.ncols];
        for tau in 1..=n {
            lb[lay.x(tau, 1)] = 0.0;
            ub[lay.x(tau, 1)] = p.l;
            for i in 0..2 {
                lb[lay.x(tau, 2 + i)] = -p.v_max[i];
                ub[lay.x(tau, 2 + i)] = p.v_max[i];
            }
            for k in 1..=NK {
                let c = lay.kappa(tau, k);
                lb[c] = 0.0;
                ub[c] = 1.0;
                kinds[c] = VarKind::Integer;
            }
            lb[lay.w(tau)] = -2.0 * p.l;
            ub[lay.w(tau)] = p.l;
        }
        for tau in 0..n {
            for i in 0..NU {
                lb[lay.u(tau, i)] = -p.a_max[i];
                ub[lay.u(tau, i)] = p.a_max[i];
            }
        }
        if let Some(cs) = lay.exec_slack() {
            lb[cs] = 0.0;
        }
        let mut l = vec![-inf; lay.nrows];
        let mut u = vec![inf; lay.nrows];
        for r in lay.row_dyn..lay.row_w + n {
            l[r] = 0.0;
            u[r] = 0.0;
        }
        for tau in 1..=n {
            let r = lay.row_w + tau - 1;
            l[r] = -2.0 * p.l;
            u[r] = -2.0 * p.l;
            u[lay.row_one + tau - 1] = 3.0;
            u[lay.row_gate + tau - 1] = 2.0;
        }
        let mut q = vec![0.0; lay.ncols];
        if let Some(cs) = lay.exec_slack() {
            q[cs] = EXEC_SLACK_COST;
        }
        let problem = QpProblem { p: pm, q, c0: 0.0, a, l, u, lb, ub, kinds };

        let mut col_names = vec![String::new(); lay.ncols];
        for tau in 0..=n {
            for i in 0..NX {
                col_names[lay.x(tau, i)] = format!("{}_{tau}", sx[i]);
            }
        }
        for tau in 0..n {
            col_names[lay.u(tau, 0)] = format!("ux_{tau}");
            col_names[lay.u(tau, 1)] = format!("uz_{tau}");
        }
        for tau in 1..=n {
            for k in 1..=NK {
                col_names[lay.kappa(tau, k)] = format!("kappa{k}_{tau}");
            }
            col_names[lay.w(tau)] = format!("w_{tau}");
        }
        if let Some(cs) = lay.exec_slack() {
            col_names[cs] = "exec_slack".into();
        }

        let mut f = Formulation {
            params: p.clone(),
            layout: lay.clone(),
            a_d,
            b_d,
            problem,
            c0_built: 0.0,
            col_names,
            row_names,
            bigm,
            obs_pos,
            box_lo: vec![0.0; NX * (n + 1)],
            box_hi: vec![0.0; NX * (n + 1)],
            ax: vec![0.0; lay.nrows],
            px: vec![0.0; lay.ncols],
            state: p.scenario.start,
            m: p.m_bar,
            estimate: p.scenario.estimate,
        };
        f.update(p.scenario.start, p.m_bar, p.scenario.estimate)?;
        f.c0_built = f.problem.c0;
        f.problem.validate()?;
        Ok(f)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Rewrite, in place and without allocating, what changes per sample: the
    /// initial-state rows (x0), the x-bounds implied by x0 and the velocity/input
    /// bounds, the rhs and big-M values of the region and transition rows (estimate),
    /// the rhs and big-M of (24) (m), q and c0 (x^d).
    pub fn update(&mut self, x0: HeadState, m: u32, est: StepEstimate) -> Result<(), MpcError> {
        validate_state(&x0)?;
        validate_estimate(&est, self.params.l)?;
        self.state = x0;
        self.m = m;
        self.estimate = est;
        let p = &self.params;
        let lay = &self.layout;
        let n = lay.n;
        let prob = &mut self.problem;
        let x0v = [x0.x, x0.z, x0.vx, x0.vz];
        prob.l[..NX].copy_from_slice(&x0v);
        prob.u[..NX].copy_from_slice(&x0v);
        // Reachable boxes by interval propagation of the dynamics, clipped to the
        // simple bounds. Every feasible point lies inside, so a big-M taken from them
        // is large enough; x has no simple bound, its box becomes its bound.
        self.box_lo[..NX].copy_from_slice(&x0v);
        self.box_hi[..NX].copy_from_slice(&x0v);
        for tau in 0..n {
            let (prev, next) = self.box_lo.split_at_mut(NX * (tau + 1));
            let (prevh, nexth) = self.box_hi.split_at_mut(NX * (tau + 1));
            let plo = &prev[NX * tau..];
            let phi = &prevh[NX * tau..];
            for i in 0..NX {
                let (mut lo, mut hi) = (0.0, 0.0);
                for j in 0..NX {
                    let a = self.a_d[i * NX + j];
                    lo += (a * plo[j]).min(a * phi[j]);
                    hi += (a * plo[j]).max(a * phi[j]);
                }
                for j in 0..NU {
                    let b = self.b_d[i * NU + j];
                    lo -= (b * p.a_max[j]).abs();
                    hi += (b * p.a_max[j]).abs();
                }
                let c = lay.x(tau + 1, i);
                let (slo, shi) = if i == 0 { (lo, hi) } else { (prob.lb[c], prob.ub[c]) };
                let (clo, chi) = (lo.max(slo), hi.min(shi));
                // An empty box means the problem is infeasible; keep the simple bounds.
                let (clo, chi) = if clo <= chi { (clo, chi) } else { (slo, shi) };
                next[i] = clo;
                nexth[i] = chi;
            }
            prob.lb[lay.x(tau + 1, 0)] = next[0];
            prob.ub[lay.x(tau + 1, 0)] = nexth[0];
        }
        let rhs = region_rhs(p, &est);
        let vals = prob.a.val_mut();
        for b in &self.bigm {
            let hp = HALF_PLANES[b.h];
            let c = NX * b.tau_state + hp.comp;
            let worst = (hp.sign * self.box_lo[c]).max(hp.sign * self.box_hi[c]);
            vals[b.pos] = -(worst - rhs[b.h]).max(0.0);
            prob.u[b.row] = rhs[b.h];
        }
        if lay.executed() {
            prob.u[lay.row_exec] = if m > 0 { rhs[0] } else { EXEC_ROW_OFF };
        }
        let mf = m as f64;
        for tau in 1..=n {
            vals[self.obs_pos[tau - 1]] = -mf;
            prob.u[lay.row_obs + tau - 1] = tau as f64 - mf;
        }
        // q = −2Q X^d, c0 = Σ X^dᵀ Q X^d with x^d = x(k) + v_x^d τ δ_c, z^d = z̃ − z̄^e.
        let dt = p.prediction_period();
        let zd = est.z_s - est.z_err;
        let mut c0 = 0.0;
        for tau in 0..=n {
            let xd = [x0.x + p.vx_des * dt * tau as f64, zd, p.vx_des, 0.0];
            for i in 0..NX {
                prob.q[lay.x(tau, i)] = -2.0 * p.q[i] * xd[i];
                c0 += p.q[i] * xd[i] * xd[i];
            }
        }
        prob.c0 = c0;
        let rk = if m > 0 { p.r_kappa2 } else { 0.0 };
        for tau in 1..=n {
            prob.q[lay.kappa(tau, 2)] = rk;
        }
        Ok(())
    }

    /// What to add to the objective of a solver built from the first sample's problem
    /// to get this sample's objective (the solver API does not update `c0`).
    pub fn objective_offset(&self) -> f64 {
        self.problem.c0 - self.c0_built
    }

    /// The current problem with readable names, for MPS export.
    pub fn mps_model(&self, name: &str) -> MpsModel {
        MpsModel {
            name: name.to_string(),
            objective_name: "cost".to_string(),
            col_names: self.col_names.clone(),
            row_names: self.row_names.clone(),
            maximize: false,
            problem: self.problem.clone(),
        }
    }

    /// Check a full solution vector against the current problem: every row, every
    /// bound and integrality, each with absolute tolerance `tol`. Returns the worst
    /// violation beyond `tol`, if any. Does not allocate.
    pub fn check(&mut self, x: &[f64], tol: f64) -> Result<(), ViolationAt> {
        let prob = &self.problem;
        if x.len() != prob.n() {
            return Err(ViolationAt { index: 0, is_row: false, amount: f64::INFINITY });
        }
        let mut worst: Option<ViolationAt> = None;
        let mut note = |index: usize, is_row: bool, amount: f64| {
            // NaN counts as a violation.
            if !(amount <= tol) && worst.is_none_or(|w| !(amount <= w.amount)) {
                worst = Some(ViolationAt { index, is_row, amount });
            }
        };
        for j in 0..prob.n() {
            note(j, false, (prob.lb[j] - x[j]).max(x[j] - prob.ub[j]));
            if prob.kinds[j] == VarKind::Integer {
                note(j, false, (x[j] - x[j].round()).abs());
            }
        }
        csc_matvec(&prob.a, x, &mut self.ax);
        for i in 0..prob.m() {
            note(i, true, (prob.l[i] - self.ax[i]).max(self.ax[i] - prob.u[i]));
        }
        match worst {
            None => Ok(()),
            Some(w) => Err(w),
        }
    }

    /// The readable form of a violation found by [`check`](Formulation::check).
    pub fn describe(&self, v: ViolationAt) -> Violation {
        let names = if v.is_row { &self.row_names } else { &self.col_names };
        let name = names.get(v.index).cloned().unwrap_or_else(|| "solution vector length".into());
        Violation { name, amount: v.amount }
    }

    /// `½xᵀPx + qᵀx + c0` on the current data, without allocating.
    pub fn objective(&mut self, x: &[f64]) -> f64 {
        let prob = &self.problem;
        let px = &mut self.px;
        csc_matvec(&prob.p, x, px);
        let mut f = prob.c0;
        for j in 0..prob.n() {
            f += x[j] * (0.5 * px[j] + prob.q[j]);
        }
        f
    }

    /// Fill `out` (length n) with the trajectory that the inputs `inputs` (ux, uz
    /// per predicted sample, length 2N) give from the current state, and binaries as
    /// permissive as the geometry allows: `κ_r(τ) = 0` wherever X(τ) (and with
    /// transition constraints X(τ−1) too) lies in region r, `κ_5(τ) = 1` only where
    /// the count (24) would fail. Used for warm starts and the fallback plan; the
    /// result still has to pass [`check`](Formulation::check).
    pub fn trajectory_from_inputs(&self, inputs: &[f64], out: &mut [f64], tol: f64) {
        let lay = &self.layout;
        let p = &self.params;
        let n = lay.n;
        let s = self.state;
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut xs = [s.x, s.z, s.vx, s.vz];
        out[..NX].copy_from_slice(&xs);
        let mut prev_in = regions_of(p, &self.estimate, s.x, s.z, tol);
        let mut count = 0usize;
        for tau in 0..n {
            let u = [inputs.get(2 * tau).copied().unwrap_or(0.0), inputs.get(2 * tau + 1).copied().unwrap_or(0.0)];
            let mut next = [0.0; NX];
            for (i, nx) in next.iter_mut().enumerate() {
                *nx = (0..NX).map(|j| self.a_d[i * NX + j] * xs[j]).sum::<f64>()
                    + (0..NU).map(|j| self.b_d[i * NU + j] * u[j]).sum::<f64>();
            }
            xs = next;
            out[lay.u(tau, 0)] = u[0];
            out[lay.u(tau, 1)] = u[1];
            let t1 = tau + 1;
            out[lay.x(t1, 0)..lay.x(t1, 0) + NX].copy_from_slice(&xs);
            let here = regions_of(p, &self.estimate, xs[0], xs[1], tol);
            let mut k = [1.0f64; 4];
            for r in 0..4 {
                if here[r] && (!lay.transition || prev_in[r]) {
                    k[r] = 0.0;
                }
            }
            for r in 0..4 {
                out[lay.kappa(t1, r + 1)] = k[r];
            }
            count += k[1] as usize;
            let k5 = if count as f64 > t1 as f64 - self.m as f64 { 1.0 } else { 0.0 };
            out[lay.kappa(t1, 5)] = k5;
            out[lay.w(t1)] = xs[1] - 2.0 * p.l + p.l * (k[0] + k[1]);
            prev_in = here;
        }
        // The slack that the executed-state row needs.
        if let Some(cs) = lay.exec_slack() {
            let d = p.delta;
            let x_after = s.x + d * s.vx + d * d / 2.0 * out[lay.u(0, 0)];
            out[cs] = (x_after - self.problem.u[lay.row_exec]).max(0.0);
        }
    }
}
