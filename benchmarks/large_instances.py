"""Seeded instances for ``bench_large.py``: 20 to 10,000 rows, convex, concave, holes, strips.

Every instance is synthetic and says so (``synthetic = true`` and a ``source`` line).
Areas are cut by parallel lines 150 m apart (a 187.5 m footprint with 20 % overlap) into
explicit ``[[rows]]``, one row per segment a line makes with the area, so the row count
stays what the suite asks for whatever the area's shape: rows run along x, the area is
``rows x 150 m`` tall and 2-5 km wide (the longer side across the rows, as in a coastal
or corridor survey; the paper's minimum-width rule would instead give few very long
rows). The ``square`` family keeps the paper's rule: an ``[area]`` with a ``[sensor]``,
rows from :func:`cppmodel.area.geometry.generate_rows`.

Fleets: 12.5 m/s, 2 min setup, O = 2 operators (1 for 2 UAVs); launch points off a
corner of the area, or beside its middle (``mid``). Optional: targets (``t``), a wind
(``w``), heterogeneous speeds (``v``), a flight limit (``e``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, MultiPoint, Point, Polygon

SPACING = 150.0


@dataclass(frozen=True)
class Spec:
    """One suite instance: family, target rows, UAVs, seed and options."""

    family: str
    rows: int
    uavs: int
    seed: int = 0
    launch: str = "corner"
    targets: int = 0
    wind: bool = False
    speeds: bool = False
    endurance: float | None = None

    @property
    def name(self) -> str:
        tags = (("mid", self.launch == "mid"), (f"t{self.targets}", self.targets), ("w", self.wind),
                ("v", self.speeds), (f"e{self.endurance or 0:g}", self.endurance))
        extra = "".join(f"-{t}" for t, on in tags if on)
        return f"{self.family}-{self.rows}r-{self.uavs}u-s{self.seed}{extra}"


def _convex(rng, width: float, height: float) -> Polygon:
    pts = [(rng.uniform(0, width), rng.uniform(0, height)) for _ in range(10)]
    pts += [(rng.uniform(0, width), 0.0), (rng.uniform(0, width), height),
            (0.0, rng.uniform(0, height)), (width, rng.uniform(0, height))]
    return MultiPoint(pts).convex_hull


def _concave(rng, width: float, height: float) -> Polygon:
    """A comb: a base along the bottom and 2-4 teeth of random heights up y (lines cross every tooth)."""
    teeth = int(rng.integers(2, 5))
    pitch = width / teeth
    base = height * rng.uniform(0.1, 0.3)
    ring = [(0.0, 0.0), (width, 0.0)]
    for i in range(teeth - 1, -1, -1):
        x0, x1 = i * pitch, i * pitch + pitch * rng.uniform(0.45, 0.7)
        top = height * (1.0 if i == 0 else rng.uniform(0.6, 1.0))
        ring += [(x1, base) if i < teeth - 1 else (x1, base), (x1, top), (x0, top), (x0, base)]
    ring[-1] = (0.0, ring[-2][1])
    return Polygon(ring).buffer(0)


def _holes(rng, width: float, height: float) -> Polygon:
    outer = _convex(rng, width, height)
    holes = []
    for _ in range(max(1, min(6, int(height / 3000)))):
        c = Point(rng.uniform(0.25, 0.75) * width, rng.uniform(0.1, 0.9) * height)
        hole = c.buffer(1.0).exterior.coords
        rx, ry = width * rng.uniform(0.05, 0.15), min(height * 0.1, width * 0.3) * rng.uniform(0.5, 1.0)
        ring = [(c.x + (x - c.x) * rx, c.y + (y - c.y) * ry) for x, y in hole]
        if all(Polygon(ring).disjoint(Polygon(h)) for h in holes) and outer.contains(Polygon(ring)):
            holes.append(ring)
    return Polygon(outer.exterior.coords, holes)


def _strip(rng, width: float, height: float) -> Polygon:
    """A wavy corridor 400-800 m wide running up y (short rows across it)."""
    ys = np.linspace(0, height, 64)
    w = rng.uniform(400, 800)
    amp, per = rng.uniform(300, 1500), rng.uniform(3000, 20000)
    xc = amp * np.sin(2 * math.pi * ys / per + rng.uniform(0, 6.28))
    left = [(float(x - w / 2), float(y)) for x, y in zip(xc, ys)]
    right = [(float(x + w / 2), float(y)) for x, y in zip(xc, ys)]
    return Polygon(left + right[::-1])


SHAPES = {"convex": _convex, "concave": _concave, "holes": _holes, "strip": _strip}


def cut_rows(poly: Polygon, lines: int) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The segments of ``lines`` horizontal lines, 150 m apart from y = 75 m, inside ``poly``."""
    x0, _, x1, _ = poly.bounds
    rows = []
    for i in range(lines):
        y = SPACING / 2 + i * SPACING
        seg = poly.intersection(LineString([(x0 - 1, y), (x1 + 1, y)]))
        parts = [seg] if seg.geom_type == "LineString" else list(getattr(seg, "geoms", []))
        for p in sorted((p for p in parts if p.geom_type == "LineString" and p.length > 1.0),
                        key=lambda p: p.bounds[0]):
            a, b = sorted(p.coords, key=lambda c: c[0])[0], sorted(p.coords, key=lambda c: c[0])[-1]
            rows.append(((round(a[0], 3), y), (round(b[0], 3), y)))
    return rows


def _lines_for(spec: Spec, rng) -> tuple[Polygon, int]:
    """A polygon whose cut gives about ``spec.rows`` rows, and its line count."""
    width = rng.uniform(2000, 5000)
    lines = spec.rows
    for _ in range(6):
        height = lines * SPACING
        poly = SHAPES[spec.family](np.random.default_rng(spec.seed * 7919 + spec.rows), width, height)
        got = len(cut_rows(poly, lines))
        if abs(got - spec.rows) <= max(1, spec.rows // 50):
            break
        lines = max(1, round(lines * spec.rows / max(got, 1)))
    return poly, lines


def instance_dict(spec: Spec) -> dict:
    """The instance (TOML's dict form) of a suite entry."""
    rng = np.random.default_rng(spec.seed * 104729 + spec.rows * 31 + spec.uavs)
    fleet = {"uavs": spec.uavs, "operators": 1 if spec.uavs <= 2 else 2, "setup_time_min": 2.0,
             "speed_m_per_s": [float(round(v, 2)) for v in rng.uniform(10, 15, spec.uavs)] if spec.speeds else 12.5}
    if spec.endurance is not None:
        fleet["max_flight_time_min"] = spec.endurance
    data = {"name": spec.name, "synthetic": True, "fleet": fleet,
            "source": f"synthetic: bench_large {spec.family} area, seed {spec.seed}, 150 m row spacing"}
    if spec.family == "square":
        side = spec.rows * SPACING
        poly = _convex(rng, side, side)
        data["area"] = {"polygon": [list(map(float, c)) for c in list(poly.exterior.coords)[:-1]]}
        data["sensor"] = {"footprint_m": SPACING / 0.8, "overlap": 0.2}
    else:
        poly, lines = _lines_for(spec, rng)
        data["rows"] = [{"start": list(a), "end": list(b)} for a, b in cut_rows(poly, lines)]
    x0, y0, x1, y1 = poly.bounds
    data["launch"] = [x0 - 300.0, y0 - 300.0] if spec.launch == "corner" else [x0 - 300.0, (y0 + y1) / 2]
    if spec.targets:
        data["targets"] = _targets(poly, spec.targets, rng)
    if spec.wind:
        data["wind"] = {"speed_m_per_s": 3.0, "from_deg": 45.0}
    return data


def _targets(poly: Polygon, n: int, rng) -> list[dict]:
    x0, y0, x1, y1 = poly.bounds
    out = []
    while len(out) < n:
        p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        if poly.contains(Point(p)):
            out.append({"name": f"target {len(out) + 1}", "position": [round(p[0], 2), round(p[1], 2)],
                        "priority": len(out) + 1})
    return out


def toml_text(data: dict) -> str:
    """A TOML document of an instance dict (numbers, strings, lists, tables, arrays of tables)."""
    def val(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        return "[" + ", ".join(val(x) for x in v) + "]"

    plain = [f"{k} = {val(v)}" for k, v in data.items() if not isinstance(v, (dict, list)) or
             (isinstance(v, list) and not (v and isinstance(v[0], dict)))]
    out = plain[:]
    for k, v in data.items():
        if isinstance(v, dict):
            out += ["", f"[{k}]"] + [f"{a} = {val(b)}" for a, b in v.items()]
    for k, v in data.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                out += ["", f"[[{k}]]"] + [f"{a} = {val(b)}" for a, b in item.items()]
    return "\n".join(out) + "\n"


def suite(max_rows: int = 10_000) -> list[Spec]:
    """The benchmark suite, smallest first."""
    specs = [Spec("convex", 20, 2), Spec("convex", 20, 4), Spec("square", 20, 4), Spec("concave", 24, 4),
             Spec("convex", 20, 4, launch="mid"), Spec("convex", 20, 6, endurance=19.0),
             Spec("convex", 20, 3, wind=True, speeds=True), Spec("convex", 20, 4, targets=3),
             Spec("convex", 50, 4), Spec("convex", 50, 10), Spec("holes", 50, 6), Spec("strip", 50, 6),
             Spec("convex", 100, 10), Spec("concave", 100, 6), Spec("holes", 100, 10), Spec("strip", 100, 10),
             Spec("convex", 100, 10, wind=True), Spec("convex", 100, 6, targets=5),
             Spec("convex", 300, 10), Spec("holes", 300, 10), Spec("strip", 300, 8),
             Spec("convex", 1000, 10), Spec("concave", 1000, 10), Spec("strip", 1000, 10),
             Spec("convex", 1000, 10, targets=10),
             Spec("convex", 3000, 20), Spec("convex", 10_000, 20), Spec("holes", 10_000, 20)]
    return [s for s in specs if s.rows <= max_rows]
