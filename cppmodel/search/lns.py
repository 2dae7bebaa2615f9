"""Large-neighbourhood search: ruin a patch of the area, recreate it, descend, keep it if better.

One step, in the spirit of SISR (J. Christiaens and G. Vanden Berghe, "Slack induction
by string removals for vehicle routing problems", Transportation Science 54, 2020):

* ruin: from a seed row (half the time on the critical UAV's route, else anywhere),
  walk its neighbour lists and cut a string of consecutive rows out of each route met,
  until about ``size`` rows are out; so several neighbouring UAVs lose their rows at
  the place where they meet;
* recreate: put the rows back one by one (in a random, far-first or near-first order),
  each in the gap next to one of its neighbours, or in an unused UAV, where it raises
  (excess, the largest UAV time, the added flight) least; a gap is skipped now and
  then (``blink``) for variety;
* descend from the rows that moved (:class:`~cppmodel.search.descent.Descent`);
* keep the result when it improves (excess, makespan, sum of times), else roll back.

Every choice draws from one seeded generator, so a seed fixes the search.
"""

from __future__ import annotations

import numpy as np

from cppmodel.routing.codes import better
from cppmodel.search.descent import Descent
from cppmodel.search.routes import Routes


def insert_cost(s: Routes, o: int, b: int, g: int) -> float:
    """Extra flight of route b with oriented row ``o`` in its gap g."""
    t = s.A.of(b)
    p, q = s.before(b, g), s.after(b, g)
    e, x = o + 1, (o ^ 1) + 1
    return t(p, e) + t(e, x) + t(x, q) - t(p, q)


class Lns:
    """Ruin-and-recreate steps on one :class:`Routes`."""

    def __init__(self, s: Routes, descent: Descent, rng: np.random.Generator, size: int = 12,
                 max_string: int = 6, blink: float = 0.01, descent_moves: int = 10_000,
                 scatter: float = 0.0) -> None:
        self.s, self.d, self.rng = s, descent, rng
        self.nb = descent.nb
        self.size, self.max_string, self.blink = size, max_string, blink
        self.descent_moves = descent_moves
        self.scatter = scatter
        self.exchanges = True  # whether the repair descent uses exchanges between routes
        self.accepted = self.steps = 0
        self.dist = [float(s.A.of(0)(0, 2 * r + 1)) for r in range(len(self.nb))]

    def step(self, clock=None, slack: float = 0.0, best: float | None = None) -> bool:
        """One ruin, recreate and descent; whether it was kept.

        It is kept when it improves the current key, or (``slack`` > 0, record-to-record
        travel) when its makespan stays within ``(1 + slack) * best`` without more excess.
        """
        s = self.s
        old = s.key
        s.checkpoint()
        out = self.ruin()
        if not out:
            s.commit()
            return False
        self.recreate(out)
        if self.descent_moves:
            self.d.exchanges = self.exchanges
            self.d.run(self.descent_moves, clock, rows=out)
            self.d.exchanges = True
        self.steps += 1
        new = s.key
        near = slack > 0 and new[0] <= old[0] + 1e-9 and new[1] <= (1 + slack) * (old[1] if best is None else best)
        if better(new, old) or near:
            s.commit()
            self.accepted += 1
            return True
        s.rollback()
        return False

    def _seed(self) -> int | None:
        s, rng = self.s, self.rng
        k = s.critical()
        if rng.random() < 0.5 and len(s.r[k]) > s.nhead[k]:
            return s.r[k][int(rng.integers(s.nhead[k], len(s.r[k])))] >> 1
        free = [r for r in range(len(self.nb)) if s.at[r] >= s.nhead[s.own[r]]] if self._any_head() else None
        if free is None:
            return int(rng.integers(len(self.nb)))
        return free[int(rng.integers(len(free)))] if free else None

    def _any_head(self) -> bool:
        return any(self.s.nhead)

    def ruin(self) -> list[int]:
        """Strings of rows around a seed row (or, one time in ``scatter``, rows anywhere); the rows removed."""
        if self.scatter and self.rng.random() < self.scatter:
            return self._scattered()
        return self._strings()

    def _scattered(self) -> list[int]:
        """Remove ``size`` rows drawn anywhere (heads excepted)."""
        s, rng = self.s, self.rng
        picked: dict[int, set[int]] = {}
        for _ in range(self.size):
            r = int(rng.integers(len(self.nb)))
            if s.at[r] >= s.nhead[s.own[r]]:
                picked.setdefault(s.own[r], set()).add(s.at[r])
        out = []
        for k in sorted(picked):
            c = s.r[k]
            out += [c[p] >> 1 for p in sorted(picked[k])]
            s.replace({k: [o for p, o in enumerate(c) if p not in picked[k]]})
        return out

    def _strings(self) -> list[int]:
        """Cut strings of rows out of the routes around a seed row; the rows removed."""
        s, rng = self.s, self.rng
        r0 = self._seed()
        if r0 is None:
            return []
        out: list[int] = []
        done_routes, seen, frontier = set(), {r0}, [r0]
        while frontier and len(out) < self.size:
            r = frontier.pop(0)
            k = s.own[r]
            if k not in done_routes and s.at[r] >= s.nhead[k]:
                done_routes.add(k)
                out += self._cut(k, s.at[r], int(rng.integers(1, self.max_string + 1)))
            for q in self.nb[r]:
                if q not in seen:
                    seen.add(q)
                    frontier.append(q)
        return out

    def _cut(self, k: int, p: int, length: int) -> list[int]:
        """Remove a string of up to ``length`` rows of route k containing position p."""
        s = self.s
        c, h = s.r[k], s.nhead[k]
        length = min(length, len(c) - h)
        lo = max(h, min(p - int(self.rng.integers(0, length)), len(c) - length))
        piece = c[lo:lo + length]
        s.replace({k: c[:lo] + c[lo + length:]})
        return [o >> 1 for o in piece]

    def recreate(self, rows: list[int]) -> None:
        """Insert removed rows one at a time where they hurt least."""
        how = int(self.rng.integers(3))
        if how == 0:
            rows = [rows[i] for i in self.rng.permutation(len(rows))]
        else:
            rows = sorted(rows, key=lambda r: (-self.dist[r] if how == 1 else self.dist[r], r))
        out = set(rows)
        for r in rows:
            b, g, o = self._best_gap(r, out)
            s = self.s
            s.replace({b: s.r[b][:g] + [o] + s.r[b][g:]})
            out.discard(r)

    def _gaps(self, r: int, out: set[int]) -> list[tuple[int, int]]:
        s = self.s
        gaps = []
        for q in self.nb[r]:
            if q not in out:
                b, p = s.own[q], s.at[q]
                gaps += [(b, g) for g in (p, p + 1) if g >= s.nhead[b]]
        spare = set()
        for b in range(len(s.r)):
            tag = (s.A.cls[b], s.A.delay[b])
            if not s.r[b] and tag not in spare:
                spare.add(tag)
                gaps.append((b, 0))
        if not gaps:  # every neighbour is out too: next to the launch point of every route
            gaps = [(b, g) for b in range(len(s.r)) for g in {s.nhead[b], len(s.r[b])}]
        return gaps

    def _best_gap(self, r: int, out: set[int]) -> tuple[int, int, int]:
        s, lim = self.s, self.s.A.limit
        best, choice = None, None
        for b, g in self._gaps(r, out):
            if self.blink and self.rng.random() < self.blink:
                continue
            for o in (2 * r, 2 * r + 1):
                extra = insert_cost(s, o, b, g)
                f = s.flight[b] + extra
                ex = max(0.0, f - lim) - max(0.0, s.flight[b] - lim) if lim is not None else 0.0
                score = (ex, max(f + s.A.delay[b], s.makespan), extra)
                if best is None or score < best:
                    best, choice = score, (b, g, o)
        if choice is None:  # everything blinked
            b = s.critical()
            choice = (b, len(s.r[b]), 2 * r)
        return choice
