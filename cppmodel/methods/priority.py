"""``--method priority``: the paper's multi-location domain decomposition with eqs 10-11.

Every block of adjacent rows is a candidate region. For each region and UAV this module
computes the parts of eqs 10-11 (``models/priority.py`` explains them); the Pyomo model
then picks the regions, gives them to UAVs and picks the join way, min-max with eq 3's
delays, solved by the configured MILP solver (HiGHS by default).

Our reading of the paper's vague points (README, "Reading the paper"):
- a region is a block of adjacent rows; it may hold at most ``max_targets_per_uav``
  targets (the paper: "no more than three");
- G_q is the rows of the region before the last search row (across the area), G_v+1 the
  rows after it; target rows already flown belong to neither;
- each of G_q, G_v+1 is swept boustrophedon, outward from the row next to the last search
  row (n_A) to the boundary row (n_B); each row is entered at the side where the UAV is
  (the parity rule); the two join orders are the min(., .) of eqs 10-11;
- a region with no target is covered by its optimal route (eqs 3-9 on that region).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from cppmodel.budget import Budget
from cppmodel.config import SolverConfig
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.heldkarp import HeldKarp
from cppmodel.plans.targets import PriorityRows
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.solvers import solve

Seq = list[tuple[int, bool]]


def _sweep(graph: Graph, t: np.ndarray, rows: list[int], node: int) -> tuple[float, Seq, int, float]:
    """Boustrophedon over ``rows`` in the given order from ``node``.

    Returns (internal time n_A -> n_B, sequence, final node, the transit into n_A).
    """
    seq: Seq = []
    internal = first = 0.0
    for i, r in enumerate(rows):
        a, b = graph.row_nodes(r)
        rev = t[node, b] < t[node, a]          # enter at the side where the UAV is
        if rev:
            a, b = b, a
        if i == 0:
            first = t[node, a]
        else:
            internal += t[node, a]
        internal += t[a, b]
        seq.append((r, bool(rev)))
        node = b
    return internal, seq, node, first


def region_parts(graph: Graph, k: int, block: range, prio: PriorityRows | None,
                 hk: HeldKarp | None) -> dict | None:
    """Eqs 10-11's parts for UAV k (0-based) flying ``block``; None if not allowed."""
    t = np.asarray(graph.times[k])
    own = [i for i, r in enumerate(prio.rows) if r in block] if prio else []
    if not own:
        mask = sum(1 << r for r in block)
        if hk is not None:
            seq = hk.sequence(mask)
            tour = float(hk.tour[mask])
        else:  # too many rows for Held-Karp: the better boustrophedon of the two ends
            cands = [_sweep(graph, t, list(rr), 0) for rr in (list(block), list(block)[::-1])]
            best = min(cands, key=lambda c: c[0] + c[3] + t[c[2], 0])
            seq, tour = best[1], best[0] + best[3] + t[best[2], 0]
        parts = {"chain": 0.0, "ways": {1: (tour, 0.0, 0.0, seq), 2: (tour, 0.0, 0.0, seq)}}
        return parts
    if prio.max_per_uav is not None and sum(prio.counts[i] for i in own) > prio.max_per_uav:
        return None
    chain, node, head = 0.0, 0, []
    for i in own:
        a, b = graph.row_nodes(prio.rows[i])
        if prio.reversed[i]:
            a, b = b, a
        chain += t[node, a] + t[a, b]
        node = b
        head.append((prio.rows[i], prio.reversed[i]))
    last = prio.rows[own[-1]]
    taken = {prio.rows[i] for i in own}
    g_q = [r for r in range(last - 1, block.start - 1, -1) if r not in taken]      # outward, before
    g_v1 = [r for r in range(last + 1, block.stop) if r not in taken]             # outward, after
    ways = {}
    for w, (first, second) in {1: (g_q, g_v1), 2: (g_v1, g_q)}.items():
        t1, s1, n1, l1 = _sweep(graph, t, first, node)
        t2, s2, n2, l2 = _sweep(graph, t, second, n1)
        link = l1 + l2 + t[n2, 0]
        tq, tv = (t1, t2) if w == 1 else (t2, t1)
        ways[w] = (tq, tv, link, head + s1 + s2)
    return {"chain": chain, "ways": ways}


@dataclass(frozen=True)
class DecompositionParams:
    """The ``[decomposition]`` table."""

    max_rows: int = param(14, "up to this many rows a region without targets is flown by its optimal "
                              "route (Held-Karp), beyond by the better boustrophedon")


def decomposition_data(graph: Graph, prio: PriorityRows | None, max_rows: int = 14) -> tuple[dict, dict]:
    """Pyomo's data dict for ``models/priority.py``, and the routes behind each entry.

    Returns ``(data, parts)``: ``data`` in the plain-dict form ``{None: {...}}``;
    ``parts[b, k]["ways"][w][3]`` is the sequence of region b flown by UAV k joined by way w.
    """
    R, M = graph.n_rows, graph.uavs
    blocks = [range(a, b) for a in range(R) for b in range(a + 1, R + 1)]
    hks: dict[bytes, HeldKarp | None] = {}
    parts = {}
    for k in range(M):
        key = graph.times[k].tobytes()
        if key not in hks:
            hks[key] = HeldKarp(np.asarray(graph.times[k]), R) if R <= max_rows else None
        for bi, blk in enumerate(blocks):
            p = region_parts(graph, k, blk, prio, hks[key])
            if p is not None:
                parts[bi, k + 1] = p
    K = list(range(1, M + 1))
    B = sorted({bi for bi, _ in parts})
    data = {"K": {None: K}, "B": {None: B}, "R": {None: list(range(R))},
            "d": {k: graph.delay(k) for k in K}, "covers": {}, "T_chain": {}, "T_Gq": {}, "T_Gv1": {},
            "T_link": {}}
    for bi in B:
        for r in blocks[bi]:
            data["covers"][bi, r] = 1
        for k in K:
            p = parts.get((bi, k))
            data["T_chain"][bi, k] = p["chain"] if p else _PRICED_OUT
            for w in (1, 2):
                tq, tv, link, _ = p["ways"][w] if p else (0.0, 0.0, 0.0, None)
                data["T_Gq"][bi, k, w], data["T_Gv1"][bi, k, w], data["T_link"][bi, k, w] = tq, tv, link
    if graph.max_flight_time_min is not None:
        data["T_flight"] = {None: graph.max_flight_time_min}
    return {None: data}, parts


_PRICED_OUT = 1e6  # the time of a region a UAV may not own (a UAV-specific limit)


def solve_priority(graph: Graph, prio: PriorityRows | None, solver: SolverConfig, *,
                   instance: str = "", max_rows: int = 14) -> Plan:
    """The decomposition plan: regions, owners and join ways chosen by models/priority.py."""
    import pyomo.environ as pyo

    from cppmodel.methods.milp import load_model

    t0 = time.perf_counter()
    M = graph.uavs
    pdata, parts = decomposition_data(graph, prio, max_rows)
    m = load_model("priority").create_instance(pdata)
    build = time.perf_counter() - t0
    res = solve(m, solver)
    stats = {"regions": len(pdata[None]["B"][None]), "build_seconds": build, "nodes": res.nodes}
    if res.status in ("infeasible", "no_solution") or (res.objective is not None and res.objective >= _PRICED_OUT / 2):
        why = res.message
        if res.status != "no_solution" and prio is not None and prio.max_per_uav is not None:
            why = (f"no decomposition into {M} regions gives each UAV at most {prio.max_per_uav} targets"
                   f"{' and keeps the flight-time limit' if graph.max_flight_time_min else ''}; "
                   f"add UAVs (--uavs) or cluster the targets (raise priority.max_targets_per_uav).")
        status = "infeasible" if res.status != "no_solution" else "no_solution"
        return no_plan(instance=instance, method="priority", status=status, message=why,
                       solve_seconds=time.perf_counter() - t0, solver=solver.name, stats=stats)
    seqs: list[Seq] = [[] for _ in range(M)]
    for (bi, k, w), var in m.w.items():
        if (pyo.value(var) or 0) > 0.5:
            seqs[k - 1] = list(parts[bi, k]["ways"][w][3])
    # the decomposition's own value (eqs 10-11); the plan's times are recomputed from routes
    return make_plan(graph, seqs, instance=instance, method="priority", status="feasible",
                     bound_min=None, solve_seconds=time.perf_counter() - t0, solver=solver.name,
                     message="domain decomposition (eqs 10-11): a heuristic for the targets-first optimum; "
                             "see priority-exact for the proven one",
                     stats={**stats, "model_objective": res.objective, "model_status": res.status})


def _solve(problem: Problem, params: DecompositionParams, budget: Budget, seed: int) -> Plan:
    solver = replace(problem.solver, time_limit_s=budget.wall_s or problem.solver.time_limit_s)
    return solve_priority(problem.graph, problem.prio, solver, instance=problem.name, max_rows=params.max_rows)


METHOD = Method("priority", "heuristic", "the paper's method: multi-location domain decomposition with eqs 10-11 "
                "(models/priority.py, configured solver)", _solve, DecompositionParams, "decomposition",
                targets="need", uses_solver=True)
