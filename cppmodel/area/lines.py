"""Eq 2's sweep lines at one angle, clipped to an area: the raw material of every sweep.

``u = (cos a, sin a)`` is the row direction and ``n = (sin a, -cos a)`` its right-hand
normal (:func:`cppmodel.area.geometry.direction`). Line ``j`` lies at offset
``offsets[j] = p_min + d_l/2 + j d_l`` along ``n`` (``p_min`` the area's lowest offset);
where it crosses the area it is cut into segments, each flown whole as a row.

Nothing here chooses an angle: :mod:`cppmodel.area.sweeps` does, from these lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Polygon, box

from cppmodel.area.frame import direction, row_count_and_spacing, width_at
from cppmodel.area.model import Point, Row

MIN_SEGMENT_M = 1e-6  # a line that only grazes the boundary gives no row


@dataclass(frozen=True)
class Lines:
    """Eq 2's lines at one angle, clipped to an area.

    ``spans[j]`` lists the segments of line ``j`` as ``(ta, tb)``, coordinates along
    ``u`` with ``ta < tb``, sorted; ``ends[j]`` their end points as GEOS computed them
    (the end lower along ``u`` first).
    """

    angle_deg: float
    h_m: float
    spacing_m: float
    offsets: tuple[float, ...]
    spans: tuple[tuple[tuple[float, float], ...], ...]
    ends: tuple[tuple[tuple[Point, Point], ...], ...]

    @property
    def n_lines(self) -> int:
        return len(self.offsets)

    @property
    def n_segments(self) -> int:
        return sum(len(s) for s in self.spans)

    @property
    def length_m(self) -> float:
        return float(sum(tb - ta for s in self.spans for ta, tb in s))

    def keys(self) -> list[tuple[int, int]]:
        """Every segment as ``(line, index along the line)``, line by line."""
        return [(j, k) for j, s in enumerate(self.spans) for k in range(len(s))]


def _pieces(geom) -> list[LineString]:
    if geom.is_empty:
        return []
    if isinstance(geom, LineString):
        return [geom]
    return [p for g in getattr(geom, "geoms", []) for p in _pieces(g)]


def line_offsets(poly: Polygon, angle_deg: float, footprint_m: float, overlap: float, h_m: float | None = None
                 ) -> tuple[np.ndarray, np.ndarray, float, float, list[float]]:
    """Eq 2 at ``angle_deg``: ``u``, ``n``, the width ``h_m`` (default: on the convex hull), ``d_l``
    and the lines' offsets ``p_min + d_l/2 + j d_l``."""
    u, n = direction(angle_deg)
    if h_m is None:
        h_m = width_at(np.asarray(poly.convex_hull.exterior.coords)[:-1], angle_deg)
    n_lines, d = row_count_and_spacing(h_m, footprint_m, overlap)
    pmin = float((np.asarray(poly.exterior.coords) @ n).min())
    return u, n, h_m, d, [pmin + d / 2 + i * d for i in range(n_lines)]


def sweep_lines(poly: Polygon, angle_deg: float, footprint_m: float, overlap: float,
                h_m: float | None = None) -> Lines:
    """Eq 2 at ``angle_deg``: ``N_l`` lines at ``d_l/2 + i d_l`` across ``poly``, clipped to it.

    Parameters
    ----------
    poly : Polygon
        The area (holes included).
    angle_deg : float
        The rows' direction, degrees counter-clockwise from the x axis.
    footprint_m, overlap : float
        Eq 2's ``L`` and ``c``.
    h_m : float, optional
        The width across the lines (default: measured on the convex hull).
    """
    u, n, h_m, d, offsets = line_offsets(poly, angle_deg, footprint_m, overlap, h_m)
    along = np.asarray(poly.exterior.coords) @ u
    t0, t1 = float(along.min()) - 1.0, float(along.max()) + 1.0
    lines = shapely.linestrings([[tuple(o * n + t0 * u), tuple(o * n + t1 * u)] for o in offsets])
    spans, ends = [], []
    for clipped in shapely.intersection(lines, poly):
        found = []
        for seg in _pieces(clipped):
            c = np.asarray(seg.coords)
            ts = c @ u
            if float(ts.max() - ts.min()) > MIN_SEGMENT_M:
                a, b = c[int(ts.argmin())], c[int(ts.argmax())]
                found.append(((float(ts.min()), float(ts.max())),
                              ((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))))
        found.sort(key=lambda f: f[0][0])
        spans.append(tuple(f[0] for f in found))
        ends.append(tuple(f[1] for f in found))
    return Lines(float(angle_deg), float(h_m), d, tuple(offsets), tuple(spans), tuple(ends))


def line_rows(poly: Polygon, lines: Lines, extend: bool,
              order: list[tuple[int, int]] | None = None) -> list[Row]:
    """The rows of ``lines``, line by line along ``u`` (or in ``order``, ``[(j, k), ...]``).

    With ``extend`` (``options.extend_rows``) each row is stretched so that its strip
    covers the parts of its band (``|n.p - o_j| <= d_l/2``) that it meets; a part of the
    band that meets no segment of its line (the tip of an arm across a bay) gets a row
    of its own at the line's offset, flown right after the segment nearest to it.
    """
    u, n = direction(lines.angle_deg)
    bands: dict[int, list] = {}
    rows = []
    for j, k in (order if order is not None else lines.keys()):
        if not extend:
            rows.append(Row(*lines.ends[j][k]))
            continue
        if j not in bands:
            bands[j] = band_spans(poly, lines, j)
        o = lines.offsets[j]
        for ta, tb in bands[j][k]:
            rows.append(Row(tuple(map(float, o * n + ta * u)), tuple(map(float, o * n + tb * u))))
    return rows


def band_spans(poly: Polygon, lines: Lines, j: int) -> list[list[tuple[float, float]]]:
    """For each segment of line ``j``: its extended span, then the spans of the orphan band parts
    nearest to it (parts of the band that meet no segment of the line).

    A part of the band that meets several segments (it runs around a hole, or a bay, that cuts
    the line) is covered only by flying across the gap between them: those segments become one
    row (with any segment between them), listed with the first of them, and the others list
    nothing (stretched each to the part's span, they would be the same row twice)."""
    u, n = direction(lines.angle_deg)
    o, d = lines.offsets[j], lines.spacing_m
    local = shapely.affinity.affine_transform(poly, [u[0], u[1], n[0], n[1], 0.0, 0.0])
    minx, _, maxx, _ = local.bounds
    band = local.intersection(box(minx - 1, o - d / 2, maxx + 1, o + d / 2))
    spans = [[list(s)] for s in lines.spans[j]]
    head = list(range(len(spans)))  # the first segment of the row each segment is flown in

    def first(k: int) -> int:
        while head[k] != k:
            k = head[k]
        return k

    orphans = []
    for piece in getattr(band, "geoms", [band]):
        if piece.is_empty or piece.area <= 0:
            continue
        bx0, _, bx1, _ = piece.bounds
        touching = [k for k, (ta, tb) in enumerate(lines.spans[j])
                    if piece.distance(LineString([(ta, o), (tb, o)])) <= 1e-6]
        for k in touching:
            spans[k][0] = [min(spans[k][0][0], bx0), max(spans[k][0][1], bx1)]
        for k in range(touching[0] + 1, touching[-1] + 1) if touching else ():  # and every segment between
            a, b = first(touching[0]), first(k)
            head[max(a, b)] = min(a, b)
        if not touching and spans:
            orphans.append((min(range(len(spans)), key=lambda k: max(lines.spans[j][k][0] - bx1,
                                                                     bx0 - lines.spans[j][k][1])), [bx0, bx1]))
    for k in range(len(spans)):
        r = first(k)
        if r != k:
            spans[r][0] = [min(spans[r][0][0], spans[k][0][0]), max(spans[r][0][1], spans[k][0][1])]
            spans[k] = []
    for k, span in orphans:
        spans[first(k)].append(span)
    return [[(float(a), float(b)) for a, b in sp] for sp in spans]
