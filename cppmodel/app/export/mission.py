"""The parts of a plan an export needs, validated, every point in (lon, lat)."""

from __future__ import annotations

import math
import re
import unicodedata
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cppmodel.area import crs as geo
from cppmodel.errors import InputError

SOLVE_HINT = "give the file written by `cppmodel solve --json`"
Point = tuple[float, float]


class Mission:
    """The parts of a plan an export needs, validated, every point in (lon, lat).

    ``area`` holds closed rings, the outer one counter-clockwise and holes clockwise;
    ``uavs`` holds only the UAVs that fly (an unused UAV has an empty route).
    """

    def __init__(self, plan: Any, origin: Sequence[float] | None, altitude_m: float | None,
                 plan_name: str | None) -> None:
        if not isinstance(plan, dict):
            raise InputError(f"the plan to export is not a JSON object; {SOLVE_HINT}.")
        self.plan = plan
        self.name = repr(str(plan.get("instance") or plan_name or "plan"))
        self.stem = file_stem(plan, plan_name)
        self.lonlat = _converter(plan, self.name, origin)
        self._altitudes = altitude_m, plan.get("altitude_m")
        self.launch = self.lonlat([self.point(plan.get("launch"), "launch")])[0]
        area = as_dict(plan.get("area"))
        rings = [area["polygon"], *(area.get("holes") or [])] if area.get("polygon") else []
        self.area = [self.ring(r, i) for i, r in enumerate(rings)]
        self.rows = [self.points([as_dict(s).get("start"), as_dict(s).get("end")], f"row_segments[{i}]")
                     for i, s in enumerate(plan.get("row_segments") or [])]
        self.targets = []
        for i, t in enumerate(plan.get("targets") or []):
            position = self.points([as_dict(t).get("position")], f"targets[{i}].position")[0]
            self.targets.append(dict(as_dict(t), lonlat=position))
        if not isinstance(plan.get("uavs"), list):
            raise InputError(f"plan {self.name} has no uavs list; {SOLVE_HINT}.")
        self.uavs = []
        for i, u in enumerate(plan["uavs"]):
            route = self.points(as_dict(u).get("route"), f"uavs[{i}].route")
            if len(route) == 1:
                raise InputError(f"plan {self.name}: uavs[{i}].route must start and end at the launch point.")
            if route:
                self.uavs.append(dict(u, uav=u.get("uav", i + 1), index=i, lonlat=route,
                                      ground=self._ground_speeds(u, i)))
        if not self.uavs:
            raise InputError(f"plan {self.name} has no UAV routes to export (status {plan.get('status')}); "
                             "export a plan whose status is optimal or feasible.")

    @property
    def altitude(self) -> float:
        """The altitude the missions fly at (:func:`flight_altitude`); GeoJSON, which has none, never asks."""
        return flight_altitude(*self._altitudes, self.name)

    def _ground_speeds(self, u: dict, i: int) -> list[float] | None:
        """Each leg's ground speed in m/s under the plan's wind (None without a wind): the speed at
        which the plan's airspeed flies that leg's course (``|g u - w| = v``), so that a vehicle
        holding a ground speed (a multirotor) flies the planned times."""
        wind = self.plan.get("wind_m_per_s") or (0.0, 0.0)
        try:
            wx, wy = (float(c) for c in wind)
        except (TypeError, ValueError):
            raise InputError(f"plan {self.name}: wind_m_per_s must be a pair of numbers, not {wind!r}.") from None
        if wx == 0.0 and wy == 0.0:
            return None
        from cppmodel.graph import ground_speed  # the planner's own formula: the speed it timed each leg at
        from cppmodel.plans.planfile import plan_to_local

        v = _positive(u.get("speed_m_per_s", self.plan.get("speed_m_per_s")), f"plan {self.name} has no speed; "
                      f"{SOLVE_HINT}.", "is not a speed; speed_m_per_s must be a positive number of metres per second.")
        try:
            pts = plan_to_local(self.plan)([self.point(p, f"uavs[{i}].route") for p in u["route"]])
        except ValueError as exc:  # a local_crs that is no frame
            raise InputError(f"plan {self.name}: {exc}; {SOLVE_HINT}.") from None
        step = np.diff(np.asarray(pts, dtype=float), axis=0)
        with np.errstate(invalid="ignore"):
            g = ground_speed(step[:, 0], step[:, 1], v, (wx, wy))
        if not np.all(np.isfinite(g) & (g > 0)):
            raise InputError(f"plan {self.name}: its wind of {math.hypot(wx, wy):g} m/s is at or above the airspeed "
                             f"{v:g} m/s; {SOLVE_HINT}.")
        return [float(x) for x in g]

    def point(self, value: Any, where: str) -> Point:
        """Validate one ``[x, y]`` pair of finite numbers (not yet converted)."""
        try:
            x, y = (float(v) for v in value)
            if math.isfinite(x) and math.isfinite(y):
                return (x, y)
        except (TypeError, ValueError):
            pass
        raise InputError(f"plan {self.name}: {where} must be an [x, y] pair of numbers, not {value!r}.")

    def points(self, values: Any, where: str) -> list[Point]:
        """Validate a list of ``[x, y]`` pairs and convert them to (lon, lat)."""
        if not isinstance(values, list):
            raise InputError(f"plan {self.name}: {where} must be a list of [x, y] pairs, not {values!r}.")
        return self.lonlat([self.point(v, f"{where}[{i}]") for i, v in enumerate(values)])

    def ring(self, values: Any, index: int) -> list[Point]:
        """Area ring ``index`` (0 outer, then holes) in (lon, lat), closed and oriented."""
        ring = self.points(values, "area.polygon" if index == 0 else f"area.holes[{index - 1}]")
        ring = ring if ring and ring[0] == ring[-1] else [*ring, *ring[:1]]
        area = 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:]))
        if len(ring) < 4 or area == 0:
            raise InputError(f"plan {self.name}: an area ring has fewer than three distinct corners; "
                             "fix the instance's polygon.")
        return ring[::-1] if (area > 0) == (index > 0) else ring

    def speed(self) -> float:
        """The cruise speed in m/s (needed by ``qgc`` only)."""
        return _positive(self.plan.get("speed_m_per_s"),
                         f"plan {self.name} has no speed_m_per_s; {SOLVE_HINT}.",
                         "is not a speed; speed_m_per_s must be a positive number of metres per second.")


def _converter(plan: dict, name: str, origin: Sequence[float] | None) -> Callable[[list[Point]], list[Point]]:
    """A function turning the plan's (x, y) points into (lon, lat)."""
    crs = plan.get("crs")
    if crs is None:
        recorded = plan.get("origin_lonlat")  # the --origin that solve --export was given, if any
        if isinstance(recorded, list) and len(recorded) == 2:
            if origin is not None and max(abs(float(a) - float(b)) for a, b in zip(origin, recorded)) > 1e-9:
                raise InputError(f"--origin {origin[0]:.10g},{origin[1]:.10g} contradicts plan {name}'s origin_lonlat "
                                 f"{recorded[0]:.10g},{recorded[1]:.10g}, where solve --export put its missions (the "
                                 "folder would hold missions of two places); leave --origin out, or solve again "
                                 "with the new origin.")
            origin = recorded
        if origin is None:
            raise InputError(f"plan {name} has no geographic reference (crs is null); "
                             "give --origin LON,LAT to place its local metre frame on the map.")
        geo.local_frame_lonlat([], origin)  # validates the origin before any work
        return lambda pts: geo.local_frame_lonlat(pts, origin)
    if origin is not None:
        raise InputError(f"plan {name} is already on the map (crs {crs}); "
                         "--origin is only for plans whose crs is null, so leave it out.")
    geo.parse_crs(crs)
    return lambda pts: geo.to_wgs84(pts, crs)


def _positive(value: Any, missing: str, bad: str) -> float:
    """``value`` as a positive finite float; else InputError ``missing`` or ``repr(value) bad``."""
    if value is None:
        raise InputError(missing)
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise InputError(f"{value!r} {bad}")
    return number


def as_dict(value: Any) -> dict:
    """``value`` if it is a dict, else an empty dict (a missing part of the plan)."""
    return value if isinstance(value, dict) else {}


def file_stem(plan: dict, plan_name: str | None) -> str:
    """File stem: ``plan_name`` as given; else the instance file's stem and the method, as
    ``solve --out`` names the plan JSON (``sand_cay_lonlat_exact``: missions pair with their
    plan by name, and two instances of one name, e.g. an area with and without wind, keep
    their missions apart); else (a plan without ``instance_file``) a slug such as
    ``sand-cay_exact`` of the instance name and the method."""
    if plan_name is not None:
        if not plan_name.strip() or plan_name in (".", "..") or re.search(r"[/\\\x00]", plan_name):
            raise InputError(f"plan name {plan_name!r} is not allowed; "
                             "give a plain file name without '/' or '\\'.")
        return plan_name
    source, method = plan.get("instance_file"), plan.get("method")
    if isinstance(source, str) and source.strip() and isinstance(method, str) and method:
        stem = f"{Path(source).stem}_{method}"
        if stem.strip() and not re.search(r"[/\\\x00]", stem):
            return stem
    parts = []
    for key in ("instance", "method"):
        text = unicodedata.normalize("NFKD", str(plan.get(key) or "")).encode("ascii", "ignore").decode()
        if slug := re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-"):
            parts.append(slug)
    return "_".join(parts) or "plan"


MAX_ALTITUDE_M = 10_000.0  # above any UAV's ceiling: a slip (feet for metres, a zero too many)


def flight_altitude(given: Any, planned: Any, name: str) -> float:
    """The missions' altitude above the launch point: ``given`` (``--altitude``), else ``planned``
    (the plan's ``altitude_m``, the camera's, for which eq 1 sized the footprint and the rows'
    spacing). Lower than ``planned`` is refused: the footprint shrinks with height, so the strips
    would leave gaps. Higher is allowed (more overlap, coarser ground resolution)."""
    alt = _positive(given if given is not None else planned,
                    f"plan {name} has no altitude_m; give --altitude METRES (height above the launch point).",
                    "is not an altitude; give --altitude as a positive number of metres above the launch point.")
    if alt > MAX_ALTITUDE_M:
        what = f"--altitude {alt:g} m" if given is not None else f"the altitude_m of plan {name}, {alt:g} m,"
        raise InputError(f"{what} is not a flight altitude (more than {MAX_ALTITUDE_M:g} m); "
                         "give --altitude in metres above the launch point.")
    low = isinstance(planned, (int, float)) and math.isfinite(planned) and alt < planned * (1 - 1e-9)
    if given is not None and low:
        raise InputError(f"--altitude {alt:.10g} m is below the {planned:g} m the rows of plan {name} are spaced for: "
                         "the camera's footprint shrinks with height, so its strips would leave gaps; fly at "
                         f"{planned:g} m or higher, or plan the instance with the camera at the altitude you need.")
    return alt


def preflight(name: str, crs: str | None, origin: Sequence[float] | None, altitude_m: float | None,
              planned_m: float | None = None, fmt: str = "qgc") -> None:
    """Check, before any solving, what an export of a plan with this ``crs`` and altitude will need
    (``altitude_m``: ``--altitude``; ``planned_m``: the camera's; GeoJSON needs none)."""
    quoted = repr(name)
    _converter({"crs": crs}, quoted, origin)
    if fmt != "geojson" or altitude_m is not None:  # GeoJSON needs none; one given is checked all the same
        flight_altitude(altitude_m, planned_m, quoted)
