"""Map exports: KML (Google Earth) and GeoJSON (geojson.io, QGIS), and a preview of GeoJSON."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from cppmodel.app import io as cio
from cppmodel.app.colours import uav_colour
from cppmodel.app.export.mission import Mission, Point, as_dict
from cppmodel.errors import InputError

KML_NS = "http://www.opengis.net/kml/2.2"
DECIMALS = 9  # degrees; 1e-9 degree is about 0.1 mm


def colour(uav_index: int) -> str:
    """The ``#rrggbb`` colour of the UAV at 0-based position ``uav_index`` in the plan (:mod:`cppmodel.app.colours`)."""
    return uav_colour(uav_index + 1)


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


def kml(m: Mission) -> str:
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
        info = ", ".join(f"{k} {u[k]}" for k in ("launch_delay_min", "time_min", "flight_min", "sorties")
                         if u.get(k) not in (None, []))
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


def geojson(m: Mission) -> dict:
    """The whole plan as an RFC 7946 FeatureCollection of [lon, lat] positions."""
    def pos(p: Point) -> list[float]:
        return [round(p[0], DECIMALS), round(p[1], DECIMALS)]

    features = []
    if m.area:
        rings = [[pos(p) for p in ring] for ring in m.area]
        features.append(_feature("area", "Polygon", rings, name=m.plan.get("instance")))
    features += [_feature("row", "LineString", [pos(p) for p in seg], row=i) for i, seg in enumerate(m.rows)]
    for u in m.uavs:
        props = {k: u.get(k) for k in ("launch_delay_min", "time_min", "flight_min", "rows", "sorties")}
        features.append(_feature("route", "LineString", [pos(p) for p in u["lonlat"]], uav=u["uav"], **props,
                                 stroke=colour(u["index"]), **{"stroke-width": 3}))
    features.append(_feature("launch", "Point", pos(m.launch), name="launch"))
    for t in m.targets:
        props = {k: t.get(k) for k in ("name", "priority", "detection_time_min", "uav", "row")}
        features.append(_feature("target", "Point", pos(t["lonlat"]), **props))
    return {"type": "FeatureCollection", "name": m.stem, "features": features}


def route_pieces(coords: list) -> tuple[list[list], list[list]]:
    """A route's points cut where it lands at its start (the launch point: a battery swap): the
    sweeps of its sorties (drawn solid) and each sortie's legs out of and back to the launch
    point (dotted)."""
    home = coords[0]
    at = [i for i, p in enumerate(coords) if max(abs(p[0] - home[0]), abs(p[1] - home[1])) < 1e-9]
    sweeps, flights = [], []
    for a, b in zip(at, at[1:]):
        if b - a < 2:
            continue
        flights += [coords[a:a + 2], coords[b - 1:b + 1]]
        if b - a > 2:
            sweeps.append(coords[a + 1:b])
    return sweeps, flights


def plot_geojson(geojson_path, png_path, title: str | None = None) -> Path:
    """Draw an exported GeoJSON file (area, rows, routes, launch, targets) as a PNG.

    Routes keep their ``stroke`` colour; each sortie's legs out of and back to the launch
    point are dotted (:func:`route_pieces`). The axes are longitude and latitude, with the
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
    legs = False
    for feature in data.get("features") or []:
        props, geom = as_dict(feature.get("properties")), as_dict(feature.get("geometry"))
        kind, coords = props.get("kind"), geom.get("coordinates") or []
        if kind == "area" and geom.get("type") == "Polygon":
            path = MplPath.make_compound_path(*[MplPath(ring, closed=True) for ring in coords])
            ax.add_patch(PathPatch(path, facecolor="#cfe8cf", edgecolor="#3c8c3c", lw=1, label="area"))
            lats += [p[1] for ring in coords for p in ring]
        elif kind == "row":
            ax.plot(*zip(*coords), color="0.6", lw=0.8, label=once("row"))
        elif kind == "route" and len(coords) >= 2:
            c = props.get("stroke") or "0.2"
            sweeps, flights = route_pieces(coords)
            for n, piece in enumerate(sweeps):
                ax.plot(*zip(*piece), color=c, lw=2, label=f"UAV {props.get('uav')}" if n == 0 else "_")
            for leg in flights:
                ax.plot(*zip(*leg), color=c, ls=":", lw=1.5)
            lats += [p[1] for p in coords]
            legs = True
        elif kind == "launch":
            ax.plot(*coords, marker="^", color="black", ms=10, ls="none", label=once("launch"))
            lats.append(coords[1])
        elif kind == "target":
            ax.plot(*coords, marker="*", color="red", ms=12, ls="none", label=once("target"))
            ax.annotate(str(props.get("name", "")), coords, textcoords="offset points", xytext=(5, 5))
    if legs:  # one neutral legend entry: each UAV's legs wear its own colour
        ax.plot([], [], color="0.35", ls=":", lw=1.5, label="to/from launch (dotted)")
    if lats:
        ax.set_aspect(1 / max(math.cos(math.radians(sum(lats) / len(lats))), 1e-6))
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), fontsize="small")
    ax.set(xlabel="longitude (°)", ylabel="latitude (°)", title=title or source.stem)
    ax.grid(True, lw=0.3)
    ax.ticklabel_format(useOffset=False)
    return cio.write_figure(png_path, ax.figure)
