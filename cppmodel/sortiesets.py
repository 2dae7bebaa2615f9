"""Sorties chosen among the flyable sets: where a battery flies only a few rows, a set partition.

A search that plans one battery per UAV and cuts it into sorties (:mod:`cppmodel.sortieplan`),
or plans a fleet of sorties, still chooses rows by neighbourhood; with a tight battery
what matters is which whole rows share a battery. :func:`set_partition` lists every row
set one battery can fly with its least closed flight (:func:`cppmodel.bounds.flysets.flyable_sets`)
and solves the exact model over them with HiGHS: binary ``x[k, S]`` (UAV k flies set S as
one sortie), ``u[k]`` (UAV k is used, the used ones first), every row in one chosen set,
and ``d_k + sum_S (f_k(S) + s) x[k, S] - s u[k] <= T``; minimise T. The sets are listed
for the fastest UAV; a slower one's flights ``f_k`` are computed again (a set it cannot
fly within the battery is closed to it). With targets a set holding target rows costs its
targets-first flight (:func:`cppmodel.bounds.flysets.targets_first`: those rows first, in
priority order), and each UAV flies at most one such set, its first sortie (a restriction:
a plan whose owner needs two batteries for its targets is not among these). HiGHS stops after
its root node (``nodes``; deterministic, no wall clock), and the plan is kept only where
it is shorter. Above ``MAX_BINARIES`` variables only some sets are offered, with the plan's own
sorties (a restricted master: no longer exact, but it holds the plan wherever the sets list its
sorties): first those the pricing of the flyable-set bound's LP offered HiGHS (each paid its
way at some point, :class:`~cppmodel.bounds.flyable.CoverLP`), then the others, each by least
reduced cost.
"""

from __future__ import annotations

import time

import numpy as np

from cppmodel.bounds.flyable import CoverLP
from cppmodel.bounds.flysets import closed_flights, flyable_sets, targets_first
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan, make_plan
from cppmodel.sortieplan import sortie_counts, with_sortie_counts

MAX_BINARIES = 6_000  # x[k, S] over the UAVs and the sets; above, the sets of least reduced cost
SAFETY_S = 60.0  # HiGHS's wall-clock safety net without a time limit (its root node: a few seconds at 50 rows)


def best_sequence(graph: Graph, k: int, rows, start: int = 0) -> list[tuple[int, bool]]:
    """UAV k's (0-based) least flight over ``rows`` from node ``start`` (the launch point) back to the
    launch point, as ``(row, reversed)`` pairs (Held-Karp with parents)."""
    rows = list(rows)
    q = len(rows)
    if not q:
        return []
    node = [(2 * r + 1, 2 * r + 2) for r in rows]
    t = lambda i, j: float(graph.arc_time(k, np.array(i), np.array(j)))  # noqa: E731
    ends = [(node[j][f], node[j][1 - f]) for j in range(q) for f in (0, 1)]  # (entry, exit) of 2 j + f
    fly = [t(a, b) for a, b in ends]
    cost = {(1 << (s // 2), s): t(start, ends[s][0]) + fly[s] for s in range(2 * q)}
    parent: dict = {}
    for mask in range(1, 1 << q):
        for s in range(2 * q):
            if (mask, s) not in cost:
                continue
            for s2 in range(2 * q):
                bit = 1 << (s2 // 2)
                if mask & bit:
                    continue
                c = cost[mask, s] + t(ends[s][1], ends[s2][0]) + fly[s2]
                if c < cost.get((mask | bit, s2), np.inf):
                    cost[mask | bit, s2], parent[mask | bit, s2] = c, (mask, s)
    full = (1 << q) - 1
    state = min(((full, s) for s in range(2 * q)), key=lambda m_s: cost[m_s] + t(ends[m_s[1]][1], 0))
    seq = []
    while state is not None:
        seq.append((rows[state[1] // 2], bool(state[1] % 2)))
        state = parent.get(state)
    return seq[::-1]


def _sortie_rows(graph: Graph, u) -> list[list[int]]:
    """The rows of each sortie of a plan's UAV ``u`` (its route lands on the launch point between them)."""
    from cppmodel.plans.checker import sorties_of

    if not u.rows:
        return []
    rows = iter(u.rows)
    return [[next(rows) for _ in range((len(pts) - 2) // 2)] for pts in sorties_of(list(u.route), graph.launch, 1e-6)]


def _sortie(graph: Graph, k: int, rows, prio, rank: dict) -> list[tuple[int, bool]]:
    """UAV k's sortie over ``rows``: its target rows first (priority order, fixed entries), then the
    rest in the order of least flight (as :func:`cppmodel.bounds.flysets.targets_first` charges it)."""
    mine = sorted(rank[r] for r in rows if r in rank)
    head = [(prio.rows[j], bool(prio.reversed[j])) for j in mine]
    start = 0 if not head else graph.row_nodes(head[-1][0])[0 if head[-1][1] else 1]  # the last target row's exit
    return head + best_sequence(graph, k, [r for r in rows if r not in rank], start)


def _flights(graph: Graph, sets, fastest: np.ndarray, prio=None) -> np.ndarray:
    """(M, n): each UAV's least closed flight over each set (targets first with ``prio``), inf above the
    battery (the fastest UAV's given)."""
    out = np.empty((graph.uavs, len(sets)))
    size = np.fromiter((len(s) for s in sets), dtype=np.int64, count=len(sets))
    for k in range(graph.uavs):
        c = graph.speed_class(k)
        if c < k:
            out[k] = out[c]
        elif graph.airspeed[k] == graph.airspeed.max():
            out[k] = fastest
        else:
            for q in np.unique(size).tolist():
                at = np.flatnonzero(size == q)
                out[k, at] = closed_flights(graph, k, np.asarray([sets[i] for i in at], dtype=np.int64))
            out[k] = targets_first(graph, k, sets, out[k], prio)
    lim = graph.max_flight_time_min
    return np.where(out <= lim * (1 + 1e-9) + 1e-9, out, np.inf)


def _choose(graph: Graph, sets, flights: np.ndarray, nodes: int, wall_s: float, heads: np.ndarray | None = None
            ) -> tuple[list[list[int]], bool] | None:
    """Per UAV, the indices of the sets it flies (the model of the module docstring), and whether
    ``wall_s`` stopped HiGHS; None without a solution. ``heads``: the sets holding target rows,
    of which each UAV flies one at most."""
    import highspy
    from pyomo.common.tee import capture_output

    with capture_output(capture_fd=True):  # HiGHS prints its banner on stdout when made
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    R, M, n, swap = graph.n_rows, graph.uavs, len(sets), float(graph.battery_swap_min)
    inf = highspy.kHighsInf
    nx, T = M * n, M * n + M  # x[k, i] at k n + i, u[k] at nx + k, then T
    open_ = np.isfinite(flights).ravel()  # a set a UAV cannot fly is closed to it
    h.addVars(T + 1, np.zeros(T + 1), np.concatenate([open_.astype(float), np.ones(M), [inf]]))
    flights = np.where(np.isfinite(flights), flights, 0.0)
    h.changeColsCost(1, np.array([T], dtype=np.int32), np.array([1.0]))
    h.changeColsIntegrality(T, np.arange(T, dtype=np.int32), np.full(T, highspy.HighsVarType.kInteger))
    holders = [[] for _ in range(R)]
    for i, s in enumerate(sets):
        for r in s:
            holders[r].append(i)
    for r in range(R):  # every row in one chosen set
        idx = np.array([k * n + i for k in range(M) for i in holders[r]], dtype=np.int32)
        h.addRow(1.0, 1.0, len(idx), idx, np.ones(len(idx)))
    for k in range(M):
        xs = np.arange(k * n, (k + 1) * n, dtype=np.int32)
        d = graph.delay(k + 1)  # d_k + sum (f + s) x - s u <= T
        h.addRow(-inf, -d, n + 2, np.concatenate([xs, [nx + k, T]]).astype(np.int32),
                 np.concatenate([flights[k] + swap, [-swap, -1.0]]))
        h.addRow(-inf, 0.0, n + 1, np.concatenate([xs, [nx + k]]).astype(np.int32),
                 np.concatenate([np.ones(n), [-float(R)]]))  # only a used UAV flies
        if heads is not None and heads.any():  # one sortie with targets at most
            at = np.flatnonzero(heads)
            h.addRow(-inf, 1.0, len(at), (k * n + at).astype(np.int32), np.ones(len(at)))
        if k:  # the used UAVs come first (delays never fall along the order)
            h.addRow(0.0, inf, 2, np.array([nx + k - 1, nx + k], dtype=np.int32), np.array([1.0, -1.0]))
    h.setOptionValue("mip_max_nodes", int(nodes))
    h.setOptionValue("time_limit", float(wall_s))
    h.run()
    if h.getInfo().primal_solution_status != 2:  # kSolutionStatusFeasible
        return None
    x = np.asarray(h.getSolution().col_value[:nx]).reshape(M, n)
    return [np.flatnonzero(x[k] > 0.5).tolist() for k in range(M)], \
        h.getModelStatus() == highspy.HighsModelStatus.kTimeLimit


def set_partition(plan: Plan, graph: Graph, prio=None, nodes: int = 1, wall_s: float | None = None,
                  max_sets: int | None = None) -> Plan:
    """``plan``, or the plan of the set partition (module docstring) where that is shorter.

    ``stats.sortie_sets_from_min`` is then the makespan before; the bound is kept. HiGHS
    stops after ``nodes`` nodes, or after ``wall_s`` seconds (what is left of the run's time limit;
    ``SAFETY_S`` at most), which the plan's message then says. ``max_sets``: the listing's cap
    (:func:`cppmodel.bounds.flysets.flyable_sets`).
    """
    if not graph.multi_sortie or not plan.has_routes or all(len(u.sorties) <= 1 for u in plan.uavs):
        return plan
    t0 = time.perf_counter()
    listed = flyable_sets(graph, prio, max_sets, None if wall_s is None else t0 + wall_s)
    if listed is None:
        return plan
    sets, flights = listed
    if len(sets) * graph.uavs > MAX_BINARIES:  # the sets the LP's pricing offered, the others, and the plan's
        lp = CoverLP(sets, flights, graph.n_rows)
        lp.least_flight()
        where = {st: i for i, st in enumerate(sets)}
        own = [where.get(tuple(sorted(rows)), -1) for u in plan.uavs for rows in _sortie_rows(graph, u)]
        keep = np.union1d(np.lexsort((lp.reduced_costs(), ~lp.offered))[:MAX_BINARIES // graph.uavs],
                          [i for i in own if i >= 0]).astype(np.int64)
        sets, flights = [sets[i] for i in keep], flights[keep]
    limit = SAFETY_S if wall_s is None else min(SAFETY_S, wall_s)
    rank = {r: i for i, r in enumerate(prio.rows)} if prio is not None else {}
    heads = np.array([any(r in rank for r in st) for st in sets], dtype=bool)
    found = _choose(graph, sets, _flights(graph, sets, flights, prio), nodes, limit, heads)
    if found is None:
        return plan
    chosen, stopped = found
    sorties = [[_sortie(graph, k, sets[i], prio, rank) for i in sorted(idx, key=lambda i: not heads[i])]
               for k, idx in enumerate(chosen)]
    note = (f"{sortie_counts([len(c) for c in sorties])} chosen among the {len(sets)} row sets one battery flies "
            f"(a set partition; {plan.makespan_min:.2f} min before), {graph.battery_swap_min:g} min on the ground per "
            "battery swap" + (f" (HiGHS stopped by the {limit:g} s time limit)" if stopped else ""))
    out = make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method, status="feasible",
                    bound_min=plan.bound_min, solve_seconds=plan.solve_seconds + time.perf_counter() - t0,
                    solver=plan.solver, message=with_sortie_counts(plan.message, note),
                    stats={**plan.stats, "sortie_sets_from_min": plan.makespan_min})
    return out if out.makespan_min < plan.makespan_min - 1e-9 else plan
