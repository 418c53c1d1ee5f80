//! Root presolve: bound propagation over the rows (which fixes the integers the
//! bounds imply) and big-M coefficient tightening. Both keep the set of integer
//! feasible points: propagation only removes points that break a row, and a
//! tightened coefficient cuts only relaxation points (fractional binaries).

use alloc::vec;
use alloc::vec::Vec;
use faer::sparse::SparseColMat;

/// A by-row view of A's pattern that points into the CSC value array, so the
/// values can change (same pattern) without rebuilding it; and A's column → rows
/// pattern, which tells propagation what a changed bound touches.
#[derive(Debug, Clone)]
pub(crate) struct RowIndex {
    start: Vec<usize>,
    col: Vec<usize>,
    pos: Vec<usize>,
    col_start: Vec<usize>,
    col_rows: Vec<usize>,
}

impl RowIndex {
    pub(crate) fn new(a: &SparseColMat<usize, f64>) -> Self {
        let m = a.nrows();
        let cp = a.symbolic().col_ptr();
        let ri = a.symbolic().row_idx();
        let mut start = vec![0usize; m + 1];
        for &i in ri {
            start[i + 1] += 1;
        }
        for i in 0..m {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let nnz = ri.len();
        let (mut col, mut pos) = (vec![0usize; nnz], vec![0usize; nnz]);
        for j in 0..a.ncols() {
            for p in cp[j]..cp[j + 1] {
                let t = next[ri[p]];
                col[t] = j;
                pos[t] = p;
                next[ri[p]] += 1;
            }
        }
        Self { start, col, pos, col_start: cp.to_vec(), col_rows: ri.to_vec() }
    }

    fn rows_of(&self, j: usize) -> &[usize] {
        &self.col_rows[self.col_start[j]..self.col_start[j + 1]]
    }

    fn row(&self, i: usize) -> core::ops::Range<usize> {
        self.start[i]..self.start[i + 1]
    }
}

/// Minimum and maximum of a row's activity over the box, with the number of
/// infinite contributions kept apart (so "all but one" residuals stay exact).
#[derive(Debug, Clone, Copy, Default)]
struct Activity {
    min: f64,
    max: f64,
    min_inf: usize,
    max_inf: usize,
}

impl Activity {
    /// Swap one column's contribution `(min, max)` for another.
    fn replace(&mut self, old: (f64, f64), new: (f64, f64)) {
        let swap = |sum: &mut f64, inf: &mut usize, old: f64, new: f64| {
            if old.is_finite() { *sum -= old } else { *inf -= 1 }
            if new.is_finite() { *sum += new } else { *inf += 1 }
        };
        swap(&mut self.min, &mut self.min_inf, old.0, new.0);
        swap(&mut self.max, &mut self.max_inf, old.1, new.1);
    }
}

fn contribution(a: f64, lb: f64, ub: f64) -> (f64, f64) {
    if a > 0.0 { (a * lb, a * ub) } else { (a * ub, a * lb) }
}

fn activity(ri: &RowIndex, vals: &[f64], i: usize, lb: &[f64], ub: &[f64]) -> Activity {
    activity_signed(ri, vals, i, lb, ub, 1.0)
}

/// Activity of the row without column j's contribution `(lo, hi)`: (min, max), each
/// −inf/+inf when another infinite contribution remains.
fn residual(act: &Activity, lo: f64, hi: f64) -> (f64, f64) {
    let rmin = match (act.min_inf, lo.is_finite()) {
        (0, _) => act.min - lo,
        (1, false) => act.min,
        _ => f64::NEG_INFINITY,
    };
    let rmax = match (act.max_inf, hi.is_finite()) {
        (0, _) => act.max - hi,
        (1, false) => act.max,
        _ => f64::INFINITY,
    };
    (rmin, rmax)
}

/// The rows propagation still has to visit: a FIFO ring holding each row at most
/// once, sized at setup.
#[derive(Debug, Clone)]
pub(crate) struct RowQueue {
    queued: Vec<bool>,
    ring: Vec<usize>,
    head: usize,
    len: usize,
}

impl RowQueue {
    pub(crate) fn new(m: usize) -> Self {
        Self { queued: vec![false; m], ring: vec![0; m], head: 0, len: 0 }
    }

    fn clear(&mut self) {
        while self.pop().is_some() {}
        self.head = 0;
    }

    fn push(&mut self, i: usize) {
        if !self.queued[i] {
            self.queued[i] = true;
            let cap = self.ring.len();
            self.ring[(self.head + self.len) % cap] = i;
            self.len += 1;
        }
    }

    fn pop(&mut self) -> Option<usize> {
        if self.len == 0 {
            return None;
        }
        let i = self.ring[self.head];
        self.head = (self.head + 1) % self.ring.len();
        self.len -= 1;
        self.queued[i] = false;
        Some(i)
    }
}

/// The rows propagation and cover probing read: the by-row pattern with the
/// (presolved) CSC values and the row bounds `l ≤ Ax ≤ u`.
#[derive(Clone, Copy)]
pub(crate) struct Rows<'a> {
    pub(crate) index: &'a RowIndex,
    pub(crate) vals: &'a [f64],
    pub(crate) l: &'a [f64],
    pub(crate) u: &'a [f64],
}

/// Where propagation starts.
#[derive(Clone, Copy)]
pub(crate) enum Seed<'a> {
    /// Every row (a box nothing was propagated on yet).
    All,
    /// The rows of these columns: the box was propagated before, and only these
    /// columns' bounds changed since.
    Columns(&'a [usize]),
}

/// Outcome of propagation.
pub(crate) enum Propagation {
    /// Number of integer bounds tightened.
    Tightened(usize),
    /// Some variable's bounds crossed: no integer feasible point exists.
    Infeasible,
}

/// The least part of a continuous column's range that a propagated bound must cut.
const MIN_RANGE_CUT: f64 = 1e-2;

/// How far propagation may go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Reach {
    /// Until nothing changes, visiting at most `passes`·m rows in all.
    Passes(usize),
    /// The seed's rows only, each once: the bounds they imply directly, no hops
    /// further through the columns they tightened.
    SeedRows,
}

/// What a probe keeps beside its box: the columns it changed, and the rows'
/// activities over the box, which propagation keeps up to date.
pub(crate) struct ProbeLog<'a> {
    pub(crate) log: &'a mut ColumnLog,
    pub(crate) acts: &'a mut RowActivities,
}

/// Tighten `lb`/`ub` from the rows `l ≤ Ax ≤ u`, visiting only rows that hold a
/// column whose bound changed (starting from `seed`), as far as `reach` lets
/// propagation go. Integer bounds are rounded inward. Continuous bounds
/// are tightened with a small outward safety margin: they serve the big-M
/// tightening and are never imposed on the QP.
///
/// With a probe's log it marks every column whose bounds it changed (also on the
/// way to `Infeasible`), so that the probe restores and merges only those, and
/// reads and updates the logged activities instead of summing each visited row
/// afresh (that sum was half of propagation's instructions on Example 1's closed
/// loop).
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate(
    rows: Rows,
    lb: &mut [f64],
    ub: &mut [f64],
    is_int: &[bool],
    int_tol: f64,
    reach: Reach,
    queue: &mut RowQueue,
    seed: Seed,
    mut probe: Option<ProbeLog>,
) -> Propagation {
    let Rows { index: ri, vals, l, u } = rows;
    let m = l.len();
    let free = |i: usize| l[i] == f64::NEG_INFINITY && u[i] == f64::INFINITY;
    queue.clear();
    match seed {
        Seed::All => (0..m).filter(|&i| !free(i)).for_each(|i| queue.push(i)),
        Seed::Columns(cols) => {
            for &j in cols {
                ri.rows_of(j).iter().filter(|&&i| !free(i)).for_each(|&i| queue.push(i));
            }
        }
    }
    let mut tightened = 0usize;
    // The queue is FIFO: its first `len` visits are the seed's rows.
    let mut budget = match reach {
        Reach::Passes(passes) => passes * m,
        Reach::SeedRows => queue.len,
    };
    while let Some(i) = queue.pop() {
        if budget == 0 {
            break;
        }
        budget -= 1;
        // Updated after a change: the box changes as we go.
        let mut act = match probe.as_ref() {
            Some(pr) => pr.acts.cur[i],
            None => activity(ri, vals, i, lb, ub),
        };
        // A row the whole box satisfies bounds no column tighter than its box (a
        // third of the visits on Example 1's closed loop).
        if act.min_inf == 0 && act.max_inf == 0 && act.min >= l[i] && act.max <= u[i] {
            continue;
        }
        for t in ri.row(i) {
            let (a, j) = (vals[ri.pos[t]], ri.col[t]);
            if a == 0.0 {
                continue;
            }
            let (old_lo, old_hi) = (lb[j], ub[j]);
            let (lo, hi) = contribution(a, lb[j], ub[j]);
            // With finite activities the row bounds a x_j tighter than its box
            // only where the range of a x_j exceeds the row's slack on that side.
            if act.min_inf == 0 && act.max_inf == 0 && hi - lo <= (u[i] - act.min).min(act.max - l[i]) {
                continue;
            }
            let (rmin, rmax) = residual(&act, lo, hi);
            // l − rmax ≤ a x_j ≤ u − rmin.
            let (top, bot) = (u[i] - rmin, l[i] - rmax);
            let (new_lo, new_hi) = if a > 0.0 { (bot / a, top / a) } else { (top / a, bot / a) };
            if new_lo.is_nan() || new_hi.is_nan() {
                continue;
            }
            if is_int[j] {
                let c_lo = libm::ceil(new_lo - int_tol);
                let c_hi = libm::floor(new_hi + int_tol);
                if c_lo > lb[j] {
                    lb[j] = c_lo;
                    tightened += 1;
                }
                if c_hi < ub[j] {
                    ub[j] = c_hi;
                    tightened += 1;
                }
            } else {
                // Only changes that matter, with a margin against round-off: at
                // least 1 % of the column's finite range (SCIP's presolve asks 5 %),
                // and 1e-7 of the bound. Smaller steps ran on through the dynamics
                // rows, each a few rows further; cutting them off took 2.5–2.9 % of
                // the instructions of both closed loops and of a 10-case Monte
                // Carlo, with the same outcomes. An infinite bound takes any finite
                // one (the relative test would be ∞ − ∞ = NaN there, and no free
                // column was ever bounded).
                let margin = |v: f64| 1e-9 * v.abs().max(1.0);
                let range = ub[j] - lb[j];
                let step = |old: f64| {
                    let least = 1e-7 * old.abs().max(1.0);
                    if range.is_finite() { least.max(MIN_RANGE_CUT * range) } else { least }
                };
                let lower = |old: f64| old == f64::NEG_INFINITY || new_lo - margin(new_lo) > old + step(old);
                let upper = |old: f64| old == f64::INFINITY || new_hi + margin(new_hi) < old - step(old);
                if new_lo.is_finite() && lower(lb[j]) {
                    lb[j] = new_lo - margin(new_lo);
                }
                if new_hi.is_finite() && upper(ub[j]) {
                    ub[j] = new_hi + margin(new_hi);
                }
            }
            if let Some(pr) = probe.as_mut() {
                if lb[j] != old_lo || ub[j] != old_hi {
                    pr.log.mark(j);
                }
            }
            if lb[j] > ub[j] {
                // Continuous bounds that cross by round-off only are not a proof.
                let tol = if is_int[j] { 0.0 } else { 1e-7 * lb[j].abs().max(1.0) };
                if lb[j] > ub[j] + tol {
                    return Propagation::Infeasible;
                }
                let mid = 0.5 * (lb[j] + ub[j]);
                lb[j] = mid;
                ub[j] = mid;
            }
            if lb[j] != old_lo || ub[j] != old_hi {
                // Only column j's share moved (recomputed, the planner's observation
                // rows, up to 21 entries on Example 1, cost quadratic time).
                match probe.as_mut() {
                    Some(pr) => {
                        pr.acts.moved(ri, vals, j, (old_lo, old_hi), (lb[j], ub[j]));
                        act = pr.acts.cur[i];
                    }
                    None => act.replace((lo, hi), contribution(a, lb[j], ub[j])),
                }
                ri.rows_of(j).iter().filter(|&&r| r != i && !free(r)).for_each(|&r| queue.push(r));
            }
        }
    }
    Propagation::Tightened(tightened)
}

/// Tighten the coefficients of binaries (integers with bounds [0, 1]) in one-sided
/// rows: where the rest of the row cannot reach the bound when the binary switches
/// the row off, the big-M is larger than needed. For a ≤ row `r + a·y ≤ u`:
/// * `a < 0`: at y = 1 the row is `r ≤ u − a`; if max r < u − a, a becomes u − max r;
/// * `a > 0`: at y = 0 the row is `r ≤ u`; if max r < u, both a and u drop by
///   u − max r.
///
/// A ≥ row is handled as its negation. `vals`, `l` and `u` are changed in place;
/// returns the number of coefficients changed.
pub(crate) fn tighten_big_m(
    ri: &RowIndex,
    vals: &mut [f64],
    l: &mut [f64],
    u: &mut [f64],
    lb: &[f64],
    ub: &[f64],
    is_int: &[bool],
) -> usize {
    let mut count = 0;
    for i in 0..l.len() {
        // sign +1: a ≤ row as stored; −1: a ≥ row, negated.
        let sign = match (l[i].is_finite(), u[i].is_finite()) {
            (false, true) => 1.0,
            (true, false) => -1.0,
            _ => continue,
        };
        for t in ri.row(i) {
            let (p, j) = (ri.pos[t], ri.col[t]);
            let a = sign * vals[p];
            if !is_int[j] || lb[j] != 0.0 || ub[j] != 1.0 || a == 0.0 {
                continue;
            }
            let act = activity_signed(ri, vals, i, lb, ub, sign);
            let (lo, hi) = contribution(a, 0.0, 1.0);
            let (_, rmax) = residual(&act, lo, hi);
            if !rmax.is_finite() {
                continue;
            }
            count += usize::from(cut_coefficient(vals, l, u, i, p, sign, a, rmax));
        }
    }
    count
}

/// The columns whose bounds a probe changed, each listed once, sized at setup.
#[derive(Debug, Clone)]
pub(crate) struct ColumnLog {
    marked: Vec<bool>,
    pub(crate) cols: Vec<usize>,
}

impl ColumnLog {
    pub(crate) fn new(n: usize) -> Self {
        Self { marked: vec![false; n], cols: Vec::with_capacity(n) }
    }

    pub(crate) fn mark(&mut self, j: usize) {
        if !self.marked[j] {
            self.marked[j] = true;
            self.cols.push(j);
        }
    }

    pub(crate) fn clear(&mut self) {
        for &j in &self.cols {
            self.marked[j] = false;
        }
        self.cols.clear();
    }
}

/// Every row's activity over a probe's box (`cur`) and over the box the probes
/// start from (`base`: the root's; node propagation uses the same with its
/// nodes). A probe's bound changes update `cur` row by row; afterwards the rows
/// of the columns it changed are copied back from `base`, so round-off never
/// carries from one probe to the next. Where the root box or a coefficient
/// changes, those rows are summed afresh.
#[derive(Debug, Clone)]
pub(crate) struct RowActivities {
    cur: Vec<Activity>,
    base: Vec<Activity>,
}

impl RowActivities {
    pub(crate) fn new(m: usize) -> Self {
        Self { cur: vec![Activity::default(); m], base: vec![Activity::default(); m] }
    }

    pub(crate) fn compute(&mut self, ri: &RowIndex, vals: &[f64], lb: &[f64], ub: &[f64]) {
        for i in 0..self.base.len() {
            self.base[i] = activity(ri, vals, i, lb, ub);
        }
        self.cur.copy_from_slice(&self.base);
    }

    /// Column j's bounds went from `old` to `new` in the probe's box.
    pub(crate) fn moved(&mut self, ri: &RowIndex, vals: &[f64], j: usize, old: (f64, f64), new: (f64, f64)) {
        for p in ri.col_start[j]..ri.col_start[j + 1] {
            let a = vals[p];
            if a != 0.0 {
                self.cur[ri.col_rows[p]].replace(contribution(a, old.0, old.1), contribution(a, new.0, new.1));
            }
        }
    }

    /// The probe is over: its rows back to the root box.
    pub(crate) fn restore(&mut self, ri: &RowIndex, log: &ColumnLog) {
        for &k in &log.cols {
            for &r in ri.rows_of(k) {
                self.cur[r] = self.base[r];
            }
        }
    }

    /// The root box changed on `cols`: their rows summed afresh.
    fn rebase(&mut self, ri: &RowIndex, vals: &[f64], lb: &[f64], ub: &[f64], cols: impl Iterator<Item = usize>) {
        for k in cols {
            for &r in ri.rows_of(k) {
                self.rebase_row(ri, vals, lb, ub, r);
            }
        }
    }

    fn rebase_row(&mut self, ri: &RowIndex, vals: &[f64], lb: &[f64], ub: &[f64], r: usize) {
        self.base[r] = activity(ri, vals, r, lb, ub);
        self.cur[r] = self.base[r];
    }
}

/// Scratch boxes of the probes, sized at setup. Between probes each box equals
/// the root box: a probe changes a few columns, which its log lists, and only
/// those are merged and restored (copying whole boxes per probe was a fifth of
/// presolve on Example 1's closed loop).
#[derive(Debug, Clone)]
pub(crate) struct ProbeScratch {
    lb0: Vec<f64>,
    ub0: Vec<f64>,
    lb1: Vec<f64>,
    ub1: Vec<f64>,
    log0: ColumnLog,
    log1: ColumnLog,
    acts: RowActivities,
    /// Cover probing: how many of a row's live cases changed each column, the
    /// union of their boxes there, and the columns with a count.
    hits: Vec<u32>,
    union_lb: Vec<f64>,
    union_ub: Vec<f64>,
    hit_cols: Vec<usize>,
    queue: RowQueue,
}

impl ProbeScratch {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            lb0: vec![0.0; n],
            ub0: vec![0.0; n],
            lb1: vec![0.0; n],
            ub1: vec![0.0; n],
            log0: ColumnLog::new(n),
            log1: ColumnLog::new(n),
            acts: RowActivities::new(m),
            hits: vec![0; n],
            union_lb: vec![0.0; n],
            union_ub: vec![0.0; n],
            hit_cols: Vec::with_capacity(n),
            queue: RowQueue::new(m),
        }
    }
}

/// Put `box_lb`/`box_ub` back to `lb`/`ub` on the logged columns, and clear the log.
fn restore_logged(box_lb: &mut [f64], box_ub: &mut [f64], lb: &[f64], ub: &[f64], log: &mut ColumnLog) {
    for &k in &log.cols {
        box_lb[k] = lb[k];
        box_ub[k] = ub[k];
    }
    log.clear();
}

/// What probing did.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ProbeOutcome {
    pub(crate) infeasible: bool,
    /// Binaries fixed because one of their values propagates to a contradiction.
    pub(crate) fixed: usize,
    /// Coefficients tightened with the probed boxes.
    pub(crate) coefficients: usize,
}

/// Probing on the free binaries. Each value of a binary y is propagated in turn;
/// the box that y = v leaves holds for every feasible point with y = v, so:
/// * a value that propagates to a contradiction fixes y to the other one;
/// * a bound that both values imply holds at the root;
/// * in a one-sided row `r + a·y ≤ u` the coefficient can use the probed box:
///   for `a < 0` the row at y = 1 only has to allow max r over the y = 1 box
///   (a becomes `min(0, u − max r)`), and for `a > 0` the row at y = 0 only max r
///   over the y = 0 box (a and u both drop by `u − max r`).
///
/// This is what lifts the root bound on the planner's problems: there a region's
/// binary switched off often forces another region on (Σ κ ≤ 3), whose rows then
/// bound the same coordinate, so the big-M of the first row is far too large.
/// `lb`/`ub` are the root's propagated box (tightened in place); the rows in
/// `vals`, `l`, `u` are the presolved ones (changed in place).
#[allow(clippy::too_many_arguments)]
pub(crate) fn probe_binaries(
    a: &SparseColMat<usize, f64>,
    ri: &RowIndex,
    vals: &mut [f64],
    l: &mut [f64],
    u: &mut [f64],
    lb: &mut [f64],
    ub: &mut [f64],
    is_int: &[bool],
    ints: &[usize],
    int_tol: f64,
    reach: Reach,
    s: &mut ProbeScratch,
) -> ProbeOutcome {
    let mut out = ProbeOutcome::default();
    let (cp, rows) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
    s.lb0.copy_from_slice(lb);
    s.ub0.copy_from_slice(ub);
    s.lb1.copy_from_slice(lb);
    s.ub1.copy_from_slice(ub);
    s.log0.clear();
    s.log1.clear();
    s.acts.compute(ri, vals, lb, ub);
    for &j in ints {
        if lb[j] != 0.0 || ub[j] != 1.0 {
            continue;
        }
        s.ub0[j] = 0.0;
        s.log0.mark(j);
        s.acts.moved(ri, vals, j, (0.0, 1.0), (0.0, 0.0));
        let seed = Seed::Columns(core::slice::from_ref(&j));
        let probe = ProbeLog { log: &mut s.log0, acts: &mut s.acts };
        let dead0 = matches!(
            propagate(Rows { index: ri, vals, l, u }, &mut s.lb0, &mut s.ub0, is_int, int_tol, reach, &mut s.queue, seed, Some(probe)),
            Propagation::Infeasible
        );
        s.acts.restore(ri, &s.log0);
        s.lb1[j] = 1.0;
        s.log1.mark(j);
        s.acts.moved(ri, vals, j, (0.0, 1.0), (1.0, 1.0));
        let probe = ProbeLog { log: &mut s.log1, acts: &mut s.acts };
        let dead1 = matches!(
            propagate(Rows { index: ri, vals, l, u }, &mut s.lb1, &mut s.ub1, is_int, int_tol, reach, &mut s.queue, seed, Some(probe)),
            Propagation::Infeasible
        );
        s.acts.restore(ri, &s.log1);
        match (dead0, dead1) {
            (true, true) => {
                out.infeasible = true;
                return out;
            }
            (true, false) | (false, true) => {
                // The root box becomes the live value's box, which differs from it
                // on that probe's columns only.
                let (slb, sub, live) = if dead0 { (&s.lb1, &s.ub1, &s.log1) } else { (&s.lb0, &s.ub0, &s.log0) };
                for &k in &live.cols {
                    lb[k] = slb[k];
                    ub[k] = sub[k];
                }
                s.acts.rebase(ri, vals, lb, ub, live.cols.iter().copied());
                out.fixed += 1;
                // Both boxes back to the new root box: it changed on the live
                // probe's columns only.
                for &k in s.log0.cols.iter().chain(&s.log1.cols) {
                    (s.lb0[k], s.ub0[k], s.lb1[k], s.ub1[k]) = (lb[k], ub[k], lb[k], ub[k]);
                }
                s.log0.clear();
                s.log1.clear();
                continue;
            }
            (false, false) => {}
        }
        // A bound that both values imply; elsewhere one box is the root's there.
        for &k in &s.log0.cols {
            if s.log1.marked[k] {
                lb[k] = lb[k].max(s.lb0[k].min(s.lb1[k]));
                ub[k] = ub[k].min(s.ub0[k].max(s.ub1[k]));
            }
        }
        let both = s.log0.cols.iter().copied().filter(|&k| s.log1.marked[k]);
        s.acts.rebase(ri, vals, lb, ub, both);
        for p in cp[j]..cp[j + 1] {
            let i = rows[p];
            let sign = match (l[i].is_finite(), u[i].is_finite()) {
                (false, true) => 1.0,
                (true, false) => -1.0,
                _ => continue,
            };
            let coef = sign * vals[p];
            if coef == 0.0 {
                continue;
            }
            // The rest of the row over the box of the value that relaxes it.
            let (blb, bub) = if coef < 0.0 { (&s.lb1, &s.ub1) } else { (&s.lb0, &s.ub0) };
            let act = activity_signed(ri, vals, i, blb, bub, sign);
            let (lo, hi) = contribution(coef, blb[j], bub[j]);
            let (_, rmax) = residual(&act, lo, hi);
            if !rmax.is_finite() {
                continue;
            }
            if cut_coefficient(vals, l, u, i, p, sign, coef, rmax) {
                out.coefficients += 1;
                s.acts.rebase_row(ri, vals, lb, ub, i);
            }
        }
        restore_logged(&mut s.lb0, &mut s.ub0, lb, ub, &mut s.log0);
        restore_logged(&mut s.lb1, &mut s.ub1, lb, ub, &mut s.log1);
    }
    out
}

/// Cover probing: in a one-sided row over binaries only whose activity with every
/// binary at its "bad" value (the one that raises the row) breaks the row, some
/// binary must take its good value. Every feasible point therefore lies in the union
/// of the boxes that probing each good value leaves, and the root box shrinks to
/// that union. On the planner's problems these rows are Σ κ1..4 ≤ 3 (the head is
/// in at least one region), and the union bounds each predicted state by the
/// regions it can be in. Returns the number of rows whose union tightened the box,
/// or None when the union is empty (infeasible).
#[allow(clippy::too_many_arguments)]
pub(crate) fn probe_covers(
    rows: Rows,
    lb: &mut [f64],
    ub: &mut [f64],
    is_int: &[bool],
    int_tol: f64,
    reach: Reach,
    s: &mut ProbeScratch,
) -> Option<usize> {
    let Rows { index: ri, vals, l, u } = rows;
    let mut count = 0;
    s.lb0.copy_from_slice(lb);
    s.ub0.copy_from_slice(ub);
    s.log0.clear();
    s.acts.compute(ri, vals, lb, ub);
    for i in 0..l.len() {
        let sign = match (l[i].is_finite(), u[i].is_finite()) {
            (false, true) => 1.0,
            (true, false) => -1.0,
            _ => continue,
        };
        let rhs = if sign > 0.0 { u[i] } else { -l[i] };
        // Activity with every free binary at its bad value; the row must be over
        // binaries (and fixed columns) only.
        let (mut worst, mut free, mut only_binaries) = (0.0, 0usize, true);
        for t in ri.row(i) {
            let (a, j) = (sign * vals[ri.pos[t]], ri.col[t]);
            if a == 0.0 {
                continue;
            }
            if lb[j] == ub[j] {
                worst += a * lb[j];
            } else if is_int[j] && lb[j] == 0.0 && ub[j] == 1.0 {
                worst += a.max(0.0);
                free += 1;
            } else {
                only_binaries = false;
                break;
            }
        }
        if !only_binaries || free < 2 || !(worst > rhs + 1e-9 * rhs.abs().max(1.0)) {
            continue;
        }
        // The union of the live cases' boxes can only be tighter than the box on
        // columns that every live case changed (elsewhere one case leaves the
        // box's own bounds in the union).
        let mut live = 0u32;
        for t in ri.row(i) {
            let (a, j) = (sign * vals[ri.pos[t]], ri.col[t]);
            if a == 0.0 || lb[j] == ub[j] {
                continue;
            }
            // The good value lowers the row.
            if a > 0.0 { s.ub0[j] = 0.0 } else { s.lb0[j] = 1.0 }
            s.log0.mark(j);
            s.acts.moved(ri, vals, j, (lb[j], ub[j]), (s.lb0[j], s.ub0[j]));
            let seed = Seed::Columns(core::slice::from_ref(&j));
            let probe = ProbeLog { log: &mut s.log0, acts: &mut s.acts };
            let dead = matches!(
                propagate(Rows { index: ri, vals, l, u }, &mut s.lb0, &mut s.ub0, is_int, int_tol, reach, &mut s.queue, seed, Some(probe)),
                Propagation::Infeasible
            );
            s.acts.restore(ri, &s.log0);
            if !dead {
                live += 1;
                for &k in &s.log0.cols {
                    if s.hits[k] == 0 {
                        s.hit_cols.push(k);
                        (s.union_lb[k], s.union_ub[k]) = (s.lb0[k], s.ub0[k]);
                    } else {
                        s.union_lb[k] = s.union_lb[k].min(s.lb0[k]);
                        s.union_ub[k] = s.union_ub[k].max(s.ub0[k]);
                    }
                    s.hits[k] += 1;
                }
            }
            restore_logged(&mut s.lb0, &mut s.ub0, lb, ub, &mut s.log0);
        }
        let mut tightened = false;
        for &k in &s.hit_cols {
            if s.hits[k] == live {
                let before = (lb[k], ub[k]);
                lb[k] = lb[k].max(s.union_lb[k]);
                ub[k] = ub[k].min(s.union_ub[k]);
                if (lb[k], ub[k]) != before {
                    tightened = true;
                    // The next row's cases start from the tightened box.
                    (s.lb0[k], s.ub0[k]) = (lb[k], ub[k]);
                    s.log0.mark(k);
                }
            }
            s.hits[k] = 0;
        }
        s.hit_cols.clear();
        s.acts.rebase(ri, vals, lb, ub, s.log0.cols.iter().copied());
        s.log0.clear();
        if live == 0 {
            return None;
        }
        count += usize::from(tightened);
    }
    Some(count)
}

/// Cut the coefficient `a` (sign-adjusted, at CSC position `p`) of a binary in
/// row i, seen as `r + a·y ≤ rhs`, where `rmax` bounds r on the points with the
/// value of y that relaxes the row (y = 1 for a < 0, y = 0 for a > 0):
/// * a < 0: at y = 1 the row only has to allow rmax, so a becomes min(0, rhs − rmax);
/// * a > 0: at y = 0 it only has to allow rmax, so a and rhs both drop by rhs − rmax.
///
/// A sliver of slack stays so that round-off never cuts a feasible point. Returns
/// whether it changed anything.
#[allow(clippy::too_many_arguments)]
fn cut_coefficient(vals: &mut [f64], l: &mut [f64], u: &mut [f64], i: usize, p: usize, sign: f64, a: f64, rmax: f64) -> bool {
    let rhs = if sign > 0.0 { u[i] } else { -l[i] };
    let scale = rhs.abs().max(a.abs()).max(1.0);
    let d = if a < 0.0 { (rhs - a) - rmax } else { rhs - rmax };
    if !(d > 1e-7 * scale) {
        return false;
    }
    let d = d * (1.0 - 1e-9);
    if a < 0.0 {
        vals[p] = sign * (a + d).min(0.0);
    } else {
        vals[p] = sign * (a - d);
        if sign > 0.0 { u[i] -= d } else { l[i] += d }
    }
    true
}

fn activity_signed(ri: &RowIndex, vals: &[f64], i: usize, lb: &[f64], ub: &[f64], sign: f64) -> Activity {
    let mut act = Activity::default();
    for t in ri.row(i) {
        let (a, j) = (sign * vals[ri.pos[t]], ri.col[t]);
        if a == 0.0 {
            continue;
        }
        let (lo, hi) = contribution(a, lb[j], ub[j]);
        if lo.is_finite() { act.min += lo } else { act.min_inf += 1 }
        if hi.is_finite() { act.max += hi } else { act.max_inf += 1 }
    }
    act
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::csc_from_triplets;

    #[test]
    fn propagation_fixes_an_implied_binary() {
        // x − 10 y ≤ 0 with x ≥ 1 forces y = 1.
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, -10.0)]).unwrap();
        let ri = RowIndex::new(&a);
        let (mut lb, mut ub) = (vec![1.0, 0.0], vec![5.0, 1.0]);
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &[f64::NEG_INFINITY], u: &[0.0] }, &mut lb, &mut ub, &[false, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(1), Seed::All, None);
        assert!(matches!(r, Propagation::Tightened(1)));
        assert_eq!((lb[1], ub[1]), (1.0, 1.0));
    }

    #[test]
    fn propagation_bounds_free_columns() {
        // A dynamics chain from a free initial state: x0 = 0.7, x1 − x0 − u = 0 with
        // u in [−0.1, 0.1] and x0, x1 free. Then −x1 + 0.5 y ≤ −0.75 (y binary)
        // forces y = 0 once x1 ≤ 0.8 is known.
        let trip = [(0, 0, 1.0), (1, 0, -1.0), (1, 1, 1.0), (1, 2, -1.0), (2, 1, -1.0), (2, 3, 0.5)];
        let a = csc_from_triplets(3, 4, &trip).unwrap();
        let ri = RowIndex::new(&a);
        let inf = f64::INFINITY;
        let (mut lb, mut ub) = (vec![-inf, -inf, -0.1, 0.0], vec![inf, inf, 0.1, 1.0]);
        let (l, u) = ([0.7, 0.0, -inf], [0.7, 0.0, -0.75]);
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &l, u: &u }, &mut lb, &mut ub, &[false, false, false, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(3), Seed::All, None);
        assert!(matches!(r, Propagation::Tightened(_)));
        assert!((lb[0] - 0.7).abs() < 1e-8 && (ub[0] - 0.7).abs() < 1e-8, "x0 in [{}, {}]", lb[0], ub[0]);
        // x1 ≤ 0.7 + 0.1 from the chain, x1 ≥ 0.75 from the last row.
        assert!((lb[1] - 0.75).abs() < 1e-8 && (ub[1] - 0.8).abs() < 1e-8, "x1 in [{}, {}]", lb[1], ub[1]);
        // 0.5 y ≤ x1 − 0.75 ≤ 0.05: y = 0.
        assert_eq!((lb[3], ub[3]), (0.0, 0.0));
    }

    #[test]
    fn propagation_proves_infeasibility() {
        // x + y ≥ 3 with binaries x, y.
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, 1.0)]).unwrap();
        let ri = RowIndex::new(&a);
        let (mut lb, mut ub) = (vec![0.0, 0.0], vec![1.0, 1.0]);
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &[3.0], u: &[f64::INFINITY] }, &mut lb, &mut ub, &[true, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(1), Seed::All, None);
        assert!(matches!(r, Propagation::Infeasible));
    }

    #[test]
    fn seed_rows_reach_stops_after_the_first_hop() {
        // A chain of integers x0 ≤ x1 ≤ x2 (rows x0 − x1 ≤ 0, x1 − x2 ≤ 0), all in
        // [0, 3], with x0 raised to 2: the seed's row lifts x1, the next hop x2.
        let trip = [(0, 0, 1.0), (0, 1, -1.0), (1, 1, 1.0), (1, 2, -1.0)];
        let a = csc_from_triplets(2, 3, &trip).unwrap();
        let ri = RowIndex::new(&a);
        let rows = Rows { index: &ri, vals: a.val(), l: &[f64::NEG_INFINITY; 2], u: &[0.0; 2] };
        let run = |reach| {
            let (mut lb, mut ub) = (vec![2.0, 0.0, 0.0], vec![3.0; 3]);
            let r = propagate(rows, &mut lb, &mut ub, &[true; 3], 1e-6, reach, &mut RowQueue::new(2), Seed::Columns(&[0]), None);
            assert!(matches!(r, Propagation::Tightened(_)));
            lb
        };
        assert_eq!(run(Reach::SeedRows), vec![2.0, 2.0, 0.0]);
        assert_eq!(run(Reach::Passes(1)), vec![2.0, 2.0, 2.0]);
    }

    /// Columns z, y, w: rows −z − 10y ≤ −3 (z ≥ 3 unless y), −z − 10w ≤ −5
    /// (z ≥ 5 unless w), y + w ≤ 1 (at most one row switched off); z in [0, 10].
    /// Whichever binary is 1, the other row holds, so z ≥ 3 always.
    /// A, row bounds l and u, column bounds lb and ub.
    type TestModel = (SparseColMat<usize, f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

    /// A random model for the probing properties: binaries and bounded or free
    /// continuous columns, one- and two-sided rows, some big-M-like entries.
    fn random_model(seed: u64, n: usize, m: usize) -> (TestModel, Vec<bool>) {
        let mut state = seed | 1;
        let mut unif = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let inf = f64::INFINITY;
        let is_int: Vec<bool> = (0..n).map(|_| unif() < 0.5).collect();
        let (mut lb, mut ub) = (vec![0.0; n], vec![1.0; n]);
        for j in (0..n).filter(|&j| !is_int[j]) {
            lb[j] = if unif() < 0.2 { -inf } else { -5.0 * unif() };
            ub[j] = if unif() < 0.2 { inf } else { 5.0 * unif() };
        }
        let mut trip = Vec::new();
        for i in 0..m {
            for j in 0..n {
                if unif() < 0.4 {
                    let a = if unif() < 0.2 { 10.0 } else { 3.0 * unif() } * if unif() < 0.5 { -1.0 } else { 1.0 };
                    trip.push((i, j, a));
                }
            }
        }
        let a = csc_from_triplets(m, n, &trip).unwrap();
        let (mut l, mut u) = (vec![-inf; m], vec![inf; m]);
        for i in 0..m {
            let c = 4.0 * unif() - 1.0;
            match (unif() * 3.0) as usize {
                0 => u[i] = c,
                1 => l[i] = c,
                _ => (l[i], u[i]) = (c - 2.0 * unif(), c),
            }
        }
        ((a, l, u, lb, ub), is_int)
    }

    proptest::proptest! {
        /// Between probes the scratch boxes are the root box and the logged
        /// activities are the root box's, summed afresh to round-off: a change
        /// that a probe did not log, or an activity it did not restore, would carry
        /// into the next probe.
        #[test]
        fn probes_leave_the_root_box_and_its_activities(seed in proptest::prelude::any::<u64>(), n in 2usize..12, m in 1usize..10) {
            let ((a, mut l, mut u, mut lb, mut ub), is_int) = random_model(seed, n, m);
            let ri = RowIndex::new(&a);
            let mut vals = a.val().to_vec();
            let ints: Vec<usize> = (0..n).filter(|&j| is_int[j]).collect();
            let mut s = ProbeScratch::new(n, m);
            let check = |s: &ProbeScratch, vals: &[f64], lb: &[f64], ub: &[f64], two: bool| -> Result<(), proptest::test_runner::TestCaseError> {
                proptest::prop_assert!(s.lb0 == lb && s.ub0 == ub, "box 0 is not the root box");
                proptest::prop_assert!(!two || (s.lb1 == lb && s.ub1 == ub), "box 1 is not the root box");
                proptest::prop_assert!(s.log0.cols.is_empty() && s.log1.cols.is_empty() && s.hit_cols.is_empty());
                proptest::prop_assert!(s.log0.marked.iter().chain(&s.log1.marked).all(|&v| !v) && s.hits.iter().all(|&h| h == 0));
                for i in 0..m {
                    let (cur, base, fresh) = (s.acts.cur[i], s.acts.base[i], activity(&ri, vals, i, lb, ub));
                    proptest::prop_assert!((cur.min_inf, cur.max_inf) == (fresh.min_inf, fresh.max_inf), "row {}: infinite counts", i);
                    proptest::prop_assert!((cur.min, cur.max) == (base.min, base.max), "row {}: not restored", i);
                    let tol = 1e-9 * (1.0 + fresh.min.abs().max(fresh.max.abs()));
                    proptest::prop_assert!((cur.min - fresh.min).abs() <= tol && (cur.max - fresh.max).abs() <= tol, "row {}: {:?} vs {:?}", i, cur, fresh);
                }
                Ok(())
            };
            let rows = Rows { index: &ri, vals: &vals, l: &l, u: &u };
            if probe_covers(rows, &mut lb, &mut ub, &is_int, 1e-6, Reach::SeedRows, &mut s).is_some() {
                check(&s, &vals, &lb, &ub, false)?;
                let r = probe_binaries(&a, &ri, &mut vals, &mut l, &mut u, &mut lb, &mut ub, &is_int, &ints, 1e-6, Reach::Passes(4), &mut s);
                if !r.infeasible {
                    check(&s, &vals, &lb, &ub, true)?;
                }
            }
        }
    }

    fn two_regions() -> TestModel {
        let trip = [(0, 0, -1.0), (0, 1, -10.0), (1, 0, -1.0), (1, 2, -10.0), (2, 1, 1.0), (2, 2, 1.0)];
        let a = csc_from_triplets(3, 3, &trip).unwrap();
        (a, vec![f64::NEG_INFINITY; 3], vec![-3.0, -5.0, 1.0], vec![0.0; 3], vec![10.0, 1.0, 1.0])
    }

    #[test]
    fn probing_cuts_a_big_m_to_what_the_other_region_implies() {
        let (a, mut l, mut u, mut lb, mut ub) = two_regions();
        let ri = RowIndex::new(&a);
        let mut vals = a.val().to_vec();
        let is_int = [false, true, true];
        let mut s = ProbeScratch::new(3, l.len());
        let r = probe_binaries(&a, &ri, &mut vals, &mut l, &mut u, &mut lb, &mut ub, &is_int, &[1, 2], 1e-6, Reach::Passes(4), &mut s);
        assert!(!r.infeasible && r.fixed == 0);
        // y = 1 forces w = 0, so z ≥ 5 and row 0 needs no big-M at all: z ≥ 3.
        let y_in_row0 = a.symbolic().col_ptr()[1];
        assert_eq!(vals[y_in_row0], 0.0);
        // w = 1 forces y = 0, so z ≥ 3: row 1's big-M shrinks from 10 to 2.
        let w_in_row1 = a.symbolic().col_ptr()[2];
        assert!((vals[w_in_row1] + 2.0).abs() < 1e-6, "{}", vals[w_in_row1]);
        // Both values of y leave z ≥ 3.
        assert!(lb[0] > 3.0 - 1e-6, "{}", lb[0]);
        // Every integer point keeps its feasibility: (z, y, w) = (3, 0, 1) and (5, 1, 0).
        for x in [[3.0, 0.0, 1.0], [5.0, 1.0, 0.0]] {
            for i in 0..3 {
                let act: f64 = ri.row(i).map(|t| vals[ri.pos[t]] * x[ri.col[t]]).sum();
                assert!(act <= u[i] + 1e-9 && act >= l[i] - 1e-9, "row {i} cuts {x:?}");
            }
        }
    }

    #[test]
    fn cover_probing_bounds_by_the_union_of_the_cases() {
        let (a, l, u, mut lb, mut ub) = two_regions();
        let ri = RowIndex::new(&a);
        let mut s = ProbeScratch::new(3, l.len());
        let r = probe_covers(Rows { index: &ri, vals: a.val(), l: &l, u: &u }, &mut lb, &mut ub, &[false, true, true], 1e-6, Reach::SeedRows, &mut s);
        assert_eq!(r, Some(1));
        // y + w ≤ 1: y = 0 (z ≥ 3) or w = 0 (z ≥ 5).
        assert!(lb[0] > 3.0 - 1e-6 && lb[0] < 3.0 + 1e-6, "{}", lb[0]);
        // With z ≤ 2 neither case is possible.
        let (mut lb, mut ub) = (vec![0.0; 3], vec![2.0, 1.0, 1.0]);
        assert_eq!(probe_covers(Rows { index: &ri, vals: a.val(), l: &l, u: &u }, &mut lb, &mut ub, &[false, true, true], 1e-6, Reach::SeedRows, &mut s), None);
    }

    #[test]
    fn big_m_shrinks_to_what_the_bounds_allow() {
        // x − 100 y ≤ 2 with x ≤ 5: M = 3 suffices (x − 3y ≤ 2).
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, -100.0)]).unwrap();
        let ri = RowIndex::new(&a);
        let mut vals = a.val().to_vec();
        let (mut l, mut u) = (vec![f64::NEG_INFINITY], vec![2.0]);
        let n = tighten_big_m(&ri, &mut vals, &mut l, &mut u, &[0.0, 0.0], &[5.0, 1.0], &[false, true]);
        assert_eq!(n, 1);
        assert!((vals[1] + 3.0).abs() < 1e-6, "{}", vals[1]);
        // Positive coefficient in a ≥ row: x + 50 y ≥ 1 with x ≥ −2 (x + 3y ≥ 1).
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, 50.0)]).unwrap();
        let ri = RowIndex::new(&a);
        let mut vals = a.val().to_vec();
        let (mut l, mut u) = (vec![1.0], vec![f64::INFINITY]);
        tighten_big_m(&ri, &mut vals, &mut l, &mut u, &[-2.0, 0.0], &[10.0, 1.0], &[false, true]);
        assert!((vals[1] - 3.0).abs() < 1e-6, "{}", vals[1]);
        assert_eq!(l[0], 1.0);
    }
}
