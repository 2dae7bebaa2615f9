"""Balancing the critical UAV against every gap of every route, not just its neighbours.

Under min-max, the best plans are balanced to the second, and the row that balances
them is often not a geometric neighbour (a short row near the launch point that fits a
far UAV's slack). For the critical route, these moves try every position of every
other route: relocate one or two of its rows (either direction) and exchange one of its
rows with any other row (each flown either way); the best improvement is applied, until
none is left. One round is O(n_crit R) evaluations, so it runs only where R is modest
(``max_rows``); above, the neighbour lists of :mod:`cppmodel.search.descent` suffice.
"""

from __future__ import annotations

from cppmodel.routing.codes import better
from cppmodel.search import moves as mv
from cppmodel.search.routes import Routes


def _swap(s: Routes, a: int, i: int, b: int, j: int, fa: bool, fb: bool) -> dict[int, float]:
    """New flights when a's row at i and b's row at j change places (flipped when fa / fb)."""
    out = {}
    for k, p, o in ((a, i, s.r[b][j] ^ fb), (b, j, s.r[a][i] ^ fa)):
        t = s.A.of(k)
        c = s.r[k]
        prev = (c[p - 1] ^ 1) + 1 if p else 0
        nxt = c[p + 1] + 1 if p + 1 < len(c) else 0
        old = s.arc_into(k, p) + s.A.row[s.A.cls[k]][c[p]] + s.arc_from(k, p)
        new = t(prev, o + 1) + s.A.row[s.A.cls[k]][o] + t((o ^ 1) + 1, nxt)
        out[k] = s.flight[k] + new - old
    return out


def _apply_swap(s: Routes, a: int, i: int, b: int, j: int, fa: bool, fb: bool) -> None:
    ra, rb = s.r[a][:], s.r[b][:]
    ra[i], rb[j] = s.r[b][j] ^ fb, s.r[a][i] ^ fa
    s.replace({a: ra, b: rb})


def _best_move(s: Routes, a: int, seg_max: int, count: list[int]) -> tuple | None:
    """The best improving relocation or exchange out of route a, as (key, apply, args); counts evaluations."""
    best = None
    key = s.key
    ca, ha = s.r[a], s.nhead[a]
    for i in range(ha, len(ca)):
        for b in range(len(s.r)):
            if b == a:
                continue
            cb, hb = s.r[b], s.nhead[b]
            for ln in range(1, seg_max + 1):
                if i + ln > len(ca):
                    break
                for g in range(hb, len(cb) + 1):
                    for rev in (False, True):
                        ch = mv.relocate(s, a, i, i + ln - 1, b, g, rev)
                        k = s.trial(ch)
                        count[0] += 1
                        if better(k, key) and (best is None or better(k, best[0])):
                            best = (k, mv.apply_relocate, (a, i, i + ln - 1, b, g, rev))
            for j in range(hb, len(cb)):
                for fa in (False, True):
                    for fb in (False, True):
                        k = s.trial(_swap(s, a, i, b, j, fa, fb))
                        count[0] += 1
                        if better(k, key) and (best is None or better(k, best[0])):
                            best = (k, _apply_swap, (a, i, b, j, fa, fb))
    return best


def balance(s: Routes, max_rounds: int = 50, seg_max: int = 2, max_rows: int = 400) -> tuple[int, int]:
    """Best-improvement rounds on the critical route (the longest flight while one is over the
    flight limit); (moves applied, moves evaluated), (0, 0) above ``max_rows`` rows."""
    if len(s.own) > max_rows:
        return 0, 0
    done, count = 0, [0]
    for _ in range(max_rounds):
        # the route over the flight limit first, else the critical one
        worst = max(range(len(s.r)), key=lambda k: (s.flight[k], -k)) if s.excess > 1e-9 else s.critical()
        found = _best_move(s, worst, seg_max, count)
        if found is None:
            break
        found[1](s, *found[2])
        done += 1
    return done, count[0]
