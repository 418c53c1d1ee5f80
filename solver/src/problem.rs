//! The problem data: `minimise ½xᵀPx + qᵀx + c0  s.t.  l ≤ Ax ≤ u, lb ≤ x ≤ ub`.

use alloc::vec::Vec;
use faer::sparse::{SparseColMat, Triplet};

use crate::Error;

/// How a column may take values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VarKind {
    #[default]
    Continuous,
    /// Integer-valued within its bounds (a binary is an integer with bounds [0, 1]).
    Integer,
}

/// A (MI)QP in the form above. `P` holds **both triangles** (it must be symmetric);
/// `±inf` bounds are allowed and `l[i] == u[i]` is an equality.
///
/// Fields are public so that readers can build it; [`QpProblem::validate`] checks it
/// and every solver calls that before touching the data.
#[derive(Debug, Clone)]
pub struct QpProblem {
    /// n×n, symmetric, positive semidefinite.
    pub p: SparseColMat<usize, f64>,
    pub q: Vec<f64>,
    /// Objective constant.
    pub c0: f64,
    /// m×n.
    pub a: SparseColMat<usize, f64>,
    pub l: Vec<f64>,
    pub u: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    /// One per column.
    pub kinds: Vec<VarKind>,
}

/// Build a sparse matrix from `(row, col, value)` triplets; duplicates are summed.
pub fn csc_from_triplets(
    nrows: usize,
    ncols: usize,
    entries: &[(usize, usize, f64)],
) -> Result<SparseColMat<usize, f64>, Error> {
    for &(r, c, v) in entries {
        if r >= nrows {
            return Err(Error::DimensionMismatch { what: "triplet row index", expected: nrows, found: r });
        }
        if c >= ncols {
            return Err(Error::DimensionMismatch { what: "triplet column index", expected: ncols, found: c });
        }
        if !v.is_finite() {
            return Err(Error::NonFinite { what: "matrix entry", index: r * ncols + c, value: v });
        }
    }
    let trip: Vec<Triplet<usize, usize, f64>> =
        entries.iter().map(|&(r, c, v)| Triplet::new(r, c, v)).collect();
    SparseColMat::try_new_from_triplets(nrows, ncols, &trip)
        .map_err(|_| Error::DimensionMismatch { what: "sparse matrix (too many entries)", expected: 0, found: entries.len() })
}

impl QpProblem {
    /// A problem with the given data and all columns continuous. Validated.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        p: SparseColMat<usize, f64>,
        q: Vec<f64>,
        c0: f64,
        a: SparseColMat<usize, f64>,
        l: Vec<f64>,
        u: Vec<f64>,
        lb: Vec<f64>,
        ub: Vec<f64>,
    ) -> Result<Self, Error> {
        let n = q.len();
        let prob = Self { p, q, c0, a, l, u, lb, ub, kinds: alloc::vec![VarKind::Continuous; n] };
        prob.validate()?;
        Ok(prob)
    }

    /// Number of columns.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.l.len()
    }

    /// Number of integer columns.
    pub fn num_integers(&self) -> usize {
        self.kinds.iter().filter(|k| **k == VarKind::Integer).count()
    }

    /// ½xᵀPx + qᵀx + c0. No allocation (solvers call it after every solve).
    pub fn objective(&self, x: &[f64]) -> f64 {
        let (cp, ri, val) = (self.p.symbolic().col_ptr(), self.p.symbolic().row_idx(), self.p.val());
        let mut f = self.c0;
        for j in 0..self.n() {
            let px_j: f64 = (cp[j]..cp[j + 1]).map(|k| val[k] * x[ri[k]]).sum();
            f += x[j] * (0.5 * px_j + self.q[j]);
        }
        f
    }

    /// Replace any of the bounds after checking lengths, NaN and order against the
    /// bounds that will result; nothing changes on `Err`. No allocation (solvers call
    /// it every MPC sample).
    pub(crate) fn replace_bounds(
        &mut self,
        l: Option<&[f64]>,
        u: Option<&[f64]>,
        lb: Option<&[f64]>,
        ub: Option<&[f64]>,
    ) -> Result<(), Error> {
        let (n, m) = (self.n(), self.m());
        for (what, v, len) in [("l", l, m), ("u", u, m), ("lb", lb, n), ("ub", ub, n)] {
            if let Some(v) = v {
                if v.len() != len {
                    return Err(Error::DimensionMismatch { what, expected: len, found: v.len() });
                }
                if let Some(index) = v.iter().position(|t| t.is_nan()) {
                    return Err(Error::NonFinite { what, index, value: v[index] });
                }
            }
        }
        let pick = |new: Option<&[f64]>, old: &[f64], i: usize| new.map_or(old[i], |v| v[i]);
        let at = |e: Error, index: usize| match e {
            Error::InvalidBounds { what, lower, upper, .. } => Error::InvalidBounds { what, index, lower, upper },
            other => other,
        };
        // Only pairs with a new side can have become inconsistent.
        if l.is_some() || u.is_some() {
            for i in 0..m {
                let (lo, hi) = (pick(l, &self.l, i), pick(u, &self.u, i));
                check_bounds("row bounds l/u", &[lo], &[hi]).map_err(|e| at(e, i))?;
            }
        }
        if lb.is_some() || ub.is_some() {
            for j in 0..n {
                let (lo, hi) = (pick(lb, &self.lb, j), pick(ub, &self.ub, j));
                check_bounds("variable bounds lb/ub", &[lo], &[hi]).map_err(|e| at(e, j))?;
            }
        }
        for (src, dst) in [(l, &mut self.l), (u, &mut self.u), (lb, &mut self.lb), (ub, &mut self.ub)] {
            if let Some(v) = src {
                dst.copy_from_slice(v);
            }
        }
        Ok(())
    }

    /// Check dimensions, finiteness, bound order and symmetry of P.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.n();
        let m = self.m();
        let dim = |what, expected, found| {
            if expected == found { Ok(()) } else { Err(Error::DimensionMismatch { what, expected, found }) }
        };
        dim("P rows", n, self.p.nrows())?;
        dim("P columns", n, self.p.ncols())?;
        dim("A columns", n, self.a.ncols())?;
        dim("A rows", m, self.a.nrows())?;
        dim("u", m, self.u.len())?;
        dim("lb", n, self.lb.len())?;
        dim("ub", n, self.ub.len())?;
        dim("kinds", n, self.kinds.len())?;
        finite("q", &self.q)?;
        finite("c0", core::slice::from_ref(&self.c0))?;
        finite("P", self.p.val())?;
        finite("A", self.a.val())?;
        check_bounds("row bounds l/u", &self.l, &self.u)?;
        check_bounds("variable bounds lb/ub", &self.lb, &self.ub)?;
        check_symmetric(&self.p)
    }
}

fn finite(what: &'static str, v: &[f64]) -> Result<(), Error> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index, value: v[index] }),
        None => Ok(()),
    }
}

pub(crate) fn check_bounds(what: &'static str, lo: &[f64], hi: &[f64]) -> Result<(), Error> {
    for (index, (&lower, &upper)) in lo.iter().zip(hi).enumerate() {
        let bad = lower.is_nan() || upper.is_nan() || lower > upper || lower == f64::INFINITY || upper == f64::NEG_INFINITY;
        if bad {
            return Err(Error::InvalidBounds { what, index, lower, upper });
        }
    }
    Ok(())
}

/// Exact symmetry of the stored pattern and values (a missing mirror counts as 0).
pub(crate) fn check_symmetric(p: &SparseColMat<usize, f64>) -> Result<(), Error> {
    let n = p.ncols();
    let cp = p.symbolic().col_ptr();
    let ri = p.symbolic().row_idx();
    let val = p.val();
    for col in 0..n {
        for k in cp[col]..cp[col + 1] {
            let row = ri[k];
            if row == col {
                continue;
            }
            let mirror = entry(p, col, row);
            let value = val[k];
            let scale = value.abs().max(mirror.abs()).max(1.0);
            if (value - mirror).abs() > 1e-12 * scale {
                return Err(Error::NotSymmetric { row, col, value, mirror });
            }
        }
    }
    Ok(())
}

/// P[row, col] (0 if not stored). Rows within a column are sorted by faer.
pub fn entry(p: &SparseColMat<usize, f64>, row: usize, col: usize) -> f64 {
    let cp = p.symbolic().col_ptr();
    let ri = &p.symbolic().row_idx()[cp[col]..cp[col + 1]];
    match ri.binary_search(&row) {
        Ok(k) => p.val()[cp[col] + k],
        Err(_) => 0.0,
    }
}

/// y = Pᵀ x for a sparse matrix stored by columns (any shape: y has ncols entries).
pub(crate) fn csc_matvec_transposed(p: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    let (cp, ri, val) = (p.symbolic().col_ptr(), p.symbolic().row_idx(), p.val());
    for j in 0..p.ncols() {
        y[j] = (cp[j]..cp[j + 1]).map(|k| val[k] * x[ri[k]]).sum();
    }
}

/// y = P x for a sparse matrix stored by columns (any shape: y has nrows entries).
pub fn csc_matvec(p: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    let cp = p.symbolic().col_ptr();
    let ri = p.symbolic().row_idx();
    let val = p.val();
    for j in 0..p.ncols() {
        let xj = x[j];
        if xj == 0.0 {
            continue;
        }
        for k in cp[j]..cp[j + 1] {
            y[ri[k]] += val[k] * xj;
        }
    }
}
