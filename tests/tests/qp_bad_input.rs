//! Bad input gets a clear `Err` naming what is wrong, never a panic or a status.

use solver::problem::csc_from_triplets;
use solver::{Error, QpProblem, QpSolver, Settings};

fn small() -> QpProblem {
    // min x0² + x1² + x0  s.t.  0 ≤ x0 + x1 ≤ 1,  -1 ≤ x ≤ 1
    QpProblem::new(
        csc_from_triplets(2, 2, &[(0, 0, 2.0), (1, 1, 2.0)]).unwrap(),
        vec![1.0, 0.0],
        0.0,
        csc_from_triplets(1, 2, &[(0, 0, 1.0), (0, 1, 1.0)]).unwrap(),
        vec![0.0],
        vec![1.0],
        vec![-1.0; 2],
        vec![1.0; 2],
    )
    .unwrap()
}

fn err_of(p: QpProblem) -> Error {
    match QpSolver::new(&p, Settings::default()) {
        Ok(_) => panic!("bad input must be refused"),
        Err(e) => e,
    }
}

#[test]
fn mismatched_dimensions() {
    let mut p = small();
    p.q.push(0.0);
    assert!(matches!(err_of(p), Error::DimensionMismatch { what: "P rows", .. }));
    let mut p = small();
    p.u.pop();
    assert!(matches!(err_of(p), Error::DimensionMismatch { what: "u", .. }));
    let mut p = small();
    p.lb.push(0.0);
    assert!(matches!(err_of(p), Error::DimensionMismatch { what: "lb", .. }));
}

#[test]
fn nan_and_inf_in_data() {
    let mut p = small();
    p.q[1] = f64::NAN;
    assert!(matches!(err_of(p), Error::NonFinite { what: "q", index: 1, .. }));
    let mut p = small();
    p.p.val_mut()[0] = f64::INFINITY;
    assert!(matches!(err_of(p), Error::NonFinite { what: "P", .. }));
    let mut p = small();
    p.a.val_mut()[1] = f64::NAN;
    assert!(matches!(err_of(p), Error::NonFinite { what: "A", .. }));
    let mut p = small();
    p.l[0] = f64::NAN;
    assert!(matches!(err_of(p), Error::InvalidBounds { .. }));
    let mut p = small();
    p.c0 = f64::NAN;
    assert!(matches!(err_of(p), Error::NonFinite { what: "c0", .. }));
}

#[test]
fn crossed_bounds() {
    let mut p = small();
    p.l[0] = 2.0;
    let e = err_of(p);
    assert!(matches!(e, Error::InvalidBounds { index: 0, .. }), "{e}");
    assert!(e.to_string().contains("lower bound 2 is above upper bound 1"), "{e}");
    let mut p = small();
    p.lb[1] = f64::INFINITY;
    p.ub[1] = f64::INFINITY;
    assert!(matches!(err_of(p), Error::InvalidBounds { index: 1, .. }));
}

#[test]
fn nonsymmetric_p() {
    let mut p = small();
    p.p = csc_from_triplets(2, 2, &[(0, 0, 2.0), (1, 1, 2.0), (0, 1, 0.5)]).unwrap();
    let e = err_of(p);
    assert!(matches!(e, Error::NotSymmetric { row: 0, col: 1, .. }), "{e}");
}

#[test]
fn indefinite_p_found_in_factorisation() {
    let mut p = small();
    p.p = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, 1.0), (0, 1, 2.0), (1, 0, 2.0)]).unwrap();
    assert!(matches!(err_of(p), Error::NotConvex { .. }));
    let mut p = small();
    p.p = csc_from_triplets(2, 2, &[(0, 0, 1.0), (1, 1, -1e-3)]).unwrap();
    assert!(matches!(err_of(p), Error::NotConvex { column: 1, .. }));
}

#[test]
fn invalid_settings() {
    assert!(matches!(Settings::builder().eps_primal(0.0).build(), Err(Error::InvalidSetting { name: "eps_primal", .. })));
    assert!(matches!(Settings::builder().eps_dual(f64::NAN).build(), Err(Error::InvalidSetting { name: "eps_dual", .. })));
    assert!(matches!(Settings::builder().max_iter(0).build(), Err(Error::InvalidSetting { name: "max_iter", .. })));
    assert!(matches!(Settings::builder().time_limit(-1.0).build(), Err(Error::InvalidSetting { name: "time_limit", .. })));
    assert!(Settings::builder().time_limit(f64::INFINITY).build().is_ok());
}

#[test]
fn invalid_miqp_settings() {
    use solver::miqp::MiqpSettings;
    let name_of = |r: Result<MiqpSettings, Error>| match r {
        Err(Error::InvalidSetting { name, .. }) => name,
        other => panic!("expected InvalidSetting, got {other:?}"),
    };
    assert_eq!(name_of(MiqpSettings::builder().strong_max_iter(0).build()), "strong_max_iter");
    assert_eq!(name_of(MiqpSettings::builder().node_limit(0).build()), "node_limit");
    assert_eq!(name_of(MiqpSettings::builder().rel_gap(f64::NAN).build()), "rel_gap");
    assert_eq!(name_of(MiqpSettings::builder().int_tol(0.5).build()), "int_tol");
    assert_eq!(name_of(MiqpSettings::builder().max_open_nodes(1).build()), "max_open_nodes");
    assert_eq!(name_of(MiqpSettings::builder().binary_regularization(-1.0).build()), "binary_regularization");
    assert!(MiqpSettings::builder().strong_max_iter(1).build().is_ok());
    let mut s = QpSolver::new(&small(), Settings::default()).unwrap();
    assert!(matches!(s.set_max_iter(0), Err(Error::InvalidSetting { name: "max_iter", .. })));
    assert!(s.set_max_iter(1).is_ok());
}

#[test]
fn bad_updates_are_refused_and_leave_the_solver_usable() {
    let mut s = QpSolver::new(&small(), Settings::default()).unwrap();
    assert!(matches!(s.update_q(&[1.0]), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(s.update_q(&[f64::NAN, 0.0]), Err(Error::NonFinite { .. })));
    assert!(matches!(s.update_bounds(Some(&[3.0]), None, None, None), Err(Error::InvalidBounds { .. })));
    assert!(matches!(s.update_p_values(&[1.0, -5.0]), Err(Error::NotConvex { .. })));
    assert!(s.set_working_set(&[(7, solver::solution::ActiveBound::Upper)]).is_err());
    let sol = s.solve();
    assert_eq!(sol.status, solver::Status::Optimal);
    // min x0² + x1² + x0 with x0 + x1 ≥ 0: x0 = -1/4, x1 = 1/4.
    assert!((sol.x[0] + 0.25).abs() < 1e-12 && (sol.x[1] - 0.25).abs() < 1e-12, "{:?}", sol.x);
}

#[test]
fn integer_columns_are_refused_by_the_qp_solver() {
    let mut p = small();
    p.kinds[0] = solver::VarKind::Integer;
    assert!(matches!(err_of(p), Error::HasIntegers { count: 1 }));
}
