"""Data in, routes out, and warm starts for the row-level models ``models/coverage_rows.py``
and ``models/priority_rows.py``.

The row models number nodes as :class:`cppmodel.graph.Graph` does (0 the launch point,
``2r+1``/``2r+2`` row r's start/end) and UAVs 1..M in launch order. A UAV's route is a
cycle of legs ``x[i, j, k]`` (i < j) and rows ``z[r, k]``; :func:`routes` walks it from the
launch point and says in which direction each row is flown. The models are undirected,
so they need times that are the same both ways (no wind): :func:`pyomo_data` refuses
others with a sentence that names the way out.
"""

from __future__ import annotations

import math

import numpy as np

from cppmodel.graph import Graph

Sequence_ = list[tuple[int, bool]]
TOL = 1e-6


class AsymmetricTimes(ValueError):
    """The graph's times depend on the direction (a wind): the row models cannot take them."""


def _check_symmetric(graph: Graph) -> np.ndarray:
    """The (M, N, N) times, after checking that each is the same both ways."""
    t = np.asarray(graph.times, dtype=float)
    if not np.allclose(t, np.transpose(t, (0, 2, 1)), rtol=1e-9, atol=1e-9):
        raise AsymmetricTimes("the row model needs flight times that are the same in both directions, and these "
                         "are not (a wind, or per-arc speeds, make them direction-dependent); use the model as "
                         "printed (models/coverage.py) or the exact method for this instance.")
    return t


def pyomo_data(graph: Graph) -> dict:
    """Pyomo's plain-dict data ``{None: {...}}`` for ``models/coverage_rows.py``.

    Parameters
    ----------
    graph : Graph
        The turning-point graph (symmetric times).

    Returns
    -------
    dict
        ``R``, ``M``, ``O``, ``t_s``, ``tau`` (minutes, node pairs i < j, UAVs 1..M) and
        ``T_flight`` when the fleet has an endurance limit.
    """
    t = _check_symmetric(graph)
    n = 2 * graph.n_rows + 1
    tau = {(i, j, k + 1): float(t[k, i, j]) for k in range(graph.uavs) for i in range(n) for j in range(i + 1, n)}
    data = {"R": {None: graph.n_rows}, "M": {None: graph.uavs}, "O": {None: graph.operators},
            "t_s": {None: float(graph.setup_time_min)}, "tau": tau}
    if graph.max_flight_time_min is not None:
        data["T_flight"] = {None: float(graph.max_flight_time_min)}
    return {None: data}


def priority_data(graph: Graph, prio) -> dict:
    """:func:`pyomo_data` plus the target rows for ``models/priority_rows.py``.

    ``prio`` is a :class:`cppmodel.plans.targets.PriorityRows`: target rows in priority
    order, whether each is entered at its end, targets per row, most targets per UAV.
    """
    data = pyomo_data(graph)
    d = data[None]
    d["V"] = {None: len(prio.rows)}
    d["q"] = {v + 1: int(r) for v, r in enumerate(prio.rows)}
    d["entry"] = {v + 1: 2 * int(r) + (2 if rev else 1) for v, (r, rev) in enumerate(zip(prio.rows, prio.reversed))}
    d["count"] = {v + 1: int(c) for v, c in enumerate(prio.counts)}
    if prio.max_per_uav is not None:
        d["cap"] = {None: int(prio.max_per_uav)}
    return data


def _on(var) -> bool:
    """A binary variable's value is 1 (None counts as 0)."""
    v = var.value
    return v is not None and v > 0.5


def _legs_of(instance, k: int) -> dict[int, list[int]]:
    """Node -> the nodes it is joined to by UAV k's flown legs."""
    adj: dict[int, list[int]] = {}
    for (i, j, kk), var in instance.x.items():
        if kk == k and _on(var):
            adj.setdefault(i, []).append(j)
            adj.setdefault(j, []).append(i)
    return adj


def _first_end(instance, graph: Graph, k: int, starts: list[int]) -> int:
    """Where UAV k's walk begins: a target row's entry if it has one, else the nearer end."""
    entries = set(instance.entry.values()) if hasattr(instance, "entry") else set()
    for a in starts:
        if a in entries:
            return a
    return min(starts, key=lambda a: (float(graph.times[k - 1][0, a]), a))


def _walk(instance, graph: Graph, k: int) -> Sequence_:
    """UAV k's rows in flown order, following its legs from the launch point."""
    adj = _legs_of(instance, k)
    mine = {r for r in range(graph.n_rows) if _on(instance.z[r, k])}
    starts = adj.get(0, [])
    if not starts:
        if mine:
            raise ValueError(f"UAV {k} flies rows {sorted(mine)} but never leaves the launch point")
        return []
    if len(starts) != 2:
        raise ValueError(f"UAV {k} has {len(starts)} legs at the launch point, not one out and one back")
    seq, node, seen = [], _first_end(instance, graph, k, starts), set()
    while node != 0:
        r = (node - 1) // 2
        if r not in mine or r in seen:
            raise ValueError(f"UAV {k} reaches row {r}'s end (node {node}) without flying that row once")
        seen.add(r)
        exit_ = node + 1 if node % 2 else node - 1
        seq.append((r, node % 2 == 0))
        onward = adj.get(exit_, [])
        if len(onward) != 1:
            raise ValueError(f"UAV {k} has {len(onward)} legs at node {exit_}, the end of row {r}, not one")
        node = onward[0]
    if seen != mine:
        raise ValueError(f"UAV {k}'s rows {sorted(mine - seen)} form a loop that does not touch the launch point")
    return seq


def routes(instance, graph: Graph) -> list[Sequence_]:
    """Per UAV in launch order, its ``(row, reversed)`` pairs from a solved row model.

    Parameters
    ----------
    instance : pyomo ConcreteModel
        A solved instance of ``models/coverage_rows.py`` or ``models/priority_rows.py``
        (or an edit of either) with its variables loaded.
    graph : Graph
        The graph its data came from.

    Returns
    -------
    list of list of (int, bool)
        One sequence per UAV (empty when unused); a route starts at a target row's entry
        when it has one, else at the end nearer to the launch point.

    Raises
    ------
    ValueError
        With a sentence, when the solution is not a set of whole-row routes from the
        launch point (an edited model can allow that).
    """
    seqs = [_walk(instance, graph, k) for k in range(1, graph.uavs + 1)]
    flown = [r for s in seqs for r, _ in s]
    missing = sorted(set(range(graph.n_rows)) - set(flown))
    twice = sorted({r for r in flown if flown.count(r) > 1})
    if missing or twice:
        raise ValueError(f"the routes leave rows {missing} unflown and fly rows {twice} more than once")
    return seqs


def _twin_order(instance, graph: Graph, seqs: list[Sequence_]) -> list[Sequence_]:
    """Among batch twins (``TWINS``), routes ordered by first row, as ``sym_batch`` asks."""
    out = [list(s) for s in seqs] + [[] for _ in range(graph.uavs - len(seqs))]
    if not hasattr(instance, "sym_batch") or not instance.sym_batch.active:
        return out
    twins = set(instance.TWINS)
    k = 1
    while k <= graph.uavs:
        j = k
        while j + 1 <= graph.uavs and j + 1 in twins:
            j += 1
        block = sorted(out[k - 1:j], key=lambda s: min((r for r, _ in s), default=math.inf))
        out[k - 1:j] = block
        k = j + 1
    return out


def _nodes(seq: Sequence_) -> list[int]:
    """Launch point, each row's entry and exit end in flown order, launch point."""
    out = [0]
    for r, rev in seq:
        out += [2 * r + 2, 2 * r + 1] if rev else [2 * r + 1, 2 * r + 2]
    return out + [0]


def _set_route(instance, graph: Graph, k: int, seq: Sequence_) -> float:
    """Set UAV k's x, z, y, u and flow for ``seq``; return its eq 3 time."""
    if not seq:
        return 0.0
    instance.y[k].set_value(1)
    nodes = _nodes(seq)
    for n in range(1, len(seq) + 1):
        instance.u[k, n].set_value(1)
    for r, _ in seq:
        instance.z[r, k].set_value(1)
    for leg in range(len(seq) + 1):  # legs: launch -> entry 1, exit 1 -> entry 2, ..., exit n -> launch
        i, j = nodes[2 * leg], nodes[2 * leg + 1]
        instance.x[min(i, j), max(i, j), k].set_value(1)
        if j != 0:
            instance.g[i, j].set_value(len(seq) - leg)
    t = graph.times[k - 1]
    return float(sum(t[i, j] for i, j in zip(nodes, nodes[1:]))) + graph.delay(k)


def _violated(instance) -> list[str]:
    """Names of the instance's active constraints that the current values break."""
    import pyomo.environ as pyo

    bad = []
    for c in instance.component_data_objects(pyo.Constraint, active=True):
        body = pyo.value(c.body, exception=False)
        if body is None or (c.has_lb() and body < pyo.value(c.lower) - TOL) or (
                c.has_ub() and body > pyo.value(c.upper) + TOL):
            bad.append(c.name)
    return bad


def warm_start(instance, graph: Graph, seqs, *, cutoff: bool = True) -> bool:
    """Set every variable of a row-model instance to a known plan (a MIP start).

    Routes of batch twins are reordered to satisfy ``sym_batch`` (same times, same
    delays: the plan's makespan is unchanged). When the plan satisfies every active
    constraint of the instance and ``cutoff`` is true, ``T_upper`` becomes its makespan,
    which tightens ``cut_upper``.

    Parameters
    ----------
    instance : pyomo ConcreteModel
        An instance of a row model (edited or not), before it is solved.
    graph : Graph
        The graph its data came from.
    seqs : list of list of (int, bool)
        The plan: per UAV in launch order, its ``(row, reversed)`` pairs.
    cutoff : bool
        Lower ``T_upper`` to the plan's makespan when the plan is feasible here.

    Returns
    -------
    bool
        Whether the plan satisfies all of the instance's constraints (an edited model
        may forbid it; HiGHS then ignores the start).
    """
    import pyomo.environ as pyo

    if len(seqs) > graph.uavs:
        raise ValueError(f"the plan has {len(seqs)} routes for {graph.uavs} UAVs")
    for v in instance.component_data_objects(pyo.Var):
        if not v.fixed:
            v.set_value(0)
    times = []
    for k, seq in enumerate(_twin_order(instance, graph, seqs), start=1):
        times.append(_set_route(instance, graph, k, seq))
        instance.T_k[k].set_value(times[-1])
    instance.m.set_value(sum(1 for s in seqs if s))
    makespan = max(times, default=0.0)
    instance.T.set_value(makespan)
    ok = not _violated(instance)
    if ok and cutoff:
        instance.T_upper.set_value(min(pyo.value(instance.T_upper), makespan + TOL * max(1.0, makespan)))
    return ok
