"""Mission exports: QGroundControl ``.plan``, ``QGC WPL 110`` waypoints, KML and GeoJSON.

:func:`export_plan` reads the plan dict written by ``cppmodel solve --json``, converts
its coordinates to WGS 84 (lon, lat) and writes one file per flying UAV (``qgc``,
``wpl``) or one file for the whole plan (``kml``, ``geojson``). :func:`plot_geojson`
draws an exported GeoJSON file, so the picture shows what was exported.
"""

from __future__ import annotations

import json
import math
import re
import unicodedata
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from cppmodel.area import crs as geo
from cppmodel.app import io as cio
from cppmodel.errors import InputError

FORMATS = ("qgc", "wpl", "kml", "geojson")
FIRMWARE_TYPES = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT values QGroundControl stores
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
           "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
KML_NS = "http://www.opengis.net/kml/2.2"
DECIMALS = 9  # degrees; 1e-9 degree is about 0.1 mm
CMD_WAYPOINT, CMD_RTL, CMD_TAKEOFF = 16, 20, 22  # MAV_CMD_NAV_*
FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE_ALT = 0, 2, 3  # MAV_FRAME_*
SOLVE_HINT = "give the file written by `cppmodel solve --json`"

Point = tuple[float, float]


def colour(uav_index: int) -> str:
    """The ``#rrggbb`` colour of the UAV at 0-based position ``uav_index`` in the plan."""
    return PALETTE[uav_index % len(PALETTE)]


def export_plan(plan: dict, fmt: str, out_dir, *, origin: tuple[float, float] | None = None,
                altitude_m: float | None = None, plan_name: str | None = None,
                firmware: str = "px4") -> list[Path]:
    """Write a solved plan as mission files for ground stations or map viewers.

    Parameters
    ----------
    plan : dict
        The plan JSON written by ``cppmodel solve --json``.
    fmt : {"qgc", "wpl", "kml", "geojson"}
        Output format.
    out_dir : path-like
        Directory for the files (created if missing).
    origin : (lon, lat), optional
        Only for plans whose ``crs`` is null: where the local frame's (0, 0) lies.
    altitude_m : float, optional
        Flight altitude above the launch point; defaults to ``plan["altitude_m"]``.
    plan_name : str, optional
        File stem; defaults to a slug of the instance name and the method.
    firmware : {"px4", "ardupilot"}
        Autopilot recorded in ``qgc`` files.

    Returns
    -------
    list of pathlib.Path
        The files written: one per UAV that flies for ``qgc``/``wpl``, else one.

    Raises
    ------
    InputError
        For an unknown format or firmware, a plan that cannot be placed on the
        map, a missing altitude or speed, or malformed plan data.
    """
    if fmt not in FORMATS:
        raise InputError(f"export format {fmt!r} is not known; use one of {', '.join(FORMATS)}.")
    if firmware not in FIRMWARE_TYPES:
        raise InputError(f"firmware {firmware!r} is not known; use one of {', '.join(FIRMWARE_TYPES)}.")
    m = _Mission(plan, origin, altitude_m, plan_name)
    out = Path(out_dir)
    if fmt == "qgc":
        return [cio.write_json(out / f"{m.stem}_uav{u['uav']}.plan", _qgc(m, u, firmware)) for u in m.uavs]
    if fmt == "wpl":
        return [cio.write_text(out / f"{m.stem}_uav{u['uav']}.waypoints", _wpl(m, u)) for u in m.uavs]
    if fmt == "kml":
        return [cio.write_text(out / f"{m.stem}.kml", _kml(m))]
    return [cio.write_json(out / f"{m.stem}.geojson", _geojson(m))]


class _Mission:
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
        self.stem = _stem(plan, plan_name)
        self.lonlat = _converter(plan, self.name, origin)
        self.altitude = _positive(
            altitude_m if altitude_m is not None else plan.get("altitude_m"),
            f"plan {self.name} has no altitude_m; give --altitude METRES (height above the launch point).",
            "is not an altitude; give --altitude as a positive number of metres above the launch point.")
        self.launch = self.lonlat([self.point(plan.get("launch"), "launch")])[0]
        area = _dict(plan.get("area"))
        rings = [area["polygon"], *(area.get("holes") or [])] if area.get("polygon") else []
        self.area = [self.ring(r, i) for i, r in enumerate(rings)]
        self.rows = [self.points([_dict(s).get("start"), _dict(s).get("end")], f"row_segments[{i}]")
                     for i, s in enumerate(plan.get("row_segments") or [])]
        self.targets = []
        for i, t in enumerate(plan.get("targets") or []):
            position = self.points([_dict(t).get("position")], f"targets[{i}].position")[0]
            self.targets.append(dict(_dict(t), lonlat=position))
        if not isinstance(plan.get("uavs"), list):
            raise InputError(f"plan {self.name} has no uavs list; {SOLVE_HINT}.")
        self.uavs = []
        for i, u in enumerate(plan["uavs"]):
            route = self.points(_dict(u).get("route"), f"uavs[{i}].route")
            if len(route) == 1:
                raise InputError(f"plan {self.name}: uavs[{i}].route must start and end at the launch point.")
            if route:
                self.uavs.append(dict(u, uav=u.get("uav", i + 1), index=i, lonlat=route))
        if not self.uavs:
            raise InputError(f"plan {self.name} has no UAV routes to export (status {plan.get('status')}); "
                             "export a plan whose status is optimal or feasible.")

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


def _dict(value: Any) -> dict:
    """``value`` if it is a dict, else an empty dict (a missing part of the plan)."""
    return value if isinstance(value, dict) else {}


def _stem(plan: dict, plan_name: str | None) -> str:
    """File stem: ``plan_name`` as given, else a slug such as ``sand-cay_exact``."""
    if plan_name is not None:
        if not plan_name.strip() or plan_name in (".", "..") or re.search(r"[/\\\x00]", plan_name):
            raise InputError(f"plan name {plan_name!r} is not allowed; "
                             "give a plain file name without '/' or '\\'.")
        return plan_name
    parts = []
    for key in ("instance", "method"):
        text = unicodedata.normalize("NFKD", str(plan.get(key) or "")).encode("ascii", "ignore").decode()
        if slug := re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-"):
            parts.append(slug)
    return "_".join(parts) or "plan"


def _qgc_item(seq: int, command: int, lonlat: Point, alt: float) -> dict:
    """A QGroundControl SimpleItem at a position, altitude relative to home (yaw unchanged)."""
    return {"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": FRAME_RELATIVE_ALT,
            "params": [0, 0, 0, None, round(lonlat[1], DECIMALS), round(lonlat[0], DECIMALS), alt],
            "type": "SimpleItem"}


def _qgc(m: _Mission, uav: dict, firmware: str) -> dict:
    """One UAV's mission as a QGroundControl ``.plan`` document."""
    alt = m.altitude
    own = uav.get("speed_m_per_s")  # heterogeneous fleets: each UAV's own speed
    speed = own if isinstance(own, (int, float)) and not isinstance(own, bool) and own > 0 else m.speed()
    items = [_qgc_item(1, CMD_TAKEOFF, m.launch, alt)]
    items += [_qgc_item(i, CMD_WAYPOINT, p, alt) for i, p in enumerate(uav["lonlat"][1:-1], start=2)]
    items.append({"autoContinue": True, "command": CMD_RTL, "doJumpId": len(items) + 1,
                  "frame": FRAME_MISSION, "params": [0, 0, 0, 0, 0, 0, 0], "type": "SimpleItem"})
    home = [round(m.launch[1], DECIMALS), round(m.launch[0], DECIMALS), 0]  # ground height unknown
    mission = {"cruiseSpeed": speed, "firmwareType": FIRMWARE_TYPES[firmware], "globalPlanAltitudeMode": 1,
               "hoverSpeed": speed, "items": items, "plannedHomePosition": home, "vehicleType": 2, "version": 2}
    return {"fileType": "Plan", "geoFence": {"circles": [], "polygons": [], "version": 2},
            "groundStation": "cppmodel", "mission": mission,
            "rallyPoints": {"points": [], "version": 2}, "version": 1}


def _wpl(m: _Mission, uav: dict) -> str:
    """One UAV's mission as ``QGC WPL 110`` text: home, takeoff, waypoints, RTL."""
    (lon0, lat0), alt = m.launch, m.altitude
    rows = [(1, FRAME_GLOBAL, CMD_WAYPOINT, lat0, lon0, 0.0),  # home; ground height unknown
            (0, FRAME_RELATIVE_ALT, CMD_TAKEOFF, lat0, lon0, alt)]
    rows += [(0, FRAME_RELATIVE_ALT, CMD_WAYPOINT, lat, lon, alt) for lon, lat in uav["lonlat"][1:-1]]
    rows.append((0, FRAME_RELATIVE_ALT, CMD_RTL, 0.0, 0.0, 0.0))
    lines = ["QGC WPL 110"]
    for index, (current, frame, command, lat, lon, z) in enumerate(rows):
        lines.append("\t".join([str(index), str(current), str(frame), str(command), "0", "0", "0", "0",
                                f"{lat:.{DECIMALS}f}", f"{lon:.{DECIMALS}f}", f"{z:.3f}", "1"]))
    return "\n".join(lines) + "\n"


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    """Append a child element, with text if given."""
    child = ET.SubElement(parent, tag, attrib)
    child.text = text
    return child


def _kml_geometry(parent: ET.Element, name: str, style: str, kind: str, points: list[Point],
                  alt: float = 0.0, description: str | None = None) -> None:
    """Append a styled Placemark holding a Point or LineString; coordinates are lon,lat,alt."""
    placemark = _sub(parent, "Placemark")
    _sub(placemark, "name", name)
    if description:
        _sub(placemark, "description", description)
    _sub(placemark, "styleUrl", f"#{style}")
    geometry = _sub(placemark, kind)
    if alt:
        _sub(geometry, "altitudeMode", "relativeToGround")
    _sub(geometry, "coordinates", _kml_coords(points, alt))


def _kml_coords(points: list[Point], alt: float = 0.0) -> str:
    """KML ``lon,lat,alt`` triples separated by spaces."""
    return " ".join(f"{lon:.{DECIMALS}f},{lat:.{DECIMALS}f},{alt:g}" for lon, lat in points)


def _kml_colour(hex_rgb: str, alpha: str = "ff") -> str:
    """``#rrggbb`` as KML's ``aabbggrr``."""
    return alpha + hex_rgb[5:7] + hex_rgb[3:5] + hex_rgb[1:3]


def _kml(m: _Mission) -> str:
    """The whole plan as a KML 2.2 document."""
    root = ET.Element("kml", xmlns=KML_NS)
    doc = _sub(root, "Document")
    _sub(doc, "name", m.stem)
    styles = {"area": ("#3c8c3c", 2, "#3cb43c"), "row": ("#888888", 1, None),
              **{f"uav{u['uav']}": (colour(u["index"]), 3, None) for u in m.uavs}}
    for style_id, (line, width, fill) in styles.items():
        style = _sub(doc, "Style", id=style_id)
        line_style = _sub(style, "LineStyle")
        _sub(line_style, "color", _kml_colour(line))
        _sub(line_style, "width", str(width))
        if fill:
            _sub(_sub(style, "PolyStyle"), "color", _kml_colour(fill, alpha="4d"))
    for style_id, icon in (("launch", "#000000"), ("target", "#ff0000")):
        _sub(_sub(_sub(doc, "Style", id=style_id), "IconStyle"), "color", _kml_colour(icon))
    if m.area:
        placemark = _sub(doc, "Placemark")
        _sub(placemark, "name", "Area")
        _sub(placemark, "styleUrl", "#area")
        polygon = _sub(placemark, "Polygon")
        for i, ring in enumerate(m.area):
            boundary = _sub(polygon, "innerBoundaryIs" if i else "outerBoundaryIs")
            _sub(_sub(boundary, "LinearRing"), "coordinates", _kml_coords(ring))
    rows, routes = _sub(doc, "Folder"), _sub(doc, "Folder")
    _sub(rows, "name", "Rows")
    _sub(routes, "name", "Routes")
    for i, segment in enumerate(m.rows):
        _kml_geometry(rows, f"Row {i}", "row", "LineString", segment)
    for u in m.uavs:
        info = ", ".join(f"{k} {u[k]}" for k in ("launch_delay_min", "time_min", "flight_min")
                         if u.get(k) is not None)
        _kml_geometry(routes, f"UAV {u['uav']}", f"uav{u['uav']}", "LineString", u["lonlat"], m.altitude, info)
    _kml_geometry(doc, "Launch", "launch", "Point", [m.launch])
    for t in m.targets:
        info = f"priority {t.get('priority')}, detection_time_min {t.get('detection_time_min')}"
        _kml_geometry(doc, str(t.get("name", "target")), "target", "Point", [t["lonlat"]], description=info)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _feature(kind: str, geometry_type: str, coordinates: Any, **properties: Any) -> dict:
    """A GeoJSON Feature; ``properties["kind"]`` says what it is."""
    return {"type": "Feature", "geometry": {"type": geometry_type, "coordinates": coordinates},
            "properties": {"kind": kind, **properties}}


def _geojson(m: _Mission) -> dict:
    """The whole plan as an RFC 7946 FeatureCollection of [lon, lat] positions."""
    def pos(p: Point) -> list[float]:
        return [round(p[0], DECIMALS), round(p[1], DECIMALS)]

    features = []
    if m.area:
        rings = [[pos(p) for p in ring] for ring in m.area]
        features.append(_feature("area", "Polygon", rings, name=m.plan.get("instance")))
    features += [_feature("row", "LineString", [pos(p) for p in seg], row=i) for i, seg in enumerate(m.rows)]
    for u in m.uavs:
        props = {k: u.get(k) for k in ("launch_delay_min", "time_min", "flight_min", "rows")}
        features.append(_feature("route", "LineString", [pos(p) for p in u["lonlat"]], uav=u["uav"], **props,
                                 stroke=colour(u["index"]), **{"stroke-width": 3}))
    features.append(_feature("launch", "Point", pos(m.launch), name="launch"))
    for t in m.targets:
        props = {k: t.get(k) for k in ("name", "priority", "detection_time_min", "uav", "row")}
        features.append(_feature("target", "Point", pos(t["lonlat"]), **props))
    return {"type": "FeatureCollection", "name": m.stem, "features": features}


def plot_geojson(geojson_path, png_path, title: str | None = None) -> Path:
    """Draw an exported GeoJSON file (area, rows, routes, launch, targets) as a PNG.

    Routes keep their ``stroke`` colour; each route's first and last legs (to and
    from the launch point) are dotted. The axes are longitude and latitude, with the
    ground's aspect ratio at the plan's mean latitude.

    Returns
    -------
    pathlib.Path
        The PNG written.

    Raises
    ------
    InputError
        If the file cannot be read or is not a GeoJSON FeatureCollection.
    """
    from matplotlib.figure import Figure  # renders with Agg; no pyplot state
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    source = Path(geojson_path)
    try:
        data = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"GeoJSON file {source} cannot be read ({exc}); "
                         "give a file from the geojson export.") from None
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise InputError(f"{source} is not a GeoJSON FeatureCollection; give a file from the geojson export.")
    ax = Figure(figsize=(8, 7)).add_subplot()
    seen: set[str] = set()

    def once(label: str) -> str:
        """The label the first time, then a label the legend skips."""
        first = label not in seen
        seen.add(label)
        return label if first else f"_{label}"

    lats: list[float] = []
    for feature in data.get("features") or []:
        props, geom = _dict(feature.get("properties")), _dict(feature.get("geometry"))
        kind, coords = props.get("kind"), geom.get("coordinates") or []
        if kind == "area" and geom.get("type") == "Polygon":
            path = MplPath.make_compound_path(*[MplPath(ring, closed=True) for ring in coords])
            ax.add_patch(PathPatch(path, facecolor="#cfe8cf", edgecolor="#3c8c3c", lw=1, label="area"))
            lats += [p[1] for ring in coords for p in ring]
        elif kind == "row":
            ax.plot(*zip(*coords), color="0.6", lw=0.8, label=once("row"))
        elif kind == "route" and len(coords) >= 2:
            c = props.get("stroke") or "0.2"
            xs, ys = zip(*coords)
            ax.plot(xs[1:-1], ys[1:-1], color=c, lw=2, label=f"UAV {props.get('uav')}")
            for leg in (slice(0, 2), slice(-2, None)):
                ax.plot(xs[leg], ys[leg], color=c, ls=":", lw=1.5, label=once("to/from launch"))
            lats += ys
        elif kind == "launch":
            ax.plot(*coords, marker="^", color="black", ms=10, ls="none", label=once("launch"))
            lats.append(coords[1])
        elif kind == "target":
            ax.plot(*coords, marker="*", color="red", ms=12, ls="none", label=once("target"))
            ax.annotate(str(props.get("name", "")), coords, textcoords="offset points", xytext=(5, 5))
    if lats:
        ax.set_aspect(1 / max(math.cos(math.radians(sum(lats) / len(lats))), 1e-6))
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), fontsize="small")
    ax.set(xlabel="longitude (°)", ylabel="latitude (°)", title=title or source.stem)
    ax.grid(True, lw=0.3)
    ax.ticklabel_format(useOffset=False)
    return cio.write_figure(png_path, ax.figure)
