"""The optimal min-max split of one giant sequence in O(M L log(1/eps)) time and O(M L) memory.

The split of :mod:`cppmodel.routing.split` tabulates every piece's cost, O(M L^2); at
10,000 rows that is 10^9 numbers. Here the cost of UAV k flying rows ``i..j-1`` of the
giant (0-based, launch order) separates:

    c_k(i, j) = [d_k + t_k(launch -> entry_i) - P_k(i)] + [P_k(j) - tr_k(j-1) + t_k(exit_{j-1} -> launch)]
              =  a_k(i) + b_k(j),

with ``P_k(i)`` the flight from row 0's entry to row i's entry along the giant and
``tr_k(m)`` the transit from row m's exit to row m+1's entry. So for a candidate makespan
Z, which cut points UAV k can reach is a prefix minimum: j is reachable when some
reachable i < j has ``a_k(i) <= min(Z, limit + d_k) - b_k(j)`` (the flight limit is
``flight <= limit``, i.e. ``c <= limit + d_k``), or j was reachable already (UAV k stays
unused). Bisection on Z converges to the optimal makespan of the split to a relative
1e-12; the pieces are read back from the prefix-minimum arguments.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cppmodel.graph import Graph

INF = np.inf


@dataclass(frozen=True)
class LinearSplit:
    """Makespan and the ``[i, j)`` piece of each UAV (None: unused) of a giant."""

    makespan: float
    pieces: tuple[tuple[int, int] | None, ...]


def piece_terms(graph: Graph, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a[k, i]`` (i < L) and ``b[k, j]`` (j >= 1; ``b[k, 0]`` unused) of a giant, per UAV."""
    codes = np.asarray(codes, dtype=np.int64)
    L, M = len(codes), graph.uavs
    e, x = codes + 1, (codes ^ 1) + 1
    a, b = np.empty((M, L)), np.full((M, L + 1), INF)
    for k in range(M):
        row = graph.arc_time(k, e, x)
        tr = np.zeros(L)
        tr[:-1] = graph.arc_time(k, x[:-1], e[1:])
        P = np.concatenate([[0.0], np.cumsum(row + tr)])
        a[k] = graph.delay(k + 1) + graph.arc_time(k, 0, e) - P[:L]
        b[k, 1:] = P[1:] - tr + graph.arc_time(k, x, 0)
    return a, b


def _reach(a: np.ndarray, b: np.ndarray, thr: np.ndarray, keep: bool = False):
    """Whether every row can be covered with pieces of cost <= thr[k]; with keep, the pointers."""
    M, L = a.shape
    reach = np.zeros(L + 1, dtype=bool)
    reach[0] = True
    ptrs = []
    for k in range(M):
        am = np.where(reach[:L], a[k], INF)
        m = np.minimum.accumulate(am)
        ok = m + b[k, 1:] <= thr[k]
        new = reach.copy()
        new[1:] |= ok
        if keep:
            arg = _prefix_argmin(am)
            ptrs.append((reach.copy(), arg))
        reach = new
    return (bool(reach[L]), ptrs) if keep else bool(reach[L])


def _prefix_argmin(v: np.ndarray) -> np.ndarray:
    """Index of the minimum of ``v[:j+1]`` for every j (first one among equals)."""
    m = np.minimum.accumulate(v)
    idx = np.where(v <= m, np.arange(len(v)), -1)  # where a new prefix minimum is set
    return np.maximum.accumulate(idx)


def split_linear(graph: Graph, codes: Sequence[int]) -> LinearSplit:
    """The min-max split of the giant ``codes`` over the fleet in launch order.

    Returns makespan ``inf`` and no pieces when no split keeps the flight limit.
    """
    codes = np.asarray(codes, dtype=np.int64)
    M, L = graph.uavs, len(codes)
    if L == 0:
        return LinearSplit(0.0, (None,) * M)
    a, b = piece_terms(graph, codes)
    d = np.array([graph.delay(k + 1) for k in range(M)])
    lim = graph.max_flight_time_min
    cap = d + lim if lim is not None else np.full(M, INF)
    hi = float(a.max() + b[:, 1:].max())
    if not _reach(a, b, np.minimum(hi, cap)):
        return LinearSplit(INF, ())
    lo = 0.0
    while hi - lo > 1e-12 * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _reach(a, b, np.minimum(mid, cap)):
            hi = mid
        else:
            lo = mid
    pieces = _pieces(a, b, np.minimum(hi, cap))
    z = max(float(a[k, i] + b[k, j]) for k, p in enumerate(pieces) if p for i, j in [p])
    return LinearSplit(z, pieces)


def _pieces(a: np.ndarray, b: np.ndarray, thr: np.ndarray) -> tuple[tuple[int, int] | None, ...]:
    M, L = a.shape
    ok, ptrs = _reach(a, b, thr, keep=True)
    assert ok
    out: list[tuple[int, int] | None] = [None] * M
    j = L
    for k in range(M - 1, -1, -1):
        before, arg = ptrs[k]
        if before[j]:
            continue  # UAV k unused: j was reachable without it
        i = int(arg[j - 1])
        out[k] = (i, j)
        j = i
    assert j == 0
    return tuple(out)


def routes_of(codes: Sequence[int], split: LinearSplit) -> list[list[int]]:
    """Each UAV's codes from a split of ``codes``."""
    return [list(codes[p[0]:p[1]]) if p else [] for p in split.pieces]
