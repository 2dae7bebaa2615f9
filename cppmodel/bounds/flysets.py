"""Every row set one battery can fly, with its least closed flight: the listing that the flyable-set
bound (:mod:`cppmodel.bounds.flyable`) and the set partition (:mod:`cppmodel.sortiesets`) share.

The fastest airspeed is fastest on every arc (in a uniform wind its disc of ground moves
contains the slower ones'), so its least closed flight ``f(S)`` over a row set S (Held-Karp
over its rows, both directions, launch point to launch point) is below every UAV's. By the
triangle inequality a row taken out of a closed flight never lengthens it, so ``f`` grows
with S and a set is flyable only if all its subsets are: the sets are built size by size
from the flyable ones (the Apriori join). Held-Karp grows with them: the open flights of the
sets of one size are kept, and each candidate of the next size is priced from its subsets,
batched in numpy. With targets first, a set holding target rows is charged the flight that
flies them first (:func:`targets_first`).

The listing is capped (``MAX_SETS`` sets, ``MAX_WORK`` Held-Karp operations, both scaled by
``[limits] flyable_sets``, and ``TARGETS_WORK`` for the targets-first flights): with a battery
that flies many rows the sets explode, and :func:`flyable_sets` returns None. So it does when
a ``deadline`` (the run's time limit) passes first; :func:`stopped_by_time` then says so.
"""

from __future__ import annotations

import time

import numpy as np

from cppmodel.graph import Graph

MAX_SETS = 60_000  # the default of [limits] flyable_sets; the two caps below grow with it
MAX_CANDIDATES = 120_000  # sets of one size to try (the join's output, before Held-Karp)
MAX_WORK = 4e7  # Held-Karp element operations (4 q^2 per candidate of size q) over all sizes: about 1.5 s
TARGETS_WORK = 4e8  # Held-Karp element operations of the targets-first flights (from scratch: 4 q^2 2^q a set)
TOL = 1e-9
_BATCH_ELEMENTS = 4_000_000  # dp entries per batch (32 MB)
_TABLE_NODES = 2_001  # a table of arc times up to 1,000 rows (32 MB)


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


def flyable_sets(graph: Graph, prio=None, max_sets: int | None = None, deadline: float | None = None
                 ) -> tuple[list[tuple[int, ...]], np.ndarray] | None:
    """Every row set one battery can fly (fastest UAV), with its least closed flight; None above the
    caps (``max_sets`` sets, default ``MAX_SETS``; ``MAX_WORK`` Held-Karp element operations and
    ``MAX_CANDIDATES`` sets of one size to try, both scaled by ``max_sets / MAX_SETS``), or when
    ``deadline`` (a ``time.perf_counter()`` reading) passes before the listing ends.

    The graph's last listing is remembered: the bound and the set partition of one run share
    it. A listing the deadline stopped (:func:`stopped_by_time`) serves only the calls whose
    deadline is no later; the targets-first flights are not begun past the deadline.

    With targets (``prio``) a set holding target rows carries its targets-first flight
    (:func:`targets_first`), and the sets that one battery then no longer flies are left out.

    Returns
    -------
    (sets, flights) or None
        Sorted row tuples and their flights in minutes.
    """
    if graph.max_flight_time_min is None:
        return None
    scale = 1.0 if max_sets is None else max_sets / MAX_SETS
    key = (MAX_SETS * scale, MAX_WORK * scale, MAX_CANDIDATES * scale)
    stopped = _LAST[4]  # a listing stopped at that deadline serves calls with no more time only
    if _LAST[0] is not graph or _LAST[1] != key or (stopped is not None and (deadline is None or deadline > stopped)):
        try:  # the bound and the set partition list the same graph's sets
            _LAST[:] = [graph, key, _listed(graph, *key, deadline), {}, None]
        except _Stopped:
            _LAST[:] = [graph, key, None, {}, deadline]
    listed, by_targets = _LAST[2], _LAST[3]
    if listed is None or prio is None:
        return listed
    if prio not in by_targets:
        sets, flights = listed
        rows = set(prio.rows)
        others = np.array([len(s) - len(rows.intersection(s)) for s in sets if not rows.isdisjoint(s)], dtype=float)
        if float((others ** 2 * 4.0 * 2.0 ** others).sum()) > TARGETS_WORK * scale:
            by_targets[prio] = None  # Held-Karp from scratch over each target set's other rows: over its cap
        elif deadline is not None and time.perf_counter() > deadline:
            _LAST[4] = deadline  # stopped before the targets-first flights (a call with more time lists again)
            return None
        else:
            f = targets_first(graph, _fastest(graph), sets, flights, prio)
            keep = f <= graph.max_flight_time_min * (1 + TOL) + TOL
            by_targets[prio] = ([s for s, kept in zip(sets, keep) if kept], f[keep])
    return by_targets[prio]


_LAST: list = [None, None, None, {}, None]  # the last graph listed (graphs are frozen), the caps, its sets,
# those sets with each set of targets first, and the deadline that stopped the listing (None: it ended)


def stopped_by_time(graph: Graph) -> bool:
    """Whether the last listing of ``graph`` was stopped by its deadline (not by the caps)."""
    return _LAST[0] is graph and _LAST[4] is not None


class _Stopped(Exception):
    """The listing's deadline passed."""


def _listed(graph: Graph, max_sets: float, max_work: float, max_candidates: float, deadline: float | None = None):
    """:func:`flyable_sets` without the cache; raises :class:`_Stopped` past ``deadline``.

    Held-Karp grows with the listing: the open flights ``dp(S, j, f)`` of every listed set are
    kept for one size, and a candidate S of the next is priced from its subsets S - j, all of
    them listed (the join's test), in O(q^2) per set instead of O(q^2 2^q) from scratch.
    """
    lim = graph.max_flight_time_min
    t, cap = _timer(graph, _fastest(graph)), lim * (1 + TOL) + TOL
    level = np.arange(graph.n_rows, dtype=np.int64)[:, None]
    sets: list[tuple[int, ...]] = []
    flights: list[np.ndarray] = []
    work = 0.0
    rate = 1.0  # share of the last size's candidates that a battery flies
    dp = index = None  # the last size's open flights, and its sets sorted (as _void) with their places
    while len(level):
        q = level.shape[1]
        work += len(level) * 4.0 * q * q
        if work > max_work or len(sets) + rate * len(level) > 2 * max_sets:
            return None  # over the cap, or twice over it if the last size's share flies: skip the pricing
        f, dp = _grown(t, level, dp, index, deadline)
        keep = f <= cap
        rate = float(keep.mean())
        level, f, dp = level[keep], f[keep], dp[keep]
        sets.extend(map(tuple, level.tolist()))
        flights.append(f)
        if len(sets) > max_sets:
            return None
        voids = _void(level)
        order = np.argsort(voids)
        index = voids[order], order
        level = _join(level, int(max_candidates), index[0])
        if level is None:
            return None
    return sets, np.concatenate(flights) if flights else np.zeros(0)


def _grown(t, level: np.ndarray, dp: np.ndarray | None, index: tuple | None, deadline: float | None = None):
    """Closed flights of the sets of ``level`` (n, q) and their open flights (n, 2q): column 2 j + f
    ends by flying the set's j-th row in direction f. ``t``: the UAV's arc times (:func:`_timer`).
    ``dp`` and ``index`` on entry: the previous size's open flights, and its sets sorted (as
    :func:`_void`) with their places, which hold every S - j (None for single rows). Raises
    :class:`_Stopped` when ``deadline`` has passed before a batch."""
    if deadline is not None and time.perf_counter() > deadline:
        raise _Stopped
    n, q = level.shape
    per = max(1, _BATCH_ELEMENTS // (4 * q * q))
    if n > per:
        parts = [_grown(t, level[i:i + per], dp, index, deadline) for i in range(0, n, per)]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    entry = 2 * level[:, :, None] + 1 + np.array([0, 1])  # (n, q, 2) node entering each row, each way
    exit_ = 2 * level[:, :, None] + 2 - np.array([0, 1])
    fly = t(entry, exit_)
    if dp is None:
        new = t(np.zeros_like(entry), entry) + fly
    else:
        new = np.empty((n, q, 2))
        known, places = index
        for j in range(q):
            rest = np.delete(np.arange(q), j)
            at = places[np.searchsorted(known, _void(level[:, rest]))]  # S - j is listed
            hop = t(exit_[:, rest].reshape(n, 2 * (q - 1), 1), entry[:, j][:, None, :])  # (n, i e, f)
            new[:, j] = (dp[at][:, :, None] + hop).min(axis=1) + fly[:, j]
    home = t(exit_, np.zeros_like(exit_))
    return (new + home).min(axis=(1, 2)), new.reshape(n, 2 * q)


def _timer(graph: Graph, k: int):
    """UAV k's arc times ``t(i, j)``, looked up in a table of every arc up to ``_TABLE_NODES`` nodes
    (the same values as :meth:`Graph.arc_time`, which computes them on demand above that)."""
    if graph.n_nodes > _TABLE_NODES:
        return lambda i, j: graph.arc_time(k, i, j)
    nodes = np.arange(graph.n_nodes)
    table = graph.arc_time(k, nodes[:, None], nodes[None, :])
    return lambda i, j: table[i, j]


def _void(rows: np.ndarray) -> np.ndarray:
    """Each row of a 2-d int array as one opaque value (for sorting and membership)."""
    rows = np.ascontiguousarray(rows)
    return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()


def _join(level: np.ndarray, most: int, known: np.ndarray) -> np.ndarray | None:
    """Apriori: the (q+1)-sets whose q-subsets are all in ``level`` (sorted rows, lexicographic order;
    ``known``: its sets as :func:`_void`, sorted); None when the join of two sets sharing their
    first q - 1 rows gives more than ``most``."""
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
    ok = np.ones(len(cand), dtype=bool)
    for i in range(q - 1):  # the subsets without row i (those without the last two are a and b)
        sub = _void(np.delete(cand, i, axis=1))
        pos = np.minimum(np.searchsorted(known, sub), len(known) - 1)
        ok &= known[pos] == sub
    return cand[ok]
