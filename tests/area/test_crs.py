"""Tests for cppmodel.area.crs: UTM zones, the Projector and the local metre frame."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod, Transformer
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info

from cppmodel.errors import InputError
from cppmodel.area.crs import Projector, local_frame_lonlat, parse_crs, to_wgs84, utm_crs_for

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


def test_for_points_picks_the_utm_zone_of_the_centroid():
    """for_points chooses the UTM zone of the points' centroid."""
    assert Projector.for_points("EPSG:4326", CAY).local_crs == "EPSG:32650"
    assert Projector.for_points("EPSG:4326", [(-3.71, 40.41), (-3.69, 40.39)]).local_crs == "EPSG:32630"


def test_for_points_centroid_across_the_antimeridian():
    """Points either side of 180 degrees pick zone 60 or 1, not a zone near Greenwich."""
    local = Projector.for_points("EPSG:4326", [(179.9, -17.0), (-179.9, -17.1)]).local_crs
    assert local in ("EPSG:32760", "EPSG:32701")


def test_for_points_converts_projected_points_to_lonlat_first():
    """Points in a projected CRS are converted to lon/lat before the zone is chosen."""
    utm49 = Transformer.from_crs("EPSG:4326", "EPSG:32649", always_xy=True)
    pts = [utm49.transform(lon, lat) for lon, lat in CAY]
    assert Projector.for_points("EPSG:32649", pts).local_crs == "EPSG:32650"


def test_explicit_local_crs_wins():
    """A local_crs passed to for_points is used as it is."""
    assert Projector.for_points("EPSG:4326", CAY, local_crs="EPSG:32649").local_crs == "EPSG:32649"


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
def test_local_coordinates_are_metres(lon, lat):
    """A local distance equals the geodesic distance to within the UTM scale error."""
    a, b = (lon, lat), (lon + 0.003, lat + 0.002)
    (xa, ya), (xb, yb) = Projector.for_points("EPSG:4326", [a, b]).to_local([a, b])
    geodesic = GEOD.inv(a[0], a[1], b[0], b[1])[2]
    assert math.hypot(xb - xa, yb - ya) == pytest.approx(geodesic, rel=2e-3)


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
    """EPSG:4326 points are read as (lon, lat): a swapped point would land elsewhere."""
    proj = Projector.for_points("EPSG:4326", CAY)
    x, y = proj.to_local([CAY[0]])[0]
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
