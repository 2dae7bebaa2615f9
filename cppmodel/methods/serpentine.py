"""``--method serpentine``: rows in index order, alternating direction, split optimally.

The simplest sound baseline for large areas, and the worked example of
``docs/adding-a-method.md``. Rows are flown in their order across the area, each in the
direction opposite to the one before (a boustrophedon, or serpentine), and the one
giant sequence is cut into at most M pieces, in launch order, by the exact min-max split
of :mod:`cppmodel.routing.linear` (eq 3's delays and the flight limit included). Four
giants are tried -- from either side of the area, first row flown either way -- and the
best is kept. Time and memory are O(M R) per bisection step: milliseconds at 1,000 rows.
"""

from __future__ import annotations

import time

import numpy as np

from cppmodel.budget import Budget
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, NoParams, Problem
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.routing.codes import decode
from cppmodel.routing.linear import routes_of, split_linear
from cppmodel.routing.split import limit_message


def serpentines(n_rows: int) -> list[np.ndarray]:
    """The four boustrophedon giants over rows 0..R-1 (oriented-row codes)."""
    r = np.arange(n_rows)
    out = []
    for order in (r, r[::-1]):
        for first in (0, 1):
            out.append(2 * order + ((np.arange(n_rows) + first) % 2))
    return out


def solve_serpentine(graph: Graph, *, instance: str = "") -> Plan:
    """The best split serpentine of the four."""
    t0 = time.perf_counter()
    best = None
    for giant in serpentines(graph.n_rows):
        s = split_linear(graph, giant)
        if best is None or s.makespan < best[0].makespan:
            best = (s, giant)
    split, giant = best
    if not np.isfinite(split.makespan):
        return no_plan(instance=instance, method="serpentine", status="no_solution",
                       message=limit_message(graph, "serpentine"), solve_seconds=time.perf_counter() - t0)
    seqs = [decode(r) for r in routes_of(giant.tolist(), split)]
    return make_plan(graph, seqs, instance=instance, method="serpentine", status="feasible",
                     solve_seconds=time.perf_counter() - t0, solver="serpentine")


def _solve(problem: Problem, params: NoParams, budget: Budget, seed: int) -> Plan:
    return solve_serpentine(problem.graph, instance=problem.name)


METHOD = Method("serpentine", "heuristic", "rows in order, alternating direction, cut into launch-ordered pieces "
                "by the exact min-max split (large areas, milliseconds)", _solve)
