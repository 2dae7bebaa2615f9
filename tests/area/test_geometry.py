"""Tests for cppmodel.area.geometry (section 2.1): eq 1, eq 2, the sweep direction and the rows."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from conftest import INSTANCES, appendix_b, convex_polygons, make_instance, min_width_brute
from cppmodel.area.geometry import (area_polygon, covered_fraction, footprint_width, generate_rows,
                               min_width_direction, row_count_and_spacing)
from cppmodel.area.reader import load_instance

PROPERTY = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def width(coords, angle_deg: float) -> float:
    """Extent of ``coords`` across lines at ``angle_deg`` (projection on their normal)."""
    a = math.radians(angle_deg)
    normal = np.array([-math.sin(a), math.cos(a)])
    p = np.asarray(coords, float) @ normal
    return float(p.max() - p.min())


def polygon_instance(coords, footprint, overlap, **options):
    """An instance over ``coords`` with the given camera and options, launch at the origin."""
    data = {
        "launch": [0.0, 0.0],
        "area": {"polygon": [list(c) for c in coords]},
        "sensor": {"footprint_m": footprint, "overlap": overlap},
        "fleet": {"uavs": 2, "speed_m_per_s": 12.5},
    }
    if options:
        data["options"] = options
    return make_instance(data)


# ---------------------------------------------------------------- eq 1, eq 2

def test_footprint_eq1():
    """Eq 1: L = H a / b."""
    assert footprint_width(160.0, 13.2, 8.8) == pytest.approx(240.0)
    assert footprint_width(100.0, 6.0, 4.0) == pytest.approx(150.0)


@pytest.mark.parametrize("h, L, c, n", [
    (1466.2, 240.0, 0.2, 8),     # Jinghong: 1466.2 / 192 = 7.64 -> 8
    (616.5, 180.0, 0.2, 5),      # Hongxiu: 616.5 / 144 = 4.28 -> 5
    (600.0, 200.0, 0.25, 4),     # exactly 4 strips of 150 m
    (10.0, 200.0, 0.2, 1),       # thinner than one strip
])
def test_row_count_and_spacing_eq2(h, L, c, n):
    """Eq 2: N = ceil(h / (L (1 - c))), d = h / N."""
    got_n, d = row_count_and_spacing(h, L, c)
    assert got_n == n
    assert d == pytest.approx(h / n)


# ---------------------------------------------------------------- the paper's islands

@pytest.mark.parametrize("island, key, tol, angle, n_rows, spacing", [
    ("jinghong", "jinghong_rows", 3.5, 7.0, 8, 183.276),
    ("hongxiu", "hongxiu_rows", 0.5, 10.0, 5, 123.305),
])
def test_rows_match_appendix_b(island, key, tol, angle, n_rows, spacing):
    """Regenerated rows hit Appendix B's turning points (left = start, right = end, rows in order)."""
    printed = appendix_b()["derived"][key]
    s = generate_rows(load_instance(INSTANCES / f"{island}.toml"))
    assert s.sweep_angle_deg == pytest.approx(angle, abs=1e-3)
    assert s.n_rows == n_rows == len(s.rows)
    assert s.spacing_m == pytest.approx(spacing, abs=0.01)
    for row, label in zip(s.rows, sorted(printed)):
        assert math.dist(row.start, printed[label]["left"]) < tol, (label, row.start)
        assert math.dist(row.end, printed[label]["right"]) < tol, (label, row.end)


def test_jinghong_h_min():
    """Jinghong's minimum width is the h_min = 1466.2 m the printed spacing implies."""
    s = generate_rows(load_instance(INSTANCES / "jinghong.toml"))
    assert s.h_min_m == pytest.approx(1466.2, abs=0.1)
    assert s.h_min_m == pytest.approx(s.n_rows * s.spacing_m)


def test_hole_splits_rows_into_segments_inside_the_area():
    """Middle Reef's lagoon splits rows: more segments than lines, each inside the area, ends on a ring."""
    inst = load_instance(INSTANCES / "middle_reef.toml")
    s = generate_rows(inst)
    poly = area_polygon(inst)
    assert len(s.rows) > s.n_rows
    rings = [poly.exterior, *poly.interiors]
    for row in s.rows:
        assert LineString([row.start, row.end]).within(poly.buffer(1e-6))
        for p in (row.start, row.end):
            assert min(r.distance(Point(p)) for r in rings) < 1e-6


@pytest.mark.parametrize("island", ["jinghong", "hongxiu", "middle_reef", "dunqian_shazhou"])
def test_extended_rows_cover_the_islands(island):
    """With options.extend_rows the strips cover every island, holes and bays included."""
    inst = replace(load_instance(INSTANCES / f"{island}.toml"), extend_rows=True)
    s = generate_rows(inst)
    assert covered_fraction(area_polygon(inst), s.rows, s.footprint_m) >= 1 - 1e-9


def test_plain_rows_leave_corners_uncovered():
    """Without extend_rows a trapezoid's slanted ends are not wholly covered (so the check can fail)."""
    inst = load_instance(INSTANCES / "jinghong.toml")
    s = generate_rows(inst)
    assert covered_fraction(area_polygon(inst), s.rows, s.footprint_m) < 0.999


def test_given_rows_are_kept_as_they_are():
    """An instance's [[rows]] are used unchanged, the angle and spacing read off them."""
    inst = make_instance({"launch": [0, 0], "fleet": {"uavs": 1, "speed_m_per_s": 10.0},
                          "rows": [{"start": [0, 0], "end": [100, 100]},
                                   {"start": [0, 50], "end": [100, 150]}]})
    s = generate_rows(inst)
    assert [r.start for r in s.rows] == [(0.0, 0.0), (0.0, 50.0)]
    assert s.sweep_angle_deg == pytest.approx(45.0)
    assert s.spacing_m == pytest.approx(50 / math.sqrt(2))


# ---------------------------------------------------------------- properties on random convex areas

@PROPERTY
@given(coords=convex_polygons(), footprint=st.floats(60.0, 600.0), overlap=st.floats(0.0, 0.5))
def test_eq2_holds_exactly(coords, footprint, overlap):
    """n_rows = ceil(h / (L (1 - c))) and spacing = h / n, with h the area's minimum width."""
    s = generate_rows(polygon_instance(coords, footprint, overlap))
    assert s.n_rows == math.ceil(s.h_min_m / (footprint * (1 - overlap)))
    assert s.spacing_m == pytest.approx(s.h_min_m / s.n_rows, rel=1e-12)
    assert s.h_min_m == pytest.approx(min_width_brute(coords), rel=1e-9)


@PROPERTY
@given(coords=convex_polygons())
def test_sweep_direction_has_minimum_width(coords):
    """No whole degree and no hull-edge angle is narrower than h_min; the returned angle has width h_min."""
    angle, h_min = min_width_direction(Polygon(coords), "calipers")
    assert 0.0 <= angle < 180.0
    assert width(coords, angle) == pytest.approx(h_min, rel=1e-9)
    tol = 1e-9 * max(1.0, h_min)
    for d in range(180):
        assert width(coords, d) >= h_min - tol
    pts = np.asarray(coords)
    for p, q in zip(pts, np.roll(pts, -1, axis=0)):
        edge_angle = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0]))
        assert width(coords, edge_angle) >= h_min - tol


@PROPERTY
@given(coords=convex_polygons())
def test_degree_sweep_is_the_best_whole_degree(coords):
    """The 'degrees' sweep returns a whole degree no wider than any other whole degree."""
    angle, h = min_width_direction(Polygon(coords), "degrees")
    assert angle == int(angle) and 0 <= angle < 180
    assert h == pytest.approx(width(coords, angle), rel=1e-12)
    assert all(h <= width(coords, d) + 1e-9 for d in range(180))


@PROPERTY
@given(coords=convex_polygons(), footprint=st.floats(60.0, 600.0), overlap=st.floats(0.0, 0.5))
def test_rows_are_parallel_evenly_spaced_and_end_on_the_boundary(coords, footprint, overlap):
    """One row per line on a convex area, parallel to the sweep, at d/2 + i d, both ends on the boundary."""
    s = generate_rows(polygon_instance(coords, footprint, overlap))
    poly = Polygon(coords)
    assert len(s.rows) == s.n_rows
    a = math.radians(s.sweep_angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    normal = np.array([-math.sin(a), math.cos(a)])
    proj = np.asarray(coords) @ normal
    offsets = sorted(float(np.dot(r.start, normal)) for r in s.rows)
    # measured from one side of the area or the other: the order across it is free
    lo = float(proj.min())
    expected = [lo + s.spacing_m / 2 + i * s.spacing_m for i in range(s.n_rows)]
    assert offsets == pytest.approx(expected, abs=1e-6)
    for row in s.rows:
        assert abs(np.dot(np.subtract(row.end, row.start), normal)) < 1e-6
        assert np.dot(np.subtract(row.end, row.start), u) > 0  # start is the end lower along u
        for p in (row.start, row.end):
            assert poly.exterior.distance(Point(p)) < 1e-6
        assert poly.buffer(1e-6).contains(LineString([row.start, row.end]))


@PROPERTY
@given(coords=convex_polygons(), footprint=st.floats(60.0, 600.0), overlap=st.floats(0.0, 0.5))
def test_extended_rows_cover_the_whole_area(coords, footprint, overlap):
    """With options.extend_rows = true the footprint strips cover the whole area."""
    inst = polygon_instance(coords, footprint, overlap, extend_rows=True)
    s = generate_rows(inst)
    assert covered_fraction(Polygon(coords), s.rows, footprint) >= 1 - 1e-9


@PROPERTY
@given(coords=convex_polygons(), footprint=st.floats(60.0, 600.0), overlap=st.floats(0.0, 0.5))
def test_degree_sweep_rows_follow_eq2_at_their_angle(coords, footprint, overlap):
    """With options.sweep = 'degrees' the rows run at a whole degree and eq 2 uses that angle's width."""
    s = generate_rows(polygon_instance(coords, footprint, overlap, sweep="degrees"))
    assert s.sweep_angle_deg == int(s.sweep_angle_deg)
    assert s.h_min_m == pytest.approx(width(coords, s.sweep_angle_deg), rel=1e-9)
    assert s.n_rows == math.ceil(s.h_min_m / (footprint * (1 - overlap)))
