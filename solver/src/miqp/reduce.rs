//! Equality elimination: `x = T y + t` with `y` the columns that stay.
//!
//! The planner's MIQP carries its dynamics, its initial state and the W definition as
//! equality rows over state variables (about 100 of 250 columns). In a dual
//! active-set method every equality sits in every working set, so each node pays for
//! them in the Gram factor and in the dense `H⁻¹`. Eliminating them once, at setup,
//! gives the condensed problem the paper writes (in U, κ, W): fewer columns, and
//! working sets that hold only the active inequalities.
//!
//! Pivots are chosen among continuous columns only (integers must stay variables), by
//! Gauss–Jordan elimination with full pivoting. Equality rows without a pivot
//! (dependent, or over integers only) stay as rows. Bounds of eliminated columns
//! become rows of the reduced problem.
//!
//! Only the right-hand sides and q enter `t` and the reduced vector data, so an MPC
//! sample (new initial state, new references) costs a few dense products; a change
//! of the equality rows' coefficients or of P refactors the elimination.

use alloc::vec;
use alloc::vec::Vec;

use crate::problem::csc_from_triplets;
use crate::{Error, QpProblem, VarKind};

const NONE: usize = usize::MAX;
/// A pivot below this (relative to the row's largest entry) leaves the row in place.
const PIVOT_TOL: f64 = 1e-9;

/// The elimination and the reduced problem it produces.
#[derive(Debug, Clone)]
pub(crate) struct Elimination {
    n: usize,
    /// Reduced column of each original column (NONE if eliminated).
    red_of: Vec<usize>,
    /// Original column of each reduced column.
    orig_of: Vec<usize>,
    /// Eliminated columns, and for each its pivot row.
    basic: Vec<usize>,
    piv_row: Vec<usize>,
    /// x_B = F f_piv − G y, both dense row-major: G is |B|×nr, F is |B|×|B| and
    /// maps the right-hand sides of the pivot rows (in `piv_row` order).
    g: Vec<f64>,
    f: Vec<f64>,
    /// Original rows kept as rows (inequalities and dependent equalities).
    kept_rows: Vec<usize>,
    /// Eliminated columns with a finite bound, which become rows.
    bound_rows: Vec<usize>,
    /// t (length n): x at y = 0.
    t: Vec<f64>,
    /// The reduced problem; its A rows are `kept_rows` then `bound_rows`. Its c0 is
    /// the whole constant, f(t).
    pub(crate) reduced: QpProblem,
    /// Position in `basic` of each original column (NONE if kept).
    basic_pos: Vec<usize>,
    /// Reduced row of each original row (NONE for pivot rows).
    kept_of: Vec<usize>,
    /// CSC positions of the equality pivot rows' entries, and their values at setup.
    eq_pos: Vec<usize>,
    eq_vals: Vec<f64>,
    /// P and A values the reduced matrices were last computed from.
    last_p: Vec<f64>,
    last_a: Vec<f64>,
    first: bool,
    /// The reduced patterns (copies, so values can be written while reading them).
    rp_cp: Vec<usize>,
    rp_ri: Vec<usize>,
    ra_cp: Vec<usize>,
    ra_ri: Vec<usize>,
    /// Scratch: P T (n × nr), P_r dense (nr × nr), A_r dense rows (kept × nr).
    pt: Vec<f64>,
    pr: Vec<f64>,
    ar: Vec<f64>,
    /// Kept rows whose A values changed since the last refresh (only they are
    /// multiplied by T again).
    row_dirty: Vec<bool>,
    shift: Vec<f64>,
    tmp_n: Vec<f64>,
}

/// Which reduced matrices a refresh changed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Changed {
    pub p: bool,
    pub a: bool,
}

impl Elimination {
    /// Eliminate the equality rows of `p` (with `a_vals` as A's values and `l`, `u`
    /// as its row bounds); with `enable` false, or nothing to eliminate, the identity.
    pub(crate) fn new(p: &QpProblem, a_vals: &[f64], l: &[f64], u: &[f64], enable: bool) -> Result<Self, Error> {
        let (n, m) = (p.n(), p.m());
        let eq: Vec<usize> = if enable { (0..m).filter(|&i| l[i] == u[i] && l[i].is_finite()).collect() } else { Vec::new() };
        // Dense [E | I] over the equality rows.
        let r = eq.len();
        let w = n + r;
        let mut e = vec![0.0; r * w];
        let mut row_of = vec![NONE; m];
        for (k, &i) in eq.iter().enumerate() {
            row_of[i] = k;
            e[k * w + n + k] = 1.0;
        }
        let (cp, ri) = (p.a.symbolic().col_ptr(), p.a.symbolic().row_idx());
        for j in 0..n {
            for q in cp[j]..cp[j + 1] {
                let k = row_of[ri[q]];
                if k != NONE {
                    e[k * w + j] += a_vals[q];
                }
            }
        }
        let row_scale: Vec<f64> = (0..r).map(|k| e[k * w..k * w + n].iter().fold(0.0f64, |a, v| a.max(v.abs()))).collect();
        let mut row_done = vec![false; r];
        let mut col_done = vec![false; n];
        let mut basic = Vec::new();
        let mut piv_k = Vec::new();
        // Nonzero columns of the pivot row: the updates touch only those (the
        // equality rows stay sparse; updating all n + r columns took most of a
        // cold solve's setup on Example 1).
        let mut nz = Vec::with_capacity(w);
        // Full pivoting over continuous, unpivoted columns and unpivoted rows: the
        // largest |e_kj| / scale_k, the first in row-major order on ties. Each row
        // keeps its best candidate; a step searches again only the rows it changed
        // and those whose candidate column it pivoted (same choice, O(r·n) less).
        let row_best = |e: &[f64], k: usize, col_done: &[bool]| -> (f64, usize) {
            let mut best = (0.0, NONE);
            if row_scale[k] == 0.0 {
                return best;
            }
            for j in 0..n {
                let a = e[k * w + j];
                if a == 0.0 || col_done[j] || p.kinds[j] == VarKind::Integer {
                    continue;
                }
                let v = (a / row_scale[k]).abs();
                if v > best.0 {
                    best = (v, j);
                }
            }
            best
        };
        let mut cand: Vec<(f64, usize)> = (0..r).map(|k| row_best(&e, k, &col_done)).collect();
        loop {
            let (mut bk, mut bj, mut bv) = (NONE, NONE, 0.0);
            for k in 0..r {
                let (v, j) = cand[k];
                if !row_done[k] && j != NONE && v > bv {
                    (bk, bj, bv) = (k, j, v);
                }
            }
            if bk == NONE || bv < PIVOT_TOL {
                break;
            }
            let piv = e[bk * w + bj];
            nz.clear();
            for c in 0..w {
                if e[bk * w + c] != 0.0 {
                    e[bk * w + c] /= piv;
                    nz.push(c);
                }
            }
            row_done[bk] = true;
            col_done[bj] = true;
            for k in 0..r {
                if k == bk {
                    continue;
                }
                let factor = e[k * w + bj];
                if factor != 0.0 {
                    for &c in &nz {
                        e[k * w + c] -= factor * e[bk * w + c];
                    }
                    e[k * w + bj] = 0.0;
                }
                if !row_done[k] && (factor != 0.0 || cand[k].1 == bj) {
                    cand[k] = row_best(&e, k, &col_done);
                }
            }
            basic.push(bj);
            piv_k.push(bk);
        }
        let mut red_of = vec![NONE; n];
        let mut orig_of = Vec::new();
        for j in 0..n {
            if !col_done[j] {
                red_of[j] = orig_of.len();
                orig_of.push(j);
            }
        }
        let nr = orig_of.len();
        let nb = basic.len();
        // Row k of the reduced tableau: x_bj + Σ_N e_kj x_j = Σ_r e_k,n+r f_r.
        let mut g = vec![0.0; nb * nr];
        let mut f = vec![0.0; nb * nb];
        for (b, &k) in piv_k.iter().enumerate() {
            for (c, &j) in orig_of.iter().enumerate() {
                g[b * nr + c] = e[k * w + j];
            }
            for (b2, &k2) in piv_k.iter().enumerate() {
                f[b * nb + b2] = e[k * w + n + k2];
            }
        }
        // Dependent equality rows: consistent ones would be implied, but checking that
        // needs f; keep them all as rows.
        let piv_row: Vec<usize> = piv_k.iter().map(|&k| eq[k]).collect();
        let mut is_piv = vec![false; m];
        for &i in &piv_row {
            is_piv[i] = true;
        }
        let kept_rows: Vec<usize> = (0..m).filter(|&i| !is_piv[i]).collect();
        let bound_rows: Vec<usize> = basic.iter().copied().filter(|&j| p.lb[j].is_finite() || p.ub[j].is_finite()).collect();
        let mut basic_pos = vec![NONE; n];
        for (b, &j) in basic.iter().enumerate() {
            basic_pos[j] = b;
        }
        let mut kept_of = vec![NONE; m];
        for (rr, &i) in kept_rows.iter().enumerate() {
            kept_of[i] = rr;
        }
        let mut eq_pos = Vec::new();
        for j in 0..n {
            for q in cp[j]..cp[j + 1] {
                if is_piv[ri[q]] {
                    eq_pos.push(q);
                }
            }
        }
        let eq_vals = eq_pos.iter().map(|&q| a_vals[q]).collect();
        let kept = kept_rows.len();
        let mut s = Self {
            n,
            red_of,
            orig_of,
            basic,
            piv_row,
            g,
            f,
            kept_rows,
            bound_rows,
            t: vec![0.0; n],
            reduced: p.clone(),
            basic_pos,
            kept_of,
            eq_pos,
            eq_vals,
            last_p: p.p.val().to_vec(),
            last_a: a_vals.to_vec(),
            first: true,
            rp_cp: Vec::new(),
            rp_ri: Vec::new(),
            ra_cp: Vec::new(),
            ra_ri: Vec::new(),
            pt: vec![0.0; n * nr],
            pr: vec![0.0; nr * nr],
            ar: vec![0.0; kept * nr],
            row_dirty: vec![true; kept],
            shift: vec![0.0; kept],
            tmp_n: vec![0.0; n],
        };
        s.reduced = s.build_pattern(p)?;
        s.rp_cp = s.reduced.p.symbolic().col_ptr().to_vec();
        s.rp_ri = s.reduced.p.symbolic().row_idx().to_vec();
        s.ra_cp = s.reduced.a.symbolic().col_ptr().to_vec();
        s.ra_ri = s.reduced.a.symbolic().row_idx().to_vec();
        Ok(s)
    }

    pub(crate) fn nr(&self) -> usize {
        self.orig_of.len()
    }

    /// Reduced column of original column j (None if eliminated).
    pub(crate) fn reduced_col(&self, j: usize) -> Option<usize> {
        let r = self.red_of[j];
        (r != NONE).then_some(r)
    }

    /// The reduced problem with every structurally possible entry present (values
    /// filled by `refresh`).
    fn build_pattern(&mut self, p: &QpProblem) -> Result<QpProblem, Error> {
        let (n, nr, nb) = (self.n, self.nr(), self.basic.len());
        // Columns of T that row j touches: itself if kept, else G's nonzeros
        // (found once per row, not once per use).
        let mut t_ptr = Vec::with_capacity(n + 1);
        let mut t_idx = Vec::new();
        t_ptr.push(0);
        for j in 0..n {
            match self.red_of[j] {
                NONE => {
                    let b = self.basic_pos[j];
                    t_idx.extend((0..nr).filter(|&c| self.g[b * nr + c] != 0.0));
                }
                r => t_idx.push(r),
            }
            t_ptr.push(t_idx.len());
        }
        let t_cols = |j: usize, out: &mut Vec<usize>| {
            out.clear();
            out.extend_from_slice(&t_idx[t_ptr[j]..t_ptr[j + 1]]);
        };
        let mut cols = Vec::new();
        // P_r = Tᵀ P T: entry (c1, c2) can be nonzero when some P_ik links a row of
        // T touching c1 with one touching c2. Plus every diagonal (regularisation).
        let mut pmark = vec![false; nr * nr];
        let (cp, ri) = (p.p.symbolic().col_ptr(), p.p.symbolic().row_idx());
        let mut cols_k = Vec::new();
        for k in 0..n {
            t_cols(k, &mut cols_k);
            for q in cp[k]..cp[k + 1] {
                t_cols(ri[q], &mut cols);
                for &c1 in &cols {
                    for &c2 in &cols_k {
                        pmark[c1 * nr + c2] = true;
                        pmark[c2 * nr + c1] = true;
                    }
                }
            }
        }
        for c in 0..nr {
            pmark[c * nr + c] = true;
        }
        let mut ptrip = Vec::new();
        for c1 in 0..nr {
            for c2 in 0..nr {
                if pmark[c1 * nr + c2] {
                    ptrip.push((c1, c2, 0.0));
                }
            }
        }
        // A_r rows: kept rows (A_i T) then bound rows (T_j).
        let kept = self.kept_rows.len();
        let mr = kept + self.bound_rows.len();
        let mut atrip = Vec::new();
        let (acp, ari) = (p.a.symbolic().col_ptr(), p.a.symbolic().row_idx());
        let mut amark = vec![false; kept * nr];
        for j in 0..n {
            t_cols(j, &mut cols);
            for q in acp[j]..acp[j + 1] {
                let rr = self.kept_of[ari[q]];
                if rr != NONE {
                    for &c in &cols {
                        amark[rr * nr + c] = true;
                    }
                }
            }
        }
        for rr in 0..kept {
            for c in 0..nr {
                if amark[rr * nr + c] {
                    atrip.push((rr, c, 0.0));
                }
            }
        }
        for (bb, &j) in self.bound_rows.iter().enumerate() {
            t_cols(j, &mut cols);
            for &c in &cols {
                atrip.push((kept + bb, c, 0.0));
            }
        }
        let _ = nb;
        let kinds = self.orig_of.iter().map(|&j| p.kinds[j]).collect();
        Ok(QpProblem {
            p: csc_from_triplets(nr, nr, &ptrip)?,
            q: vec![0.0; nr],
            c0: 0.0,
            a: csc_from_triplets(mr, nr, &atrip)?,
            l: vec![0.0; mr],
            u: vec![0.0; mr],
            lb: self.orig_of.iter().map(|&j| p.lb[j]).collect(),
            ub: self.orig_of.iter().map(|&j| p.ub[j]).collect(),
            kinds,
        })
    }

    /// Fill the reduced problem's values from the current data: P and q of `p`, A
    /// values `a_vals`, row bounds `l`, `u`, column bounds `lb`, `ub`. Returns which
    /// reduced matrices changed, or None when the equality rows' coefficients changed
    /// or a value fell outside the reduced pattern (the caller rebuilds the
    /// elimination). No allocation.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn refresh(
        &mut self,
        p: &QpProblem,
        a_vals: &[f64],
        l: &[f64],
        u: &[f64],
        lb: &[f64],
        ub: &[f64],
    ) -> Option<Changed> {
        let (n, nr, nb) = (self.n, self.nr(), self.basic.len());
        // The elimination belongs to the equality rows' coefficients.
        for (t, &q) in self.eq_pos.iter().enumerate() {
            if a_vals[q] != self.eq_vals[t] {
                return None;
            }
        }
        let p_changed = p.p.val() != self.last_p.as_slice() || self.first;
        let a_changed = a_vals != self.last_a.as_slice() || self.first;
        if a_changed {
            // Presolve rewrites the big-M coefficients of some rows each solve.
            let all = self.first;
            self.row_dirty.iter_mut().for_each(|d| *d = all);
            let ari = p.a.symbolic().row_idx();
            for (q, (&new, &old)) in a_vals.iter().zip(&self.last_a).enumerate() {
                let rr = self.kept_of[ari[q]];
                if new != old && rr != NONE {
                    self.row_dirty[rr] = true;
                }
            }
        }
        self.first = false;
        // t: x_B = F f (y = 0), x_N = 0.
        self.t.iter_mut().for_each(|v| *v = 0.0);
        for b in 0..nb {
            let mut s = 0.0;
            for b2 in 0..nb {
                s += self.f[b * nb + b2] * l[self.piv_row[b2]];
            }
            self.t[self.basic[b]] = s;
        }
        // P t, and P T when P changed.
        self.tmp_n.iter_mut().for_each(|v| *v = 0.0);
        if p_changed {
            self.pt.iter_mut().for_each(|v| *v = 0.0);
        }
        let (cp, ri, pv) = (p.p.symbolic().col_ptr(), p.p.symbolic().row_idx(), p.p.val());
        for k in 0..n {
            let tk = self.t[k];
            for q in cp[k]..cp[k + 1] {
                let (i, v) = (ri[q], pv[q]);
                self.tmp_n[i] += v * tk;
                if p_changed {
                    match self.red_of[k] {
                        NONE => {
                            let b = self.basic_pos[k];
                            for c in 0..nr {
                                self.pt[i * nr + c] -= v * self.g[b * nr + c];
                            }
                        }
                        r => self.pt[i * nr + r] += v,
                    }
                }
            }
        }
        // q_r = Tᵀ(P t + q); c = c0 + qᵀt + ½ tᵀPt.
        let red = &mut self.reduced;
        let mut c = p.c0;
        for j in 0..n {
            c += self.t[j] * (p.q[j] + 0.5 * self.tmp_n[j]);
        }
        red.c0 = c;
        for cc in 0..nr {
            let j = self.orig_of[cc];
            let mut s = p.q[j] + self.tmp_n[j];
            for b in 0..nb {
                let jb = self.basic[b];
                s -= self.g[b * nr + cc] * (p.q[jb] + self.tmp_n[jb]);
            }
            red.q[cc] = s;
        }
        if p_changed {
            // P_r = Tᵀ (P T), dense, then symmetrised into the pattern. Row by row
            // of G (contiguous, and G's zeros skipped): T's rows are e_c for the
            // kept columns and −G_b for the basic ones.
            for c1 in 0..nr {
                let src = self.orig_of[c1] * nr;
                self.pr[c1 * nr..(c1 + 1) * nr].copy_from_slice(&self.pt[src..src + nr]);
            }
            for b in 0..nb {
                let src = self.basic[b] * nr;
                for c1 in 0..nr {
                    let gv = self.g[b * nr + c1];
                    if gv == 0.0 {
                        continue;
                    }
                    let (row, pt_b) = (&mut self.pr[c1 * nr..(c1 + 1) * nr], &self.pt[src..src + nr]);
                    for (r, v) in row.iter_mut().zip(pt_b) {
                        *r -= gv * v;
                    }
                }
            }
            let vals = red.p.val_mut();
            for c2 in 0..nr {
                for q in self.rp_cp[c2]..self.rp_cp[c2 + 1] {
                    let c1 = self.rp_ri[q];
                    vals[q] = 0.5 * (self.pr[c1 * nr + c2] + self.pr[c2 * nr + c1]);
                }
            }
            // Everything outside the pattern must be zero, or the pattern is stale.
            for c2 in 0..nr {
                for q in self.rp_cp[c2]..self.rp_cp[c2 + 1] {
                    self.pr[self.rp_ri[q] * nr + c2] = 0.0;
                }
            }
            if self.pr.iter().any(|v| *v != 0.0) {
                return None;
            }
            self.last_p.copy_from_slice(p.p.val());
        }
        // A_r: kept rows give A_i T (values only when A changed) and a shift A_i t.
        let kept = self.kept_rows.len();
        let (acp, ari) = (p.a.symbolic().col_ptr(), p.a.symbolic().row_idx());
        self.shift.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..n {
            for q in acp[j]..acp[j + 1] {
                let rr = self.kept_of[ari[q]];
                if rr == NONE {
                    continue;
                }
                let v = a_vals[q];
                self.shift[rr] += v * self.t[j];
                if a_changed && self.row_dirty[rr] {
                    match self.red_of[j] {
                        NONE => {
                            let b = self.basic_pos[j];
                            for c in 0..nr {
                                self.ar[rr * nr + c] -= v * self.g[b * nr + c];
                            }
                        }
                        r => self.ar[rr * nr + r] += v,
                    }
                }
            }
        }
        if a_changed {
            let vals = red.a.val_mut();
            for c in 0..nr {
                for q in self.ra_cp[c]..self.ra_cp[c + 1] {
                    let rr = self.ra_ri[q];
                    if rr >= kept {
                        vals[q] = -self.g[self.basic_pos[self.bound_rows[rr - kept]] * nr + c];
                    } else if self.row_dirty[rr] {
                        vals[q] = self.ar[rr * nr + c];
                        self.ar[rr * nr + c] = 0.0;
                    }
                }
            }
            let dirty = self.ar.chunks_exact(nr.max(1)).zip(&self.row_dirty).filter(|(_, &d)| d);
            if dirty.flat_map(|(row, _)| row).any(|v| *v != 0.0) {
                return None;
            }
            self.last_a.copy_from_slice(a_vals);
        }
        for (rr, &i) in self.kept_rows.iter().enumerate() {
            red.l[rr] = l[i] - self.shift[rr];
            red.u[rr] = u[i] - self.shift[rr];
        }
        for (bb, &j) in self.bound_rows.iter().enumerate() {
            red.l[kept + bb] = lb[j] - self.t[j];
            red.u[kept + bb] = ub[j] - self.t[j];
        }
        for (c, &j) in self.orig_of.iter().enumerate() {
            red.lb[c] = lb[j];
            red.ub[c] = ub[j];
        }
        Some(Changed { p: p_changed, a: a_changed })
    }

    /// x = T y + t.
    pub(crate) fn expand(&self, y: &[f64], x: &mut [f64]) {
        let nr = self.nr();
        for (c, &j) in self.orig_of.iter().enumerate() {
            x[j] = y[c];
        }
        for (b, &j) in self.basic.iter().enumerate() {
            let mut s = self.t[j];
            for c in 0..nr {
                s -= self.g[b * nr + c] * y[c];
            }
            x[j] = s;
        }
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eliminates_a_chain_and_keeps_the_objective() {
        // x1 = x0 + u, x2 = x1 + u (two equalities), cost x1² + x2² + u², x0 fixed by
        // an equality row too, bound x2 ≤ 5.
        let a = csc_from_triplets(
            3,
            4,
            &[(0, 1, 1.0), (0, 0, -1.0), (0, 3, -1.0), (1, 2, 1.0), (1, 1, -1.0), (1, 3, -1.0), (2, 0, 1.0)],
        )
        .unwrap();
        let p = csc_from_triplets(4, 4, &[(1, 1, 2.0), (2, 2, 2.0), (3, 3, 2.0)]).unwrap();
        let prob = QpProblem {
            p,
            q: vec![0.0; 4],
            c0: 0.0,
            a: a.clone(),
            l: vec![0.0, 0.0, 1.0],
            u: vec![0.0, 0.0, 1.0],
            lb: vec![f64::NEG_INFINITY; 4],
            ub: vec![f64::INFINITY, f64::INFINITY, 5.0, f64::INFINITY],
            kinds: vec![VarKind::Continuous; 4],
        };
        let mut e = Elimination::new(&prob, a.val(), &prob.l, &prob.u, true).unwrap();
        assert_eq!(e.nr(), 1, "three equalities on four columns leave one");
        assert!(e.refresh(&prob, a.val(), &prob.l, &prob.u, &prob.lb, &prob.ub).is_some());
        // f(y) on the reduced problem equals f(T y + t) on the original.
        for y in [-1.0, 0.0, 0.7] {
            let mut x = vec![0.0; 4];
            e.expand(&[y], &mut x);
            let red = &e.reduced;
            let pr = red.p.to_dense()[(0, 0)];
            let fr = 0.5 * pr * y * y + red.q[0] * y + red.c0;
            assert!((fr - prob.objective(&x)).abs() < 1e-12, "{fr} vs {}", prob.objective(&x));
            // The equalities hold at the expanded point.
            let mut ax = vec![0.0; 3];
            crate::problem::csc_matvec(&a, &x, &mut ax);
            for i in 0..3 {
                assert!((ax[i] - prob.l[i]).abs() < 1e-12);
            }
        }
        // The bound x2 ≤ 5 survives: as a row if x2 was eliminated, else as a bound.
        let rows = e.reduced.u.iter().filter(|v| v.is_finite()).count();
        let bounds = e.reduced.ub.iter().filter(|v| v.is_finite()).count();
        assert_eq!(rows + bounds, 1);
    }
}
