"""Tests for areas from vector files (cppmodel.area.vector, ``[area] file/layer/feature``).

The acceptance test: a GeoJSON and a KML file of the same polygon give the same rows as
the polygon typed into the instance. GeoPackage and Shapefile are written here with
pyogrio (its bundled GDAL) and must give the same rows too; every ambiguous or broken
file is one sentence naming the file and the feature.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import MultiPolygon, Point as ShPoint, Polygon

from conftest import INSTANCES, make_instance
from cppmodel.area.geometry import generate_rows
from cppmodel.area.reader import load_instance, parse_instance
from cppmodel.area.vector import read_area
from cppmodel.errors import InputError

GEO = INSTANCES / "geo"
SHELL = [(114.4770, 10.3690), (114.4850, 10.3685), (114.4880, 10.3715), (114.4830, 10.3745), (114.4775, 10.3730)]
HOLE = [(114.4810, 10.3705), (114.4830, 10.3705), (114.4830, 10.3720), (114.4810, 10.3720)]
BASE = {"launch": [114.4755, 10.3680], "sensor": {"footprint_m": 120.0, "overlap": 0.2},
        "fleet": {"uavs": 2, "speed_m_per_s": 12.5}}


def same_rows(a, b, tol=1e-6):
    """Two row lists equal, end for end, to ``tol`` metres."""
    assert len(a) == len(b)
    for r, s in zip(a, b):
        assert math.dist(r.start, s.start) < tol and math.dist(r.end, s.end) < tol


def inline_rows(shell=SHELL, holes=(HOLE,)):
    data = dict(BASE, crs="EPSG:4326", area={"polygon": [list(p) for p in shell],
                                             "holes": [[list(p) for p in h] for h in holes]})
    return generate_rows(make_instance(data)).rows


def file_instance(path, **area):
    return parse_instance(dict(BASE, area={"file": path.name, **area}), str(path.parent / "inst.toml"))


def geojson(path, features):
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": props, "geometry": shapely.geometry.mapping(g)} for g, props in features]}))
    return path


def kml(path, shell, holes):
    def coords(ring):
        return " ".join(f"{x},{y},0" for x, y in list(ring) + [ring[0]])

    inner = "".join(f"<innerBoundaryIs><LinearRing><coordinates>{coords(h)}</coordinates></LinearRing>"
                    "</innerBoundaryIs>" for h in holes)
    path.write_text('<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
                    "<name>cays</name><Placemark><name>Cay</name><Polygon><outerBoundaryIs><LinearRing>"
                    f"<coordinates>{coords(shell)}</coordinates></LinearRing></outerBoundaryIs>{inner}</Polygon>"
                    "</Placemark></Document></kml>")
    return path


def ogr(path, driver, geoms, names, crs="EPSG:4326", layer=None, append=False):
    """Write polygons with a ``name`` field through pyogrio's GDAL (GeoPackage, Shapefile, ...)."""
    from pyogrio.raw import write

    write(str(path), np.array([g.wkb for g in geoms], dtype=object), [np.array(names, dtype=object)], ["name"],
          driver=driver, crs=crs, geometry_type="Polygon", layer=layer, append=append)
    return path


# ---------------------------------------------------------------- the same rows from every format

def test_shipped_geojson_and_kml_give_the_inline_rows():
    """instances/geo: sand_cay.geojson, sand_cay.kml and the polygon typed into sand_cay_lonlat.toml: same rows."""
    inline = generate_rows(load_instance(GEO / "sand_cay_lonlat.toml")).rows
    same_rows(generate_rows(load_instance(GEO / "sand_cay_geojson.toml")).rows, inline)
    kml_inst = parse_instance(dict(BASE, area={"file": "sand_cay.kml"}), str(GEO / "x.toml"))
    same_rows(generate_rows(kml_inst).rows, inline)


@pytest.mark.parametrize("fmt", ["geojson", "kml", "gpkg", "shp"])
def test_every_format_with_a_hole_gives_the_inline_rows(tmp_path, fmt):
    """GeoJSON, KML, GeoPackage and Shapefile of one polygon with a hole: the rows of the inline polygon."""
    poly = Polygon(SHELL, [HOLE])
    if fmt == "geojson":
        path = geojson(tmp_path / "cay.geojson", [(poly, {"name": "Cay"})])
    elif fmt == "kml":
        path = kml(tmp_path / "cay.kml", SHELL, [HOLE])
    else:
        path = ogr(tmp_path / f"cay.{fmt}", {"gpkg": "GPKG", "shp": "ESRI Shapefile"}[fmt], [poly], ["Cay"])
    inst = file_instance(path)
    assert inst.crs == "EPSG:4326" and len(inst.holes) == 1
    rows = generate_rows(inst).rows
    same_rows(rows, inline_rows())
    assert any(Polygon(inst.holes[0]).buffer(1.0).intersects(shapely.LineString([r.start, r.end])) for r in rows)


def test_projected_file_is_planned_on_the_ground(tmp_path):
    """A GeoPackage in UTM metres: its CRS becomes the instance's; the rows match the lon/lat polygon's."""
    from pyproj import Transformer

    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32650", always_xy=True)
    shell = [to_utm.transform(*p) for p in SHELL]
    hole = [to_utm.transform(*p) for p in HOLE]
    ogr(tmp_path / "utm.gpkg", "GPKG", [Polygon(shell, [hole])], ["Cay"], crs="EPSG:32650")
    launch = list(to_utm.transform(*BASE["launch"]))
    inst = parse_instance(dict(BASE, launch=launch, area={"file": "utm.gpkg"}), str(tmp_path / "i.toml"))
    assert inst.crs == "EPSG:32650" and inst.projector.local_crs.startswith("+proj=aeqd")
    ours, inline = (sorted(rows, key=lambda r: (round(r.start[1], 1), round(r.start[0], 1)))
                    for rows in (generate_rows(inst).rows, inline_rows()))
    same_rows(ours, inline, tol=0.05)  # straight edges in UTM vs lon/lat: cm (the cells' order may differ)


def test_instance_crs_converts_the_file(tmp_path):
    """An instance that names its own crs gets the area converted into it (launch and targets in that crs)."""
    from pyproj import Transformer

    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32650", always_xy=True)
    path = ogr(tmp_path / "utm.gpkg", "GPKG", [Polygon([to_utm.transform(*p) for p in SHELL])], ["Cay"],
               crs="EPSG:32650")
    inst = parse_instance(dict(BASE, crs="EPSG:4326", area={"file": path.name}), str(tmp_path / "i.toml"))
    assert inst.crs == "EPSG:4326"
    back = inst.to_output(inst.polygon)
    assert max(math.dist(p, q) for p, q in zip(back, SHELL)) < 1e-7


# ---------------------------------------------------------------- choosing a layer and a feature

@pytest.fixture
def two_cays(tmp_path):
    """A GeoJSON of two polygons and a point."""
    north = Polygon(SHELL)
    south = shapely.affinity.translate(north, 0.0, -0.01)
    return geojson(tmp_path / "two.geojson", [(north, {"name": "North", "id": 7}),
                                              (ShPoint(114.48, 10.37), {"name": "Beacon"}),
                                              (south, {"name": "South", "id": 9})])


def test_several_polygons_need_a_feature(two_cays):
    """Two polygons and no feature: an error naming the file and listing both, with their areas."""
    with pytest.raises(InputError) as e:
        file_instance(two_cays)
    msg = str(e.value)
    assert "two.geojson" in msg and "feature 0 'North'" in msg and "feature 2 'South'" in msg and "km2" in msg
    assert "area.feature" in msg and "\n" not in msg


@pytest.mark.parametrize("feature, north", [(0, True), (2, False), ("South", False), ("North", True), ("9", False)])
def test_feature_by_index_name_or_id(two_cays, feature, north):
    """feature = an index from 0, or a name/id attribute value, chooses that polygon."""
    inst = file_instance(two_cays, feature=feature)
    lat = max(inst.to_output(inst.polygon), key=lambda p: p[1])[1]
    assert (lat > 10.37) == north


@pytest.mark.parametrize("feature, phrase", [(1, "feature 1 'Beacon' is a Point"), (5, "has no feature 5"),
                                             ("Nowhere", "no feature whose name/id")])
def test_bad_feature_is_one_sentence(two_cays, feature, phrase):
    """A feature that is not a polygon, or is not there: the file, the feature and what is there."""
    with pytest.raises(InputError, match=phrase) as e:
        file_instance(two_cays, feature=feature)
    assert "two.geojson" in str(e.value) and "'North'" in str(e.value)


def test_multipolygon_is_refused_with_its_parts(tmp_path):
    """A MultiPolygon of two parts: cppmodel plans one polygon, and the message says how many parts."""
    mp = MultiPolygon([Polygon(SHELL), shapely.affinity.translate(Polygon(SHELL), 0.0, -0.01)])
    path = geojson(tmp_path / "multi.geojson", [(mp, {"name": "Both"})])
    with pytest.raises(InputError, match=r"multi.geojson: feature 0 'Both' is a MultiPolygon of 2 polygons"):
        file_instance(path)


def test_invalid_polygon_names_the_feature(tmp_path):
    """A self-intersecting polygon in the file: the file, the feature and GEOS's reason."""
    bow = Polygon([(114.47, 10.36), (114.49, 10.38), (114.49, 10.36), (114.47, 10.38)])
    path = geojson(tmp_path / "bow.geojson", [(bow, {"name": "Bow"})])
    with pytest.raises(InputError, match=r"bow.geojson: feature 0 'Bow' is not a simple polygon \(Self-intersection"):
        file_instance(path)


def test_several_layers_need_a_layer(tmp_path):
    """A GeoPackage of two polygon layers: listed without area.layer; chosen by name or index."""
    path = tmp_path / "two.gpkg"
    ogr(path, "GPKG", [Polygon(SHELL)], ["A"], layer="north")
    ogr(path, "GPKG", [shapely.affinity.translate(Polygon(SHELL), 0.0, -0.01)], ["B"], layer="south", append=True)
    with pytest.raises(InputError, match=r"two.gpkg: has 2 layers \(0 'north', 1 'south'\); choose one with area.layer"):
        file_instance(path)
    assert read_area(path, "south").shell == read_area(path, 1).shell != read_area(path, "north").shell
    with pytest.raises(InputError, match="has no layer 'east'"):
        file_instance(path, layer="east")


# ---------------------------------------------------------------- the instance keys

@pytest.mark.parametrize("area, phrase", [
    ({"file": "nope.geojson"}, "key 'area.file' names no file"),
    ({"file": "sand_cay.geojson", "polygon": [[0, 0], [1, 0], [0, 1]]}, "key 'area.polygon' and area.file"),
    ({"polygon": [[0, 0], [1, 0], [0, 1]], "feature": 0}, "key 'area.feature' needs area.file"),
    ({"file": "sand_cay.geojson", "feature": -1}, "key 'area.feature' must be an index from 0 or a name"),
    ({"file": "sand_cay.geojson", "layer": [1]}, "key 'area.layer' must be an index from 0 or a name"),
    ({"file": 3}, "key 'area.file' must be a path"),
])
def test_area_file_keys_are_checked(area, phrase):
    """[area] file/layer/feature: each mistake is one sentence naming the instance file and the key."""
    with pytest.raises(InputError, match=phrase) as e:
        parse_instance(dict(BASE, area=area), str(GEO / "x.toml"))
    assert str(e.value).startswith(str(GEO / "x.toml"))


def test_not_a_vector_file(tmp_path):
    """A file GDAL cannot read: the file is named."""
    (tmp_path / "cay.geojson").write_text("not json at all")
    with pytest.raises(InputError, match="cay.geojson: not a vector file GDAL can read"):
        file_instance(tmp_path / "cay.geojson")


def test_a_table_without_geometry_is_one_sentence(tmp_path):
    """A CSV is a vector source to GDAL but has no polygons: one sentence (a TypeError before)."""
    from cppmodel.errors import InputError

    (tmp_path / "x.csv").write_text("a,b\n1,2\n")
    d = {"name": "t", "launch": [0.0, 0.0], "area": {"file": "x.csv"}, "sensor": {"footprint_m": 100.0},
         "fleet": {"uavs": 2, "speed_m_per_s": 12.5}}
    with pytest.raises(InputError, match="has no geometry column"):
        make_instance(d, str(tmp_path / "i.toml"))
