"""Pair re-split: two neighbouring UAVs' rows cut again, each block in its best folded pattern.

The block cut (:mod:`cppmodel.search.blocks`) flies each block as a serpentine, which
ends on the side that the parity of its row count dictates. A *folded* serpentine
fixes that: from the launch point it sweeps rows ``m..j-1`` one way, jumps back and
sweeps ``m-1..i`` the other way (``A``), or sweeps ``i..m-1`` and then ``j-1..m``
(``B``), each run in either alternating orientation; so the closed flight can start and
end near the launch point whatever the count. Its cost is not a sum of a term of ``i``
and a term of ``j`` (the jump joins them), so the global cut cannot use it; here two
UAVs whose rows meet along the area are cut again at every point within ``window`` rows
of their boundary (in either UAV order), each side flown in the best serpentine or
folded pattern with its fold within ``fold`` rows of an end; O(window fold) arcs per
pair from prefix sums over the joined rows, sorted along the area by ``rank``.
"""

from __future__ import annotations

from typing import Sequence

from cppmodel.routing.codes import better
from cppmodel.search.routes import Routes


class Line:
    """Prefix sums of one UAV over a row sequence in both alternating orientations.

    ``code[g][p]`` is row ``rows[p]`` oriented ``(p + g) % 2``; ``up[g]`` and ``dn[g]``
    accumulate row flights and transits flown with rising and falling positions, as the
    prefix sums of :class:`~cppmodel.search.routes.Routes` do.
    """

    def __init__(self, t, fly: Sequence[float], rows: Sequence[int]) -> None:
        self.t, L = t, len(rows)
        self.code = [[2 * r + ((p + g) & 1) for p, r in enumerate(rows)] for g in (0, 1)]
        self.up, self.dn, self.tu, self.td = [], [], [], []
        for c in self.code:
            tu = [t((c[p] ^ 1) + 1, c[p + 1] + 1) for p in range(L - 1)] + [0.0]
            td = [t((c[p + 1] ^ 1) + 1, c[p] + 1) for p in range(L - 1)] + [0.0]
            up, dn = [0.0], [0.0]
            for p in range(L):
                up.append(up[-1] + fly[c[p]] + tu[p])
                dn.append(dn[-1] + fly[c[p]] + td[p])
            self.up.append(up), self.dn.append(dn), self.tu.append(tu), self.td.append(td)
        self.lead = [[t(0, o + 1) for o in c] for c in self.code]  # launch point -> entry of p
        self.home = [[t((o ^ 1) + 1, 0) for o in c] for c in self.code]  # exit of p -> launch point

    def run(self, g: int, i: int, j: int, rising: bool) -> float:
        """Flight of positions i..j-1 in orientation g, from entry to exit, rising or falling."""
        if rising:
            return self.up[g][j] - self.up[g][i] - self.tu[g][j - 1]
        return self.dn[g][j] - self.dn[g][i] - self.td[g][j - 1]

    def entry(self, g: int, p: int) -> int:
        return self.code[g][p] + 1

    def exit(self, g: int, p: int) -> int:
        return (self.code[g][p] ^ 1) + 1

    def block(self, i: int, j: int, fold: int) -> tuple[float, tuple]:
        """Least closed flight over positions i..j-1 and its pattern (see :meth:`codes`); (0, ()) when empty."""
        if i >= j:
            return 0.0, ()
        t, en, ex, run, lead, home = self.t, self.entry, self.exit, self.run, self.lead, self.home
        best = (float("inf"), ())
        for g in (0, 1):
            best = min(best, (lead[g][i] + run(g, i, j, True) + home[g][j - 1], ("up", g)),
                       (lead[g][j - 1] + run(g, i, j, False) + home[g][i], ("dn", g)))
        folds = sorted(set(range(i + 1, min(j, i + fold + 1))) | set(range(max(i + 1, j - fold), j)))
        for m in folds:
            for g in (0, 1):
                a0 = lead[g][m] + run(g, m, j, True)  # A: m..j-1 rising, then m-1..i falling
                b0 = lead[g][i] + run(g, i, m, True)  # B: i..m-1 rising, then j-1..m falling
                for h in (0, 1):
                    a = a0 + t(ex(g, j - 1), en(h, m - 1)) + run(h, i, m, False) + home[h][i]
                    b = b0 + t(ex(g, m - 1), en(h, j - 1)) + run(h, m, j, False) + home[h][m]
                    best = min(best, (a, ("A", g, h, m)), (b, ("B", g, h, m)))
        return best

    def codes(self, i: int, j: int, pat: tuple) -> list[int]:
        """The oriented-row codes of positions i..j-1 flown in pattern ``pat`` of :meth:`block`."""
        if not pat:
            return []
        c = self.code
        if pat[0] == "up":
            return c[pat[1]][i:j]
        if pat[0] == "dn":
            return c[pat[1]][i:j][::-1]
        _, g, h, m = pat
        if pat[0] == "A":
            return c[g][m:j] + c[h][i:m][::-1]
        return c[g][i:m] + c[h][m:j][::-1]


def pair_split(s: Routes, a: int, b: int, rank: Sequence[int], window: int, fold: int
               ) -> tuple[dict[int, list[int]] | None, int]:
    """The best re-split of routes a and b (neither with a head) by the trial key of ``s``.

    Parameters
    ----------
    s : Routes
        The current routes.
    a, b : int
        Two UAVs with rows, a's before b's along the area (the boundary is at a's row count).
    rank : sequence of int
        Position of every row along the area: the joined rows are sorted by it.
    window : int
        Cut points tried up to this many rows either side of the current boundary.
    fold : int
        Folds tried up to this many rows from either end of a block.

    Returns
    -------
    (new routes or None, evaluations)
        The routes of a and b with the best key (None when nothing beats the current
        key), and the blocks evaluated.
    """
    A = s.A
    rows = sorted((o >> 1 for o in s.r[a] + s.r[b]), key=lambda r: rank[r])
    L = len(rows)
    lines = {}
    for k in (a, b):
        if A.cls[k] not in lines:
            lines[A.cls[k]] = Line(A.of(k), A.row[A.cls[k]], rows)
    key, best, memo = s.key, None, {}

    def block(k: int, i: int, j: int) -> tuple[float, tuple]:
        tag = (A.cls[k], i, j)
        if tag not in memo:
            memo[tag] = lines[A.cls[k]].block(i, j, fold)
        return memo[tag]

    centre = len(s.r[a])
    for lo_k, hi_k in ((a, b), (b, a)):
        for c in range(max(0, centre - window), min(L, centre + window) + 1):
            (f1, p1), (f2, p2) = block(lo_k, 0, c), block(hi_k, c, L)
            trial = s.trial({lo_k: f1 if c else None, hi_k: f2 if c < L else None})
            if better(trial, key) and (best is None or better(trial, best[0])):
                best = (trial, {lo_k: lines[A.cls[lo_k]].codes(0, c, p1), hi_k: lines[A.cls[hi_k]].codes(c, L, p2)})
    evals = len(memo)
    return (best[1] if best else None), evals


def neighbour_pairs(s: Routes, rank: Sequence[int]) -> list[tuple[int, int]]:
    """Pairs of head-free routes next to each other along the area (by their rows' mean rank)."""
    used = [k for k in range(len(s.r)) if s.r[k] and not s.nhead[k]]
    used.sort(key=lambda k: (sum(rank[o >> 1] for o in s.r[k]) / len(s.r[k]), k))
    return list(zip(used, used[1:]))
