"""Tests for cppmodel.app.export: every format read back by independent parsing code."""

from __future__ import annotations

import copy
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from pyproj import Geod, Transformer

import cppmodel.app.io
from cppmodel.errors import InputError
from cppmodel.app.export import export_plan as _export_plan
from cppmodel.app.export import plot_geojson


def export_plan(*args, **kw):
    """The format writers on hand-made plans (no checksum): the check is tested in test_export_check.py."""
    return _export_plan(*args, check=False, **kw)

TOL = 1e-7  # degrees
KML = "{http://www.opengis.net/kml/2.2}"
GEOD = Geod(ellps="WGS84")
LAUNCH = [114.4800, 10.3700]
ROUTE1 = [LAUNCH, [114.4810, 10.3715], [114.4850, 10.3715], [114.4850, 10.3731], [114.4810, 10.3731], LAUNCH]
ROUTE2 = [LAUNCH, [114.4850, 10.3723], [114.4810, 10.3723], LAUNCH]


def cay_plan() -> dict:
    """A two-UAV plan over a small cay, in EPSG:4326 (lon near 114.48, lat near 10.37)."""
    return {
        "instance": "Sand Cay", "method": "exact", "status": "optimal", "makespan_min": 7.5,
        "crs": "EPSG:4326", "local_crs": "EPSG:32650", "altitude_m": 120.0, "speed_m_per_s": 12.5,
        "launch": LAUNCH,
        "area": {"polygon": [[114.4805, 10.3710], [114.4805, 10.3736],  # clockwise on purpose
                             [114.4855, 10.3736], [114.4855, 10.3710]],
                 "holes": [[[114.4820, 10.3718], [114.4830, 10.3718], [114.4830, 10.3726]]]},
        "row_segments": [{"start": p, "end": q} for p, q in
                         [(ROUTE1[1], ROUTE1[2]), (ROUTE2[2], ROUTE2[1]), (ROUTE1[4], ROUTE1[3])]],
        "targets": [{"name": "Radar", "priority": 1, "position": [114.4840, 10.3723], "row": 1,
                     "entry": ROUTE2[1], "uav": 2, "detection_time_min": 3.2}],
        "uavs": [
            {"uav": 1, "launch_delay_min": 0.0, "time_min": 7.5, "flight_min": 7.5, "route": ROUTE1,
             "rows": [0, 2], "reversed": [False, True]},
            {"uav": 2, "launch_delay_min": 2.0, "time_min": 6.0, "flight_min": 4.0, "route": ROUTE2,
             "rows": [1], "reversed": [True]},
        ],
    }


def metric_plan() -> dict:
    """The same kind of plan in a plain metre frame (crs null), launch at (0, 0)."""
    return {"instance": "Hongxiu", "method": "exact", "crs": None, "altitude_m": 100.0, "speed_m_per_s": 10.0,
            "launch": [0.0, 0.0], "uavs": [{"uav": 1, "route": [[0, 0], [1000, 0], [1000, 500], [0, 0]]}]}


def close(a, b) -> bool:
    """Two (x, y) points agree within TOL."""
    return abs(a[0] - b[0]) < TOL and abs(a[1] - b[1]) < TOL


def read_wpl(path: Path) -> list[list[str]]:
    """The tab-separated fields of every mission line after the header."""
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "QGC WPL 110"
    return [line.split("\t") for line in lines[1:]]


def kml_coords(element) -> list[list[float]]:
    """The ``lon,lat,alt`` triples of the first <coordinates> under ``element``."""
    text = element.find(f".//{KML}coordinates").text
    return [[float(v) for v in triple.split(",")] for triple in text.split()]


def kml_placemarks(path: Path) -> dict[str, ET.Element]:
    """KML placemarks by name."""
    root = ET.parse(path).getroot()
    assert root.tag == f"{KML}kml"
    return {p.find(f"{KML}name").text: p for p in root.iter(f"{KML}Placemark")}


def features(path: Path, kind: str) -> list[dict]:
    """GeoJSON features of one kind."""
    return [f for f in json.loads(path.read_text())["features"] if f["properties"]["kind"] == kind]


def signed_area(ring) -> float:
    """Shoelace area; positive for a counter-clockwise ring."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:]))


def test_qgc_round_trip(tmp_path):
    """Each .plan holds takeoff, the planned speed (without it the vehicle would fly its own default,
    and the battery times would not hold), the route's inner points as waypoints, then RTL."""
    plan = cay_plan()
    paths = export_plan(plan, "qgc", tmp_path)
    assert [p.name for p in paths] == ["sand-cay_exact_uav1.plan", "sand-cay_exact_uav2.plan"]
    for path, route in zip(paths, (ROUTE1, ROUTE2)):
        doc = json.loads(path.read_text())
        items = doc["mission"]["items"]
        assert [i["command"] for i in items] == [22, 178] + [16] * (len(route) - 2) + [20]
        assert items[1]["params"][:3] == [1, plan["speed_m_per_s"], -1]  # ground speed = airspeed without wind
        assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
        for item, (lon, lat) in zip(items[2:-1], route[1:-1]):
            assert close((item["params"][5], item["params"][4]), (lon, lat))
            assert item["params"][6] == item["Altitude"] == 120.0 and item["frame"] == 3
        home = doc["mission"]["plannedHomePosition"]
        assert close((home[1], home[0]), LAUNCH) and close(items[0]["params"][5:3:-1], LAUNCH)


def test_qgc_lat_lon_order(tmp_path):
    """QGC stores [lat, lon]: latitude 10.37 comes first, longitude 114.48 second."""
    doc = json.loads(export_plan(cay_plan(), "qgc", tmp_path)[0].read_text())
    lat, lon = next(i for i in doc["mission"]["items"] if i["command"] == 16)["params"][4:6]
    assert abs(lat - 10.3715) < TOL and abs(lon - 114.4810) < TOL
    assert doc["mission"]["plannedHomePosition"][:2] == pytest.approx([10.37, 114.48], abs=TOL)


def test_qgc_file_structure(tmp_path):
    """The .plan has the keys QGroundControl's loader requires, with the right values."""
    doc = json.loads(export_plan(cay_plan(), "qgc", tmp_path, firmware="ardupilot")[0].read_text())
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "cppmodel")
    assert doc["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert doc["rallyPoints"] == {"points": [], "version": 2}
    mission = doc["mission"]
    assert (mission["version"], mission["firmwareType"], mission["vehicleType"]) == (2, 3, 2)
    assert mission["cruiseSpeed"] == mission["hoverSpeed"] == 12.5
    for item in mission["items"]:
        assert item["type"] == "SimpleItem" and item["autoContinue"] is True and len(item["params"]) == 7
        if item["command"] not in (20, 178):  # QGC needs all three altitude keys together (not on RTL, speed)
            assert item["AltitudeMode"] == 1 and item["AMSLAltAboveTerrain"] is None
    px4 = json.loads(export_plan(cay_plan(), "qgc", tmp_path / "px4")[0].read_text())
    assert px4["mission"]["firmwareType"] == 12


def test_wpl_round_trip(tmp_path):
    """Each .waypoints file is home, takeoff, the waypoints and RTL, twelve tab fields a line."""
    paths = export_plan(cay_plan(), "wpl", tmp_path)
    assert [p.name for p in paths] == ["sand-cay_exact_uav1.waypoints", "sand-cay_exact_uav2.waypoints"]
    for path, route in zip(paths, (ROUTE1, ROUTE2)):
        rows = read_wpl(path)
        assert all(len(r) == 12 for r in rows)
        assert [int(r[0]) for r in rows] == list(range(len(rows)))
        assert [(int(r[1]), int(r[2]), int(r[3])) for r in rows] == (
            [(1, 0, 16), (0, 3, 22), (0, 2, 178)] + [(0, 3, 16)] * (len(route) - 2) + [(0, 3, 20)])
        assert float(rows[2][5]) == 12.5  # the planned speed, before the first leg
        for r, (lon, lat) in zip(rows[3:-1], route[1:-1]):
            assert close((float(r[9]), float(r[8])), (lon, lat)) and float(r[10]) == 120.0
        assert close((float(rows[0][9]), float(rows[0][8])), LAUNCH)
        assert close((float(rows[1][9]), float(rows[1][8])), LAUNCH)
        assert all(len(r[8].split(".")[1]) >= 8 and r[11] == "1" for r in rows)


def test_wpl_lat_lon_order(tmp_path):
    """WPL field 9 is latitude and field 10 longitude."""
    row = read_wpl(export_plan(cay_plan(), "wpl", tmp_path)[0])[3]  # after home, takeoff, speed
    assert abs(float(row[8]) - 10.3715) < TOL and abs(float(row[9]) - 114.4810) < TOL


def test_kml_round_trip(tmp_path):
    """The KML holds the area with its hole, one line per row and per route, launch and targets."""
    (path,) = export_plan(cay_plan(), "kml", tmp_path)
    assert path.name == "sand-cay_exact.kml"
    marks = kml_placemarks(path)
    for name, route in (("UAV 1", ROUTE1), ("UAV 2", ROUTE2)):
        coords = kml_coords(marks[name])
        assert len(coords) == len(route) and all(close(c, p) and c[2] == 120.0 for c, p in zip(coords, route))
    outer = kml_coords(marks["Area"].find(f".//{KML}outerBoundaryIs"))
    inner = kml_coords(marks["Area"].find(f".//{KML}innerBoundaryIs"))
    assert outer[0] == outer[-1] and len(outer) == 5 and len(inner) == 4
    assert {tuple(c[:2]) for c in outer} == {tuple(p) for p in cay_plan()["area"]["polygon"]}
    assert signed_area([c[:2] for c in outer]) > 0 and signed_area([c[:2] for c in inner]) < 0  # outer CCW
    root = ET.parse(path).getroot()
    rows = [f for f in root.iter(f"{KML}Folder") if f.find(f"{KML}name").text == "Rows"][0]
    assert len(rows.findall(f"{KML}Placemark")) == 3
    assert close(kml_coords(marks["Launch"])[0], LAUNCH)
    assert close(kml_coords(marks["Radar"])[0], [114.4840, 10.3723])
    colours = {s.get("id"): s.find(f".//{KML}color").text for s in root.iter(f"{KML}Style")}
    assert colours["uav1"] != colours["uav2"] and all(len(c) == 8 for c in colours.values())
    assert marks["UAV 1"].find(f"{KML}styleUrl").text == "#uav1"


def test_kml_lat_lon_order(tmp_path):
    """KML coordinates are lon,lat,alt: the first number is the longitude 114.48."""
    lon, lat, _ = kml_coords(kml_placemarks(export_plan(cay_plan(), "kml", tmp_path)[0])["Launch"])[0]
    assert abs(lon - 114.48) < TOL and abs(lat - 10.37) < TOL


def test_geojson_round_trip(tmp_path):
    """Routes, launch and targets come back at the plan's lon/lat with their properties."""
    (path,) = export_plan(cay_plan(), "geojson", tmp_path)
    doc = json.loads(path.read_text())
    assert doc["type"] == "FeatureCollection" and "crs" not in doc
    routes = features(path, "route")
    for feature, uav, route in zip(routes, cay_plan()["uavs"], (ROUTE1, ROUTE2)):
        assert feature["geometry"]["type"] == "LineString"
        coords = feature["geometry"]["coordinates"]
        assert len(coords) == len(route) and all(close(c, p) for c, p in zip(coords, route))
        for key in ("uav", "launch_delay_min", "time_min", "flight_min", "rows"):
            assert feature["properties"][key] == uav[key]
    (target,) = features(path, "target")
    assert close(target["geometry"]["coordinates"], [114.4840, 10.3723])
    assert {k: target["properties"][k] for k in ("name", "priority", "detection_time_min")} == {
        "name": "Radar", "priority": 1, "detection_time_min": 3.2}
    (launch,) = features(path, "launch")
    assert close(launch["geometry"]["coordinates"], LAUNCH)


def test_geojson_polygon_winding(tmp_path):
    """The area's outer ring is counter-clockwise and closed, its hole clockwise and closed."""
    plan = cay_plan()
    assert signed_area(plan["area"]["polygon"] + plan["area"]["polygon"][:1]) < 0  # given clockwise
    (area,) = features(export_plan(plan, "geojson", tmp_path)[0], "area")
    outer, hole = area["geometry"]["coordinates"]
    assert outer[0] == outer[-1] and hole[0] == hole[-1]
    assert signed_area(outer) > 0 and signed_area(hole) < 0
    assert {tuple(p) for p in outer} == {tuple(p) for p in plan["area"]["polygon"]}


def test_geojson_lat_lon_order(tmp_path):
    """GeoJSON positions are [lon, lat]: the first number is the longitude 114.48."""
    (launch,) = features(export_plan(cay_plan(), "geojson", tmp_path)[0], "launch")
    lon, lat = launch["geometry"]["coordinates"]
    assert abs(lon - 114.48) < TOL and abs(lat - 10.37) < TOL


@pytest.mark.parametrize("fmt", ["qgc", "wpl", "kml", "geojson"])
def test_metric_plan_without_origin_is_an_input_error(tmp_path, fmt):
    """A plan with crs null cannot be placed on the map without --origin."""
    with pytest.raises(InputError, match=r"no geographic reference \(crs is null\); give --origin LON,LAT"):
        export_plan(metric_plan(), fmt, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_metric_plan_with_origin(tmp_path):
    """With --origin, (0, 0) lands on the origin and (1000, 0) 1000 m due east of it."""
    origin = (-3.7, 40.4)
    (path,) = export_plan(metric_plan(), "geojson", tmp_path, origin=origin)
    coords = features(path, "route")[0]["geometry"]["coordinates"]
    assert close(coords[0], origin) and close(coords[-1], origin)
    azimuth, _, distance = GEOD.inv(*origin, *coords[1])
    assert distance == pytest.approx(1000.0, abs=0.01) and azimuth == pytest.approx(90.0, abs=1e-4)
    home = json.loads(export_plan(metric_plan(), "qgc", tmp_path, origin=origin)[0].read_text())
    assert home["mission"]["plannedHomePosition"][:2] == pytest.approx([40.4, -3.7], abs=TOL)


@settings(max_examples=25, deadline=None)
@given(st.floats(-179, 179), st.floats(-75, 75),
       st.lists(st.tuples(st.floats(-5000, 5000), st.floats(-5000, 5000)), min_size=1, max_size=5))
def test_metric_plan_wpl_matches_the_geodesics(lon0, lat0, inner):
    """WPL waypoints of a metric plan lie at the distance hypot(x, y) and bearing atan2(x, y) of
    each (east, north) point from the origin (geodesics by pyproj, not by the exporter's frame)."""
    import math
    import tempfile

    assume(all(math.hypot(x, y) > 1e-3 for x, y in inner))  # a point at the launch is a landing, no waypoint
    plan = metric_plan()
    plan["uavs"][0]["route"] = [[0, 0], *map(list, inner), [0, 0]]
    with tempfile.TemporaryDirectory() as tmp:
        rows = read_wpl(export_plan(plan, "wpl", tmp, origin=(lon0, lat0))[0])
    waypoints = rows[3:-1]  # after home, takeoff, speed
    assert len(waypoints) == len(inner)
    geod = Geod(ellps="WGS84")
    for r, (x, y) in zip(waypoints, inner):
        lon, lat, _ = geod.fwd(lon0, lat0, math.degrees(math.atan2(x, y)), math.hypot(x, y))
        assert geod.inv(lon, lat, float(r[9]), float(r[8]))[2] < 0.01  # metres off


def test_projected_plan_matches_pyproj(tmp_path):
    """A plan in EPSG:32649 metres exports the lon/lat pyproj gives for the same points."""
    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32649", always_xy=True)
    to_lonlat = Transformer.from_crs("EPSG:32649", "EPSG:4326", always_xy=True)
    plan = cay_plan()
    for u in plan["uavs"]:
        u["route"] = [list(to_utm.transform(*p)) for p in u["route"]]
    plan.update(crs="EPSG:32649", launch=list(to_utm.transform(*LAUNCH)),
                area=None, row_segments=[], targets=[])
    (path,) = export_plan(plan, "geojson", tmp_path)
    for feature, u, route in zip(features(path, "route"), plan["uavs"], (ROUTE1, ROUTE2)):
        for got, xy, original in zip(feature["geometry"]["coordinates"], u["route"], route):
            assert got == pytest.approx(to_lonlat.transform(*xy), abs=1e-9)
            assert close(got, original)


def test_origin_with_a_geographic_plan_is_an_input_error(tmp_path):
    """--origin is refused for a plan that already has a crs."""
    with pytest.raises(InputError, match="--origin is only for plans whose crs is null"):
        export_plan(cay_plan(), "kml", tmp_path, origin=(0.0, 0.0))


def test_bad_format_is_an_input_error(tmp_path):
    """An unknown format names the allowed ones."""
    with pytest.raises(InputError, match="qgc, wpl, kml, geojson"):
        export_plan(cay_plan(), "gpx", tmp_path)


def test_bad_firmware_is_an_input_error(tmp_path):
    """An unknown firmware names the allowed ones."""
    with pytest.raises(InputError, match="px4, ardupilot"):
        export_plan(cay_plan(), "qgc", tmp_path, firmware="betaflight")


def test_bad_crs_is_an_input_error(tmp_path):
    """A crs pyproj does not know is an InputError."""
    plan = cay_plan() | {"crs": "FOO"}
    with pytest.raises(InputError, match="crs 'FOO' is not a coordinate reference system pyproj knows"):
        export_plan(plan, "geojson", tmp_path)


def test_altitude_argument_and_missing_altitude(tmp_path):
    """The altitude argument overrides the plan's upwards; below the camera's altitude (the strips would
    leave gaps) or above any UAV's ceiling it is refused; without either, --altitude is asked for; GeoJSON,
    which carries no altitude, needs none."""
    assert cay_plan()["altitude_m"] == 120
    rows = read_wpl(export_plan(cay_plan(), "wpl", tmp_path, altitude_m=150.5)[0])
    assert {float(r[10]) for r in rows[1:-1] if r[3] != "178"} == {150.5}
    for low in (55.5, 119.9):
        with pytest.raises(InputError, match="below the 120 m the rows of plan 'Sand Cay' are spaced for"):
            export_plan(cay_plan(), "kml", tmp_path / "low", altitude_m=low)
    with pytest.raises(InputError, match="not a flight altitude"):
        export_plan(cay_plan(), "qgc", tmp_path / "high", altitude_m=1e5)
    assert not (tmp_path / "low").exists() and not (tmp_path / "high").exists()
    plan = cay_plan() | {"altitude_m": None}
    with pytest.raises(InputError, match="--altitude"):
        export_plan(plan, "qgc", tmp_path)
    rows = read_wpl(export_plan(plan, "wpl", tmp_path / "any", altitude_m=30)[0])  # no camera: any altitude
    assert {float(r[10]) for r in rows[1:-1] if r[3] != "178"} == {30.0}
    assert export_plan(plan, "geojson", tmp_path / "g")[0].suffix == ".geojson"
    assert export_plan(plan, "geojson", tmp_path / "g", altitude_m=30)  # accepted (docs/export.md's example)
    with pytest.raises(InputError, match="below the 120 m"):
        export_plan(cay_plan(), "geojson", tmp_path / "g", altitude_m=30)  # but held to the camera's rule
    with pytest.raises(InputError, match="the altitude_m of plan 'Sand Cay', 12000 m, is not a flight altitude"):
        export_plan(cay_plan() | {"altitude_m": 12000}, "kml", tmp_path / "k")  # no --altitude was given
    with pytest.raises(InputError, match="--altitude"):
        export_plan(cay_plan(), "qgc", tmp_path, altitude_m=-5)


def test_plan_name_sets_the_file_stem(tmp_path):
    """plan_name replaces the slug; a name with a path separator is refused."""
    assert export_plan(cay_plan(), "kml", tmp_path, plan_name="mission-A")[0].name == "mission-A.kml"
    with pytest.raises(InputError, match="plan name"):
        export_plan(cay_plan(), "kml", tmp_path, plan_name="../evil")


def test_minimal_plan_exports_every_format(tmp_path):
    """A plan with only route, launch, crs, speed and altitude exports in every format."""
    plan = {k: cay_plan()[k] for k in ("crs", "launch", "speed_m_per_s", "altitude_m")}
    plan["uavs"] = [{"route": ROUTE2}, {"route": []}]  # the second UAV is unused
    for fmt in ("qgc", "wpl", "kml", "geojson"):
        paths = export_plan(plan, fmt, tmp_path)
        assert len(paths) == 1 and paths[0].stem.startswith("plan")
    assert [f["properties"]["uav"] for f in features(tmp_path / "plan.geojson", "route")] == [1]


def test_malformed_plans_are_input_errors(tmp_path):
    """Broken routes, no routes at all, or a bad point give an InputError, not a traceback."""
    bad_point = copy.deepcopy(cay_plan())
    bad_point["uavs"][0]["route"][2] = [114.48]
    with pytest.raises(InputError, match=r"uavs\[0\].route\[2\] must be an \[x, y\] pair"):
        export_plan(bad_point, "kml", tmp_path)
    with pytest.raises(InputError, match="no UAV routes"):
        export_plan(cay_plan() | {"uavs": [], "status": "infeasible"}, "kml", tmp_path)
    with pytest.raises(InputError, match="not a .lon, lat. point"):
        export_plan(cay_plan() | {"launch": [500.0, 300.0]}, "kml", tmp_path)
    with pytest.raises(InputError, match="speed_m_per_s"):
        export_plan(cay_plan() | {"speed_m_per_s": None}, "qgc", tmp_path)


def test_plot_geojson_draws_the_file(tmp_path, monkeypatch):
    """The PNG is drawn from the GeoJSON file: an edit to the file shows in the plot."""
    (path,) = export_plan(cay_plan(), "geojson", tmp_path)
    doc = json.loads(path.read_text())
    moved = [f for f in doc["features"] if f["properties"]["kind"] == "route"][0]
    moved["geometry"]["coordinates"][2] = [114.4999, 10.3799]
    path.write_text(json.dumps(doc))
    figures = []
    real = cppmodel.app.io.write_figure

    def capture(path, fig, **kw):
        figures.append(fig)
        return real(path, fig, **kw)

    monkeypatch.setattr(cppmodel.app.io, "write_figure", capture)
    png = plot_geojson(path, tmp_path / "plan.png", title="Cay")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ax = figures[0].axes[0]
    dotted = [line for line in ax.lines if line.get_linestyle() == ":" and len(line.get_xdata()) == 2]
    assert len(dotted) == 4  # first and last leg of both routes
    xs = [x for line in ax.lines for x in line.get_xdata()]
    assert 114.4999 in xs and all(114 < x < 115 for x in xs)  # longitudes on the x axis
    assert ax.get_title() == "Cay" and "longitude" in ax.get_xlabel()
    route_colours = {line.get_color() for line in ax.lines if line.get_label().startswith("UAV")}
    assert len(route_colours) == 2
    assert {line.get_color() for line in dotted} == route_colours  # each UAV's legs in its colour
    handles, labels = ax.get_legend_handles_labels()
    legs = [h for h, lab in zip(handles, labels) if lab.startswith("to/from launch")]
    assert len(legs) == 1 and legs[0].get_color() not in route_colours  # one entry, in neither UAV's colour


def test_plot_geojson_rejects_other_files(tmp_path):
    """A file that is not a GeoJSON FeatureCollection is an InputError."""
    bad = tmp_path / "x.geojson"
    bad.write_text(json.dumps({"type": "Feature"}))
    with pytest.raises(InputError, match="FeatureCollection"):
        plot_geojson(bad, tmp_path / "x.png")
    with pytest.raises(InputError, match="cannot be read"):
        plot_geojson(tmp_path / "missing.geojson", tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_no_temporary_files_are_left(tmp_path):
    """Exports leave only the files they return in the output directory, and the record of them; one
    plan's exports in every format stay side by side."""
    paths = set()
    for fmt in ("qgc", "wpl", "kml", "geojson"):
        paths |= set(export_plan(cay_plan(), fmt, tmp_path))
    assert set(tmp_path.iterdir()) == paths | {tmp_path / ".sand-cay_exact.missions.json"}
    assert len(paths) == 6


def test_another_plan_under_the_same_name_replaces_every_format(tmp_path):
    """Other missions exported under the same stem remove the first's files in every format (an
    operator must not find two sets of missions side by side), say so, and keep other files. The
    same routes solved again (another solve time) are the same missions; another altitude is not."""
    first = {p for fmt in ("wpl", "kml") for p in export_plan(cay_plan(), fmt, tmp_path)}
    other = tmp_path / "notes.kml"
    other.write_text("mine")
    lines = []
    again = copy.deepcopy(cay_plan()) | {"solve_seconds": 99.0}  # the same routes, solved again
    export_plan(again, "qgc", tmp_path, say=lines.append)
    assert lines == [] and all(p.exists() for p in first)
    for p in tmp_path.glob("*.plan"):
        p.unlink()
    second = copy.deepcopy(cay_plan())
    second["altitude_m"] = 150.0  # other missions of the same instance and method
    lines = []
    written = export_plan(second, "qgc", tmp_path, say=lines.append)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [*(p.name for p in written), other.name, ".sand-cay_exact.missions.json"])
    assert len(lines) == len(first) and all("another plan" in line for line in lines)


def test_without_a_record_other_formats_and_other_files_stay(tmp_path):
    """No record (an export of an older cppmodel, or a record lost or corrupt): exporting leaves the other
    formats' files alone, and a user's own file named like the stem (its area file) is never removed."""
    first = export_plan(cay_plan(), "wpl", tmp_path)
    (tmp_path / ".sand-cay_exact.missions.json").unlink()
    mine = tmp_path / "sand-cay_exact.geojson"
    mine.write_text("{}")  # e.g. the user's own area file under that name
    export_plan(cay_plan(), "qgc", tmp_path)
    assert all(p.exists() for p in first) and mine.read_text() == "{}"
    for junk in ('{"plan": "x", "files": {"wpl": [["nested"]], "kml": "no list"}}', "not json", "[]"):
        (tmp_path / ".sand-cay_exact.missions.json").write_text(junk)
        export_plan(cay_plan(), "kml", tmp_path)  # no traceback: a record it cannot use is no record
        assert all(p.exists() for p in first) and mine.exists()
    other = copy.deepcopy(cay_plan()) | {"altitude_m": 150.0}
    lines = []
    export_plan(other, "qgc", tmp_path, say=lines.append)  # the record names the first plan's KML only
    assert not (tmp_path / "sand-cay_exact.kml").exists() and len(lines) == 1 and "sand-cay_exact.kml" in lines[0]
    assert all(p.exists() for p in first) and mine.exists()  # written before the record was lost: kept


def test_a_failed_write_changes_no_file(tmp_path):
    """A folder in the way of one mission file: one sentence, and none of the set is written."""
    (tmp_path / "sand-cay_exact_uav2.plan").mkdir()
    with pytest.raises(InputError, match="a folder of that name is in the way"):
        export_plan(cay_plan(), "qgc", tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["sand-cay_exact_uav2.plan"]


def test_a_second_export_removes_the_missions_it_does_not_fly(tmp_path):
    """Exporting a plan with fewer UAVs (or sorties) into a folder that holds an earlier export
    under the same name removes the earlier UAVs' missions, says so, and leaves other files alone."""
    plan = cay_plan()
    (first,) = [p for p in export_plan(plan, "qgc", tmp_path) if p.name.endswith("_uav2.plan")]
    other = tmp_path / "notes_uav9.plan"
    other.write_text("{}")  # not this export's name: kept
    fewer = copy.deepcopy(plan)
    fewer["uavs"][1].update(route=[], rows=[], reversed=[], time_min=0.0, flight_min=0.0, launch_delay_min=0.0)
    lines = []
    written = export_plan(fewer, "qgc", tmp_path, say=lines.append)
    assert [p.name for p in written] == [first.name.replace("_uav2", "_uav1")]
    assert not first.exists() and other.exists() and sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [written[0].name, other.name, ".sand-cay_exact.missions.json"])
    assert len(lines) == 1 and first.name in lines[0]


def test_each_uav_has_one_colour_in_every_output(tmp_path):
    """UAV k's route has the same colour in the GeoJSON export, the KML, the HTML map and the figure."""
    from cppmodel.app.colours import uav_colour
    from cppmodel.app.export.maps import colour

    assert [colour(i) for i in range(12)] == [uav_colour(k) for k in range(1, 13)]
    plan = cay_plan()
    (path,) = export_plan(plan, "geojson", tmp_path)
    strokes = [f["properties"]["stroke"] for f in features(path, "route")]
    assert strokes == [uav_colour(u["uav"]) for u in plan["uavs"] if u["route"]]


def test_a_renamed_target_is_other_missions(tmp_path):
    """The map formats draw the targets, area, rows and names: a plan that differs only there is other
    missions, and its export removes the first's map (a GeoJSON still naming the old target was kept
    as part of the new set)."""
    first = export_plan(cay_plan(), "geojson", tmp_path)
    renamed = copy.deepcopy(cay_plan())
    renamed["targets"][0]["name"] = "Beacon"
    lines = []
    export_plan(renamed, "qgc", tmp_path, say=lines.append)
    assert not first[0].exists() and len(lines) == 1


def test_a_route_in_sorties_is_drawn_sortie_by_sortie():
    """The map of a route that lands between sorties: each sortie's sweep solid, its legs out of and
    back to the launch point dotted (the legs between sorties had been drawn solid, as sweeps)."""
    from cppmodel.app.export.maps import route_pieces

    home, a, b, c, d = (0, 0), (1, 0), (2, 0), (5, 5), (6, 5)
    sweeps, flights = route_pieces([home, a, b, home, c, d, home])
    assert sweeps == [[a, b], [c, d]]
    assert flights == [[home, a], [b, home], [home, c], [d, home]]
    assert route_pieces([home, a, home]) == ([], [[home, a], [a, home]])
