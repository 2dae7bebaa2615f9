"""A peer for the sweep benchmark: Fields2Cover's brute-force swath angle, reimplemented.

Fields2Cover (C++, BSD-3; ``f2c::sg::BruteForce`` with the ``NSwath`` objective) tries
every angle at a fixed step, generates parallel swaths across the field at that angle,
clips them to the field and keeps the angle with the fewest swaths (the first such
angle). Fields2Cover itself is C++ with GDAL/OR-tools dependencies and no Python wheel
that installs here, so this is a plain shapely reimplementation, written from its
description and independent of cppmodel's own code:

- angles ``0, 1, ..., 179`` degrees (``step_deg``; 180..359 give the same lines);
- swaths at that angle spaced as eq 2 spaces cppmodel's rows -- ``N = ceil(h / (L (1 - c)))``
  lines at ``d/2 + i d``, ``d = h / N``, ``h`` the field's width across them -- so that the
  comparison is about the angle and the decomposition, not the spacing rule (Fields2Cover's
  own ``getSwathsDistribution`` spaces swaths by the operating width from one side);
- each swath clipped to the field (holes included), each piece of it counted as a swath;
- the angle with the fewest swaths, ties broken by the shortest total swath length.

Benchmark-only: cppmodel does not import it.
"""

from __future__ import annotations

import math

import shapely
import shapely.affinity
from shapely.geometry import LineString, Polygon


def swaths_at(poly: Polygon, angle_deg: float, footprint_m: float, overlap: float) -> list[LineString]:
    """The swaths at ``angle_deg`` (degrees from the x axis), clipped to ``poly``."""
    rot = shapely.affinity.rotate(poly, -angle_deg, origin=(0.0, 0.0))
    minx, miny, maxx, maxy = rot.bounds
    h = maxy - miny
    n = max(1, math.ceil(h / (footprint_m * (1.0 - overlap)) - 1e-12))
    d = h / n
    out = []
    for i in range(n):
        y = miny + d / 2 + i * d
        clipped = rot.intersection(LineString([(minx - 1.0, y), (maxx + 1.0, y)]))
        for part in shapely.get_parts(shapely.get_parts(clipped)):
            if part.geom_type == "LineString" and part.length > 1e-6:
                out.append(shapely.affinity.rotate(part, angle_deg, origin=(0.0, 0.0)))
    return out


def min_swaths(poly: Polygon, footprint_m: float, overlap: float, step_deg: float = 1.0) -> dict:
    """Fields2Cover-style brute force: the angle with the fewest swaths, then the shortest.

    Returns
    -------
    dict
        ``angle_deg``, ``swaths`` (count), ``length_m`` (total swath length).
    """
    best = None
    for k in range(int(round(180.0 / step_deg))):
        a = k * step_deg
        sw = swaths_at(poly, a, footprint_m, overlap)
        key = (len(sw), round(sum(s.length for s in sw), 6))
        if best is None or key < best[0]:
            best = (key, a)
    (count, length), angle = best
    return {"angle_deg": angle, "swaths": count, "length_m": length}
