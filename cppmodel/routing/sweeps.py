"""Every region's eqs 10-11 time at once: the decomposition's cost table for large areas.

``cppmodel.methods.priority.region_parts`` prices one region (a block of adjacent rows)
for one UAV with Python loops; pricing all O(R^2) blocks that way is what made the
decomposition slow. This module computes the same numbers for every block
``[p, p + j + 1)`` of one UAV, in the same floating-point order, vectorised:

- a block without targets is swept boustrophedon from either end (each row entered at
  the end nearest the UAV, the parity rule), the better of the two: for all start rows
  at once, one row further per step (O(R) steps of O(R) work);
- a block holding target rows flies them first (the chain), then sweeps G_q and G_v+1
  outward from the last search row, in the cheaper of the two join orders (eqs 10-11).
  Its targets are a run of the target rows sorted across the area, so blocks come in
  rectangles of start and end rows sharing one chain; within one, G_q depends only on
  the start and G_v+1 only on the end, and each sweep is one chain of rows whose cost
  is tabulated once per starting orientation.

Times come from :meth:`Graph.arc_time` on demand (no dense N x N matrix). The table is
``cost[p, j]``: flight minutes (no launch delay) of the block of ``j + 1`` rows from row
``p``; infinity where the block runs past the last row or holds more targets than a UAV
may own. Memory: R^2 floats per speed class (8 MB at 1,000 rows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cppmodel.graph import Graph
from cppmodel.plans.targets import PriorityRows

INF = np.inf


class LazyTimes:
    """``t[i, j]`` of one UAV from coordinates, for code written against a dense matrix."""

    def __init__(self, graph: Graph, k: int) -> None:
        self.graph, self.k = graph, k

    def __getitem__(self, ij) -> float:
        i, j = ij
        return float(self.graph.arc_time(self.k, i, j))


def _enter(graph: Graph, k: int, node, row):
    """Enter ``row`` from ``node`` at its nearer end (the parity rule): (reversed, transit), elementwise."""
    a, b = 2 * np.asarray(row) + 1, 2 * np.asarray(row) + 2
    ta, tb = graph.arc_time(k, node, a), graph.arc_time(k, node, b)
    rev = tb < ta
    return rev, np.where(rev, tb, ta)


@dataclass
class _Steps:
    """A list of rows flown in order: everything a parity-rule sweep over it needs, per orientation.

    For position i and orientation o (1 = reversed): ``rt[i, o]`` the row's time,
    ``exit[i, o]`` its exit node, ``ret[i, o]`` exit -> launch; for i >= 1, ``nxt[i, o]``
    the orientation of row i after row i-1 was flown as o, and ``trans[i, o]`` that transit.
    ``o0[i]``, ``tr0[i]``: row i entered from the launch point.
    """

    rt: np.ndarray
    exit: np.ndarray
    ret: np.ndarray
    nxt: np.ndarray
    trans: np.ndarray
    o0: np.ndarray
    tr0: np.ndarray


def _steps(graph: Graph, k: int, rows) -> _Steps:
    """The :class:`_Steps` of UAV k over ``rows`` in that order (O(n) arc times, vectorised)."""
    rows = np.asarray(rows, dtype=np.int64)
    n = len(rows)
    a, b = 2 * rows + 1, 2 * rows + 2
    ent, ext = np.stack([a, b], axis=1), np.stack([b, a], axis=1)
    nxt, trans = np.zeros((n, 2), dtype=np.int64), np.zeros((n, 2))
    if n > 1:
        rev, tr = _enter(graph, k, ext[:-1], rows[1:, None])
        nxt[1:], trans[1:] = rev, tr
    o0, tr0 = _enter(graph, k, 0, rows)
    return _Steps(graph.arc_time(k, ent, ext), ext, graph.arc_time(k, ext, 0), nxt, trans,
                  o0.astype(np.int64), tr0)


def _sweeps(st: _Steps) -> np.ndarray:
    """``out[q, j]``: launch -> list positions q..q+j (parity rule) -> launch, for every q and j."""
    n = len(st.o0)
    out = np.full((n, n), INF)
    o, internal, first = np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n)
    for j in range(n):
        q = np.arange(n - j)
        pos = q + j
        if j == 0:
            o[q], first[q] = st.o0, st.tr0
            internal[q] = 0.0 + st.rt[pos, o[q]]
        else:
            prev = o[q]
            o[q] = st.nxt[pos, prev]
            internal[q] = (internal[q] + st.trans[pos, prev]) + st.rt[pos, o[q]]
        out[q, j] = (internal[q] + first[q]) + st.ret[pos, o[q]]
    return out


def plain_blocks(graph: Graph, k: int) -> np.ndarray:
    """``cost[p, j]`` of every block flown without targets: the better boustrophedon of its two ends."""
    R = graph.n_rows
    rows = np.arange(R)
    up = _sweeps(_steps(graph, k, rows))
    down = _sweeps(_steps(graph, k, rows[::-1]))   # down[q, j]: rows R-1-q, R-2-q, ..., R-1-q-j
    p, j = rows[:, None], rows[None, :]
    q = R - 1 - (p + j)
    return np.minimum(up, np.where(q >= 0, down[np.maximum(q, 0), j], INF))


@dataclass
class _Chain:
    """A sweep over fixed rows in order: after i rows, ``internal[i]`` and ``exit[i]``; ``first`` the transit in."""

    internal: np.ndarray
    exit: np.ndarray
    first: float


def _chain(graph: Graph, k: int, st: _Steps, rows: list[int], start: int | None, forced: int = 0) -> _Chain:
    """The parity-rule sweep over ``rows`` from node ``start`` (None: first row entered as ``forced``)."""
    n = len(rows)
    internal, exits = [0.0] * (n + 1), [-1 if start is None else start] * (n + 1)
    first, o = 0.0, forced
    if n and start is not None:
        rev, tr = _enter(graph, k, start, rows[0])
        first, o = float(tr), int(rev)
    rt, ext, nxt, trans = st.rt.tolist(), st.exit.tolist(), st.nxt.tolist(), st.trans.tolist()
    acc = 0.0
    for i in range(n):
        if i == 0:
            acc = acc + rt[0][o]
        else:
            prev, o = o, nxt[i][o]
            acc = (acc + trans[i][prev]) + rt[i][o]
        internal[i + 1], exits[i + 1] = acc, ext[i][o]
    return _Chain(np.asarray(internal), np.asarray(exits, dtype=np.int64), first)


def _then(graph: Graph, k: int, rows: list[int], n1: np.ndarray, free: tuple[_Chain, _Chain],
          cnt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A way's second sweep over the first ``cnt`` of ``rows`` from nodes ``n1``: grids (n1 x cnt).

    Returns (internal time, transit into its first row, final node); the first row is
    entered at its end nearer to ``n1``, which picks one of the two ``free`` chains.
    """
    shape = (len(n1), len(cnt))
    if not rows:
        return np.zeros(shape), np.zeros(shape), np.broadcast_to(n1[:, None], shape)
    rev, tr = _enter(graph, k, n1, np.full(len(n1), rows[0]))
    o = rev[:, None]
    internal = np.where(o, free[1].internal[cnt][None, :], free[0].internal[cnt][None, :])
    exits = np.where(o, free[1].exit[cnt][None, :], free[0].exit[cnt][None, :])
    has = (cnt > 0)[None, :]
    return (np.where(has, internal, 0.0), np.where(has, tr[:, None], 0.0),
            np.where(has, exits, n1[:, None]))


def _run_costs(graph: Graph, k: int, prio: PriorityRows, own: list[int], D: list[int], A: list[int]) -> np.ndarray:
    """``total[i, j]``: eqs 10-11 for the chain of ``own``, G_q = D[:i], G_v+1 = A[:j], the cheaper way."""
    chain, node = 0.0, 0
    for i in own:
        a, b = graph.row_nodes(prio.rows[i])
        if prio.reversed[i]:
            a, b = b, a
        chain += float(graph.arc_time(k, node, a)) + float(graph.arc_time(k, a, b))
        node = b
    I, J = np.arange(len(D) + 1), np.arange(len(A) + 1)
    sd, sa = _steps(graph, k, D), _steps(graph, k, A)
    dfix, afix = _chain(graph, k, sd, D, node), _chain(graph, k, sa, A, node)
    dfree = (_chain(graph, k, sd, D, None, 0), _chain(graph, k, sd, D, None, 1))
    afree = (_chain(graph, k, sa, A, None, 0), _chain(graph, k, sa, A, None, 1))
    # way 1: G_q first, then G_v+1
    t2, l2, n2 = _then(graph, k, A, dfix.exit[I], afree, J)
    l1 = np.where(I > 0, dfix.first, 0.0)[:, None]
    way1 = ((chain + dfix.internal[I][:, None]) + t2) + ((l1 + l2) + graph.arc_time(k, n2, 0))
    # way 2: G_v+1 first, then G_q (grids come out as j x i)
    t2, l2, n2 = _then(graph, k, D, afix.exit[J], dfree, I)
    l1 = np.where(J > 0, afix.first, 0.0)[:, None]
    way2 = ((chain + t2) + afix.internal[J][:, None]) + ((l1 + l2) + graph.arc_time(k, n2, 0))
    return np.minimum(way1, way2.T)


def block_table(graph: Graph, k: int, prio: PriorityRows | None) -> np.ndarray:
    """``cost[p, j]``: UAV k's (0-based) eqs 10-11 flight over rows p..p+j (inf: not a region)."""
    R = graph.n_rows
    cost = plain_blocks(graph, k)
    if prio is None or not prio.rows:
        return cost
    order = sorted(range(len(prio.rows)), key=lambda i: prio.rows[i])      # target rows across the area
    Q = [prio.rows[i] for i in order]
    marks = np.zeros(R + 1, dtype=np.int64)
    marks[np.asarray(Q) + 1] = 1
    before = np.cumsum(marks)                                            # target rows before row p
    p, j = np.arange(R)[:, None], np.arange(R)[None, :]
    cost[before[np.minimum(p + j + 1, R)] - before[p] > 0] = INF
    for a in range(len(Q)):
        for b in range(a, len(Q)):
            own = sorted(order[a:b + 1])                                 # priority order
            if prio.max_per_uav is not None and sum(prio.counts[i] for i in own) > prio.max_per_uav:
                continue
            lo = Q[a - 1] + 1 if a else 0
            hi = Q[b + 1] if b + 1 < len(Q) else R
            last, taken = prio.rows[own[-1]], set(Q[a:b + 1])
            D = [r for r in range(last - 1, lo - 1, -1) if r not in taken]
            A = [r for r in range(last + 1, hi) if r not in taken]
            total = _run_costs(graph, k, prio, own, D, A)
            ps, es = np.arange(lo, Q[a] + 1), np.arange(Q[b] + 1, hi + 1)
            nD = (np.asarray(D, dtype=np.int64)[None, :] >= ps[:, None]).sum(axis=1)
            nA = (np.asarray(A, dtype=np.int64)[None, :] < es[:, None]).sum(axis=1)
            cost[ps[:, None], es[None, :] - ps[:, None] - 1] = total[nD[:, None], nA[None, :]]
    return cost
