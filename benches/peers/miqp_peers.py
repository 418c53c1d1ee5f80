#!/usr/bin/env python3
"""Compare our branch-and-bound MIQP solver (`stepclimb solve`) with CPLEX, Gurobi,
SCIP and DAQP's branch and bound on MPS files with integer markers (the planner's
exported problems). See README.md in this folder.

    python3 benches/peers/miqp_peers.py [FILES_OR_DIRS ...] [--repeat K] [--json]
    python3 benches/peers/miqp_peers.py --warm example1|experiment [--solvers ours,cplex]

The module also holds what miqp_validate.py and test_miqp_peers.py share: the MIQP
reader (qps_reader plus integer markers), the MPS writer, the condensing for DAQP, the
solver runs and the ratio/agreement arithmetic.
"""

from __future__ import annotations

import os

# One thread everywhere (before numpy and the solver libraries load).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
             "RAYON_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402
import scipy.sparse as sp  # noqa: E402

from qps_reader import QP, QpsError, parse_qps  # noqa: E402

DEFAULT_DIRS = ("/tmp/mpc_instances", "/tmp/cl_ex1")
GENERATE_HINT = ("generate them with `target/release/stepclimb plan --scenario example1 "
                 "--closed-loop --budget 1e9 --export-mps /tmp/cl_ex1` and "
                 "`target/release/stepclimb plan --scenario experiment --export-mps "
                 "/tmp/mpc_instances` (add --transition for the *_transition files)")
GAP_REL = 1e-6
GAP_ABS = 1e-6
AGREE_TOL = 1e-6  # |obj - obj_cplex| <= AGREE_TOL * max(1, |obj_cplex|)
DAQP_INF = 1e30
SOLVERS = ("ours", "cplex", "gurobi", "scip", "daqp")

# Status vocabulary: our binary's words, plus what only this harness produces.
OPTIMAL, INFEASIBLE, UNBOUNDED = "optimal", "infeasible", "unbounded"
INF_OR_UNBD = "infeasible_or_unbounded"
TIME_LIMIT, NODE_LIMIT, NUMERICAL = "time_limit", "node_limit", "numerical_error"
NOT_RUN, ERROR, OTHER = "not_run", "error", "other"
OPTIMAL_INEXACT = "optimal_inexact"  # DAQP exit flag 4
CONCLUSIVE = (OPTIMAL, INFEASIBLE, UNBOUNDED, INF_OR_UNBD)


# ----------------------------------------------------------------------------------
# Model, reader and writer
# ----------------------------------------------------------------------------------

@dataclass
class MIQP:
    """min 1/2 x'Px + q'x + c0  s.t.  l <= Ax <= u, lb <= x <= ub, x_j integer for is_int."""

    qp: QP
    is_int: np.ndarray  # bool, per column
    unbounded_ints: list[str] = field(default_factory=list)  # integers with no BOUNDS record

    @property
    def n_int(self) -> int:
        return int(self.is_int.sum())


def parse_miqp(text: str, source: str = "<string>") -> MIQP:
    """qps_reader.parse_qps plus what MIQP files add: INTORG/INTEND markers and the
    BV/LI/UI bound types. Bounds follow our Rust reader (and CPLEX): an integer that no
    BOUNDS record touches gets [0, 1]; a negative UP/UI on a column whose lower bound
    was not set before makes the lower bound -inf. OBJSENSE/OBJNAME are refused."""
    out: list[str] = []
    ints: list[str] = []
    in_int = False
    section = None
    lo_set: set[str] = set()
    touched: set[str] = set()
    for lineno, raw in enumerate(text.splitlines(), start=1):
        where = f"{source}:{lineno}"
        if raw and not raw[0].isspace() and not raw.startswith("*"):
            section = raw.split()[0].upper()
            out.append(raw)
            continue
        toks = raw.split()
        if section == "COLUMNS" and "'MARKER'" in toks:
            if len(toks) != 3 or toks[1] != "'MARKER'":
                raise QpsError(f"{where}: marker line needs 'name 'MARKER' 'INTORG'|'INTEND''")
            if toks[2] == "'INTORG'":
                in_int = True
            elif toks[2] == "'INTEND'":
                in_int = False
            else:
                raise QpsError(f"{where}: unknown marker {toks[2]}")
            continue
        if section == "COLUMNS" and toks and in_int and (not ints or ints[-1] != toks[0]):
            ints.append(toks[0])
        if section == "BOUNDS" and toks:
            kind = toks[0].upper()
            col = val = None
            setname = ""
            if kind in ("UP", "LO", "FX", "LI", "UI") and len(toks) in (3, 4):
                col, val = toks[-2], toks[-1]
                setname = toks[1] if len(toks) == 4 else ""
            elif kind == "BV" and len(toks) in (2, 3, 4):
                # BV [set] col [value]; the value, if any, is ignored
                if len(toks) == 2:
                    col = toks[1]
                elif len(toks) == 4:
                    setname, col = toks[1], toks[2]
                else:
                    try:
                        float(toks[2])
                        col = toks[1]
                    except ValueError:
                        setname, col = toks[1], toks[2]
            if col is not None:
                touched.add(col)
                if kind in ("LI", "UI", "BV") and col not in ints:
                    ints.append(col)
                pre = f" {{}} {setname} {col} " if setname else f" {{}} {col} "
                if kind == "BV":
                    out.append(pre.format("LO") + "0")
                    out.append(pre.format("UP") + "1")
                    lo_set.add(col)
                    continue
                base = {"LI": "LO", "UI": "UP"}.get(kind, kind)
                if base in ("LO", "FX"):
                    lo_set.add(col)
                if base == "UP" and col not in lo_set:
                    try:
                        neg = float(val) < 0
                    except ValueError:
                        neg = False  # parse_qps reports the bad number
                    if neg:
                        out.append(pre.format("MI").rstrip())
                        lo_set.add(col)
                out.append(pre.format(base) + val)
                continue
            if kind in ("FR", "MI", "PL") and len(toks) in (2, 3):
                touched.add(toks[-1])
                if kind in ("FR", "MI"):
                    lo_set.add(toks[-1])
        out.append(raw)
    qp = parse_qps("\n".join(out) + "\n", source=source)
    index = {nm: j for j, nm in enumerate(qp.var_names)}
    is_int = np.zeros(qp.n, dtype=bool)
    for nm in ints:
        if nm not in index:
            raise QpsError(f"{source}: integer column '{nm}' has no COLUMNS entry")
        is_int[index[nm]] = True
    untouched = [nm for nm in ints if nm not in touched]
    for nm in untouched:
        qp.ub[index[nm]] = 1.0
    return MIQP(qp=qp, is_int=is_int, unbounded_ints=untouched)


def read_miqp(path: str | Path) -> MIQP:
    with open(path, "r", encoding="latin-1") as fh:
        return parse_miqp(fh.read(), source=str(path))


def _f(v: float) -> str:
    """Shortest text that reads back exactly (also in our Rust reader)."""
    if math.isinf(v):
        return "Inf" if v > 0 else "-Inf"
    return repr(float(v))


def write_mps(m: MIQP, name: str = "MIQP") -> str:
    """Free-format MPS: ROWS, COLUMNS with integer markers, RHS (-c0 on the objective
    row), RANGES for two-sided rows, BOUNDS (every bound written explicitly, integer
    columns included), QUADOBJ (lower triangle), ENDATA. Names must have no spaces.
    A free row (both bounds infinite) is written as an N row after the objective, as
    our Rust writer does: CPLEX refuses an RHS of Inf, and it, HiGHS and qps_reader
    drop such rows, which leaves the same problem."""
    qp = m.qp
    for nm in qp.var_names + qp.row_names:
        if not nm or any(ch.isspace() for ch in nm):
            raise ValueError(f"name {nm!r} is empty or has a space")
    lines = [f"NAME {name}", "ROWS", " N  obj"]
    kinds = []
    for i, rn in enumerate(qp.row_names):
        lo, hi = qp.l[i], qp.u[i]
        if lo == hi:
            k = "E"
        elif math.isfinite(hi):
            k = "L"
        elif math.isfinite(lo):
            k = "G"
        else:
            k = "N"  # free row
        kinds.append(k)
        lines.append(f" {k}  {rn}")
    lines.append("COLUMNS")
    A = qp.A.tocsc()
    in_int = False
    for j, cn in enumerate(qp.var_names):
        if bool(m.is_int[j]) != in_int:
            in_int = bool(m.is_int[j])
            lines.append(f"    MARKER  'MARKER'  '{'INTORG' if in_int else 'INTEND'}'")
        entries = []
        if qp.q[j] != 0.0:
            entries.append(("obj", qp.q[j]))
        for k in range(A.indptr[j], A.indptr[j + 1]):
            if A.data[k] != 0.0:
                entries.append((qp.row_names[A.indices[k]], A.data[k]))
        if not entries:
            entries.append(("obj", 0.0))  # the column must appear
        for rn, v in entries:
            lines.append(f"    {cn}  {rn}  {_f(v)}")
    if in_int:
        lines.append("    MARKER  'MARKER'  'INTEND'")
    lines.append("RHS")
    if qp.c0 != 0.0:
        lines.append(f"    RHS  obj  {_f(-qp.c0)}")
    ranges = []
    for i, rn in enumerate(qp.row_names):
        lo, hi, k = qp.l[i], qp.u[i], kinds[i]
        if k == "N":
            continue
        rhs = {"E": lo, "L": hi, "G": lo}[k]
        if rhs != 0.0:
            lines.append(f"    RHS  {rn}  {_f(rhs)}")
        if k == "L" and math.isfinite(lo) and math.isfinite(hi):
            ranges.append((rn, hi - lo))
    if ranges:
        lines.append("RANGES")
        lines += [f"    RNG  {rn}  {_f(r)}" for rn, r in ranges]
    lines.append("BOUNDS")
    for j, cn in enumerate(qp.var_names):
        lo, hi = qp.lb[j], qp.ub[j]
        if lo == hi:
            lines.append(f" FX BND  {cn}  {_f(lo)}")
            continue
        if lo == -math.inf and hi == math.inf:
            lines.append(f" FR BND  {cn}")
            continue
        lines.append(f" MI BND  {cn}" if lo == -math.inf else f" LO BND  {cn}  {_f(lo)}")
        lines.append(f" PL BND  {cn}" if hi == math.inf else f" UP BND  {cn}  {_f(hi)}")
    P = sp.tril(qp.P, format="coo")
    if P.nnz:
        lines.append("QUADOBJ")
        order = np.lexsort((P.row, P.col))
        for k in order:
            if P.data[k] != 0.0:
                lines.append(f"    {qp.var_names[P.col[k]]}  {qp.var_names[P.row[k]]}  "
                             f"{_f(P.data[k])}")
    lines.append("ENDATA")
    return "\n".join(lines) + "\n"


def check_point(m: MIQP, x: np.ndarray | None) -> dict:
    """Objective of x (our formula, c0 included), its largest relative row/bound
    violation and its largest distance to an integer on the integer columns."""
    if x is None or x.shape != (m.qp.n,) or not np.all(np.isfinite(x)):
        return {"objective": None, "max_rel_violation": None, "max_int_violation": None}
    iv = float(np.max(np.abs(x[m.is_int] - np.round(x[m.is_int])))) if m.n_int else 0.0
    return {"objective": m.qp.objective(x),
            "max_rel_violation": m.qp.max_violation(x, relative=True),
            "max_int_violation": iv}


# ----------------------------------------------------------------------------------
# Condensing for DAQP
# ----------------------------------------------------------------------------------

class CondenseError(ValueError):
    """A model that DAQP's binary constraints cannot express."""


@dataclass
class Condensed:
    """DAQP's form in the kept columns y, x = T y + t:
        min 1/2 y'Hy + f'y + const
        s.t. bl[:ny] <= y <= bu[:ny]        (binaries: sense 16, fixed: sense 5)
             bl[ny:] <= A y <= bu[ny:]      (kept equality rows: sense 5)"""

    H: np.ndarray
    f: np.ndarray
    const: float
    A: np.ndarray
    bu: np.ndarray
    bl: np.ndarray
    sense: np.ndarray
    T: np.ndarray
    t: np.ndarray
    kept: np.ndarray  # original column of each y
    eliminated: np.ndarray  # original columns expressed through the equalities
    eq_kept: int  # equality rows that could not be eliminated (binary-only rows ...)
    eq_dropped: int  # dependent equality rows (consistent), dropped
    infeasible: str = ""  # non-empty: an inconsistent equality system was found

    def expand(self, y: np.ndarray) -> np.ndarray:
        return self.T @ y + self.t


def _rank(R: np.ndarray) -> int:
    d = np.abs(np.diag(R)) if R.size else np.zeros(0)
    if not d.size or d[0] == 0.0:
        return 0
    return int(np.sum(d > max(R.shape) * np.finfo(float).eps * 1e3 * d[0]))


def condense(m: MIQP) -> Condensed:
    """Eliminate the equality rows through continuous columns, keeping every integer
    column as a variable, so that each binary stays a simple bound of DAQP (sense 16:
    y_i in {lb_i, ub_i}) — the form DAQP's documentation gives for x_i in {0, 1}.

    Rows: pivoted QR picks r independent equality rows and r continuous, non-fixed
    columns E with a well-conditioned r x r block; x_E = A_RE^-1 (b_R - A_RF x_F).
    Equality rows outside R are substituted: zero rows are dropped if consistent (else
    `infeasible` is set), the others stay as equality rows (sense 5). Bounds of the
    eliminated columns and all inequality rows become general rows of DAQP."""
    qp = m.qp
    n = qp.n
    width = qp.ub - qp.lb
    bad = m.is_int & ~((width == 1.0) | (width == 0.0))
    if np.any(bad):
        names = [qp.var_names[j] for j in np.where(bad)[0][:5]]
        raise CondenseError("DAQP's binary constraints need integers of width 1 "
                            f"(ub - lb = 1); these are not: {', '.join(names)}")
    A = qp.A.toarray() if qp.m else np.zeros((0, n))
    eq = qp.l == qp.u
    Ae, be = A[eq], qp.l[eq]
    cont = np.where(~m.is_int & (qp.lb < qp.ub))[0]
    rows = np.zeros(0, dtype=int)
    E = np.zeros(0, dtype=int)
    if Ae.shape[0] and cont.size:
        sub = Ae[:, cont]
        _, R1, prow = sla.qr(sub.T, mode="economic", pivoting=True)
        r = _rank(R1)
        rows = np.sort(prow[:r])
        if r:
            _, _, pcol = sla.qr(sub[rows], mode="economic", pivoting=True)
            E = cont[np.sort(pcol[:r])]
    in_E = np.zeros(n, dtype=bool)
    in_E[E] = True
    F = np.where(~in_E)[0]
    T = np.zeros((n, F.size))
    T[F, np.arange(F.size)] = 1.0
    t = np.zeros(n)
    if E.size:
        A_R = Ae[rows]
        lu = sla.lu_factor(A_R[:, E])
        T[E] = -sla.lu_solve(lu, A_R[:, F])
        t[E] = sla.lu_solve(lu, be[rows])
    rest = np.setdiff1d(np.arange(Ae.shape[0]), rows)
    infeasible = ""
    eq_rows, eq_rhs = [], []
    dropped = 0
    for k in rest:
        a = Ae[k] @ T
        rhs = be[k] - Ae[k] @ t
        scale = max(1.0, float(np.abs(Ae[k]).max()))
        if np.abs(a).max(initial=0.0) <= 1e-9 * scale:
            dropped += 1
            if abs(rhs) > 1e-7 * max(1.0, abs(be[k])):
                infeasible = (f"equality row '{qp.row_names[np.where(eq)[0][k]]}' is "
                              f"dependent but inconsistent (residual {rhs:.3g})")
            continue
        eq_rows.append(a)
        eq_rhs.append(rhs)
    P = qp.P.toarray()
    H = T.T @ P @ T
    H = 0.5 * (H + H.T)
    f = T.T @ (P @ t + qp.q)
    const = float(0.5 * t @ P @ t + qp.q @ t + qp.c0)
    # general rows: bounds of eliminated columns, inequality rows, kept equalities
    g_rows, g_lo, g_hi, g_sense = [], [], [], []
    for j in E:
        if math.isfinite(qp.lb[j]) or math.isfinite(qp.ub[j]):
            g_rows.append(T[j]); g_lo.append(qp.lb[j] - t[j]); g_hi.append(qp.ub[j] - t[j])
            g_sense.append(0)
    AT = A @ T
    At = A @ t
    for i in np.where(~eq)[0]:
        if math.isfinite(qp.l[i]) or math.isfinite(qp.u[i]):
            g_rows.append(AT[i]); g_lo.append(qp.l[i] - At[i]); g_hi.append(qp.u[i] - At[i])
            g_sense.append(0)
    for a, rhs in zip(eq_rows, eq_rhs):
        g_rows.append(a); g_lo.append(rhs); g_hi.append(rhs); g_sense.append(5)
    simple_sense = np.where(qp.lb[F] == qp.ub[F], 5, np.where(m.is_int[F], 16, 0))
    Ag = np.array(g_rows) if g_rows else np.zeros((0, F.size))
    bu = np.clip(np.concatenate([qp.ub[F], np.array(g_hi, dtype=float)]), -DAQP_INF, DAQP_INF)
    bl = np.clip(np.concatenate([qp.lb[F], np.array(g_lo, dtype=float)]), -DAQP_INF, DAQP_INF)
    sense = np.concatenate([simple_sense, np.array(g_sense, dtype=int)]).astype(np.intc)
    return Condensed(H=np.ascontiguousarray(H), f=np.ascontiguousarray(f), const=const,
                     A=np.ascontiguousarray(Ag), bu=bu, bl=bl, sense=sense, T=T, t=t,
                     kept=F, eliminated=E, eq_kept=len(eq_rows), eq_dropped=dropped,
                     infeasible=infeasible)


# ----------------------------------------------------------------------------------
# Solver runs
# ----------------------------------------------------------------------------------

@dataclass
class Outcome:
    status: str
    time_s: float | None = None  # median over repeats
    times_s: list[float] = field(default_factory=list)
    reported_objective: float | None = None
    nodes: int | None = None
    x: np.ndarray | None = None
    detail: str = ""
    problems: list[str] = field(default_factory=list)  # contract breaks (sizes ...)


def _repeat(once, repeat: int, time_limit: float) -> Outcome:
    """Fresh model per repeat; the median time is kept. A run that is not optimal or
    infeasible, or that took half the limit, is not repeated."""
    runs: list[Outcome] = []
    for _ in range(max(1, repeat)):
        o = once()
        runs.append(o)
        if o.status not in (OPTIMAL, OPTIMAL_INEXACT, INFEASIBLE) or (o.time_s or 0.0) >= 0.5 * time_limit:
            break
    last = runs[-1]
    if len({o.status for o in runs}) > 1:
        last.detail += " (status changed between repeats: " + ",".join(o.status for o in runs) + ")"
    times = [o.time_s for o in runs if o.time_s is not None]
    last.times_s = times
    last.time_s = statistics.median(times) if times else None
    return last


def _x_by_name(names: list[str], values: list[float], m: MIQP) -> np.ndarray | None:
    d = dict(zip(names, values))
    try:
        return np.array([float(d[nm]) for nm in m.qp.var_names])
    except KeyError:
        return None


def run_ours(binary: str, path: str, m: MIQP, time_limit: float, repeat: int) -> Outcome:
    if not os.path.isfile(binary) or not os.access(binary, os.X_OK):
        return Outcome(NOT_RUN, detail=f"binary not found or not executable: {binary}; "
                       "build it with `cargo build --release -p robot` or pass --bin")
    cmd = [binary, "solve", str(path), "--json", "--repeat", str(repeat),
           "--time-limit", repr(float(time_limit))]
    guard = time_limit * max(1, repeat) + 30.0
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=guard)
    except subprocess.TimeoutExpired:
        return Outcome(TIME_LIMIT, time_s=time_limit,
                       detail=f"killed after {guard:.0f} s wall (ignored --time-limit)")
    try:
        data = json.loads(out.stdout)
        if not isinstance(data, dict):
            raise ValueError("top level is not an object")
    except ValueError as e:
        tail = (out.stderr or out.stdout).strip()[-300:]
        return Outcome(ERROR, detail=f"exit {out.returncode}, no JSON object ({e}): {tail}")
    status = data.get("status")
    known = (OPTIMAL, INFEASIBLE, UNBOUNDED, TIME_LIMIT, NODE_LIMIT, NUMERICAL)
    detail = f"status {status!r}, exit {out.returncode}"
    problems = [f"binary read {key}={data[key]}, this reader {mine}"
                for key, mine in (("n", m.qp.n), ("m", m.qp.m), ("integers", m.n_int))
                if key in data and data[key] != mine]
    x = None
    if isinstance(data.get("x"), dict):
        x = _x_by_name(list(data["x"]), list(data["x"].values()), m)
        if x is None:
            detail += "; x misses columns"
    t = data.get("solve_time_s")
    obj = data.get("objective")
    nodes = data.get("nodes")
    return Outcome(status if status in known else OTHER,
                   time_s=float(t) if isinstance(t, (int, float)) else None,
                   reported_objective=float(obj) if isinstance(obj, (int, float)) else None,
                   nodes=int(nodes) if isinstance(nodes, (int, float)) else None,
                   x=x, detail=detail, problems=problems)


CPLEX_SIZE_LIMIT = 1000


def run_cplex(path: str, m: MIQP, time_limit: float, repeat: int) -> Outcome:
    try:
        import cplex
        from cplex.exceptions import CplexError
    except ImportError as e:
        return Outcome(NOT_RUN, detail=f"cplex not installed ({e})")
    if m.qp.n > CPLEX_SIZE_LIMIT or m.qp.m > CPLEX_SIZE_LIMIT:
        return Outcome(NOT_RUN, detail=f"community-edition size limit (n={m.qp.n}, m={m.qp.m})")

    def once() -> Outcome:
        c = cplex.Cplex()
        for s in (c.set_results_stream, c.set_log_stream, c.set_warning_stream,
                  c.set_error_stream):
            s(None)
        c.read(str(path))
        c.parameters.threads.set(1)
        c.parameters.timelimit.set(float(time_limit))
        c.parameters.mip.tolerances.mipgap.set(GAP_REL)
        c.parameters.mip.tolerances.absmipgap.set(GAP_ABS)
        t0 = time.perf_counter()
        try:
            c.solve()
        except CplexError as e:
            return Outcome(ERROR, time_s=time.perf_counter() - t0, detail=f"CPLEX: {e}")
        dt = time.perf_counter() - t0
        sol = c.solution
        st = sol.status
        code = sol.get_status()
        status = {st.MIP_optimal: OPTIMAL, st.optimal_tolerance: OPTIMAL,
                  st.MIP_infeasible: INFEASIBLE, st.MIP_unbounded: UNBOUNDED,
                  st.MIP_infeasible_or_unbounded: INF_OR_UNBD,
                  st.MIP_time_limit_feasible: TIME_LIMIT,
                  st.MIP_time_limit_infeasible: TIME_LIMIT,
                  st.node_limit_feasible: NODE_LIMIT,
                  st.node_limit_infeasible: NODE_LIMIT,
                  st.MIP_optimal_infeasible: OTHER,  # optimal, infeasible after unscaling
                  st.optimal: OPTIMAL, st.infeasible: INFEASIBLE}.get(code, OTHER)
        x = obj = None
        if sol.is_primal_feasible():
            x = _x_by_name(c.variables.get_names(), sol.get_values(), m)
            obj = float(sol.get_objective_value())
        nodes = sol.progress.get_num_nodes_processed() if c.get_problem_type() in (
            c.problem_type.MIQP, c.problem_type.MILP) else 0
        return Outcome(status, time_s=dt, reported_objective=obj, nodes=int(nodes), x=x,
                       detail=f"{code} {sol.get_status_string()}")

    return _repeat(once, repeat, time_limit)


def run_gurobi(path: str, m: MIQP, time_limit: float, repeat: int) -> Outcome:
    try:
        import gurobipy as gp
    except ImportError as e:
        return Outcome(NOT_RUN, detail=f"gurobipy not installed ({e})")

    def once() -> Outcome:
        try:
            env = gp.Env(empty=True)
            env.setParam("OutputFlag", 0)
            env.start()
            g = gp.read(str(path), env)
            g.Params.Threads = 1
            g.Params.MIPGap = GAP_REL
            g.Params.MIPGapAbs = GAP_ABS
            g.Params.TimeLimit = float(time_limit)
            t0 = time.perf_counter()
            g.optimize()
            dt = time.perf_counter() - t0
        except gp.GurobiError as e:
            if getattr(e, "errno", None) == 10010:
                return Outcome(NOT_RUN, detail=f"size-limited licence refused the model "
                               f"(n={m.qp.n}, m={m.qp.m}): {e}")
            return Outcome(ERROR, detail=f"Gurobi error {getattr(e, 'errno', '?')}: {e}")
        G = gp.GRB
        status = {G.OPTIMAL: OPTIMAL, G.INFEASIBLE: INFEASIBLE, G.UNBOUNDED: UNBOUNDED,
                  G.INF_OR_UNBD: INF_OR_UNBD, G.TIME_LIMIT: TIME_LIMIT,
                  G.NODE_LIMIT: NODE_LIMIT, G.NUMERIC: NUMERICAL}.get(g.Status, OTHER)
        x = obj = None
        if g.SolCount > 0:
            vs = g.getVars()
            x = _x_by_name([v.VarName for v in vs], g.getAttr("X", vs), m)
            obj = float(g.ObjVal)
        return Outcome(status, time_s=dt, reported_objective=obj, nodes=int(g.NodeCount),
                       x=x, detail=f"status {g.Status}")

    return _repeat(once, repeat, time_limit)


def run_scip(path: str, m: MIQP, time_limit: float, repeat: int) -> Outcome:
    try:
        import pyscipopt
    except ImportError as e:
        return Outcome(NOT_RUN, detail=f"pyscipopt not installed ({e})")

    def once() -> Outcome:
        s = pyscipopt.Model()
        s.hideOutput()
        s.readProblem(str(path))
        s.setParam("limits/gap", GAP_REL)
        s.setParam("limits/absgap", GAP_ABS)
        s.setParam("limits/time", float(time_limit))
        s.setParam("parallel/maxnthreads", 1)
        t0 = time.perf_counter()
        s.optimize()
        dt = time.perf_counter() - t0
        text = s.getStatus()
        # gaplimit: stopped by limits/gap or limits/absgap, i.e. optimal within them
        status = {"optimal": OPTIMAL, "gaplimit": OPTIMAL, "infeasible": INFEASIBLE,
                  "unbounded": UNBOUNDED, "inforunbd": INF_OR_UNBD,
                  "timelimit": TIME_LIMIT, "nodelimit": NODE_LIMIT}.get(text, OTHER)
        x = obj = None
        if s.getNSols() > 0:
            vs = s.getVars()
            best = s.getBestSol()
            x = _x_by_name([v.name for v in vs], [s.getSolVal(best, v) for v in vs], m)
            obj = float(s.getObjVal())
        return Outcome(status, time_s=dt, reported_objective=obj, nodes=int(s.getNNodes()),
                       x=x, detail=f"SCIP status {text}")

    return _repeat(once, repeat, time_limit)


# Exit flags of daqp 0.11 (csrc/include/constants.h). 5: an integer-feasible point,
# optimality not proven (time limit): reported as time_limit. 4: optimal, but for a
# singular Hessian DAQP's regularisation may have biased the choice of binaries by
# more than rel/abs_subopt: kept as its own status, and its objective is compared.
_DAQP_EXIT = {1: OPTIMAL, 2: OPTIMAL, 4: OPTIMAL_INEXACT, 5: TIME_LIMIT, -1: INFEASIBLE,
              -2: NUMERICAL, -3: UNBOUNDED, -4: OTHER, -5: ERROR, -6: NUMERICAL,
              -7: TIME_LIMIT, -8: ERROR}
_DAQP_TEXT = {1: "optimal", 2: "soft optimal", 4: "optimal, inexact (singular H)",
              5: "feasible, not proven optimal", -1: "infeasible", -2: "cycling",
              -3: "unbounded", -4: "iteration limit", -5: "nonconvex",
              -6: "overdetermined initial working set", -7: "time limit", -8: "unsupported"}


def run_daqp(m: MIQP, time_limit: float, repeat: int) -> Outcome:
    """DAQP's branch and bound on the condensed problem (see `condense`). Condensing is
    not timed; the time is the wall time of daqp.solve (its setup included)."""
    try:
        import daqp
    except ImportError as e:
        return Outcome(NOT_RUN, detail=f"daqp not installed ({e})")
    try:
        cd = condense(m)
    except CondenseError as e:
        return Outcome(NOT_RUN, detail=str(e))
    if cd.infeasible:
        return Outcome(INFEASIBLE, time_s=0.0, detail=f"found by condensing: {cd.infeasible}")
    info_text = (f"condensed: {cd.kept.size} columns, {cd.A.shape[0]} rows, "
                 f"{cd.eliminated.size} eliminated, {cd.eq_kept} equalities kept")

    def once() -> Outcome:
        t0 = time.perf_counter()
        y, fval, flag, info = daqp.solve(cd.H, cd.f, cd.A, cd.bu, cd.bl, cd.sense,
                                         time_limit=float(time_limit),
                                         rel_subopt=GAP_REL, abs_subopt=GAP_ABS)
        dt = time.perf_counter() - t0
        flag = int(flag)
        status = _DAQP_EXIT.get(flag, OTHER)
        has_x = flag in (1, 2, 4, 5)
        x = cd.expand(np.asarray(y, dtype=float)) if has_x else None
        nodes = info.get("nodes") if isinstance(info, dict) else None
        return Outcome(status, time_s=dt,
                       reported_objective=float(fval) + cd.const if has_x else None,
                       nodes=int(nodes) if nodes is not None else None, x=x,
                       detail=f"exitflag {flag} ({_DAQP_TEXT.get(flag, '?')}); {info_text}")

    return _repeat(once, repeat, time_limit)


def solve_all(path: str, m: MIQP, solvers: list[str], args) -> dict[str, Outcome]:
    out = {}
    for s in solvers:
        tl = args.limits.get(s, args.time_limit)
        try:
            if s == "ours":
                o = run_ours(args.bin, path, m, tl, args.repeat)
            elif s == "cplex":
                o = run_cplex(path, m, tl, args.repeat)
            elif s == "gurobi":
                o = run_gurobi(path, m, tl, args.repeat)
            elif s == "scip":
                o = run_scip(path, m, tl, args.repeat)
            else:
                o = run_daqp(m, tl, args.repeat)
        except Exception as e:  # a crashing solver must not end the run
            o = Outcome(ERROR, detail=f"{type(e).__name__}: {e}")
        out[s] = o
    return out


# ----------------------------------------------------------------------------------
# Judging and summary arithmetic
# ----------------------------------------------------------------------------------

def rel_diff(a: float | None, ref: float | None) -> float | None:
    if a is None or ref is None:
        return None
    return abs(a - ref) / max(1.0, abs(ref))


def statuses_agree(a: str, b: str) -> bool:
    a, b = (OPTIMAL if s == OPTIMAL_INEXACT else s for s in (a, b))
    if a == b:
        return a in CONCLUSIVE
    pair = {a, b}
    return INF_OR_UNBD in pair and bool(pair & {INFEASIBLE, UNBOUNDED})


def agrees(entry: dict, ref: dict | None, tol: float = AGREE_TOL) -> bool | None:
    """None when the reference is not conclusive (nothing to compare with)."""
    if ref is None or ref["status"] not in CONCLUSIVE or entry["status"] == NOT_RUN:
        return None
    if not statuses_agree(entry["status"], ref["status"]):
        return False
    if ref["status"] == OPTIMAL:
        d = rel_diff(entry["objective"], ref["objective"]) if entry["status"] in (
            OPTIMAL, OPTIMAL_INEXACT) else None
        return d is not None and d <= tol
    return True


def ratio(ours: dict, peer: dict) -> float | None:
    """ours/peer time, when both ended with the same conclusive status."""
    if not statuses_agree(ours["status"], peer["status"]):
        return None
    a, b = ours.get("time_s"), peer.get("time_s")
    if a is None or b is None or b <= 0.0:
        return None
    return a / b


def judge(m: MIQP, outcomes: dict[str, Outcome]) -> dict[str, dict]:
    rows: dict[str, dict] = {}
    for s, o in outcomes.items():
        e = {"status": o.status, "time_s": o.time_s, "times_s": o.times_s, "nodes": o.nodes,
             "reported_objective": o.reported_objective, "detail": o.detail}
        e.update(check_point(m, o.x))
        notes = list(o.problems)
        if e["objective"] is None:
            e["objective"] = o.reported_objective
        elif o.reported_objective is not None and \
                rel_diff(o.reported_objective, e["objective"]) > AGREE_TOL:
            notes.append(f"reported objective {o.reported_objective:.10g} != objective of x "
                         f"{e['objective']:.10g}")
        if e["max_rel_violation"] is not None and e["max_rel_violation"] > 1e-6:
            notes.append(f"x violates a row/bound by {e['max_rel_violation']:.2g} (relative)")
        if e["max_int_violation"] is not None and e["max_int_violation"] > 1e-6:
            notes.append(f"x is {e['max_int_violation']:.2g} from integral")
        e["notes"] = notes
        rows[s] = e
    ref = rows.get("cplex")
    for s, e in rows.items():
        e["rel_diff_cplex"] = rel_diff(e["objective"], ref["objective"]) if ref and \
            ref["status"] == OPTIMAL and e["status"] in (OPTIMAL, OPTIMAL_INEXACT) else None
        e["agrees_cplex"] = agrees(e, ref) if s != "cplex" else None
        e["ratio_ours_over"] = ratio(rows["ours"], e) if "ours" in rows and s != "ours" else None
    return rows


def summarize(instances: list[dict], solvers: list[str]) -> dict[str, dict]:
    """Per solver: median and worst (largest) ours/peer time ratio over the instances
    where both ended with the same conclusive status, and agreement with CPLEX."""
    out = {}
    for s in solvers:
        rs = [r["solvers"][s]["ratio_ours_over"] for r in instances
              if s in r["solvers"] and r["solvers"][s].get("ratio_ours_over") is not None]
        ag = [r["solvers"][s]["agrees_cplex"] for r in instances
              if s in r["solvers"] and r["solvers"][s].get("agrees_cplex") is not None]
        statuses: dict[str, int] = {}
        for r in instances:
            if s in r["solvers"]:
                st = r["solvers"][s]["status"]
                statuses[st] = statuses.get(st, 0) + 1
        out[s] = {"ratios": len(rs),
                  "median_ratio": statistics.median(rs) if rs else None,
                  "worst_ratio": max(rs) if rs else None,
                  "best_ratio": min(rs) if rs else None,
                  "agree_cplex": sum(1 for a in ag if a), "compared_cplex": len(ag),
                  "statuses": statuses}
    return out


# ----------------------------------------------------------------------------------
# Warm mode: our warm-started closed loop against cold peers on its own problems
# ----------------------------------------------------------------------------------

WARM_SCENARIOS = ("example1", "experiment")
# The planner's statuses (PlanStatus) in the harness's words.
_PLAN_STATUS = {"optimal": OPTIMAL, "incumbent": TIME_LIMIT, "fallback_shifted": OTHER}


def warm_loop(binary: str, scenario: str, repeat: int, folder: Path) -> list[dict]:
    """Run `stepclimb plan --closed-loop` `repeat` times (the first exports every
    problem to `folder`). Per sample: status, objective, nodes, start outcome and the
    median solve time. The loop is deterministic, so every run must plan the same
    samples; a run that does not is an error."""
    runs = []
    for r in range(repeat):
        cmd = [binary, "plan", "--scenario", scenario, "--closed-loop", "--budget", "1e9",
               "--json"]
        if r == 0:
            cmd += ["--export-mps", str(folder)]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
        try:
            runs.append(json.loads(out.stdout)["samples"])
        except (ValueError, KeyError, TypeError) as e:
            tail = (out.stderr or out.stdout).strip()[-300:]
            raise RuntimeError(f"{' '.join(cmd)}: exit {out.returncode}, no closed-loop "
                               f"JSON ({e}): {tail}") from None
    first = runs[0]
    for other in runs[1:]:
        same = len(other) == len(first) and all(
            a["nodes"] == b["nodes"] and a["objective"] == b["objective"]
            for a, b in zip(first, other))
        if not same:
            raise RuntimeError("two runs of the closed loop planned different samples")
    samples = []
    for i, s in enumerate(first):
        times = [run[i]["solve_time_s"] for run in runs]
        samples.append({"k": s["k"], "status": _PLAN_STATUS.get(s["status"], OTHER),
                        "objective": s["objective"], "nodes": s["nodes"],
                        "start": s.get("start"), "times_s": times,
                        "time_s": statistics.median(times)})
    return samples


def _warm_ratio(warm: dict, peer: dict) -> float | None:
    """Our warm time over the peer's cold time, when both proved optimality."""
    if warm["status"] != OPTIMAL or peer["status"] != OPTIMAL or not peer["time_s"]:
        return None
    return warm["time_s"] / peer["time_s"]


def warm_summary(samples: list[dict], peers: list[str]) -> dict[str, dict]:
    """Per peer: per-sample ratios warm/peer (median, worst, best) over the samples
    both solved to optimality, the ratio of the medians and of the worst samples, and
    how many warm objectives agree with CPLEX."""
    out = {}
    for s in peers:
        both = [r for r in samples if _warm_ratio(r["warm"], r["solvers"][s]) is not None]
        rs = [_warm_ratio(r["warm"], r["solvers"][s]) for r in both]
        warm_t = [r["warm"]["time_s"] for r in both]
        peer_t = [r["solvers"][s]["time_s"] for r in both]
        out[s] = {"ratios": len(rs),
                  "median_ratio": statistics.median(rs) if rs else None,
                  "worst_ratio": max(rs) if rs else None,
                  "best_ratio": min(rs) if rs else None,
                  "median_time_warm_s": statistics.median(warm_t) if rs else None,
                  "median_time_peer_s": statistics.median(peer_t) if rs else None,
                  "worst_time_warm_s": max(warm_t) if rs else None,
                  "worst_time_peer_s": max(peer_t) if rs else None}
    ag = [r["warm"]["agrees_cplex"] for r in samples if r["warm"]["agrees_cplex"] is not None]
    out["warm"] = {"agree_cplex": sum(1 for v in ag if v), "compared_cplex": len(ag),
                   "starts_used": sum(1 for r in samples if r["warm"]["start"] == "used"),
                   "samples": len(samples)}
    return out


def run_warm(a, solvers: list[str], vers: dict) -> int:
    import tempfile
    peers = [s for s in solvers if s != "ours"]
    with tempfile.TemporaryDirectory(prefix=f"warm_{a.warm}_") as tmp:
        try:
            loop = warm_loop(a.bin, a.warm, a.repeat, Path(tmp))
        except (RuntimeError, OSError, subprocess.SubprocessError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        rows = []
        for k, w in enumerate(loop, 1):
            f = Path(tmp) / f"{a.warm}_k{w['k']:04d}.mps"
            try:
                m = read_miqp(f)
            except (OSError, QpsError) as e:
                print(f"error: cannot read {f}: {e}", file=sys.stderr)
                return 2
            cold = judge(m, solve_all(str(f), m, solvers, a))
            ref = cold.get("cplex")
            w["rel_diff_cplex"] = rel_diff(w["objective"], ref["objective"]) if ref and \
                ref["status"] == OPTIMAL and w["status"] == OPTIMAL else None
            w["agrees_cplex"] = agrees(w, ref)
            rows.append({"file": f.name, "k": w["k"], "n": m.qp.n, "m": m.qp.m,
                         "integers": m.n_int, "warm": w, "solvers": cold})
            print(f"  [{k}/{len(loop)}] {f.name}: warm:{w['status']} " + " ".join(
                f"{s}:{cold[s]['status']}" for s in solvers), file=sys.stderr, flush=True)
    summ = warm_summary(rows, peers)
    if a.json:
        print(json.dumps({"warm_scenario": a.warm, "versions": vers,
                          "settings": {"repeat": a.repeat, "time_limit_s": a.time_limit,
                                       "bin": a.bin, "threads": 1},
                          "samples": rows, "summary": summ}, indent=1, default=_jsonable))
        return 0
    print("solvers: " + ", ".join(f"{s} {vers[s]}" for s in solvers))
    if not a.summary_only:
        head = " ".join(f"{s + '_ms':>10s}" for s in solvers)
        ratios = " ".join(f"{'warm/' + s:>12s}" for s in peers)
        print(f"\n{'k':>4s} {'start':>9s} {'warm_ms':>9s} {'nodes':>6s} {head} {ratios} "
              f"{'rel_diff_cplex':>14s}")
        for r in rows:
            w, cold = r["warm"], r["solvers"]
            ms = [None if cold[s]["time_s"] is None else 1e3 * cold[s]["time_s"]
                  for s in solvers]
            ts = " ".join(f"{_num(t, '.2f'):>10s}" for t in ms)
            rs = " ".join(f"{_num(_warm_ratio(w, cold[s]), '.3f'):>12s}" for s in peers)
            print(f"{r['k']:4d} {str(w['start']):>9s} {1e3 * w['time_s']:9.2f} {w['nodes']:6d} "
                  f"{ts} {rs} {_num(w['rel_diff_cplex'], '.2e'):>14s}")
    wa = summ["warm"]
    print(f"\nwarm closed loop of {a.warm}: {wa['samples']} samples, start used on "
          f"{wa['starts_used']}; objective agrees with cplex on {wa['agree_cplex']}/"
          f"{wa['compared_cplex']}; ratio = our warm sample time / the peer's cold time")
    for s in peers:
        d = summ[s]
        if not d["ratios"]:
            print(f"  {s:7s} no ratio")
            continue
        print(f"  {s:7s} per sample: median {d['median_ratio']:.3f}, worst "
              f"{d['worst_ratio']:.3f}, best {d['best_ratio']:.3f} over {d['ratios']}; "
              f"median time {1e3 * d['median_time_warm_s']:.2f} vs "
              f"{1e3 * d['median_time_peer_s']:.2f} ms, worst sample "
              f"{1e3 * d['worst_time_warm_s']:.2f} vs {1e3 * d['worst_time_peer_s']:.2f} ms")
    return 0


# ----------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------

def _num(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def print_instance(r: dict, solvers: list[str]) -> None:
    print(f"\n{r['file']}  (n={r['n']}, m={r['m']}, integers={r['integers']})")
    print(f"  {'solver':7s} {'status':24s} {'objective':>18s} {'time_ms':>10s} {'nodes':>8s} "
          f"{'ours/peer':>10s} {'rel_diff_cplex':>14s}")
    for s in solvers:
        e = r["solvers"][s]
        t = None if e["time_s"] is None else 1e3 * e["time_s"]
        print(f"  {s:7s} {e['status']:24s} {_num(e['objective'], '.10g'):>18s} "
              f"{_num(t, '.2f'):>10s} {_num(e['nodes'], 'd'):>8s} "
              f"{_num(e['ratio_ours_over'], '.3f'):>10s} {_num(e['rel_diff_cplex'], '.2e'):>14s}")
        extra = list(e["notes"])
        if e["status"] not in (OPTIMAL, INFEASIBLE):
            extra.append(e["detail"])
        for note in extra:
            print(f"  {'':7s} ! {note}")


def print_summary(group: str, summ: dict, solvers: list[str], count: int) -> None:
    print(f"\nsummary for {group} ({count} instances); ratio = ours time / peer time, "
          f"< 1: ours faster; agreement: objective within {AGREE_TOL:g} relative of "
          f"CPLEX, or the same infeasible/unbounded status")
    for s in solvers:
        d = summ[s]
        st = ", ".join(f"{k} {v}" for k, v in sorted(d["statuses"].items()))
        if s == "ours":
            print(f"  ours    statuses: {st}; agrees with cplex {d['agree_cplex']}/"
                  f"{d['compared_cplex']}")
            continue
        rat = (f"median {d['median_ratio']:.3f}, worst {d['worst_ratio']:.3f}, best "
               f"{d['best_ratio']:.3f} over {d['ratios']}") if d["ratios"] else "no ratio"
        agree = "" if s == "cplex" else \
            f"; agrees with cplex {d['agree_cplex']}/{d['compared_cplex']}"
        print(f"  {s:7s} ours/{s}: {rat}; statuses: {st}{agree}")


def parse_limits(text: str) -> dict[str, float]:
    out = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        name, eq, val = item.partition("=")
        if not eq or name not in SOLVERS:
            raise ValueError(f"'{item}' is not SOLVER=SECONDS with SOLVER one of "
                             f"{', '.join(SOLVERS)}")
        t = float(val)
        if not t > 0:
            raise ValueError(f"'{item}': the limit must be > 0")
        out[name] = t
    return out


def collect(paths: list[str]) -> list[tuple[str, list[Path]]]:
    groups = []
    for p in map(Path, paths):
        if p.is_dir():
            files = sorted(p.glob("*.mps"))
            if not files:
                raise SystemExit(f"error: no *.mps files in {p}")
            groups.append((str(p), files))
        elif p.is_file():
            groups.append((str(p), [p]))
        else:
            raise SystemExit(f"error: {p} does not exist")
    return groups


def versions(solvers: list[str], binary: str) -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version as v
    out = {}
    for s in solvers:
        try:
            if s == "ours":
                r = subprocess.run([binary, "--version"], capture_output=True, text=True,
                                   timeout=10)
                out[s] = r.stdout.strip() or "unknown"
            else:
                out[s] = v({"scip": "pyscipopt", "gurobi": "gurobipy"}.get(s, s))
        except (OSError, subprocess.SubprocessError, PackageNotFoundError):
            out[s] = "not installed"
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="*", help="MPS files or directories of them "
                    f"(default: {', '.join(DEFAULT_DIRS)}, those present)")
    ap.add_argument("--solvers", default=",".join(SOLVERS))
    ap.add_argument("--repeat", type=int, default=3, help="cold solves per instance "
                    "and solver; the median time is kept (default 3)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="per solve, seconds")
    ap.add_argument("--solver-time-limit", default="", metavar="S=T,...",
                    help="per-solver overrides of --time-limit, e.g. daqp=10,scip=30")
    ap.add_argument("--bin", default=str(REPO / "target" / "release" / "stepclimb"))
    ap.add_argument("--json", action="store_true", help="print one JSON object instead "
                    "of the tables")
    ap.add_argument("--summary-only", action="store_true", help="no per-instance tables")
    ap.add_argument("--warm", metavar="SCENARIO", help="warm mode: run the planner's "
                    "warm-started closed loop on SCENARIO (" + "|".join(WARM_SCENARIOS) +
                    ") --repeat times, then solve each of its problems cold with the "
                    "solvers; no paths")
    a = ap.parse_args(argv)
    if a.warm is not None and (a.warm not in WARM_SCENARIOS or a.paths):
        print(f"error: --warm takes one of {', '.join(WARM_SCENARIOS)} and no paths "
              f"(got {a.warm!r} and {a.paths})", file=sys.stderr)
        return 2
    solvers = [s.strip() for s in a.solvers.split(",") if s.strip()]
    bad = [s for s in solvers if s not in SOLVERS]
    if bad or "ours" not in solvers:
        print(f"error: --solvers must include ours and only {', '.join(SOLVERS)} "
              f"(got {a.solvers})", file=sys.stderr)
        return 2
    try:
        a.limits = parse_limits(a.solver_time_limit)
    except ValueError as e:
        print(f"error: --solver-time-limit: {e}", file=sys.stderr)
        return 2
    if a.repeat < 1 or a.time_limit <= 0:
        print("error: --repeat must be >= 1 and --time-limit > 0", file=sys.stderr)
        return 2
    if a.warm is not None:
        if not os.path.isfile(a.bin):
            print(f"error: our binary {a.bin} not found; build it with `cargo build "
                  "--release -p robot` or pass --bin", file=sys.stderr)
            return 2
        return run_warm(a, solvers, versions(solvers, a.bin))
    paths = a.paths
    if not paths:
        paths = [d for d in DEFAULT_DIRS if Path(d).is_dir()]
        missing = [d for d in DEFAULT_DIRS if not Path(d).is_dir()]
        if missing:
            print(f"note: {', '.join(missing)} not found; {GENERATE_HINT}", file=sys.stderr)
        if not paths:
            print(f"error: no instances given and none of {', '.join(DEFAULT_DIRS)} exist",
                  file=sys.stderr)
            return 2
    groups = collect(paths)
    if not os.path.isfile(a.bin):
        print(f"error: our binary {a.bin} not found; build it with `cargo build --release "
              "-p robot` or pass --bin", file=sys.stderr)
        return 2
    vers = versions(solvers, a.bin)
    result = {"settings": {"repeat": a.repeat, "time_limit_s": a.time_limit,
                           "solver_time_limits_s": a.limits,
                           "gap_rel": GAP_REL, "gap_abs": GAP_ABS, "agree_tol": AGREE_TOL,
                           "bin": a.bin, "threads": 1},
              "versions": vers,
              "host": {"machine": platform.machine(), "python": platform.python_version(),
                       "cores": os.cpu_count()},
              "groups": []}
    if not a.json:
        print("solvers: " + ", ".join(f"{s} {vers[s]}" for s in solvers))
    for group, files in groups:
        instances = []
        for k, f in enumerate(files, 1):
            try:
                m = read_miqp(f)
            except QpsError as e:
                print(f"error: cannot read {f}: {e}", file=sys.stderr)
                return 2
            if m.unbounded_ints:
                print(f"warning: {f.name}: integer columns without bounds "
                      f"({', '.join(m.unbounded_ints[:3])}...) read as [0, 1]; other "
                      "readers may use [0, inf)", file=sys.stderr)
            outs = solve_all(str(f), m, solvers, a)
            r = {"file": f.name, "path": str(f), "n": m.qp.n, "m": m.qp.m,
                 "integers": m.n_int, "solvers": judge(m, outs)}
            instances.append(r)
            print(f"  [{k}/{len(files)}] {f.name}: " + " ".join(
                f"{s}:{r['solvers'][s]['status']}" for s in solvers),
                file=sys.stderr, flush=True)
            if not a.json and not a.summary_only:
                print_instance(r, solvers)
        summ = summarize(instances, solvers)
        result["groups"].append({"group": group, "instances": instances, "summary": summ})
        if not a.json:
            print_summary(group, summ, solvers, len(instances))
            for s in solvers:
                reasons = {r["solvers"][s]["detail"] for r in instances
                           if r["solvers"][s]["status"] == NOT_RUN}
                for why in sorted(reasons):
                    print(f"  {s} not run: {why}")
    if a.json:
        print(json.dumps(result, indent=1, default=_jsonable))
    return 0


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    raise TypeError(type(o).__name__)


if __name__ == "__main__":
    sys.exit(main())
