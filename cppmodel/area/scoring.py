"""Scoring candidate sweep angles: every angle's lines clipped at once by one scanline.

:mod:`cppmodel.area.sweeps` chooses a direction from these scores (fewest rows, shortest
flight), and the cell decomposition scores hundreds of candidate unions with them, so
they are vectorised: :func:`score_angles` finds every angle's crossings with the area's
edges in one numpy pass (:func:`_segments`) and the one-chain serpentine flights by
composing two-state maps (:func:`_chains`); :func:`scan_lines` builds one angle's
:class:`~cppmodel.area.lines.Lines` the same way. Where a line meets a vertex the
crossings are ambiguous, and GEOS clips that angle (:func:`_score_one`).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from cppmodel.area.frame import direction, row_count_and_spacing
from cppmodel.area.lines import MIN_SEGMENT_M, Lines, line_offsets, sweep_lines
from cppmodel.area.order import TIE_M, chain_m


def score_angles(poly: Polygon, angles: list[float], footprint_m: float, overlap: float,
                 flights: bool = True) -> np.ndarray:
    """Rows, row length, sweep lines, spacing and flight at each angle: ``(len(angles), 5)``.

    Segments are counted as :func:`cppmodel.area.lines.sweep_lines` cuts them (a
    scanline over every ring's edges, every angle's lines at once: :func:`_score_lines`).
    With ``flights``,
    the flight (:func:`flight_m`) is filled in where every line is one row (the rows
    then form one chain in line order); it is NaN elsewhere, and everywhere without. Angles
    whose lines pass within a hair of a vertex, where the crossings are ambiguous, are
    clipped by GEOS (:func:`_score_one`). The cell decomposition scores hundreds of
    candidate unions this way, which is why it is vectorised.
    """
    hull = np.asarray(poly.convex_hull.exterior.coords)[:-1]
    pts = np.asarray(poly.exterior.coords)
    un = [direction(a) for a in angles]
    U = np.array([u for u, _ in un]).reshape(-1, 2)
    N = np.array([n for _, n in un]).reshape(-1, 2)
    eq2 = [row_count_and_spacing(float(h), footprint_m, overlap) for h in np.ptp(hull @ N.T, axis=0)]
    n_lines, d = np.array([n for n, _ in eq2], dtype=int), np.array([d for _, d in eq2])
    base = (pts @ N.T).min(axis=0) + d / 2
    out = np.full((len(angles), 5), np.nan)
    out[:, 2], out[:, 3] = n_lines, d
    p, q, scale = _edges(poly)
    _score_lines(out, p, q, U, N, base, scale, flights)
    for i in np.flatnonzero(np.isnan(out[:, 0])):  # a line through a vertex: GEOS
        out[i] = _score_one(poly, U[i], N[i], base[i] + np.arange(n_lines[i]) * d[i], d[i], flights)
    return out


def _edges(poly: Polygon) -> tuple[np.ndarray, np.ndarray, float]:
    """Every ring's edges ``p -> q`` (shell and holes) and the coordinates' scale."""
    rings = [np.asarray(r.coords) for r in (poly.exterior, *poly.interiors)]
    p = np.concatenate([r[:-1] for r in rings])
    return p, np.concatenate([r[1:] for r in rings]), max(1.0, float(np.abs(p).max()))


def _segments(p: np.ndarray, q: np.ndarray, U: np.ndarray, N: np.ndarray, base: np.ndarray, n_lines: np.ndarray,
              d: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every angle's segments inside the rings of edges ``p -> q``: (line, ta, tb) by line then ta, and bad angles.

    Line k of angle a lies at ``o = base_a + k d_a``, numbered across the angles in
    order; an edge crosses the lines strictly between its ends' offsets, a run of k found
    by division and checked exactly, so the work is the crossings, not edges x lines.
    Spans pair each line's crossings in order along u (the even-odd rule, so holes cut
    the lines); segments of at most :data:`MIN_SEGMENT_M` are dropped. An angle with a
    line within a hair of a vertex, where the crossings are ambiguous, is ``bad``.
    """
    first_line = np.concatenate([[0], np.cumsum(n_lines)])
    y0, y1, x0, x1 = p @ N.T, q @ N.T, p @ U.T, q @ U.T        # (edges, angles)
    near_k = np.clip(np.rint((y0 - base) / d), 0, n_lines - 1)  # a vertex on a line?
    bad = np.zeros(len(d), bool)
    for dk in (-1.0, 0.0, 1.0):
        k = np.clip(near_k + dk, 0, n_lines - 1)
        bad |= (np.abs(y0 - (base + k * d)) <= 1e-9 * scale).any(axis=0)
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    k_lo = np.clip(np.floor((lo - base) / d), 0, None)
    k_hi = np.minimum(np.ceil((hi - base) / d), n_lines - 1)
    count = np.maximum(0, k_hi - k_lo + 1).astype(np.int64).ravel()
    pair = np.repeat(np.arange(count.size), count)               # (edge, angle) of each candidate
    k = k_lo.ravel()[pair] + (np.arange(pair.size) - np.repeat(np.cumsum(count) - count, count))
    e, a = np.divmod(pair, len(d))
    o = base[a] + k * d[a]
    hit = (lo[e, a] < o) & (o < hi[e, a])
    e, a, k, o = e[hit], a[hit], k[hit].astype(np.int64), o[hit]
    dy = y1[e, a] - y0[e, a]
    t = x0[e, a] + (o - y0[e, a]) * ((x1[e, a] - x0[e, a]) / dy)
    line = first_line[a] + k
    order = np.lexsort((t, line))
    line, t = line[order], t[order]
    per = np.bincount(line, minlength=int(first_line[-1]))
    rank = np.arange(len(line)) - np.repeat(np.cumsum(per) - per, per)
    start = (rank % 2 == 0) & (rank < np.repeat(per // 2 * 2, per))
    ta, tb, seg_line = t[start], t[np.flatnonzero(start) + 1], line[start]
    keep = tb - ta > MIN_SEGMENT_M
    return seg_line[keep], ta[keep], tb[keep], bad


def _score_lines(out: np.ndarray, p: np.ndarray, q: np.ndarray, U: np.ndarray, N: np.ndarray,
                 base: np.ndarray, scale: float, flights: bool) -> None:
    """:func:`score_angles`' rows from :func:`_segments`; angles with a vertex on a line stay NaN (for GEOS)."""
    n_lines, d = out[:, 2].astype(int), out[:, 3]
    seg_line, ta, tb, bad = _segments(p, q, U, N, base, n_lines, d, scale)
    first_line = np.concatenate([[0], np.cumsum(n_lines)])
    n_total = int(first_line[-1])
    angle_of_line = np.repeat(np.arange(len(d)), n_lines)
    per_line = np.bincount(seg_line, minlength=n_total)
    n_seg = np.bincount(angle_of_line, weights=per_line, minlength=len(d))
    length = np.bincount(angle_of_line[seg_line], weights=tb - ta, minlength=len(d))
    single = np.bincount(angle_of_line, weights=per_line != 1, minlength=len(d)) == 0
    ok = ~bad
    out[ok, 0], out[ok, 1] = n_seg[ok], length[ok]
    chain = np.flatnonzero(ok & single & (n_seg > 0))
    if flights and len(chain):  # one segment per line: the serpentine in line order (chain_m, vectorised)
        o_line = base[angle_of_line] + (np.arange(n_total) - first_line[angle_of_line]) * d[angle_of_line]
        sa, sb = np.zeros(n_total), np.zeros(n_total)
        sa[seg_line], sb[seg_line] = ta, tb
        sl = [slice(first_line[c], first_line[c + 1]) for c in chain]
        out[chain, 4] = length[chain] + _chains([(o_line[s], sa[s], sb[s]) for s in sl], U[chain], N[chain])


def scan_lines(poly: Polygon, angle_deg: float, footprint_m: float, overlap: float) -> Lines:
    """:func:`~cppmodel.area.lines.sweep_lines` by the scanline of :func:`_segments` (GEOS where a line meets a vertex).

    The same lines, segments and spans; the ends are ``o n + t u`` rather than GEOS's
    intersection points (they agree to rounding). For scoring angles: the rows a sweep
    keeps come from ``sweep_lines``.
    """
    u, n, h_m, d, offsets = line_offsets(poly, angle_deg, footprint_m, overlap)
    p, q, scale = _edges(poly)
    n_lines = len(offsets)
    seg_line, ta, tb, bad = _segments(p, q, u[None, :], n[None, :], np.array([offsets[0]]), np.array([n_lines]),
                                      np.array([d]), scale)
    if bad[0]:
        return sweep_lines(poly, angle_deg, footprint_m, overlap)
    cut = np.searchsorted(seg_line, np.arange(n_lines + 1))
    spans = tuple(tuple(zip(ta[i:j].tolist(), tb[i:j].tolist())) for i, j in zip(cut, cut[1:]))
    ends = tuple(tuple((tuple((o * n + a * u).tolist()), tuple((o * n + b * u).tolist())) for a, b in line)
                 for o, line in zip(offsets, spans))
    return Lines(float(angle_deg), h_m, d, tuple(offsets), spans, ends)


def _chains(lines: list[tuple[np.ndarray, np.ndarray, np.ndarray]], U: np.ndarray, N: np.ndarray) -> np.ndarray:
    """:func:`cppmodel.area.order.chain_m` of many chains at once; chain c's rows run ``(o n + a u) -> (o n + b u)``.

    The serpentine enters each row at its nearer end, so the end it leaves row j - 1 by
    (state 0: the start, 1: the end) fixes the jump into row j and the end it leaves row
    j by: a map of two states with a cost, worked out for every row at once. The maps of
    consecutive rows are composed pairwise, log2(rows) times, instead of row by row.
    """
    m = max(len(o) for o, _, _ in lines)
    C = len(lines)
    P, Q = np.zeros((C, m, 2)), np.zeros((C, m, 2))
    length = np.array([len(o) for o, _, _ in lines])
    for c, (o, a, b) in enumerate(lines):
        P[c, :len(o)] = o[:, None] * N[c] + a[:, None] * U[c]
        Q[c, :len(o)] = o[:, None] * N[c] + b[:, None] * U[c]
    on = np.arange(1, m)[:, None] < length[None, :]                     # (m - 1, C): row j is there
    cost, nxt = np.zeros((m - 1, 2, C)), np.zeros((m - 1, 2, C), dtype=np.intp)
    for state, X in ((0, P[:, :-1]), (1, Q[:, :-1])):
        ds = np.hypot(*np.moveaxis(X - P[:, 1:], 2, 0)).T                # into row j at its start
        de = np.hypot(*np.moveaxis(X - Q[:, 1:], 2, 0)).T
        cost[:, state] = np.where(on, np.minimum(ds, de), 0.0)
        nxt[:, state] = np.where(on, ds <= de + TIE_M, state)
    while len(cost) > 1:  # compose rows (2i, 2i + 1): cost of the first, then of the second from where it left
        if len(cost) % 2:
            cost = np.concatenate([cost, np.zeros((1, 2, C))])
            nxt = np.concatenate([nxt, np.broadcast_to(np.arange(2)[None, :, None], (1, 2, C))])
        mid = nxt[0::2]
        cost = cost[0::2] + np.take_along_axis(cost[1::2], mid, axis=1)
        nxt = np.take_along_axis(nxt[1::2], mid, axis=1)
    if not len(cost):
        return np.zeros(C)
    return np.minimum(cost[0, 1], cost[0, 0])  # leave row 0 by its end, or by its start


def _score_one(poly: Polygon, u: np.ndarray, n: np.ndarray, o: np.ndarray, d: float,
               flights: bool = True) -> np.ndarray:
    """One angle's :func:`score_angles` row from its lines ``p.n = o``, clipped by GEOS."""
    row = np.full(5, np.nan)
    line_of, ta, tb = _geos_spans(poly, u, n, o)
    keep = tb - ta > MIN_SEGMENT_M
    line_of, ta, tb = line_of[keep], ta[keep], tb[keep]
    per_line = np.bincount(line_of, minlength=len(o))
    row[:4] = len(line_of), float((tb - ta).sum()), len(o), d
    if flights and len(line_of) and np.all(per_line == 1):
        p, q = o[:, None] * n + ta[:, None] * u, o[:, None] * n + tb[:, None] * u
        row[4] = row[1] + chain_m(p.tolist(), q.tolist())
    return row


def _geos_spans(poly: Polygon, u: np.ndarray, n: np.ndarray, o: np.ndarray):
    """Where the lines ``p.n = o_j`` run inside ``poly``, by GEOS: (line index, start, end along u), by line then start."""
    along = np.asarray(poly.exterior.coords) @ u
    t0, t1 = float(along.min()) - 1.0, float(along.max()) + 1.0
    lines = shapely.linestrings(np.stack([o[:, None] * n + t0 * u, o[:, None] * n + t1 * u], axis=1))
    parts, idx = shapely.get_parts(shapely.intersection(lines, poly), return_index=True)
    parts, sub = shapely.get_parts(parts, return_index=True)
    idx = idx[sub]
    spans = [(int(j), float(c.min()), float(c.max())) for j, part in zip(idx, parts)
             for c in [shapely.get_coordinates(part) @ u] if len(c)]
    spans.sort()
    arr = np.asarray(spans, dtype=float).reshape(-1, 3)
    return arr[:, 0].astype(int), arr[:, 1], arr[:, 2]
