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
from cppmodel.area.order import chains, flatten, order_blocks, transitions_m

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

    Segments are counted as :func:`cppmodel.area.lines.sweep_lines` cuts them, all
    angles in one vectorised clip. The flight (:func:`flight_m`) is filled in where every
    line is one row (the rows then form one chain in line order), NaN elsewhere.
    """
    hull = np.asarray(poly.convex_hull.exterior.coords)[:-1]
    pts = np.asarray(poly.exterior.coords)
    coords, owner, frames, meta = [], [], [], []
    for i, a in enumerate(angles):
        u, n = direction(a)
        n_lines, d = row_count_and_spacing(width_at(hull, a), footprint_m, overlap)
        pmin = float((pts @ n).min())
        along = pts @ u
        t0, t1 = float(along.min()) - 1.0, float(along.max()) + 1.0
        o = pmin + d / 2 + np.arange(n_lines) * d
        coords.append(np.stack([o[:, None] * n + t0 * u, o[:, None] * n + t1 * u], axis=1))
        owner.append(np.full(n_lines, i))
        frames.append((u, n, o))
        meta.append((n_lines, d))
    owner = np.concatenate(owner)
    clipped = shapely.intersection(shapely.linestrings(np.concatenate(coords)), poly)
    parts, idx = shapely.get_parts(clipped, return_index=True)
    parts, sub = shapely.get_parts(parts, return_index=True)
    idx = idx[sub]
    lengths = shapely.length(parts)
    keep = lengths > MIN_SEGMENT_M
    line_of, lengths = idx[keep], lengths[keep]
    out = np.full((len(angles), 5), np.nan)
    out[:, 0] = np.bincount(owner[line_of], minlength=len(angles))
    out[:, 1] = np.bincount(owner[line_of], weights=lengths, minlength=len(angles))
    out[:, 2:4] = np.asarray(meta)
    per_line = np.bincount(line_of, minlength=len(owner))
    if not len(line_of):
        return out
    # each kept part's extent along its angle's u
    xy, ci = shapely.get_coordinates(parts[keep], return_index=True)
    us = np.asarray([f[0] for f in frames])[owner[line_of]]
    proj = np.einsum("ij,ij->i", xy, us[ci])
    starts = np.searchsorted(ci, np.arange(len(line_of)))
    ta, tb = np.minimum.reduceat(proj, starts), np.maximum.reduceat(proj, starts)
    part_of_line = np.concatenate([[0], np.cumsum(per_line)[:-1]])
    first = np.concatenate([[0], np.cumsum(out[:, 2])[:-1]]).astype(int)
    for i, (u, n, o) in enumerate(frames):
        if np.all(per_line[first[i]:first[i] + len(o)] == 1):
            k = part_of_line[first[i]:first[i] + len(o)]
            a = o[:, None] * n + ta[k][:, None] * u
            b = o[:, None] * n + tb[k][:, None] * u
            out[i, 4] = flight_m([Row(tuple(p), tuple(q)) for p, q in zip(a.tolist(), b.tolist())])
    return out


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
