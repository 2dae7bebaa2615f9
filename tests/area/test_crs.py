"""Tests for cppmodel.area.crs: the planning frame (AEQD), UTM zones, the Projector, the local metre frame.

Lon/lat instances are planned in an azimuthal equidistant frame centred on the area
(ground distances true to the geodesic within 1e-5); UTM zones, the frame before, stay
available as an explicit ``local_crs`` and are measured here as the comparison (0.054 %
long on the synthetic cay).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod, Transformer
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info

from cppmodel.errors import InputError
from cppmodel.area.crs import (Projector, aeqd_crs_for, frame_centre, local_frame_lonlat, parse_crs, to_wgs84,
                               utm_crs_for)

GEOD = Geod(ellps="WGS84")
CAY = [(114.4800, 10.3700), (114.4830, 10.3712), (114.4815, 10.3735), (114.4790, 10.3721)]

lons = st.floats(-179.5, 179.5, allow_nan=False)
lats = st.floats(-79.5, 83.5, allow_nan=False)


@pytest.mark.parametrize(
    "lon, lat, expected",
    [
        (114.48, 10.37, "EPSG:32650"),  # zone 50 spans 114..120 E
        (113.9, 10.37, "EPSG:32649"),
        (-3.7, 40.4, "EPSG:32630"),  # Madrid
        (151.2, -33.9, "EPSG:32756"),  # Sydney
        (-70.6, -33.4, "EPSG:32719"),  # Santiago
        (-180.0, 0.0, "EPSG:32601"),
        (180.0, 0.0, "EPSG:32660"),
        (0.0, -0.0001, "EPSG:32731"),
    ],
)
def test_utm_crs_for_known_points(lon, lat, expected):
    """Known points get the UTM zone (and hemisphere) that contains them."""
    assert utm_crs_for(lon, lat) == expected


@settings(max_examples=40, deadline=None)
@given(lons, lats)
def test_utm_crs_for_agrees_with_the_epsg_database(lon, lat):
    """The zone chosen is one whose EPSG area of use contains the point."""
    infos = query_utm_crs_info(datum_name="WGS 84", area_of_interest=AreaOfInterest(lon, lat, lon, lat))
    assert utm_crs_for(lon, lat) in {f"{i.auth_name}:{i.code}" for i in infos}


@pytest.mark.parametrize("lon, lat", [(181.0, 0.0), (0.0, 91.0), (math.nan, 0.0)])
def test_utm_crs_for_rejects_points_off_the_globe(lon, lat):
    """A point outside [-180, 180] x [-90, 90] is an InputError."""
    with pytest.raises(InputError):
        utm_crs_for(lon, lat)


def test_for_points_centres_an_aeqd_frame_on_the_points():
    """for_points plans in an azimuthal equidistant frame centred on the points' lon/lat box."""
    local = Projector.for_points("EPSG:4326", CAY).local_crs
    assert local == aeqd_crs_for(114.4810, 10.37175)
    assert local.startswith("+proj=aeqd +lat_0=10.3717500 +lon_0=114.4810000 ")
    x, y = Projector.for_points("EPSG:4326", CAY).to_local([(114.4810, 10.37175)])[0]
    assert abs(x) < 1e-6 and abs(y) < 1e-6  # the centre is (0, 0)


def test_frame_centre_across_the_antimeridian():
    """Points either side of 180 degrees are centred near 180, not near Greenwich."""
    lon, lat = frame_centre([(179.9, -17.0), (-179.9, -17.1)])
    assert abs(abs(lon) - 180.0) < 1e-9 and lat == pytest.approx(-17.05)
    proj = Projector.for_points("EPSG:4326", [(179.9, -17.0), (-179.9, -17.1)])
    (xa, _), (xb, _) = proj.to_local([(179.9, -17.0), (-179.9, -17.1)])
    assert abs(xa - xb) < 25_000  # 0.2 degrees of longitude apart, not 359.8


def test_for_points_converts_projected_points_to_lonlat_first():
    """Points in a projected CRS are converted to lon/lat before the frame is centred."""
    utm49 = Transformer.from_crs("EPSG:4326", "EPSG:32649", always_xy=True)
    pts = [utm49.transform(lon, lat) for lon, lat in CAY]
    assert Projector.for_points("EPSG:32649", pts).local_crs == aeqd_crs_for(114.4810, 10.37175)


def test_explicit_local_crs_wins():
    """A local_crs passed to for_points is used as it is (e.g. the UTM zone, utm_crs_for)."""
    assert Projector.for_points("EPSG:4326", CAY, local_crs="EPSG:32649").local_crs == "EPSG:32649"
    assert Projector.for_points("EPSG:4326", CAY, local_crs=utm_crs_for(*CAY[0])).local_crs == "EPSG:32650"


@settings(max_examples=60, deadline=None)
@given(lons, lats, st.lists(st.tuples(st.floats(-0.02, 0.02), st.floats(-0.02, 0.02)), min_size=1, max_size=6))
def test_projector_round_trip(lon, lat, offsets):
    """to_local then from_local gives back the lon/lat points within 1e-7 degrees."""
    pts = [(lon + dx, lat + dy) for dx, dy in offsets]
    proj = Projector.for_points("EPSG:4326", pts)
    back = proj.from_local(proj.to_local(pts))
    for (x0, y0), (x1, y1) in zip(pts, back):
        assert abs(x0 - x1) < 1e-7 and abs(y0 - y1) < 1e-7


@settings(max_examples=30, deadline=None)
@given(lons, lats)
def test_local_coordinates_are_ground_metres(lon, lat):
    """A local distance equals the geodesic distance (WGS 84) to 1e-7 on a small area."""
    a, b = (lon, lat), (lon + 0.003, lat + 0.002)
    (xa, ya), (xb, yb) = Projector.for_points("EPSG:4326", [a, b]).to_local([a, b])
    geodesic = GEOD.inv(a[0], a[1], b[0], b[1])[2]
    assert math.hypot(xb - xa, yb - ya) == pytest.approx(geodesic, rel=1e-7)


@settings(max_examples=15, deadline=None)
@given(st.floats(-179, 179), st.floats(-75, 75), st.integers(0, 2**32 - 1))
def test_aeqd_distances_within_1e5_over_60_km(lon, lat, seed):
    """Every distance between points of an area 60 km across agrees with the geodesic within 0.001 %."""
    import numpy as np

    rng = np.random.default_rng(seed)
    dlat = 30.0 / 111.0
    dlon = dlat / math.cos(math.radians(lat))
    pts = [(lon + x, lat + y) for x, y in zip(rng.uniform(-dlon, dlon, 12), rng.uniform(-dlat, dlat, 12))]
    pts += [(lon - dlon, lat - dlat), (lon + dlon, lat + dlat), (lon - dlon, lat + dlat)]
    xy = Projector.for_points("EPSG:4326", pts).to_local(pts)
    for i in range(len(pts)):
        for k in range(i + 1, len(pts)):
            g = GEOD.inv(*pts[i], *pts[k])[2]
            assert math.dist(xy[i], xy[k]) == pytest.approx(g, rel=1e-5)


def test_utm_comparison_on_the_cay():
    """The documented comparison: UTM grid metres are 0.054 % long on the cay, AEQD metres 1e-9."""
    a, b = (114.4770, 10.3690), (114.4850, 10.3685)
    g = GEOD.inv(*a, *b)[2]
    errors = {}
    for local in (None, "EPSG:32650"):
        (xa, ya), (xb, yb) = Projector.for_points("EPSG:4326", CAY, local_crs=local).to_local([a, b])
        errors[local] = math.hypot(xb - xa, yb - ya) / g - 1.0
    assert errors["EPSG:32650"] == pytest.approx(5.4e-4, abs=0.2e-4)
    assert abs(errors[None]) < 1e-8


def test_to_lonlat_inverts_to_local():
    """to_lonlat brings local metres back to (lon, lat) in that order."""
    proj = Projector.for_points("EPSG:4326", CAY)
    lon, lat = proj.to_lonlat(proj.to_local([CAY[1]]))[0]
    assert lon == pytest.approx(CAY[1][0], abs=1e-9) and lat == pytest.approx(CAY[1][1], abs=1e-9)


def test_metric_instance_crs_is_its_own_local_crs():
    """A projected metre CRS needs no local_crs and converts like pyproj itself."""
    proj = Projector("EPSG:32649")
    assert proj.local_crs == "EPSG:32649"
    pt = (780000.0, 1147000.0)
    assert proj.to_local([pt]) == [pt]
    expected = Transformer.from_crs("EPSG:32649", "EPSG:4326", always_xy=True).transform(*pt)
    assert proj.to_lonlat([pt])[0] == pytest.approx(expected, abs=1e-12)


def test_axis_order_is_lon_lat():
    """EPSG:4326 points are read as (lon, lat): the cay lies within a km of the frame's centre."""
    proj = Projector.for_points("EPSG:4326", CAY)
    x, y = proj.to_local([CAY[0]])[0]
    assert -300 < x < -100 and -300 < y < -100  # 114.4800 E is west of the centre, 10.3700 N south
    utm = Projector.for_points("EPSG:4326", CAY, local_crs="EPSG:32650")
    x, y = utm.to_local([CAY[0]])[0]
    assert 100_000 < x < 900_000 and 1_100_000 < y < 1_200_000  # UTM easting/northing at 10.37 N


def test_bad_crs_is_an_input_error():
    """An unknown CRS string gives the documented one-sentence InputError."""
    with pytest.raises(InputError, match=r"crs 'FOO' is not a coordinate reference system pyproj knows"):
        Projector("FOO")
    with pytest.raises(InputError, match="EPSG:4326"):
        parse_crs("EPSG:99999999")


@pytest.mark.parametrize("local", ["EPSG:4326", "EPSG:2263"])  # degrees; US survey feet
def test_non_metric_local_crs_is_an_input_error(local):
    """A local CRS that is not projected in metres is refused."""
    with pytest.raises(InputError, match="not a projected crs in metres"):
        Projector("EPSG:4326", local)


def test_geographic_crs_without_local_crs_is_an_input_error():
    """A lon/lat CRS alone cannot give metres, so Projector asks for a local CRS."""
    with pytest.raises(InputError, match="for_points"):
        Projector("EPSG:4326")


def test_for_points_without_points_is_an_input_error():
    """No points and no local_crs leaves nothing to choose a zone from."""
    with pytest.raises(InputError):
        Projector.for_points("EPSG:4326", [])


def test_unconvertible_point_is_an_input_error():
    """A point pyproj cannot convert raises InputError, not inf or a ProjError."""
    with pytest.raises(InputError, match="cannot be converted"):
        to_wgs84([(1e30, 5.0)], "EPSG:32649")


def test_local_frame_origin_maps_to_itself():
    """(0, 0) in the local frame is the origin."""
    assert local_frame_lonlat([(0.0, 0.0)], (114.48, 10.37))[0] == pytest.approx((114.48, 10.37), abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(lons, st.floats(-80, 80), st.floats(-20_000, 20_000), st.floats(-20_000, 20_000))
def test_local_frame_keeps_distance_and_bearing(lon0, lat0, x, y):
    """x east / y north metres land at distance hypot(x, y) and bearing atan2(x, y)."""
    lon, lat = local_frame_lonlat([(x, y)], (lon0, lat0))[0]
    azimuth, _, distance = GEOD.inv(lon0, lat0, lon, lat)
    assert distance == pytest.approx(math.hypot(x, y), abs=1e-3)  # 1 mm: PROJ's aeqd round trip
    if math.hypot(x, y) > 1.0:
        expected = math.degrees(math.atan2(x, y))
        assert (azimuth - expected + 180) % 360 - 180 == pytest.approx(0, abs=1e-4)


@pytest.mark.parametrize("origin", [(200.0, 0.0), (0.0, -95.0), ("a", 1), (1.0,)])
def test_local_frame_bad_origin_is_an_input_error(origin):
    """An origin that is not a (lon, lat) pair on the globe is refused."""
    with pytest.raises(InputError, match="origin"):
        local_frame_lonlat([(0.0, 0.0)], origin)
