"""First-improvement descent over the moves of :mod:`cppmodel.search.moves`, with don't-look bits.

Candidates come from the geometry: a row is tried next to its nearest rows
(:func:`~cppmodel.routing.arcs.row_neighbours`), wherever they are flown, so one pass
costs O(R k s) evaluations, never O(R^2). A row whose moves all fail goes to sleep and
wakes up when a move changes an arc next to it, or (in a full descent) when its route
becomes the critical one (the min-max objective then looks at it anew). Moves inside
a route are taken when the route gets shorter; moves between routes when they lower
(excess over the flight limit, makespan, sum of UAV times) lexicographically
(:func:`cppmodel.routing.codes.better`); cheap necessary conditions reject most
candidates before they are evaluated in full. No criterion ever drifts up, so the
descent cannot cycle; the order of the scan is fixed, so the result depends on
nothing but the start.
"""

from __future__ import annotations

from collections import deque
from typing import Iterator

from cppmodel.routing.codes import TOL, better
from cppmodel.search import moves as mv
from cppmodel.search.routes import Routes

class Descent:
    """Local search on one :class:`Routes` with row neighbour lists."""

    def __init__(self, s: Routes, nb: list[list[int]], seg_max: int = 3, intra_near: int = 3) -> None:
        self.s, self.nb, self.seg_max = s, nb, seg_max
        self.intra_near = intra_near
        self.exchanges = True  # tail and crossed exchanges between routes (off: a cheaper repair)
        self.awake = [False] * len(nb)
        self.queue: deque[int] = deque()
        self.evaluations = self.moves = 0

    def wake(self, rows) -> None:
        """Put rows back on the queue (once each)."""
        for r in rows:
            if not self.awake[r]:
                self.awake[r] = True
                self.queue.append(r)

    def wake_route(self, k: int) -> None:
        self.wake(o >> 1 for o in self.s.r[k][self.s.nhead[k]:])

    def run(self, max_moves: int, clock=None, rows=None) -> int:
        """Descend from ``rows`` until no awake row has an improving move; the moves made.

        Without ``rows`` every row starts awake and a new critical route wakes all its
        rows; with ``rows`` (a repair after a ruin) only those and the rows next to each
        change are looked at.
        """
        s, done = self.s, 0
        crit = s.critical()
        whole = rows is None
        self.wake(range(len(self.nb)) if whole else rows)
        while self.queue and done < max_moves:
            if clock is not None and done % 64 == 0 and clock.expired():
                break
            r = self.queue.popleft()
            self.awake[r] = False
            if s.at[r] < s.nhead[s.own[r]]:
                continue  # a head row never moves here
            if self._improve(r):
                done += 1
                self.wake(s.touched)
                self.wake([r])
                if whole and s.critical() != crit:
                    crit = s.critical()
                    self.wake_route(crit)
        self.moves += done
        return done

    def _improve(self, r: int) -> bool:
        """Apply the first improving move of row r, if any: inside its route, then with other routes."""
        return self._inside(r) or self._relocate_out(r) or (self.exchanges and self._between(r))

    def _inside(self, r: int) -> bool:
        """Flip, reverse or relocate inside r's route; taken when the route gets shorter."""
        s = self.s
        a, i = s.own[r], s.at[r]
        c, h, t = s.r[a], s.nhead[a], s.A.of(a)
        n, F, B, tf, tb, lead, home = len(c), s.F[a], s.B[a], s.tf[a], s.tb[a], s.lead[a], s.home[a]

        def ends(lo, hi):  # node before lo, node after hi, arc into lo, arc out of hi
            return ((c[lo - 1] ^ 1) + 1 if lo else 0, c[hi + 1] + 1 if hi + 1 < n else 0,
                    tf[lo - 1] if lo else lead, tf[hi] if hi + 1 < n else home)

        def reverse_gain(lo, hi):
            p, q, into, out = ends(lo, hi)
            return (t(p, (c[hi] ^ 1) + 1) + B[hi + 1] - B[lo] - tb[hi] + t(c[lo] + 1, q)
                    - into - out - (F[hi + 1] - F[lo] - tf[hi]))

        self.evaluations += 1
        if reverse_gain(i, i) < -TOL:
            mv.apply_reverse(s, a, i, i)
            return True
        for m, r2 in enumerate(self.nb[r]):
            if s.own[r2] != a or s.at[r2] < h:
                continue
            p = s.at[r2]
            for lo, hi in (((i + 1, p), (i, p - 1)) if p > i else ((p + 1, i), (p, i - 1))):
                if h <= lo < hi:
                    self.evaluations += 1
                    if reverse_gain(lo, hi) < -TOL:
                        mv.apply_reverse(s, a, lo, hi)
                        return True
            if m >= self.intra_near:
                continue
            for lo, hi in self._segments(a, i):
                pb, qa, into, out = ends(lo, hi)
                cut = t(pb, qa) - into - out - (F[hi + 1] - F[lo] - tf[hi])
                e, x = c[lo] + 1, (c[hi] ^ 1) + 1
                for g, rev in self._placements(lo, hi, i, p):
                    if lo <= g <= hi + 1:
                        continue
                    self.evaluations += 1
                    pn, qn = (c[g - 1] ^ 1) + 1 if g else 0, c[g] + 1 if g < n else 0
                    gap = lead if g == 0 else home if g == n else tf[g - 1]
                    add = (t(pn, x) + B[hi + 1] - B[lo] - tb[hi] + t(e, qn) if rev else
                           t(pn, e) + F[hi + 1] - F[lo] - tf[hi] + t(x, qn)) - gap
                    if cut + add < -TOL:
                        mv.apply_relocate(s, a, lo, hi, a, g, rev)
                        return True
        return False

    def _between(self, r: int) -> bool:
        """Tail exchanges and crossed exchanges with the routes of r's neighbours."""
        s = self.s
        a, i = s.own[r], s.at[r]
        key, mk, quick, T, d = s.key, s.makespan, s.A.limit is None, s.T, s.A.delay
        for r2 in self.nb[r]:
            b, p = s.own[r2], s.at[r2]
            if b == a or p < s.nhead[b]:
                continue
            crit = max(T[a], T[b]) >= mk - TOL
            for ev, ap, args in ((mv.tails, mv.apply_tails, (a, i, b, p)),
                                 (mv.tails, mv.apply_tails, (a, i - 1, b, p + 1)),
                                 (mv.cross, mv.apply_cross, (a, i, b, p)),
                                 (mv.cross, mv.apply_cross, (b, p - 1, a, i - 1))):
                if quick and not crit and ev is mv.tails:  # off the critical routes only the sum can improve
                    gain = mv.tails_gain(s, *args)
                    if gain is not None and gain >= -TOL:
                        self.evaluations += 1
                        continue
                ch = ev(s, *args)
                self.evaluations += 1
                if ch is None:
                    continue
                if quick:  # neither may pass the makespan; off the critical route the sum must drop
                    ta, tb = (ch[k] + d[k] if ch[k] is not None else 0.0 for k in (a, b))
                    if max(ta, tb) > mk or (not crit and ta + tb >= T[a] + T[b] - TOL):
                        continue
                if better(s.trial(ch), key):
                    ap(s, *args)
                    return True
        return False

    def _segments(self, a: int, i: int) -> Iterator[tuple[int, int]]:
        """Segments of route a with position i at one end (no head rows), shortest first."""
        n, h = len(self.s.r[a]), self.s.nhead[a]
        yield i, i
        for ln in range(2, self.seg_max + 1):
            if i + ln <= n:
                yield i, i + ln - 1
            if i - ln + 1 >= h:
                yield i - ln + 1, i

    @staticmethod
    def _placements(lo: int, hi: int, i: int, p: int) -> tuple[tuple[int, bool], ...]:
        """(gap, reversed) that put position i of a segment next to position p of the target route."""
        if lo == hi:
            return (p, False), (p, True), (p + 1, False), (p + 1, True)
        if lo == i:  # row i first: after p as it is, or before p reversed
            return (p + 1, False), (p, True)
        return (p, False), (p + 1, True)  # row i last

    def _relocate_out(self, r: int) -> bool:
        """Move a segment at row r into another route next to one of r's neighbours, or to a spare UAV."""
        s = self.s
        a, i = s.own[r], s.at[r]
        spots = [(s.own[q], s.at[q]) for q in self.nb[r] if s.own[q] != a and s.at[q] >= s.nhead[s.own[q]]]
        if a == s.critical():
            spots += [(b, -1) for b in self._spare()]
        if not spots:
            return False
        A, key, mk = s.A, s.key, s.makespan
        d, quick = A.delay, A.limit is None
        crit = s.T[a] >= mk - TOL
        ca = s.r[a]
        for lo, hi in self._segments(a, i):
            fa = mv.removed(s, a, lo, hi)
            saving = s.T[a] - (fa + d[a] if fa is not None else 0.0)
            e, x = ca[lo] + 1, (ca[hi] ^ 1) + 1
            cost = {}
            for b, p in spots:
                cb, tb = s.r[b], A.of(b)
                if A.cls[b] not in cost:
                    cost[A.cls[b]] = (s.seg_for(a, lo, hi, False, b), s.seg_for(a, lo, hi, True, b))
                sf, sr = cost[A.cls[b]]
                nb_ = len(cb)
                for g, rev in ((0, False), (0, True)) if p < 0 else self._placements(lo, hi, i, p):
                    self.evaluations += 1
                    pn, qn = (cb[g - 1] ^ 1) + 1 if g else 0, cb[g] + 1 if g < nb_ else 0
                    add = (tb(pn, x) + sr + tb(e, qn) if rev else tb(pn, e) + sf + tb(x, qn)) - s.gap_arc(b, g)
                    new_tb = s.flight[b] + add + d[b]
                    # without a limit: b may not pass the makespan, and off the critical route the sum must drop
                    if quick and (new_tb > mk or (not crit and new_tb - s.T[b] >= saving - TOL)):
                        continue
                    if better(s.trial({a: fa, b: s.flight[b] + add}), key):
                        mv.apply_relocate(s, a, lo, hi, b, g, rev)
                        return True
        return False

    def _spare(self) -> list[int]:
        """Unused UAVs, the first of each (speed class, delay) only."""
        s, seen, out = self.s, set(), []
        for k in range(len(s.r)):
            tag = (s.A.cls[k], s.A.delay[k])
            if not s.r[k] and tag not in seen:
                seen.add(tag)
                out.append(k)
        return out
