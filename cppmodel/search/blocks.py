"""The optimal min-max cut of a row order into blocks, each flown in its best pattern.

A generalisation of :mod:`cppmodel.routing.linear`. The rows are laid out in one order
(positions 0..L-1, e.g. across the area); UAVs take consecutive blocks of positions in a
given UAV order ``perm`` (block q to UAV ``perm[q]``, a UAV may take an empty block and
stay unused), and each block is flown in the best of a set of *patterns*. A pattern
fixes each position's orientation and whether a block is flown forwards (positions
i, i+1, ..., j-1) or backwards (j-1, ..., i). The boustrophedon patterns -- alternate
orientations starting either way, flown either way -- let every block start at its own
best corner, which a single giant cannot.

For a forward pattern the cost of UAV k flying block ``[i, j)`` separates as in
:mod:`cppmodel.routing.linear`, ``c = a(i) + b(j)`` with

    a(i) = d_k + H_k(entry_i) - P(i),     b(j) = P(j) - tr(j-1) + t(exit_{j-1} -> launch),

``P`` the cumulative flight along the pattern and ``H_k(n)`` UAV k's flight to node n
(through its targets-first head, if any). A backward pattern swaps the roles:
``c = a'(j) + b'(i)``. So for a makespan Z, which cut points UAV k can reach is a masked
prefix minimum per pattern: O(P M L) per bisection step, O(P M L) memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cppmodel.graph import Graph

INF = np.inf


@dataclass(frozen=True)
class Pattern:
    """Orientation flags per position (True: flown end -> start) and the flying direction."""

    reversed: np.ndarray
    backward: bool = False


@dataclass(frozen=True)
class BlockSplit:
    """A block cut: makespan and, per UAV (launch order), its codes (head excluded)."""

    makespan: float
    routes: tuple[tuple[int, ...], ...]


def boustrophedons(n: int) -> list[Pattern]:
    """The four serpentine patterns over n positions."""
    alt = np.arange(n) % 2 == 1
    return [Pattern(alt ^ f, b) for b in (False, True) for f in (False, True)]


def _terms(graph: Graph, k: int, rows: np.ndarray, pat: Pattern, head: tuple[float, int]):
    """(a, b) of UAV k for one pattern: the cost of block [i, j) is a[i] + b[j] (forward) or a[j] + b[i]."""
    L = len(rows)
    codes = 2 * rows + pat.reversed.astype(np.int64)
    e, x = codes + 1, (codes ^ 1) + 1
    t = lambda i, j: graph.arc_time(k, i, j)  # noqa: E731
    fly = t(e, x)
    hf, hend = head
    reach = hf + t(np.full(L, hend), e)
    home = t(x, np.zeros(L, dtype=np.int64))
    d = graph.delay(k + 1)
    if not pat.backward:
        tr = np.zeros(L)
        tr[:-1] = t(x[:-1], e[1:])
        P = np.concatenate([[0.0], np.cumsum(fly + tr)])
        a = d + reach - P[:L]
        b = np.full(L + 1, INF)
        b[1:] = P[1:] - tr + home
        return a, b
    tr = np.zeros(L)  # tr[p]: from the exit of p+1 to the entry of p
    tr[:-1] = t(x[1:], e[:-1])
    U = np.concatenate([[0.0], np.cumsum(fly + tr)])
    a = np.full(L + 1, INF)  # depends on j
    a[1:] = d + reach + U[1:] - tr
    b = -U[:L] + home        # depends on i
    return a, b


class BlockSplitter:
    """Cuts one row order into blocks for a fleet, with heads, delays and the flight limit.

    The terms of every UAV are computed once; :meth:`solve` takes the UAV order, so many
    orders can be tried cheaply (:func:`best_blocks`).
    """

    def __init__(self, graph: Graph, rows: Sequence[int], patterns: Sequence[Pattern],
                 heads: Sequence[Sequence[int]] | None = None) -> None:
        self.graph, self.rows = graph, np.asarray(rows, dtype=np.int64)
        self.patterns = list(patterns)
        self.heads = heads or [[] for _ in range(graph.uavs)]
        lim = graph.max_flight_time_min
        self.terms, self.alone, self.cap = [], [], []
        for k in range(graph.uavs):
            hf, hend = _head(graph, k, self.heads[k])
            self.terms.append([_terms(graph, k, self.rows, p, (hf, hend)) for p in self.patterns])
            back = hf + float(graph.arc_time(k, hend, 0)) if self.heads[k] else 0.0
            # a UAV with a head is used even with an empty block
            ok = lim is None or back <= lim + 1e-9
            self.alone.append((graph.delay(k + 1) + back if self.heads[k] else 0.0) if ok else INF)
            self.cap.append(graph.delay(k + 1) + lim if lim is not None else INF)

    def _step(self, k: int, reach: np.ndarray, thr: float, keep: bool):
        """Cut points reachable after UAV k's block, and (with keep) how each was reached."""
        L = len(self.rows)
        new = reach.copy() if self.alone[k] <= thr else np.zeros(L + 1, dtype=bool)
        how = np.full((2, L + 1), -1, dtype=np.int64) if keep else None  # (pattern, start) per end
        for s, (p, (a, b)) in enumerate(zip(self.patterns, self.terms[k])):
            start = np.where(reach[:L], b if p.backward else a, INF)
            m = np.minimum.accumulate(start)
            ok = np.zeros(L + 1, dtype=bool)
            ok[1:] = m + (a[1:] if p.backward else b[1:]) <= thr
            if keep:
                arg = _prefix_argmin(start)
                fresh = ok & (how[0] < 0)
                how[0, fresh], how[1, fresh] = s, arg[np.flatnonzero(fresh) - 1]
            new |= ok
        return new, how

    def feasible(self, z: float, perm: Sequence[int], keep: bool = False):
        """Whether blocks in UAV order ``perm`` cover every row with every time <= z (and the limit)."""
        L = len(self.rows)
        reach = np.zeros(L + 1, dtype=bool)
        reach[0] = True
        trace = []
        for k in perm:
            thr = min(z, self.cap[k])
            new, how = self._step(k, reach, thr, keep)
            if keep:
                trace.append((reach if self.alone[k] <= thr else np.zeros(L + 1, dtype=bool), how))
            reach = new
            if not reach.any():
                break
        return (bool(reach[L]), trace) if keep else bool(reach[L])

    def upper(self) -> float:
        """A makespan every feasible cut stays below (the bisection's start)."""
        if not len(self.rows):
            return max((x for x in self.alone if np.isfinite(x)), default=0.0) + 1.0
        hi = max(float(max(a[np.isfinite(a)].max() for a, _ in tk) + max(b[np.isfinite(b)].max() for _, b in tk))
                 for tk in self.terms)
        return max(hi, max((x for x in self.alone if np.isfinite(x)), default=0.0)) + 1.0

    def solve(self, perm: Sequence[int], hi: float | None = None, rel: float = 1e-10) -> BlockSplit:
        """The least makespan of UAV order ``perm`` below ``hi`` (bisection), and its routes."""
        hi = self.upper() if hi is None else hi
        if not self.feasible(hi, perm):
            return BlockSplit(INF, ())
        lo = 0.0
        while hi - lo > rel * max(1.0, hi):
            mid = 0.5 * (lo + hi)
            if self.feasible(mid, perm):
                hi = mid
            else:
                lo = mid
        return self._routes(hi, perm)

    def _routes(self, z: float, perm: Sequence[int]) -> BlockSplit:
        ok, trace = self.feasible(z, perm, keep=True)
        assert ok
        routes: list[tuple[int, ...]] = [()] * self.graph.uavs
        j = len(self.rows)
        for q in range(len(perm) - 1, -1, -1):
            stay, how = trace[q]
            k = perm[q]
            if stay[j]:
                routes[k] = tuple(self.heads[k])
                continue
            s, i = int(how[0, j]), int(how[1, j])
            p = self.patterns[s]
            codes = (2 * self.rows[i:j] + p.reversed[i:j].astype(np.int64)).tolist()
            routes[k] = tuple(self.heads[k]) + tuple(codes[::-1] if p.backward else codes)
            j = i
        assert j == 0
        return BlockSplit(_makespan(self.graph, routes), tuple(routes))


def _head(graph: Graph, k: int, head: Sequence[int]) -> tuple[float, int]:
    """Open flight of UAV k over its head from the launch point, and the node it ends at."""
    if not head:
        return 0.0, 0
    nodes = [0]
    for o in head:
        nodes += [o + 1, (o ^ 1) + 1]
    n = np.asarray(nodes)
    return float(graph.arc_time(k, n[:-1], n[1:]).sum()), int(n[-1])


def _prefix_argmin(v: np.ndarray) -> np.ndarray:
    """Index of the minimum of ``v[:j+1]`` for every j (first one among equals)."""
    m = np.minimum.accumulate(v)
    idx = np.where(v <= m, np.arange(len(v)), -1)
    return np.maximum.accumulate(idx)


def _makespan(graph: Graph, routes: Sequence[Sequence[int]]) -> float:
    from cppmodel.routing.codes import decode

    return max((graph.flight(k, decode(r)) + graph.delay(k + 1) for k, r in enumerate(routes) if r), default=0.0)


def best_blocks(graph: Graph, rows: Sequence[int], patterns: Sequence[Pattern], perms: Sequence[Sequence[int]],
                heads: Sequence[Sequence[int]] | None = None, swaps: int = 0) -> tuple[BlockSplit, list[int]]:
    """The best block cut of ``rows`` over UAV orders, and its order (``inf`` makespan: none keeps the limit).

    From the best of ``perms``, up to ``swaps`` rounds of descent exchange two UAVs of
    different delay, speed or head in the order; an exchange is solved only when one
    feasibility test shows it beats the best so far.
    """
    sp = BlockSplitter(graph, rows, patterns, heads)
    best, order = BlockSplit(INF, ()), list(perms[0])
    for perm in perms:
        s = sp.solve(perm, hi=min(sp.upper(), best.makespan))
        if s.makespan < best.makespan:
            best, order = s, list(perm)
    if not np.isfinite(best.makespan):
        return best, order
    tag = [(float(graph.airspeed[k]), graph.delay(k + 1), tuple(sp.heads[k])) for k in range(graph.uavs)]
    for _ in range(swaps):
        improved = False
        for x in range(len(order)):
            for y in range(x + 1, len(order)):
                if tag[order[x]] == tag[order[y]]:
                    continue
                perm = order[:]
                perm[x], perm[y] = perm[y], perm[x]
                z = best.makespan * (1 - 1e-9)
                if sp.feasible(z, perm):
                    s = sp.solve(perm, hi=z)
                    if s.makespan < best.makespan:
                        best, order, improved = s, perm, True
        if not improved:
            break
    return best, order
