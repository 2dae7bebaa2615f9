"""The flyable-set bound for battery swaps: every row set one battery can fly, and a set-partitioning LP.

Where a battery flies only a few rows, the cheap bounds of :mod:`cppmodel.bounds` let
rows be divided among sorties, so they miss what a tight battery costs most: a sortie
holds whole rows (two of 2.2 min where 2.4 would fit), and each sortie flies its own way
out and home. Here every row set S that one battery can fly is listed with its least
closed flight ``f(S)`` (Held-Karp over its rows, both directions, launch point to launch
point), which is exactly what the brute force would charge.

*Listing.* The fastest airspeed is fastest on every arc (in a uniform wind its disc of
ground moves contains the slower ones'), so its ``f(S)`` is below every UAV's flight
over S. By the triangle inequality a row taken out of a closed flight never lengthens
it, so ``f`` grows with S and a set is flyable only if all its subsets are: the sets are
built size by size from the flyable ones (the Apriori join), and Held-Karp runs batched
in numpy over the candidates of one size.

*The bound.* A plan with N sorties covers each row once with N flyable sets, so its
flights add up to at least ``W(N) = min sum f(S) x_S`` over ``x >= 0`` with each row
covered once and ``sum x_S = N`` (an LP, solved by HiGHS for each N that can matter).
At makespan T, UAV k has ``T - d_k`` after its delay for flights and swaps: flying
``n_k >= 1`` sorties of at most the battery's ``B`` each, it flies at most
``cap_k(n_k) = min(n_k B, T - d_k - s (n_k - 1))`` (0 when unused). ``cap_k`` gains less
with every further sortie, so the most that N sorties shared among the fleet can fly is
the sum of the N largest gains over all UAVs (greedy). T is proven only if that reaches
W(N) for some N; the bound is the least such T (bisection), N taken from the fewest sets
that can cover the rows up to where even the least flight of any N plus N swaps no longer
fits (which grows with N). With targets, a set holding target rows is charged the flight
that flies them first (:func:`targets_first`), which every targets-first sortie over it
takes at least.

The listing is capped (``MAX_SETS`` sets, ``MAX_WORK`` Held-Karp operations, both scaled
by ``[limits] flyable_sets``): with a battery that flies many rows the sets explode and the
bound gives way (returns 0) to the cheap ones, which can then be far below (17.8 % on one
benchmark area that 278,478 sets bring to 3.9 %, in 47 s: the README).
"""

from __future__ import annotations

import math

import numpy as np

from cppmodel.bounds.bisection import least
from cppmodel.graph import Graph

MAX_SETS = 60_000  # the default of [limits] flyable_sets; the two caps below grow with it
MAX_CANDIDATES = 120_000  # sets of one size to try (the join's output, before Held-Karp)
MAX_WORK = 4e8  # Held-Karp element operations over all candidate sets
TOL = 1e-9
_BATCH_ELEMENTS = 4_000_000  # dp entries per batch (32 MB)


def closed_flights(graph: Graph, k: int, sets: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """Least closed flight of UAV k through each row set (rows of ``sets``, each of size q): batched Held-Karp.

    ``dp(mask, j, f)``: from the launch point over the rows of ``mask``, ending by flying
    row j in direction f (0: start to end), stored as ``dp[mask][:, 2 j + f]``.
    O(n q^2 2^q) elements in O(q 2^q) numpy steps. ``start``: per set, the node the flight
    starts from instead of the launch point (it still ends there).
    """
    n, q = sets.shape
    entry = 2 * sets[:, :, None] + 1 + np.array([0, 1])  # (n, q, 2) node entering each row, each way
    exit_ = 2 * sets[:, :, None] + 2 - np.array([0, 1])
    t = lambda i, j: graph.arc_time(k, i, j)  # noqa: E731
    fly = t(entry, exit_)
    begin = np.zeros_like(entry) if start is None else np.broadcast_to(np.asarray(start)[:, None, None], entry.shape)
    out = t(begin, entry) + fly
    home = t(exit_, np.zeros_like(exit_))
    if q == 1:
        return (out + home).min(axis=(1, 2))
    hop = t(exit_.reshape(1, n, 1, 2 * q), entry.transpose(1, 0, 2)[:, :, :, None])  # (j, n, f, i e)
    dp = np.full((1 << q, n, 2 * q), np.inf)  # (mask, set, last row and way), contiguous per mask
    for j in range(q):
        dp[1 << j][:, 2 * j:2 * j + 2] = out[:, j]
    for mask in range(3, 1 << q):
        if mask & (mask - 1) == 0:
            continue
        for j in range(q):
            if mask >> j & 1:
                dp[mask][:, 2 * j:2 * j + 2] = (dp[mask ^ (1 << j)][:, None, :] + hop[j]).min(axis=2) + fly[:, j]
    return (dp[-1] + home.reshape(n, 2 * q)).min(axis=1)


def targets_first(graph: Graph, k: int, sets: list[tuple[int, ...]], flights: np.ndarray, prio) -> np.ndarray:
    """``flights`` (UAV k's over ``sets``) with every set holding target rows charged as targets first fly it.

    In a targets-first plan a UAV flies all its target rows before any other, in priority
    order, each entered from its fixed end; so inside any one sortie its target rows come
    first, in that order, and the sortie flies at least: launch point, those rows in turn,
    then the set's other rows by Held-Karp from the last one's exit (``start``) back to the
    launch point. A set holding more targets than ``max_per_uav`` is flown by no plan (inf).
    Sets without targets keep their flights; without targets (``prio`` None) all do.
    """
    if prio is None:
        return flights
    rank = {r: i for i, r in enumerate(prio.rows)}
    out = np.array(flights, dtype=float)
    groups: dict[tuple, tuple[list[int], list[tuple[int, ...]]]] = {}  # (targets, others) -> sets, their others
    for i, s in enumerate(sets):
        mine = sorted(rank[r] for r in s if r in rank)
        if not mine:
            continue
        if prio.max_per_uav is not None and sum(prio.counts[j] for j in mine) > prio.max_per_uav:
            out[i] = np.inf
            continue
        rest = tuple(r for r in s if r not in rank)
        at, others = groups.setdefault((tuple(mine), len(rest)), ([], []))
        at.append(i)
        others.append(rest)
    t = lambda i, j: float(graph.arc_time(k, np.array(i), np.array(j)))  # noqa: E731
    for (mine, q), (at, others) in groups.items():
        head, node = 0.0, 0
        for j in mine:
            a, b = graph.row_nodes(prio.rows[j])[::-1] if prio.reversed[j] else graph.row_nodes(prio.rows[j])
            head, node = head + t(node, a) + t(a, b), b
        if q == 0:
            out[at] = head + t(node, 0)
        else:
            out[at] = head + _batched(graph, k, np.asarray(others, dtype=np.int64), node)
    return out


def _batched(graph: Graph, k: int, level: np.ndarray, start: int | None = None) -> np.ndarray:
    """:func:`closed_flights` over many sets of one size, in batches of ``_BATCH_ELEMENTS`` entries."""
    n, q = level.shape
    per = max(1, _BATCH_ELEMENTS // ((1 << q) * q * 2))
    begin = None if start is None else np.full(n, start, dtype=np.int64)
    return np.concatenate([closed_flights(graph, k, level[i:i + per], None if begin is None else begin[i:i + per])
                           for i in range(0, n, per)])


def _fastest(graph: Graph) -> int:
    """The UAV (0-based) of the highest airspeed: the least time on every arc."""
    return int(np.argmax(graph.airspeed))


def flyable_sets(graph: Graph, max_sets: int | None = None) -> tuple[list[tuple[int, ...]], np.ndarray] | None:
    """Every row set one battery can fly (fastest UAV), with its least closed flight; None above the
    caps (``max_sets`` sets, default ``MAX_SETS``; ``MAX_WORK`` Held-Karp element operations and
    ``MAX_CANDIDATES`` sets of one size to try, both scaled by ``max_sets / MAX_SETS``).

    Returns
    -------
    (sets, flights) or None
        Sorted row tuples and their flights in minutes.
    """
    if graph.max_flight_time_min is None:
        return None
    scale = 1.0 if max_sets is None else max_sets / MAX_SETS
    key = (MAX_SETS * scale, MAX_WORK * scale, MAX_CANDIDATES * scale)
    if _LAST[0] is not graph or _LAST[1] != key:  # the bound and the set partition list the same graph's sets
        _LAST[:] = [graph, key, _listed(graph, *key)]
    return _LAST[2]


_LAST: list = [None, None, None]  # the last graph listed (graphs are frozen), the caps and its sets


def _listed(graph: Graph, max_sets: float, max_work: float, max_candidates: float):
    """:func:`flyable_sets` without the cache."""
    lim = graph.max_flight_time_min
    k, cap = _fastest(graph), lim * (1 + TOL) + TOL
    level = np.arange(graph.n_rows, dtype=np.int64)[:, None]
    sets: list[tuple[int, ...]] = []
    flights: list[np.ndarray] = []
    work = 0.0
    rate = 1.0  # share of the last size's candidates that a battery flies
    while len(level):
        q = level.shape[1]
        work += len(level) * q * q * 4.0 * (1 << q)
        if work > max_work or len(sets) + rate * len(level) > 2 * max_sets:
            return None  # over the cap, or twice over it if the last size's share flies: skip the Held-Karp
        f = _batched(graph, k, level)
        keep = f <= cap
        rate = float(keep.mean())
        level, f = level[keep], f[keep]
        sets.extend(map(tuple, level.tolist()))
        flights.append(f)
        if len(sets) > max_sets:
            return None
        level = _join(level, int(max_candidates))
        if level is None:
            return None
    return sets, np.concatenate(flights) if flights else np.zeros(0)


def _void(rows: np.ndarray) -> np.ndarray:
    """Each row of a 2-d int array as one opaque value (for sorting and membership)."""
    rows = np.ascontiguousarray(rows)
    return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()


def _join(level: np.ndarray, most: int) -> np.ndarray | None:
    """Apriori: the (q+1)-sets whose q-subsets are all in ``level`` (sorted rows, lexicographic order);
    None when the join of two sets sharing their first q - 1 rows gives more than ``most``."""
    n, q = level.shape
    if n < 2:
        return np.zeros((0, q + 1), dtype=np.int64)
    head = np.ones(n, dtype=bool)  # runs sharing the first q - 1 rows
    head[1:] = (level[1:, :-1] != level[:-1, :-1]).any(axis=1)
    ends = np.append(np.flatnonzero(head)[1:], n)[np.cumsum(head) - 1]
    later = ends - np.arange(n) - 1  # partners of each set within its run
    if int(later.sum()) > most:
        return None
    a = np.repeat(np.arange(n), later)
    b = a + 1 + np.arange(len(a)) - np.repeat(np.cumsum(later) - later, later)
    cand = np.concatenate([level[a], level[b, -1:]], axis=1)
    known = np.sort(_void(level))
    ok = np.ones(len(cand), dtype=bool)
    for i in range(q - 1):  # the subsets without row i (those without the last two are a and b)
        sub = _void(np.delete(cand, i, axis=1))
        pos = np.minimum(np.searchsorted(known, sub), len(known) - 1)
        ok &= known[pos] == sub
    return cand[ok]


def flyable_for(graph: Graph, prio, sets: list[tuple[int, ...]], flights: np.ndarray
                ) -> tuple[list[tuple[int, ...]], np.ndarray]:
    """The listed sets that one battery flies targets first, with the fastest UAV's flights (all without targets)."""
    if prio is None:
        return sets, flights
    f = targets_first(graph, _fastest(graph), sets, flights, prio)
    keep = f <= graph.max_flight_time_min * (1 + TOL) + TOL
    return [s for s, kept in zip(sets, keep) if kept], f[keep]


class CoverLP:
    """The LP ``W(N) = min sum f(S) x_S``: every row covered once by the flyable sets, ``sum x_S = N``."""

    def __init__(self, sets: list[tuple[int, ...]], flights: np.ndarray, R: int) -> None:
        import highspy
        from pyomo.common.tee import capture_output

        self.hs, self.R = highspy, R
        with capture_output(capture_fd=True):  # HiGHS prints its banner on stdout when made
            h = self.h = highspy.Highs()
            h.setOptionValue("output_flag", False)
        n = len(sets)
        h.addVars(n, np.zeros(n), np.full(n, highspy.kHighsInf))
        h.changeColsCost(n, np.arange(n, dtype=np.int32), flights.astype(float))
        size = np.fromiter((len(s) for s in sets), dtype=np.int64, count=n)
        col = np.repeat(np.arange(n, dtype=np.int32), size)
        row = np.fromiter((r for s in sets for r in s), dtype=np.int64, count=int(size.sum()))
        order = np.argsort(row, kind="stable")
        starts = np.searchsorted(row[order], np.arange(R)).astype(np.int32)
        ones = np.ones(R)
        h.addRows(R, ones, ones, len(order), starts, col[order], np.ones(len(order)))
        h.addRow(0.0, float(n), n, np.arange(n, dtype=np.int32), np.ones(n))  # the count of sorties
        self.n = n

    def least_flight(self, N: int | None = None) -> float:
        """W(N), or the least over every N (None); inf when no N sets cover the rows, 0 when HiGHS
        cannot tell (no claim). The optimum is lowered by 1e-7 of itself, HiGHS's feasibility tolerance."""
        lo, hi = (0.0, float(self.n)) if N is None else (float(N), float(N))
        self.h.changeRowBounds(self.R, lo, hi)
        self.h.run()
        status = self.h.getModelStatus()
        if status == self.hs.HighsModelStatus.kInfeasible:
            return math.inf
        if status != self.hs.HighsModelStatus.kOptimal:
            return 0.0
        return float(self.h.getInfo().objective_function_value) * (1 - 1e-7)

    def reduced_costs(self) -> np.ndarray:
        """Each set's reduced cost at the last optimum solved (how far it is from paying its way)."""
        sol = self.h.getSolution()
        return np.asarray(sol.col_dual, dtype=float)


def flyable_bound(graph: Graph, prio=None, max_sets: int | None = None) -> float:
    """The flyable-set bound (module docstring); 0 without battery swaps or above the listing's caps
    (``max_sets``: :func:`flyable_sets`).

    With targets (``prio``) a set holding target rows is charged its targets-first flight
    (:func:`targets_first`), and dropped where that is over the battery.
    """
    if not graph.multi_sortie or graph.n_rows == 0:
        return 0.0
    listed = flyable_sets(graph, max_sets)
    if listed is None:
        return 0.0
    sets, flights = flyable_for(graph, prio, *listed)
    flights = np.minimum(flights, graph.max_flight_time_min)  # within the tolerance above the limit: lower is safe
    R, swap = graph.n_rows, float(graph.battery_swap_min)
    if len({r for s in sets for r in s}) < R:
        return 0.0  # a row no battery flies: unflyable_row says so
    d = np.array([graph.delay(k + 1) for k in range(graph.uavs)])
    start = float(d.max()) + 1.0

    def by_swaps(need: float) -> float:  # least T with sum_k max(0, T - d_k + s) >= need (N sorties: need = W + s N)
        return least(lambda T: float(np.maximum(0.0, T - d + swap).sum()) >= need * (1 - 1e-12), 0.0, start + need)

    lim = float(graph.max_flight_time_min)

    def by_counts(N: int, need: float) -> float:  # least T at which N sorties shared among the UAVs fly need
        n = np.arange(1, N + 1, dtype=float)[None, :]

        def covers(T: float) -> bool:
            cap = np.minimum(n * lim, (T - d)[:, None] - swap * (n - 1))  # (M, N): UAV k flying n_k = 1..N
            gain = np.diff(cap, axis=1, prepend=0.0).ravel()  # nonincreasing along each UAV
            return float(np.sort(gain)[::-1][:N].sum()) >= need * (1 - 1e-12)
        return least(covers, 0.0, start + need)

    lp = CoverLP(sets, flights, R)
    floor_w = lp.least_flight()
    best = math.inf
    for N in range(math.ceil(R / max(len(s) for s in sets)), R + 1):
        if by_swaps(floor_w + swap * N) >= best:
            break  # (b) with the least flight of any N grows with N: no larger N does better
        w = lp.least_flight(N)
        if math.isfinite(w):
            best = min(best, by_counts(N, w))
    return best if math.isfinite(best) else 0.0
