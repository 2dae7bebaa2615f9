"""Plan files: the one reader of plan JSON, its checksum, and the check before a plan is flown.

A plan written by ``cppmodel solve`` carries what is needed to check it without the
instance: the launch point, the rows (``row_segments``), each UAV's speed, the launch
rule, the flight limit, the wind and the frame (``crs``, ``local_crs``), plus
``plan_sha256``, a checksum of everything else. :func:`verify_plan` refuses a plan whose
status has no routes, whose checksum does not match (it was edited), or that fails the
independent checker when rebuilt from its own numbers: a mission file is only ever
written from a plan that passes.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

from cppmodel.errors import InputError
from cppmodel.graph import build_graph
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.plan import Plan, UavRoute
from cppmodel.tables import require_file

CHECKSUM_KEY = "plan_sha256"
TOL_M, TOL_MIN = 0.01, 1e-5  # a written plan's coordinates and times are rounded


def read_plan(path: str | Path) -> dict:
    """Read a plan JSON file (routes checked for shape), or raise one clear InputError."""
    p = require_file(path, "plan", "a plan JSON file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc}).") from None
    uavs = data.get("uavs") if isinstance(data, dict) else None
    if uavs == [] and data.get("status") in ("infeasible", "no_solution"):
        return data  # solve's plan without routes: exports and evaluate refuse it by its status (exit 1)
    if not isinstance(uavs, list) or not uavs:
        raise InputError(f"{path}: key 'uavs' must be a non-empty list of {{\"route\": [[x, y], ...]}}.")
    for i, u in enumerate(uavs):
        route = u.get("route") if isinstance(u, dict) else None
        if not isinstance(route, list) or not all(_is_point(q) for q in route):
            raise InputError(f"{path}: key 'uavs[{i}].route' must be a list of points [x, y] of finite numbers.")
    return data


def _is_point(q: Any) -> bool:
    return (isinstance(q, list) and len(q) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in q))


def plan_checksum(d: dict) -> str:
    """sha256 of the plan's canonical JSON, without the checksum itself."""
    body = {k: v for k, v in d.items() if k != CHECKSUM_KEY}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def with_checksum(d: dict) -> dict:
    """The plan dict with its ``plan_sha256``."""
    return {**d, CHECKSUM_KEY: plan_checksum(d)}


def file_sha256(path: str | Path) -> str | None:
    """sha256 of a file's bytes (None when it cannot be read)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def area_sha256(path: str | Path) -> str | None:
    """sha256 of an area file and, for a Shapefile, its sidecars (a new ``.prj`` moves the area too);
    None when one cannot be read."""
    from cppmodel.area.vector import area_files

    h = hashlib.sha256()
    for f in area_files(path):
        sha = file_sha256(f)
        if sha is None:
            return None
        h.update(f"{f.suffix.lower()}:{sha}\n".encode("utf-8"))
    return h.hexdigest()


def verify_plan(d: dict) -> list[str]:
    """Why the plan ``d`` must not be flown (empty when it may be)."""
    status = d.get("status")
    if status not in ("optimal", "feasible"):
        return [f"its status is {status!r}, so it has no routes to fly"]
    want = d.get(CHECKSUM_KEY)
    if not want:
        return [f"it carries no {CHECKSUM_KEY}: only plans written by `cppmodel solve` can be flown; solve again"]
    try:
        if plan_checksum(d) != want:
            return ["it was changed after cppmodel wrote it (its plan_sha256 does not match its contents); "
                    "solve the instance again"]
        sha = d.get("instance_sha256")
        path = d.get("instance_file")
        if sha and path and Path(path).is_file() and file_sha256(path) != sha:
            return [f"its instance file {path} changed after the plan was made; solve it again"]
        sha, path = d.get("area_file_sha256"), d.get("area_file")  # the [area] file the polygon came from
        if sha and path and Path(path).is_file() and area_sha256(path) != sha:
            return [f"its area file {path} changed after the plan was made (the rows came from it); solve again"]
        graph, plan = _rebuild(d)
        return plan_problems(plan, graph, tol_m=TOL_M, tol_min=TOL_MIN)
    except (KeyError, TypeError, ValueError, IndexError, ArithmeticError) as exc:
        return [f"it lacks what is needed to check it ({type(exc).__name__}: {exc}); solve the instance again"]


def _rebuild(d: dict):
    """The graph and the plan of a plan dict, in its planning frame."""
    local = plan_to_local(d)
    rows = [(local([s["start"]])[0], local([s["end"]])[0]) for s in d["row_segments"]]
    uavs = d["uavs"]
    speeds = [_number(u["speed_m_per_s"], "speed_m_per_s", lo=0.0) for u in uavs]
    if isinstance(d["operators"], bool) or not isinstance(d["operators"], int) or d["operators"] < 1:
        raise ValueError(f"operators must be a positive integer, got {d['operators']!r}")
    if _number(d["setup_time_min"], "setup_time_min") < 0:
        raise ValueError(f"setup_time_min must be at least 0, got {d['setup_time_min']!r}")
    for key in ("max_flight_time_min", "battery_swap_min"):
        if d.get(key) is not None and _number(d[key], key) < 0:
            raise ValueError(f"{key} must be at least 0, got {d[key]!r}")
    for c in list(d.get("wind_m_per_s") or ()) + list(d["launch"]):
        _number(c, "wind_m_per_s and launch")
    graph = build_graph(local([d["launch"]])[0], rows, speeds_m_per_s=speeds,
                        setup_time_min=float(d["setup_time_min"]), operators=int(d["operators"]),
                        max_flight_time_min=d.get("max_flight_time_min"),
                        wind_m_per_s=tuple(d.get("wind_m_per_s") or (0.0, 0.0)),
                        battery_swap_min=d.get("battery_swap_min"))
    routes = tuple(UavRoute(int(u["uav"]), tuple(u["rows"]), tuple(u["reversed"]), tuple(local(u["route"])),
                            float(u["launch_delay_min"]), float(u["flight_min"]), float(u["time_min"]),
                            tuple(float(f) for f in u.get("sorties") or ()))
                   for u in uavs)
    plan = Plan(str(d.get("instance")), str(d.get("method")), d["status"], float(d["makespan_min"]),
                None, None, 0.0, routes)
    return graph, plan


def _number(v, key: str, lo: float | None = None) -> float:
    """``v`` as a finite number (above ``lo`` when given), else ValueError."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{key} must be a finite number, got {v!r}")
    if lo is not None and v <= lo:
        raise ValueError(f"{key} must be above {lo:g}, got {v!r}")
    return float(v)


def plan_to_local(d: dict):
    """Points in the plan's own coordinates -> its planning frame (metres)."""
    crs = d.get("crs")
    if crs is None:
        return lambda pts: [(float(x), float(y)) for x, y in pts]
    from cppmodel.area.crs import Projector

    try:
        proj = Projector(crs, d.get("local_crs"))
    except InputError as exc:
        raise ValueError(str(exc)) from None
    return proj.to_local
