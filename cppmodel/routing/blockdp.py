"""The decomposition of ``models/priority.py`` solved exactly by a DP over cut points.

The Pyomo model picks regions (blocks of adjacent rows) that partition the rows, gives
each to a different UAV and minimises ``max_k (T_sz(b, k) + d_k)``. Blocks cover the
rows in order across the area, so choosing regions is choosing cut points; the owners
need not follow launch order. For a makespan Z this is decided by a DP over
(rows covered so far, UAVs used so far): ``reach[U][e]`` says rows ``0..e-1`` can be
cut into blocks given to exactly the UAVs in U, each within Z. The optimum is the least
Z that reaches all rows, found by bisection and then exactly among the block times
inside the last bracket. Nothing is approximated: the value is the model's optimum
(the tests check it against HiGHS on the model itself).

Making it fast:
- UAVs with the same delay and speeds are interchangeable: U is a count per such group
  (at most R of a group ever fly), and a UAV whose delay plus its cheapest region
  exceeds an incumbent makespan never flies;
- one step from U over all start rows is a prefix maximum: ``far[p]``, the last end e
  up to which every block ``[p, e')`` fits (the block times' running maximum from p is
  monotone), covers ``[p+1, far[p]]``; the few blocks that fit beyond a costlier one
  (the running maximum's dips) are added one by one, so no monotonicity is assumed.

Cost per Z: O(states x groups x R); states are ``prod (n_g + 1)``, 1,024 for 10 UAVs
with distinct delays. Above ``max_states`` the latest UAVs are left out and the result
says so (``restricted``): it is then the best decomposition over the UAVs kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INF = np.inf


@dataclass(frozen=True)
class Group:
    """Interchangeable UAVs: one delay, one speed class (its table), UAV indices (0-based)."""

    delay: float
    cls: int
    uavs: tuple[int, ...]


@dataclass(frozen=True)
class Decomposition:
    """The optimum and its regions ``(first row, stop row, UAV 0-based)``."""

    value: float
    blocks: tuple[tuple[int, int, int], ...]
    restricted: bool = False


class _Table:
    """One speed class's block times, with their running maximum, dips and sorted values."""

    def __init__(self, table: np.ndarray) -> None:
        self.table = table
        self.run = np.maximum.accumulate(table, axis=1)
        self.dips = np.nonzero(np.isfinite(table) & (table < self.run))
        self.sorted = np.sort(table[np.isfinite(table)])


class _Ends:
    """Per group: how far each start row reaches within Z, and the dips beyond."""

    def __init__(self, t: _Table, delay: float) -> None:
        self.t, self.table, self.delay = t, t.table, delay
        P, J = t.dips
        self.dips = (P, J, t.table[P, J] + delay)

    def far(self, Z: float) -> np.ndarray:
        """``far[p]``: every block [p, e) with e <= far[p] fits (vectorised bisection on the run)."""
        R = self.table.shape[0]
        p = np.arange(R)
        lo, hi = np.zeros(R, dtype=np.int64), R - p
        while np.any(lo < hi):
            act = lo < hi
            mid = (lo + hi + 1) // 2
            ok = self.t.run[p, np.maximum(mid - 1, 0)] + self.delay <= Z
            lo, hi = np.where(act & ok, mid, lo), np.where(act & ~ok, mid - 1, hi)
        return p + lo

    def dips_within(self, Z: float) -> tuple[np.ndarray, np.ndarray]:
        """Starts and ends of the dip blocks that fit Z, sorted by end."""
        P, J, v = self.dips
        sel = v <= Z
        P, E = P[sel], P[sel] + J[sel] + 1
        o = np.argsort(E, kind="stable")
        return P[o], E[o]

    def values_in(self, lo: float, hi: float) -> np.ndarray:
        """Block times plus delay in (lo, hi]."""
        v = self.t.sorted
        slack = 1e-9 * max(1.0, abs(hi), abs(lo))
        v = v[np.searchsorted(v, lo - self.delay - slack):np.searchsorted(v, hi - self.delay + slack, "right")]
        v = v + self.delay
        return v[(v > lo) & (v <= hi)]


class BlockDP:
    """Feasibility and optimum of the decomposition over given block tables and UAV groups."""

    def __init__(self, tables: dict[int, np.ndarray], groups: list[Group]) -> None:
        self.groups = groups
        self.R = next(iter(tables.values())).shape[0]
        per_class = {c: _Table(tables[c]) for c in {g.cls for g in groups}}
        self.ends = [_Ends(per_class[g.cls], g.delay) for g in groups]
        sizes = [len(g.uavs) for g in groups]
        self.stride = np.cumprod([1] + [n + 1 for n in sizes[:-1]]).astype(np.int64)
        self.S = int(np.prod([n + 1 for n in sizes]))
        idx = np.arange(self.S)
        self.count = np.stack([(idx // s) % (n + 1) for s, n in zip(self.stride, sizes)], axis=1)
        total = self.count.sum(axis=1)
        self.layers = [np.flatnonzero(total == t) for t in range(int(total.max()) + 1)]
        self.sizes = np.asarray(sizes)

    def reach(self, Z: float, stop: bool = True) -> np.ndarray | None:
        """``reach[s, e]`` for makespan Z (None when all rows cannot be covered)."""
        R = self.R
        reach = np.zeros((self.S, R + 1), dtype=bool)
        reach[0, 0] = True
        fars = [e.far(Z) for e in self.ends]
        dips = [e.dips_within(Z) for e in self.ends]
        ends = np.arange(1, R + 1)[None, :]
        for layer in self.layers:
            alive = layer[reach[layer, :R].any(axis=1)]
            for g in range(len(self.groups)):
                src_s = alive[self.count[alive, g] < self.sizes[g]]
                if not len(src_s):
                    continue
                src = reach[src_s, :R]
                cov = np.maximum.accumulate(np.where(src, fars[g][None, :], -1), axis=1) >= ends
                P, E = dips[g]
                if len(P):
                    uniq, first = np.unique(E, return_index=True)
                    cov[:, uniq - 1] |= np.logical_or.reduceat(src[:, P], first, axis=1)
                reach[src_s + self.stride[g], 1:] |= cov
            if stop and reach[:, R].any():
                return reach
        return reach if reach[:, R].any() else None

    def feasible(self, Z: float) -> bool:
        """Whether some decomposition has makespan at most Z."""
        return self.reach(Z) is not None

    def blocks(self, Z: float) -> tuple[tuple[int, int, int], ...]:
        """Regions ``(p, e, group)`` of a decomposition within Z, read back from ``reach``."""
        reach = self.reach(Z)
        s, e, out = int(np.flatnonzero(reach[:, self.R])[0]), self.R, []
        while e > 0:
            for g, ends in enumerate(self.ends):
                if self.count[s, g] == 0:
                    continue
                prev = s - int(self.stride[g])
                p = self._start(reach[prev], ends, Z, e)
                if p is not None:
                    out.append((p, e, g))
                    s, e = prev, p
                    break
            else:
                raise AssertionError("decomposition read-back failed")
        return tuple(reversed(out))

    def _start(self, row: np.ndarray, ends: _Ends, Z: float, e: int) -> int | None:
        """A reached start p < e whose block [p, e) fits Z, or None."""
        p = np.arange(e)
        ok = row[:e] & (ends.table[p, e - p - 1] + ends.delay <= Z)
        hits = np.flatnonzero(ok)
        return int(hits[-1]) if len(hits) else None

    def candidates(self, lo: float, hi: float) -> np.ndarray:
        """Every block time plus delay in (lo, hi], sorted: the optimum is one of them."""
        return np.unique(np.concatenate([e.values_in(lo, hi) for e in self.ends]))

    def solve(self, hi: float, steps: int = 24) -> float:
        """The least feasible Z (a block time plus delay), given a feasible ``hi``; inf if none."""
        if not self.feasible(hi):
            return INF
        lo = -1.0                                 # block times and delays are >= 0
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            if self.feasible(mid):
                hi = mid
            else:
                lo = mid
        cand = self.candidates(lo, hi)
        i, j = 0, len(cand) - 1                   # cand[j] >= optimum is feasible (hi was)
        while i < j:
            m = (i + j) // 2
            if self.feasible(float(cand[m])):
                j = m
            else:
                i = m + 1
        return float(cand[j])
