"""A lon/lat instance end to end: plan in UTM, report in lon/lat, export all four formats."""

from __future__ import annotations

import json
import math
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


def test_plan_is_in_lonlat_and_times_are_metric(solved):
    """Routes come back in lon/lat near the cay; times recomputed on the sphere match the plan."""
    plan, _ = solved
    assert plan["crs"] == "EPSG:4326" and plan["local_crs"] == "EPSG:32650"
    for u in plan["uavs"]:
        for lon, lat in u["route"]:
            assert 114.47 < lon < 114.49 and 10.36 < lat < 10.38
    # haversine length / speed + delay = reported time (to the UTM scale error, here ~0.13 %)
    R = 6371008.8
    for k, u in enumerate(plan["uavs"], start=1):
        if not u["route"]:
            continue
        d = 0.0
        for (a, b), (c, e) in zip(u["route"], u["route"][1:]):
            p1, p2, dl = math.radians(b), math.radians(e), math.radians(c - a)
            h = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
            d += 2 * R * math.asin(math.sqrt(h))
        flight = d / (12.5 * 60)
        assert u["flight_min"] == pytest.approx(flight, rel=2e-3)  # UTM scale error off the central meridian
        assert u["launch_delay_min"] == pytest.approx(2.0 * k)  # one operator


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
