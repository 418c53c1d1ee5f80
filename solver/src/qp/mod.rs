//! The convex QP solver: a dense **dual active-set** method in the style of
//! Goldfarb–Idnani and DAQP, with a proximal-point outer loop for semidefinite `P`.
//!
//! # Why a dual method
//!
//! * The planner's QPs (and the nodes of branch and bound) are small and dense, and are
//!   solved again and again with a slightly changed right-hand side. A dual method
//!   needs no feasible starting point: any working set with sign-feasible multipliers
//!   will do (the empty set always does), so a warm start after *any* data change is
//!   valid, and a branch-and-bound child starts from its parent's working set.
//! * Each iteration either increases the dual objective or removes a constraint, so
//!   the method terminates; infeasibility shows up as an unbounded dual ray (a
//!   violated constraint that depends linearly on the working set with no multiplier
//!   that can block), which is a certificate rather than a stall.
//! * A dual bound is available at every iteration, which branch and bound uses to cut a
//!   node off early.
//!
//! # Semidefinite `P`
//!
//! A dual method needs `H ≻ 0`. When `P` is not numerically positive definite the
//! solver minimises `f(x) + ε/2‖x − x_k‖²` and moves the centre `x_k` to the result
//! (proximal point, as DAQP does). Each round starts hot from the previous working
//! set, so once the working set settles a round costs one O(n²) solve. The rounds stop
//! when `ε‖x − x_k‖∞` — the dual residual of the *original* problem — is below
//! tolerance. A direction along which the rounds keep moving with `P d = 0`,
//! `qᵀd < 0` and `A d` feasible is reported as dual infeasible (unbounded). Rounds
//! that settle while a row set aside in a degenerate exchange is still violated mean
//! `H` is too ill-conditioned to tell that row apart: ε is raised ×100 (up to ×10⁴)
//! for the rest of the solve. Any round that ends with such a row still violated
//! makes the rounds after it add rows by Bland's rule from their start.
//!
//! # Factorisations (measured choice)
//!
//! * `H = P̄ + εI` is factorised once with faer's dense Cholesky and inverted
//!   explicitly (`hinv`): columns that P̄ couples to no other (branch and bound's
//!   binaries and slacks) get a scalar inverse, the rest one dense block. Bounds
//!   and sparse rows then cost at most O(n·nnz(row)) per product `H⁻¹c`, and the
//!   primal iterate one dense product of the coupled block.
//! * The working set keeps an LDLᵀ of its Gram matrix `C_W H⁻¹ C_Wᵀ`, updated by one row
//!   on an add and by a rank-one update on a removal (see `gram`). Nothing is
//!   refactorised during a solve; only a change of `P` or `A` values rebuilds `H⁻¹` and
//!   the Gram factor of the current working set. Solves, warm starts and updates of
//!   the data (same pattern) allocate nothing after [`QpSolver::new`].
//! * A caller that keeps many columns fixed over many solves can have them held as
//!   constants ([`QpSolver::freeze_fixed_columns`]): `H⁻¹` is then the inverse on
//!   the free columns, and the working set, which would otherwise pin every fixed
//!   bound, is smaller by as many members. On the planner's Example 1 loop the
//!   binaries presolve fixes took a third of the root working set. Columns that
//!   `P` couples to no other can also be held as their bounds come and go
//!   ([`QpSolver::hold_fixed_uncoupled_columns`]): each change is then a
//!   rank-one update of the Gram factor instead of a refactorisation.
//!
//! # When the iterations end without a verdict
//!
//! A nearly dependent working set can stall the method on a (nearly) infeasible
//! problem. Then the multipliers, which diverge along the dual ray, are tested as a
//! Farkas certificate on the original data (`farkas_certificate`). A hot restart
//! that still ends in `numerical_error` is solved once more from cold, and a cold
//! solve that does, once more with Bland's rule from the start, and at last with
//! every fixed column held as a constant instead of pinned by its bound
//! ([`Settings::cold_retry`]).
//!
//! A violated row that depends on the working set proves infeasibility when its
//! bounds contradict the members' by 1e-5 (relative); below that gap, its ray is
//! checked as a certificate on the original data. A row set aside as redundant that the final point still
//! violates by more than 100 primal tolerances makes the result `numerical_error`,
//! not optimal.
//!
//! Data are equilibrated (Ruiz) first; all residuals in [`Solution`] are measured on
//! the original, unscaled data after the solve.

// Dense linear algebra reads best with explicit indices; `!(a > b)` is deliberate
// where it must also be true for NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod gram;
mod hinv;
mod scaling;
mod sparse;

use alloc::vec;
use alloc::vec::Vec;


use crate::clock::Clock;
use crate::problem::{check_symmetric, csc_matvec, csc_matvec_transposed};
use crate::solution::{ActiveBound, Solution, Status};
use crate::{Error, QpProblem, Settings};
use gram::{Append, Gram};
use hinv::HessianInverse;
use scaling::Scaling;
use sparse::Csr;

/// Which bound of constraint `i` a working-set member holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side2 {
    Lower,
    Upper,
    Equal,
}

/// What the exact solve on a settled working set found.
enum Face {
    /// KKT holds for the whole problem: done.
    Optimal,
    /// Nothing usable (e.g. a multiplier of the wrong sign): keep iterating.
    Failed,
}

/// Result of adding a violated constraint.
#[derive(PartialEq)]
enum Added {
    Yes,
    Redundant,
    Infeasible,
}

/// Why the inner active-set loop stopped.
enum Inner {
    /// No violated constraint but those that sat out (skipped): `set_aside` is
    /// the largest violation among them over its primal tolerance (0 if none).
    Converged { set_aside: f64 },
    Infeasible,
    Limit(Status),
}

/// A convex QP solver instance: the problem's scaled data, the factorisation of `H`,
/// and one workspace, all allocated in [`QpSolver::new`].
///
/// Constraints are numbered `0..m` for the rows of `A` and `m..m+n` for the bounds
/// on `x`. Successive [`QpSolver::solve`] calls start from the previous working set
/// (hot start); [`QpSolver::reset_warm_start`] forgets it.
#[derive(Debug, Clone)]
pub struct QpSolver {
    settings: Settings,
    n: usize,
    m: usize,
    /// The original problem: residuals and objective are measured on it.
    orig: QpProblem,
    scaling: Scaling,
    /// Scaled P and A, by rows.
    p: Csr,
    a: Csr,
    /// Scaled q.
    q: Vec<f64>,
    /// Scaled bounds of all m+n constraints.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Proximal weight (0 when P is positive definite).
    eps: f64,
    /// Set once P was found too ill-conditioned to go without the proximal term.
    force_prox: bool,
    /// (P̄ + εI)⁻¹.
    hinv: HessianInverse,
    /// P values before an update, to restore if it is refused.
    p_prev: Vec<f64>,
    /// Stop once the dual bound reaches this (scaled objective units, c0 removed).
    cutoff_scaled: f64,
    /// Bumped whenever H⁻¹ or the constraint data change: a [`WarmState`] taken
    /// before holds a Gram factor of other matrices.
    factor_gen: u64,
    /// Fixed columns held as constants ([`QpSolver::freeze_fixed_columns`]), as a
    /// mask and a list (capacity n).
    frozen: Vec<bool>,
    frozen_cols: Vec<usize>,
    /// The caller's frozen mask while a failed solve is retried with every fixed
    /// column frozen.
    frozen_saved: Vec<bool>,
    /// The frozen set changed since H was factorised: the next solve refactorises.
    refactor_due: bool,
    /// A fast freeze or thaw could not update the Gram factor: H⁻¹ is up to
    /// date, the next solve rebuilds the working set's factor.
    regram_due: bool,
    /// Hold every fixed column that P̄ couples to no other as a constant, as its
    /// bounds change ([`QpSolver::hold_fixed_uncoupled_columns`]).
    hold_uncoupled: bool,
    /// H's largest diagonal at the last factorisation: a thawed column's own
    /// diagonal must pass the same definiteness test as the others did.
    h_maxdiag: f64,
    /// Factor on `eps_prox` for this solve: raised when the proximal rounds settle
    /// on a point that violates a row set aside (see `run`), reset after the solve.
    prox_boost: f64,
    ws: Workspace,
    sol: Solution,
}

/// A copy of a solver's working set and its Gram factor, taken with
/// [`QpSolver::save_warm_state`] and put back with [`QpSolver::restore_warm_state`].
/// Branch and bound uses it to return to a parent after solving a child (strong
/// branching, dives) without refactorising. Sized once by [`WarmState::new`].
#[derive(Debug, Clone)]
pub struct WarmState {
    gram: Gram,
    w: Vec<usize>,
    side: Vec<Side2>,
    mu: Vec<f64>,
    xk: Vec<f64>,
    have_x: bool,
    gen: u64,
    /// The frozen columns the Gram factor belongs to: a restore brings it to the
    /// frozen set of the moment (within one `gen` only held uncoupled columns
    /// change).
    frozen: Vec<bool>,
}

impl WarmState {
    /// Buffers for snapshots of `solver` (or any solver of the same size).
    pub fn new(solver: &QpSolver) -> Self {
        let n = solver.n;
        Self {
            gram: Gram::new(n),
            w: Vec::with_capacity(n),
            side: Vec::with_capacity(n),
            mu: Vec::with_capacity(n),
            xk: vec![0.0; n],
            have_x: false,
            gen: u64::MAX,
            frozen: vec![false; n],
        }
    }
}

/// Everything the iterations touch, sized at setup.
#[derive(Debug, Clone)]
struct Workspace {
    gram: Gram,
    /// The factor before a rank-one update that may fail (`working_set_follows`).
    gram_backup: Gram,
    /// Working set: constraint ids, sides, multipliers, shifted right-hand sides.
    w: Vec<usize>,
    side: Vec<Side2>,
    mu: Vec<f64>,
    mu_star: Vec<f64>,
    bhat: Vec<f64>,
    /// Forward solve of L y = −b̂ from the last μ* (see `Gram::solve_keeping_forward`)
    /// and how many of its leading entries still hold.
    fwd: Vec<f64>,
    fwd_valid: usize,
    /// Position in `w` of each constraint, or `NONE`.
    pos: Vec<usize>,
    /// Constraints found redundant with the current working set.
    skip: Vec<bool>,
    /// Additions of each constraint in the current inner call.
    add_count: Vec<u16>,
    /// Scratch.
    g: Vec<f64>,
    alpha: Vec<f64>,
    x: Vec<f64>,
    xk: Vec<f64>,
    f: Vec<f64>,
    w0: Vec<f64>,
    s: Vec<f64>,
    hc: Vec<f64>,
    ax: Vec<f64>,
    /// `ax` is the scaled A x̄ of the final x̄ (the last violation scan's): `finish`
    /// then unscales it instead of multiplying by the original A again.
    ax_final: bool,
    tmp_n: Vec<f64>,
    farkas: FarkasScratch,
    tmp_m: Vec<f64>,
    /// Whether `xk` holds a usable prox centre from a previous solve or the caller.
    have_x: bool,
    /// Working-set changes so far (adds + removals): a round that changes nothing has
    /// settled, and is finished by an exact solve on the working set.
    changes: usize,
    /// Proximal rounds of the last solve.
    rounds: usize,
    /// The dual bound that stopped the last solve at its cutoff (scaled units).
    cutoff_objective: f64,
    /// The dual objective at μ = 0 for the current f (scaled units), while a cutoff
    /// is set.
    dual_at_zero: f64,
    /// The working set while `rebuild_gram` re-adds it.
    w_prev: Vec<usize>,
    side_prev: Vec<Side2>,
    mu_prev: Vec<f64>,
    /// Bland's rule from the first iteration of each round (the last retry of a
    /// failed solve, and the rounds after an unclean one).
    bland_from_start: bool,
    /// μ and x before a refinement round that may be undone.
    refine_mu: Vec<f64>,
    refine_x: Vec<f64>,
    /// The proximal rounds' last two steps x − x_k (`extrapolate_centre`).
    prox_step: Vec<f64>,
    prox_step_prev: Vec<f64>,
    have_prox_step: bool,
    /// Times the centre moved ahead in this attempt.
    prox_jumps: usize,
    /// Projected-CG vectors.
    cg_r: Vec<f64>,
    cg_g: Vec<f64>,
    cg_d: Vec<f64>,
    cg_pd: Vec<f64>,
    cg_x: Vec<f64>,
    cg_v: Vec<f64>,
}

const NONE: usize = usize::MAX;
/// [`QpSolver::update_a_values_rescaling`] keeps the column scale while every
/// column's largest scaled entry stays within this factor of 1. Measured on the
/// MIQP's closed loops and the six simulated climbs (instructions against a full
/// rescale every sample): 3 gave Example 1 −5.1 %, the experiment −0.7 %, the
/// climbs −4.0 %; 10 gave −5.4 %, +5.7 % (its node counts, which move by up to
/// 50 % per sample either way with round-off), −4.8 %.
const BALANCE_SPREAD: f64 = 3.0;
/// How many primal tolerances a row that sat out as redundant may stay violated
/// by at the end of the iterations (without the proximal term) for the point to
/// count as optimal.
const SET_ASIDE_LIMIT: f64 = 100.0;
/// Largest |μ_t r_t| (scaled units, relative to 1 + |f|) that
/// `refine_heavy_members` leaves alone.
const REFINE_TARGET: f64 = 1e-10;
/// Relative gap of the bounds that makes a dependent row's Farkas ray an
/// infeasibility certificate. Measured on Maros–Mészáros: at 1e-7 and 1e-6, rounding
/// gaps made QSCFXM1/QSCFXM2 "infeasible"; a smaller true gap now ends in an honest
/// failure status instead of a certificate.
const FARKAS_GAP: f64 = 1e-5;
/// See the cycling guard in `inner`.
const MAX_ADDS_PER_CALL: u16 = 8;
/// Members that freezing one column may drop as dependent before the working
/// set's factor is rebuilt instead (see `working_set_follows`).
const MAX_DEPENDENT_DROPS: usize = 4;
/// Rounds on one working set before `extrapolate_centre` looks at their steps,
/// and the most steps it moves the centre ahead at once.
const PROX_STALL_ROUNDS: usize = 20;
const PROX_EXTRAPOLATION_MAX: f64 = 1e4;
/// The most times one attempt moves its centre ahead: a jump sets off fast
/// transients that look like the next crawl, and on an unbounded problem jumping
/// on and on kept the rounds from settling into the ray that proves it (seed
/// 4225756458983788276 of `unbounded_detected`). Measured on the QP sets: 2 lost
/// most of what jumping gains (QBEACONF 1 718 iterations instead of 390, QBORE3D
/// 3 769 instead of 702), 8 only part of it on QSHARE1B (2 499 instead of 910).
const PROX_JUMPS_PER_SOLVE: usize = 8;
/// How `eps_prox` is raised when the proximal rounds settle on a point that
/// violates a row set aside, and the largest factor.
const PROX_BOOST_STEP: f64 = 100.0;
const MAX_PROX_BOOST: f64 = 1e4;

impl Workspace {
    fn new(n: usize, m: usize) -> Self {
        let cap = n;
        Self {
            gram: Gram::new(cap),
            gram_backup: Gram::new(cap),
            w: Vec::with_capacity(cap),
            side: Vec::with_capacity(cap),
            mu: Vec::with_capacity(cap),
            mu_star: vec![0.0; cap],
            bhat: Vec::with_capacity(cap),
            fwd: vec![0.0; cap],
            fwd_valid: 0,
            pos: vec![NONE; m + n],
            skip: vec![false; m + n],
            add_count: vec![0; m + n],
            g: vec![0.0; cap],
            alpha: vec![0.0; cap],
            x: vec![0.0; n],
            xk: vec![0.0; n],
            f: vec![0.0; n],
            w0: vec![0.0; n],
            s: vec![0.0; n],
            hc: vec![0.0; n],
            ax: vec![0.0; m],
            ax_final: false,
            tmp_n: vec![0.0; n],
            farkas: FarkasScratch::new(n, m),
            tmp_m: vec![0.0; m],
            have_x: false,
            changes: 0,
            rounds: 0,
            cutoff_objective: f64::NAN,
            dual_at_zero: f64::NAN,
            w_prev: Vec::with_capacity(cap),
            side_prev: Vec::with_capacity(cap),
            mu_prev: Vec::with_capacity(cap),
            bland_from_start: false,
            refine_mu: vec![0.0; cap],
            refine_x: vec![0.0; n],
            prox_step: vec![0.0; n],
            prox_step_prev: vec![0.0; n],
            have_prox_step: false,
            prox_jumps: 0,
            cg_r: vec![0.0; n],
            cg_g: vec![0.0; n],
            cg_d: vec![0.0; n],
            cg_pd: vec![0.0; n],
            cg_x: vec![0.0; n],
            cg_v: vec![0.0; cap],
        }
    }

    fn clear_working_set(&mut self) {
        for &i in &self.w {
            self.pos[i] = NONE;
        }
        self.w.clear();
        self.side.clear();
        self.mu.clear();
        self.bhat.clear();
        self.gram.clear();
        self.fwd_valid = 0;
    }

    /// Record constraint i as the newest member (its Gram row is already appended).
    fn push_member(&mut self, i: usize, side: Side2, mu: f64, bhat: f64) {
        self.changes += 1;
        self.pos[i] = self.w.len();
        self.w.push(i);
        self.side.push(side);
        self.mu.push(mu);
        self.bhat.push(bhat);
    }

    fn remove_at(&mut self, t: usize) {
        self.changes += 1;
        self.gram.remove(t);
        self.fwd_valid = self.fwd_valid.min(t);
        self.pos[self.w[t]] = NONE;
        self.w.remove(t);
        self.side.remove(t);
        self.mu.remove(t);
        self.bhat.remove(t);
        for (k, &i) in self.w.iter().enumerate().skip(t) {
            self.pos[i] = k;
        }
    }
}

impl QpSolver {
    /// Validate, scale and factorise. Fails on bad input (see [`Error`]), including a
    /// `P` that is not positive semidefinite, and on integer columns.
    pub fn new(problem: &QpProblem, settings: Settings) -> Result<Self, Error> {
        // `new_relaxation` validates; only the integer check is ours.
        let ni = problem.num_integers();
        if ni > 0 {
            return Err(Error::HasIntegers { count: ni });
        }
        Self::new_relaxation(problem, settings)
    }

    /// As [`QpSolver::new`], but integer columns are treated as continuous (the
    /// relaxation branch and bound works on).
    pub fn new_relaxation(problem: &QpProblem, settings: Settings) -> Result<Self, Error> {
        settings.validate()?;
        problem.validate()?;
        let (n, m) = (problem.n(), problem.m());
        let mut p = Csr::from_csc(&problem.p);
        let mut a = Csr::from_csc(&problem.a);
        let mut q = problem.q.clone();
        let scaling = Scaling::equilibrate(&mut p, &mut a, &mut q, settings.scaling_iters);
        let hinv = HessianInverse::new(&p);
        let mut s = Self {
            settings,
            n,
            m,
            orig: problem.clone(),
            scaling,
            p,
            a,
            q,
            lo: vec![0.0; m + n],
            hi: vec![0.0; m + n],
            eps: 0.0,
            force_prox: false,
            hinv,
            p_prev: vec![0.0; problem.p.val().len()],
            cutoff_scaled: f64::INFINITY,
            factor_gen: 0,
            frozen: vec![false; n],
            frozen_cols: Vec::with_capacity(n),
            frozen_saved: vec![false; n],
            refactor_due: false,
            regram_due: false,
            hold_uncoupled: false,
            h_maxdiag: 0.0,
            prox_boost: 1.0,
            ws: Workspace::new(n, m),
            sol: Solution {
                status: Status::NumericalError,
                x: vec![0.0; n],
                y: vec![0.0; m],
                z: vec![0.0; n],
                objective: f64::NAN,
                dual_objective: f64::NAN,
                iterations: 0,
                solve_time_s: 0.0,
                prim_res: f64::NAN,
                dual_res: f64::NAN,
                comp_res: f64::NAN,
                working_set: Vec::with_capacity(n),
            },
        };
        s.scale_bounds();
        s.factorize()?;
        Ok(s)
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Change the iteration limit of later solves (at least 1); data, factors and
    /// warm start stay. Branch and bound gives strong-branching probes a tighter one.
    pub fn set_max_iter(&mut self, max_iter: usize) -> Result<(), Error> {
        if max_iter == 0 {
            return Err(Error::InvalidSetting { name: "max_iter", reason: "must be at least 1" });
        }
        self.settings.max_iter = max_iter;
        Ok(())
    }

    /// The problem as given (unscaled), with any updates applied.
    pub fn problem(&self) -> &QpProblem {
        &self.orig
    }

    /// Whether the proximal outer loop is in use (P not numerically definite).
    pub fn uses_proximal_rounds(&self) -> bool {
        self.eps > 0.0
    }

    /// Diagnostics of the last solve: (proximal weight ε, working-set size,
    /// working-set changes so far).
    pub fn diagnostics(&self) -> (f64, usize, usize) {
        (self.eps, self.ws.w.len(), self.ws.changes)
    }

    /// Proximal rounds the last solve took (1 when P is definite).
    pub fn last_prox_rounds(&self) -> usize {
        self.ws.rounds
    }

    /// The last solution (as returned by the last [`QpSolver::solve`]).
    pub fn solution(&self) -> &Solution {
        &self.sol
    }

    fn scale_bounds(&mut self) {
        self.scale_row_bounds();
        self.scale_column_bounds();
    }

    fn scale_row_bounds(&mut self) {
        for i in 0..self.m {
            let e = self.scaling.e[i];
            self.lo[i] = self.orig.l[i] * e;
            self.hi[i] = self.orig.u[i] * e;
        }
    }

    fn scale_column_bounds(&mut self) {
        let (m, n) = (self.m, self.n);
        for j in 0..n {
            let d = self.scaling.d[j];
            self.lo[m + j] = self.orig.lb[j] / d;
            self.hi[m + j] = self.orig.ub[j] / d;
        }
    }

    /// Build H = P̄ (+ εI when needed) on the columns that are not frozen, check
    /// convexity, and invert it. Columns stay frozen only when H on the rest is
    /// definite: the proximal rounds move every column.
    fn factorize(&mut self) -> Result<(), Error> {
        self.refactor_due = false;
        self.factor_gen += 1;
        if self.n == 0 {
            return Ok(());
        }
        self.hinv.set_frozen(&self.frozen);
        let r = self.factorize_free();
        if self.frozen_cols.is_empty() || (r.is_ok() && self.eps == 0.0) {
            return r;
        }
        self.unfreeze_all();
        self.hinv.set_frozen(&self.frozen);
        self.factorize_free()
    }

    fn unfreeze_all(&mut self) {
        for &j in &self.frozen_cols {
            self.frozen[j] = false;
        }
        self.frozen_cols.clear();
    }

    fn factorize_free(&mut self) -> Result<(), Error> {
        let maxdiag = self.hinv.load(&self.p, 0.0);
        self.h_maxdiag = maxdiag;
        // Positive definite enough to skip the proximal loop? Judge by the smallest
        // Cholesky pivot relative to the largest diagonal.
        let definite = !self.force_prox && matches!(self.hinv.factor(), Ok(piv) if piv.value > 1e-9 * maxdiag.max(1.0));
        self.eps = if definite { 0.0 } else { self.settings.eps_prox * self.prox_boost };
        if !definite {
            self.hinv.load(&self.p, self.eps);
            // A pivot ≤ 0 of P + εI means an eigenvalue of P at most −ε; a pivot that
            // the regularisation alone keeps positive means negative curvature of P.
            match self.hinv.factor() {
                Err(column) => return Err(Error::NotConvex { column, curvature: -self.eps }),
                Ok(piv) if piv.value < 0.5 * self.eps => {
                    return Err(Error::NotConvex { column: piv.column, curvature: piv.value - self.eps });
                }
                Ok(_) => {}
            }
        }
        let inv_max = self.hinv.invert();
        // Cholesky pivots can miss a singular P: judge by the condition estimate
        // ‖H‖·‖H⁻¹‖ too, and redo with the proximal term if it is not small.
        if self.eps == 0.0 && maxdiag * inv_max > 1e10 {
            return self.factorize_with_prox();
        }
        Ok(())
    }

    // ----- constraint access: ids 0..m are rows of A, m..m+n are bounds -----

    #[inline]
    fn c_dot(&self, i: usize, x: &[f64]) -> f64 {
        if i < self.m {
            self.a.row_dot(i, x)
        } else {
            x[i - self.m]
        }
    }

    #[inline]
    fn c_axpy(a: &Csr, m: usize, i: usize, alpha: f64, y: &mut [f64]) {
        if i < m {
            a.row_axpy(i, alpha, y)
        } else {
            y[i - m] += alpha
        }
    }

    /// out = H⁻¹ c_i, using the sparsity of c_i.
    fn hinv_c(hinv: &HessianInverse, a: &Csr, m: usize, i: usize, out: &mut [f64]) {
        if i >= m {
            hinv.col_into(i - m, out);
            return;
        }
        out.iter_mut().for_each(|v| *v = 0.0);
        for (j, v) in a.row(i) {
            hinv.col_axpy(j, v, out);
        }
    }

    /// Constraint i's column of G against the working set: `g[t]` = c_{w_t}ᵀ H⁻¹ c_i;
    /// returns c_iᵀ H⁻¹ c_i (`hc` is scratch). The bound of a column that P̄ couples
    /// to nothing (branch and bound's binaries) takes a shortcut: H⁻¹c_i is a
    /// multiple of e_j, so each entry is one coefficient of a member, and H⁻¹c_i
    /// itself is never formed.
    fn gram_column(&mut self, i: usize) -> f64 {
        let m = self.m;
        let k = self.ws.w.len();
        if i >= m {
            if let Some(h) = self.hinv.uncoupled_inverse(i - m) {
                let j = i - m;
                for t in 0..k {
                    let r = self.ws.w[t];
                    self.ws.g[t] = if r < m { h * self.a.coeff(r, j) } else if r == i { h } else { 0.0 };
                }
                return h;
            }
        }
        Self::hinv_c(&self.hinv, &self.a, m, i, &mut self.ws.hc);
        for t in 0..k {
            self.ws.g[t] = self.c_dot(self.ws.w[t], &self.ws.hc);
        }
        self.c_dot(i, &self.ws.hc)
    }

    /// The rounds' test of a dual residual in the original units: `eps_dual`
    /// relative to the original q.
    fn dual_tolerance(&self) -> f64 {
        self.settings.eps_dual * (1.0 + self.orig.q.iter().fold(0.0f64, |a, v| a.max(v.abs())))
    }

    /// Primal tolerance of constraint i at scaled bound b: `eps_primal·max(1, |b|)`
    /// in the *original* units (a row's scale E_i, a column's 1/D_j).
    #[inline]
    fn ptol(&self, i: usize, b: f64) -> f64 {
        let s = if i < self.m { self.scaling.e[i] } else { 1.0 / self.scaling.d[i - self.m] };
        self.settings.eps_primal * s.max(b.abs())
    }

    /// Is value r of constraint i outside its bounds by more than the tolerance?
    #[inline]
    fn violates(&self, i: usize, r: f64) -> bool {
        self.violation_over_tolerance(i, r) > 1.0
    }

    /// How far value r of constraint i lies outside its bounds, in primal
    /// tolerances (0 inside).
    fn violation_over_tolerance(&self, i: usize, r: f64) -> f64 {
        let (lo, hi) = (self.lo[i], self.hi[i]);
        if r > hi {
            (r - hi) / self.ptol(i, hi)
        } else if r < lo {
            (lo - r) / self.ptol(i, lo)
        } else {
            0.0
        }
    }

    /// The bound of constraint i less the frozen columns' share of its activity
    /// (what it leaves for the free columns).
    fn free_bound(&self, i: usize, side: Side2) -> f64 {
        let b = self.bound(i, side);
        if i >= self.m || self.frozen_cols.is_empty() {
            return b;
        }
        let mut share = 0.0;
        for (c, v) in self.a.row(i) {
            if self.frozen[c] {
                share += v * self.lo[self.m + c];
            }
        }
        b - share
    }

    fn bound(&self, i: usize, side: Side2) -> f64 {
        match side {
            Side2::Upper | Side2::Equal => self.hi[i],
            Side2::Lower => self.lo[i],
        }
    }

    // ----- warm start -----

    /// Stop a solve with [`Status::Cutoff`] as soon as its dual bound proves that the
    /// optimum is at least `cutoff` (objective units, constant included). `None`
    /// switches it off. The bound exists only when `P` is definite (no proximal
    /// rounds); otherwise the cutoff is ignored.
    pub fn set_cutoff(&mut self, cutoff: Option<f64>) {
        self.cutoff_scaled = match cutoff {
            Some(c) if !c.is_nan() => (c - self.orig.c0) * self.scaling.c,
            _ => f64::INFINITY,
        };
    }

    /// Hold the columns that are fixed now (lb = ub) as constants from the next
    /// solve on, instead of pinning their bounds into the working set: H is
    /// refactorised without them, so every Gram product and factor update works on
    /// a smaller working set. A frozen column whose bounds part later thaws (the
    /// next solve refactorises); one that stays fixed may move to another value.
    /// For callers that fix many columns for many solves (branch and bound fixes
    /// its presolved binaries for a whole tree), as each change of the frozen set
    /// costs a refactorisation. Convexity is then judged on the free columns, and
    /// frozen columns are not in [`Solution::working_set`] (nor taken from a warm
    /// start). Ignored while `P` needs the proximal rounds.
    pub fn freeze_fixed_columns(&mut self) {
        if self.eps > 0.0 {
            return;
        }
        let mut changed = false;
        for j in 0..self.n {
            let fixed = self.column_fixed(j);
            if fixed != self.frozen[j] {
                self.frozen[j] = fixed;
                changed = true;
            }
        }
        if changed {
            self.frozen_cols.clear();
            self.frozen_cols.extend((0..self.n).filter(|&j| self.frozen[j]));
            self.refactor_due = true;
        }
    }

    /// From now on, hold every fixed column that `P̄` couples to no other (each
    /// one's block of `H` is its diagonal) as a constant, as
    /// [`QpSolver::freeze_fixed_columns`] does, but at once whenever bounds
    /// change and without a refactorisation: H⁻¹ on the other columns stays as
    /// it is, and the working set's Gram factor takes each column's share by a
    /// rank-one update. For callers that fix and free such columns all the time:
    /// branch and bound, whose binaries are uncoupled. Ignored while `P` needs
    /// the proximal rounds.
    pub fn hold_fixed_uncoupled_columns(&mut self, hold: bool) {
        self.hold_uncoupled = hold;
        if hold && self.freeze_fixed_uncoupled() {
            self.finish_frozen_change();
        }
    }

    /// Freeze the fixed uncoupled columns that are not yet frozen (fast path);
    /// whether any froze.
    fn freeze_fixed_uncoupled(&mut self) -> bool {
        let mut any = false;
        for j in 0..self.n {
            if !self.frozen[j] && self.column_fixed(j) {
                any |= self.switch_uncoupled(j, true);
            }
        }
        any
    }

    /// Freeze or thaw uncoupled column j without refactorising; false when that
    /// is not possible (coupled, the proximal rounds in use, a refactorisation
    /// due, or a diagonal that would not pass the definiteness test).
    fn switch_uncoupled(&mut self, j: usize, freeze: bool) -> bool {
        if self.eps > 0.0 || self.refactor_due || self.hinv.uncoupled_inverse(j).is_none() {
            return false;
        }
        let h_jj = self.p.coeff(j, j);
        if !(h_jj > 1e-9 * self.h_maxdiag.max(1.0)) {
            return false;
        }
        self.hinv.set_uncoupled_frozen(j, freeze, h_jj);
        self.frozen[j] = freeze;
        self.working_set_follows(j, freeze, h_jj);
        true
    }

    /// The working set after uncoupled column j (diagonal `h_jj` of H) froze or
    /// thawed: a frozen column's bound leaves it, and G = C_W H⁻¹ C_Wᵀ loses (or
    /// regains) a_j a_jᵀ / h_jj, a_j the members' entries in column j. When the
    /// factor does not take that, the next solve rebuilds it.
    fn working_set_follows(&mut self, j: usize, frozen: bool, h_jj: f64) {
        if frozen {
            let t = self.ws.pos[self.m + j];
            if t != NONE {
                self.ws.remove_at(t);
            }
        }
        let sigma = if frozen { -1.0 / h_jj } else { 1.0 / h_jj };
        if self.regram_due {
            return;
        }
        let m = self.m;
        let mut any = false;
        for t in 0..self.ws.w.len() {
            let i = self.ws.w[t];
            let v = if i < m { self.a.coeff(i, j) } else { 0.0 };
            self.ws.alpha[t] = v;
            any |= v != 0.0;
        }
        if !any {
            return;
        }
        // Freezing can leave a member dependent on the ones before it (on the free
        // columns): the update then fails at its pivot. That member leaves, as a
        // rebuild would drop it, and the update is redone on the factor from
        // before (rebuilding member by member had cost 4.8 % of Example 1's closed
        // loop). Thawing only raises pivots.
        self.ws.gram_backup.copy_from(&self.ws.gram);
        for _ in 0..MAX_DEPENDENT_DROPS {
            let k = self.ws.w.len();
            self.ws.mu_star[..k].copy_from_slice(&self.ws.alpha[..k]);
            match self.ws.gram.rank_one_update_at(&mut self.ws.mu_star[..k], sigma, self.settings.eps_pivot) {
                Ok(()) => return,
                Err(p) => {
                    self.ws.gram.copy_from(&self.ws.gram_backup);
                    self.ws.remove_at(p);
                    self.ws.alpha.copy_within(p + 1..k, p);
                    self.ws.gram_backup.copy_from(&self.ws.gram);
                }
            }
        }
        self.regram_due = true;
    }

    /// After columns froze or thawed: the list, and the factor's rank.
    fn finish_frozen_change(&mut self) {
        self.frozen_cols.clear();
        self.frozen_cols.extend((0..self.n).filter(|&j| self.frozen[j]));
        let rank = self.n - self.frozen_cols.len();
        self.ws.gram.set_rank(rank);
        if self.ws.w.len() > rank {
            self.regram_due = true;
        }
    }

    /// After a change of column bounds: frozen columns that are no longer fixed
    /// thaw (uncoupled ones at once, the others at the next solve, which
    /// refactorises), and held uncoupled columns that became fixed freeze.
    fn sync_frozen(&mut self) {
        let mut changed = false;
        for t in 0..self.frozen_cols.len() {
            let j = self.frozen_cols[t];
            if self.column_fixed(j) {
                continue;
            }
            changed = true;
            if !self.switch_uncoupled(j, false) {
                self.frozen[j] = false;
                self.refactor_due = true;
            }
        }
        if self.hold_uncoupled {
            changed |= self.freeze_fixed_uncoupled();
        }
        if changed {
            self.finish_frozen_change();
        }
    }

    /// Column j's bounds are equal (valid bounds make that value finite).
    fn column_fixed(&self, j: usize) -> bool {
        self.lo[self.m + j] == self.hi[self.m + j]
    }

    /// The current working set (what the next solve starts from), written into `out`
    /// in the format of [`Solution::working_set`]; no allocation when `out` has room.
    pub fn working_set(&self, out: &mut Vec<(usize, ActiveBound)>) {
        out.clear();
        for t in 0..self.ws.w.len() {
            out.push((self.ws.w[t], active_bound(self.ws.side[t])));
        }
    }

    /// Copy the working set, its multipliers and Gram factor into `out`; no allocation.
    pub fn save_warm_state(&self, out: &mut WarmState) {
        out.gram.copy_from(&self.ws.gram);
        out.w.clear();
        out.w.extend_from_slice(&self.ws.w);
        out.side.clear();
        out.side.extend_from_slice(&self.ws.side);
        out.mu.clear();
        out.mu.extend_from_slice(&self.ws.mu);
        out.xk.copy_from_slice(&self.ws.xk);
        out.have_x = self.ws.have_x;
        // A factor that the next solve rebuilds anyway is not worth keeping.
        out.gen = if self.refactor_due || self.regram_due { u64::MAX } else { self.factor_gen };
        out.frozen.copy_from_slice(&self.frozen);
    }

    /// Put back a state saved from this solver. The data (P, A) must not have changed
    /// since; bounds may have. Members whose bound is no longer finite, or whose side
    /// no longer exists, are dropped as in [`QpSolver::update_bounds`].
    pub fn restore_warm_state(&mut self, st: &WarmState) {
        self.ws.clear_working_set();
        if st.gen != self.factor_gen {
            // Saved before P or A changed: rebuild the factor of the same members.
            for (t, &i) in st.w.iter().enumerate() {
                if self.bound(i, st.side[t]).is_finite() {
                    self.push_constraint(i, st.side[t], st.mu[t]);
                }
            }
            self.ws.xk.copy_from_slice(&st.xk);
            self.ws.have_x = st.have_x;
            // A factor built just now, for the current H⁻¹.
            self.regram_due = false;
            self.retype_working_set();
            return;
        }
        self.ws.gram.copy_from(&st.gram);
        self.ws.fwd_valid = 0;
        for (t, &i) in st.w.iter().enumerate() {
            self.ws.pos[i] = t;
        }
        self.ws.w.extend_from_slice(&st.w);
        self.ws.side.extend_from_slice(&st.side);
        self.ws.mu.extend_from_slice(&st.mu);
        self.ws.bhat.resize(st.w.len(), 0.0);
        self.ws.xk.copy_from_slice(&st.xk);
        self.ws.have_x = st.have_x;
        // Same factorisation: the frozen sets differ in uncoupled columns only
        // (or a refactorisation is due, which rebuilds the factor anyway), each a
        // rank-one change of the factor.
        self.regram_due = false;
        if !self.refactor_due {
            for j in 0..self.n {
                if st.frozen[j] != self.frozen[j] {
                    self.working_set_follows(j, self.frozen[j], self.p.coeff(j, j));
                }
            }
        }
        self.retype_working_set();
    }

    /// Forget the working set and the primal guess: the next solve starts cold.
    pub fn reset_warm_start(&mut self) {
        self.ws.clear_working_set();
        self.ws.have_x = false;
    }

    /// Start the next solve from this working set: rows are `0..m`, columns `m + j`.
    /// Members that are linearly dependent on earlier ones, and bounds of frozen
    /// columns, are skipped; members whose bound is infinite are refused.
    pub fn set_working_set(&mut self, set: &[(usize, ActiveBound)]) -> Result<(), Error> {
        let total = self.m + self.n;
        for &(i, b) in set {
            if i >= total {
                return Err(Error::InvalidWarmStart(alloc::format!("constraint {i} out of range 0..{total}")));
            }
            let side = self.side_of(i, b);
            if !self.bound(i, side).is_finite() {
                return Err(Error::InvalidWarmStart(alloc::format!("constraint {i} has no finite {b:?} bound")));
            }
        }
        self.ws.clear_working_set();
        for &(i, b) in set {
            if self.ws.pos[i] != NONE {
                continue;
            }
            let side = self.side_of(i, b);
            self.push_constraint(i, side, 0.0);
        }
        Ok(())
    }

    /// Start the next solve from a primal/dual guess: `x` becomes the first proximal
    /// centre, and the constraints with a nonzero dual (`y` for rows, `z` for bounds,
    /// OSQP signs) form the working set. Any of the three may be empty.
    pub fn set_primal_dual(&mut self, x: &[f64], y: &[f64], z: &[f64]) -> Result<(), Error> {
        let (n, m) = (self.n, self.m);
        for (what, v, len) in [("x", x, n), ("y", y, m), ("z", z, n)] {
            if !v.is_empty() && v.len() != len {
                return Err(Error::DimensionMismatch { what, expected: len, found: v.len() });
            }
            if let Some(index) = v.iter().position(|t| !t.is_finite()) {
                return Err(Error::NonFinite { what, index, value: v[index] });
            }
        }
        // Every member has a finite bound on its dual's side, or the guess is refused.
        let side_of_dual = |v: f64| if v > 0.0 { ActiveBound::Upper } else { ActiveBound::Lower };
        let duals = y.iter().enumerate().chain(z.iter().enumerate().map(|(j, v)| (m + j, v)));
        for (i, &v) in duals.clone() {
            let side = self.side_of(i, side_of_dual(v));
            if v != 0.0 && !self.bound(i, side).is_finite() {
                return Err(Error::InvalidWarmStart(alloc::format!("constraint {i} has a dual but no finite bound on that side")));
            }
        }
        self.ws.clear_working_set();
        for (i, &v) in duals {
            if v != 0.0 && self.ws.pos[i] == NONE {
                let side = self.side_of(i, side_of_dual(v));
                self.push_constraint(i, side, 0.0);
            }
        }
        if !x.is_empty() {
            for j in 0..n {
                self.ws.xk[j] = x[j] / self.scaling.d[j];
            }
            self.ws.have_x = true;
        }
        Ok(())
    }

    fn side_of(&self, i: usize, b: ActiveBound) -> Side2 {
        if self.lo[i] == self.hi[i] {
            return Side2::Equal;
        }
        match b {
            ActiveBound::Lower => Side2::Lower,
            ActiveBound::Upper => Side2::Upper,
            ActiveBound::Equality => Side2::Upper,
        }
    }

    /// Add constraint i to the working set's factor if independent; returns whether it
    /// was added. Used outside the iterations (warm starts, refactorisation).
    fn push_constraint(&mut self, i: usize, side: Side2, mu: f64) -> bool {
        if i >= self.m && self.frozen[i - self.m] {
            return false;
        }
        let gamma = self.gram_column(i);
        let k = self.ws.w.len();
        match self.ws.gram.append(&self.ws.g[..k], gamma, self.settings.eps_pivot) {
            Append::Added => {
                self.ws.push_member(i, side, mu, 0.0);
                true
            }
            Append::Dependent => false,
        }
    }

    // ----- data updates (same pattern; no symbolic work) -----

    /// Replace q.
    pub fn update_q(&mut self, q: &[f64]) -> Result<(), Error> {
        check_vec("q", q, self.n)?;
        self.orig.q.copy_from_slice(q);
        for j in 0..self.n {
            self.q[j] = q[j] * self.scaling.d[j] * self.scaling.c;
        }
        Ok(())
    }

    /// Replace any of the bounds. The working set is kept where its bounds still exist.
    pub fn update_bounds(
        &mut self,
        l: Option<&[f64]>,
        u: Option<&[f64]>,
        lb: Option<&[f64]>,
        ub: Option<&[f64]>,
    ) -> Result<(), Error> {
        self.orig.replace_bounds(l, u, lb, ub)?;
        if l.is_some() || u.is_some() {
            self.scale_row_bounds();
        }
        if lb.is_some() || ub.is_some() {
            self.scale_column_bounds();
            if !self.frozen_cols.is_empty() || self.hold_uncoupled {
                self.sync_frozen();
            }
        }
        self.retype_working_set();
        Ok(())
    }

    /// Re-type the working set against the current bounds: equal bounds become
    /// equalities, members whose bound vanished leave, wrong-signed multipliers reset.
    fn retype_working_set(&mut self) {
        let mut t = 0;
        while t < self.ws.w.len() {
            let i = self.ws.w[t];
            let eq = self.lo[i] == self.hi[i];
            let side = match (self.ws.side[t], eq) {
                (_, true) => Side2::Equal,
                (Side2::Equal, false) => {
                    if self.ws.mu[t] >= 0.0 {
                        Side2::Upper
                    } else {
                        Side2::Lower
                    }
                }
                (s, false) => s,
            };
            if !self.bound(i, side).is_finite() {
                self.ws.remove_at(t);
                continue;
            }
            self.ws.side[t] = side;
            // A multiplier of the wrong sign for its side is reset (zero is always
            // dual feasible).
            let mu = self.ws.mu[t];
            if (side == Side2::Upper && mu < 0.0) || (side == Side2::Lower && mu > 0.0) {
                self.ws.mu[t] = 0.0;
            }
            t += 1;
        }
    }

    /// Equilibrate afresh on the current data and refactorise; the working set is
    /// dropped (its multipliers belong to the old scale). For a caller whose data
    /// drifted far from what setup saw (for new A values alone,
    /// [`QpSolver::update_a_values_rescaling`] is cheaper). In branch and bound,
    /// whose presolve rewrites big-M coefficients every solve, a scale kept from
    /// the first sample left the experiment's node QPs stalling (one plan took
    /// 9.7 s instead of 12 ms). No allocation.
    pub fn rescale(&mut self) -> Result<(), Error> {
        self.p.gather_values(self.orig.p.val());
        self.a.gather_values(self.orig.a.val());
        self.q.copy_from_slice(&self.orig.q);
        self.scaling.recompute(&mut self.p, &mut self.a, &mut self.q, self.settings.scaling_iters);
        self.scale_bounds();
        self.reset_warm_start();
        self.force_prox = false;
        self.refactorize()
    }

    /// Replace the values of P (same sparsity pattern, CSC order of the original).
    /// Refactorises H and the working set's Gram factor; keeps the scaling.
    pub fn update_p_values(&mut self, values: &[f64]) -> Result<(), Error> {
        check_vec("P values", values, self.orig.p.val().len())?;
        // The old values stay in `p_prev` until the new ones are accepted.
        self.p_prev.copy_from_slice(self.orig.p.val());
        self.orig.p.val_mut().copy_from_slice(values);
        if let Err(e) = check_symmetric(&self.orig.p) {
            self.orig.p.val_mut().copy_from_slice(&self.p_prev);
            return Err(e);
        }
        // Definiteness is judged afresh: the old P may have needed the proximal term.
        let old_force = core::mem::replace(&mut self.force_prox, false);
        self.load_scaled_p();
        if let Err(e) = self.refactorize() {
            // Refused (e.g. not convex): put the previous data and factorisation back.
            self.orig.p.val_mut().copy_from_slice(&self.p_prev);
            self.force_prox = old_force;
            self.load_scaled_p();
            self.refactorize()?;
            return Err(e);
        }
        Ok(())
    }

    fn load_scaled_p(&mut self) {
        self.p.gather_values(self.orig.p.val());
        self.p.scale(&self.scaling.d, &self.scaling.d);
        self.p.scale_all(self.scaling.c);
    }

    /// Replace the values of A (same sparsity pattern, CSC order of the original).
    pub fn update_a_values(&mut self, values: &[f64]) -> Result<(), Error> {
        check_vec("A values", values, self.orig.a.val().len())?;
        self.orig.a.val_mut().copy_from_slice(values);
        self.a.gather_values(self.orig.a.val());
        self.a.scale(&self.scaling.e, &self.scaling.d);
        // H depends on P alone: only the Gram factor of the working set changes.
        self.factor_gen += 1;
        self.rebuild_gram();
        Ok(())
    }

    /// Replace the values of A (same sparsity pattern, CSC order of the original)
    /// and scale its rows afresh against the column scale that P keeps, which
    /// costs a fraction of [`QpSolver::rescale`] (H keeps its factorisation). When
    /// that leaves a column out of balance (largest scaled entry off 1 by more than
    /// [`BALANCE_SPREAD`]), everything is equilibrated afresh as `rescale` does. Drops
    /// the warm start either way: the rows' multipliers change units.
    pub fn update_a_values_rescaling(&mut self, values: &[f64]) -> Result<(), Error> {
        check_vec("A values", values, self.orig.a.val().len())?;
        self.orig.a.val_mut().copy_from_slice(values);
        self.a.gather_values(self.orig.a.val());
        self.a.scale_columns(&self.scaling.d);
        self.scaling.rescale_rows(&mut self.a);
        if !self.scaling.columns_balanced(&self.p, &self.a, BALANCE_SPREAD) {
            return self.rescale();
        }
        self.scale_row_bounds();
        self.reset_warm_start();
        self.factor_gen += 1;
        self.rebuild_gram();
        Ok(())
    }

    fn factorize_with_prox(&mut self) -> Result<(), Error> {
        self.force_prox = true;
        self.factorize()
    }

    fn refactorize(&mut self) -> Result<(), Error> {
        self.factorize()?;
        self.rebuild_gram();
        Ok(())
    }

    /// Refactor the working set's Gram matrix from scratch: after a data change
    /// (whose caller moves `factor_gen` on), or when an update spoilt the factor.
    /// The factors that warm states saved stay valid in the second case: a
    /// spoilt factor is never saved (see `save_warm_state`), and bumping the
    /// generation there had made every later restore of a branch-and-bound tree
    /// rebuild its factor member by member.
    fn rebuild_gram(&mut self) {
        self.regram_due = false;
        let ws = &mut self.ws;
        // Rows act on the free columns only: no more of them can be independent.
        ws.gram.set_rank(self.n - self.frozen_cols.len());
        ws.w_prev.clone_from(&ws.w);
        ws.side_prev.clone_from(&ws.side);
        ws.mu_prev.clone_from(&ws.mu);
        ws.clear_working_set();
        for t in 0..self.ws.w_prev.len() {
            let (i, side, mu) = (self.ws.w_prev[t], self.ws.side_prev[t], self.ws.mu_prev[t]);
            self.push_constraint(i, side, mu);
        }
    }

    // ----- the solve -----

    /// Solve with the wall clock (std) as time source.
    #[cfg(feature = "std")]
    pub fn solve(&mut self) -> &Solution {
        let clock = crate::clock::StdClock::default();
        self.solve_with_clock(&clock)
    }

    /// Solve; time limits are measured with `clock`.
    pub fn solve_with_clock(&mut self, clock: &dyn Clock) -> &Solution {
        let t0 = clock.now_s();
        let warm = !self.ws.w.is_empty() || self.ws.have_x;
        let (status, iters) = self.run(clock, t0);
        self.finish(status, iters);
        let mut iters = iters;
        if warm && self.settings.cold_retry && self.sol.status == Status::NumericalError {
            self.cold_attempt(clock, t0, false, &mut iters);
        }
        if self.settings.cold_retry && self.sol.status == Status::NumericalError {
            self.cold_attempt(clock, t0, true, &mut iters);
        }
        if self.settings.cold_retry && self.sol.status == Status::NumericalError {
            self.retry_with_fixed_columns_frozen(clock, t0, &mut iters);
        }
        if self.sol.status == Status::PrimalInfeasible {
            // The multipliers ran off along a Farkas ray, and x with them: no
            // start for the next problem.
            self.reset_warm_start();
        }
        if self.prox_boost != 1.0 {
            // The next solve starts from the configured ε again.
            self.prox_boost = 1.0;
            self.refactor_due = true;
        }
        self.sol.solve_time_s = clock.now_s() - t0;
        &self.sol
    }

    /// One more attempt from cold, with Bland's rule from its start or not; its
    /// iterations count on in `iters`, and its result replaces the solution.
    fn cold_attempt(&mut self, clock: &dyn Clock, t0: f64, bland: bool, iters: &mut usize) {
        self.reset_warm_start();
        self.ws.bland_from_start = bland;
        let (status, more) = self.run(clock, t0);
        self.ws.bland_from_start = false;
        *iters += more;
        self.finish(status, *iters);
    }

    /// The last retries of a failed solve: every fixed column held as a constant,
    /// so that its bound leaves the working set. Pinned fixed bounds can take
    /// multipliers of 3e9 on an infeasible problem, and the dual ray then stalls
    /// short of a certificate (seed 15210894455624882694 of
    /// `frozen_columns_match_a_cold_solve`, which the frozen solve proves
    /// infeasible). The caller's frozen set comes back afterwards (the next solve
    /// refactorises). Nothing to do without fixed columns outside the frozen set,
    /// or while P needs the proximal rounds.
    fn retry_with_fixed_columns_frozen(&mut self, clock: &dyn Clock, t0: f64, iters: &mut usize) {
        if self.eps > 0.0 || !(0..self.n).any(|j| self.column_fixed(j) && !self.frozen[j]) {
            return;
        }
        self.frozen_saved.copy_from_slice(&self.frozen);
        self.freeze_fixed_columns();
        // As unfrozen: plain first, then with Bland's rule (seed
        // 5544160205693197758 of the same property needs both).
        for bland in [false, true] {
            self.cold_attempt(clock, t0, bland, iters);
            if self.sol.status != Status::NumericalError {
                break;
            }
        }
        self.frozen.copy_from_slice(&self.frozen_saved);
        self.finish_frozen_change();
        self.refactor_due = true;
        self.reset_warm_start();
    }

    /// One attempt: the proximal rounds (one round when P is definite). Bland's
    /// rule switched on by an unclean round lasts for this attempt only.
    fn run(&mut self, clock: &dyn Clock, t0: f64) -> (Status, usize) {
        let bland_from_start = self.ws.bland_from_start;
        let out = self.run_rounds(clock, t0);
        self.ws.bland_from_start = bland_from_start;
        out
    }

    fn run_rounds(&mut self, clock: &dyn Clock, t0: f64) -> (Status, usize) {
        let n = self.n;
        let mut iters = 0usize;
        self.ws.ax_final = false;
        if !self.ws.have_x {
            self.ws.xk.iter_mut().for_each(|v| *v = 0.0);
        }
        if n == 0 {
            return (self.check_empty(), 0);
        }
        if self.refactor_due {
            if self.refactorize().is_err() {
                return (Status::NumericalError, 0);
            }
        } else if self.regram_due {
            self.rebuild_gram();
        }
        let prox = self.eps > 0.0;
        let rounds = if prox { self.settings.max_prox_iter } else { 1 };
        let mut prev_step = f64::INFINITY;
        // Rounds in a row that left the working set as it was.
        let mut stalled = 0usize;
        self.ws.have_prox_step = false;
        self.ws.prox_jumps = 0;
        self.pin_fixed_columns();
        for round in 0..rounds {
            // f = q̄ − ε x_k; w0 = H⁻¹ f; b̂ for the working set.
            for j in 0..n {
                self.ws.f[j] = self.q[j] - self.eps * self.ws.xk[j];
            }
            // A frozen column's coupling moves into the free columns' linear term.
            for &j in &self.frozen_cols {
                let v = self.lo[self.m + j];
                for (i, pij) in self.p.row(j) {
                    if !self.frozen[i] {
                        self.ws.f[i] += pij * v;
                    }
                }
            }
            self.hinv.apply(&self.ws.f, &mut self.ws.w0);
            // x = −w0 − H⁻¹C_Wᵀμ, and H⁻¹ is zero on the frozen columns.
            for &j in &self.frozen_cols {
                self.ws.w0[j] = -self.lo[self.m + j];
            }
            if self.eps == 0.0 && self.cutoff_scaled.is_finite() {
                self.ws.dual_at_zero = self.unconstrained_objective();
            }
            for t in 0..self.ws.w.len() {
                let i = self.ws.w[t];
                self.ws.bhat[t] = self.bound(i, self.ws.side[t]) + self.c_dot(i, &self.ws.w0);
            }
            self.ws.rounds = round + 1;
            let changes_before = self.ws.changes;
            let set_aside = match self.inner(clock, t0, &mut iters) {
                Inner::Converged { set_aside } => set_aside,
                Inner::Infeasible => return (Status::PrimalInfeasible, iters),
                Inner::Limit(s) => return (s, iters),
            };
            self.ws.have_x = true;
            if !prox {
                // The scan that found nothing violated multiplied this very x̄.
                self.ws.ax_final = true;
                // A row that sat out as redundant but is still clearly violated had
                // bounds that contradict by less than FARKAS_GAP: maybe rounding,
                // maybe a problem infeasible by that little (seed
                // 11009514863371195742 of `warm_start_after_bound_update`: 3.4e-6
                // over a scale of 6.4, within ACCEPT_TOL, and CPLEX finds it
                // infeasible). Not optimal. Just past the tolerance (1.3 times, seed
                // 5903630965961691631 of `warm_start_after_q_update`) is rounding.
                if set_aside > SET_ASIDE_LIMIT {
                    return (Status::NumericalError, iters);
                }
                return (Status::Optimal, iters);
            }
            // A settled working set: solve the original problem on it exactly.
            let clean = set_aside <= 1.0;
            if self.settings.polish && clean && round > 0 && self.ws.changes == changes_before {
                match self.solve_on_working_set() {
                    Face::Optimal => {
                        self.ws.xk.copy_from_slice(&self.ws.x);
                        return (Status::Optimal, iters);
                    }
                    Face::Failed => {}
                }
            }
            // Dual residual of the original problem: ε (x̄ − x̄_k), mapped back to the
            // unscaled data (÷ c·D_j) and judged against the unscaled q.
            let mut step = 0.0f64;
            let mut resid = 0.0f64;
            for j in 0..n {
                let d = (self.ws.x[j] - self.ws.xk[j]).abs();
                step = step.max(d);
                resid = resid.max(self.eps * d / (self.scaling.c * self.scaling.d[j]));
            }
            let settled = resid <= self.dual_tolerance();
            if !clean && settled {
                // Converged but for a row set aside in a degenerate exchange that
                // the point still violates: H = P + εI is too ill-conditioned to
                // tell that row from a combination of the working set. A larger ε
                // conditions it better (at the price of slower rounds); past the
                // largest, the rounds would repeat themselves.
                if self.prox_boost >= MAX_PROX_BOOST {
                    return (Status::NumericalError, iters);
                }
                self.prox_boost *= PROX_BOOST_STEP;
                if self.refactorize().is_err() {
                    return (Status::NumericalError, iters);
                }
            }
            if clean && settled {
                // Converged to tolerance: polish with the exact solve on the working set
                // when it confirms KKT (it leaves x and μ alone otherwise).
                if self.settings.polish {
                    let _ = self.solve_on_working_set();
                }
                self.ws.xk.copy_from_slice(&self.ws.x);
                return (Status::Optimal, iters);
            }
            if !clean {
                // The cycling guard in `inner` sat out a row the optimum needs. The
                // rounds that follow would sit out the same rows again: on QFORPLAN
                // the same few bounds, violated by 1e12 tolerances and more at the
                // end of every round, until the iteration limit. Bland's rule from the
                // start of each round solves it in 9 277 iterations; the other
                // problems of the two test sets keep their results and iteration
                // counts.
                self.ws.bland_from_start = true;
            }
            if round >= 3 && step >= 0.999 * prev_step && self.is_unbounded_direction() {
                return (Status::DualInfeasible, iters);
            }
            prev_step = step;
            stalled = if self.ws.changes == changes_before { stalled + 1 } else { 0 };
            if self.extrapolate_centre(stalled) {
                stalled = 0;
                continue;
            }
            self.ws.xk.copy_from_slice(&self.ws.x);
        }
        (Status::MaxIterations, iters)
    }

    /// Move the next round's centre ahead when the rounds crawl: on a settled
    /// working set (`stalled` rounds without a change) a direction of tiny
    /// curvature makes each round step like the last, shrunk by a factor ρ just
    /// below 1 (or not at all where the face is flat). The rounds would need
    /// about 1/(1 − ρ) of them: 5 000 were not enough for seed
    /// 15628946383748619629 of `planted_semidefinite` (ρ = 1 − 1.3e-4; 22 rounds
    /// now) nor for the LP of seed 491629428493475716 (ρ = 1; it reaches its
    /// blocking row now, and fails after that, see its known-failure test). The
    /// centre goes to where the steps sum up to, ρ/(1 − ρ) steps further, but no
    /// further than the first constraint outside the working set; not at all
    /// when that is more than `PROX_EXTRAPOLATION_MAX` steps (a ray, or nearly:
    /// the test for unboundedness decides, seed 12587186827675712866 of
    /// `unbounded_detected`), and at most `PROX_JUMPS_PER_SOLVE` times. Any
    /// centre is sound: the rounds converge from there. Whether the centre moved
    /// (x_k is set then).
    fn extrapolate_centre(&mut self, stalled: usize) -> bool {
        let n = self.n;
        for j in 0..n {
            self.ws.prox_step[j] = self.ws.x[j] - self.ws.xk[j];
        }
        let mut moved = false;
        if stalled >= PROX_STALL_ROUNDS && self.ws.have_prox_step && self.ws.prox_jumps < PROX_JUMPS_PER_SOLVE {
            let (d, e) = (&self.ws.prox_step, &self.ws.prox_step_prev);
            let (dd, ee, de) = (dot(d, d), dot(e, e), dot(d, e));
            let rho = libm::sqrt(dd / ee);
            if de > 0.0 && de * de > 0.999 * 0.999 * dd * ee && rho > 0.5 {
                // Steps that do not shrink go as far as a constraint allows.
                let ahead = if rho < 1.0 { rho / (1.0 - rho) } else { f64::INFINITY };
                self.ws.cg_x.copy_from_slice(&self.ws.x);
                self.ws.cg_d.copy_from_slice(&self.ws.prox_step);
                let t = ahead.min(self.ratio_test());
                if t > 1.0 && t <= PROX_EXTRAPOLATION_MAX {
                    for j in 0..n {
                        self.ws.xk[j] = self.ws.x[j] + t * self.ws.prox_step[j];
                    }
                    moved = true;
                    self.ws.prox_jumps += 1;
                }
            }
        }
        self.ws.have_prox_step = !moved;
        core::mem::swap(&mut self.ws.prox_step, &mut self.ws.prox_step_prev);
        moved
    }

    /// Put every fixed column's bound (lb = ub) into the working set before the
    /// iterations start. Its multiplier is free, so the dual point stays feasible,
    /// and the optimum has it active anyway: found one by one, each would cost an
    /// iteration (on the MIQP closed loops 35–62 % of all adds were such bounds,
    /// of the binaries that branching and propagation fix).
    fn pin_fixed_columns(&mut self) {
        let m = self.m;
        for j in 0..self.n {
            let i = m + j;
            if self.column_fixed(j) && self.ws.pos[i] == NONE {
                self.push_constraint(i, Side2::Equal, 0.0);
            }
        }
    }

    /// No columns: feasible iff every row's bounds admit 0.
    fn check_empty(&mut self) -> Status {
        let feasible = (0..self.m).all(|i| self.lo[i] <= 0.0 && self.hi[i] >= 0.0);
        if feasible { Status::Optimal } else { Status::PrimalInfeasible }
    }

    /// The inner dual active-set iterations for the current f (DAQP's loop).
    fn inner(&mut self, clock: &dyn Clock, t0: f64, iters: &mut usize) -> Inner {
        let (n, m) = (self.n, self.m);
        let st = self.settings;
        // Rows found redundant stay out for the rest of this call: letting them back
        // in after every change can cycle. `finish` checks the residuals anyway.
        let mut skipped = false;
        // Past this many iterations in one call we assume degenerate cycling and switch
        // to Bland's rule: lowest index first when adding and when breaking ties.
        let bland_after = if self.ws.bland_from_start { *iters } else { *iters + 4 * (m + n) + 100 };
        let mut last_added = NONE;
        self.ws.add_count.iter_mut().for_each(|c| *c = 0);
        // A call that ended early (cutoff, infeasible, limit) can leave flags behind.
        self.ws.skip.iter_mut().for_each(|v| *v = false);
        // b̂ was just recomputed for every member.
        self.ws.fwd_valid = 0;
        loop {
            let bland = *iters >= bland_after;
            *iters += 1;
            if *iters > st.max_iter {
                return Inner::Limit(Status::MaxIterations);
            }
            if st.time_limit.is_finite() && clock.now_s() - t0 > st.time_limit {
                return Inner::Limit(Status::TimeLimit);
            }
            let k = self.ws.w.len();
            // μ* = −G⁻¹ b̂.
            for t in 0..k {
                self.ws.mu_star[t] = -self.ws.bhat[t];
            }
            self.ws.gram.solve_keeping_forward(&mut self.ws.mu_star[..k], &mut self.ws.fwd, self.ws.fwd_valid);
            self.ws.fwd_valid = k;
            if self.ws.mu_star[..k].iter().any(|v| !v.is_finite()) {
                return Inner::Limit(Status::NumericalError);
            }
            // Blocking: the first multiplier to reach zero on the way from μ to μ*.
            let mut tmin = f64::INFINITY;
            let mut block = NONE;
            for t in 0..k {
                let ms = self.ws.mu_star[t];
                let wrong = match self.ws.side[t] {
                    Side2::Upper => ms < -st.eps_dual,
                    Side2::Lower => ms > st.eps_dual,
                    Side2::Equal => false,
                };
                if wrong {
                    let mu = self.ws.mu[t];
                    let ratio = mu / (mu - ms);
                    let tie = bland && block != NONE && ratio <= tmin + 1e-14 && self.ws.w[t] < self.ws.w[block];
                    if ratio < tmin || tie {
                        tmin = tmin.min(ratio);
                        block = t;
                    }
                }
            }
            if block != NONE {
                let tmin = tmin.clamp(0.0, 1.0);
                for t in 0..k {
                    self.ws.mu[t] += tmin * (self.ws.mu_star[t] - self.ws.mu[t]);
                }
                let id = self.ws.w[block];
                self.ws.remove_at(block);
                if id == last_added && tmin <= 1e-12 {
                    // The constraint just added blocks at once: numerically dependent
                    // (in exact arithmetic its multiplier has the right sign). Re-adding
                    // it would cycle.
                    self.ws.skip[id] = true;
                    skipped = true;
                }
                continue;
            }
            // The dual objective at the full step μ* = −G⁻¹b̂: q(0) − ½ μ*ᵀb̂ (q is
            // concave quadratic in μ with gradient −b̂ and Hessian −G at 0).
            let dual_estimate = self.ws.dual_at_zero - 0.5 * dot(&self.ws.mu_star[..k], &self.ws.bhat[..k]);
            self.ws.mu[..k].copy_from_slice(&self.ws.mu_star[..k]);
            self.primal_from_mu();
            // Iterative refinement while x misses the working set: the residual
            // r = b_W − C_W x gives δμ = −G⁻¹r. With H = P + εI, H⁻¹ is large and
            // errors in μ are amplified in x; unrefined, dependent rows look violated.
            let mut last = f64::INFINITY;
            // Largest |μ_t r_t| at the final x (unknown after a last update).
            let mut heavy = f64::INFINITY;
            for _ in 0..3 {
                // `member_residuals`, written out: on this hot path the call cost
                // 0.3–0.6 % of the closed loops' instructions (callgrind).
                let mut rmax = 0.0f64;
                heavy = 0.0;
                for t in 0..k {
                    let i = self.ws.w[t];
                    let b = self.bound(i, self.ws.side[t]);
                    let r = b - self.c_dot(i, &self.ws.x);
                    self.ws.mu_star[t] = r;
                    rmax = rmax.max(r.abs() / self.ptol(i, b));
                    heavy = heavy.max((r * self.ws.mu[t]).abs());
                }
                // Done when every residual is a tenth of its primal tolerance, or
                // when a round no longer halves it: round-off sets the floor then.
                // On Example 1's node QPs one round reached about 1e-2 of the
                // tolerance and a second one stalled there; asking for 1e-3 paid
                // for that second round at nearly every step (13 % of the
                // instructions of the closed loop, with the same plans and the same
                // QP test-set results).
                if rmax <= 1e-1 || rmax > 0.5 * last {
                    break;
                }
                last = rmax;
                heavy = f64::INFINITY;
                self.ws.gram.solve(&mut self.ws.mu_star[..k]);
                self.correct_mu_and_x();
            }
            // x minimises the Lagrangian at a dual-feasible μ with C_W x = b_W, so
            // f(x) is a lower bound on the optimum: stop once it reaches the cutoff.
            // The estimate skips the product with P where the cutoff is surely not
            // reached (on Example 1's closed loop it was within 1.1e-8 of f(x)
            // relative to 1 + |f| at every one of the 10 795 steps); f(x) decides.
            let margin = 1e-7 * (1.0 + self.cutoff_scaled.abs());
            if self.eps == 0.0 && self.cutoff_scaled.is_finite() && dual_estimate >= self.cutoff_scaled - margin {
                let f = self.scaled_objective();
                if f >= self.cutoff_scaled {
                    self.ws.cutoff_objective = f;
                    return Inner::Limit(Status::Cutoff);
                }
            }
            // Most violated constraint (equalities first).
            self.a.matvec(&self.ws.x, &mut self.ws.ax);
            let mut best = NONE;
            let mut best_side = Side2::Upper;
            let mut best_viol = 0.0;
            let mut best_eq = false;
            for i in 0..m + n {
                if self.ws.pos[i] != NONE || self.ws.skip[i] {
                    continue;
                }
                let r = if i < m { self.ws.ax[i] } else { self.ws.x[i - m] };
                let (lo, hi) = (self.lo[i], self.hi[i]);
                let eq = lo == hi;
                let (viol, side) = if r > hi {
                    (r - hi, if eq { Side2::Equal } else { Side2::Upper })
                } else if r < lo {
                    (lo - r, if eq { Side2::Equal } else { Side2::Lower })
                } else {
                    continue;
                };
                let b = if side == Side2::Lower { lo } else { hi };
                if viol <= self.ptol(i, b) {
                    continue;
                }
                if (eq && !best_eq) || ((eq == best_eq) && viol > best_viol) {
                    best = i;
                    best_side = side;
                    best_viol = viol;
                    best_eq = eq;
                }
                if bland {
                    // Lowest index violated constraint.
                    best = i;
                    best_side = side;
                    break;
                }
            }
            if best == NONE {
                if heavy > REFINE_TARGET && self.refine_heavy_members() {
                    self.a.matvec(&self.ws.x, &mut self.ws.ax);
                }
                let mut set_aside = 0.0f64;
                if skipped {
                    for i in 0..m + n {
                        if self.ws.skip[i] {
                            let r = if i < m { self.ws.ax[i] } else { self.ws.x[i - m] };
                            set_aside = set_aside.max(self.violation_over_tolerance(i, r));
                        }
                    }
                    self.ws.skip.iter_mut().for_each(|v| *v = false);
                }
                return Inner::Converged { set_aside };
            }
            // A constraint added again and again in one call is part of a degenerate
            // exchange cycle (two rows dependent modulo the working set): sit it out.
            self.ws.add_count[best] = self.ws.add_count[best].saturating_add(1);
            if self.ws.add_count[best] > MAX_ADDS_PER_CALL {
                self.ws.skip[best] = true;
                skipped = true;
                continue;
            }
            match self.add_violated(best, best_side, bland) {
                Added::Yes => last_added = best,
                Added::Infeasible => return Inner::Infeasible,
                Added::Redundant => {
                    // Not selectable again until the working set changes.
                    self.ws.skip[best] = true;
                    skipped = true;
                }
            }
        }
    }

    /// At convergence, refine μ where a member's multiplier times its residual
    /// could move the objective: the loop accepts a residual of a tenth of the
    /// primal tolerance, which nearly dependent members with multipliers of 1e4
    /// turn into an objective 4.4e-8 off (seed 531331921109464748 of
    /// `warm_start_after_q_update`). A round counts only if it shrinks both that
    /// product and the residuals, and is undone otherwise (an ill-conditioned
    /// Gram can make them worse). Whether x moved. Measured: QPCBOEI2 ends with
    /// complementarity 3.6e-10 instead of 0.12.
    fn refine_heavy_members(&mut self) -> bool {
        let k = self.ws.w.len();
        let (mut worst, mut rmax) = self.member_residuals();
        if worst <= REFINE_TARGET {
            return false;
        }
        let target = REFINE_TARGET * (1.0 + self.scaled_objective().abs());
        let mut moved = false;
        for _ in 0..3 {
            if worst <= target {
                break;
            }
            self.ws.refine_mu[..k].copy_from_slice(&self.ws.mu[..k]);
            self.ws.refine_x.copy_from_slice(&self.ws.x);
            self.ws.gram.solve(&mut self.ws.mu_star[..k]);
            self.correct_mu_and_x();
            let (w, r) = self.member_residuals();
            if w > 0.5 * worst || r > rmax {
                self.ws.mu[..k].copy_from_slice(&self.ws.refine_mu[..k]);
                self.ws.x.copy_from_slice(&self.ws.refine_x);
                break;
            }
            (worst, rmax, moved) = (w, r, true);
        }
        moved
    }

    /// μ −= δ (δ in `mu_star`), which moves x by H⁻¹C_Wᵀδ. Added to x rather than
    /// x rebuilt from μ: with multipliers of 1e5, −H⁻¹(f + C_Wᵀμ) has a round-off
    /// floor of 1e-11, the very residual a correction is to remove. Measured, with
    /// both refinements using it: Maros–Mészáros went from 67 to 72 of 73 solved
    /// (QBRANDY, QCAPRI, QETAMACR, QFFFFF80 and QSCORPIO, which had stalled on
    /// nearly dependent working sets), and Example 1's closed loop takes 1.2 % fewer
    /// instructions.
    fn correct_mu_and_x(&mut self) {
        self.ws.s.iter_mut().for_each(|v| *v = 0.0);
        for t in 0..self.ws.w.len() {
            self.ws.mu[t] -= self.ws.mu_star[t];
            Self::c_axpy(&self.a, self.m, self.ws.w[t], self.ws.mu_star[t], &mut self.ws.s);
        }
        self.hinv.apply(&self.ws.s, &mut self.ws.tmp_n);
        for j in 0..self.n {
            self.ws.x[j] += self.ws.tmp_n[j];
        }
    }

    /// The working set's residuals r = b_W − C_W x, left in `mu_star`: the largest
    /// |μ_t r_t|, and the largest |r_t| over its primal tolerance.
    fn member_residuals(&mut self) -> (f64, f64) {
        let (mut worst, mut rmax) = (0.0f64, 0.0f64);
        for t in 0..self.ws.w.len() {
            let i = self.ws.w[t];
            let b = self.bound(i, self.ws.side[t]);
            let r = b - self.c_dot(i, &self.ws.x);
            self.ws.mu_star[t] = r;
            worst = worst.max((r * self.ws.mu[t]).abs());
            rmax = rmax.max(r.abs() / self.ptol(i, b));
        }
        (worst, rmax)
    }

    /// The dual objective at μ = 0 (P definite): f at the unconstrained
    /// minimiser x = −w0, the frozen columns at their values. On the free
    /// columns P x = −f there, so f(x) = ½ x_fᵀ f_f plus the frozen columns' own
    /// terms, without a product with P (which cost 1.9 % of the instructions of
    /// Example 1's closed loop, once per node QP).
    fn unconstrained_objective(&self) -> f64 {
        let m = self.m;
        let mut v = 0.0;
        for j in 0..self.n {
            if !self.frozen[j] {
                v -= 0.5 * self.ws.w0[j] * self.ws.f[j];
            }
        }
        for &j in &self.frozen_cols {
            let xj = self.lo[m + j];
            let mut pz = 0.0;
            for (i, pji) in self.p.row(j) {
                if self.frozen[i] {
                    pz += pji * self.lo[m + i];
                }
            }
            v += xj * (0.5 * pz + self.q[j]);
        }
        v
    }

    /// ½x̄ᵀP̄x̄ + q̄ᵀx̄ at the current iterate (scaled units; c·(f(x) − c0)).
    fn scaled_objective(&mut self) -> f64 {
        objective_at(&self.p, &self.q, &self.ws.x, &mut self.ws.tmp_n)
    }

    /// x = −H⁻¹ (f + C_Wᵀ μ).
    fn primal_from_mu(&mut self) {
        let m = self.m;
        self.ws.s.copy_from_slice(&self.ws.f);
        for t in 0..self.ws.w.len() {
            Self::c_axpy(&self.a, m, self.ws.w[t], self.ws.mu[t], &mut self.ws.s);
        }
        self.hinv.apply(&self.ws.s, &mut self.ws.x);
        self.ws.x.iter_mut().for_each(|v| *v = -*v);
        for &j in &self.frozen_cols {
            self.ws.x[j] = self.lo[self.m + j];
        }
    }

    /// Add the violated constraint `j`; when it depends on the working set, first take
    /// the dual step along the ray until a multiplier blocks and drop that member.
    /// Infeasible if nothing blocks and the bounds contradict; Redundant if `j` is a
    /// combination of the working set with consistent bounds (rounding made it look
    /// violated).
    fn add_violated(&mut self, j: usize, side: Side2, bland: bool) -> Added {
        let n = self.n;
        let st = self.settings;
        let gamma = self.gram_column(j);
        let bhat_j = self.bound(j, side) + self.c_dot(j, &self.ws.w0);
        // Direction of the new multiplier: + at an upper bound, − at a lower one.
        let r = self.c_dot(j, &self.ws.x);
        let sgn = match side {
            Side2::Upper => 1.0,
            Side2::Lower => -1.0,
            Side2::Equal => {
                if r > self.hi[j] {
                    1.0
                } else {
                    -1.0
                }
            }
        };
        let mut mu_j = 0.0;
        loop {
            let k = self.ws.w.len();
            match self.ws.gram.append(&self.ws.g[..k], gamma, st.eps_pivot) {
                Append::Added => {
                    self.ws.push_member(j, side, mu_j, bhat_j);
                    return Added::Yes;
                }
                Append::Dependent => {
                    self.ws.gram.dependency(&mut self.ws.alpha[..k]);
                    // Along the ray μ_W −= τ·sgn·α, μ_j += τ·sgn.
                    let mut tmin = f64::INFINITY;
                    let mut block = NONE;
                    for t in 0..k {
                        let da = -sgn * self.ws.alpha[t];
                        let mu = self.ws.mu[t];
                        let hit = match self.ws.side[t] {
                            Side2::Upper => da < -1e-14,
                            Side2::Lower => da > 1e-14,
                            Side2::Equal => false,
                        };
                        if hit {
                            let tau = (-mu / da).max(0.0);
                            let tie = bland && block != NONE && tau <= tmin + 1e-14 && self.ws.w[t] < self.ws.w[block];
                            if tau < tmin || tie {
                                tmin = tmin.min(tau);
                                block = t;
                            }
                        }
                    }
                    if block == NONE {
                        // Farkas: with c_j = Σ α_t c_Wt the bounds contradict iff
                        // sgn·(Σ α_t b_t − b_j) > 0.
                        // (The bounds are those left for the free columns.)
                        let mut comb = 0.0;
                        let bj = self.free_bound(j, side);
                        let mut scale = bj.abs();
                        for t in 0..k {
                            let b = self.free_bound(self.ws.w[t], self.ws.side[t]);
                            comb += self.ws.alpha[t] * b;
                            scale = scale.max((self.ws.alpha[t] * b).abs());
                        }
                        // A certificate needs a real gap, not rounding (measured: with the
                        // primal tolerance here, feasible problems were called infeasible).
                        let contradict = sgn * (comb - bj) > FARKAS_GAP * scale.max(1.0);
                        // A contradiction is a certificate when c_j is a combination;
                        // with a full working set (k = the free columns) it always is.
                        if k >= n - self.frozen_cols.len() || self.is_combination(j, k) {
                            // Below the gap, a contradiction may still be real: the
                            // ray, checked on the original data, decides.
                            let real = contradict || (sgn * (comb - bj) > 0.0 && self.ray_is_certificate(j, sgn, k));
                            return if real { Added::Infeasible } else { Added::Redundant };
                        }
                        // A tiny but genuine pivot: the row is needed, add it with that
                        // pivot (the add-count guard in `inner` stops any cycling).
                        if !self.ws.gram.append_forced(gamma) {
                            return Added::Redundant;
                        }
                        self.ws.push_member(j, side, mu_j, bhat_j);
                        return Added::Yes;
                    }
                    for t in 0..k {
                        self.ws.mu[t] -= tmin * sgn * self.ws.alpha[t];
                    }
                    mu_j += tmin * sgn;
                    self.ws.remove_at(block);
                    // g loses the entry of the removed member.
                    for t in block..k - 1 {
                        self.ws.g[t] = self.ws.g[t + 1];
                    }
                }
            }
        }
    }

    /// Whether the dependency ray of `j` (μ_j = sgn, μ_W = −sgn·α, as left in
    /// `alpha` for the first `k` members) is a Farkas certificate of the original
    /// problem. Rare (a dependent row whose bounds contradict by less than
    /// [`FARKAS_GAP`]), so it may take O(nnz(A)); the solution's y and z serve as
    /// scratch, as `finish` rewrites them.
    fn ray_is_certificate(&mut self, j: usize, sgn: f64, k: usize) -> bool {
        let m = self.m;
        let sc = &self.scaling;
        let (y, z) = (&mut self.sol.y, &mut self.sol.z);
        y.iter_mut().for_each(|v| *v = 0.0);
        z.iter_mut().for_each(|v| *v = 0.0);
        let mut put = |i: usize, mu: f64| {
            if i < m {
                y[i] += sc.original_multiplier(i, mu);
            } else {
                z[i - m] += sc.original_multiplier(i, mu);
            }
        };
        put(j, sgn);
        for t in 0..k {
            put(self.ws.w[t], -sgn * self.ws.alpha[t]);
        }
        farkas_certificate(&self.orig, &self.sol.y, &self.sol.z, &mut self.ws.tmp_n, &mut self.ws.farkas)
    }

    /// Projection for the CG below: g = H⁻¹(r − C_Wᵀv) with C_W g = 0, i.e.
    /// v = G⁻¹ C_W H⁻¹ r. Leaves v in `cg_v`.
    fn project(&mut self) {
        let m = self.m;
        self.hinv.apply(&self.ws.cg_r, &mut self.ws.tmp_n);
        let k = self.ws.w.len();
        for t in 0..k {
            self.ws.cg_v[t] = self.c_dot(self.ws.w[t], &self.ws.tmp_n);
        }
        self.ws.gram.solve(&mut self.ws.cg_v[..k]);
        self.ws.tmp_n.copy_from_slice(&self.ws.cg_r);
        for t in 0..k {
            Self::c_axpy(&self.a, m, self.ws.w[t], -self.ws.cg_v[t], &mut self.ws.tmp_n);
        }
        self.hinv.apply(&self.ws.tmp_n, &mut self.ws.cg_g);
    }

    /// Solve `min ½xᵀP̄x + q̄ᵀx  s.t.  C_W x = b_W` exactly (no proximal term) from the
    /// current iterate by projected preconditioned CG (preconditioner H = P̄ + εI, whose
    /// inverse and Gram factor are at hand), then accept it if it satisfies the KKT
    /// conditions of the whole problem. On success `x` and `μ` are replaced.
    /// Longest step t ≥ 0 along `cg_d` from `cg_x` that keeps every constraint outside
    /// the working set feasible (`+inf` if none blocks). Uses `tmp_m` for A·x, `ax` for A·d.
    fn ratio_test(&mut self) -> f64 {
        let (n, m) = (self.n, self.m);
        self.a.matvec(&self.ws.cg_x, &mut self.ws.tmp_m);
        self.a.matvec(&self.ws.cg_d, &mut self.ws.ax);
        // Judge c·d relative to ‖d‖: d may be tiny near convergence.
        let dnorm = self.ws.cg_d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tiny = 1e-10 * dnorm;
        let mut tmax = f64::INFINITY;
        for i in 0..m + n {
            if self.ws.pos[i] != NONE {
                continue;
            }
            let (r, cd) = if i < m { (self.ws.tmp_m[i], self.ws.ax[i]) } else { (self.ws.cg_x[i - m], self.ws.cg_d[i - m]) };
            let t = if cd > tiny && self.hi[i].is_finite() {
                (self.hi[i] - r) / cd
            } else if cd < -tiny && self.lo[i].is_finite() {
                (self.lo[i] - r) / cd
            } else {
                continue;
            };
            tmax = tmax.min(t.max(0.0));
        }
        tmax
    }

    fn solve_on_working_set(&mut self) -> Face {
        let (n, m) = (self.n, self.m);
        self.ws.cg_x.copy_from_slice(&self.ws.x);
        // r = P̄x + q̄.
        for i in 0..n {
            self.ws.cg_r[i] = self.p.row_dot(i, &self.ws.cg_x) + self.q[i];
        }
        self.project();
        let mut rg: f64 = dot(&self.ws.cg_r, &self.ws.cg_g);
        for i in 0..n {
            self.ws.cg_d[i] = -self.ws.cg_g[i];
        }
        let xscale = 1.0 + self.ws.cg_x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let qscale = 1.0 + self.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for _ in 0..n + 10 {
            let gnorm = self.ws.cg_g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            // Below this the direction is rounding noise (not even orthogonal to the
            // working set any more); a long step along it would leave the face.
            if gnorm <= 1e-9 * xscale || rg <= 0.0 {
                break;
            }
            for i in 0..n {
                self.ws.cg_pd[i] = self.p.row_dot(i, &self.ws.cg_d);
            }
            let dpd = dot(&self.ws.cg_d, &self.ws.cg_pd);
            let dd = dot(&self.ws.cg_d, &self.ws.cg_d);
            let flat = !(dpd > 1e-14 * dd);
            let dnorm = self.ws.cg_d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if flat && rg <= 1e-9 * qscale * dnorm {
                // No curvature and no real descent: an optimal face of an LP-like part.
                break;
            }
            let alpha = if flat { f64::INFINITY } else { rg / dpd };
            let tmax = self.ratio_test();
            if alpha > tmax || flat {
                // Blocked: this working set is not the optimal one. Moving the centre to
                // the blocking point was measured to be slower than letting the proximal
                // rounds find the whole change (one constraint per round on CVXQP1_M).
                // Flat: judged against ‖d‖², which the 1/ε preconditioner inflates, so
                // no proof of unboundedness (the rounds' exact certificate decides that).
                return Face::Failed;
            }
            for i in 0..n {
                self.ws.cg_x[i] += alpha * self.ws.cg_d[i];
                self.ws.cg_r[i] += alpha * self.ws.cg_pd[i];
            }
            self.project();
            let rg_new = dot(&self.ws.cg_r, &self.ws.cg_g);
            let beta = rg_new / rg;
            rg = rg_new;
            for i in 0..n {
                self.ws.cg_d[i] = -self.ws.cg_g[i] + beta * self.ws.cg_d[i];
            }
        }
        // Multipliers μ = −v, from the final projection of r.
        self.project();
        let k = self.ws.w.len();
        let mut mumax = 0.0f64;
        for t in 0..k {
            mumax = mumax.max(self.ws.cg_v[t].abs());
        }
        let dtol = 1e-9 * (1.0 + mumax);
        for t in 0..k {
            let mu = -self.ws.cg_v[t];
            let bad = match self.ws.side[t] {
                Side2::Upper => mu < -dtol,
                Side2::Lower => mu > dtol,
                Side2::Equal => false,
            };
            if bad || !mu.is_finite() {
                return Face::Failed;
            }
        }
        // Stationarity: r + C_Wᵀμ = 0.
        self.ws.tmp_n.copy_from_slice(&self.ws.cg_r);
        for t in 0..k {
            Self::c_axpy(&self.a, m, self.ws.w[t], -self.ws.cg_v[t], &mut self.ws.tmp_n);
        }
        let rscale = 1.0 + self.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if self.ws.tmp_n.iter().fold(0.0f64, |a, v| a.max(v.abs())) > 1e-11 * rscale {
            return Face::Failed;
        }
        // The same residual on the original data, held to the rounds' own test
        // (`eps_dual`, relative to the original q): where the scaling made a
        // column small, 1e-11 here was 1.5e-8 there (seed 1058371791971322714 of
        // `planted_semidefinite`), and the point was called optimal.
        let (c, d, tol) = (self.scaling.c, &self.scaling.d, self.dual_tolerance());
        if (0..n).any(|j| !((self.ws.tmp_n[j] / (c * d[j])).abs() <= tol)) {
            return Face::Failed;
        }
        // Primal feasibility of every constraint.
        self.a.matvec(&self.ws.cg_x, &mut self.ws.tmp_m);
        for i in 0..m + n {
            let r = if i < m { self.ws.tmp_m[i] } else { self.ws.cg_x[i - m] };
            if self.violates(i, r) {
                return Face::Failed;
            }
        }
        self.ws.x.copy_from_slice(&self.ws.cg_x);
        for t in 0..k {
            self.ws.mu[t] = -self.ws.cg_v[t];
        }
        Face::Optimal
    }

    /// After a `Dependent` append: is c_j = Σ α_t c_Wt to rounding (‖·‖∞ ≤ 1e-9·‖c_j‖∞),
    /// on the free columns?
    fn is_combination(&mut self, j: usize, k: usize) -> bool {
        let m = self.m;
        self.ws.tmp_n.iter_mut().for_each(|v| *v = 0.0);
        Self::c_axpy(&self.a, m, j, 1.0, &mut self.ws.tmp_n);
        for &c in &self.frozen_cols {
            self.ws.tmp_n[c] = 0.0;
        }
        let cj = self.ws.tmp_n.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for t in 0..k {
            Self::c_axpy(&self.a, m, self.ws.w[t], -self.ws.alpha[t], &mut self.ws.tmp_n);
        }
        for &c in &self.frozen_cols {
            self.ws.tmp_n[c] = 0.0;
        }
        let r = self.ws.tmp_n.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        r <= 1e-9 * cj.max(1e-300)
    }

    /// Is `d = x − x_k` (normalised) a direction of unboundedness of the original
    /// problem: P d ≈ 0, qᵀd < 0, and A d, d keep every finite bound?
    fn is_unbounded_direction(&mut self) -> bool {
        let (n, m) = (self.n, self.m);
        let mut norm = 0.0f64;
        for j in 0..n {
            self.ws.tmp_n[j] = self.ws.x[j] - self.ws.xk[j];
            norm = norm.max(self.ws.tmp_n[j].abs());
        }
        if norm == 0.0 {
            return false;
        }
        self.ws.tmp_n.iter_mut().for_each(|v| *v /= norm);
        // A real recession direction is exact: the rounds move along it rigidly. Loose
        // constraint tolerances let a bounded LP's optimal face pass as one.
        let (tol_q, tol_p, tol) = (1e-8, 1e-9, 1e-10);
        let qd: f64 = self.q.iter().zip(&self.ws.tmp_n).map(|(a, b)| a * b).sum();
        if qd >= -tol_q {
            return false;
        }
        for i in 0..n {
            if self.p.row_dot(i, &self.ws.tmp_n).abs() > tol_p {
                return false;
            }
        }
        self.a.matvec(&self.ws.tmp_n, &mut self.ws.tmp_m);
        for i in 0..m + n {
            let cd = if i < m { self.ws.tmp_m[i] } else { self.ws.tmp_n[i - m] };
            if (self.hi[i].is_finite() && cd > tol) || (self.lo[i].is_finite() && cd < -tol) {
                return false;
            }
        }
        true
    }

    /// Unscale x and the duals, and measure the residuals on the original data.
    fn finish(&mut self, status: Status, iters: usize) {
        let (n, m) = (self.n, self.m);
        let sc = &self.scaling;
        let sol = &mut self.sol;
        sol.status = status;
        sol.iterations = iters;
        for j in 0..n {
            sol.x[j] = self.ws.x[j] * sc.d[j];
        }
        sol.y.iter_mut().for_each(|v| *v = 0.0);
        sol.z.iter_mut().for_each(|v| *v = 0.0);
        sol.working_set.clear();
        for t in 0..self.ws.w.len() {
            let i = self.ws.w[t];
            let mu = self.ws.mu[t];
            if i < m {
                sol.y[i] = sc.original_multiplier(i, mu);
            } else {
                sol.z[i - m] = sc.original_multiplier(i, mu);
            }
            sol.working_set.push((i, active_bound(self.ws.side[t])));
        }
        if status == Status::Cutoff {
            // Most solves inside branch and bound end here, and nobody reads the
            // residuals of a point that is not a solution: not measured.
            sol.objective = sc.c.recip() * self.ws.cutoff_objective + self.orig.c0;
            sol.dual_objective = sol.objective;
            sol.prim_res = f64::NAN;
            sol.dual_res = f64::NAN;
            sol.comp_res = f64::NAN;
            return;
        }
        // Residuals on the original problem: A x = E⁻¹ Ā x̄ (only round-off apart).
        let orig = &self.orig;
        if self.ws.ax_final {
            for i in 0..m {
                self.ws.tmp_m[i] = self.ws.ax[i] / sc.e[i];
            }
        } else {
            csc_matvec(&orig.a, &sol.x, &mut self.ws.tmp_m);
        }
        let mut prim = 0.0f64;
        let mut comp = 0.0f64;
        for i in 0..m {
            let r = self.ws.tmp_m[i];
            prim = prim.max(orig.l[i] - r).max(r - orig.u[i]);
            let y = sol.y[i];
            let slack = if y > 0.0 { orig.u[i] - r } else if y < 0.0 { r - orig.l[i] } else { 0.0 };
            if slack.is_finite() {
                comp = comp.max((y * slack).abs());
            }
        }
        for j in 0..n {
            let x = sol.x[j];
            prim = prim.max(orig.lb[j] - x).max(x - orig.ub[j]);
            let z = sol.z[j];
            let slack = if z > 0.0 { orig.ub[j] - x } else if z < 0.0 { x - orig.lb[j] } else { 0.0 };
            if slack.is_finite() {
                comp = comp.max((z * slack).abs());
            }
        }
        // Px + q + Aᵀy + z; the objective ½xᵀPx + qᵀx + c0 takes Px on the way.
        csc_matvec(&orig.p, &sol.x, &mut self.ws.tmp_n);
        let px_norm = self.ws.tmp_n.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut objective = orig.c0;
        for j in 0..n {
            objective += sol.x[j] * (0.5 * self.ws.tmp_n[j] + orig.q[j]);
        }
        for j in 0..n {
            self.ws.tmp_n[j] += orig.q[j] + sol.z[j];
        }
        // Aᵀy from the working set's rows alone (y is zero elsewhere):
        // Aᵀy = D⁻¹ Āᵀ μ / c.
        self.ws.s.iter_mut().for_each(|v| *v = 0.0);
        for t in 0..self.ws.w.len() {
            let i = self.ws.w[t];
            if i < m {
                self.a.row_axpy(i, self.ws.mu[t], &mut self.ws.s);
            }
        }
        let mut aty_norm = 0.0f64;
        for j in 0..n {
            let s = self.ws.s[j] / (sc.c * sc.d[j]);
            aty_norm = aty_norm.max(s.abs());
            self.ws.tmp_n[j] += s;
        }
        // A frozen column's multiplier is what stationarity leaves (its bound is
        // active, on either side).
        for &j in &self.frozen_cols {
            sol.z[j] = -self.ws.tmp_n[j];
            self.ws.tmp_n[j] = 0.0;
        }
        sol.dual_res = self.ws.tmp_n.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        sol.prim_res = prim.max(0.0);
        sol.comp_res = comp;
        sol.objective = objective;
        sol.dual_objective = f64::NAN;
        // The acceptance test and the dual objective, where anyone reads them (node
        // QPs cut off by the dual bound skip them: they are most of the solves
        // inside branch and bound, and this costs O(m + n)).
        if matches!(sol.status, Status::Optimal | Status::MaxIterations | Status::TimeLimit | Status::NumericalError) {
            let ax_norm = self.ws.tmp_m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let x_norm = sol.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let q_norm = orig.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let pscale = 1.0f64.max(ax_norm).max(x_norm);
            let dscale = 1.0f64.max(px_norm).max(aty_norm).max(q_norm);
            let dual_ok = sol.dual_res <= ACCEPT_TOL * dscale && objective.is_finite();
            if dual_ok {
                sol.dual_objective = lagrangian_dual(orig, sol, &self.ws.tmp_m);
            }
            // Never call a point optimal that the original data do not confirm.
            if sol.status == Status::Optimal && !(dual_ok && sol.prim_res <= ACCEPT_TOL * pscale) {
                sol.status = Status::NumericalError;
            }
        }
        // An infeasible problem drives the multipliers of a dual method to infinity;
        // when the iterations end without a verdict, the multipliers may already be
        // a Farkas certificate. Checked on the original data, it is a proof.
        if matches!(sol.status, Status::NumericalError | Status::MaxIterations) && farkas_certificate(orig, &sol.y, &sol.z, &mut self.ws.tmp_n, &mut self.ws.farkas) {
            sol.status = Status::PrimalInfeasible;
        }
    }
}

/// The Lagrangian dual function at (y, z) for the point x that (dual residual about
/// zero) minimises the Lagrangian: `f(x) + Σ y_i (a_i x − b_i) + Σ z_j (x_j − c_j)`,
/// with b_i = u_i where y_i > 0 and l_i where y_i < 0 (c_j likewise from z). NaN if
/// a multiplier sits on an infinite bound. `ax` holds A x.
fn lagrangian_dual(p: &QpProblem, sol: &Solution, ax: &[f64]) -> f64 {
    let side = |m: f64, lo: f64, hi: f64| if m > 0.0 { hi } else { lo };
    let mut g = sol.objective;
    for (i, &y) in sol.y.iter().enumerate() {
        if y != 0.0 {
            g += y * (ax[i] - side(y, p.l[i], p.u[i]));
        }
    }
    for (j, &z) in sol.z.iter().enumerate() {
        if z != 0.0 {
            g += z * (sol.x[j] - side(z, p.lb[j], p.ub[j]));
        }
    }
    if g.is_finite() { g } else { f64::NAN }
}

/// ½xᵀPx + qᵀx; `work` (length n) gets P x.
fn objective_at(p: &Csr, q: &[f64], x: &[f64], work: &mut [f64]) -> f64 {
    p.matvec(x, work);
    x.iter().zip(work.iter()).zip(q).map(|((xj, pxj), qj)| xj * (0.5 * pxj + qj)).sum()
}

/// Whether (y, z) proves `l ≤ Ax ≤ u, lb ≤ x ≤ ub` infeasible: `Aᵀy + z ≈ 0` while the
/// support `Σ u_i y_i⁺ + l_i y_i⁻ + Σ ub_j z_j⁺ + lb_j z_j⁻ < 0` (OSQP's test, both
/// relative to ‖(y, z)‖∞). Where the bound it needs is finite (on a fixed column
/// always), z_j is replaced by −(Aᵀy)_j, the best choice. `work` has length n.
///
/// A column with an infinite bound is taken to lie within [`FARKAS_FAR`] times the
/// data's largest finite bound: a certificate then says that no point that close is
/// feasible. The multipliers of a dual method that diverges
/// are a ray plus the finite part of where it started, so (Aᵀy + z)_j is not zero
/// but that part over the ray (seen: 4e-13 on a ray of 5e13 with multipliers of 20
/// and 100 from the start), and an exact test never passes.
///
/// Round-off of that size on a column where no z can absorb it, times the far
/// range, can still refute a true certificate, so that part of the ray is
/// cancelled first (`cancel_unabsorbable_residual`).
fn farkas_certificate(p: &QpProblem, y: &[f64], z: &[f64], work: &mut [f64], fs: &mut FarkasScratch) -> bool {
    const EPS_INF: f64 = 1e-7;
    // Aᵀy. A frozen column's z comes from stationarity, not from the ray.
    csc_matvec_transposed(&p.a, y, work);
    let fixed = |j: usize| p.lb[j] == p.ub[j];
    let z_of = |j: usize, work: &[f64]| if fixed(j) { -work[j] } else { z[j] };
    let norm = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let norm = (0..p.n()).fold(norm, |a, j| a.max(z_of(j, work).abs()));
    if !(norm > 0.0) || !norm.is_finite() {
        return false;
    }
    // The ray at unit size: ŷ = y / norm, and Aᵀŷ in `work`.
    for (yh, v) in fs.y.iter_mut().zip(y) {
        *yh = v / norm;
    }
    work.iter_mut().for_each(|v| *v /= norm);
    let largest = p.lb.iter().chain(&p.ub).chain(&p.l).chain(&p.u).filter(|v| v.is_finite()).fold(1.0f64, |a, v| a.max(v.abs()));
    let far = FARKAS_FAR * largest;
    cancel_unabsorbable_residual(p, work, far, fs);
    let side = |d: f64, lo: f64, hi: f64| if d > 0.0 { d * hi } else if d < 0.0 { d * lo } else { 0.0 };
    // ẑ_j = −(Aᵀŷ)_j, which leaves column j no residual, wherever the bound that
    // sign needs is finite (always on a fixed column); elsewhere the solver's z_j.
    // A residual the far range turns into slack weighs more than the bound does in
    // the support: 1e-14 on a column bounded on one side refuted a contradiction
    // of 4e-5 (seed 10901512684560666196 of
    // `held_uncoupled_columns_match_a_cold_solve`; CPLEX finds it infeasible).
    let mut support = 0.0;
    for (i, &d) in fs.y.iter().enumerate() {
        support += side(d, p.l[i], p.u[i]);
    }
    for j in 0..p.n() {
        let cancel = -work[j];
        let zj = if fixed(j) || side(cancel, p.lb[j], p.ub[j]).is_finite() { cancel } else { z[j] / norm };
        support += side(zj, p.lb[j], p.ub[j]);
        work[j] += zj;
    }
    if !(support < -EPS_INF) {
        return false;
    }
    // For feasible x, rᵀx = yᵀAx + zᵀx ≤ support with r = Aᵀy + z: a contradiction
    // when |rᵀx| is surely below −support. Bound |rᵀx| by the box, and a column
    // without one by the far range.
    let mut slack = 0.0;
    for j in 0..p.n() {
        let xm = p.lb[j].abs().max(p.ub[j].abs());
        slack += work[j].abs() * if xm.is_finite() { xm } else { far };
    }
    slack < -0.5 * support
}

/// Most columns whose residual [`cancel_unabsorbable_residual`] removes.
const FARKAS_CANCEL_MAX: usize = 32;

/// Buffers of [`farkas_certificate`], sized at setup.
#[derive(Debug, Clone)]
struct FarkasScratch {
    /// The ray ŷ at unit size.
    y: Vec<f64>,
    /// Columns with a residual that no z can absorb.
    cols: Vec<usize>,
    /// The factor of their normal matrix A_RFᵀA_RF, built row by row.
    normal: Gram,
    /// A row of the normal matrix, then the least change w.
    row: Vec<f64>,
    w: Vec<f64>,
}

impl FarkasScratch {
    fn new(n: usize, m: usize) -> Self {
        let cap = n.min(FARKAS_CANCEL_MAX);
        Self { y: vec![0.0; m], cols: Vec::with_capacity(cap), normal: Gram::new(cap), row: vec![0.0; cap], w: vec![0.0; cap] }
    }
}

/// Take the residual (Aᵀŷ)_F off the columns F where no z can absorb it (the bound
/// that z would need is infinite), by the least change of the rows R the ray
/// uses: ŷ_R += A_RF w with (A_RFᵀA_RF) w = −(Aᵀŷ)_F. A diverging ray carries
/// round-off there: 1e-13 of its norm on a column without bounds, times the far
/// range, refuted a true certificate (seed 8677632311139230211 of
/// `frozen_columns_match_a_cold_solve`; CPLEX finds the problem infeasible).
/// Leaves ŷ alone when F is empty, larger than [`FARKAS_CANCEL_MAX`], when A_RF
/// is rank deficient, or when the change would be more than round-off; `aty`
/// (Aᵀŷ) follows ŷ. The caller tests the changed ray as it would any other.
fn cancel_unabsorbable_residual(p: &QpProblem, aty: &mut [f64], far: f64, fs: &mut FarkasScratch) {
    let n = p.n();
    let cap = fs.w.len();
    fs.cols.clear();
    for j in 0..n {
        // The z that would cancel the residual needs this bound; below 1e-9 over
        // the far range the residual cannot matter to the test.
        let needed = if aty[j] > 0.0 { p.lb[j] } else { p.ub[j] };
        if aty[j].abs() * far > 1e-9 && needed.is_infinite() {
            if fs.cols.len() == cap {
                return;
            }
            fs.cols.push(j);
        }
    }
    let k = fs.cols.len();
    if k == 0 {
        return;
    }
    let (cp, ri, av) = (p.a.symbolic().col_ptr(), p.a.symbolic().row_idx(), p.a.val());
    let yh = &fs.y;
    // Entries of two columns over the rows the ray uses (row indices are sorted).
    let dot = |ja: usize, jb: usize| {
        let (mut s, mut ka, mut kb) = (0.0, cp[ja], cp[jb]);
        while ka < cp[ja + 1] && kb < cp[jb + 1] {
            match ri[ka].cmp(&ri[kb]) {
                core::cmp::Ordering::Less => ka += 1,
                core::cmp::Ordering::Greater => kb += 1,
                core::cmp::Ordering::Equal => {
                    if yh[ri[ka]] != 0.0 {
                        s += av[ka] * av[kb];
                    }
                    ka += 1;
                    kb += 1;
                }
            }
        }
        s
    };
    // The normal matrix's LDLᵀ factor, refused on a pivot that is small against
    // the largest diagonal.
    for a in 0..k {
        fs.w[a] = dot(fs.cols[a], fs.cols[a]);
    }
    let dmax = fs.w[..k].iter().fold(0.0f64, |acc, &v| acc.max(v));
    fs.normal.clear();
    for a in 0..k {
        let gamma = fs.w[a];
        for b in 0..a {
            fs.row[b] = dot(fs.cols[a], fs.cols[b]);
        }
        if !(gamma > 0.0) || !matches!(fs.normal.append(&fs.row[..a], gamma, 1e-12 * dmax / gamma), Append::Added) {
            return;
        }
    }
    let w = &mut fs.w[..k];
    for (wa, &j) in w.iter_mut().zip(&fs.cols) {
        *wa = -aty[j];
    }
    fs.normal.solve(w);
    // A correction of round-off, not another ray: ŷ has unit size, and a change
    // beyond 1e-6 of it is refused (it can take the ray apart: forcing three
    // residuals to zero over three rows took ŷ from 0.8 to 1e-8).
    let mut change = 0.0f64;
    for (a, &j) in fs.cols.iter().enumerate() {
        for t in cp[j]..cp[j + 1] {
            if fs.y[ri[t]] != 0.0 {
                change = change.max((av[t] * w[a]).abs());
            }
        }
    }
    if !(change <= 1e-6) {
        return;
    }
    for (a, &j) in fs.cols.iter().enumerate() {
        for t in cp[j]..cp[j + 1] {
            if fs.y[ri[t]] != 0.0 {
                fs.y[ri[t]] += av[t] * w[a];
            }
        }
    }
    csc_matvec_transposed(&p.a, &fs.y, aty);
}

/// How far, relative to the data's largest finite bound, [`farkas_certificate`]
/// looks for a feasible point on a column without finite bounds.
const FARKAS_FAR: f64 = 1e9;

/// Relative residual above which an `Optimal` from the iterations is refused,
/// measured on the original data as OSQP does: primal against max(1, ‖Ax‖, ‖x‖),
/// dual against max(1, ‖Px‖, ‖Aᵀy‖, ‖q‖).
const ACCEPT_TOL: f64 = 1e-6;

fn active_bound(side: Side2) -> ActiveBound {
    match side {
        Side2::Lower => ActiveBound::Lower,
        Side2::Upper => ActiveBound::Upper,
        Side2::Equal => ActiveBound::Equality,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn check_vec(what: &'static str, v: &[f64], len: usize) -> Result<(), Error> {
    if v.len() != len {
        return Err(Error::DimensionMismatch { what, expected: len, found: v.len() });
    }
    match v.iter().position(|t| !t.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index, value: v[index] }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::csc_from_triplets;

    /// x0 + x1 ≥ l with x0 fixed at 1 and x1 ∈ [0, 1].
    fn two_columns(l: f64, x0_lb: f64) -> QpProblem {
        let p = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, 1.0)]).unwrap();
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, 1.0)]).unwrap();
        QpProblem::new(p, vec![0.0; 2], 0.0, a, vec![l], vec![f64::INFINITY], vec![x0_lb, 0.0], vec![1.0, 1.0]).unwrap()
    }

    /// min ½‖x‖² over x0 + x1 ≥ 1.2 and x0 + x1 + x2 ≥ 1.5: both rows active at
    /// x = (0.6, 0.6, 0.3), objective 0.405.
    fn two_rows_through_x0_x1() -> QpProblem {
        two_rows_with_x2_weight(1.0)
    }

    /// [`two_rows_through_x0_x1`] with ½·w·x2² for x2's cost (any w > 0 leaves x as it is).
    fn two_rows_with_x2_weight(w: f64) -> QpProblem {
        let p = csc_from_triplets(3, 3, &[(0, 0, 1.0), (1, 1, 1.0), (2, 2, w)]).unwrap();
        let a = csc_from_triplets(2, 3, &[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0), (1, 2, 1.0)]).unwrap();
        let inf = f64::INFINITY;
        QpProblem::new(p, vec![0.0; 3], 0.0, a, vec![1.2, 1.5], vec![inf, inf], vec![-inf; 3], vec![inf; 3]).unwrap()
    }

    /// New A values rescale the rows against the kept column scale while the
    /// columns stay balanced (D, and with it H, untouched), and everything afresh
    /// once a column falls out of balance; the solves are the new problems'.
    /// min ½(x0² + x1² + 1e-6 x2²) over x0 + x1 ≥ 1.2 and x0 + x1 + x2 ≥ 1.5:
    /// x = (0.6, 0.6, 0.3), both rows active. x2's scale comes from its A entry.
    #[test]
    fn an_a_update_rescales_the_rows_or_everything() {
        let prob = two_rows_with_x2_weight(1e-6);
        let close = |x: &[f64], want: [f64; 3]| x.iter().zip(want).all(|(v, w)| (v - w).abs() < 1e-7);
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        assert!(close(&s.solve().x, [0.6, 0.6, 0.3]));
        let (d0, gen0) = (s.scaling.d.clone(), s.factor_gen);
        // Row 1's coefficients doubled (CSC order (0,0) (1,0) (0,1) (1,1) (1,2)):
        // x0 + x1 + x2 ≥ 0.75, which row 0 implies at x2 = 0.
        s.update_a_values_rescaling(&[1.0, 2.0, 1.0, 2.0, 2.0]).unwrap();
        assert_eq!(s.scaling.d, d0, "a balanced update moved the column scale");
        assert_eq!(s.factor_gen, gen0 + 1, "H was refactorised");
        let sol = s.solve();
        assert_eq!(sol.status, Status::Optimal);
        assert!(close(&sol.x, [0.6, 0.6, 0.0]), "x = {:?}", sol.x);
        // x2's only entry shrunk a thousandfold: x0 + x1 + 1e-3 x2 ≥ 1.5 takes
        // x2 = 300 (its multiplier 1e-6·300/1e-3 = 0.3, row 0's 0.6 − 0.3).
        s.update_a_values_rescaling(&[1.0, 1.0, 1.0, 1.0, 1e-3]).unwrap();
        assert_ne!(s.scaling.d[2], d0[2], "a column out of balance kept its scale");
        let sol = s.solve();
        assert_eq!(sol.status, Status::Optimal);
        assert!(close(&sol.x, [0.6, 0.6, 300.0]), "x = {:?}", sol.x);
        assert!(matches!(s.update_a_values_rescaling(&[1.0; 4]), Err(Error::DimensionMismatch { .. })));
    }

    /// A rebuild of a spoilt factor changes neither H⁻¹ nor A, so a state saved
    /// before stays restorable as it is (the same generation), and restored, it
    /// solves the problem again.
    #[test]
    fn a_rebuilt_gram_keeps_saved_states_valid() {
        let prob = two_rows_through_x0_x1();
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        let first = s.solve().clone();
        assert_eq!(first.status, Status::Optimal);
        assert!((first.objective - 0.405).abs() < 1e-12, "objective {}", first.objective);
        assert_eq!(first.working_set.len(), 2);
        let mut st = WarmState::new(&s);
        s.save_warm_state(&mut st);
        s.regram_due = true;
        assert_eq!(s.solve().status, Status::Optimal);
        assert!(!s.regram_due);
        assert_eq!(st.gen, s.factor_gen, "the rebuild made the saved state stale");
        s.restore_warm_state(&st);
        let again = s.solve();
        assert_eq!(again.status, Status::Optimal);
        assert!((again.objective - first.objective).abs() < 1e-12);
    }

    /// Frozen at 0.5, x2 leaves the two rows equal on the free columns: the
    /// factor's update fails at the second member (row 0; row 1 was added first),
    /// which leaves the working set instead of the whole factor being rebuilt.
    /// The next solve takes row 0 back and agrees with a cold solve of the fixed
    /// problem (x0 = x1 = 0.6, objective 0.485).
    #[test]
    fn freezing_a_column_drops_the_member_it_leaves_dependent() {
        let prob = two_rows_through_x0_x1();
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        s.hold_fixed_uncoupled_columns(true);
        assert_eq!(s.solve().working_set.len(), 2);
        let inf = f64::INFINITY;
        let (lb, ub) = ([-inf, -inf, 0.5], [inf, inf, 0.5]);
        s.update_bounds(None, None, Some(&lb), Some(&ub)).unwrap();
        assert!(!s.regram_due, "the factor was left for a rebuild");
        assert_eq!((s.ws.w.len(), s.ws.w[0]), (1, 1), "the dependent row is still a member");
        let warm = s.solve().clone();
        let mut fixed = prob.clone();
        (fixed.lb, fixed.ub) = (lb.to_vec(), ub.to_vec());
        let cold = QpSolver::new(&fixed, Settings::default()).unwrap().solve().clone();
        assert_eq!((warm.status, cold.status), (Status::Optimal, Status::Optimal));
        assert!((warm.objective - 0.485).abs() < 1e-12 && (cold.objective - 0.485).abs() < 1e-12, "warm {} cold {}", warm.objective, cold.objective);
    }

    #[test]
    fn a_fixed_columns_multiplier_is_free_in_a_farkas_certificate() {
        // y = −1 proves x0 + x1 ≥ 3 infeasible with z = (1, 1). A solver that held x0
        // as a constant reports z0 from stationarity (here 0): still a proof, as
        // z0 may take either sign.
        let (mut work, mut fs) = ([0.0; 2], FarkasScratch::new(2, 1));
        assert!(farkas_certificate(&two_columns(3.0, 1.0), &[-1.0], &[0.0, 1.0], &mut work, &mut fs));
        // With x0 in [0, 1], z0 = 1 is what its upper bound allows, and is taken.
        assert!(farkas_certificate(&two_columns(3.0, 0.0), &[-1.0], &[0.0, 0.0], &mut work, &mut fs));
        // Nothing proves a feasible problem infeasible.
        assert!(!farkas_certificate(&two_columns(1.5, 1.0), &[-1.0], &[0.0, 1.0], &mut work, &mut fs));
        assert!(!farkas_certificate(&two_columns(2.0, 0.0), &[-1.0], &[0.0, 0.0], &mut work, &mut fs));
    }

    /// The dual objective at μ = 0 without the product with P equals f at the
    /// unconstrained minimiser, with a coupled (x1) and an uncoupled (x2) column
    /// frozen.
    #[test]
    fn the_unconstrained_objective_needs_no_product_with_p() {
        let p = csc_from_triplets(3, 3, &[(0, 0, 2.0), (0, 1, 0.5), (1, 0, 0.5), (1, 1, 1.0), (2, 2, 3.0)]).unwrap();
        let a = csc_from_triplets(1, 3, &[(0, 0, 1.0), (0, 1, 1.0), (0, 2, 1.0)]).unwrap();
        let prob = QpProblem::new(p, vec![1.0, -2.0, 0.5], 0.0, a, vec![-10.0], vec![10.0], vec![-5.0, 0.7, -0.4], vec![5.0, 0.7, -0.4]).unwrap();
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        s.freeze_fixed_columns();
        assert_eq!(s.solve().status, Status::Optimal);
        assert_eq!(s.frozen_cols, [1, 2]);
        let x: Vec<f64> = (0..3).map(|j| -s.ws.w0[j]).collect();
        let mut work = vec![0.0; 3];
        let direct = objective_at(&s.p, &s.q, &x, &mut work);
        assert!((s.unconstrained_objective() - direct).abs() <= 1e-12 * (1.0 + direct.abs()), "{} vs {direct}", s.unconstrained_objective());
    }

    /// `a·x0 ≥ 1` with x0 ≥ 0 unbounded above and a second row `x1 ≤ 1` (x1 free)
    /// that sets the data's largest bound to 1.
    fn far_point(a: f64) -> QpProblem {
        let p = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, 1.0)]).unwrap();
        let a = csc_from_triplets(2, 2, &[(0, 0, a), (1, 1, 1.0)]).unwrap();
        let inf = f64::INFINITY;
        QpProblem::new(p, vec![0.0; 2], 0.0, a, vec![1.0, -inf], vec![inf, 1.0], vec![0.0, -inf], vec![inf, inf]).unwrap()
    }

    /// `x0 ≥ 1` with x0 ∈ [0, 0.5], and `x1 ≤ 1` with x1 free.
    fn infeasible_row_and_free_row(x0_ub: f64) -> QpProblem {
        let p = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, 1.0)]).unwrap();
        let a = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, 1.0)]).unwrap();
        let inf = f64::INFINITY;
        QpProblem::new(p, vec![0.0; 2], 0.0, a, vec![1.0, -inf], vec![inf, 1.0], vec![0.0, -inf], vec![x0_ub, inf]).unwrap()
    }

    #[test]
    fn a_rays_residual_on_a_free_column_is_cancelled_before_the_test() {
        let (mut work, mut fs) = ([0.0; 2], FarkasScratch::new(2, 2));
        // y = (−1, 1e-8), z = (1, 0): the support is −0.5, but 1e-8 is left on the
        // free x1, which the far range (1e9) would turn into 10. Moving y1 to 0
        // takes it off, and row 0 with x0's bound is the proof.
        assert!(farkas_certificate(&infeasible_row_and_free_row(0.5), &[-1.0, 1e-8], &[1.0, 0.0], &mut work, &mut fs));
        assert!(fs.y[1].abs() < 1e-15, "the free column's residual is cancelled: ŷ1 = {}", fs.y[1]);
        // The cancelled ray is tested like any other: with x0 ≤ 2 the problem is
        // feasible and nothing proves otherwise.
        assert!(!farkas_certificate(&infeasible_row_and_free_row(2.0), &[-1.0, 1e-8], &[1.0, 0.0], &mut work, &mut fs));
        // A residual that only a change of the ray itself would remove stays.
        assert!(!farkas_certificate(&infeasible_row_and_free_row(0.5), &[-1.0, 1e-3], &[1.0, 0.0], &mut work, &mut fs));
    }

    #[test]
    fn a_certificate_covers_free_columns_up_to_the_far_range() {
        let (mut work, mut fs) = ([0.0; 2], FarkasScratch::new(2, 2));
        // x0 = −1 with a diverging ray's leftover on the free x1: y = (−1, 1e-12).
        // Feasible points need x0 ≥ 1e12 > 1e9: proven infeasible within that range.
        assert!(farkas_certificate(&far_point(1e-12), &[-1.0, 1e-12], &[0.0, 0.0], &mut work, &mut fs));
        // At a = 1e-9 the point x0 = 1e9 is feasible and inside the range: no proof.
        assert!(!farkas_certificate(&far_point(1e-9), &[-1.0, 0.0], &[0.0, 0.0], &mut work, &mut fs));
        // The sign of z still has to match a finite bound: z0 = 1 needs x0 ≤ ub, and
        // x0 has none (−(Aᵀy)_0 = 1e-12 would need it as well).
        assert!(!farkas_certificate(&far_point(1e-12), &[-1.0, 0.0], &[1.0, 0.0], &mut work, &mut fs));
    }
}
