"""Section 2.1 with shapely: footprint (eq 1), sweep direction, row spacing (eq 2), rows.

The area is rotated, in effect, to its minimum-width direction; rows run parallel to
that direction at offsets ``d_l/2 + i*d_l`` from the supporting line on one side, and are
clipped to the area. A row that meets a hole or a bay of a non-convex area splits into
several segments, each flown whole as its own row.

Row order ("across the area"): ``u = (cos a, sin a)`` is the row direction and
``n = (sin a, -cos a)`` its right-hand normal; rows are sorted by their offset along
``n``, then along ``u``. A row's ``start`` is its end with the smaller coordinate along
``u``. For the paper's islands this numbers Jinghong's rows A..H and Hongxiu's a..e.

Nothing here knows about Pyomo: :mod:`cppmodel.graph` turns rows into numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Point as ShPoint, Polygon, box
from shapely.validation import explain_validity

from cppmodel.errors import InputError
from cppmodel.area.model import Instance, Row


def footprint_width(altitude_m: float, sensor_width_mm: float, focal_length_mm: float) -> float:
    """Eq 1: ``L = H * a / b`` (similar triangles), metres."""
    return altitude_m * sensor_width_mm / focal_length_mm


def row_count_and_spacing(h_min: float, footprint_m: float, overlap: float) -> tuple[int, float]:
    """Eq 2: ``N_l = ceil(h_min / (L (1 - c)))`` and ``d_l = h_min / N_l``."""
    n = max(1, math.ceil(h_min / (footprint_m * (1.0 - overlap)) - 1e-12))
    return n, h_min / n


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
            raise InputError(
                f"{inst.path}: key 'targets[{i}].position' {list(t.position)} must lie inside the area (and not in a hole)."
            )


def _direction(angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    a = math.radians(angle_deg)
    return np.array([math.cos(a), math.sin(a)]), np.array([math.sin(a), -math.cos(a)])


def width_at(points: np.ndarray, angle_deg: float) -> float:
    """The area's extent across rows that run at ``angle_deg``."""
    _, n = _direction(angle_deg)
    p = points @ n
    return float(p.max() - p.min())


def min_width_direction(poly: Polygon, method: str = "calipers") -> tuple[float, float]:
    """The rows' direction (degrees in [0, 180)) and ``h_min``, the width across them.

    ``calipers``: exact; the minimum width of a polygon is attained with one convex-hull
    edge flush against a supporting line, so every hull edge is tried (rotating calipers).
    ``degrees``: whole degrees 0..179, as the paper's authors appear to have searched.
    """
    hull = np.asarray(poly.convex_hull.exterior.coords)[:-1]
    if method == "degrees":
        best = min(range(180), key=lambda d: (width_at(hull, d), d))
        return float(best), width_at(hull, best)
    if method != "calipers":
        raise InputError(f"sweep method must be 'calipers' or 'degrees', got {method!r}.")
    best_w, best_a = math.inf, 0.0
    for p, q in zip(hull, np.roll(hull, -1, axis=0)):
        e = q - p
        if np.hypot(*e) < 1e-12:
            continue
        ang = math.degrees(math.atan2(e[1], e[0])) % 180.0
        w = width_at(hull, ang)
        if w < best_w - 1e-9:
            best_w, best_a = w, ang
    if best_a >= 180.0 - 1e-12:
        best_a = 0.0
    return best_a, best_w


@dataclass(frozen=True)
class Sweep:
    """The outcome of section 2.1: direction, width, row count and spacing, the rows."""

    sweep_angle_deg: float
    h_min_m: float
    n_rows: int                  # N_l of eq 2: sweep lines across the area
    spacing_m: float
    footprint_m: float | None
    rows: tuple[Row, ...]        # the segments flown whole (more than N_l where lines split)

    def to_dict(self) -> dict:
        return {
            "sweep_angle_deg": self.sweep_angle_deg,
            "h_min_m": self.h_min_m,
            "n_rows": self.n_rows,
            "n_segments": len(self.rows),
            "spacing_m": self.spacing_m,
            "footprint_m": self.footprint_m,
        }


def _segments(geom) -> list[LineString]:
    if geom.is_empty:
        return []
    if isinstance(geom, LineString):
        return [geom]
    out = []
    for g in getattr(geom, "geoms", []):
        out.extend(_segments(g))
    return out


def generate_rows(inst: Instance) -> Sweep:
    """Rows and turning points of an instance: its ``[[rows]]``, or derived from the area."""
    if inst.rows is not None:
        return _given_rows(inst)
    poly = area_polygon(inst)
    angle, h_min = min_width_direction(poly, inst.sweep)
    assert inst.sensor is not None
    n_lines, d = row_count_and_spacing(h_min, inst.sensor.footprint_m, inst.sensor.overlap)
    u, n = _direction(angle)
    pts = np.asarray(poly.exterior.coords)
    pmin = float((pts @ n).min())
    along = pts @ u
    t0, t1 = float(along.min()) - 1.0, float(along.max()) + 1.0
    rows: list[Row] = []
    for i in range(n_lines):
        o = pmin + d / 2 + i * d
        line = LineString([tuple(o * n + t0 * u), tuple(o * n + t1 * u)])
        segs = []
        for seg in _segments(poly.intersection(line)):
            c = np.asarray(seg.coords)
            ts = c @ u
            a, b = c[int(ts.argmin())], c[int(ts.argmax())]
            if float(ts.max() - ts.min()) > 1e-6:
                segs.append((float(ts.min()), float(ts.max()), a, b))
        segs.sort(key=lambda s: s[0])
        for ta, tb, a, b in segs:
            if inst.extend_rows:
                ta, tb = _extended_span(poly, n, u, o, d, ta, tb)
                a, b = o * n + ta * u, o * n + tb * u
            rows.append(Row((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    if not rows:
        raise InputError(f"{inst.path}: the area yields no rows (is it thinner than a row?).")
    return Sweep(angle, h_min, n_lines, d, inst.sensor.footprint_m, tuple(rows))


def _extended_span(poly: Polygon, n, u, o, d, ta, tb) -> tuple[float, float]:
    """Stretch a row so that its strip covers the part of its band of width ``d`` it meets."""
    # the band |n.p - o| <= d/2, as a polygon in the rotated frame
    rot = np.array([u, n])  # rows: coordinates along u and along n
    local = shapely.affinity.affine_transform(poly, [rot[0, 0], rot[0, 1], rot[1, 0], rot[1, 1], 0, 0])
    minx, _, maxx, _ = local.bounds
    band = local.intersection(box(minx - 1, o - d / 2, maxx + 1, o + d / 2))
    seg = LineString([(ta, o), (tb, o)])
    lo, hi = ta, tb
    for piece in getattr(band, "geoms", [band]):
        if piece.is_empty or piece.area <= 0 or piece.distance(seg) > 1e-6:
            continue
        bx0, _, bx1, _ = piece.bounds
        lo, hi = min(lo, bx0), max(hi, bx1)
    return lo, hi


def _given_rows(inst: Instance) -> Sweep:
    """Rows given by hand: direction, spacing and width are read off them."""
    rows = inst.rows
    assert rows is not None
    dx, dy = np.subtract(rows[0].end, rows[0].start)
    angle = math.degrees(math.atan2(dy, dx)) % 180.0
    u, n = _direction(angle)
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
    return Sweep(angle, spacing * len(lines), len(lines), spacing, fp, rows)


def covered_fraction(poly: Polygon, rows: tuple[Row, ...] | list[Row], footprint_m: float) -> float:
    """Fraction of the area inside the union of the rows' footprint strips (width L)."""
    strips = [LineString([r.start, r.end]).buffer(footprint_m / 2, cap_style="flat") for r in rows]
    covered = shapely.union_all(strips).intersection(poly)
    return float(covered.area / poly.area)
