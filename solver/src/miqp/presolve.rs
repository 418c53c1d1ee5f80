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

/// Tighten `lb`/`ub` from the rows `l ≤ Ax ≤ u`, visiting only rows that hold a
/// column whose bound changed (starting from `seed`), as far as `reach` lets
/// propagation go. Integer bounds are rounded inward. Continuous bounds
/// are tightened with a small outward safety margin: they serve the big-M
/// tightening and are never imposed on the QP.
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
        let mut act = activity(ri, vals, i, lb, ub);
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
                act.replace((lo, hi), contribution(a, lb[j], ub[j]));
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

/// Scratch boxes of the probes, sized at setup.
#[derive(Debug, Clone)]
pub(crate) struct ProbeScratch {
    lb0: Vec<f64>,
    ub0: Vec<f64>,
    lb1: Vec<f64>,
    ub1: Vec<f64>,
    queue: RowQueue,
}

impl ProbeScratch {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self { lb0: vec![0.0; n], ub0: vec![0.0; n], lb1: vec![0.0; n], ub1: vec![0.0; n], queue: RowQueue::new(m) }
    }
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
    for &j in ints {
        if lb[j] != 0.0 || ub[j] != 1.0 {
            continue;
        }
        s.lb0.copy_from_slice(lb);
        s.ub0.copy_from_slice(ub);
        s.ub0[j] = 0.0;
        let seed = Seed::Columns(core::slice::from_ref(&j));
        let dead0 = matches!(propagate(Rows { index: ri, vals, l, u }, &mut s.lb0, &mut s.ub0, is_int, int_tol, reach, &mut s.queue, seed), Propagation::Infeasible);
        s.lb1.copy_from_slice(lb);
        s.ub1.copy_from_slice(ub);
        s.lb1[j] = 1.0;
        let dead1 = matches!(propagate(Rows { index: ri, vals, l, u }, &mut s.lb1, &mut s.ub1, is_int, int_tol, reach, &mut s.queue, seed), Propagation::Infeasible);
        match (dead0, dead1) {
            (true, true) => {
                out.infeasible = true;
                return out;
            }
            (true, false) | (false, true) => {
                let (slb, sub) = if dead0 { (&s.lb1, &s.ub1) } else { (&s.lb0, &s.ub0) };
                lb.copy_from_slice(slb);
                ub.copy_from_slice(sub);
                out.fixed += 1;
                continue;
            }
            (false, false) => {}
        }
        for k in 0..lb.len() {
            lb[k] = lb[k].max(s.lb0[k].min(s.lb1[k]));
            ub[k] = ub[k].min(s.ub0[k].max(s.ub1[k]));
        }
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
            out.coefficients += usize::from(cut_coefficient(vals, l, u, i, p, sign, coef, rmax));
        }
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
        s.lb1.iter_mut().for_each(|v| *v = f64::INFINITY);
        s.ub1.iter_mut().for_each(|v| *v = f64::NEG_INFINITY);
        let mut any = false;
        for t in ri.row(i) {
            let (a, j) = (sign * vals[ri.pos[t]], ri.col[t]);
            if a == 0.0 || lb[j] == ub[j] {
                continue;
            }
            s.lb0.copy_from_slice(lb);
            s.ub0.copy_from_slice(ub);
            // The good value lowers the row.
            if a > 0.0 { s.ub0[j] = 0.0 } else { s.lb0[j] = 1.0 }
            let seed = Seed::Columns(core::slice::from_ref(&j));
            if matches!(propagate(Rows { index: ri, vals, l, u }, &mut s.lb0, &mut s.ub0, is_int, int_tol, reach, &mut s.queue, seed), Propagation::Infeasible) {
                continue;
            }
            any = true;
            for k in 0..lb.len() {
                s.lb1[k] = s.lb1[k].min(s.lb0[k]);
                s.ub1[k] = s.ub1[k].max(s.ub0[k]);
            }
        }
        if !any {
            return None;
        }
        let mut tightened = false;
        for k in 0..lb.len() {
            if s.lb1[k] > lb[k] {
                lb[k] = s.lb1[k];
                tightened = true;
            }
            if s.ub1[k] < ub[k] {
                ub[k] = s.ub1[k];
                tightened = true;
            }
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
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &[f64::NEG_INFINITY], u: &[0.0] }, &mut lb, &mut ub, &[false, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(1), Seed::All);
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
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &l, u: &u }, &mut lb, &mut ub, &[false, false, false, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(3), Seed::All);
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
        let r = propagate(Rows { index: &ri, vals: a.val(), l: &[3.0], u: &[f64::INFINITY] }, &mut lb, &mut ub, &[true, true], 1e-6, Reach::Passes(5), &mut RowQueue::new(1), Seed::All);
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
            let r = propagate(rows, &mut lb, &mut ub, &[true; 3], 1e-6, reach, &mut RowQueue::new(2), Seed::Columns(&[0]));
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
