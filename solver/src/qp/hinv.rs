//! `H⁻¹ = (P̄ + σI)⁻¹`, stored by P̄'s structure: a column that P̄ couples to no
//! other (only a diagonal entry, or none) has a scalar inverse; the coupled columns
//! share one dense block. Branch and bound's relaxations are mostly such columns
//! (the planner's binaries and slacks): on Example 1, 80 of the 140 reduced columns
//! are coupled, so `H⁻¹x` costs 80² + 60 multiply-adds instead of 140² (the
//! experiment: 40 of 71).
//!
//! The structure is read once from P̄'s pattern; factorising and inverting reuse
//! buffers sized then, so a change of P values allocates nothing.
//!
//! Frozen columns (fixed ones the solver treats as constants, see
//! [`super::QpSolver::freeze_fixed_columns`]) are cut out: H is factorised on
//! the other columns, and H⁻¹ has zero rows and columns for them, which is the
//! inverse on the free columns that fixing them leaves.

use alloc::vec;
use alloc::vec::Vec;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltRegularization};
use faer::linalg::cholesky::llt::inverse::{inverse, inverse_scratch};
use faer::{Mat, Par};

use super::sparse::Csr;

const NONE: usize = usize::MAX;

/// The smallest Cholesky pivot (`L_ii²`) and its column.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pivot {
    pub(crate) value: f64,
    pub(crate) column: usize,
}

pub(crate) struct HessianInverse {
    n: usize,
    /// Coupled columns, ascending.
    block: Vec<usize>,
    /// Position of each column in `block` (NONE: uncoupled).
    pos: Vec<usize>,
    /// H_jj of uncoupled columns after `load`, H⁻¹_jj after `invert` (0: coupled).
    diag: Vec<f64>,
    /// The coupled block: H after `load`, its Cholesky factor after `factor`.
    factor: Mat<f64>,
    /// The coupled block of H⁻¹ as faer writes it (lower triangle).
    inv: Mat<f64>,
    /// The coupled block of H⁻¹, row-major (symmetric).
    dense: Vec<f64>,
    stack: MemBuffer,
    /// Gather / scatter of the coupled entries in `apply`.
    gx: Vec<f64>,
    gy: Vec<f64>,
    /// Columns cut out of H (see the module docs), for the next `load`.
    frozen: Vec<bool>,
}

impl core::fmt::Debug for HessianInverse {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HessianInverse").field("n", &self.n).field("coupled", &self.block.len()).finish_non_exhaustive()
    }
}

impl Clone for HessianInverse {
    fn clone(&self) -> Self {
        Self {
            n: self.n,
            block: self.block.clone(),
            pos: self.pos.clone(),
            diag: self.diag.clone(),
            factor: self.factor.clone(),
            inv: self.inv.clone(),
            dense: self.dense.clone(),
            stack: MemBuffer::new(Self::scratch(self.block.len())),
            gx: self.gx.clone(),
            gy: self.gy.clone(),
            frozen: self.frozen.clone(),
        }
    }
}

impl HessianInverse {
    /// Read the coupling structure from P̄'s pattern (an entry off the diagonal
    /// couples both columns, whatever its value) and size every buffer.
    pub(crate) fn new(p: &Csr) -> Self {
        let n = p.nrows();
        let mut coupled = vec![false; n];
        for i in 0..n {
            for (j, _) in p.row(i) {
                if j != i {
                    coupled[i] = true;
                    coupled[j] = true;
                }
            }
        }
        let block: Vec<usize> = (0..n).filter(|&j| coupled[j]).collect();
        let mut pos = vec![NONE; n];
        for (t, &j) in block.iter().enumerate() {
            pos[j] = t;
        }
        let nb = block.len();
        Self {
            n,
            block,
            pos,
            diag: vec![0.0; n],
            factor: Mat::zeros(nb, nb),
            inv: Mat::zeros(nb, nb),
            dense: vec![0.0; nb * nb],
            stack: MemBuffer::new(Self::scratch(nb)),
            gx: vec![0.0; nb],
            gy: vec![0.0; nb],
            frozen: vec![false; n],
        }
    }

    /// Cut the columns marked in `frozen` (length n) out of the next `load`.
    pub(crate) fn set_frozen(&mut self, frozen: &[bool]) {
        self.frozen.copy_from_slice(frozen);
    }

    fn scratch(nb: usize) -> StackReq {
        cholesky_in_place_scratch::<f64>(nb, Par::Seq, Default::default()).or(inverse_scratch::<f64>(nb, Par::Seq))
    }

    /// Load H = P̄ + σI (the lower triangle of the block suffices); a frozen column
    /// gets a unit diagonal and no coupling, which `invert` turns into zeros.
    /// Returns the largest diagonal magnitude of the other columns.
    pub(crate) fn load(&mut self, p: &Csr, sigma: f64) -> f64 {
        let nb = self.block.len();
        for c in 0..nb {
            for r in 0..nb {
                self.factor[(r, c)] = 0.0;
            }
        }
        self.diag.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let pi = self.pos[i];
            if self.frozen[i] {
                continue;
            }
            for (j, v) in p.row(i) {
                if pi == NONE {
                    self.diag[i] += v;
                } else if self.pos[j] <= pi && !self.frozen[j] {
                    self.factor[(pi, self.pos[j])] += v;
                }
            }
        }
        let mut maxdiag = 0.0f64;
        for j in 0..self.n {
            if self.frozen[j] {
                match self.pos[j] {
                    NONE => self.diag[j] = 1.0,
                    t => self.factor[(t, t)] = 1.0,
                }
                continue;
            }
            let d = match self.pos[j] {
                NONE => {
                    self.diag[j] += sigma;
                    self.diag[j]
                }
                t => {
                    self.factor[(t, t)] += sigma;
                    self.factor[(t, t)]
                }
            };
            maxdiag = maxdiag.max(d.abs());
        }
        maxdiag
    }

    /// Cholesky factor of the loaded H. Err(column) on a pivot ≤ 0.
    pub(crate) fn factor(&mut self) -> Result<Pivot, usize> {
        let mut min = Pivot { value: f64::INFINITY, column: NONE };
        for j in 0..self.n {
            if self.pos[j] == NONE && !self.frozen[j] {
                let d = self.diag[j];
                if !(d > 0.0) {
                    return Err(j);
                }
                if d < min.value {
                    min = Pivot { value: d, column: j };
                }
            }
        }
        let nb = self.block.len();
        if nb > 0 {
            let stack = MemStack::new(&mut self.stack);
            let r = cholesky_in_place(self.factor.as_mut(), LltRegularization::default(), Par::Seq, stack, Default::default());
            if let Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) = r {
                return Err(self.block[index]);
            }
            for t in 0..nb {
                let piv = self.factor[(t, t)] * self.factor[(t, t)];
                if piv < min.value && !self.frozen[self.block[t]] {
                    min = Pivot { value: piv, column: self.block[t] };
                }
            }
        }
        Ok(min)
    }

    /// Replace the factor by the inverse, with zeros for the frozen columns.
    /// Returns H⁻¹'s largest entry magnitude.
    pub(crate) fn invert(&mut self) -> f64 {
        let mut max = 0.0f64;
        for j in 0..self.n {
            if self.pos[j] == NONE {
                self.diag[j] = if self.frozen[j] { 0.0 } else { 1.0 / self.diag[j] };
                max = max.max(self.diag[j].abs());
            }
        }
        let nb = self.block.len();
        if nb > 0 {
            // faer writes the lower triangle; `dense` gets both.
            let stack = MemStack::new(&mut self.stack);
            inverse(self.inv.as_mut(), self.factor.as_ref(), Par::Seq, stack);
            for r in 0..nb {
                for c in 0..=r {
                    // The unit block of the frozen columns is uncoupled from the rest.
                    let cut = self.frozen[self.block[r]] || self.frozen[self.block[c]];
                    let v = if cut { 0.0 } else { self.inv[(r, c)] };
                    self.dense[r * nb + c] = v;
                    self.dense[c * nb + r] = v;
                    max = max.max(v.abs());
                }
            }
        }
        max
    }

    /// Freeze or thaw column j in the inverse as it stands; P̄ must couple it to
    /// no other column ([`HessianInverse::uncoupled_inverse`] is `Some`). H⁻¹ on the rest does
    /// not change, so only its own entry does: zero when frozen, as `invert`
    /// makes it, and `1/h_jj` when thawed.
    pub(crate) fn set_uncoupled_frozen(&mut self, j: usize, frozen: bool, h_jj: f64) {
        debug_assert!(self.pos[j] == NONE, "column {j} is coupled");
        self.frozen[j] = frozen;
        self.diag[j] = if frozen { 0.0 } else { 1.0 / h_jj };
    }

    /// H⁻¹_jj when P̄ couples column j to no other (H⁻¹e_j is then that times e_j).
    #[inline]
    pub(crate) fn uncoupled_inverse(&self, j: usize) -> Option<f64> {
        if self.pos[j] == NONE { Some(self.diag[j]) } else { None }
    }

    /// y = H⁻¹x.
    pub(crate) fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        let nb = self.block.len();
        if nb == self.n {
            dense_matvec(&self.dense, x, y);
            return;
        }
        for (j, (yj, xj)) in y.iter_mut().zip(x).enumerate() {
            *yj = self.diag[j] * xj;
        }
        if nb == 0 {
            return;
        }
        for (g, &j) in self.gx.iter_mut().zip(&self.block) {
            *g = x[j];
        }
        dense_matvec(&self.dense, &self.gx, &mut self.gy);
        for (g, &j) in self.gy.iter().zip(&self.block) {
            y[j] = *g;
        }
    }

    /// out += α·H⁻¹e_j.
    #[inline]
    pub(crate) fn col_axpy(&self, j: usize, alpha: f64, out: &mut [f64]) {
        match self.pos[j] {
            NONE => out[j] += alpha * self.diag[j],
            t => {
                let nb = self.block.len();
                let row = &self.dense[t * nb..(t + 1) * nb];
                if nb == self.n {
                    for (o, h) in out.iter_mut().zip(row) {
                        *o += alpha * h;
                    }
                } else {
                    for (h, &c) in row.iter().zip(&self.block) {
                        out[c] += alpha * h;
                    }
                }
            }
        }
    }

    /// out = H⁻¹e_j.
    pub(crate) fn col_into(&self, j: usize, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        self.col_axpy(j, 1.0, out);
    }
}

/// y = H x for dense row-major square H. Out of line: inlined into `apply` (as
/// an unrelated change once made LLVM do), `apply` took 4.5 % more instructions
/// (callgrind, Example 1's closed loop).
#[inline(never)]
pub(crate) fn dense_matvec(h: &[f64], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    for (yi, row) in y.iter_mut().zip(h.chunks_exact(n.max(1))) {
        *yi = super::gram::dot8(row, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    fn csr(n: usize, entries: &[(usize, usize, f64)]) -> Csr {
        let t: Vec<_> = entries.iter().map(|&(r, c, v)| Triplet::new(r, c, v)).collect();
        Csr::from_csc(&SparseColMat::try_new_from_triplets(n, n, &t).unwrap())
    }

    #[test]
    fn mixed_structure_inverts_like_the_dense_matrix() {
        // Columns 0 and 2 coupled, 1 and 3 diagonal only, 4 without any entry.
        let p = csr(5, &[(0, 0, 4.0), (0, 2, 1.0), (2, 0, 1.0), (2, 2, 3.0), (1, 1, 2.0), (3, 3, 5.0)]);
        let mut h = HessianInverse::new(&p);
        assert_eq!(h.block, vec![0, 2]);
        let sigma = 0.5;
        h.load(&p, sigma);
        let piv = h.factor().unwrap();
        assert_eq!(piv.column, 4);
        assert!((piv.value - sigma).abs() < 1e-15);
        h.invert();
        let dense = [
            [4.5, 0.0, 1.0, 0.0, 0.0],
            [0.0, 2.5, 0.0, 0.0, 0.0],
            [1.0, 0.0, 3.5, 0.0, 0.0],
            [0.0, 0.0, 0.0, 5.5, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.5],
        ];
        let x = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut y = [0.0; 5];
        h.apply(&x, &mut y);
        // H·(H⁻¹x) = x.
        for i in 0..5 {
            let hy: f64 = (0..5).map(|j| dense[i][j] * y[j]).sum();
            assert!((hy - x[i]).abs() < 1e-12, "row {i}: {hy} vs {}", x[i]);
        }
        // Columns of H⁻¹ agree with apply on unit vectors.
        for j in 0..5 {
            let mut e = [0.0; 5];
            e[j] = 1.0;
            let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
            h.apply(&e, &mut a);
            h.col_into(j, &mut b);
            for i in 0..5 {
                assert!((a[i] - b[i]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn frozen_columns_leave_the_inverse_on_the_free_ones() {
        // As above, with column 2 (coupled to 0) and column 3 (uncoupled) frozen:
        // what is left is diagonal, diag(4.5, 2.5, ·, ·, 0.5).
        let p = csr(5, &[(0, 0, 4.0), (0, 2, 1.0), (2, 0, 1.0), (2, 2, 3.0), (1, 1, 2.0), (3, 3, 5.0)]);
        let mut h = HessianInverse::new(&p);
        h.set_frozen(&[false, false, true, true, false]);
        let maxdiag = h.load(&p, 0.5);
        assert_eq!(maxdiag, 4.5);
        assert_eq!(h.factor().unwrap().column, 4);
        h.invert();
        let want = [1.0 / 4.5, 1.0 / 2.5, 0.0, 0.0, 1.0 / 0.5];
        let x = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut y = [0.0; 5];
        h.apply(&x, &mut y);
        for j in 0..5 {
            assert!((y[j] - want[j] * x[j]).abs() < 1e-15, "y[{j}] = {}", y[j]);
            let mut col = [0.0; 5];
            h.col_into(j, &mut col);
            for i in 0..5 {
                let w = if i == j { want[j] } else { 0.0 };
                assert!((col[i] - w).abs() < 1e-15, "H⁻¹[{i},{j}] = {}", col[i]);
            }
        }
        // Thawed again: the full inverse.
        h.set_frozen(&[false; 5]);
        h.load(&p, 0.5);
        h.factor().unwrap();
        h.invert();
        h.apply(&x, &mut y);
        let hy0 = 4.5 * y[0] + 1.0 * y[2];
        assert!((hy0 - x[0]).abs() < 1e-12, "{hy0}");
    }

    #[test]
    fn a_non_positive_pivot_names_its_column() {
        let p = csr(3, &[(0, 0, 1.0), (1, 1, -1.0), (2, 2, 1.0)]);
        let mut h = HessianInverse::new(&p);
        h.load(&p, 0.0);
        assert_eq!(h.factor().unwrap_err(), 1);
        // Coupled block that is indefinite.
        let p = csr(2, &[(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 1.0)]);
        let mut h = HessianInverse::new(&p);
        h.load(&p, 0.0);
        assert_eq!(h.factor().unwrap_err(), 1);
    }
}
