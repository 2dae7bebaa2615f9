"""Section 2.1 with shapely: footprint (eq 1), sweep direction, row spacing (eq 2), rows.

The area is rotated, in effect, to its minimum-width direction; rows run parallel to
that direction at offsets ``d_l/2 + i*d_l`` from the supporting line on one side, and are
clipped to the area. A row that meets a hole or a bay of a non-convex area splits into
several segments, each flown whole as its own row.

Row order ("across the area"): ``u = (cos a, sin a)`` is the row direction and
``n = (sin a, -cos a)`` its right-hand normal; with eq 2's rule (``calipers``,
``degrees``) rows are sorted by their offset along ``n``, then along ``u``. A row's
``start`` is its end with the smaller coordinate along ``u``. For the paper's islands
this numbers Jinghong's rows A..H and Hongxiu's a..e. The cost-based sweeps of
:mod:`cppmodel.area.sweeps` (non-convex areas, holes) number rows cell by cell, so
that neighbouring indices stay neighbours on the ground.

Nothing here knows about Pyomo: :mod:`cppmodel.graph` turns rows into numbers.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Point as ShPoint, Polygon
from shapely.validation import explain_validity

from cppmodel.area.frame import (Sweep, SweepCell, direction, footprint_width, min_width_direction,
                                 row_count_and_spacing, width_at)
from cppmodel.area.model import Instance, Row
from cppmodel.errors import InputError

__all__ = ["Sweep", "SweepCell", "area_polygon", "covered_fraction", "direction", "footprint_width",
           "generate_rows", "min_width_direction", "row_count_and_spacing", "validate_area", "width_at"]


def area_polygon(inst: Instance) -> Polygon:
    """The instance's area as a shapely polygon (with holes)."""
    if inst.polygon is None:
        raise InputError(f"{inst.path}: key 'area.polygon' is needed here (this instance gives rows only).")
    return Polygon(inst.polygon, list(inst.holes))


def validate_area(inst: Instance) -> None:
    """Reject self-intersecting or degenerate areas, stray holes and targets outside."""
    shell = Polygon(inst.polygon)
    if not shell.is_valid or shell.area <= 1e-9:
        # a bow-tie's signed areas cancel (area 0) although its points span an area:
        # judge degeneracy by the convex hull, so a crossing is reported as a crossing
        degenerate = shell.convex_hull.area <= 1e-9
        why = "it has no area (its points are collinear or repeated)" if degenerate else explain_validity(shell)
        raise InputError(f"{inst.path}: key 'area.polygon' must be a simple polygon; {why}.")
    for i, hole in enumerate(inst.holes):
        hp = Polygon(hole)
        if not hp.is_valid or hp.area <= 1e-9:
            raise InputError(f"{inst.path}: key 'area.holes[{i}]' must be a simple polygon with an area.")
        if not shell.contains(hp):
            raise InputError(f"{inst.path}: key 'area.holes[{i}]' must lie inside area.polygon.")
    poly = area_polygon(inst)
    if not poly.is_valid:
        raise InputError(f"{inst.path}: key 'area.holes' must not overlap one another ({explain_validity(poly)}).")
    for i, t in enumerate(inst.targets):
        if not poly.buffer(1e-6).contains(ShPoint(t.position)):
            raise InputError(f"{inst.path}: key 'targets[{i}].position' {inst.quote(t.position)} must lie inside "
                             "the area (and not in a hole).")


def generate_rows(inst: Instance, deadline: float | None = None) -> Sweep:
    """Rows and turning points of an instance: its ``[[rows]]``, or derived from the area.

    ``options.sweep`` chooses the direction (see :mod:`cppmodel.area.sweeps`):
    ``calipers`` and ``degrees`` are eq 2's minimum-width rule, rows numbered line by
    line; the cost-based modes number them cell by cell. ``deadline`` (a
    ``time.perf_counter()`` reading) stops their search among cell decompositions.
    """
    if inst.rows is not None:
        return _given_rows(inst)
    from cppmodel.area.modes import plan_sweep

    assert inst.sensor is not None
    sweep = plan_sweep(area_polygon(inst), inst.sensor.footprint_m, inst.sensor.overlap, inst.sweep,
                       inst.extend_rows, deadline)
    if not sweep.rows:
        raise InputError(f"{inst.path}: the area yields no rows (is it thinner than a row?).")
    return sweep


def _given_rows(inst: Instance) -> Sweep:
    """Rows given by hand: direction, spacing and width are read off them."""
    rows = inst.rows
    assert rows is not None
    dx, dy = np.subtract(rows[0].end, rows[0].start)
    angle = math.degrees(math.atan2(dy, dx)) % 180.0
    u, n = direction(angle)
    offsets = [float(np.mean([np.dot(r.start, n), np.dot(r.end, n)])) for r in rows]
    lines: list[list[float]] = []  # segments of one line share an offset (to 1 cm)
    for o in sorted(offsets):
        if lines and o - lines[-1][-1] <= 0.01:
            lines[-1].append(o)
        else:
            lines.append([o])
    lines = [float(np.mean(group)) for group in lines]
    gaps = [b - a for a, b in zip(lines, lines[1:])]
    spacing = float(np.mean(gaps)) if gaps else 0.0
    fp = inst.sensor.footprint_m if inst.sensor else None
    # h_min as eq 2 implies: N_l lines of spacing d_l
    return Sweep(angle, spacing * len(lines), len(lines), spacing, fp, rows, "given", "given")


def covered_fraction(poly: Polygon, rows: tuple[Row, ...] | list[Row], footprint_m: float) -> float:
    """Fraction of the area inside the union of the rows' footprint strips (width L)."""
    strips = [LineString([r.start, r.end]).buffer(footprint_m / 2, cap_style="flat") for r in rows]
    covered = shapely.union_all(strips).intersection(poly)
    return float(covered.area / poly.area)
