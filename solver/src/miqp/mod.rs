//! Branch and bound for mixed-integer convex QPs, on top of the dual active-set QP
//! solver ([`crate::qp`]).
//!
//! # How a solve runs
//!
//! 1. **Presolve** (every solve, on the current data): integer bounds are rounded
//!    inward, bounds are propagated over the rows (this fixes the binaries the
//!    bounds imply, and can prove infeasibility), and the big-M coefficients of
//!    binaries in one-sided rows are cut to what the propagated bounds allow.
//!    Then probing: cover rows ("one of these binaries must switch") bound the
//!    box by the union of their cases (each case propagated through the
//!    binary's own rows), and each free binary's two values are
//!    propagated in turn, which cuts the big-M of its rows to what the other
//!    constraints imply when it switches a row off. On the planner's Example 1
//!    this lifted the root bound from 0.54 to 3.44 (optimum 3.44) on the last
//!    sample; presolve and node propagation use the tightened rows.
//! 2. **Binary regularisation.** The relaxation gets `ε(x−lb)(x−ub)` for every integer
//!    of width one. The term vanishes at both integer values and is ≤ 0 between
//!    them: integer points keep their objective and node bounds stay valid lower
//!    bounds, but a `P` that is singular in the binaries (the planner's κ carry no
//!    cost) becomes definite. That is what makes the dual bound usable inside a node.
//!    The term pulls free binaries to ½, where it charges ε/4 each; a node's bound
//!    adds that back by Lagrangian duality (`regularisation_lift`), so the bound is
//!    the true relaxation's up to the binaries the rows hold away from ½. ε is
//!    relative to P's curvature, but one heavy penalty column (the experiment's
//!    slack) does not set it (`curvature_scale`). With the plain regularised
//!    bound, five of the experiment's plans never closed (one million nodes);
//!    with the lift they take 3–88 nodes.
//!    The binaries presolve fixed are held as constants in the relaxation for the
//!    whole tree ([`QpSolver::freeze_fixed_columns`]), out of every node's working
//!    set: 14 % of the instructions of Example 1's closed loop, 4 % of the
//!    experiment's. So are those that branching, probing and heuristics fix,
//!    from node to node ([`QpSolver::hold_fixed_uncoupled_columns`]: the
//!    regularisation is their only curvature, so none is coupled): before, they
//!    were a quarter of the working set on Example 1's loop (15 of 59 members on
//!    average) and 12 of 29 on the experiment's; held, the loops took 8.5 % and
//!    4.4 % fewer instructions.
//! 3. **Incumbents** from the caller's starting point ([`MiqpSolver::set_start`]:
//!    its integers fixed, its continuous part re-optimised; the root relaxation
//!    then starts from that QP's working set), from rounding the root
//!    relaxation, from a dive at the root when neither gave one (one integer fixed
//!    at a time, those that round up first, the QP re-solved hot, until integral;
//!    see [`MiqpSettings::dive_order`]), from
//!    strong-branching probes that come out integral, and from the tree. Without
//!    the root dive the cold search spent about half its time before its first
//!    incumbent (Example 1's sample 16: 24 of 64 ms), strong branching without
//!    cutoffs included.
//! 4. **Search**: best bound first once the caller's start is the incumbent; with an
//!    incumbent from a heuristic or the tree, best estimate (bound plus the
//!    pseudo-cost estimate of the fractional integers) with every tenth node by
//!    bound ([`MiqpSettings::estimate_search`]). A dive goes from every node taken
//!    off the pool down to a leaf. A dive's child continues hot from its parent's
//!    working set and Gram factor, which are still in the QP solver; the sibling
//!    goes into the pool with the parent's working set and starts from it when
//!    popped, with the parent's Gram factor and multipliers too while one of 16
//!    saved slots still holds them (`NodeFactors`). Every node QP carries the
//!    cutoff `incumbent − gap`: the dual method's objective only grows, so a node
//!    stops as soon as it cannot beat the incumbent.
//! 5. **Branching**: reliability branching. A variable's pseudo-costs (objective gain
//!    per unit change, per direction) are trusted after `reliability` probes; until
//!    then up to `strong_candidates` fractional variables are probed by strong
//!    branching (both children solved hot from a snapshot of the node). A probe
//!    whose child is infeasible or cut off fixes the variable the other way at once.
//!    The child without the incumbent's value is probed first: with a good
//!    incumbent it is the one most often cut off, and the node re-solved as the
//!    other child is that child's probe. A probe's QP has its own iteration limit
//!    ([`MiqpSettings::strong_max_iter`]).
//!    Pseudo-costs start afresh each solve unless the caller carries them into the
//!    next one ([`MiqpSolver::carry_pseudocosts`]), as the planner does from sample
//!    to sample.
//!
//! # Memory and determinism
//!
//! Everything is sized in [`MiqpSolver::new`]: the open-node pool has a fixed
//! capacity ([`MiqpSettings::max_open_nodes`]); when it runs low the search goes
//! depth first, which bounds its growth, and if it is full the solve stops with
//! [`MiqpStatus::NodeLimit`]. Without a time limit a solve is deterministic: the same
//! data and the same sequence of calls give the same result (the root working set of
//! one solve warm-starts the next).
//!
//! One thread: node QPs of this size take microseconds, and the sequential dives
//! depend on the incumbent found so far. A deterministic two-thread search was
//! built and measured, and it was slower. A helper solver (given the same data
//! updates) prepared its own relaxation while this one solved the root; then both
//! processed up to 8 nodes per round, and the main thread merged the helper's
//! siblings, incumbent and pseudo-costs at fixed points of its own sequence. Sums
//! of per-sample solve times, two runs each, one thread against two: Example 1's
//! closed loop 254–394 against 416–432 ms (296 and 314 nodes), the experiment's
//! 249–290 against 414–505 ms (5 232 and 6 665 nodes); the cold exports 639
//! against 805 ms and 644–795 against 799–808 ms (21 % more nodes). Starting the
//! thread and the helper's own presolve and load cost about as much as an easy
//! sample's whole search, and rounds of one node spent more time meeting than
//! working.

// As in `qp`: dense loops read best with explicit indices, and `!(a > b)` is
// deliberate where it must also hold for NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod branching;
mod incumbent;
mod presolve;
mod reduce;
mod relaxation;
mod result;
mod settings;
mod tree;

use alloc::vec;
use alloc::vec::Vec;

use crate::clock::Clock;
use crate::qp::{QpSolver, WarmState};
use crate::solution::ActiveBound;
use crate::{Error, QpProblem, VarKind};
use incumbent::Source;
use presolve::{ColumnLog, ProbeScratch, Reach, RowActivities, RowIndex, RowQueue};
use reduce::Elimination;
pub use result::{MiqpSolution, MiqpStats, MiqpStatus, StartOutcome};
pub use settings::{DiveOrder, MiqpSettings, MiqpSettingsBuilder};
use tree::{Branching, NodePool};

/// Propagation rounds over all rows in presolve.
const PROPAGATION_PASSES: usize = 8;
/// Propagation rounds at a node: the branched variable's rows and their neighbours.
const NODE_PROPAGATION_PASSES: usize = 2;
/// Iteration cap of a node QP, per column and row of the relaxation.
const NODE_QP_ITER_PER_ROW: usize = 1;
/// Propagation rounds of each binary's probe in presolve.
const PROBING_PASSES: usize = 4;
/// How far each probe of cover probing propagates: the probed binary's own rows.
/// That bounds the state in the region probed, which is what the union needs;
/// propagating on through the dynamics to convergence found nothing the search
/// used. Closed loops (callgrind), same nodes and objectives: Example 1
/// 3.590e9 to 3.264e9 instructions (−9.1 %), the experiment 2.523e9 to 2.438e9
/// (−3.4 %); the exported problems solved cold: −5.1 % and −1.7 %. Without any
/// propagation the probes are worthless (Example 1's loop: 1 468 nodes instead of
/// 248); the binaries' probes need their passes (with the seed rows only: 405).
const COVER_PROBE_REACH: Reach = Reach::SeedRows;
/// A pseudo-cost carried from one observation is trusted by the next solve unless
/// its root gap, (incumbent − root bound) / |incumbent|, is above this (or it has
/// no incumbent at the root): a large gap says the problem changed (a new
/// observation, another region), and the old gains mislead there. Callgrind
/// instructions against forgetting them always (counts halved rounding down),
/// same plans and objectives: Example 1's closed loop −31.1 % (296 → 453 nodes),
/// the experiment's +4.1 % (5 232 → 6 660), the six simulated climbs
/// (`simulate --budget 1e9`) −5.7 % in all (low-step −2.3 %, high-step +10.8 %,
/// experiment −7.9 %, far-step −0.6 %, slippery −10.0 %, staircase −7.1 %). The
/// same three at 0.2: −26.7 %, +6.9 %, −4.8 %; at 0.4: −30.8 %, +10.1 %, −2.9 %.
/// Trusted always, the staircase took 2.5 times as long.
const ROOT_GAP_TRUSTING_ONCE_SEEN: f64 = 0.3;
/// With estimate selection, every this many picks one goes by best bound (see
/// [`MiqpSettings::estimate_search`] for what 3 to 20 measured).
const BEST_BOUND_EVERY: u64 = 10;
/// How far above the median positive diagonal of P the binary regularisation's
/// scale may go (see `curvature_scale`). The experiment's slack weighs 2e3 against
/// a median of 2; capped at 10 × 2, ε drops from 2e-3 to 2e-5. Measured with
/// callgrind on the six simulated climbs (`simulate --scenario S --budget 1e9`):
/// 25.2–26.5e9 instructions in all before (three runs whose Ruiz pass count
/// differed, 9–11, to see how far round-off alone moves them), 21.5e9 at 10, and
/// every climb below all three; 23.9e9 at 1, 21.8e9 at 3, 21.6e9 at 30, 22.7e9 at
/// 100. Same landing times, no collisions, no planner failures. Example 1 has no
/// such column (its largest diagonal is its median) and does not change.
const CURVATURE_SPREAD: f64 = 10.0;
/// Most pooled nodes that keep their parent's factorisation (see `NodeFactors`).
const NODE_FACTOR_SLOTS: usize = 16;
/// Memory those slots may take in all (each holds an n × n Gram factor).
const NODE_FACTOR_BYTES: usize = 16 << 20;

/// How a node's relaxation ended.
enum NodeQp {
    Solved(f64),
    /// Cut off by the dual bound, or the relaxation optimum cannot beat the incumbent.
    Pruned,
    Infeasible,
    Unbounded,
    /// No attempt solved it (strong-branching probes skip the cold one); the best
    /// valid lower bound the attempts' multipliers gave (−inf without one).
    Failed(f64),
}

/// What branching decided at a node.
enum Decision {
    Branch { k: usize, value: f64 },
    /// Strong branching fixed a variable: solve the node again; with the branching
    /// whose pseudo-cost that solve measures, when no probe did.
    Resolve(Option<Branching>),
    /// Both children of some variable are infeasible or cut off.
    Prune,
}

/// The node being worked on.
#[derive(Clone, Copy)]
struct Current {
    depth: u32,
    /// Bound inherited from the parent (its relaxation objective).
    bound: f64,
    branching: Option<Branching>,
}

/// A branch-and-bound MIQP solver: the relaxation's QP solver and every buffer of
/// the search, allocated once.
#[derive(Debug, Clone)]
pub struct MiqpSolver {
    settings: MiqpSettings,
    // ----- the original columns and rows -----
    n: usize,
    m: usize,
    /// The problem as given, with updates applied: feasibility and objectives of
    /// incumbents are judged on it.
    orig: QpProblem,
    is_int: Vec<bool>,
    /// The integer columns.
    ints: Vec<usize>,
    rows: RowIndex,
    probe: ProbeScratch,
    /// Node propagation's row queue, and the integer columns whose bounds differ
    /// from the root's propagated box (where it starts).
    queue: RowQueue,
    seed_cols: Vec<usize>,
    /// Node propagation's row activities over `prop_lb`/`prop_ub` (base: the
    /// root's propagated box), and the columns where that box left the root's.
    node_acts: RowActivities,
    node_log: ColumnLog,
    /// `prop_lb`/`prop_ub` hold the current node's parent's propagated box (a dive
    /// child): its propagation starts there instead of at the root's.
    prop_from_parent: bool,
    /// Presolved rows and bounds.
    rel_a: Vec<f64>,
    rel_l: Vec<f64>,
    rel_u: Vec<f64>,
    root_lb: Vec<f64>,
    root_ub: Vec<f64>,
    prop_lb: Vec<f64>,
    prop_ub: Vec<f64>,
    /// The root's propagated bounds (continuous ones included), where node
    /// propagation starts.
    root_prop_lb: Vec<f64>,
    root_prop_ub: Vec<f64>,
    // ----- the relaxation, in the QP's (reduced) columns -----
    /// Equality elimination: QP columns y, original x = T y + t.
    elim: Elimination,
    /// QP column of each integer.
    qcol: Vec<usize>,
    qp: QpSolver,
    /// Per integer: position of its diagonal in the QP's P values.
    p_diag: Vec<usize>,
    rel_p: Vec<f64>,
    rel_q: Vec<f64>,
    /// Per integer: weight of the regularisation term now in the relaxation (0: none).
    reg: Vec<f64>,
    /// ε of the term, when it applies (raised during a solve if node QPs fail).
    reg_eps: f64,
    /// P's curvature scale (see `curvature_scale`): ε is relative to it.
    reg_scale: f64,
    /// Σ ε·lb·ub of the terms.
    reg_const: f64,
    /// Original objective = QP objective + this.
    obj_shift: f64,
    /// Presolve's counters when its result belongs to the current A and bounds
    /// (the data of `new`, or of the last solve): the next solve skips presolve.
    presolved: Option<MiqpStats>,
    /// The last solved node QP's regularised objective, in original units (the
    /// node's bound is this plus the regularisation lift).
    node_reg_obj: f64,
    node_lb: Vec<f64>,
    node_ub: Vec<f64>,
    fix_lb: Vec<f64>,
    fix_ub: Vec<f64>,
    x_node: Vec<f64>,
    x_probe: Vec<f64>,
    ws_buf: Vec<(usize, ActiveBound)>,
    warm_node: WarmState,
    warm_root: WarmState,
    node_factors: NodeFactors,
    have_root_warm: bool,
    /// P's values changed since the QP was last equilibrated.
    rescale_due: bool,
    // ----- the search -----
    /// Integer bounds of a child, for the pool.
    child_lb: Vec<f64>,
    child_ub: Vec<f64>,
    pool: NodePool,
    /// Node picks of this solve that could go by estimate.
    picks: u64,
    /// Pseudo-costs per integer: [down, up] sums of gain per unit, and counts.
    pc_sum: Vec<f64>,
    pc_cnt: Vec<u32>,
    /// Keep the pseudo-costs for the next solve, moved by this many integers
    /// ([`MiqpSolver::carry_pseudocosts`]); None: start afresh.
    pc_carry: Option<usize>,
    /// The carried pseudo-costs that rest on a single observation (see
    /// [`ROOT_GAP_TRUSTING_ONCE_SEEN`]).
    pc_once: Vec<bool>,
    cand: Vec<usize>,
    start: Vec<f64>,
    has_start: bool,
    /// Objective of the incumbent (+inf without one).
    cutoff: f64,
    /// Scratch in the original columns and rows.
    tmp_n: Vec<f64>,
    tmp_m: Vec<f64>,
    tmp_p: Vec<f64>,
    sol: MiqpSolution,
}

impl MiqpSolver {
    /// Validate, presolve, eliminate the equality rows, build the relaxation and
    /// size every buffer. Fails on bad input (see [`Error`]), including a `P` that is
    /// not positive semidefinite.
    pub fn new(problem: &QpProblem, settings: MiqpSettings) -> Result<Self, Error> {
        settings.validate()?;
        problem.validate()?;
        let (n, m) = (problem.n(), problem.m());
        let is_int: Vec<bool> = problem.kinds.iter().map(|k| *k == VarKind::Integer).collect();
        let ints: Vec<usize> = (0..n).filter(|&j| is_int[j]).collect();
        let ni = ints.len();
        let reg_scale = curvature_scale(problem);
        // A placeholder relaxation; `rebuild_relaxation` below makes the real one.
        let elim = Elimination::new(problem, problem.a.val(), &problem.l, &problem.u, false)?;
        let mut relax = problem.clone();
        relax.kinds = vec![VarKind::Continuous; n];
        let qp = QpSolver::new_relaxation(&relax, crate::Settings { cold_retry: false, ..settings.qp })?;
        let mut s = Self {
            settings,
            n,
            m,
            orig: problem.clone(),
            is_int,
            rows: RowIndex::new(&problem.a),
            probe: ProbeScratch::new(n, m),
            queue: RowQueue::new(m),
            seed_cols: Vec::with_capacity(n),
            node_acts: RowActivities::new(m),
            node_log: ColumnLog::new(n),
            prop_from_parent: false,
            rel_a: problem.a.val().to_vec(),
            rel_l: problem.l.clone(),
            rel_u: problem.u.clone(),
            root_lb: problem.lb.clone(),
            root_ub: problem.ub.clone(),
            prop_lb: vec![0.0; n],
            prop_ub: vec![0.0; n],
            root_prop_lb: vec![0.0; n],
            root_prop_ub: vec![0.0; n],
            elim,
            qcol: Vec::new(),
            warm_node: WarmState::new(&qp),
            warm_root: WarmState::new(&qp),
            node_factors: NodeFactors::default(),
            qp,
            p_diag: Vec::new(),
            rel_p: Vec::new(),
            rel_q: Vec::new(),
            reg: vec![0.0; ni],
            reg_eps: settings.binary_regularization * reg_scale,
            reg_scale,
            reg_const: 0.0,
            obj_shift: 0.0,
            presolved: None,
            node_reg_obj: 0.0,
            node_lb: Vec::new(),
            node_ub: Vec::new(),
            fix_lb: Vec::new(),
            fix_ub: Vec::new(),
            x_node: Vec::new(),
            x_probe: Vec::new(),
            ws_buf: Vec::new(),
            have_root_warm: false,
            rescale_due: false,
            child_lb: vec![0.0; ni],
            child_ub: vec![0.0; ni],
            pool: NodePool::new(0, ni, 0),
            picks: 0,
            pc_sum: vec![0.0; 2 * ni],
            pc_cnt: vec![0; 2 * ni],
            pc_carry: None,
            pc_once: vec![false; 2 * ni],
            cand: Vec::with_capacity(ni),
            start: vec![0.0; n],
            has_start: false,
            cutoff: f64::INFINITY,
            tmp_n: vec![0.0; n],
            tmp_m: vec![0.0; m],
            tmp_p: vec![0.0; n],
            ints,
            sol: MiqpSolution {
                status: MiqpStatus::NumericalError,
                has_incumbent: false,
                x: vec![0.0; n],
                objective: f64::NAN,
                bound: f64::NEG_INFINITY,
                gap: f64::INFINITY,
                abs_gap: f64::INFINITY,
                nodes: 0,
                qp_iterations: 0,
                solve_time_s: 0.0,
                start: StartOutcome::NotGiven,
                stats: MiqpStats::default(),
            },
        };
        // Presolve first so that the elimination, the QP's scaling and its
        // definiteness test see the data they will solve with. An infeasible
        // presolve keeps the data as given; `solve` reports it.
        let presolved = s.presolve();
        if presolved {
            s.presolved = Some(s.sol.stats);
        } else {
            s.rel_a.copy_from_slice(problem.a.val());
            s.rel_l.copy_from_slice(&problem.l);
            s.rel_u.copy_from_slice(&problem.u);
            s.root_lb.copy_from_slice(&problem.lb);
            s.root_ub.copy_from_slice(&problem.ub);
            for &j in &s.ints {
                s.root_lb[j] = libm::ceil(s.root_lb[j]).min(s.root_ub[j]);
            }
        }
        s.rebuild_relaxation()?;
        s.sol.stats = MiqpStats::default();
        Ok(s)
    }

    /// Size the buffers that live in the QP's columns.
    fn resize_qp_buffers(&mut self, nq: usize) {
        for v in [&mut self.node_lb, &mut self.node_ub, &mut self.fix_lb, &mut self.fix_ub, &mut self.x_node, &mut self.x_probe] {
            v.clear();
            v.resize(nq, 0.0);
        }
        self.ws_buf = Vec::with_capacity(nq);
        self.warm_node = WarmState::new(&self.qp);
        self.warm_root = WarmState::new(&self.qp);
        self.node_factors = NodeFactors::new(&self.qp, nq);
        self.pool = NodePool::new(self.settings.max_open_nodes, self.ints.len(), nq);
    }

    pub fn settings(&self) -> &MiqpSettings {
        &self.settings
    }

    /// The problem as given, with any updates applied.
    pub fn problem(&self) -> &QpProblem {
        &self.orig
    }

    /// The last result.
    pub fn solution(&self) -> &MiqpSolution {
        &self.sol
    }

    // ----- data updates: same pattern, no symbolic work, no allocation -----

    /// Replace q.
    pub fn update_q(&mut self, q: &[f64]) -> Result<(), Error> {
        check_vec("q", q, self.n)?;
        self.orig.q.copy_from_slice(q);
        Ok(())
    }

    /// Replace the objective constant. It moves no solution, but the relative gap
    /// is measured on the objective with it.
    pub fn update_c0(&mut self, c0: f64) -> Result<(), Error> {
        if !c0.is_finite() {
            return Err(Error::NonFinite { what: "c0", index: 0, value: c0 });
        }
        self.orig.c0 = c0;
        Ok(())
    }

    /// Replace any of the bounds (checked as [`QpSolver::update_bounds`] does).
    pub fn update_bounds(
        &mut self,
        l: Option<&[f64]>,
        u: Option<&[f64]>,
        lb: Option<&[f64]>,
        ub: Option<&[f64]>,
    ) -> Result<(), Error> {
        self.presolved = None;
        self.orig.replace_bounds(l, u, lb, ub)
    }

    /// Replace the values of A (same pattern, CSC order). New coefficients in an
    /// equality row make the next solve rebuild the equality elimination, which
    /// allocates; other rows change values only.
    pub fn update_a_values(&mut self, values: &[f64]) -> Result<(), Error> {
        check_vec("A values", values, self.orig.a.val().len())?;
        self.presolved = None;
        self.orig.a.val_mut().copy_from_slice(values);
        Ok(())
    }

    /// Change the time limit of later solves (seconds, > 0; `+inf` for none): the
    /// planner gives each sample what is left of its period.
    pub fn set_time_limit(&mut self, seconds: f64) -> Result<(), Error> {
        if seconds.is_nan() || seconds <= 0.0 {
            return Err(Error::InvalidSetting { name: "time_limit", reason: "must be positive (use +inf for none)" });
        }
        self.settings.time_limit = seconds;
        Ok(())
    }

    /// Change the node limit of later solves (at least 1).
    pub fn set_node_limit(&mut self, nodes: usize) -> Result<(), Error> {
        if nodes == 0 {
            return Err(Error::InvalidSetting { name: "node_limit", reason: "must be at least 1" });
        }
        self.settings.node_limit = nodes;
        Ok(())
    }

    /// A candidate incumbent for the next solve (for the planner: its previous plan
    /// shifted by one sample). Its integer values are fixed and the continuous part
    /// re-optimised; if that is infeasible it is ignored and the result says
    /// [`StartOutcome::Rejected`]. Used by the next solve only.
    pub fn set_start(&mut self, x: &[f64]) -> Result<(), Error> {
        check_vec("start", x, self.n)?;
        self.start.copy_from_slice(x);
        self.has_start = true;
        Ok(())
    }

    /// Let the next solve start from the pseudo-costs learnt so far instead of
    /// afresh, integer k (in column order) taking those of integer k + `shift`; the
    /// last `shift` start afresh. For a receding horizon whose integers are laid out
    /// stage by stage, `shift` is the integers per stage times the stages the plan
    /// moved: the next problem's stage τ is this one's τ + 1, and its branching
    /// gains are close. Each carry halves the observation counts, rounding up
    /// (keeping the means), so what older problems measured fades. A gain seen only
    /// once is kept as once seen, and forgotten at the root when the root gap is
    /// large (then strong branching probes the variable again). Used by the next
    /// solve only; without it pseudo-costs reset.
    pub fn carry_pseudocosts(&mut self, shift: usize) {
        self.pc_carry = Some(shift);
    }

    // ----- the solve -----

    /// Solve with the wall clock (std) as time source.
    #[cfg(feature = "std")]
    pub fn solve(&mut self) -> &MiqpSolution {
        let clock = crate::clock::StdClock::default();
        self.solve_with_clock(&clock)
    }

    /// Solve; the time limit is measured with `clock`.
    pub fn solve_with_clock(&mut self, clock: &dyn Clock) -> &MiqpSolution {
        let t0 = clock.now_s();
        self.reset_result();
        let status = self.run(clock, t0);
        self.finish(status);
        self.sol.solve_time_s = clock.now_s() - t0;
        &self.sol
    }

    fn reset_result(&mut self) {
        let s = &mut self.sol;
        s.has_incumbent = false;
        s.x.iter_mut().for_each(|v| *v = 0.0);
        s.objective = f64::NAN;
        s.bound = f64::NEG_INFINITY;
        s.nodes = 0;
        s.qp_iterations = 0;
        s.start = if self.has_start { StartOutcome::Rejected } else { StartOutcome::NotGiven };
        s.stats = MiqpStats { first_incumbent_s: f64::NAN, root_bound: f64::NAN, ..MiqpStats::default() };
        self.cutoff = f64::INFINITY;
        self.reg_eps = self.settings.binary_regularization * self.reg_scale;
        // Pseudo-costs start afresh unless the caller says how the integers moved:
        // kept in place on the planner's Example 1 loop (whose plan moves one stage
        // a sample) they misled the branching (1 823 nodes over the loop, against
        // 441 afresh). Shifted but carried in full, the simulated climbs of three
        // of the six built-in scenarios got slower than afresh (stale gains steered
        // the search); shifted and halved, all six got faster.
        let shift = self.pc_carry.take().map_or(self.pc_sum.len(), |s| s.saturating_mul(2));
        let len = self.pc_sum.len();
        for t in 0..len {
            let (sum, cnt, once) = match t.checked_add(shift) {
                Some(s) if s < len && self.pc_cnt[s] >= 1 => {
                    // Half the weight (rounded up), the same mean.
                    let (old, kept) = (self.pc_cnt[s], self.pc_cnt[s].div_ceil(2));
                    (self.pc_sum[s] * f64::from(kept) / f64::from(old), kept, old == 1)
                }
                _ => (0.0, 0, false),
            };
            // Slot t + shift ≥ t is read before it is overwritten.
            self.pc_sum[t] = sum;
            self.pc_cnt[t] = cnt;
            self.pc_once[t] = once;
        }
    }

    /// Forget the carried pseudo-costs that rest on one observation, when the root
    /// gap is above [`ROOT_GAP_TRUSTING_ONCE_SEEN`] or there is no incumbent. Called
    /// once, after the root relaxation (before any branching records new gains).
    fn judge_once_seen_pseudocosts(&mut self, root_bound: f64) {
        let gap = (self.cutoff - root_bound) / self.cutoff.abs().max(1e-10);
        if self.sol.has_incumbent && gap <= ROOT_GAP_TRUSTING_ONCE_SEEN {
            return;
        }
        for t in 0..self.pc_once.len() {
            if self.pc_once[t] {
                self.pc_sum[t] = 0.0;
                self.pc_cnt[t] = 0;
            }
        }
    }

    fn run(&mut self, clock: &dyn Clock, t0: f64) -> MiqpStatus {
        let deadline = t0 + self.settings.time_limit;
        match self.presolved {
            // Presolve starts from the data each time: on unchanged A and bounds it
            // would find the same (a cold solve presolved in `new` already).
            Some(found) => self.sol.stats.copy_presolve_from(&found),
            None => {
                if !self.presolve() {
                    self.has_start = false;
                    return MiqpStatus::Infeasible;
                }
                self.presolved = Some(self.sol.stats);
            }
        }
        if self.load_relaxation().is_err() {
            self.has_start = false;
            return MiqpStatus::NumericalError;
        }
        if self.has_start {
            self.has_start = false;
            self.node_lb.copy_from_slice(&self.elim.reduced.lb);
            self.node_ub.copy_from_slice(&self.elim.reduced.ub);
            if self.try_start(clock, t0) {
                self.sol.start = StartOutcome::Used;
                self.sol.stats.incumbents_start += 1;
            }
        }
        // Root: the reduced problem's bounds (already loaded in the QP).
        self.node_lb.copy_from_slice(&self.elim.reduced.lb);
        self.node_ub.copy_from_slice(&self.elim.reduced.ub);
        // A used start leaves its QP's working set in place: the root starts
        // from the incumbent's active rows, nearer its optimum than the last
        // solve's root or, once A changed (presolve rewrites the planner's big-M
        // values every sample), an empty working set. Closed loops: Example 1
        // −4.4 %, experiment −6.1 % instructions.
        if self.have_root_warm && self.sol.start != StartOutcome::Used {
            self.qp.restore_warm_state(&self.warm_root);
        }
        self.pool.clear();
        self.node_factors.clear();
        self.picks = 0;
        self.prop_from_parent = false;
        let mut current = Some(Current { depth: 0, bound: f64::NEG_INFINITY, branching: None });
        let mut root_done = false;
        // The root is solved again after each strong-branching fixing; a dive
        // that found nothing is not repeated there.
        let mut dived = false;
        // Count a node only once when strong branching makes it solve again.
        let mut resolving = false;
        loop {
            let cur = match current {
                Some(c) => c,
                None => match self.next_node() {
                    Some(c) => {
                        current = Some(c);
                        c
                    }
                    None => break,
                },
            };
            if clock.now_s() > deadline {
                self.sol.bound = cur.bound.min(self.pool.best_bound());
                return MiqpStatus::TimeLimit;
            }
            if !resolving {
                if self.sol.nodes >= self.settings.node_limit {
                    self.sol.bound = cur.bound.min(self.pool.best_bound());
                    return MiqpStatus::NodeLimit;
                }
                self.sol.nodes += 1;
            }
            // The root propagates too once strong branching has fixed something
            // there (Example 1's closed loop: −4.4 % instructions).
            let propagate = cur.depth > 0 || resolving;
            resolving = false;
            if propagate && self.settings.node_propagation && !self.propagate_node() {
                current = None;
                continue;
            }
            let solved = self.solve_relaxation(clock);
            let obj = match solved {
                NodeQp::Solved(obj) => obj,
                NodeQp::Pruned | NodeQp::Infeasible => {
                    current = None;
                    continue;
                }
                NodeQp::Unbounded if cur.depth == 0 => return MiqpStatus::Unbounded,
                NodeQp::Unbounded | NodeQp::Failed(_) => {
                    // No point: split on the first free integer with the parent's
                    // bound, or the failure's own where its multipliers gave one.
                    // Fixing more integers usually makes the QP easy (or propagation
                    // proves it infeasible); a leaf that still fails stays unresolved
                    // and the result says so.
                    let free = self.qcol.iter().position(|&c| self.node_lb[c] < self.node_ub[c]);
                    match free {
                        Some(k) => {
                            let j = self.qcol[k];
                            let value = if self.node_lb[j].is_finite() { self.node_lb[j] + 0.5 } else { self.node_ub[j] - 0.5 };
                            let bound = if let NodeQp::Failed(b) = solved { cur.bound.max(b) } else { cur.bound };
                            match self.branch(cur, k, value, bound) {
                                Some(child) => current = Some(child),
                                None => {
                                    self.sol.bound = cur.bound.min(self.pool.best_bound());
                                    return MiqpStatus::NodeLimit;
                                }
                            }
                        }
                        None => {
                            // A leaf: a last, rigorous check by propagation (the dual
                            // method can leave degenerate infeasible QPs undecided).
                            if !self.leaf_infeasible_by_propagation() {
                                self.sol.stats.unresolved += 1;
                            }
                            current = None;
                        }
                    }
                    continue;
                }
            };
            if let Some(b) = cur.branching {
                self.record_pseudocost(b, obj);
            }
            if !root_done {
                root_done = true;
                self.sol.stats.root_bound = obj;
                self.judge_once_seen_pseudocosts(obj);
                self.qp.save_warm_state(&mut self.warm_root);
                self.have_root_warm = true;
            }
            self.x_node.copy_from_slice(&self.qp.solution().x);
            self.reduced_cost_fixing(self.node_reg_obj);
            if self.most_fractional().is_none() {
                self.offer_incumbent_from_qp(clock, t0, Source::Tree);
                current = None;
                continue;
            }
            if cur.depth == 0 && self.settings.rounding && !self.sol.has_incumbent {
                self.rounding_heuristic(clock, t0);
            }
            if cur.depth == 0 && self.settings.diving && !self.sol.has_incumbent && !dived {
                dived = true;
                self.diving_heuristic(clock, t0);
            }
            match self.decide(obj, clock, t0) {
                Decision::Prune => {
                    current = None;
                }
                Decision::Resolve(unprobed) => {
                    resolving = true;
                    if let Some(c) = current.as_mut() {
                        c.bound = c.bound.max(obj);
                        c.branching = unprobed;
                    }
                }
                Decision::Branch { k, value } => {
                    match self.branch(cur, k, value, obj) {
                        Some(child) => current = Some(child),
                        None => {
                            self.sol.bound = obj.min(self.pool.best_bound());
                            return MiqpStatus::NodeLimit;
                        }
                    }
                }
            }
        }
        if self.sol.stats.unresolved > 0 {
            return MiqpStatus::NumericalError;
        }
        if self.sol.has_incumbent { MiqpStatus::Optimal } else { MiqpStatus::Infeasible }
    }

    fn finish(&mut self, status: MiqpStatus) {
        // Every node pruned by bound had a bound of at least the final prune level
        // (the level only falls as the incumbent improves).
        let level = self.prune_level();
        let s = &mut self.sol;
        s.status = status;
        match status {
            MiqpStatus::Optimal => s.bound = level.min(s.objective),
            MiqpStatus::Infeasible => s.bound = f64::INFINITY,
            _ => {}
        }
        if s.has_incumbent {
            s.bound = s.bound.min(s.objective);
            s.abs_gap = (s.objective - s.bound).max(0.0);
            s.gap = s.abs_gap / s.objective.abs().max(1e-10);
        } else {
            s.abs_gap = f64::INFINITY;
            s.gap = f64::INFINITY;
        }
    }
}

/// The factorisations that pooled nodes left behind: the child that a branching
/// puts into the pool starts from its parent's working set, and here also from
/// the parent's Gram factor and multipliers, as long as its slot was not taken
/// by a later branching (round robin). Rebuilding the factor member by member
/// had cost 11 % of the experiment's closed loop and 5 % of Example 1's. Sixteen
/// slots took the six simulated climbs 1.6 % below eight (every climb lower),
/// four or thirty-two changed the closed loops by round-off only.
#[derive(Debug, Clone, Default)]
struct NodeFactors {
    states: Vec<WarmState>,
    /// The pool sequence number of the node each slot belongs to (`u64::MAX`: none).
    owner: Vec<u64>,
    next: usize,
}

impl NodeFactors {
    fn new(qp: &QpSolver, nq: usize) -> Self {
        let slot_bytes = 8 * nq.max(1) * nq.max(1);
        let slots = NODE_FACTOR_SLOTS.min(NODE_FACTOR_BYTES / slot_bytes);
        Self { states: (0..slots).map(|_| WarmState::new(qp)).collect(), owner: vec![u64::MAX; slots], next: 0 }
    }

    fn clear(&mut self) {
        self.owner.iter_mut().for_each(|o| *o = u64::MAX);
        self.next = 0;
    }

    /// Keep the QP's state for the pooled node `seq`.
    fn save(&mut self, qp: &QpSolver, seq: u64) {
        if self.states.is_empty() {
            return;
        }
        let s = self.next;
        qp.save_warm_state(&mut self.states[s]);
        self.owner[s] = seq;
        self.next = (s + 1) % self.states.len();
    }

    /// Start the QP from node `seq`'s saved state, if it is still there.
    fn restore(&mut self, qp: &mut QpSolver, seq: u64) -> bool {
        match self.owner.iter().position(|&o| o == seq) {
            Some(s) => {
                qp.restore_warm_state(&self.states[s]);
                self.owner[s] = u64::MAX;
                true
            }
            None => false,
        }
    }
}

/// The scale of the binary regularisation, which keeps the node QPs' conditioning
/// bounded: P's largest diagonal entry, but at most `CURVATURE_SPREAD` times the
/// median of its positive diagonal entries (1 if there are none). A penalty column
/// with a far larger weight than the rest (the planner's slack, 1e3 against
/// 0.1–1) would otherwise set ε, and what it costs every node bound, by itself.
fn curvature_scale(problem: &QpProblem) -> f64 {
    let (cp, ri, v) = (problem.p.symbolic().col_ptr(), problem.p.symbolic().row_idx(), problem.p.val());
    let mut diag: Vec<f64> = (0..problem.n())
        .flat_map(|j| (cp[j]..cp[j + 1]).filter(move |&q| ri[q] == j))
        .map(|q| v[q])
        .filter(|&d| d > 0.0)
        .collect();
    if diag.is_empty() {
        return 1.0;
    }
    let max = diag.iter().fold(0.0f64, |a, &d| a.max(d));
    let mid = diag.len() / 2;
    let (_, median, _) = diag.select_nth_unstable_by(mid, f64::total_cmp);
    max.min(CURVATURE_SPREAD * *median)
}

fn check_vec(what: &'static str, v: &[f64], len: usize) -> Result<(), Error> {
    if v.len() != len {
        return Err(Error::DimensionMismatch { what, expected: len, found: v.len() });
    }
    if let Some(index) = v.iter().position(|t| !t.is_finite()) {
        return Err(Error::NonFinite { what, index, value: v[index] });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::csc_from_triplets;

    #[test]
    fn carried_pseudocosts_move_with_the_shift() {
        // Three binaries, one row x0 + x1 + x2 ≥ 1; only the bookkeeping matters.
        let p = csc_from_triplets(3, 3, &[(0, 0, 1.0), (1, 1, 1.0), (2, 2, 1.0)]).unwrap();
        let a = csc_from_triplets(1, 3, &[(0, 0, 1.0), (0, 1, 1.0), (0, 2, 1.0)]).unwrap();
        let mut prob = QpProblem::new(p, vec![0.0; 3], 0.0, a, vec![1.0], vec![f64::INFINITY], vec![0.0; 3], vec![1.0; 3]).unwrap();
        prob.kinds = vec![VarKind::Integer; 3];
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        let learnt = |s: &mut MiqpSolver| {
            // [down, up] per integer.
            s.pc_sum.copy_from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
            s.pc_cnt.copy_from_slice(&[1, 2, 3, 4, 5, 6]);
        };
        learnt(&mut s);
        s.carry_pseudocosts(1);
        s.reset_result();
        // Counts halve (rounding up), means stay: 3/3 → 2/2, 4/4 → 2/2, 5/5 → 3/3.
        assert_eq!(s.pc_cnt, [2, 2, 3, 3, 0, 0]);
        assert_eq!(s.pc_sum, [2.0, 2.0, 3.0, 3.0, 0.0, 0.0]);
        assert_eq!(s.pc_once, [false; 6]);
        // Used once: the next reset starts afresh.
        s.reset_result();
        assert_eq!(s.pc_cnt, [0; 6]);
        learnt(&mut s);
        s.pc_sum[1] = 6.0;
        s.carry_pseudocosts(0);
        s.reset_result();
        // A single observation is kept, marked once seen; slot 1 keeps its mean 3.
        assert_eq!(s.pc_cnt, [1, 1, 2, 2, 3, 3]);
        assert_eq!(s.pc_sum, [1.0, 3.0, 2.0, 2.0, 3.0, 3.0]);
        assert_eq!(s.pc_once, [true, false, false, false, false, false]);
        // A small root gap trusts it; a large one, or no incumbent, forgets it.
        s.sol.has_incumbent = true;
        s.cutoff = 1.0;
        s.judge_once_seen_pseudocosts(1.0 - ROOT_GAP_TRUSTING_ONCE_SEEN * 0.9);
        assert_eq!(s.pc_cnt, [1, 1, 2, 2, 3, 3]);
        s.judge_once_seen_pseudocosts(1.0 - ROOT_GAP_TRUSTING_ONCE_SEEN * 1.1);
        assert_eq!(s.pc_cnt, [0, 1, 2, 2, 3, 3]);
        assert_eq!(s.pc_sum, [0.0, 3.0, 2.0, 2.0, 3.0, 3.0]);
        learnt(&mut s);
        s.carry_pseudocosts(0);
        s.reset_result();
        // (A cutoff without an incumbent: the gap alone would trust it.)
        s.cutoff = 1.0;
        s.judge_once_seen_pseudocosts(1.0 - ROOT_GAP_TRUSTING_ONCE_SEEN * 0.9);
        assert_eq!(s.pc_cnt, [0, 1, 2, 2, 3, 3]);
        s.carry_pseudocosts(usize::MAX);
        s.reset_result();
        assert_eq!(s.pc_cnt, [0; 6]);
    }

    #[test]
    fn one_heavy_column_does_not_set_the_regularisation_scale() {
        let problem = |diag: &[f64]| {
            let n = diag.len();
            let t: Vec<_> = diag.iter().enumerate().map(|(j, &d)| (j, j, d)).collect();
            let p = csc_from_triplets(n, n, &t).unwrap();
            let a = csc_from_triplets(0, n, &[]).unwrap();
            QpProblem::new(p, vec![0.0; n], 0.0, a, vec![], vec![], vec![0.0; n], vec![1.0; n]).unwrap()
        };
        // A slack weighing 1e3 times the rest: 10 × the median, not the largest.
        assert_eq!(curvature_scale(&problem(&[2.0, 2.0, 0.2, 2000.0, 0.0])), 20.0);
        // Diagonals within the spread: the largest.
        assert_eq!(curvature_scale(&problem(&[2.0, 2.0, 0.2, 5.0])), 5.0);
        // No curvature at all.
        assert_eq!(curvature_scale(&problem(&[0.0, 0.0])), 1.0);
    }
}
