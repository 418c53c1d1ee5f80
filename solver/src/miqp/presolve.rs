//! Root presolve: bound propagation over the rows (which fixes the integers the
//! bounds imply) and big-M coefficient tightening. Both keep the set of integer
//! feasible points: propagation only removes points that break a row, and a
//! tightened coefficient cuts only relaxation points (fractional binaries).

use alloc::vec;
use alloc::vec::Vec;
use faer::sparse::SparseColMat;

/// A by-row view of A's pattern that points into the CSC value array, so the
/// values can change (same pattern) without rebuilding it.
#[derive(Debug, Clone)]
pub(crate) struct RowIndex {
    start: Vec<usize>,
    col: Vec<usize>,
    pos: Vec<usize>,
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
        Self { start, col, pos }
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

/// Outcome of propagation.
pub(crate) enum Propagation {
    /// Number of integer bounds tightened.
    Tightened(usize),
    /// Some variable's bounds crossed: no integer feasible point exists.
    Infeasible,
}

/// Tighten `lb`/`ub` from the rows `l ≤ Ax ≤ u` until nothing changes (or `passes`
/// rounds). Integer bounds are rounded inward. Continuous bounds are tightened with
/// a small outward safety margin: they serve the big-M tightening and are never
/// imposed on the QP.
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate(
    ri: &RowIndex,
    vals: &[f64],
    l: &[f64],
    u: &[f64],
    lb: &mut [f64],
    ub: &mut [f64],
    is_int: &[bool],
    int_tol: f64,
    passes: usize,
) -> Propagation {
    let m = l.len();
    let mut tightened = 0usize;
    for _ in 0..passes {
        let mut changed = false;
        for i in 0..m {
            if l[i] == f64::NEG_INFINITY && u[i] == f64::INFINITY {
                continue;
            }
            // Recomputed only after a change: the box changes as we go.
            let mut act = activity(ri, vals, i, lb, ub);
            for t in ri.row(i) {
                let (a, j) = (vals[ri.pos[t]], ri.col[t]);
                if a == 0.0 {
                    continue;
                }
                let (old_lo, old_hi) = (lb[j], ub[j]);
                let (lo, hi) = contribution(a, lb[j], ub[j]);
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
                        changed = true;
                    }
                    if c_hi < ub[j] {
                        ub[j] = c_hi;
                        tightened += 1;
                        changed = true;
                    }
                } else {
                    // Only changes that matter, with a margin against round-off.
                    let margin = |v: f64| 1e-9 * v.abs().max(1.0);
                    if new_lo.is_finite() && new_lo - margin(new_lo) > lb[j] + 1e-7 * lb[j].abs().max(1.0) {
                        lb[j] = new_lo - margin(new_lo);
                        changed = true;
                    }
                    if new_hi.is_finite() && new_hi + margin(new_hi) < ub[j] - 1e-7 * ub[j].abs().max(1.0) {
                        ub[j] = new_hi + margin(new_hi);
                        changed = true;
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
                    act = activity(ri, vals, i, lb, ub);
                }
            }
        }
        if !changed {
            break;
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
            let rhs = if sign > 0.0 { u[i] } else { -l[i] };
            let scale = rhs.abs().max(a.abs()).max(1.0);
            if a < 0.0 {
                let d = (rhs - a) - rmax;
                if d > 1e-7 * scale {
                    // Keep a sliver of slack so round-off never cuts a feasible point.
                    let new_a = (a + d * (1.0 - 1e-9)).min(0.0);
                    vals[p] = sign * new_a;
                    count += 1;
                }
            } else {
                let d = rhs - rmax;
                if d > 1e-7 * scale {
                    let d = d * (1.0 - 1e-9);
                    vals[p] = sign * (a - d);
                    if sign > 0.0 { u[i] -= d } else { l[i] += d }
                    count += 1;
                }
            }
        }
    }
    count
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
        let r = propagate(&ri, a.val(), &[f64::NEG_INFINITY], &[0.0], &mut lb, &mut ub, &[false, true], 1e-6, 5);
        assert!(matches!(r, Propagation::Tightened(1)));
        assert_eq!((lb[1], ub[1]), (1.0, 1.0));
    }

    #[test]
    fn propagation_proves_infeasibility() {
        // x + y ≥ 3 with binaries x, y.
        let a = csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, 1.0)]).unwrap();
        let ri = RowIndex::new(&a);
        let (mut lb, mut ub) = (vec![0.0, 0.0], vec![1.0, 1.0]);
        let r = propagate(&ri, a.val(), &[3.0], &[f64::INFINITY], &mut lb, &mut ub, &[true, true], 1e-6, 5);
        assert!(matches!(r, Propagation::Infeasible));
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
