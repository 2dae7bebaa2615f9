"""Proven lower bounds on eqs 3-9's optimal makespan, cheap at any size (O(R log R + R M); sorties: capped).

:func:`lower_bound` returns the largest of three bounds (:func:`out_and_back` and
:func:`workload` here, :func:`~cppmodel.bounds.reach.reach` in :mod:`.reach`), each
valid for eqs 3-9 with eq 3's launch delays, the flight limit and targets first (which
only restrict the plans); with battery swaps a fourth, the flyable-set bound of
:mod:`.flyable` (every row set one battery flies, and an LP), whose listing is capped.
Notation: UAV k (1-based) has delay ``d_k = t_s ceil(k/O)``, nondecreasing in k; a used
UAV's time is ``T_k = d_k + F_k`` with ``F_k`` its closed flight; every row is flown whole
by one UAV. Two facts carry all three bounds:

* *Straight lines are fastest.* In a uniform wind slower than the airspeed, the
  points a UAV can reach from p within time t form the disc of radius ``v t`` around
  ``p + w t``, which grows with t; so the straight-line time ``t(p, q)`` never exceeds the
  time of any path from p to q (the triangle inequality of :meth:`Graph.arc_time`).
* *Lower-bounding every UAV by the best one.* Replacing each arc time by its minimum over
  the fleet lowers every plan's times, so a bound of the relaxed times bounds the true ones.
"""
from __future__ import annotations

import math

import numpy as np

from cppmodel.graph import Graph
from cppmodel.bounds.bisection import least
from cppmodel.bounds.reach import reach
from cppmodel.bounds.flyable import flyable_bound
from cppmodel.routing.arcs import row_neighbours
from cppmodel.routing.sorties import flight_budget, sortie_flights
from cppmodel.routing.split import row_out_and_back


def _classes(graph: Graph) -> list[int]:
    """One UAV of each airspeed (UAVs of one airspeed have equal arc times)."""
    return sorted({graph.speed_class(k) for k in range(graph.uavs)})


def _fleet_min(graph: Graph, i, j) -> np.ndarray:
    """The fleet's least flight minutes on arcs i -> j."""
    return np.min([graph.arc_time(k, i, j) for k in _classes(graph)], axis=0)


def _legs(graph: Graph) -> dict[str, np.ndarray]:
    """Per row, fleet minima of: the row, the launch point to each end, each end to the launch point."""
    R = graph.n_rows
    s, e = 2 * np.arange(R) + 1, 2 * np.arange(R) + 2
    z = np.zeros(R, dtype=int)
    return {"row_f": _fleet_min(graph, s, e), "row_r": _fleet_min(graph, e, s),
            "out_s": _fleet_min(graph, z, s), "out_e": _fleet_min(graph, z, e),
            "home_s": _fleet_min(graph, s, z), "home_e": _fleet_min(graph, e, z)}


def out_and_back(graph: Graph, prio=None) -> float:
    """The row farthest from the launch point, flown alone.

    Whoever flies row r, say UAV k, flies a closed route through r's two ends in some
    direction, so by the triangle inequality ``T_k >= d_k + t(L, a) + t(a, b) + t(b, L)``
    with (a, b) r's ends in flown order; hence ``T >= max_r min_{k, direction}(...)``,
    and targets first fixes a target row's direction. O(R M).
    """
    fixed = np.full(graph.n_rows, -1)
    if prio is not None:
        fixed[list(prio.rows)] = [int(v) for v in prio.reversed]
    fwd, rev = row_out_and_back(graph)
    one = np.where(fixed == 0, fwd, np.where(fixed == 1, rev, np.minimum(fwd, rev)))
    d = np.array([graph.delay(k + 1) for k in range(graph.uavs)])
    return float((d[:, None] + one).min(axis=0).max())


def _exit_costs(graph: Graph, legs: dict, k: int = 8) -> np.ndarray:
    """Per row, a lower bound on the arc leaving it towards another row's end (fleet minimum).

    Times to the ``k`` nearest rows are computed; rows farther away are at least the
    k-th distance off, flown at most at airspeed + wind speed.
    """
    R = graph.n_rows
    if R < 2:
        return np.full(R, np.inf)
    nb = np.asarray(row_neighbours(graph, k), dtype=int)
    ends = graph.points[1:].reshape(R, 2, 2)
    best = np.full(R, np.inf)
    for a in (1, 2):
        for b in (1, 2):
            i = np.repeat(2 * np.arange(R) + a, nb.shape[1])
            j = (2 * nb + b).reshape(-1)
            best = np.minimum(best, _fleet_min(graph, i, j).reshape(R, -1).min(axis=1))
    if nb.shape[1] < R - 1:  # rows beyond the k-th
        far = np.linalg.norm(ends[nb[:, -1]][:, :, None, :] - ends[:, None, :, :], axis=-1).min(axis=(1, 2))
        fastest = float(graph.airspeed.max()) + math.hypot(*graph.wind)
        best = np.minimum(best, far / fastest)
    return best


def _min_uavs(graph: Graph, prio) -> int:
    """The fewest UAVs that can share the targets within ``max_per_uav`` (1 without targets)."""
    if prio is None or prio.max_per_uav is None:
        return 1
    return max(1, math.ceil(sum(prio.counts) / prio.max_per_uav))


def workload(graph: Graph, prio=None) -> float:
    """Total flight shared among the UAVs used, after their delays.

    With m UAVs used, the flights add up to at least W_m: every row flown (its faster
    direction), every row left once -- to another row's end or, for exactly the m
    rows that end a route, home -- and m legs out to m distinct rows. Rows that
    leave home cost ``home_r`` instead of the least exit ``x_r``, so the exits cost at
    least ``sum x_r`` plus the m smallest ``home_r - x_r``; the m legs out at least the
    m smallest ``out_r``. The m used UAVs have delays at least ``d_1 .. d_m`` and
    ``F_k <= T - d_k``, so ``T >= min over m of (W_m + d_1 + ... + d_m) / m``. With a
    flight limit (and battery swaps) ``F_k <= flight_budget(T - d_k)``
    (:func:`~cppmodel.routing.sorties.flight_budget`; sorties only add legs out and home,
    each at least the exit it replaces), so T_m is the least T with
    ``sum_k flight_budget(T - d_k) >= W_m`` (bisection). With battery swaps every sortie
    flies out and home: :func:`_sortie_workload`. O(R log R).
    """
    M, R = graph.uavs, graph.n_rows
    legs = _legs(graph)
    rows = np.minimum(legs["row_f"], legs["row_r"]).sum()
    x = _exit_costs(graph, legs)
    home = np.minimum(legs["home_s"], legs["home_e"])
    out = np.sort(np.minimum(legs["out_s"], legs["out_e"]))
    x = np.minimum(x, home)  # a row may as well go home
    ret = np.sort(home - x)
    d = np.array([graph.delay(k + 1) for k in range(M)])
    lim = graph.max_flight_time_min
    best = np.inf
    for m in range(_min_uavs(graph, prio), min(M, R) + 1):
        w = rows + x.sum() + ret[:m].sum() + out[:m].sum()
        if lim is None:
            best = min(best, (w + d[:m].sum()) / m)
        elif graph.battery_swap_min is not None or w <= m * lim * (1 + 1e-12):
            best = min(best, _least_time(graph, w, d[:m]))
    if not np.isfinite(best):
        return float(out_and_back(graph, prio))
    if graph.multi_sortie:
        best = max(best, _sortie_workload(graph, rows + x.sum(), ret, out, d))
    return float(best)


def _sortie_workload(graph: Graph, base: float, ret: np.ndarray, out: np.ndarray, d: np.ndarray) -> float:
    """The workload bound counting a leg out and a leg home per sortie.

    N sorties in all start at N distinct rows and end at N distinct rows, so their
    flights add up to at least ``W(N) = base + ret[:N].sum() + out[:N].sum()`` (``base``:
    the rows and their least exits, as in :func:`workload`). UAV k's sorties fly at most
    :func:`~cppmodel.routing.sorties.sortie_flights` ``(T - d_k)`` one by one (they dominate
    every schedule), so N sorties fly at most the N largest of those over the fleet: T
    is feasible only if that sum reaches ``W(N)`` for some N (bisection on T; both sides
    are computed for every N at once).
    """
    R = len(out)
    legs = np.concatenate([[0.0], np.cumsum(ret + out)])

    def covers(T: float) -> bool:
        f = np.sort(sortie_flights(graph, T - d).ravel())[::-1][:R]
        return bool((np.cumsum(f) >= (base + legs[1:len(f) + 1]) * (1 - 1e-12)).any())

    return least(covers, 0.0, float(d.max()) + base + legs[-1] + 1.0)


def _least_time(graph: Graph, work: float, d: np.ndarray) -> float:
    """The least T with ``sum_k flight_budget(T - d_k) >= work`` (bisection; the budget grows with T)."""
    def covers(T: float) -> bool:
        return float(np.maximum(flight_budget(graph, T - d), 0.0).sum()) >= work * (1 - 1e-12)

    lo = (work + d.sum()) / len(d)  # the budget never exceeds T - d_k
    return least(covers, lo, max(lo, float(d.max())) + work + 1.0)


def lower_bound(graph: Graph, prio=None, flyable_sets: int | None = None, deadline: float | None = None
                ) -> tuple[float, str]:
    """The best proven lower bound on the optimal makespan, and which argument gives it.

    Parameters
    ----------
    graph : Graph
        The turning-point graph (fleet, delays, wind, flight limit).
    prio : PriorityRows, optional
        Targets first: fixes target rows' directions and the fewest UAVs that can own them.
    flyable_sets : int, optional
        The flyable-set bound's listing cap (``[limits] flyable_sets``; default 60,000).
    deadline : float, optional
        A ``time.perf_counter()`` reading (the run's time limit) after which the flyable-set
        listing gives way (:func:`~cppmodel.bounds.flysets.stopped_by_time` says so).

    Returns
    -------
    (float, str)
        The bound in minutes and its name: ``out-and-back``, ``workload``, ``reach`` or
        (battery swaps) ``flyable sets``.
    """
    if graph.n_rows == 0:
        return 0.0, "empty"
    found = {"out-and-back": out_and_back(graph, prio), "workload": workload(graph, prio),
             "reach": reach(graph, prio)}
    if graph.multi_sortie:
        found["flyable sets"] = flyable_bound(graph, prio, flyable_sets, deadline)
    name = max(found, key=lambda k: (found[k], k))
    return found[name], name
