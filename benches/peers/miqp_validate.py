#!/usr/bin/env python3
"""Random MIQPs of the size of our MPC problems, written as free-format MPS, solved by
our binary and by a reference solver (CPLEX by default); checks that the statuses
agree and that the objectives agree to 1e-6 relative. Exits 1 on any disagreement.
See README.md in this folder.

    python3 benches/peers/miqp_validate.py [--seeds 0-27] [--keep DIR]

Each instance is a point mass in the plane over N steps (state p, v; input u;
double-integrator dynamics as equality rows), that must be in one of R boxes at each
step: binaries d[k,r] with sum_r d[k,r] = 1 (or >= 1) and big-M rows
lo_r - M(1 - d[k,r]) <= p_k <= hi_r + M(1 - d[k,r]). The cost is convex quadratic in
p, v, u (random diagonal plus a random low-rank coupling of the inputs), with a random
linear cost on the binaries (zero in some instances, so that P is singular in them).
Kinds (chosen by seed):
  feasible  the boxes chain from the start to near the goal; staying put is feasible.
  reach     infeasible: p_N must lie in a box farther than N steps at top speed can go
            (the continuous relaxation is infeasible too).
  switch    infeasible only with integer d: two boxes separated by a gap wider than
            one step can cross, start in one and end in the other; fractional d relax
            the big-M rows, so the relaxation is feasible.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

import miqp_peers as mp  # noqa: E402
from qps_reader import QP  # noqa: E402

KINDS = ("feasible", "reach", "switch")


def kind_of(seed: int) -> str:
    """Seven in ten feasible; the rest alternate between the two infeasible kinds."""
    r = seed % 10
    return "feasible" if r < 7 else ("reach" if r in (7, 9) else "switch")


def random_mpc(seed: int, kind: str | None = None) -> mp.MIQP:
    rng = np.random.default_rng(seed)
    kind = kind or kind_of(seed)
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}")
    dom = 10.0
    if kind == "switch":  # steps long enough that the relaxation can cross the gap
        dt, vmax = float(rng.uniform(0.2, 0.3)), float(rng.uniform(1.5, 2.0))
        N = int(rng.integers(25, 36))
        R = 2
    else:
        dt, vmax = float(rng.uniform(0.1, 0.3)), float(rng.uniform(0.5, 2.0))
        N = int(rng.integers(12, 21))
        R = int(np.clip(round(rng.uniform(50, 100) / N), 3, 6))
    umax = float(rng.uniform(1.0, 4.0))
    p0 = rng.uniform(1.0, 3.0, size=2)
    if kind == "reach":  # keep the unreachable target inside the domain
        need = 1.1 * N * (dt * vmax + 0.5 * dt * dt * umax)
        room = dom - 0.5 - p0[0]
        if need > room:
            vmax *= room / need
            umax *= room / need
    step = dt * vmax  # per axis |p_{k+1} - p_k| <= dt vmax + dt^2/2 umax
    # boxes
    boxes = []
    if kind == "switch":
        gap = 1.5 * (step + 0.5 * dt * dt * umax) + 0.1
        a_hi = p0[0] + rng.uniform(0.2, 1.0)
        boxes.append((np.array([p0[0] - 1.0, p0[1] - 1.0]), np.array([a_hi, p0[1] + 1.0])))
        boxes.append((np.array([a_hi + gap, p0[1] - 1.0]),
                      np.array([a_hi + gap + 2.0, p0[1] + 1.0])))
    else:
        c = p0.copy()
        for r in range(R):
            half = rng.uniform(0.5, 1.5, size=2)
            boxes.append((np.clip(c - half, 0, dom), np.clip(c + half, 0, dom)))
            c = np.clip(c + rng.uniform(-0.5, 1.5, size=2) * half, 0.5, dom - 0.5)
    goal = rng.uniform(4.0, 9.0, size=2)
    M = float(rng.uniform(1.0, 3.0)) * dom

    names: list[str] = []
    lb: list[float] = []
    ub: list[float] = []
    is_int: list[bool] = []

    def var(nm, lo, hi, integer=False):
        names.append(nm); lb.append(lo); ub.append(hi); is_int.append(integer)
        return len(names) - 1

    P_ix = {}
    p = [[var(f"p{i}_{k}", 0.0, dom) for i in range(2)] for k in range(N + 1)]
    v = [[var(f"v{i}_{k}", -vmax, vmax) for i in range(2)] for k in range(N + 1)]
    u = [[var(f"u{i}_{k}", -umax, umax) for i in range(2)] for k in range(N)]
    # binaries are interleaved per step, like the planner's kappa columns
    d = [[var(f"d{r}_{k}", 0.0, 1.0, True) for r in range(R)] for k in range(N + 1)]
    for i in range(2):  # p_0, v_0 free: fixed by the init rows
        lb[p[0][i]], ub[p[0][i]] = -math.inf, math.inf
        lb[v[0][i]], ub[v[0][i]] = -math.inf, math.inf
    for r in range(R):  # d at step 0 fixed (the start box), as exported plans have
        lb[d[0][r]] = ub[d[0][r]] = 1.0 if r == 0 else 0.0
    if kind == "reach":  # p_N[0] beyond what N steps at top speed reach
        far = p0[0] + 1.05 * N * (step + 0.5 * dt * dt * umax)
        if not far < dom:
            raise AssertionError("reach instance: target outside the domain")
        lb[p[N][0]] = far
    if kind == "switch":
        for i in range(2):
            lb[p[N][i]], ub[p[N][i]] = boxes[1][0][i], boxes[1][1][i]
    n = len(names)

    rows_i: list[int] = []
    rows_j: list[int] = []
    rows_v: list[float] = []
    rl: list[float] = []
    ru: list[float] = []
    rnames: list[str] = []

    def row(nm, coefs, lo, hi):
        i = len(rnames)
        rnames.append(nm)
        for j, a in coefs:
            rows_i.append(i); rows_j.append(j); rows_v.append(a)
        rl.append(lo); ru.append(hi)

    v0 = np.zeros(2)
    for i in range(2):
        row(f"init_p{i}", [(p[0][i], 1.0)], p0[i], p0[i])
        row(f"init_v{i}", [(v[0][i], 1.0)], v0[i], v0[i])
    for k in range(N):
        for i in range(2):
            row(f"dyn_p{i}_{k}", [(p[k + 1][i], 1.0), (p[k][i], -1.0), (v[k][i], -dt),
                                  (u[k][i], -0.5 * dt * dt)], 0.0, 0.0)
            row(f"dyn_v{i}_{k}", [(v[k + 1][i], 1.0), (v[k][i], -1.0), (u[k][i], -dt)],
                0.0, 0.0)
    one_eq = bool(rng.integers(0, 2))
    for k in range(1, N + 1):
        coefs = [(d[k][r], 1.0) for r in range(R)]
        row(f"one_{k}", coefs, 1.0, 1.0 if one_eq else math.inf)
        for r in range(R):
            lo, hi = boxes[r]
            for i in range(2):
                # p - M(1-d) <= hi  ->  p + M d <= hi + M
                row(f"bmhi{i}_{r}_{k}", [(p[k][i], 1.0), (d[k][r], M)], -math.inf, hi[i] + M)
                # p + M(1-d) >= lo  ->  p - M d >= lo - M
                row(f"bmlo{i}_{r}_{k}", [(p[k][i], 1.0), (d[k][r], -M)], lo[i] - M, math.inf)
    m = len(rnames)
    A = sp.csc_matrix((rows_v, (rows_i, rows_j)), shape=(m, n))

    # cost: sum_k q_p |p_k - goal|^2 + q_v |v_k|^2 + u' (r I + L L') u + c_d' d
    qp_w = rng.uniform(0.5, 2.0)
    qv_w = rng.uniform(0.01, 0.2)
    Pd = np.zeros(n)
    q = np.zeros(n)
    c0 = 0.0
    for k in range(N + 1):
        wk = qp_w * (3.0 if k == N else 1.0)
        for i in range(2):
            Pd[p[k][i]] += 2 * wk
            q[p[k][i]] += -2 * wk * goal[i]
            c0 += wk * goal[i] ** 2
            Pd[v[k][i]] += 2 * qv_w
    blocks = []
    for k in range(N):
        L = rng.normal(size=(2, 1)) * 0.3
        Bk = 2 * (rng.uniform(0.05, 0.5) * np.eye(2) + L @ L.T)
        blocks.append(([u[k][0], u[k][1]], Bk))
    Pi, Pj, Pv = list(range(n)), list(range(n)), list(Pd)
    for ix, Bk in blocks:
        for a in range(2):
            for b in range(2):
                Pi.append(ix[a]); Pj.append(ix[b]); Pv.append(Bk[a, b])
    P = sp.csc_matrix((Pv, (Pi, Pj)), shape=(n, n))
    P.eliminate_zeros()
    if rng.uniform() < 0.5:
        for k in range(1, N + 1):
            for r in range(R):
                q[d[k][r]] = rng.uniform(0.0, 0.2)
    c0 += float(rng.uniform(-5, 5))
    qpm = QP(name=f"rnd{seed}", var_names=names, row_names=rnames, P=P, q=q, c0=c0, A=A,
             l=np.array(rl), u=np.array(ru), lb=np.array(lb), ub=np.array(ub))
    return mp.MIQP(qp=qpm, is_int=np.array(is_int))


def parse_seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in filter(None, (t.strip() for t in text.split(","))):
        a, dash, b = part.partition("-")
        try:
            lo = int(a)
            hi = int(b) if dash else lo
        except ValueError:
            raise SystemExit(f"error: bad --seeds item '{part}' (use e.g. 0-27,40,41)")
        if hi < lo:
            raise SystemExit(f"error: bad --seeds range '{part}'")
        out += range(lo, hi + 1)
    if not out:
        raise SystemExit("error: --seeds is empty")
    return out


def check_one(res_ours: dict, res_ref: dict, tol: float) -> list[str]:
    """Reasons for disagreement (empty: agreement)."""
    why = []
    so, sr = res_ours["status"], res_ref["status"]
    if sr not in mp.CONCLUSIVE:
        why.append(f"reference did not conclude ({sr}: {res_ref['detail']})")
    elif not mp.statuses_agree(so, sr):
        why.append(f"status: ours {so}, reference {sr}")
    elif sr == mp.OPTIMAL:
        dif = mp.rel_diff(res_ours["objective"], res_ref["objective"])
        if dif is None or dif > tol:
            why.append(f"objective: ours {res_ours['objective']}, reference "
                       f"{res_ref['objective']} (rel diff {dif})")
    if so == mp.OPTIMAL:
        v, iv = res_ours["max_rel_violation"], res_ours["max_int_violation"]
        if v is None:
            why.append("ours optimal without a usable x")
        else:
            if v > 1e-6:
                why.append(f"ours x violates a row/bound by {v:.2g} (relative)")
            if iv > 1e-6:
                why.append(f"ours x is {iv:.2g} from integral")
    why += [p for p in res_ours.get("notes", []) if p.startswith("binary read")]
    return why


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-29", help="e.g. 0-29 or 3,7,100-110 "
                    "(kind by seed mod 10: 0-6 feasible, 7 and 9 reach, 8 switch)")
    ap.add_argument("--reference", choices=("cplex", "gurobi", "scip"), default="cplex")
    ap.add_argument("--time-limit", type=float, default=10.0, help="per solve, seconds "
                    "(a time_limit of ours where the reference concludes is a disagreement)")
    ap.add_argument("--tol", type=float, default=mp.AGREE_TOL)
    ap.add_argument("--bin", default=str(mp.REPO / "target" / "release" / "stepclimb"))
    ap.add_argument("--keep", metavar="DIR", help="write the MPS files here and keep them "
                    "(default: a temporary folder, kept only if something disagrees)")
    a = ap.parse_args(argv)
    seeds = parse_seeds(a.seeds)
    if not os.path.isfile(a.bin):
        print(f"error: our binary {a.bin} not found; build it with `cargo build --release "
              "-p robot` or pass --bin", file=sys.stderr)
        return 2
    try:
        __import__({"cplex": "cplex", "gurobi": "gurobipy", "scip": "pyscipopt"}[a.reference])
    except ImportError as e:
        print(f"error: reference solver {a.reference} not installed ({e}); "
              "pip install -r benches/peers/requirements.txt", file=sys.stderr)
        return 2
    run_ref = {"cplex": mp.run_cplex, "gurobi": mp.run_gurobi, "scip": mp.run_scip}[a.reference]
    folder = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="miqp_validate_"))
    folder.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    bad: list[tuple[int, str, list[str]]] = []
    counts: dict[str, list[int]] = {k: [0, 0] for k in KINDS}  # agreed, run
    rels: list[float] = []
    times: dict[str, list[float]] = {"ours": [], "ref": []}
    print(f"{'seed':>5s} {'kind':8s} {'n':>4s} {'m':>4s} {'int':>4s} {'ours':>11s} "
          f"{'ref':>11s} {'obj ours':>16s} {'rel diff':>9s} {'ms ours':>8s} {'ms ref':>8s}  verdict")
    for seed in seeds:
        kind = kind_of(seed)
        model = random_mpc(seed, kind)
        path = folder / f"rnd_{seed:04d}_{kind}.mps"
        path.write_text(write_mps_checked(model, f"rnd{seed}"))
        outs = {"ours": mp.run_ours(a.bin, str(path), model, a.time_limit, 1)}
        if outs["ours"].status == mp.ERROR:
            why = [f"our binary failed on the written file: {outs['ours'].detail}"]
            bad.append((seed, str(path), why))
            counts[kind][1] += 1
            print(f"{seed:5d} {kind:8s} ERROR {why[0]}")
            continue
        ref = run_ref(str(path), model, a.time_limit, 1)
        if ref.status == mp.NOT_RUN:
            print(f"error: reference {a.reference} could not run {path}: {ref.detail}",
                  file=sys.stderr)
            return 2
        outs["cplex"] = ref  # judge() compares with the entry named cplex
        j = mp.judge(model, outs)
        ro, rr = j["ours"], j["cplex"]
        why = check_one(ro, rr, a.tol)
        counts[kind][1] += 1
        if why:
            bad.append((seed, str(path), why))
        else:
            counts[kind][0] += 1
        dif = mp.rel_diff(ro["objective"], rr["objective"]) if ro["status"] == mp.OPTIMAL \
            and rr["status"] == mp.OPTIMAL else None
        if dif is not None:
            rels.append(dif)
        for key, e in (("ours", ro), ("ref", rr)):
            if e["time_s"] is not None:
                times[key].append(e["time_s"])
        print(f"{seed:5d} {kind:8s} {model.qp.n:4d} {model.qp.m:4d} {model.n_int:4d} "
              f"{ro['status'][:11]:>11s} {rr['status'][:11]:>11s} "
              f"{mp._num(ro['objective'] if ro['status'] == mp.OPTIMAL else None, '.10g'):>16s} "
              f"{mp._num(dif, '.1e'):>9s} "
              f"{mp._num(None if ro['time_s'] is None else 1e3 * ro['time_s'], '.1f'):>8s} "
              f"{mp._num(None if rr['time_s'] is None else 1e3 * rr['time_s'], '.1f'):>8s}  "
              f"{'ok' if not why else 'DISAGREE: ' + '; '.join(why)}", flush=True)
    total = sum(c[1] for c in counts.values())
    agreed = sum(c[0] for c in counts.values())
    print(f"\nsummary: {agreed}/{total} agree with {a.reference} (status, and objective "
          f"within {a.tol:g} relative when optimal); "
          + ", ".join(f"{k} {c[0]}/{c[1]}" for k, c in counts.items()))
    if rels:
        print(f"  objective rel diff over {len(rels)} optimal pairs: median "
              f"{np.median(rels):.1e}, max {max(rels):.1e}")
    if times["ours"] and times["ref"]:
        print(f"  median solve time: ours {1e3 * np.median(times['ours']):.1f} ms, "
              f"{a.reference} {1e3 * np.median(times['ref']):.1f} ms; run took "
              f"{time.perf_counter() - t_start:.1f} s")
    for seed, path, why in bad:
        print(f"  DISAGREE seed {seed} ({path}): {'; '.join(why)}")
    if bad or a.keep:
        print(f"  MPS files kept in {folder}")
    else:
        for f in folder.glob("*.mps"):
            f.unlink()
        folder.rmdir()
    return 1 if bad else 0


def write_mps_checked(model: mp.MIQP, name: str) -> str:
    """The MPS text, after checking that this folder's reader reads it back the same."""
    text = mp.write_mps(model, name)
    back = mp.parse_miqp(text, source=name)
    same = (back.qp.var_names == model.qp.var_names
            and back.qp.row_names == model.qp.row_names
            and np.array_equal(back.is_int, model.is_int)
            and np.array_equal(back.qp.lb, model.qp.lb) and np.array_equal(back.qp.ub, model.qp.ub)
            and np.array_equal(back.qp.l, model.qp.l) and np.array_equal(back.qp.u, model.qp.u)
            and np.array_equal(back.qp.q, model.qp.q) and back.qp.c0 == model.qp.c0
            and (back.qp.A != model.qp.A).nnz == 0 and (back.qp.P != model.qp.P).nnz == 0)
    if not same:
        raise AssertionError(f"{name}: the MPS writer does not round-trip through the reader")
    return text


if __name__ == "__main__":
    sys.exit(main())
