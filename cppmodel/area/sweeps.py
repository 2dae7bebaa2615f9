"""Sweeps in one direction for a whole area: candidate angles, fewest rows, shortest flight.

:mod:`cppmodel.area.modes` chooses among them (and :mod:`cppmodel.area.cells`) by
``options.sweep``; the modes are documented there. The angles are scored by
:mod:`cppmodel.area.scoring`.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

from cppmodel.area.frame import Sweep, min_width_direction
from cppmodel.area.lines import Lines, line_rows, sweep_lines
from cppmodel.area.model import Row
from cppmodel.area.order import chains, flatten, order_blocks, transitions_m
from cppmodel.area.scoring import scan_lines, score_angles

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


def best_rows(poly: Polygon, footprint_m: float, overlap: float) -> Lines:
    """The lines with the fewest rows, ties by the shortest total row length (Fields2Cover's rule)."""
    angles = candidate_angles(poly)
    s = score_angles(poly, angles, footprint_m, overlap, flights=False)
    i = min(range(len(angles)), key=lambda i: (s[i, 0], round(s[i, 1], 6), angles[i]))
    return sweep_lines(poly, angles[i], footprint_m, overlap)


def ordered(poly: Polygon, lines: Lines, extend: bool = False) -> list[Row]:
    """The rows of ``lines`` chain by chain, chains in the order with the shortest jumps."""
    keys = chains(poly, lines)
    blocks = [line_rows(poly, lines, extend, chain) for chain in keys]
    blocks = [b for b in blocks if b]  # a chain whose segments were all flown in a row across a hole
    return flatten(blocks, order_blocks(blocks))


def flight_m(rows: list[Row] | tuple[Row, ...]) -> float:
    """Total row length plus the serpentine's jumps (one UAV, launch legs aside)."""
    return sum(r.length for r in rows) + transitions_m(rows)


def best_length(poly: Polygon, footprint_m: float, overlap: float, max_rows: float = math.inf,
                max_length_m: float = math.inf) -> Lines | None:
    """The lines with the shortest flight (:func:`flight_m`), by branch and bound over angles.

    Where every line is one row the flight is known from :func:`score_angles`; elsewhere
    a line change costs at least the spacing, so ``row length + (N_l - 1) d_l`` bounds
    the flight from below. Angles are tried in order of that bound (ties to 1 um by
    angle), at most :data:`MAX_EXACT` of them with split lines (where the bound is weak).
    Only angles with at most ``max_rows`` rows and ``max_length_m`` of rows compete (None
    if none does).
    """
    angles = candidate_angles(poly)
    s = score_angles(poly, angles, footprint_m, overlap)
    ok = [i for i in range(len(angles)) if s[i, 0] <= max_rows and s[i, 1] <= max_length_m]
    bound = {i: s[i, 4] if not np.isnan(s[i, 4]) else s[i, 1] + (s[i, 2] - 1) * s[i, 3] for i in ok}
    best, best_i, exact = math.inf, None, 0
    for i in sorted(bound, key=lambda i: (round(bound[i], 6), angles[i])):
        if round(bound[i], 6) >= round(best, 6):
            break
        if np.isnan(s[i, 4]):
            if exact >= MAX_EXACT:
                continue
            exact += 1
            f = flight_m(ordered(poly, scan_lines(poly, angles[i], footprint_m, overlap)))
        else:
            f = s[i, 4]
        if round(f, 6) < round(best, 6):
            best, best_i = f, i
    return None if best_i is None else sweep_lines(poly, angles[best_i], footprint_m, overlap)


def single_sweep(poly: Polygon, lines: Lines, footprint_m: float, extend: bool, mode: str) -> Sweep:
    """One direction for the whole area, rows chain by chain."""
    rows = tuple(ordered(poly, lines, extend))
    return Sweep(lines.angle_deg, lines.h_m, lines.n_lines, lines.spacing_m, footprint_m, rows, mode, mode)
