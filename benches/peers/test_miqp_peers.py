"""Tests for miqp_peers.py and miqp_validate.py (run: `python3 -m pytest
benches/peers/test_miqp_peers.py` or `python3 benches/peers/test_miqp_peers.py`).
Needs numpy, scipy and daqp; no CPLEX or Gurobi. The tests that run our binary use
target/release/stepclimb (or $STEPCLIMB_BIN) and say so when they skip without it."""

from __future__ import annotations

import itertools
import math
import os
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import miqp_peers as mp  # noqa: E402
import miqp_validate as mv  # noqa: E402
from qps_reader import QP, QpsError  # noqa: E402

BIN = os.environ.get("STEPCLIMB_BIN", str(mp.REPO / "target" / "release" / "stepclimb"))


class Skip(Exception):
    pass


def _skip(why: str):
    try:
        import pytest
        pytest.skip(why)
    except ImportError:
        raise Skip(why)


def tiny() -> mp.MIQP:
    """min (x0-1.3)^2 + (x1+0.4)^2 + x0 x1/2 + 0.3 b0 - 0.2 b1 + 0.1 b2 + 2
    s.t. x2 = x0 + x1 - 0.5 b2 (equality through a continuous column),
         x0 <= 0.5 + 2 (1 - b0), -x1 <= 0.2 + 2 (1 - b1) (big-M rows),
         b0 + b1 + b2 >= 1, x0 - x1 in [-1, 1.5] (ranged), -1 <= x2 <= 1."""
    names = ["x0", "x1", "x2", "b0", "b1", "b2"]
    P = np.zeros((6, 6))
    P[0, 0] = P[1, 1] = 2.0
    P[0, 1] = P[1, 0] = 0.5
    q = np.array([-2.6, 0.8, 0.0, 0.3, -0.2, 0.1])
    c0 = 1.3 ** 2 + 0.4 ** 2 + 2.0
    A = np.array([[1.0, 1.0, -1.0, 0.0, 0.0, -0.5],
                  [1.0, 0.0, 0.0, 2.0, 0.0, 0.0],
                  [0.0, -1.0, 0.0, 0.0, 2.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                  [1.0, -1.0, 0.0, 0.0, 0.0, 0.0]])
    l = np.array([0.0, -math.inf, -math.inf, 1.0, -1.0])
    u = np.array([0.0, 2.5, 2.2, math.inf, 1.5])
    lb = np.array([-5.0, -5.0, -1.0, 0.0, 0.0, 0.0])
    ub = np.array([5.0, 5.0, 1.0, 1.0, 1.0, 1.0])
    qp = QP(name="tiny", var_names=names, row_names=["eq", "bm0", "bm1", "one", "rng"],
            P=sp.csc_matrix(P), q=q, c0=c0, A=sp.csc_matrix(A), l=l, u=u, lb=lb, ub=ub)
    return mp.MIQP(qp=qp, is_int=np.array([False, False, False, True, True, True]))


def brute_force(m: mp.MIQP) -> float:
    """Enumerate the binaries; each continuous QP is solved by DAQP (no binaries)."""
    import daqp
    best = math.inf
    ints = np.where(m.is_int)[0]
    for vals in itertools.product([0.0, 1.0], repeat=ints.size):
        qp = m.qp
        lb, ub = qp.lb.copy(), qp.ub.copy()
        lb[ints] = ub[ints] = vals
        A = qp.A.toarray()
        bu = np.clip(np.concatenate([ub, qp.u]), -1e30, 1e30)
        bl = np.clip(np.concatenate([lb, qp.l]), -1e30, 1e30)
        sense = np.where(np.concatenate([lb, qp.l]) == np.concatenate([ub, qp.u]), 5, 0)
        x, fval, flag, _ = daqp.solve(qp.P.toarray(), qp.q, A, bu, bl,
                                      sense.astype(np.intc), primal_tol=1e-10)
        if flag == 1:
            best = min(best, qp.objective(np.asarray(x)))
    return best


def test_reader_markers_bounds_and_default_integer_bounds():
    text = """NAME t
ROWS
 N obj
 L r1
COLUMNS
    x obj 1 r1 1
    M1 'MARKER' 'INTORG'
    i1 obj 2 r1 1
    i2 r1 1
    M1 'MARKER' 'INTEND'
    y obj 1
    i3 r1 1
RHS
    RHS r1 4 obj -1.5
BOUNDS
 UP BND i1 3
 BV BND i3
 UP BND y -2
 LI BND x -1
 UI BND x 7
ENDATA
"""
    m = mp.parse_miqp(text)
    assert m.qp.var_names == ["x", "i1", "i2", "y", "i3"]
    np.testing.assert_array_equal(m.is_int, [True, True, True, False, True])
    # i1: UP only -> [0, 3]; i2: untouched integer -> [0, 1]; y: negative UP -> [-inf, -2]
    np.testing.assert_array_equal(m.qp.lb, [-1, 0, 0, -math.inf, 0])
    np.testing.assert_array_equal(m.qp.ub, [7, 3, 1, -2, 1])
    assert m.unbounded_ints == ["i2"]
    assert m.qp.c0 == 1.5
    for bad in ("    M1 'MARKER' 'INTXX'", "    M1 'MARKER'"):
        try:
            mp.parse_miqp(text.replace("    M1 'MARKER' 'INTEND'", bad))
        except QpsError:
            pass
        else:
            raise AssertionError(f"accepted {bad!r}")


def test_writer_writes_a_free_row_as_an_n_row():
    m = tiny()
    qp = m.qp
    qp.A = sp.csc_matrix(sp.vstack([qp.A, sp.csr_matrix([[1.0, 2.0, 0.0, 0.0, 0.0, 0.0]])]))
    qp.l = np.append(qp.l, -math.inf)
    qp.u = np.append(qp.u, math.inf)
    qp.row_names = qp.row_names + ["free"]
    text = mp.write_mps(m, "freerow")
    rows = text.split("ROWS\n", 1)[1].split("COLUMNS", 1)[0].split("\n")
    assert rows[0] == " N  obj" and " N  free" in rows, rows
    assert "Inf" not in text.split("RHS\n", 1)[1].split("BOUNDS", 1)[0]
    back = mp.parse_miqp(text)
    want = tiny()
    assert back.qp.row_names == want.qp.row_names
    assert (back.qp.A != want.qp.A).nnz == 0
    np.testing.assert_array_equal(back.qp.l, want.qp.l)
    np.testing.assert_array_equal(back.qp.u, want.qp.u)


def test_writer_round_trip_tiny_and_random():
    models = [tiny()] + [mv.random_mpc(s) for s in (0, 7, 8)]
    for m in models:
        text = mp.write_mps(m, "rt")
        back = mp.parse_miqp(text)
        assert back.qp.var_names == m.qp.var_names and back.qp.row_names == m.qp.row_names
        np.testing.assert_array_equal(back.is_int, m.is_int)
        for a in ("lb", "ub", "l", "u", "q"):
            np.testing.assert_array_equal(getattr(back.qp, a), getattr(m.qp, a))
        assert back.qp.c0 == m.qp.c0
        assert (back.qp.A != m.qp.A).nnz == 0 and (back.qp.P != m.qp.P).nnz == 0
        assert not back.unbounded_ints
    try:
        bad = tiny()
        bad.qp.var_names[0] = "has space"
        mp.write_mps(bad)
    except ValueError:
        pass
    else:
        raise AssertionError("a name with a space was written")


def stay_put(m: mp.MIQP) -> np.ndarray:
    """A feasible point of a `feasible` random_mpc model: rest at p0 in box 0."""
    qp = m.qp
    x = np.zeros(qp.n)
    ix = {nm: j for j, nm in enumerate(qp.var_names)}
    p0 = [qp.l[qp.row_names.index(f"init_p{i}")] for i in range(2)]
    for nm, j in ix.items():
        if nm.startswith("p"):
            x[j] = p0[int(nm[1])]
        elif nm.startswith("d0_"):
            x[j] = 1.0
    return x


def test_condense_keeps_objective_and_feasible_set():
    rng = np.random.default_rng(1)
    feasible_points = {0: np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])}
    models = [tiny(), mv.random_mpc(3), mv.random_mpc(8)]
    feasible_points[1] = stay_put(models[1])
    for k, m in enumerate(models):
        cd = mp.condense(m)
        qp = m.qp
        if k in feasible_points:
            x = feasible_points[k]
            assert qp.max_violation(x) <= 1e-12
            y = x[cd.kept]
            np.testing.assert_allclose(cd.expand(y), x, atol=1e-9)
            vals = np.concatenate([y, cd.A @ y])
            assert np.all(vals <= cd.bu + 1e-9) and np.all(vals >= cd.bl - 1e-9)
        assert not np.any(m.is_int[cd.eliminated]), "an integer column was eliminated"
        nb = cd.kept.size
        # binaries are simple bounds with sense 16
        np.testing.assert_array_equal(cd.sense[:nb][m.is_int[cd.kept] & (qp.lb[cd.kept] <
                                      qp.ub[cd.kept])], 16)
        for _ in range(20):
            y = rng.uniform(-2, 2, size=nb)
            x = cd.expand(y)
            eq = qp.l == qp.u
            if eq.any() and cd.eq_kept == 0:  # x satisfies every equality row, for any y
                r = qp.A.toarray()[eq] @ x - qp.l[eq]
                assert np.abs(r).max() < 1e-8, np.abs(r).max()
            obj_c = 0.5 * y @ cd.H @ y + cd.f @ y + cd.const
            assert abs(obj_c - qp.objective(x)) < 1e-8 * max(1, abs(obj_c))
            # DAQP's rows hold iff the original rows and bounds hold
            vals = np.concatenate([y, cd.A @ y])
            ok_c = np.all(vals <= cd.bu + 1e-9) and np.all(vals >= cd.bl - 1e-9)
            ok_o = qp.max_violation(x) <= 1e-9
            assert ok_c == ok_o


def test_condense_dependent_equalities():
    m = tiny()
    qp = m.qp
    # add a copy of the equality row (dependent, consistent) and then an inconsistent one
    A = sp.vstack([qp.A, qp.A[0]]).tocsc()
    m2 = mp.MIQP(qp=QP(name="d", var_names=qp.var_names, row_names=qp.row_names + ["eq2"],
                       P=qp.P, q=qp.q, c0=qp.c0, A=A, l=np.append(qp.l, 0.0),
                       u=np.append(qp.u, 0.0), lb=qp.lb, ub=qp.ub), is_int=m.is_int)
    cd = mp.condense(m2)
    assert cd.eq_dropped == 1 and not cd.infeasible
    m2.qp.l[-1] = m2.qp.u[-1] = 1.0
    assert "inconsistent" in mp.condense(m2).infeasible
    wide = tiny()
    wide.qp.ub[3] = 2.0
    try:
        mp.condense(wide)
    except mp.CondenseError:
        pass
    else:
        raise AssertionError("an integer of width 2 was accepted")


def test_daqp_bnb_on_condensed_matches_brute_force():
    m = tiny()
    ref = brute_force(m)
    o = mp.run_daqp(m, time_limit=10.0, repeat=1)
    assert o.status in (mp.OPTIMAL, mp.OPTIMAL_INEXACT), o.detail
    j = mp.check_point(m, o.x)
    assert abs(j["objective"] - ref) <= 1e-7 * max(1, abs(ref)), (j, ref)
    assert j["max_int_violation"] < 1e-9 and j["max_rel_violation"] < 1e-8


def test_ours_on_written_tiny_problem(tmp_path=None):
    if not os.path.isfile(BIN):
        _skip(f"our binary {BIN} not built (cargo build --release -p robot)")
    import tempfile
    folder = Path(tmp_path) if tmp_path else Path(tempfile.mkdtemp())
    m = tiny()
    path = folder / "tiny.mps"
    path.write_text(mp.write_mps(m, "tiny"))
    o = mp.run_ours(BIN, str(path), m, 10.0, 1)
    assert o.status == mp.OPTIMAL, o.detail
    assert not o.problems, o.problems
    ref = brute_force(m)
    obj = mp.check_point(m, o.x)["objective"]
    assert abs(obj - ref) <= 1e-6 * max(1, abs(ref)), (obj, ref)
    assert abs(o.reported_objective - ref) <= 1e-6 * max(1, abs(ref))
    # an infeasible variant: b0 + b1 + b2 >= 1 with all three fixed to 0
    m.qp.ub[3:] = 0.0
    path.write_text(mp.write_mps(m, "tinyinf"))
    o = mp.run_ours(BIN, str(path), m, 10.0, 1)
    assert o.status == mp.INFEASIBLE, o.detail


def test_ratio_agreement_and_summary():
    def e(status, obj=None, t=None):
        return {"status": status, "objective": obj, "time_s": t}
    cp = e(mp.OPTIMAL, 10.0, 0.02)
    assert mp.agrees(e(mp.OPTIMAL, 10.0 + 9e-6, 1), cp)        # 9e-7 relative
    assert not mp.agrees(e(mp.OPTIMAL, 10.0 + 2e-5, 1), cp)
    assert mp.agrees(e(mp.OPTIMAL, 0.5e-6), e(mp.OPTIMAL, 0.0))  # max(1, |ref|) scale
    assert not mp.agrees(e(mp.TIME_LIMIT, 10.0), cp)
    assert mp.agrees(e(mp.INFEASIBLE), e(mp.INF_OR_UNBD))
    assert mp.agrees(e(mp.OPTIMAL_INEXACT, 10.0), cp)
    assert mp.agrees(e(mp.NOT_RUN), cp) is None
    assert mp.agrees(cp, e(mp.TIME_LIMIT)) is None
    assert mp.ratio(e(mp.OPTIMAL, 1, 0.3), e(mp.OPTIMAL, 1, 0.1)) == 0.3 / 0.1
    assert mp.ratio(e(mp.OPTIMAL, 1, 0.3), e(mp.TIME_LIMIT, 1, 0.1)) is None
    assert mp.ratio(e(mp.INFEASIBLE, None, 0.5), e(mp.INFEASIBLE, None, 0.25)) == 2.0

    def inst(tours, tcp, tsc, sc_status=mp.OPTIMAL, sc_obj=1.0):
        rows = {"ours": e(mp.OPTIMAL, 1.0, tours), "cplex": e(mp.OPTIMAL, 1.0, tcp),
                "scip": e(sc_status, sc_obj, tsc)}
        for s, r in rows.items():
            r["ratio_ours_over"] = mp.ratio(rows["ours"], r) if s != "ours" else None
            r["agrees_cplex"] = mp.agrees(r, rows["cplex"]) if s != "cplex" else None
        return {"solvers": rows}
    insts = [inst(1, 1, 4), inst(2, 1, 1), inst(3, 1, 2, sc_obj=1.1),
             inst(1, 2, 1, sc_status=mp.TIME_LIMIT)]
    s = mp.summarize(insts, ["ours", "cplex", "scip"])
    assert s["cplex"]["ratios"] == 4 and s["cplex"]["median_ratio"] == 1.5
    assert s["cplex"]["worst_ratio"] == 3.0 and s["cplex"]["best_ratio"] == 0.5
    assert s["scip"]["ratios"] == 3 and s["scip"]["median_ratio"] == 1.5  # 0.25, 2, 1.5
    assert (s["scip"]["agree_cplex"], s["scip"]["compared_cplex"]) == (2, 4)
    assert (s["ours"]["agree_cplex"], s["ours"]["compared_cplex"]) == (4, 4)
    assert s["scip"]["statuses"] == {mp.OPTIMAL: 3, mp.TIME_LIMIT: 1}


def test_validate_generator_and_checks():
    for seed in range(10):
        m = mv.random_mpc(seed)
        assert 100 <= m.qp.n <= 250 and 50 <= m.n_int - np.sum(m.qp.lb[m.is_int] ==
                                                               m.qp.ub[m.is_int]) <= 110, \
            (seed, m.qp.n, m.n_int)
        assert np.all(np.linalg.eigvalsh(m.qp.P.toarray()) >= -1e-12)  # convex
    assert [mv.kind_of(s) for s in range(10)] == ["feasible"] * 7 + ["reach", "switch", "reach"]
    assert mv.parse_seeds("0-2,5") == [0, 1, 2, 5]
    ok = {"status": mp.OPTIMAL, "objective": 1.0, "max_rel_violation": 0.0,
          "max_int_violation": 0.0, "notes": []}
    assert mv.check_one(ok, dict(ok, detail=""), 1e-6) == []
    assert mv.check_one(dict(ok, objective=1.1), dict(ok, detail=""), 1e-6)
    assert mv.check_one(dict(ok, status=mp.INFEASIBLE), dict(ok, detail=""), 1e-6)
    assert mv.check_one(dict(ok, max_int_violation=0.4), dict(ok, detail=""), 1e-6)


def test_warm_mode_on_the_experiment_loop():
    if not os.path.isfile(BIN):
        _skip(f"our binary {BIN} not built (cargo build --release -p robot)")
    try:
        import cplex  # noqa: F401
    except ImportError:
        _skip("cplex not installed (pip install -r .ci/requirements.txt)")
    import contextlib
    import io
    import json
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        rc = mp.main(["--warm", "experiment", "--solvers", "ours,cplex", "--repeat", "1",
                      "--bin", BIN, "--json"])
    assert rc == 0
    out = json.loads(buf.getvalue())
    rows, summ = out["samples"], out["summary"]
    assert len(rows) > 10 and [r["k"] for r in rows] == list(range(len(rows)))
    assert all(r["warm"]["status"] == mp.OPTIMAL for r in rows)
    # Every warm plan is CPLEX's optimum of the exported problem.
    assert summ["warm"]["compared_cplex"] == len(rows)
    assert summ["warm"]["agree_cplex"] == len(rows), summ["warm"]
    assert summ["warm"]["starts_used"] >= len(rows) - 3, summ["warm"]
    d = summ["cplex"]
    assert d["ratios"] == len(rows) and d["best_ratio"] <= d["median_ratio"] <= d["worst_ratio"]


def test_bad_input_fails_loudly():
    try:
        mp.collect(["/nonexistent/dir"])
    except SystemExit as e:
        assert "does not exist" in str(e)
    else:
        raise AssertionError("missing path accepted")
    try:
        mp.parse_limits("daqp=0")
    except ValueError:
        pass
    else:
        raise AssertionError("zero limit accepted")
    assert mp.parse_limits("daqp=10,scip=2.5") == {"daqp": 10.0, "scip": 2.5}
    assert mp.main(["--warm", "/tmp"]) == 2
    assert mp.main(["--warm", "experiment", "/tmp"]) == 2


if __name__ == "__main__":
    tests = [(k, v) for k, v in sorted(globals().items()) if k.startswith("test_")]
    failed = 0
    for name, fn in tests:
        try:
            fn()
            print(f"ok   {name}")
        except Skip as s:
            print(f"skip {name}: {s}")
        except Exception as exc:  # report every failure, not only the first
            failed += 1
            print(f"FAIL {name}: {type(exc).__name__}: {exc}")
    print(f"{len(tests) - failed} passed or skipped, {failed} failed")
    sys.exit(1 if failed else 0)
