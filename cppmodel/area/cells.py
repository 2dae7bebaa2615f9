"""Boustrophedon cellular decomposition: cells swept each in its own direction, where it pays.

Choset's decomposition cuts the area with a slice (a line at angle ``phi``) wherever the
slice's pieces change. Here the slice is cut through every *reflex* vertex of the area
(shell and holes), from the vertex to the boundary on each side that the slice enters
the interior -- the cuts of the boustrophedon (and trapezoidal) decompositions, which
leave cells in which a line at ``phi`` never splits. Each cell then takes the direction
with the shortest flight (:func:`cppmodel.area.sweeps.best_length`), and adjacent cells
are merged, the largest saving first, while one sweep of the union flies no longer than
the two cells and the shortest jump between them (Huang's idea, ICRA 2001: cells are a
means, not an end). The decomposition angles tried are the area's longest edge
directions and its minimum-width direction; the one with the shortest flight wins.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import LineString, Point as ShPoint, Polygon
from shapely.geometry.polygon import orient

from cppmodel.area.frame import Sweep, SweepCell, direction, min_width_direction
from cppmodel.area.lines import Lines
from cppmodel.area.model import APART_M, Row
from cppmodel.area.order import flatten, order_blocks
from cppmodel.area.sweeps import best_length, flight_m, ordered, single_sweep

MAX_ANGLES = 8    # decomposition directions tried
MAX_REFLEX = 40   # more reflex vertices than this (a jagged coastline): no decomposition


@dataclass(frozen=True)
class Cell:
    """A cell: its polygon, its lines and rows in order, their flight (rows + jumps)."""

    poly: Polygon
    lines: Lines
    rows: tuple[Row, ...]
    flight_m: float


def reflex_vertices(poly: Polygon) -> list[tuple[float, float]]:
    """Vertices where the area turns right (interior angle over 180 degrees), holes included."""
    out = []
    p = orient(poly, 1.0)  # shell counter-clockwise, holes clockwise: the area on the left
    for ring in [p.exterior, *p.interiors]:
        c = np.asarray(ring.coords)[:-1]
        prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
        a, b = c - prev, nxt - c
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        scale = np.hypot(a[:, 0], a[:, 1]) * np.hypot(b[:, 0], b[:, 1])
        out += [tuple(map(float, v)) for v, x, s in zip(c, cross, scale) if x < -1e-9 * max(s, 1e-30)]
    return out


def slice_cuts(poly: Polygon, angle_deg: float) -> list[LineString]:
    """The cuts at ``angle_deg`` through each reflex vertex, into the interior, to the boundary."""
    u, _ = direction(angle_deg)
    x0, y0, x1, y1 = poly.bounds
    span = 2.0 * math.hypot(x1 - x0, y1 - y0) + 1.0
    eps = 1e-7 * span
    rings = poly.boundary
    cuts = []
    for v in reflex_vertices(poly):
        vp = np.asarray(v)
        for d in (u, -u):
            probe = ShPoint(*(vp + d * 1e-4 * span))
            if not poly.contains(probe) or rings.distance(probe) < 1e-9 * span:
                continue
            ray = LineString([tuple(vp + d * eps), tuple(vp + d * span)])
            hits = ray.intersection(rings)
            if hits.is_empty:
                continue
            pts = np.asarray([c for g in getattr(hits, "geoms", [hits]) for c in g.coords])
            t = float(((pts - vp) @ d).min())
            cuts.append(LineString([tuple(vp - d * eps), tuple(vp + d * (t + eps))]))
    return cuts


def decompose(poly: Polygon, angle_deg: float) -> tuple[list[Polygon], set[tuple[int, int]]]:
    """The cells of ``poly`` cut at ``angle_deg`` through its reflex vertices, and their adjacency."""
    cuts = slice_cuts(poly, angle_deg)
    if not cuts:
        return [poly], set()
    noded = shapely.union_all([poly.boundary, *cuts])
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    cells = [f for f in faces if f.area > 1e-9 * poly.area and poly.contains(f.representative_point())]
    adj = set()
    for i in range(len(cells)):
        for k in range(i + 1, len(cells)):
            if cells[i].intersection(cells[k]).length > 1e-6:
                adj.add((i, k))
    return cells, adj


def make_cell(poly: Polygon, footprint_m: float, overlap: float) -> Cell:
    """A cell swept in its own best direction (shortest flight)."""
    lines = best_length(poly, footprint_m, overlap)
    rows = tuple(ordered(poly, lines))
    return Cell(poly, lines, rows, flight_m(rows))


def _gap(a: Cell, b: Cell) -> float:
    """The shortest jump between a row end of ``a`` and one of ``b``."""
    pa = np.asarray([p for r in a.rows for p in (r.start, r.end)])
    pb = np.asarray([p for r in b.rows for p in (r.start, r.end)])
    i, j = np.unravel_index(np.argmin(((pa[:, None, :] - pb[None, :, :]) ** 2).sum(axis=2)), (len(pa), len(pb)))
    return math.dist(pa[i], pb[j])


def past(deadline: float | None) -> bool:
    """Whether ``deadline`` (a ``time.perf_counter()`` reading; None: none) has passed."""
    return deadline is not None and time.perf_counter() >= deadline


def merge_cells(cells: list[Polygon], adj: set[tuple[int, int]], footprint_m: float,
                overlap: float, deadline: float | None = None) -> list[Cell] | None:
    """Merge adjacent cells, the largest saving first, while the union flies no longer (None if
    ``deadline`` passes first)."""
    groups = {i: frozenset([i]) for i in range(len(cells))}
    memo: dict[frozenset, Cell | None] = {}

    def cell(g: frozenset) -> Cell | None:
        if g not in memo:
            union = shapely.union_all([cells[i] for i in sorted(g)])
            memo[g] = make_cell(union, footprint_m, overlap) if union.geom_type == "Polygon" else None
        return memo[g]

    adj = set(adj)
    while True:
        best = None
        for a, b in sorted(adj):
            if past(deadline):
                return None
            ca, cb, m = cell(groups[a]), cell(groups[b]), cell(groups[a] | groups[b])
            if m is None or ca is None or cb is None:
                continue
            saving = ca.flight_m + cb.flight_m + _gap(ca, cb) - m.flight_m
            if saving >= -1e-6 and (best is None or saving > best[0]):
                best = (saving, a, b)
        if best is None:
            return [cell(groups[i]) for i in sorted(groups)]
        _, a, b = best
        groups[a] = groups[a] | groups.pop(b)
        adj = {tuple(sorted((a if x == b else x, a if y == b else y))) for x, y in adj if {x, y} != {a, b}}


def decomposition_angles(poly: Polygon) -> list[float]:
    """The minimum-width direction, then the edge directions, longest total length first."""
    weight: dict[float, float] = {}
    for ring in [poly.exterior, *poly.interiors]:
        c = np.asarray(ring.coords)
        for p, q in zip(c, c[1:]):
            ln = float(np.hypot(*(q - p)))
            if ln > 1e-9:
                a = round(float(np.degrees(np.arctan2(q[1] - p[1], q[0] - p[0])) % 180.0), 6) % 180.0
                weight[a] = weight.get(a, 0.0) + ln
    first = round(min_width_direction(poly)[0], 6) % 180.0
    rest = [a for a in sorted(weight, key=lambda a: (-weight[a], a)) if a != first]
    return [first, *rest][:MAX_ANGLES]


def cells_sweep(poly: Polygon, footprint_m: float, overlap: float, extend: bool,
                deadline: float | None = None) -> Sweep:
    """``cells``: the decomposition with the shortest flight, cells and rows in a short order; the
    decompositions tried up to ``deadline`` (then ``cut_short``, the best of those finished)."""
    best, best_key, cut = None, None, False
    if len(reflex_vertices(poly)) <= MAX_REFLEX:
        for phi in decomposition_angles(poly):
            if past(deadline):
                cut = True
                break
            cells, adj = decompose(poly, phi)
            if len(cells) < 2:
                continue
            parts = merge_cells(cells, adj, footprint_m, overlap, deadline)
            if parts is None:
                cut = True
                break
            if len(parts) < 2:
                continue
            sweep = assemble(parts, footprint_m, extend)
            key = (round(flight_m(sweep.rows), 6), len(sweep.rows))
            if best_key is None or key < best_key:
                best, best_key = sweep, key
    single = single_sweep(poly, best_length(poly, footprint_m, overlap), footprint_m, extend, "cells")
    if best is None or flight_m(single.rows) <= flight_m(best.rows) + 1e-6:
        best = single  # one cell: no decomposition pays
    return replace(best, cut_short=cut) if cut else best


def apart(rows: list[Row]) -> list[Row]:
    """The rows with every end its own point: where two cells' rows meet at a point of the cut between
    them (a chevron's two arms, swept each its own way, meet on its axis), the later row's end is
    drawn back along the row by ``2 APART_M`` (2 mm: a route could not tell the two ends apart,
    :func:`cppmodel.area.model.distinct_points`; the strip's sliver is 2 mm long)."""
    seen: dict[tuple[int, int], list[tuple[float, float]]] = {}
    out = []
    for r in rows:
        ends = []
        for p, other in ((r.start, r.end), (r.end, r.start)):
            cx, cy = math.floor(p[0] / APART_M), math.floor(p[1] / APART_M)
            near = any(math.dist(p, q) < APART_M for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                       for q in seen.get((cx + dx, cy + dy), ()))
            if near:
                t = 2 * APART_M / math.dist(p, other)
                p = (p[0] + (other[0] - p[0]) * t, p[1] + (other[1] - p[1]) * t)
            ends.append(p)
        for p in ends:
            seen.setdefault((math.floor(p[0] / APART_M), math.floor(p[1] / APART_M)), []).append(p)
        out.append(Row(ends[0], ends[1], r.label) if ends != [r.start, r.end] else r)
    return out


def assemble(parts: list[Cell], footprint_m: float, extend: bool) -> Sweep:
    """One sweep of the cells: each cell's rows contiguous, cells in the order of shortest jumps."""
    blocks = [ordered(p.poly, p.lines, True) if extend else list(p.rows) for p in parts]
    order = order_blocks(blocks)
    rows = apart(flatten(blocks, order))
    cells, first = [], 0
    for i, _ in order:
        ln = parts[i].lines
        cells.append(SweepCell(ln.angle_deg, ln.h_m, ln.n_lines, ln.spacing_m, first, len(blocks[i])))
        first += len(blocks[i])
    big = max(range(len(parts)), key=lambda i: parts[i].poly.area)
    h = sum(c.h_min_m for c in cells)
    n = sum(c.n_rows for c in cells)
    return Sweep(parts[big].lines.angle_deg, h, n, h / n, footprint_m, tuple(rows), "cells", "cells",
                 tuple(cells))
