"""A lon/lat instance end to end: plan in a local AEQD frame, report in lon/lat, export all four formats.

Times are true ground distances: every UAV's flight minutes x speed equals the geodesic
(WGS 84) length of its lon/lat route within 0.001 %. Before, in UTM grid metres, they were
0.054 % long on this cay (kept below as the documented comparison).
"""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CAY = ROOT / "instances" / "geo" / "sand_cay_lonlat.toml"


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cppmodel.app.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """Solve the cay with the paper's method and export every format beside the plan."""
    out = tmp_path_factory.mktemp("cay")
    r = cli("solve", CAY, "--method", "priority", "--json", "--out", out)
    assert r.returncode == 0, r.stderr
    plan = json.loads(r.stdout)
    for fmt in ("qgc", "wpl", "kml", "geojson"):
        e = cli("export", out / "sand_cay_lonlat_priority.json", "--format", fmt, "--out", out / "export")
        assert e.returncode == 0, e.stderr
    return plan, out / "export"


def geodesic_m(route) -> float:
    """The WGS 84 geodesic length of a lon/lat route."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    return sum(geod.inv(a, b, c, d)[2] for (a, b), (c, d) in zip(route, route[1:]))


def test_plan_is_in_lonlat_and_times_are_ground_metres(solved):
    """Routes come back in lon/lat near the cay; times recomputed on the ellipsoid match the plan."""
    plan, _ = solved
    assert plan["crs"] == "EPSG:4326" and plan["local_crs"].startswith("+proj=aeqd +lat_0=10.37")
    for u in plan["uavs"]:
        for lon, lat in u["route"]:
            assert 114.47 < lon < 114.49 and 10.36 < lat < 10.38
    for k, u in enumerate(plan["uavs"], start=1):
        if not u["route"]:
            continue
        flight = geodesic_m(u["route"]) / (12.5 * 60)
        assert u["flight_min"] == pytest.approx(flight, rel=1e-5)  # 0.001 %: the AEQD frame's ground metres
        assert u["launch_delay_min"] == pytest.approx(2.0 * k)  # one operator


@pytest.mark.parametrize("local_crs, rel_error", [(None, 1e-5), ("EPSG:32650", 2e-3)])
def test_exact_plan_flight_times_are_geodesic(local_crs, rel_error):
    """Every UAV's flight minutes x speed = its route's geodesic length: within 0.001 % in the
    default AEQD frame; UTM zone 50 (the old frame, given explicitly) is 0.054 % long."""
    from cppmodel.app.report import plan_dict
    from cppmodel.area.reader import parse_instance
    from cppmodel.pipeline import run
    from cppmodel.tables import read_toml

    data = read_toml(CAY)
    if local_crs:
        data["local_crs"] = local_crs
    d = plan_dict(run(parse_instance(data, str(CAY)), "exact"))
    errors = []
    for u in d["uavs"]:
        if u["route"]:
            errors.append(u["flight_min"] * 60 * u["speed_m_per_s"] / geodesic_m(u["route"]) - 1.0)
    assert errors and max(abs(e) for e in errors) < rel_error
    if local_crs:  # the documented comparison: UTM grid metres are long by the zone's scale
        assert min(errors) > 4e-4


def test_exports_carry_the_plan_waypoints(solved):
    """Every format holds the plan's turning points, lat/lon in each format's own order."""
    plan, exp = solved
    route = plan["uavs"][0]["route"]
    inner = route[1:-1]
    qgc = json.loads(next(exp.glob("*_uav1.plan")).read_text())
    wps = [it["params"][4:6] for it in qgc["mission"]["items"] if it["command"] == 16]
    assert all(abs(lat - p[1]) < 1e-7 and abs(lon - p[0]) < 1e-7 for (lat, lon), p in zip(wps, inner))
    assert len(wps) == len(inner)
    lines = next(exp.glob("*_uav1.waypoints")).read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    f = lines[1].split("\t")
    assert abs(float(f[8]) - route[0][1]) < 1e-7 and abs(float(f[9]) - route[0][0]) < 1e-7
    gj = json.loads(next(exp.glob("*.geojson")).read_text())
    lines_ = [ft for ft in gj["features"] if ft["geometry"]["type"] == "LineString" and ft["properties"].get("uav") == 1]
    assert any(all(abs(a - b) < 1e-7 for p, q in zip(ft["geometry"]["coordinates"], route) for a, b in zip(p, q))
               for ft in lines_)
    kml = ET.parse(next(exp.glob("*.kml")))
    coords = [c.text.split() for c in kml.iter("{http://www.opengis.net/kml/2.2}coordinates")]
    flat = [tuple(float(v) for v in t.split(",")[:2]) for cs in coords for t in cs]
    assert all(any(abs(x - lon) < 1e-7 and abs(y - lat) < 1e-7 for x, y in flat) for lon, lat in inner)


def test_rows_json_in_lonlat():
    """`cppmodel rows --json` of a lon/lat instance gives rows in lon/lat and spacing in metres."""
    r = cli("rows", CAY, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert 50 < d["spacing_m"] <= 96.0 + 1e-9  # eq 2: d_l <= L (1 - c) = 96 m
    for row in d["rows"]:
        assert 114.47 < row["start"][0] < 114.49 and 10.36 < row["start"][1] < 10.38


def test_the_frame_is_the_areas_and_a_launch_point_far_off_is_refused(tmp_path):
    """The planning frame is centred on the area alone: a launch point 50 km off changes neither the
    frame nor the rows (it had moved the centre and so bent the area: other rows); one 2,300 km off,
    a sign slip, is refused in one sentence naming the key (it had given an 'optimal' 6,124 min plan)."""
    from cppmodel.area.geometry import generate_rows
    from cppmodel.area.reader import load_instance

    text = CAY.read_text()
    base = load_instance(CAY)
    rows = generate_rows(base).rows
    for launch, ok in (("[114.9, 10.37]", True), ("[114.48, -10.37]", False)):
        path = tmp_path / "moved.toml"
        path.write_text("\n".join(f"launch = {launch}" if line.startswith("launch =") else line
                                  for line in text.splitlines()) + "\n")
        if ok:
            moved = load_instance(path)
            assert moved.projector.local_crs == base.projector.local_crs
            assert generate_rows(moved).rows == rows
            continue
        proc = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "solve", str(path)],
                              capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode == 2 and "key 'launch' is 2,293 km from the area" in proc.stderr
        assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
