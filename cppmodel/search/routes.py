"""Routes under local search: per-route prefix sums, row positions, eq 3 times, rollback.

Route ``k`` (UAV k, 0-based, launch order) is a list of oriented-row codes ``c[0..n-1]``
(:mod:`cppmodel.routing.codes`), the first ``nhead[k]`` of them its targets-first head.
For every route two prefix sums make the flight of any segment -- flown as it is, or
reversed with every row flipped -- an O(1) lookup:

    F[p+1] = F[p] + row(c_p) + tr(c_p -> c_{p+1}),
    B[p+1] = B[p] + row(c_p flipped) + tr(c_{p+1} flipped -> c_p flipped),

(the last transit 0), so the segment ``i..j`` costs ``F[j+1] - F[i] - tr_j`` forward and
``B[j+1] - B[i] - trb_j`` reversed, directions of travel included (wind). A move is
evaluated from these in O(1) (or O(segment) between UAVs of different speeds), applied
by rebuilding only the routes it changes (O(route)). Memory is O(R + M).
"""

from __future__ import annotations

from itertools import accumulate
from typing import Sequence

from cppmodel.routing.arcs import Arcs
from cppmodel.routing.codes import Key

Change = dict[int, float | None]  # route -> its new flight (None: the route becomes empty)


class Routes:
    """The current solution of a local search, with what its moves need in O(1)."""

    def __init__(self, arcs: Arcs, routes: Sequence[Sequence[int]], nhead: Sequence[int]) -> None:
        self.A = arcs
        M = arcs.uavs
        self.own = [0] * arcs.n_rows
        self.at = [0] * arcs.n_rows
        self.F: list[list[float]] = [[] for _ in range(M)]
        self.B: list[list[float]] = [[] for _ in range(M)]
        self.tf: list[list[float]] = [[] for _ in range(M)]
        self.tb: list[list[float]] = [[] for _ in range(M)]
        self.lead = [0.0] * M  # launch point -> first row, per route
        self.home = [0.0] * M  # last row -> launch point
        self.flight = [0.0] * M
        self.T = [0.0] * M
        self.saved: dict[int, tuple[list[int], int]] | None = None
        self.touched: list[int] = []  # rows next to the arcs the last change made
        self.rebuilt = 0  # rows whose prefix sums were rebuilt (a measure of work)
        self.load(routes, nhead)

    def load(self, routes: Sequence[Sequence[int]], nhead: Sequence[int]) -> None:
        """Replace the whole solution (no rollback across it)."""
        M = self.A.uavs
        self.r = [list(x) for x in routes] + [[] for _ in range(M - len(routes))]
        self.nhead = list(nhead) + [0] * (M - len(nhead))
        self.saved = None
        for k in range(M):
            self._build(k)
        self._totals()

    # ------------------------------------------------------------------ state
    def _build(self, k: int) -> None:
        """Prefix sums, flight, time and row positions of route k (O(n): two arcs per row)."""
        c, t, rt = self.r[k], self.A.of(k), self.A.row[self.A.cls[k]]
        n = len(c)
        self.rebuilt += n
        own, at = self.own, self.at
        for p, o in enumerate(c):
            own[o >> 1], at[o >> 1] = k, p
        ent = [o + 1 for o in c]
        ext = [(o ^ 1) + 1 for o in c]
        tf = [t(ext[p], ent[p + 1]) for p in range(n - 1)] + [0.0]
        F = [0.0, *accumulate(rt[o] + x for o, x in zip(c, tf))]
        if self.A.symmetric:  # no wind: a reversed segment takes as long
            tb, B = tf, F
        else:
            tb = [t(ent[p + 1], ext[p]) for p in range(n - 1)] + [0.0]
            B = [0.0, *accumulate(rt[o ^ 1] + x for o, x in zip(c, tb))]
        self.F[k], self.B[k], self.tf[k], self.tb[k] = F, B, tf, tb
        self.lead[k], self.home[k] = (t(0, ent[0]), t(ext[-1], 0)) if n else (0.0, 0.0)
        self.flight[k] = self.lead[k] + F[n] + self.home[k] if n else 0.0
        self.T[k] = self.flight[k] + self.A.delay[k] if n else 0.0

    def _totals(self) -> None:
        lim, T = self.A.limit, self.T
        self.excess = sum(max(0.0, f - lim) for f in self.flight) if lim is not None else 0.0
        self.total = sum(T)
        self.order = sorted(range(len(T)), key=lambda k: (-T[k], k))
        self.makespan = T[self.order[0]] if T else 0.0

    @property
    def key(self) -> Key:
        """(excess over the flight limit, makespan, sum of times)."""
        return (self.excess, self.makespan, self.total)

    def critical(self) -> int:
        """The UAV with the largest time (smallest index among equals)."""
        return self.order[0]

    # ------------------------------------------------------------------ segments
    def seg(self, k: int, i: int, j: int, rev: bool) -> float:
        """Flight of positions i..j of route k, forward or reversed (entry to exit, transits inside)."""
        if rev:
            return self.B[k][j + 1] - self.B[k][i] - self.tb[k][j]
        return self.F[k][j + 1] - self.F[k][i] - self.tf[k][j]

    def seg_for(self, k: int, i: int, j: int, rev: bool, dst: int) -> float:
        """The same segment flown by UAV ``dst`` (O(1) within a speed class, else O(length))."""
        if self.A.cls[k] == self.A.cls[dst]:
            return self.seg(k, i, j, rev)
        t, c = self.A.of(dst), self.r[k][i:j + 1]
        if rev:
            c = [o ^ 1 for o in reversed(c)]
        total = 0.0
        for p, o in enumerate(c):
            total += t(o + 1, (o ^ 1) + 1)
            if p + 1 < len(c):
                total += t((o ^ 1) + 1, c[p + 1] + 1)
        return total

    def ends(self, k: int, i: int, j: int, rev: bool) -> tuple[int, int]:
        """(entry node, exit node) of positions i..j of route k, forward or reversed."""
        c = self.r[k]
        if rev:
            return (c[j] ^ 1) + 1, c[i] + 1
        return c[i] + 1, (c[j] ^ 1) + 1

    def before(self, k: int, g: int) -> int:
        """The node before gap g of route k (the launch point at g = 0)."""
        return (self.r[k][g - 1] ^ 1) + 1 if g > 0 else 0

    def after(self, k: int, g: int) -> int:
        """The node after gap g of route k (the launch point at its end)."""
        c = self.r[k]
        return c[g] + 1 if g < len(c) else 0

    def arc_into(self, k: int, i: int) -> float:
        """The current arc into position i of route k (from the launch point at i = 0)."""
        return self.tf[k][i - 1] if i > 0 else self.lead[k]

    def arc_from(self, k: int, j: int) -> float:
        """The current arc out of position j of route k (to the launch point at its end)."""
        return self.tf[k][j] if j < len(self.r[k]) - 1 else self.home[k]

    def gap_arc(self, k: int, g: int) -> float:
        """The current arc across gap g of route k (0 for an empty route)."""
        n = len(self.r[k])
        if not n:
            return 0.0
        return self.lead[k] if g == 0 else self.home[k] if g == n else self.tf[k][g - 1]

    # ------------------------------------------------------------------ evaluation
    def trial(self, change: Change) -> Key:
        """The key after changing some routes' flights (None: the route becomes empty)."""
        lim, d = self.A.limit, self.A.delay
        ex, tot, top = self.excess, self.total, 0.0
        for k, f in change.items():
            old = self.flight[k]
            if lim is not None:
                ex += max(0.0, (f or 0.0) - lim) - max(0.0, old - lim)
            t = f + d[k] if f is not None else 0.0
            tot += t - self.T[k]
            top = max(top, t)
        for k in self.order:
            if k not in change:
                top = max(top, self.T[k])
                break
        return (ex, top, tot)

    # ------------------------------------------------------------------ changes
    def replace(self, new: dict[int, list[int]], heads: dict[int, int] | None = None) -> None:
        """Give routes new code lists (and head lengths), remembering the old ones for :meth:`rollback`."""
        self.touched = []
        for k, codes in new.items():
            if self.saved is not None and k not in self.saved:
                self.saved[k] = (self.r[k], self.nhead[k])
            self.touched += _changed_ends(self.r[k], codes)
            self.r[k] = codes
            if heads and k in heads:
                self.nhead[k] = heads[k]
        for k in new:
            self._build(k)
        self._totals()

    def checkpoint(self) -> None:
        """Start remembering changed routes, to undo them all at once."""
        self.saved = {}

    def rollback(self) -> None:
        """Undo every change since :meth:`checkpoint`."""
        saved, self.saved = self.saved or {}, None
        for k, (codes, h) in saved.items():
            self.r[k], self.nhead[k] = codes, h
            self._build(k)
        self._totals()

    def commit(self) -> None:
        """Keep the changes since :meth:`checkpoint`."""
        self.saved = None

    def routes(self) -> list[list[int]]:
        """A copy of every route's codes."""
        return [list(c) for c in self.r]



def _changed_ends(old: list[int], new: list[int]) -> list[int]:
    """Rows of ``new`` around where it first and last differs from ``old`` (new arcs' ends)."""
    n, m = len(old), len(new)
    i = 0
    while i < n and i < m and old[i] == new[i]:
        i += 1
    j = 0
    while j < n - i and j < m - i and old[n - 1 - j] == new[m - 1 - j]:
        j += 1
    lo, hi = max(0, i - 1), min(m, m - j + 1)
    return [o >> 1 for o in new[lo:hi]] if hi - lo <= 4 else [o >> 1 for o in new[lo:lo + 2] + new[hi - 2:hi]]
