"""How big an instance will be, known before any row is made: absurd inputs fail in milliseconds.

A footprint of 1 mm or an overlap of 0.999999 over a kilometre-wide island asks for
millions of rows; an area 1e12 m wide for more. Eq 2's count of sweep lines,
``N_l = ceil(h_min / (L (1 - c)))``, needs only the area's minimum width (its convex hull),
so it is checked against ``[limits] max_rows`` before shapely clips a single line.
A non-convex area may split a line into several rows; each line can cross the boundary
at most once per pair of polygon edges, which bounds the segments too.
"""

from __future__ import annotations

import math

from cppmodel.area.model import Instance
from cppmodel.errors import InputError


def estimated_lines(inst: Instance) -> int | None:
    """Eq 2's number of sweep lines, from the area's minimum width (None for hand-given rows)."""
    if inst.rows is not None or inst.polygon is None or inst.sensor is None:
        return None
    from cppmodel.area.geometry import area_polygon, min_width_direction

    _, h_min = min_width_direction(area_polygon(inst), "calipers")
    step = inst.sensor.footprint_m * (1.0 - inst.sensor.overlap)
    if not (step > 0 and math.isfinite(h_min / step)):
        return math.inf
    return max(1, math.ceil(h_min / step - 1e-12))


def check_size(inst: Instance, max_rows: int) -> None:
    """Refuse an instance whose rows would exceed ``max_rows``, naming the keys that cause it."""
    n = estimated_lines(inst)
    if n is None or n <= max_rows:
        return
    s = inst.sensor
    raise InputError(
        f"{inst.path}: the area is {n:,.0f} rows wide at footprint_m = {s.footprint_m:g} and overlap = "
        f"{s.overlap:g} (eq 2), more than [limits] max_rows = {max_rows:,}; check sensor.footprint_m, "
        "sensor.overlap and the area's units, or raise the limit in the config.")


def check_dense(n_rows: int, uavs: int, method: str, max_mb: int) -> None:
    """Refuse a method that holds (M, N, N) time matrices when they would exceed ``max_mb``."""
    n = 2 * n_rows + 1
    need = uavs * n * n * 8 * 2 / 2 ** 20  # times and distances, float64
    if need > max_mb:
        raise InputError(
            f"method {method} holds {uavs} x {n} x {n} time matrices, about {need:,.0f} MB for {n_rows} rows, "
            f"more than [limits] max_dense_mb = {max_mb:,}; use method fast, serpentine or auto, or raise the limit.")
