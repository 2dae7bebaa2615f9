"""Scalar arc times on demand and row neighbour lists, for local search at any size.

A local search evaluates millions of single arcs; a numpy call per arc costs more than
the arithmetic. :class:`Arcs` keeps the node coordinates as Python floats and one
closure per speed class (UAVs with equal airspeeds have equal times), so an arc costs
one ``math.hypot`` and, under wind, the crab-angle ground speed of
:func:`cppmodel.graph.ground_speed` (remembered for up to 500,000 arcs, as it costs
more than the lookup). Memory is O(N + M) plus that bounded memo.

:func:`row_neighbours` lists, for every row, the ``k`` rows whose ends lie nearest to
its ends (a uniform grid over the turning points, O(R k) expected time and memory;
up to 1,000 rows, chunks of all pairs, which numpy does faster): the candidate
partners of every move, so no R x R table is ever built.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from cppmodel.graph import Graph

ArcTime = Callable[[int, int], float]


def _arc_function(xs: list[float], ys: list[float], airspeed: float, wind: tuple[float, float]) -> ArcTime:
    """Flight minutes ``t(i, j)`` between nodes i and j at ``airspeed`` in ``wind``."""
    wx, wy = float(wind[0]), float(wind[1])
    if wx == 0.0 and wy == 0.0:
        inv = 1.0 / airspeed

        def plain(i: int, j: int) -> float:
            return math.hypot(xs[j] - xs[i], ys[j] - ys[i]) * inv

        return plain
    c2 = airspeed * airspeed - wx * wx - wy * wy
    n = len(xs)
    memo: dict[int, float] = {}  # wind makes an arc dearer than a lookup; bounded
    get = memo.get

    def windy(i: int, j: int) -> float:
        key = i * n + j
        v = get(key)
        if v is not None:
            return v
        dx, dy = xs[j] - xs[i], ys[j] - ys[i]
        d = math.hypot(dx, dy)
        if d == 0.0:
            return 0.0
        along = (wx * dx + wy * dy) / d
        if len(memo) > 500_000:
            memo.clear()
        v = memo[key] = d / (along + math.sqrt(c2 + along * along))
        return v

    return windy


class Arcs:
    """Arc times of every UAV, computed on demand from coordinates.

    Attributes
    ----------
    cls : list of int
        The speed class of each UAV (0-based); UAVs of one class have equal times.
    t : list of callables
        ``t[c](i, j)``: flight minutes of class ``c`` from node ``i`` to node ``j``.
    row : list of list of float
        ``row[c][o]``: flight of class ``c`` along oriented row ``o``, entry to exit.
    symmetric : bool
        Whether every arc takes as long both ways (no wind).
    delay : list of float
        Eq 3's launch delay of each UAV if used (0-based index).
    limit : float or None
        The flight-time limit per UAV.
    """

    def __init__(self, graph: Graph) -> None:
        xs, ys = graph.points[:, 0].tolist(), graph.points[:, 1].tolist()
        speeds = graph.airspeed.tolist()
        first: dict[float, int] = {}
        self.cls = [first.setdefault(v, len(first)) for v in speeds]
        self.t = [_arc_function(xs, ys, v, graph.wind) for v in first]
        codes = np.arange(2 * graph.n_rows)
        # row[c][o]: flight of oriented row o by class c (entry to exit)
        self.row = [graph.arc_time(self.cls.index(c), codes + 1, (codes ^ 1) + 1).tolist() for c in range(len(first))]
        self.symmetric = not graph.has_wind
        self.delay = [graph.delay(k + 1) for k in range(graph.uavs)]
        self.limit = graph.max_flight_time_min
        self.uavs, self.n_rows = graph.uavs, graph.n_rows

    def of(self, k: int) -> ArcTime:
        """The arc-time function of UAV ``k`` (0-based)."""
        return self.t[self.cls[k]]

    def flight(self, k: int, codes, start: int = 0) -> float:
        """Closed flight of UAV ``k`` from node ``start`` over oriented-row ``codes``, back to the launch."""
        t, node, total = self.of(k), start, 0.0
        for o in codes:
            e, x = o + 1, (o ^ 1) + 1
            total += t(node, e) + t(e, x)
            node = x
        return total + (t(node, 0) if node != 0 else 0.0)


def row_neighbours(graph: Graph, k: int = 8) -> list[list[int]]:
    """For every row, up to ``k`` other rows ordered by the least distance between their ends.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    k : int
        Neighbours per row.

    Returns
    -------
    list of list of int
        ``nb[r]``: row indices, nearest first (ties by index), never ``r`` itself.
    """
    R = graph.n_rows
    k = min(k, R - 1)
    if k <= 0:
        return [[] for _ in range(R)]
    ends = graph.points[1:].reshape(R, 2, 2)
    return _brute(ends, k) if R <= 1000 else _grid(ends, k)


def _grid(ends: np.ndarray, k: int) -> list[list[int]]:
    """The same lists from a grid of cells of about one row end each (O(R k) for spread ends)."""
    R = len(ends)
    lo, hi = ends.reshape(-1, 2).min(axis=0), ends.reshape(-1, 2).max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    cell = max(float(np.sqrt(span[0] * span[1] / max(R, 1))), float(span.max()) / max(2 * R, 1), 1e-9)
    grid: dict[tuple[int, int], list[int]] = {}
    cx = np.floor((ends[..., 0] - lo[0]) / cell).astype(int)
    cy = np.floor((ends[..., 1] - lo[1]) / cell).astype(int)
    for r in range(R):
        for e in (0, 1):
            grid.setdefault((int(cx[r, e]), int(cy[r, e])), []).append(r)
    gmax = int(max(cx.max(), cy.max())) + 1
    return [_nearest(r, ends, grid, cx[r], cy[r], cell, k, gmax) for r in range(R)]


def _brute(ends: np.ndarray, k: int, chunk: int = 128) -> list[list[int]]:
    """The same lists by chunks of all pairs (O(R^2 log R) time, O(chunk R) memory): faster for small R."""
    R = len(ends)
    out: list[list[int]] = []
    for lo in range(0, R, chunk):
        blk = ends[lo:lo + chunk]
        d = np.full((len(blk), R), np.inf)
        for a in (0, 1):
            for b in (0, 1):
                dx = blk[:, a, 0][:, None] - ends[None, :, b, 0]
                dy = blk[:, a, 1][:, None] - ends[None, :, b, 1]
                np.minimum(d, np.hypot(dx, dy), out=d)
        d[np.arange(len(blk)), lo + np.arange(len(blk))] = np.inf
        out += np.argsort(d, axis=1, kind="stable")[:, :k].tolist()  # ties by index; k <= R - 1: never r itself
    return out


def _nearest(r: int, ends: np.ndarray, grid: dict, cx, cy, cell: float, k: int, gmax: int) -> list[int]:
    """The ``k`` rows nearest to row ``r`` (end to end), by growing rings of grid cells around each of
    its two ends (not around the box of both: a long row's box spans the area, and its cells were
    visited for every row, 19 s at 3,970 rows)."""
    found: set[int] = set()
    ring = 0
    while True:
        for ex, ey in ((int(cx[0]), int(cy[0])), (int(cx[1]), int(cy[1]))):
            if ring == 0:
                found.update(grid.get((ex, ey), ()))
                continue
            for gx in range(ex - ring, ex + ring + 1):  # the ring's top and bottom rows of cells
                found.update(grid.get((gx, ey - ring), ()))
                found.update(grid.get((gx, ey + ring), ()))
            for gy in range(ey - ring + 1, ey + ring):  # and its sides
                found.update(grid.get((ex - ring, gy), ()))
                found.update(grid.get((ex + ring, gy), ()))
        found.discard(r)
        # every row within ring * cell of an end of r has been seen
        if len(found) >= k and ring > 0 or ring > gmax:
            cand = np.fromiter(found, dtype=int, count=len(found))
            d = np.linalg.norm(ends[cand][:, :, None, :] - ends[r][None, None, :, :], axis=-1).min(axis=(1, 2))
            order = np.lexsort((cand, d))
            best = cand[order[:k]]
            if ring > gmax or d[order[k - 1]] <= ring * cell:
                return best.tolist()
        ring += 1
