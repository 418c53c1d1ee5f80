#!/usr/bin/env python3
"""Solve every MPS file of a directory (or the files given) with CPLEX on one thread
and print objective, status, time and nodes per file; `--json FILE` also writes them.

    python3 benches/peers/mpc_cplex.py /tmp/mpc_instances [--repeat 3] [--json out.json]

The instances come from `stepclimb plan --export-mps DIR` (or the mpc example
`export_initial`). The time is CPLEX's own wall clock around `solve()` (reading the
file is not counted); with --repeat K the median of K solves from scratch is kept.
The community edition refuses problems over 1000 variables or rows.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


def solve(path: Path, repeat: int, time_limit: float) -> dict:
    import cplex

    times, res = [], {}
    for _ in range(max(1, repeat)):
        c = cplex.Cplex()
        c.set_results_stream(None)
        c.set_log_stream(None)
        c.set_warning_stream(None)
        c.set_error_stream(None)
        c.read(str(path))
        c.parameters.threads.set(1)
        c.parameters.timelimit.set(time_limit)
        c.parameters.mip.tolerances.mipgap.set(1e-6)
        c.parameters.mip.tolerances.absmipgap.set(1e-6)
        t0 = c.get_time()
        c.solve()
        times.append(c.get_time() - t0)
        sol = c.solution
        has = sol.is_primal_feasible()
        res = {
            "file": path.name,
            "status": sol.get_status_string(),
            "objective": sol.get_objective_value() if has else None,
            "bound": sol.MIP.get_best_objective() if c.get_problem_type() != c.problem_type.QP else None,
            "nodes": sol.progress.get_num_nodes_processed(),
            "columns": c.variables.get_num(),
            "rows": c.linear_constraints.get_num(),
        }
    res["time_s"] = statistics.median(times)
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="MPS files or directories of them")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--json", help="write the results to this file")
    a = ap.parse_args()
    files: list[Path] = []
    for p in map(Path, a.paths):
        files += sorted(p.glob("*.mps")) if p.is_dir() else [p]
    if not files:
        print("no MPS files found", file=sys.stderr)
        return 2
    out = []
    print(f"{'file':40s} {'objective':>22s} {'status':>24s} {'time_ms':>9s} {'nodes':>7s}")
    for f in files:
        r = solve(f, a.repeat, a.time_limit)
        out.append(r)
        obj = "-" if r["objective"] is None else f"{r['objective']:.12g}"
        print(f"{r['file']:40s} {obj:>22s} {r['status']:>24s} {1e3 * r['time_s']:9.2f} {r['nodes']:7d}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
