"""Sweeps in one direction for a whole area: candidate angles, fewest rows, shortest flight.

:mod:`cppmodel.area.modes` chooses among them (and :mod:`cppmodel.area.cells`) by
``options.sweep``; the modes are documented there.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from cppmodel.area.frame import Sweep, direction, min_width_direction, row_count_and_spacing, width_at
from cppmodel.area.lines import MIN_SEGMENT_M, Lines, line_rows, sweep_lines
from cppmodel.area.model import Row
from cppmodel.area.order import chain_m, chains, flatten, order_blocks, transitions_m

MAX_EXACT = 12      # split-line angles whose flight best_length works out, in order of its bound
AUTO_MARGIN = 0.005  # auto leaves eq 2's rows only for a flight 0.5 % shorter (or fewer rows than its cap)


def is_convex(poly: Polygon) -> bool:
    """A convex area without holes (eq 2's rule is then the paper's and ours)."""
    return not poly.interiors and poly.area >= poly.convex_hull.area * (1.0 - 1e-9)


def min_width_sweep(poly: Polygon, footprint_m: float, overlap: float, method: str, extend: bool) -> Sweep:
    """Eq 2's rule: rows along the minimum-width direction, numbered line by line."""
    angle, h_min = min_width_direction(poly, method)
    lines = sweep_lines(poly, angle, footprint_m, overlap, h_min)
    rows = line_rows(poly, lines, extend)
    return Sweep(angle, h_min, lines.n_lines, lines.spacing_m, footprint_m, tuple(rows), method, method)


def candidate_angles(poly: Polygon) -> list[float]:
    """Every whole degree, every edge direction (shell and holes) and the calipers angle."""
    angles = [float(d) for d in range(180)]
    for ring in [poly.exterior, *poly.interiors]:
        c = np.asarray(ring.coords)
        e = np.diff(c, axis=0)
        ok = np.hypot(e[:, 0], e[:, 1]) > 1e-9
        angles += [float(a) for a in np.degrees(np.arctan2(e[ok, 1], e[ok, 0])) % 180.0]
    angles.append(min_width_direction(poly)[0])
    out: list[float] = []
    for a in sorted(a % 180.0 for a in angles):
        if not out or a - out[-1] > 1e-9:
            out.append(a)
    if len(out) > 1 and out[-1] - out[0] > 180.0 - 1e-9:
        out.pop()
    return out


def score_angles(poly: Polygon, angles: list[float], footprint_m: float, overlap: float) -> np.ndarray:
    """Rows, row length, sweep lines, spacing and flight at each angle: ``(len(angles), 5)``.

    Segments are counted as :func:`cppmodel.area.lines.sweep_lines` cuts them
    (:func:`_inside_spans`). The flight (:func:`flight_m`) is filled in where every line
    is one row (the rows then form one chain in line order), NaN elsewhere.
    """
    hull = np.asarray(poly.convex_hull.exterior.coords)[:-1]
    pts = np.asarray(poly.exterior.coords)
    rings = [np.asarray(r.coords) for r in (poly.exterior, *poly.interiors)]
    out = np.full((len(angles), 5), np.nan)
    for i, a in enumerate(angles):
        u, n = direction(a)
        n_lines, d = row_count_and_spacing(width_at(hull, a), footprint_m, overlap)
        o = float((pts @ n).min()) + d / 2 + np.arange(n_lines) * d
        line_of, ta, tb = _inside_spans(poly, rings, u, n, o)
        keep = tb - ta > MIN_SEGMENT_M
        line_of, ta, tb = line_of[keep], ta[keep], tb[keep]
        per_line = np.bincount(line_of, minlength=n_lines)
        out[i, :4] = len(line_of), float((tb - ta).sum()), n_lines, d
        if len(line_of) and np.all(per_line == 1):  # flight_m of the one chain, without Row objects
            p, q = o[:, None] * n + ta[:, None] * u, o[:, None] * n + tb[:, None] * u
            out[i, 4] = out[i, 1] + chain_m(p.tolist(), q.tolist())
    return out


def _inside_spans(poly: Polygon, rings: list[np.ndarray], u: np.ndarray, n: np.ndarray,
                  o: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the lines ``p.n = o_j`` run inside ``poly``: (line index, start, end along u), by line then start.

    A scanline over every ring's edges (the even-odd rule, so holes cut the lines), in
    numpy: the same spans as clipping with GEOS, many times faster, which the
    cell decomposition's hundreds of candidate unions need. Where a line passes within
    a hair of a vertex the crossings there are ambiguous, and GEOS clips that angle.
    """
    p = np.concatenate([r[:-1] for r in rings])
    q = np.concatenate([r[1:] for r in rings])
    y0, y1, x0, x1 = p @ n, q @ n, p @ u, q @ u
    scale = max(1.0, float(np.abs(p).max()))
    if len(o) and float(np.abs(y0[:, None] - o[None, :]).min()) <= 1e-9 * scale:
        return _geos_spans(poly, u, n, o)
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    cross = (lo[:, None] < o[None, :]) & (o[None, :] < hi[:, None])
    slope = np.where(y1 != y0, (x1 - x0) / np.where(y1 != y0, y1 - y0, 1.0), 0.0)
    t = np.where(cross, x0[:, None] + (o[None, :] - y0[:, None]) * slope[:, None], np.inf)
    t.sort(axis=0)
    pairs = cross.sum(axis=0) // 2
    k = int(pairs.max(initial=0))
    valid = (np.arange(k)[:, None] < pairs[None, :]).T  # (lines, k): line-major, then by start
    ta, tb = t[0:2 * k:2].T[valid], t[1:2 * k:2].T[valid]
    return np.nonzero(valid)[0], ta, tb


def _geos_spans(poly: Polygon, u: np.ndarray, n: np.ndarray, o: np.ndarray):
    """:func:`_inside_spans` by GEOS (lines through a vertex): each part's extent along u."""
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


def best_rows(poly: Polygon, footprint_m: float, overlap: float) -> Lines:
    """The lines with the fewest rows, ties by the shortest total row length (Fields2Cover's rule)."""
    angles = candidate_angles(poly)
    s = score_angles(poly, angles, footprint_m, overlap)
    i = min(range(len(angles)), key=lambda i: (s[i, 0], round(s[i, 1], 6), angles[i]))
    return sweep_lines(poly, angles[i], footprint_m, overlap)


def ordered(poly: Polygon, lines: Lines, extend: bool = False) -> list[Row]:
    """The rows of ``lines`` chain by chain, chains in the order with the shortest jumps."""
    keys = chains(poly, lines)
    blocks = [line_rows(poly, lines, extend, chain) for chain in keys]
    return flatten(blocks, order_blocks(blocks))


def flight_m(rows: list[Row] | tuple[Row, ...]) -> float:
    """Total row length plus the serpentine's jumps (one UAV, launch legs aside)."""
    return sum(r.length for r in rows) + transitions_m(rows)


def best_length(poly: Polygon, footprint_m: float, overlap: float, max_rows: float = math.inf,
                max_length_m: float = math.inf) -> Lines | None:
    """The lines with the shortest flight (:func:`flight_m`), by branch and bound over angles.

    Where every line is one row the flight is known from :func:`score_angles`; elsewhere
    a line change costs at least the spacing, so ``row length + (N_l - 1) d_l`` bounds
    the flight from below. Angles are tried in order of that bound, at most
    :data:`MAX_EXACT` of them with split lines (where the bound is weak). Only angles with
    at most ``max_rows`` rows and ``max_length_m`` of rows compete (None if none does).
    """
    angles = candidate_angles(poly)
    s = score_angles(poly, angles, footprint_m, overlap)
    ok = [i for i in range(len(angles)) if s[i, 0] <= max_rows and s[i, 1] <= max_length_m]
    bound = {i: s[i, 4] if not np.isnan(s[i, 4]) else s[i, 1] + (s[i, 2] - 1) * s[i, 3] for i in ok}
    best, best_i, exact = math.inf, None, 0
    for i in sorted(bound, key=lambda i: (bound[i], angles[i])):
        if bound[i] >= best - 1e-9:
            break
        if np.isnan(s[i, 4]):
            if exact >= MAX_EXACT:
                continue
            exact += 1
            f = flight_m(ordered(poly, sweep_lines(poly, angles[i], footprint_m, overlap)))
        else:
            f = s[i, 4]
        if f < best - 1e-9:
            best, best_i = f, i
    return None if best_i is None else sweep_lines(poly, angles[best_i], footprint_m, overlap)


def single_sweep(poly: Polygon, lines: Lines, footprint_m: float, extend: bool, mode: str) -> Sweep:
    """One direction for the whole area, rows chain by chain."""
    rows = tuple(ordered(poly, lines, extend))
    return Sweep(lines.angle_deg, lines.h_m, lines.n_lines, lines.spacing_m, footprint_m, rows, mode, mode)
