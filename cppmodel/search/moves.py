"""Local-search moves on :class:`~cppmodel.search.routes.Routes`, each evaluated in O(1).

Every evaluator returns the new flights of the routes the move changes (a
:data:`~cppmodel.search.routes.Change`), computed from the routes' prefix sums and a few
on-demand arcs; the matching ``apply_*`` builds the new code lists. Positions below a
route's head length are never moved (targets first). The moves:

* ``reverse`` (2-opt inside a route): positions i..j flown in the opposite order, every
  row flipped; i = j flips one row's direction.
* ``relocate`` (or-opt): positions i..j moved to gap g of a route, as they are or
  reversed; into another route (a UAV that is unused becomes used) or the same one.
* ``tails`` (2-opt*): routes a = A1 A2 and b = B1 B2 become A1 B2 and B1 A2.
* ``cross``: a = A1 A2 and b = B1 B2 become A1 rev(B1) and rev(A2) B2 (b without head).
"""

from __future__ import annotations

from cppmodel.search.routes import Change, Routes


def reverse(s: Routes, k: int, i: int, j: int) -> Change:
    """Route k with positions i..j reversed (rows flipped)."""
    c, t = s.r[k], s.A.of(k)
    p, q = s.before(k, i), s.after(k, j + 1)
    e, x = c[i] + 1, (c[j] ^ 1) + 1
    old = s.arc_into(k, i) + s.seg(k, i, j, False) + s.arc_from(k, j)
    new = t(p, x) + s.seg(k, i, j, True) + t(e, q)
    return {k: s.flight[k] + new - old}


def apply_reverse(s: Routes, k: int, i: int, j: int) -> None:
    c = s.r[k][:]
    c[i:j + 1] = [o ^ 1 for o in reversed(c[i:j + 1])]
    s.replace({k: c})


def removed(s: Routes, a: int, i: int, j: int) -> float | None:
    """Flight of route a without positions i..j (None: it becomes empty)."""
    if j - i + 1 == len(s.r[a]):
        return None
    p, q = s.before(a, i), s.after(a, j + 1)
    return s.flight[a] - s.arc_into(a, i) - s.seg(a, i, j, False) - s.arc_from(a, j) + s.A.of(a)(p, q)


def inserted(s: Routes, a: int, i: int, j: int, rev: bool, b: int, g: int) -> float:
    """Extra flight of route b when positions i..j of route a go into its gap g."""
    t = s.A.of(b)
    p, q = s.before(b, g), s.after(b, g)
    e, x = s.ends(a, i, j, rev)
    return t(p, e) + s.seg_for(a, i, j, rev, b) + t(x, q) - s.gap_arc(b, g)


def relocate(s: Routes, a: int, i: int, j: int, b: int, g: int, rev: bool) -> Change | None:
    """Positions i..j of route a into gap g of route b (b == a: g outside i..j+1)."""
    if b != a:
        return {a: removed(s, a, i, j), b: s.flight[b] + inserted(s, a, i, j, rev, b, g)}
    if i <= g <= j + 1:
        return None
    f = removed(s, a, i, j)
    return {a: f + inserted(s, a, i, j, rev, a, g)}


def apply_relocate(s: Routes, a: int, i: int, j: int, b: int, g: int, rev: bool) -> None:
    c = s.r[a]
    piece = c[i:j + 1]
    if rev:
        piece = [o ^ 1 for o in reversed(piece)]
    rest = c[:i] + c[j + 1:]
    if b == a:
        g2 = g if g < i else g - (j - i + 1)
        s.replace({a: rest[:g2] + piece + rest[g2:]})
        return
    s.replace({a: rest, b: s.r[b][:g] + piece + s.r[b][g:]})


def _prefix(s: Routes, k: int, i: int, dst: int) -> tuple[float, int]:
    """Flight of UAV dst from the launch point through positions 0..i of route k, and its end node."""
    if i < 0:
        return 0.0, 0
    c = s.r[k]
    if s.A.cls[k] == s.A.cls[dst]:
        return s.lead[k] + s.F[k][i + 1] - s.tf[k][i], (c[i] ^ 1) + 1
    return s.A.of(dst)(0, c[0] + 1) + s.seg_for(k, 0, i, False, dst), (c[i] ^ 1) + 1


def _suffix(s: Routes, k: int, i: int, dst: int) -> tuple[float, int]:
    """Flight of UAV dst over positions i.. of route k back to the launch point, and its start node."""
    c = s.r[k]
    n = len(c)
    if i >= n:
        return 0.0, 0
    if s.A.cls[k] == s.A.cls[dst]:
        return s.F[k][n] - s.F[k][i] + s.home[k], c[i] + 1
    return s.seg_for(k, i, n - 1, False, dst) + s.A.of(dst)((c[-1] ^ 1) + 1, 0), c[i] + 1


def tails(s: Routes, a: int, i: int, b: int, p: int) -> Change:
    """Routes a[:i+1] + b[p:] and b[:p] + a[i+1:] (i >= head_a - 1, p >= head_b)."""
    out: Change = {}
    for x, cut, y, start in ((a, i, b, p), (b, p - 1, a, i + 1)):
        f1, n1 = _prefix(s, x, cut, x)
        f2, n2 = _suffix(s, y, start, x)
        empty = cut < 0 and start >= len(s.r[y])
        out[x] = None if empty else f1 + f2 + s.A.of(x)(n1, n2)
    return out


def tails_gain(s: Routes, a: int, i: int, b: int, p: int) -> float | None:
    """Change of the summed flights of :func:`tails` from its two new arcs, when a and b share a speed
    class and neither route empties (None otherwise): O(1) with two arcs, a cheap filter."""
    na, nb = len(s.r[a]), len(s.r[b])
    if s.A.cls[a] != s.A.cls[b] or (i < 0 and p >= nb) or (p <= 0 and i + 1 >= na):
        return None
    t, ra, rb = s.A.of(a), s.r[a], s.r[b]
    xa = (ra[i] ^ 1) + 1 if i >= 0 else 0
    eb = rb[p] + 1 if p < nb else 0
    xb = (rb[p - 1] ^ 1) + 1 if p > 0 else 0
    ea = ra[i + 1] + 1 if i + 1 < na else 0
    old = (s.arc_from(a, i) if i >= 0 else s.lead[a]) + (s.arc_into(b, p) if p < nb else s.home[b])
    return t(xa, eb) + t(xb, ea) - old


def apply_tails(s: Routes, a: int, i: int, b: int, p: int) -> None:
    ra, rb = s.r[a], s.r[b]
    s.replace({a: ra[:i + 1] + rb[p:], b: rb[:p] + ra[i + 1:]})


def cross(s: Routes, a: int, i: int, b: int, p: int) -> Change | None:
    """Routes a[:i+1] + rev(b[:p+1]) and rev(a[i+1:]) + b[p+1:] (b without head)."""
    if s.nhead[b] or i < s.nhead[a] - 1:
        return None
    ra, rb = s.r[a], s.r[b]
    ta, tb = s.A.of(a), s.A.of(b)
    f1, n1 = _prefix(s, a, i, a)
    if p >= 0:  # rev(b[:p+1]) flown by a: from b_p's exit to b_0's entry, then home
        fa = f1 + ta(n1, (rb[p] ^ 1) + 1) + s.seg_for(b, 0, p, True, a) + ta(rb[0] + 1, 0)
    else:
        fa = f1 + ta(n1, 0)
    f2, n2 = _suffix(s, b, p + 1, b)
    if i + 1 < len(ra):  # rev(a[i+1:]) flown by b from the launch point
        fb = tb(0, (ra[-1] ^ 1) + 1) + s.seg_for(a, i + 1, len(ra) - 1, True, b) + tb(ra[i + 1] + 1, n2) + f2
    else:
        fb = tb(0, n2) + f2
    none_a = i < 0 and p < 0
    none_b = i + 1 >= len(ra) and p + 1 >= len(rb)
    return {a: None if none_a else fa, b: None if none_b else fb}


def apply_cross(s: Routes, a: int, i: int, b: int, p: int) -> None:
    ra, rb = s.r[a], s.r[b]
    flip = lambda seq: [o ^ 1 for o in reversed(seq)]  # noqa: E731
    s.replace({a: ra[:i + 1] + flip(rb[:p + 1]), b: flip(ra[i + 1:]) + rb[p + 1:]})
