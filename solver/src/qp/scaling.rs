//! Ruiz equilibration of `[P Aᵀ; A 0]` plus a cost scale, as OSQP does.
//!
//! Scaled data: `P̄ = c·DPD`, `q̄ = c·Dq`, `Ā = EAD`, `x = D x̄`. The duals map back as
//! `y = E ȳ / c` and `z = z̄ / (c D)`.

use alloc::vec;
use alloc::vec::Vec;

use super::sparse::Csr;

#[derive(Debug, Clone)]
pub(crate) struct Scaling {
    /// Column scale D (n).
    pub d: Vec<f64>,
    /// Row scale E (m).
    pub e: Vec<f64>,
    /// Cost scale c.
    pub c: f64,
    /// Scratch of one Ruiz pass: column and row norms (n, m).
    col: Vec<f64>,
    row: Vec<f64>,
}

const MIN_SCALE: f64 = 1e-4;
const MAX_SCALE: f64 = 1e4;

fn clamp_inv_sqrt(norm: f64) -> f64 {
    if norm < 1e-8 {
        1.0
    } else {
        (1.0 / libm::sqrt(norm)).clamp(MIN_SCALE, MAX_SCALE)
    }
}

impl Scaling {
    /// The multiplier of constraint `i` (rows `0..m`, then columns) in the original
    /// problem's units, for its multiplier `mu` in the scaled one.
    pub(crate) fn original_multiplier(&self, i: usize, mu: f64) -> f64 {
        let m = self.e.len();
        if i < m {
            mu * self.e[i] / self.c
        } else {
            mu / (self.c * self.d[i - m])
        }
    }

    pub(crate) fn identity(n: usize, m: usize) -> Self {
        Self { d: vec![1.0; n], e: vec![1.0; m], c: 1.0, col: vec![0.0; n], row: vec![0.0; m] }
    }

    /// Scale the rows of `a`, which holds `A·D` (A with the column scale applied),
    /// to a largest entry of 1 (within the clamps), and set E to match: the row pass
    /// of Ruiz with D held, so that P̄ and its factorisation stay valid.
    pub(crate) fn rescale_rows(&mut self, a: &mut Csr) {
        let row = &mut self.row;
        for (i, r) in row.iter_mut().enumerate() {
            let norm = a.row(i).map(|(_, v)| v.abs()).fold(0.0, f64::max);
            *r = if norm < 1e-8 { 1.0 } else { (1.0 / norm).clamp(MIN_SCALE, MAX_SCALE) };
        }
        a.scale_rows(row);
        self.e.copy_from_slice(row);
    }

    /// Whether every column of the scaled `p` (`c·DPD`) and `a` that has an entry
    /// has its largest one within a factor `spread` of 1, the balance Ruiz aims at
    /// (P counted without the cost scale, as Ruiz's passes count it).
    pub(crate) fn columns_balanced(&mut self, p: &Csr, a: &Csr, spread: f64) -> bool {
        let col = &mut self.col;
        col.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..p.nrows() {
            for (j, v) in p.row(i) {
                col[j] = f64::max(col[j], v.abs() / self.c);
            }
        }
        for i in 0..a.nrows() {
            for (j, v) in a.row(i) {
                col[j] = f64::max(col[j], v.abs());
            }
        }
        col.iter().all(|&v| v == 0.0 || (v >= 1.0 / spread && v <= spread))
    }

    /// Compute the scaling and apply it in place to `p` (n×n CSR, symmetric),
    /// `a` (m×n CSR) and `q`.
    pub(crate) fn equilibrate(p: &mut Csr, a: &mut Csr, q: &mut [f64], iters: usize) -> Self {
        let mut s = Self::identity(q.len(), a.nrows());
        s.recompute(p, a, q, iters);
        s
    }

    /// Compute the scaling afresh for unscaled `p`, `a`, `q` and apply it in place,
    /// without allocating (the sizes are those of setup).
    pub(crate) fn recompute(&mut self, p: &mut Csr, a: &mut Csr, q: &mut [f64], iters: usize) {
        let (n, m) = (q.len(), a.nrows());
        self.d.iter_mut().for_each(|v| *v = 1.0);
        self.e.iter_mut().for_each(|v| *v = 1.0);
        self.c = 1.0;
        let (col, row) = (&mut self.col, &mut self.row);
        for _ in 0..iters {
            col.iter_mut().for_each(|v| *v = 0.0);
            row.iter_mut().for_each(|v| *v = 0.0);
            // P symmetric: its row norms are its column norms.
            for i in 0..n {
                for (j, v) in p.row(i) {
                    col[j] = f64::max(col[j], v.abs());
                }
            }
            for i in 0..m {
                for (j, v) in a.row(i) {
                    col[j] = f64::max(col[j], v.abs());
                    row[i] = f64::max(row[i], v.abs());
                }
            }
            // The norms become this pass's scale factors.
            col.iter_mut().for_each(|v| *v = clamp_inv_sqrt(*v));
            row.iter_mut().for_each(|v| *v = clamp_inv_sqrt(*v));
            p.scale(col, col);
            a.scale(row, col);
            for j in 0..n {
                q[j] *= col[j];
                self.d[j] *= col[j];
            }
            for i in 0..m {
                self.e[i] *= row[i];
            }
        }
        // Cost scale: bring the mean column norm of P and the size of q near 1.
        if iters > 0 {
            let mut mean = 0.0;
            for i in 0..n {
                mean += p.row(i).map(|(_, v)| v.abs()).fold(0.0, f64::max);
            }
            mean /= n.max(1) as f64;
            let qmax = q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let norm = mean.max(qmax);
            let c = if norm < 1e-8 { 1.0 } else { (1.0 / norm).clamp(MIN_SCALE, MAX_SCALE) };
            p.scale_all(c);
            q.iter_mut().for_each(|v| *v *= c);
            self.c = c;
        }
    }
}
