//! The solvers allocate nothing once they are set up: repeated solves, data
//! updates of the same pattern, warm starts and every branch-and-bound node run on
//! the memory sized at setup. A counting allocator checks it, per thread (the test
//! harness runs tests on several threads).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use solver::miqp::{MiqpSettings, MiqpSolver};
use solver::qp::QpSolver;
use solver::{QpProblem, Settings, VarKind};
use stepclimb_tests::miqp_gen::random_miqp;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

fn relaxed(mut p: QpProblem) -> QpProblem {
    p.kinds.iter_mut().for_each(|k| *k = VarKind::Continuous);
    p
}

#[test]
fn qp_solves_and_data_updates_allocate_nothing() {
    for seed in 0..20u64 {
        let prob = relaxed(random_miqp(seed, 4, 6, 8));
        let mut s = QpSolver::new(&prob, Settings::default()).unwrap();
        s.solve();
        let p2: Vec<f64> = prob.p.val().iter().map(|v| 1.5 * v).collect();
        let a2: Vec<f64> = prob.a.val().iter().map(|v| 0.9 * v).collect();
        let q2: Vec<f64> = prob.q.iter().map(|v| v - 0.1).collect();
        let count = allocations(|| {
            s.solve();
            s.update_p_values(&p2).unwrap();
            s.update_a_values(&a2).unwrap();
            s.update_q(&q2).unwrap();
            s.update_bounds(None, None, Some(&prob.lb), Some(&prob.ub)).unwrap();
            s.rescale().unwrap();
            s.solve();
            s.reset_warm_start();
            s.solve();
        });
        assert_eq!(count, 0, "seed {seed}: {count} allocations");
    }
}

#[test]
fn branch_and_bound_allocates_nothing_after_setup() {
    for seed in 0..20u64 {
        let prob = random_miqp(seed, 4, 10, 8);
        let mut s = MiqpSolver::new(&prob, MiqpSettings::default()).unwrap();
        // The first solve may still size buffers (the node pool's working sets).
        s.solve();
        let q2: Vec<f64> = prob.q.iter().map(|v| v + 0.05).collect();
        // Inequality rows only: new coefficients in an equality row rebuild the
        // equality elimination, which allocates (documented on `update_a_values`).
        let rows = prob.a.symbolic().row_idx();
        let a2: Vec<f64> =
            prob.a.val().iter().zip(rows).map(|(v, &i)| if prob.l[i] == prob.u[i] { *v } else { 1.1 * v }).collect();
        let count = allocations(|| {
            s.solve();
            s.update_q(&q2).unwrap();
            s.update_a_values(&a2).unwrap();
            s.solve();
        });
        let nodes = s.solve().nodes;
        assert_eq!(count, 0, "seed {seed}: {count} allocations ({nodes} nodes)");
    }
}
