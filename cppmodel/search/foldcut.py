"""The optimal min-max cut of a row order over *every* UAV order, blocks flown serpentine or folded.

:mod:`cppmodel.search.blocks` cuts a row order for one UAV order at a time, each block
a serpentine, and finds the UAV order by a descent over exchanges of two UAVs; when the
rows are long and few per UAV, which delay flies which block decides the makespan, and
that descent stops in the first local optimum (on ``holes-100r-10u`` the best of all
113,400 delay orders cuts 0.7 min below it). Here both limits go:

* every block ``[i, j)`` of positions is priced as the best serpentine or folded
  serpentine (:class:`cppmodel.search.window.Line`'s patterns: fold within ``fold`` rows
  of an end), vectorised: an (L+1) x (L+1) table per speed class, O(L^2 fold);
* the UAV order is not searched but optimised exactly: UAVs with the same (speed,
  delay) are interchangeable, so a dynamic programme over how many UAVs of each such
  kind are used so far (a count vector) and the cut point reached,

      f(S, j) = min( f(S - c, j),  min_i max(f(S - c, i), d_c + C_c[i, j]) )   over kinds c in S,

  gives the least makespan over all cuts and all UAV orders at once, in
  O(prod(n_c + 1) K L^2) for K kinds of n_c UAVs each.

Only without targets-first heads; the caller bounds the work (:func:`fold_cut`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.arcs import Arcs
from cppmodel.search.blocks import BlockSplit, _makespan
from cppmodel.search.window import Line


def block_flights(graph: Graph, k: int, rows: Sequence[int], fold: int) -> np.ndarray:
    """C[i, j]: least closed flight of UAV k (0-based) over positions i..j-1 of ``rows``.

    Each block flown as a serpentine (either orientation, either way) or folded at m with
    ``i < m < j`` and m within ``fold`` of an end, as :meth:`cppmodel.search.window.Line.block`
    prices it; ``inf`` where ``j <= i``.
    """
    rows = np.asarray(rows, dtype=np.int64)
    L = len(rows)
    C = np.full((L + 1, L + 1), np.inf)
    if not L:
        return C
    t = lambda a, b: graph.arc_time(k, a, b)  # noqa: E731
    zero, p = np.zeros(L, dtype=np.int64), np.arange(L)
    E, X, lead, home, up, dn, tu, td = ([] for _ in range(8))
    for g in (0, 1):
        c = 2 * rows + ((p + g) & 1)
        e, x = c + 1, (c ^ 1) + 1
        fly = t(e, x)
        u, d = np.zeros(L), np.zeros(L)
        u[:-1], d[:-1] = t(x[:-1], e[1:]), t(x[1:], e[:-1])
        E.append(e), X.append(x), lead.append(t(zero, e)), home.append(t(x, zero)), tu.append(u), td.append(d)
        up.append(np.concatenate([[0.0], np.cumsum(fly + u)]))
        dn.append(np.concatenate([[0.0], np.cumsum(fly + d)]))
    I, J = np.triu_indices(L + 1, 1)
    rise = lambda g, i, j: up[g][j] - up[g][i] - tu[g][j - 1]  # noqa: E731
    fall = lambda g, i, j: dn[g][j] - dn[g][i] - td[g][j - 1]  # noqa: E731
    best = np.full(len(I), np.inf)
    for g in (0, 1):
        best = np.minimum(best, lead[g][I] + rise(g, I, J) + home[g][J - 1])
        best = np.minimum(best, lead[g][J - 1] + fall(g, I, J) + home[g][I])
    for off in range(1, fold + 1):
        for m_all in (I + off, J - off):
            ok = (m_all > I) & (m_all < J)
            i, j, m = I[ok], J[ok], m_all[ok]
            if not len(i):
                continue
            sub = np.full(len(i), np.inf)
            for g in (0, 1):
                a0, b0 = lead[g][m] + rise(g, m, j), lead[g][i] + rise(g, i, m)
                for h in (0, 1):  # A: m..j-1 rising, then m-1..i falling; B: i..m-1, then j-1..m
                    a = a0 + t(X[g][j - 1], E[h][m - 1]) + fall(h, i, m) + home[h][i]
                    b = b0 + t(X[g][m - 1], E[h][j - 1]) + fall(h, m, j) + home[h][m]
                    sub = np.minimum(sub, np.minimum(a, b))
            best[ok] = np.minimum(best[ok], sub)
    C[I, J] = best
    return C


def kinds(graph: Graph) -> list[list[int]]:
    """UAVs grouped by (airspeed, delay), interchangeable in a cut; in order of their first UAV."""
    groups: dict[tuple[float, float], list[int]] = {}
    for k in range(graph.uavs):
        groups.setdefault((float(graph.airspeed[k]), graph.delay(k + 1)), []).append(k)
    return list(groups.values())


def states(graph: Graph) -> int:
    """Count vectors of :func:`fold_cut`'s programme: prod(n_c + 1) over the kinds of UAV."""
    return int(np.prod([len(g) + 1 for g in kinds(graph)]))


def fold_cut(graph: Graph, rows: Sequence[int], fold: int) -> tuple[BlockSplit, list[int]]:
    """The least-makespan cut of ``rows`` over all UAV orders (see the module docstring).

    Parameters
    ----------
    graph : Graph
        The turning-point graph (fleet, delays, optional flight limit); no heads.
    rows : sequence of int
        The rows in their order across the area.
    fold : int
        Folds tried within this many rows of either end of a block (0: serpentines only).

    Returns
    -------
    (BlockSplit, list of int)
        The cut (``inf`` makespan when none keeps the flight limit) and the UAVs in
        the order of their blocks along the area, unused UAVs last.
    """
    L, lim, groups = len(rows), graph.max_flight_time_min, kinds(graph)
    flights: dict[float, np.ndarray] = {}
    cost = []  # per kind: d_c + C_c, inf above the flight limit
    for g in groups:
        k = g[0]
        v = float(graph.airspeed[k])
        if v not in flights:
            flights[v] = block_flights(graph, k, rows, fold)
        C = flights[v]
        cost.append(graph.delay(k + 1) + (np.where(C <= lim + 1e-9, C, np.inf) if lim is not None else C))
    radix = [len(g) + 1 for g in groups]
    step = np.cumprod([1] + radix[:-1])
    f = np.full((int(np.prod(radix)), L + 1), np.inf)
    f[0, 0] = 0.0
    for s in range(1, len(f)):
        for c in range(len(groups)):
            if (s // step[c]) % radix[c]:
                f[s] = np.minimum(f[s], _extend(f[s - step[c]], cost[c]))
    return _trace(graph, rows, fold, groups, cost, f, step, radix)


def _extend(prev: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """min(prev[j], min_i max(prev[i], cost[i, j])) for every cut point j."""
    return np.minimum(prev, np.maximum(prev[:, None], cost).min(axis=0))


def _trace(graph: Graph, rows, fold: int, groups, cost, f, step, radix) -> tuple[BlockSplit, list[int]]:
    """The blocks and UAV order behind the programme's table ``f`` (from the full count vector back)."""
    L, M = len(rows), graph.uavs
    s, j = len(f) - 1, L
    z = f[s, L]
    if not np.isfinite(z):
        return BlockSplit(np.inf, ()), list(range(M))
    A = Arcs(graph)
    lines: dict[int, Line] = {}
    routes: list[tuple[int, ...]] = [()] * M
    order: list[int] = []
    left = [list(g) for g in groups]
    while s:
        c = next(c for c in range(len(groups)) if (s // step[c]) % radix[c]
                 and _extend(f[s - step[c]], cost[c])[j] <= f[s, j])
        prev = f[s - step[c]]
        s -= step[c]
        k = left[c].pop(0)
        if prev[j] <= f[s + step[c], j]:  # this UAV stays unused
            continue
        i = int(np.argmin(np.maximum(prev, cost[c][:, j])))
        line = lines.setdefault(A.cls[k], Line(A.of(k), A.row[A.cls[k]], list(rows)))
        routes[k] = tuple(line.codes(i, j, line.block(i, j, fold)[1]))
        order.append(k)
        j = i
    used = order[::-1]
    order = used + [k for k in range(M) if k not in used]
    return BlockSplit(_makespan(graph, routes), tuple(routes)), order

