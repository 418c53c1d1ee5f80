//! A compressed-sparse-row copy of the data: the active-set loop works row by row
//! (one constraint = one row), which faer's column-major storage does not give.

use alloc::vec;
use alloc::vec::Vec;
use faer::sparse::SparseColMat;

#[derive(Debug, Clone)]
pub(crate) struct Csr {
    nrows: usize,
    ptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    /// For each stored CSR entry, its position in the source CSC value array, so a
    /// value update with the same pattern is a gather.
    src: Vec<usize>,
}

impl Csr {
    pub(crate) fn from_csc(a: &SparseColMat<usize, f64>) -> Self {
        let (nrows, ncols) = (a.nrows(), a.ncols());
        let cp = a.symbolic().col_ptr();
        let ri = a.symbolic().row_idx();
        let nnz = cp[ncols];
        let mut count = vec![0usize; nrows + 1];
        for &r in &ri[..nnz] {
            count[r + 1] += 1;
        }
        for i in 0..nrows {
            count[i + 1] += count[i];
        }
        let ptr = count.clone();
        let mut next = count;
        let mut col = vec![0; nnz];
        let mut src = vec![0; nnz];
        for j in 0..ncols {
            for k in cp[j]..cp[j + 1] {
                let r = ri[k];
                col[next[r]] = j;
                src[next[r]] = k;
                next[r] += 1;
            }
        }
        let mut csr = Self { nrows, ptr, col, val: vec![0.0; nnz], src };
        csr.gather_values(a.val());
        csr
    }

    /// Refill the values from a CSC value array with the original pattern.
    pub(crate) fn gather_values(&mut self, csc_val: &[f64]) {
        for (v, &k) in self.val.iter_mut().zip(&self.src) {
            *v = csc_val[k];
        }
    }

    pub(crate) fn nrows(&self) -> usize {
        self.nrows
    }

    #[inline]
    pub(crate) fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.ptr[i]..self.ptr[i + 1];
        self.col[r.clone()].iter().copied().zip(self.val[r].iter().copied())
    }

    #[inline]
    pub(crate) fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let r = self.ptr[i]..self.ptr[i + 1];
        let mut s = 0.0;
        for (&j, &v) in self.col[r.clone()].iter().zip(&self.val[r]) {
            s += v * x[j];
        }
        s
    }

    /// Entry (i, j), zero when not stored (columns within a row ascend).
    pub(crate) fn coeff(&self, i: usize, j: usize) -> f64 {
        let r = self.ptr[i]..self.ptr[i + 1];
        match self.col[r.clone()].binary_search(&j) {
            Ok(k) => self.val[r.start + k],
            Err(_) => 0.0,
        }
    }

    /// y += alpha * row i.
    #[inline]
    pub(crate) fn row_axpy(&self, i: usize, alpha: f64, y: &mut [f64]) {
        let r = self.ptr[i]..self.ptr[i + 1];
        for (&j, &v) in self.col[r.clone()].iter().zip(&self.val[r]) {
            y[j] += alpha * v;
        }
    }

    /// A ← diag(rs) A diag(cs).
    pub(crate) fn scale(&mut self, rs: &[f64], cs: &[f64]) {
        for i in 0..self.nrows {
            for k in self.ptr[i]..self.ptr[i + 1] {
                self.val[k] *= rs[i] * cs[self.col[k]];
            }
        }
    }

    /// A ← A diag(cs).
    pub(crate) fn scale_columns(&mut self, cs: &[f64]) {
        for (v, &j) in self.val.iter_mut().zip(&self.col) {
            *v *= cs[j];
        }
    }

    /// A ← diag(rs) A.
    pub(crate) fn scale_rows(&mut self, rs: &[f64]) {
        for (i, &r) in rs.iter().enumerate() {
            self.val[self.ptr[i]..self.ptr[i + 1]].iter_mut().for_each(|v| *v *= r);
        }
    }

    pub(crate) fn scale_all(&mut self, c: f64) {
        self.val.iter_mut().for_each(|v| *v *= c);
    }

    /// y = A x.
    pub(crate) fn matvec(&self, x: &[f64], y: &mut [f64]) {
        for (yi, w) in y.iter_mut().zip(self.ptr.windows(2)) {
            let (cols, vals) = (&self.col[w[0]..w[1]], &self.val[w[0]..w[1]]);
            // Two partial sums: half the dependency chain of the adds.
            let (mut s0, mut s1) = (0.0, 0.0);
            let (cc, vc) = (cols.chunks_exact(2), vals.chunks_exact(2));
            let tail = cc.remainder().iter().zip(vc.remainder()).map(|(&j, &v)| v * x[j]).sum::<f64>();
            for (c, v) in cc.zip(vc) {
                s0 += v[0] * x[c[0]];
                s1 += v[1] * x[c[1]];
            }
            *yi = s0 + s1 + tail;
        }
    }
}
