//! The open-node pool: fixed-capacity storage for the nodes waiting to be solved,
//! with a binary heap on their bounds (best first). A node also carries an estimate
//! of its best integral objective, and can be taken by that instead (a scan: the
//! pools of our problems hold hundreds of nodes, not thousands). Each node keeps the
//! bounds of the integer columns and the working set its parent ended with, so it
//! starts hot.
//! Everything is allocated in [`NodePool::new`]: the slot storage is reserved there
//! and filled in as slots are first used (within the reserved capacity, so no
//! push ever allocates). Zeroing all 4096 slots at setup had cost a cold solve of
//! the experiment's small plans about 15 % of its time.

use alloc::vec::Vec;

use crate::solution::ActiveBound;

/// What a node remembers about the branching that created it (for pseudo-costs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Branching {
    /// Index into the integer columns.
    pub var: usize,
    pub up: bool,
    /// Distance from the parent's value to the new bound.
    pub frac: f64,
    pub parent_obj: f64,
}

impl Branching {
    /// Integer `var` branched up or down from the parent's value `value`.
    pub fn at(var: usize, up: bool, value: f64, parent_obj: f64) -> Self {
        let frac = if up { libm::ceil(value) - value } else { value - libm::floor(value) };
        Self { var, up, frac, parent_obj }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct NodeMeta {
    pub bound: f64,
    /// Estimated objective of the node's best integral point (see [`Pick::Estimate`]).
    pub estimate: f64,
    pub depth: u32,
    /// Creation order: ties on the bound go to the older node (deterministic).
    pub seq: u64,
    pub branching: Option<Branching>,
    ws_len: usize,
}

/// Which open node [`NodePool::pop`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pick {
    /// Smallest bound (ties: the older node).
    BestBound,
    /// Smallest estimate (ties: the older node).
    Estimate,
    /// The deepest, newest node (depth first, to bound the pool's growth).
    Deepest,
}

#[derive(Debug, Clone)]
pub(crate) struct NodePool {
    ni: usize,
    n: usize,
    capacity: usize,
    /// Per slot in use so far (the storage grows up to `capacity` slots).
    meta: Vec<NodeMeta>,
    /// Integer bounds, 2·ni per slot: lower then upper.
    bounds: Vec<f64>,
    /// Working sets, n per slot.
    ws_id: Vec<u32>,
    ws_side: Vec<ActiveBound>,
    /// Slots given back, reused first (last in, first out).
    free: Vec<usize>,
    /// Slots `fresh..capacity` have not been handed out since the last clear.
    fresh: usize,
    heap: Vec<usize>,
    seq: u64,
}

impl NodePool {
    pub(crate) fn new(capacity: usize, ni: usize, n: usize) -> Self {
        Self {
            ni,
            n,
            capacity,
            meta: Vec::with_capacity(capacity),
            bounds: Vec::with_capacity(capacity * 2 * ni),
            ws_id: Vec::with_capacity(capacity * n),
            ws_side: Vec::with_capacity(capacity * n),
            free: Vec::with_capacity(capacity),
            fresh: 0,
            heap: Vec::with_capacity(capacity),
            seq: 0,
        }
    }

    pub(crate) fn clear(&mut self) {
        self.heap.clear();
        self.free.clear();
        self.fresh = 0;
        self.seq = 0;
    }

    /// A slot to store a node in (None when all are taken). A slot used for the
    /// first time gets its storage appended, inside the reserved capacity.
    fn take_slot(&mut self) -> Option<usize> {
        if let Some(slot) = self.free.pop() {
            return Some(slot);
        }
        if self.fresh == self.capacity {
            return None;
        }
        let slot = self.fresh;
        self.fresh += 1;
        if slot == self.meta.len() {
            let empty = NodeMeta { bound: 0.0, estimate: 0.0, depth: 0, seq: 0, branching: None, ws_len: 0 };
            self.meta.push(empty);
            self.bounds.resize(self.bounds.len() + 2 * self.ni, 0.0);
            self.ws_id.resize(self.ws_id.len() + self.n, 0);
            self.ws_side.resize(self.ws_side.len() + self.n, ActiveBound::Lower);
        }
        Some(slot)
    }

    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.heap.len()
    }

    pub(crate) fn free_slots(&self) -> usize {
        self.free.len() + (self.capacity - self.fresh)
    }

    /// Smallest bound among the open nodes (+inf when empty).
    pub(crate) fn best_bound(&self) -> f64 {
        self.heap.first().map_or(f64::INFINITY, |&s| self.meta[s].bound)
    }

    /// Store a node; false when the pool is full.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(
        &mut self,
        bound: f64,
        estimate: f64,
        depth: u32,
        branching: Option<Branching>,
        int_lb: &[f64],
        int_ub: &[f64],
        ws: &[(usize, ActiveBound)],
    ) -> bool {
        let Some(slot) = self.take_slot() else { return false };
        let (ni, n) = (self.ni, self.n);
        self.bounds[slot * 2 * ni..slot * 2 * ni + ni].copy_from_slice(int_lb);
        self.bounds[slot * 2 * ni + ni..(slot + 1) * 2 * ni].copy_from_slice(int_ub);
        let k = ws.len().min(n);
        for (t, &(i, b)) in ws[..k].iter().enumerate() {
            self.ws_id[slot * n + t] = i as u32;
            self.ws_side[slot * n + t] = b;
        }
        self.seq += 1;
        self.meta[slot] = NodeMeta { bound, estimate, depth, seq: self.seq, branching, ws_len: k };
        self.heap.push(slot);
        self.sift_up(self.heap.len() - 1);
        true
    }

    /// The sequence number of the node pushed last.
    pub(crate) fn last_seq(&self) -> u64 {
        self.seq
    }

    /// Remove the node that `pick` names.
    pub(crate) fn pop(&mut self, pick: Pick) -> Option<usize> {
        if self.heap.is_empty() {
            return None;
        }
        let at = match pick {
            Pick::BestBound => 0,
            Pick::Deepest => self.scan(|a, b| (a.depth, a.seq) > (b.depth, b.seq)),
            Pick::Estimate => self.scan(|a, b| a.estimate < b.estimate || (a.estimate == b.estimate && a.seq < b.seq)),
        };
        let slot = self.heap.swap_remove(at);
        if at < self.heap.len() {
            self.sift_down(at);
            self.sift_up(at);
        }
        self.free.push(slot);
        Some(slot)
    }

    /// Heap position of the node that `better` prefers to all others.
    fn scan(&self, better: impl Fn(&NodeMeta, &NodeMeta) -> bool) -> usize {
        let mut best = 0;
        for (h, &s) in self.heap.iter().enumerate() {
            if better(&self.meta[s], &self.meta[self.heap[best]]) {
                best = h;
            }
        }
        best
    }

    /// Drop every open node whose bound is at least `cutoff`.
    pub(crate) fn prune(&mut self, cutoff: f64) {
        let mut h = 0;
        while h < self.heap.len() {
            let s = self.heap[h];
            if self.meta[s].bound >= cutoff {
                self.heap.swap_remove(h);
                self.free.push(s);
            } else {
                h += 1;
            }
        }
        for h in (0..self.heap.len() / 2).rev() {
            self.sift_down(h);
        }
    }

    // A popped slot stays readable until the next push.
    pub(crate) fn meta(&self, slot: usize) -> &NodeMeta {
        &self.meta[slot]
    }

    pub(crate) fn int_bounds(&self, slot: usize) -> (&[f64], &[f64]) {
        let ni = self.ni;
        let b = &self.bounds[slot * 2 * ni..(slot + 1) * 2 * ni];
        b.split_at(ni)
    }

    /// The stored working set, written into `out` (cleared first; no allocation
    /// when `out` has capacity n).
    pub(crate) fn working_set(&self, slot: usize, out: &mut Vec<(usize, ActiveBound)>) {
        out.clear();
        let n = self.n;
        for t in 0..self.meta[slot].ws_len {
            out.push((self.ws_id[slot * n + t] as usize, self.ws_side[slot * n + t]));
        }
    }

    fn less(&self, a: usize, b: usize) -> bool {
        let (x, y) = (&self.meta[a], &self.meta[b]);
        x.bound < y.bound || (x.bound == y.bound && x.seq < y.seq)
    }

    fn sift_up(&mut self, mut h: usize) {
        while h > 0 {
            let p = (h - 1) / 2;
            if self.less(self.heap[h], self.heap[p]) {
                self.heap.swap(h, p);
                h = p;
            } else {
                break;
            }
        }
    }

    fn sift_down(&mut self, mut h: usize) {
        let len = self.heap.len();
        loop {
            let (l, r) = (2 * h + 1, 2 * h + 2);
            let mut best = h;
            if l < len && self.less(self.heap[l], self.heap[best]) {
                best = l;
            }
            if r < len && self.less(self.heap[r], self.heap[best]) {
                best = r;
            }
            if best == h {
                break;
            }
            self.heap.swap(h, best);
            h = best;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_best_bound_first_then_oldest() {
        let mut pool = NodePool::new(4, 1, 2);
        for b in [3.0, 1.0, 2.0, 1.0] {
            assert!(pool.push(b, b, 0, None, &[0.0], &[1.0], &[]));
        }
        assert!(!pool.push(0.0, 0.0, 0, None, &[0.0], &[1.0], &[]), "full");
        let order: Vec<(f64, u64)> = core::iter::from_fn(|| pool.pop(Pick::BestBound).map(|s| (pool.meta(s).bound, pool.meta(s).seq))).collect();
        assert_eq!(order, vec![(1.0, 2), (1.0, 4), (2.0, 3), (3.0, 1)]);
    }

    #[test]
    fn estimate_picks_leave_the_bound_order_intact() {
        let mut pool = NodePool::new(8, 1, 1);
        for (b, e) in [(1.0, 9.0), (2.0, 3.0), (3.0, 3.0), (4.0, 1.0)] {
            assert!(pool.push(b, e, 0, None, &[0.0], &[1.0], &[]));
        }
        let first = pool.pop(Pick::Estimate).unwrap();
        assert_eq!((pool.meta(first).bound, pool.meta(first).estimate), (4.0, 1.0));
        // A tie on the estimate goes to the older node.
        let second = pool.pop(Pick::Estimate).unwrap();
        assert_eq!(pool.meta(second).bound, 2.0);
        assert_eq!(pool.best_bound(), 1.0);
        let order: Vec<f64> = core::iter::from_fn(|| pool.pop(Pick::BestBound).map(|s| pool.meta(s).bound)).collect();
        assert_eq!(order, vec![1.0, 3.0]);
    }

    #[test]
    fn prune_keeps_the_heap_valid() {
        let mut pool = NodePool::new(8, 1, 1);
        for b in [5.0, 1.0, 4.0, 2.0, 3.0] {
            pool.push(b, b, 0, None, &[0.0], &[1.0], &[(0, ActiveBound::Upper)]);
        }
        pool.prune(3.5);
        assert_eq!(pool.len(), 3);
        let order: Vec<f64> = core::iter::from_fn(|| pool.pop(Pick::BestBound).map(|s| pool.meta(s).bound)).collect();
        assert_eq!(order, vec![1.0, 2.0, 3.0]);
        assert_eq!(pool.free_slots(), 8);
    }
}
