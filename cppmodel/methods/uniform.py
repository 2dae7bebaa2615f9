"""``--method uniform``: the paper's uniform decomposition (Jinghong, Fig. 9).

The rows are cut into M blocks of adjacent rows whose sizes differ by at most one (the
larger blocks first across the area: 3, 3, 2 for Jinghong's 8 rows and 3 UAVs). Each
block is flown boustrophedon, from whichever of its four corners gives the shortest
route, and the blocks are given to the UAVs in the order that minimises the makespan
(all orders are tried up to 7 UAVs; beyond, the longest block goes to the earliest
launch). Targets are ignored: this is the paper's
comparison without priority and without balancing by time.

No block waits for a late launch while an earlier UAV at least as fast idles: among
equal makespans the order search keeps the one with the smaller sum of times, which
moving a block to such a UAV never increases, and the first such order in
lexicographic order (the one on the earlier UAV); beyond 7 UAVs the blocks go to the
first UAVs. Routes are priced once per speed class, so a fleet of 1,000 costs no more
than one UAV per class.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np

from cppmodel.budget import Budget
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, NoParams, Problem
from cppmodel.routing.tours import speed_classes
from cppmodel.plans.plan import Plan, make_plan, no_plan

Seq = list[tuple[int, bool]]


def boustrophedon(graph: Graph, k: int, rows: list[int]) -> tuple[float, Seq]:
    """The shortest closed boustrophedon of UAV k (0-based) over ``rows``, of 4 corners."""
    best = (np.inf, [])
    for order in (rows, rows[::-1]):
        for first_rev in (False, True):
            seq = [(r, bool(first_rev ^ (i % 2 == 1))) for i, r in enumerate(order)]
            flight = graph.flight(k, seq)
            if flight < best[0]:
                best = (flight, seq)
    return best


def uniform_blocks(n_rows: int, n_uavs: int) -> list[list[int]]:
    """Adjacent blocks of sizes differing by at most one, larger first."""
    m = min(n_rows, n_uavs)
    sizes = [n_rows // m + (1 if i < n_rows % m else 0) for i in range(m)]
    out, start = [], 0
    for s in sizes:
        out.append(list(range(start, start + s)))
        start += s
    return out


MAX_ORDERS = 5040  # 7 UAVs; beyond, the longest block goes to the earliest launch


def _longest_first(graph: Graph, blocks, tours) -> tuple[int, ...]:
    """Blocks by decreasing flight (of UAV 1) to UAVs by increasing launch delay."""
    by_len = sorted(range(len(blocks)), key=lambda b: -tours[b, 0][0])
    by_delay = sorted(range(graph.uavs), key=lambda k: (graph.delay(k + 1), k))
    perm = [0] * len(blocks)
    for b, k in zip(by_len, by_delay):
        perm[b] = k
    return tuple(perm)


def solve_uniform(graph: Graph, *, instance: str = "") -> Plan:
    """The uniform decomposition's plan, blocks assigned to UAVs in the best order."""
    t0 = time.perf_counter()
    blocks = uniform_blocks(graph.n_rows, graph.uavs)
    lim = graph.max_flight_time_min
    cls = speed_classes(graph)
    by_class = {(b, c): boustrophedon(graph, c, blk) for b, blk in enumerate(blocks) for c in set(cls)}
    tours = {(b, k): by_class[b, cls[k]] for b in range(len(blocks)) for k in range(graph.uavs)}
    best = None
    if math.perm(graph.uavs, len(blocks)) > MAX_ORDERS:
        orders = [_longest_first(graph, blocks, tours)]
    else:
        orders = itertools.permutations(range(graph.uavs), len(blocks))
    for perm in orders:
        times = [tours[b, k][0] + graph.delay(k + 1) for b, k in enumerate(perm)]
        if lim is not None and any(tours[b, k][0] > lim for b, k in enumerate(perm)):
            continue
        key = (max(times), sum(times))
        if best is None or key < best[0]:
            best = (key, perm)
    if best is None:
        return no_plan(instance=instance, method="uniform", status="no_solution",
                       message=f"no uniform split keeps every UAV within max_flight_time_min = {lim:g} min",
                       solve_seconds=time.perf_counter() - t0)
    seqs: list[Seq] = [[] for _ in range(graph.uavs)]
    for b, k in enumerate(best[1]):
        seqs[k] = tours[b, k][1]
    return make_plan(graph, seqs, instance=instance, method="uniform", status="feasible",
                     solve_seconds=time.perf_counter() - t0, solver="uniform")


def _solve(problem: Problem, params: NoParams, budget: Budget, seed: int) -> Plan:
    return solve_uniform(problem.graph, instance=problem.name)


METHOD = Method("uniform", "heuristic", "the paper's uniform decomposition (Fig. 9): equal blocks of adjacent "
                "rows, each flown boustrophedon", _solve)
