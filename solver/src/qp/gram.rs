//! LDLᵀ factorisation of the working set's Gram matrix `G = C_W H⁻¹ C_Wᵀ`, kept up to
//! date as constraints join and leave the working set (DAQP's recursive LDLᵀ).
//!
//! Storage is dense, row-major with a fixed stride equal to the capacity, allocated
//! once. Appending costs O(k²), removing O(k²) (a rank-one update of the trailing
//! block), solving O(k²).

use alloc::vec;
use alloc::vec::Vec;

#[derive(Debug, Clone)]
pub(crate) struct Gram {
    cap: usize,
    /// Most rows that can be independent (the columns H⁻¹ does not cut out): a row
    /// appended past it is dependent, whatever rounding leaves of its pivot.
    rank: usize,
    k: usize,
    /// Unit lower-triangular factor, row-major, stride `cap`.
    l: Vec<f64>,
    d: Vec<f64>,
    /// Scratch for appends and rank-one updates.
    tmp: Vec<f64>,
}

/// What happened when a row was appended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Append {
    Added,
    /// The new row is (numerically) a combination of the others: nothing was added.
    /// `l_new` holds `D⁻¹L⁻¹g`, from which [`Gram::dependency`] recovers the combination.
    Dependent,
}

impl Gram {
    pub(crate) fn new(cap: usize) -> Self {
        Self { cap, rank: cap, k: 0, l: vec![0.0; cap * cap], d: vec![0.0; cap], tmp: vec![0.0; cap] }
    }

    /// Set the most rows that can be independent (at most the capacity).
    pub(crate) fn set_rank(&mut self, rank: usize) {
        self.rank = rank.min(self.cap);
    }

    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.k
    }

    pub(crate) fn clear(&mut self) {
        self.k = 0;
    }

    /// Become a copy of `other` (same capacity); copies only the rows in use.
    pub(crate) fn copy_from(&mut self, other: &Gram) {
        debug_assert_eq!(self.cap, other.cap);
        let k = other.k.min(self.cap);
        for i in 0..k {
            let r = i * self.cap;
            self.l[r..r + i + 1].copy_from_slice(&other.l[r..r + i + 1]);
        }
        self.d[..k].copy_from_slice(&other.d[..k]);
        self.k = k;
    }

    /// Append the row `[g, gamma]` (g = G's new off-diagonal column, gamma its diagonal).
    /// A pivot below `eps_pivot * gamma` marks dependence; the caller then uses
    /// [`Gram::dependency`] before anything else changes.
    pub(crate) fn append(&mut self, g: &[f64], gamma: f64, eps_pivot: f64) -> Append {
        let k = self.k;
        debug_assert!(g.len() >= k);
        // Forward solve L y = g, then l = D⁻¹ y. y is zero up to g's first nonzero
        // (a bound's g is nonzero only at the rows holding its column).
        let first = g[..k].iter().position(|&v| v != 0.0).unwrap_or(k);
        self.tmp[..first].iter_mut().for_each(|v| *v = 0.0);
        for i in first..k {
            let row = &self.l[i * self.cap + first..i * self.cap + i];
            self.tmp[i] = g[i] - dot8(row, &self.tmp[first..i]);
        }
        let mut dn = gamma;
        for i in first..k {
            let li = self.tmp[i] / self.d[i];
            dn -= li * self.tmp[i];
            self.tmp[i] = li;
        }
        if k >= self.rank || !(dn > eps_pivot * gamma.max(f64::MIN_POSITIVE)) {
            return Append::Dependent;
        }
        let base = k * self.cap;
        self.l[base..base + k].copy_from_slice(&self.tmp[..k]);
        self.l[base + k] = 1.0;
        self.d[k] = dn;
        self.k = k + 1;
        Append::Added
    }

    /// Append the row whatever its pivot (after [`Gram::append`] said `Dependent` but
    /// the caller found the row independent). `tmp` still holds `D⁻¹L⁻¹g` from that
    /// append. The pivot is kept positive so the factor stays definite. Returns false
    /// if the factor is full (at its rank).
    pub(crate) fn append_forced(&mut self, gamma: f64) -> bool {
        let k = self.k;
        if k >= self.rank {
            return false;
        }
        let mut dn = gamma;
        for i in 0..k {
            dn -= self.tmp[i] * self.tmp[i] * self.d[i];
        }
        let base = k * self.cap;
        self.l[base..base + k].copy_from_slice(&self.tmp[..k]);
        self.l[base + k] = 1.0;
        self.d[k] = dn.max(1e-14 * gamma.abs().max(f64::MIN_POSITIVE));
        self.k = k + 1;
        true
    }

    /// After an `append` that returned `Dependent`: `alpha` with `c_new ≈ Σ alpha_i c_Wi`
    /// (in the H⁻¹ metric), i.e. `alpha = L⁻ᵀ l_new`.
    pub(crate) fn dependency(&self, alpha: &mut [f64]) {
        let k = self.k;
        alpha[..k].copy_from_slice(&self.tmp[..k]);
        self.back_substitute(alpha, k);
    }

    /// Solve G x = b in place (b has length k).
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let k = self.k;
        for i in 1..k {
            let row = &self.l[i * self.cap..i * self.cap + i];
            b[i] -= dot8(row, &b[..i]);
        }
        for i in 0..k {
            b[i] /= self.d[i];
        }
        self.back_substitute(b, k);
    }

    /// Solve G x = b in place, keeping the forward solve L y = b in `fwd`: its first
    /// `valid` entries are taken as they are, from an earlier call whose b and L
    /// agreed on those leading rows (an append leaves them alone, a removal at p
    /// keeps the first p). DAQP's incremental μ*: it halves the solve after an add.
    pub(crate) fn solve_keeping_forward(&self, b: &mut [f64], fwd: &mut [f64], valid: usize) {
        let k = self.k;
        for i in valid.min(k)..k {
            let row = &self.l[i * self.cap..i * self.cap + i];
            fwd[i] = b[i] - dot8(row, &fwd[..i]);
        }
        for i in 0..k {
            b[i] = fwd[i] / self.d[i];
        }
        self.back_substitute(b, k);
    }

    /// Lᵀ x = b in place. Row by row from the last, so each row of the row-major
    /// factor is read contiguously (a column sweep of Lᵀ).
    fn back_substitute(&self, b: &mut [f64], k: usize) {
        for j in (1..k).rev() {
            let bj = b[j];
            if bj == 0.0 {
                continue;
            }
            let row = &self.l[j * self.cap..j * self.cap + j];
            for (bi, lji) in b[..j].iter_mut().zip(row) {
                *bi -= lji * bj;
            }
        }
    }

    /// G += σ v vᵀ (v has length k and is overwritten), by the recurrence of
    /// `remove` ([`c1_update`]). For σ < 0 the result may not be definite: an
    /// error when a pivot falls to `eps_pivot` of what it was, naming that row
    /// (dependent on the rows before it after the update), and the factor is
    /// then spoilt.
    pub(crate) fn rank_one_update_at(&mut self, v: &mut [f64], sigma: f64, eps_pivot: f64) -> Result<(), usize> {
        let k = self.k;
        c1_update(&mut self.l, &mut self.d[..k], self.cap, 0, &mut v[..k], sigma, Some(eps_pivot))
    }

    /// Remove row and column `p`. The trailing block gets the rank-one update
    /// `L33 D3 L33ᵀ + d_p l32 l32ᵀ` (Gill–Golub–Murray–Saunders, method C1), then the
    /// storage is shifted.
    pub(crate) fn remove(&mut self, p: usize) {
        let k = self.k;
        debug_assert!(p < k);
        let cap = self.cap;
        let t = k - p - 1;
        // w = l32 (column p below the diagonal).
        for i in 0..t {
            self.tmp[i] = self.l[(p + 1 + i) * cap + p];
        }
        let sigma = self.d[p];
        let _ = c1_update(&mut self.l, &mut self.d[..k], cap, p + 1, &mut self.tmp[..t], sigma, None);
        // Shift: drop row p and column p. Row i + 1 moves up to row i, its columns
        // before p in place and those after p one to the left.
        for i in p..k - 1 {
            let (src, dst) = ((i + 1) * cap, i * cap);
            self.l.copy_within(src..src + p, dst);
            self.l.copy_within(src + p + 1..src + i + 2, dst + p);
        }
        self.d.copy_within(p + 1..k, p);
        self.k = k - 1;
    }
}

/// L D Lᵀ += σ v vᵀ on the trailing block from row and column `start` (`v` has
/// one entry per row of the block and is overwritten): Gill–Golub–Murray–Saunders
/// method C1. `d` holds the pivots of the whole factor, `l` its rows `cap` apart.
/// With `eps_pivot`, false as soon as a pivot falls to that fraction of what it
/// was (the factor is then spoilt); zero entries of `v` change nothing and are
/// skipped.
#[inline]
fn c1_update(l: &mut [f64], d: &mut [f64], cap: usize, start: usize, v: &mut [f64], sigma: f64, eps_pivot: Option<f64>) -> Result<(), usize> {
    let t = v.len();
    let mut alpha = sigma;
    for j in 0..t {
        let pj = v[j];
        if pj == 0.0 {
            continue;
        }
        let jj = start + j;
        let dj = d[jj];
        let dn = dj + alpha * pj * pj;
        if eps_pivot.is_some_and(|eps| !(dn > eps * dj)) {
            return Err(j);
        }
        let beta = pj * alpha / dn;
        alpha = dj * alpha / dn;
        d[jj] = dn;
        for i in j + 1..t {
            let ii = start + i;
            v[i] -= pj * l[ii * cap + jj];
            l[ii * cap + jj] += beta * v[i];
        }
    }
    Ok(())
}

/// Dot product with eight partial sums: the compiler may not reorder one float
/// sum, and eight independent ones fill the SIMD lanes (15–20 % off the MIQP
/// closed loops against four).
#[inline]
pub(crate) fn dot8(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            s[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Build G from explicit vectors and compare solve() against a direct check.
    fn gram_of(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
        rows.iter().map(|a| rows.iter().map(|b| a.iter().zip(b).map(|(x, y)| x * y).sum()).collect()).collect()
    }

    fn check_solve(gram: &Gram, g: &[Vec<f64>]) {
        let k = g.len();
        let b: Vec<f64> = (0..k).map(|i| 1.0 + i as f64).collect();
        let mut x = b.clone();
        gram.solve(&mut x);
        for i in 0..k {
            let r: f64 = (0..k).map(|j| g[i][j] * x[j]).sum();
            assert!((r - b[i]).abs() < 1e-9, "row {i}: {r} vs {}", b[i]);
        }
    }

    fn add_all(gram: &mut Gram, rows: &[Vec<f64>]) {
        let g = gram_of(rows);
        for (i, gi) in g.iter().enumerate() {
            assert_eq!(gram.append(&gi[..i], gi[i], 1e-12), Append::Added);
        }
    }

    #[test]
    fn forward_kept_across_appends_and_removals_matches_a_full_solve() {
        let rows: Vec<Vec<f64>> = (0..7).map(|i| (0..9).map(|j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 9.0 } else { 0.0 }).collect()).collect();
        let g = gram_of(&rows);
        let mut gram = Gram::new(9);
        let b: Vec<f64> = (0..7).map(|i| 1.0 + i as f64).collect();
        let mut fwd = vec![0.0; 9];
        let mut valid = 0;
        let mut members: Vec<usize> = Vec::new();
        for (step, &op) in [0usize, 1, 2, 3, 99, 4, 5, 98, 6].iter().enumerate() {
            if op >= 98 {
                let p = op - 97; // remove the member at position 1 or 2
                gram.remove(p);
                members.remove(p);
                valid = valid.min(p);
            } else {
                let gi: Vec<f64> = members.iter().map(|&m| g[m][op]).collect();
                assert_eq!(gram.append(&gi, g[op][op], 1e-12), Append::Added);
                members.push(op);
            }
            let mut x: Vec<f64> = members.iter().map(|&m| b[m]).collect();
            let mut full = x.clone();
            gram.solve_keeping_forward(&mut x, &mut fwd, valid);
            valid = members.len();
            gram.solve(&mut full);
            for (a, c) in x.iter().zip(&full) {
                assert!((a - c).abs() <= 1e-9 * c.abs().max(1.0), "step {step}: {a} vs {c}");
            }
        }
    }

    #[test]
    fn append_remove_solve() {
        let mut rows = vec![
            vec![1.0, 2.0, 0.0, 1.0],
            vec![0.0, 1.0, 3.0, 0.5],
            vec![2.0, 0.0, 1.0, 1.0],
            vec![1.0, 1.0, 1.0, -1.0],
        ];
        let mut gram = Gram::new(4);
        add_all(&mut gram, &rows);
        check_solve(&gram, &gram_of(&rows));
        for p in [1usize, 0, 1] {
            gram.remove(p);
            rows.remove(p);
            check_solve(&gram, &gram_of(&rows));
        }
    }

    /// A column cut out of the metric (an uncoupled column frozen) takes its
    /// share out of G: the rows without that column, factored afresh. Giving it
    /// back restores G; cutting the only column of a row leaves it dependent.
    #[test]
    fn rank_one_updates_follow_a_column_in_and_out() {
        let rows = vec![vec![1.0, 2.0, 0.0, 1.0], vec![0.0, 1.0, 3.0, 0.5], vec![2.0, 0.0, 1.0, 1.0]];
        let cut: Vec<Vec<f64>> = rows.iter().map(|r| vec![r[0], r[1], r[2], 0.0]).collect();
        let mut gram = Gram::new(4);
        add_all(&mut gram, &rows);
        let mut v: Vec<f64> = rows.iter().map(|r| r[3]).collect();
        assert!(gram.rank_one_update_at(&mut v, -1.0, 1e-12).is_ok());
        check_solve(&gram, &gram_of(&cut));
        let mut v: Vec<f64> = rows.iter().map(|r| r[3]).collect();
        assert!(gram.rank_one_update_at(&mut v, 1.0, 1e-12).is_ok());
        check_solve(&gram, &gram_of(&rows));
        let only = vec![vec![0.0, 0.0, 0.0, 2.0], vec![1.0, 0.0, 0.0, 1.0]];
        let mut gram = Gram::new(4);
        add_all(&mut gram, &only);
        let mut v = vec![2.0, 1.0];
        assert_eq!(gram.rank_one_update_at(&mut v, -1.0, 1e-12), Err(0));
    }

    #[test]
    fn detects_dependence_and_recovers_combination() {
        let rows = vec![vec![1.0, 0.0, 2.0], vec![0.0, 1.0, 1.0]];
        let mut gram = Gram::new(3);
        add_all(&mut gram, &rows);
        let new = [2.0, -3.0, 1.0]; // 2*r0 - 3*r1
        let g: Vec<f64> = rows.iter().map(|r| r.iter().zip(&new).map(|(a, b)| a * b).sum()).collect();
        let gamma: f64 = new.iter().map(|v| v * v).sum();
        assert_eq!(gram.append(&g, gamma, 1e-10), Append::Dependent);
        let mut alpha = [0.0; 3];
        gram.dependency(&mut alpha);
        assert!((alpha[0] - 2.0).abs() < 1e-12 && (alpha[1] + 3.0).abs() < 1e-12, "{alpha:?}");
        assert_eq!(gram.len(), 2);
    }
}
