"""How far a bound over the UAVs' row sets could go: an offline MILP relaxation (issue 10).

``cppmodel.bounds.reach`` relaxes the rows to be divisible among the UAVs and measures
each UAV by how far its farthest row lies. This script asks what the same kind of
argument gives when every row is flown whole by one UAV, on parallel rows with the
launch point below and left of them (as on the suite's comb, ``concave-100r-6u``):
UAV k flying row set S is charged

    d_k + (sum of S's row lengths + sqrt(V_S^2 + A_S^2)) / v_k

with ``V_S`` twice the climb from the launch point to S's highest row (rows do not move
across, so the transits climb it and come back) and ``A_S`` the travel along the rows
that S's own rows do not make: every point along the rows between the launch point and
S's far end is passed at least twice by the closed route, once by each row of S that
spans it, so the transits pass it ``max(0, 2 - n_S)`` more times. Transits are straight
lines, so by Minkowski's inequality they fly at least ``sqrt(V^2 + A^2)``. Each term is
a lower bound of UAV k's time, so the min over assignments of the max over UAVs bounds
the optimal makespan (no wind; it drops the hops between rows of one level).

HiGHS solves that min-max as a MILP: rows assigned by binaries (``--divisible``: by
fractions, which is what the reach bound does), climbs by monotone level binaries, the
along travel by monotone interval binaries, the square root by 12 tangent planes. The
MILP's dual bound is a proven lower bound; its incumbent is an assignment whose exact
charge (recomputed here, with the square root) caps what any bound of this kind can prove.

    python benchmarks/row_set_relaxation.py --only concave-100r-6u-s0 --time-limit 120 \\
        --out benchmarks/results/row_set_relaxation.csv

Benchmark-only: cppmodel does not import it.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import highspy
import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from large_instances import instance_dict, suite, toml_text  # noqa: E402


def frame(graph):
    """Offsets across (y) and along (a) the rows from the launch point; None unless the rows suit the argument."""
    R = graph.n_rows
    ends = graph.points[1:].reshape(R, 2, 2)
    u = ends[0, 1] - ends[0, 0]
    u = u / np.linalg.norm(u)
    n = np.array([-u[1], u[0]])
    y = ends[:, 0] @ n - graph.points[0] @ n
    a = ends @ u - graph.points[0] @ u
    if graph.has_wind or np.ptp(ends @ n, axis=1).max() > 1e-6:
        return None
    if (y <= 0).all():
        y = -y
    if (a.max(axis=1) <= 0).all():
        a = -a
    if (y <= 0).any() or (a < 0).any():
        return None  # the launch point must lie on one side of every row, across and along
    return y, a.min(axis=1), a.max(axis=1)


def charge(graph, rows_of_k, y, lo, hi) -> float:
    """The exact charge of an assignment: max over UAVs of delay + (rows + sqrt(V^2 + A^2)) / v."""
    cuts = np.unique(np.concatenate([[0.0], lo, hi]))
    mid, wid = (cuts[:-1] + cuts[1:]) / 2, np.diff(cuts)
    worst = 0.0
    for k, rows in enumerate(rows_of_k):
        if len(rows):
            rows = np.asarray(rows)
            n = ((lo[rows, None] <= mid) & (hi[rows, None] >= mid)).sum(axis=0)
            along = (np.maximum(0, 2 - n) * wid * (mid < hi[rows].max())).sum()
            t = graph.delay(k + 1) + ((hi - lo)[rows].sum() + math.hypot(2 * y[rows].max(), along)) / graph.airspeed[k]
            worst = max(worst, t)
    return worst


def solve(graph, time_limit: float, divisible: bool, planes: int = 12) -> dict:
    """The MILP of the module docstring: its dual bound, and its incumbent's exact charge."""
    y, lo, hi = frame(graph)
    R, M = graph.n_rows, graph.uavs
    levels, level_of = np.unique(np.round(y, 6), return_inverse=True)
    climb = np.diff(np.concatenate([[0.0], levels]))  # from the level below (the launch point for the first)
    cuts = np.unique(np.concatenate([[0.0], lo, hi]))
    mid, wid = (cuts[:-1] + cuts[1:]) / 2, np.diff(cuts)
    spans = (lo[:, None] <= mid) & (hi[:, None] >= mid)  # row r flies along interval j
    passes = hi[:, None] > mid  # a route with row r passes interval j
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(time_limit))
    inf = highspy.kHighsInf

    def var(lb=0.0, ub=inf, cost=0.0, integer=False) -> int:
        h.addVar(lb, ub)
        j = h.getNumCol() - 1
        h.changeColCost(j, cost)
        if integer:
            h.changeColIntegrality(j, highspy.HighsVarType.kInteger)
        return j

    def row(idx, val, lo_=-inf, hi_=inf) -> None:
        h.addRow(lo_, hi_, len(idx), np.asarray(idx, dtype=np.int32), np.asarray(val, dtype=float))

    T = var(cost=1.0)
    x = [[var(0, 1, integer=not divisible) for _ in range(R)] for _ in range(M)]
    up = [[var(0, 1, integer=True) for _ in levels] for _ in range(M)]  # UAV k climbs to level i
    out = [[var(0, 1, integer=True) for _ in mid] for _ in range(M)]  # UAV k passes interval j
    extra = [[var(0, 2) for _ in mid] for _ in range(M)]  # transit passes of interval j
    for r in range(R):
        row([x[k][r] for k in range(M)], [1.0] * M, lo_=1.0)
    for k in range(M):
        for r in range(R):
            row([x[k][r], up[k][level_of[r]]], [1, -1], hi_=0)
        for i in range(1, len(levels)):
            row([up[k][i], up[k][i - 1]], [1, -1], hi_=0)
        for j in range(len(mid)):
            for r in np.flatnonzero(passes[:, j]):
                row([x[k][r], out[k][j]], [1, -1], hi_=0)
            if j:
                row([out[k][j], out[k][j - 1]], [1, -1], hi_=0)
            own = np.flatnonzero(spans[:, j])
            row([extra[k][j], out[k][j]] + [x[k][r] for r in own], [1, -2] + [1.0] * len(own), lo_=0)
        transit = var()
        for t in np.linspace(0, math.pi / 2, planes):  # sqrt(V^2 + A^2) >= V cos t + A sin t
            row([transit] + up[k] + extra[k], [1.0] + list(-2 * math.cos(t) * climb) + list(-math.sin(t) * wid), lo_=0)
        v, d = float(graph.airspeed[k]), graph.delay(k + 1)
        row(x[k] + [transit, T, up[k][0]], list(hi - lo) + [1.0, -v, v * d], hi_=0)  # delay only if used
    for k in range(M - 1):  # equal UAVs: the first climbs at least as high (symmetry)
        if graph.delay(k + 1) == graph.delay(k + 2) and graph.airspeed[k] == graph.airspeed[k + 1]:
            row(up[k] + up[k + 1], [1.0] * len(levels) + [-1.0] * len(levels), lo_=0)
    t0 = time.perf_counter()
    h.run()
    info = h.getInfo()
    found = np.nan
    if not divisible and info.primal_solution_status == 2:
        sol = np.asarray(h.getSolution().col_value)
        found = charge(graph, [[r for r in range(R) if sol[x[k][r]] > 0.5] for k in range(M)], y, lo, hi)
    return {"status": h.modelStatusToString(h.getModelStatus()), "bound_min": info.mip_dual_bound,
            "assignment_min": found, "seconds": round(time.perf_counter() - t0, 2)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="concave-100r-6u-s0", help="comma-separated suite instance names")
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "row_set_relaxation.csv"))
    args = ap.parse_args(argv)
    from cppmodel import pipeline
    from cppmodel.app.io import write_csv
    from cppmodel.area.geometry import generate_rows
    from cppmodel.area.reader import load_instance
    from cppmodel.bounds import lower_bound

    work = Path(tempfile.mkdtemp(prefix="row_sets_"))
    out = []
    for spec in [s for s in suite(10_000) if s.name in args.only.split(",")]:
        path = work / f"{spec.name}.toml"
        path.write_text(toml_text(instance_dict(spec)))
        inst = load_instance(path)
        graph = pipeline.graph_of(inst, generate_rows(inst).rows)
        if frame(graph) is None:
            print(f"{spec.name}: the rows do not suit the argument (wind, or the launch point among them)")
            continue
        for divisible in (True, False):
            r = {"instance": spec.name, "rows": "divisible" if divisible else "whole",
                 "cheap_bound_min": lower_bound(graph)[0], **solve(graph, args.time_limit, divisible)}
            out.append(r)
            print(r, flush=True)
    write_csv(Path(args.out), pd.DataFrame(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
