"""``cppmodel evaluate``: time a given plan with eq 3's rule and check it against the rows.

A plan is ``{"uavs": [{"route": [[x, y], ...]}, ...]}``, UAVs in launch order, routes in
the instance's coordinates. Published tables (the paper's Appendix B) list turning points
only: a route that does not start (end) at the launch point is taken to fly from (back
to) it, and the report says so. Times come from the coordinates as given:
``T_k = t_s ceil(k/O) + (|P0 p1| + sum of legs + |p_last P0|) / v_k``.

The check matches each consecutive pair of turning points to a row within ``tolerance_m``
(published coordinates are rounded, regenerated rows differ by metres): every row must be
flown exactly once and whole.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from cppmodel.errors import InputError
from cppmodel.geometry import generate_rows
from cppmodel.instance import Instance


def read_plan(path: str | Path) -> dict:
    """Read a plan JSON file, or raise one clear InputError."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such plan file.")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc}).") from None
    uavs = data.get("uavs") if isinstance(data, dict) else None
    if not isinstance(uavs, list) or not uavs:
        raise InputError(f"{path}: key 'uavs' must be a non-empty list of {{\"route\": [[x, y], ...]}}.")
    for i, u in enumerate(uavs):
        route = u.get("route") if isinstance(u, dict) else None
        if not isinstance(route, list) or not all(
                isinstance(q, list) and len(q) == 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool)
                                                          and math.isfinite(c) for c in q) for q in route):
            raise InputError(f"{path}: key 'uavs[{i}].route' must be a list of points [x, y] of finite numbers.")
    return data


def evaluate(inst: Instance, data: dict, *, operators: int | None = None, tolerance_m: float = 5.0) -> dict:
    """Times and checks of a plan's routes on ``inst`` (operators default to the instance's)."""
    o = operators or inst.fleet.operators
    if o < 1:
        raise InputError(f"--operators must be a positive integer, got {o}.")
    rows = generate_rows(inst).rows
    launch = inst.launch
    to_local = inst.projector.to_local if inst.projector is not None else (lambda pts: pts)
    speeds = inst.fleet.speeds_m_per_s
    uavs, problems, notes = [], [], []
    flown: dict[int, int] = {}
    if len(data["uavs"]) > len(speeds) and len(set(speeds)) > 1:
        raise InputError(f"the plan has {len(data['uavs'])} UAVs but the fleet lists {len(speeds)} speeds.")
    for k, u in enumerate(data["uavs"], start=1):
        pts = [tuple(map(float, q)) for q in to_local([tuple(q) for q in u["route"]])]
        v = speeds[min(k, len(speeds)) - 1] * 60.0
        if not pts:
            uavs.append({"uav": k, "launch_delay_min": 0.0, "flight_min": 0.0, "time_min": 0.0, "rows": []})
            continue
        if math.dist(pts[0], launch) > tolerance_m:
            pts.insert(0, launch)
            notes.append(f"UAV {k}'s route is taken to fly out from the launch point")
        if math.dist(pts[-1], launch) > tolerance_m:
            pts.append(launch)
            notes.append(f"UAV {k}'s route is taken to fly back to the launch point")
        flight = sum(math.dist(a, b) for a, b in zip(pts, pts[1:])) / v
        delay = inst.fleet.setup_time_min * math.ceil(k / o)
        inner, mine = pts[1:-1], []
        if len(inner) % 2:
            problems.append(f"UAV {k}'s route has an odd number of turning points: not whole rows")
        for a, b in zip(inner[0::2], inner[1::2]):
            hit = None
            for r, row in enumerate(rows):
                if math.dist(a, row.start) <= tolerance_m and math.dist(b, row.end) <= tolerance_m:
                    hit = (r, False)
                elif math.dist(a, row.end) <= tolerance_m and math.dist(b, row.start) <= tolerance_m:
                    hit = (r, True)
                if hit:
                    break
            if hit is None:
                problems.append(f"UAV {k} flies {list(a)} -> {list(b)}, which is no row (tolerance {tolerance_m:g} m)")
                continue
            mine.append(hit)
            flown[hit[0]] = flown.get(hit[0], 0) + 1
        lim = inst.fleet.max_flight_time_min
        if lim is not None and flight > lim + 1e-9:
            problems.append(f"UAV {k} flies {flight:.3f} min, over max_flight_time_min = {lim:g}")
        uavs.append({"uav": k, "launch_delay_min": delay, "flight_min": flight, "time_min": flight + delay,
                     "rows": [r for r, _ in mine], "reversed": [rv for _, rv in mine]})
    for r in range(len(rows)):
        if flown.get(r, 0) != 1:
            problems.append(f"row {r} is flown {flown.get(r, 0)} times")
    return {"instance": inst.name, "operators": o, "makespan_min": max(u["time_min"] for u in uavs),
            "valid": not problems, "problems": problems, "notes": notes, "uavs": uavs}
