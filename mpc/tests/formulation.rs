//! The MIQP builder: sizes, big-M values, updates, export (no solving).

use mpc::{Formulation, HeadState, Params, StepEstimate};
use proptest::prelude::*;
use solver::mps::{parse_str, write_string, Format};
use solver::VarKind;

#[test]
fn example1_sizes() {
    let f = Formulation::new(&Params::example1()).unwrap();
    let pr = &f.problem;
    // X 4·21 + U 2·20 + κ 5·20 + W 20.
    assert_eq!((pr.n(), pr.num_integers()), (244, 100));
    // init 4 + dyn 80 + W 20 + regions 8·20 + (23)(24)(25) 3·20.
    assert_eq!(pr.m(), 324);
    let mut p = Params::example1();
    p.transition = true;
    assert_eq!(Formulation::new(&p).unwrap().problem.m(), 324 + 160);
    for (j, k) in pr.kinds.iter().enumerate() {
        if *k == VarKind::Integer {
            assert_eq!((pr.lb[j], pr.ub[j]), (0.0, 1.0), "{}", f.col_names[j]);
        }
    }
}

#[test]
fn names_are_readable_and_mps_round_trips() {
    let f = Formulation::new(&Params::example1()).unwrap();
    for want in ["x_3", "z_0", "vx_20", "ux_0", "kappa2_5", "kappa5_20", "w_1"] {
        assert!(f.col_names.iter().any(|c| c == want), "{want}");
    }
    for want in ["init_x", "dyn_vz_20", "wdef_1", "reg4_xlo_7", "onereg_3", "obs_20", "gate_1"] {
        assert!(f.row_names.iter().any(|c| c == want), "{want}");
    }
    let text = write_string(&f.mps_model("example1"), Format::Free).unwrap();
    let back = parse_str(&text, Format::Free).unwrap();
    assert_eq!(back.col_names, f.col_names);
    assert_eq!(back.row_names, f.row_names);
    assert_eq!(back.problem.num_integers(), 100);
    assert_eq!(back.problem.a.val().len(), f.problem.a.val().len());
    let x = vec![0.1; f.problem.n()];
    assert!((back.problem.objective(&x) - f.problem.objective(&x)).abs() < 1e-9);
}

fn est_strategy() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (0.6f64..2.0, 0.03f64..0.2, 0.0f64..0.05, 0.0f64..0.05)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Every big-M is large enough for every trajectory the bounds allow (random
    /// admissible inputs, simulated), and the update keeps the pattern.
    #[test]
    fn big_m_covers_every_admissible_trajectory(
        (xs, zs, xe, ze) in est_strategy(),
        x0 in 0.0f64..1.5, z0 in 0.0f64..0.2, v0 in -0.2f64..0.2,
        m in 0u32..20, n in 1usize..12, transition: bool,
        seed in any::<u64>(),
    ) {
        let mut p = Params::example1();
        p.horizon = n;
        p.transition = transition;
        let mut f = Formulation::new(&p).unwrap();
        let nnz = f.problem.a.val().len();
        let est = StepEstimate { x_s: xs, z_s: zs, x_err: xe, z_err: ze };
        let s0 = HeadState { x: x0, z: z0, vx: v0, vz: 0.0 };
        f.update(s0, m, est).unwrap();
        prop_assert_eq!(f.problem.a.val().len(), nnz);
        f.problem.validate().unwrap();
        // Random inputs that keep the velocity bounds, all binaries 1 (every region
        // row relaxed by its M): every region, transition and (24) row must hold.
        let lay = f.layout.clone();
        let mut rng = seed;
        let mut next = || { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; (rng >> 11) as f64 / (1u64 << 53) as f64 };
        let d = p.prediction_period();
        let mut xv = vec![0.0; f.problem.n()];
        let mut st = [x0, z0, v0, 0.0];
        xv[..4].copy_from_slice(&st);
        for t in 0..n {
            let mut u = [0.0; 2];
            for i in 0..2 {
                let lo = (-p.a_max[i]).max((-p.v_max[i] - st[2 + i]) / d);
                let hi = p.a_max[i].min((p.v_max[i] - st[2 + i]) / d);
                u[i] = if lo <= hi { lo + (hi - lo) * next() } else { 0.0 };
            }
            st = [st[0] + d * st[2] + 0.5 * d * d * u[0], st[1] + d * st[3] + 0.5 * d * d * u[1], st[2] + d * u[0], st[3] + d * u[1]];
            // Keep z inside [0, l] by reflecting the sample if needed (a bound, not a row).
            if st[1] < 0.0 || st[1] > p.l { return Ok(()); }
            xv[lay.u(t, 0)] = u[0];
            xv[lay.u(t, 1)] = u[1];
            xv[lay.x(t + 1, 0)..lay.x(t + 1, 0) + 4].copy_from_slice(&st);
            for r in 1..=5 { xv[lay.kappa(t + 1, r)] = 1.0; }
            xv[lay.w(t + 1)] = st[1];
        }
        // Rows relaxed by a big-M must hold; (23) and (25) do not hold with all κ = 1.
        let mut ax = vec![0.0; f.problem.m()];
        solver::problem::csc_matvec(&f.problem.a, &xv, &mut ax);
        let mut checked = 0;
        for (i, name) in f.row_names.iter().enumerate() {
            if name.starts_with("reg") || name.starts_with("trans") || name.starts_with("obs_") {
                checked += 1;
                prop_assert!(ax[i] <= f.problem.u[i] + 1e-9, "{} = {} > {}", name, ax[i], f.problem.u[i]);
            }
        }
        prop_assert_eq!(checked, n * (if transition { 17 } else { 9 }));
    }
}

#[test]
fn update_rejects_bad_samples() {
    let mut f = Formulation::new(&Params::example1()).unwrap();
    let s = HeadState { x: 0.7, z: 0.0, vx: 0.0, vz: 0.0 };
    let e = StepEstimate { x_s: 1.0, z_s: 0.15, x_err: 0.03, z_err: 0.03 };
    assert!(f.update(HeadState { x: f64::NAN, ..s }, 3, e).is_err());
    assert!(f.update(s, 3, StepEstimate { z_s: 0.3, ..e }).is_err());
    assert!(f.update(s, 3, StepEstimate { x_err: -1.0, ..e }).is_err());
    assert!(f.update(s, 3, e).is_ok());
}
