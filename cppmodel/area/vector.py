"""Areas from vector files: GeoJSON, KML, GeoPackage, Shapefile (``[area] file = ...``).

Files are read through pyogrio, which ships GDAL in its wheels (no system GDAL): every
format GDAL reads, each with its own CRS. KML is read by GDAL's LIBKML driver (Google
Earth's files: Placemarks, Folders as layers, ``outerBoundaryIs``/``innerBoundaryIs``);
pyogrio's wheel carries it (``pyogrio.list_drivers()``), so no KML code of our own is
needed (GDAL's read-only KML driver, also in the wheel, reads the same Placemark
polygons should a build lack LIBKML). GeoJSON is WGS 84 lon/lat by definition (RFC 7946).

One polygon is planned: ``layer`` chooses the layer (name or index from 0) where a file
has several, ``feature`` the feature (index from 0 in the layer's order, or the value of
a name/id attribute) where a layer has several polygons. Holes come with the polygon.
A multipolygon of several parts, a layer of several polygons without ``feature``, a
file of several layers without ``layer`` are errors that list what is there. Every
message names the file and the feature.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.validation import explain_validity

from cppmodel.area.model import Point
from cppmodel.errors import InputError
from cppmodel.tables import require_file

NAME_FIELDS = ("name", "id", "title", "label")  # attributes a string `feature` is matched against


@dataclass(frozen=True)
class VectorArea:
    """One polygon read from a vector file, in the file's own CRS (``crs`` None if it has none)."""

    shell: tuple[Point, ...]
    holes: tuple[tuple[Point, ...], ...]
    crs: str | None
    path: str
    layer: str
    feature: str  # how messages name it: "feature 0 'North cay'"


@dataclass(frozen=True)
class _Feature:
    index: int
    label: str
    geom: object
    values: dict


def _ogr():
    import pyogrio
    from pyogrio import raw

    return pyogrio, raw


def layers(path: str | Path) -> list[tuple[str, str]]:
    """The file's layers as (name, geometry type)."""
    pyogrio, _ = _ogr()
    p = _existing(path)
    try:
        return [(str(n), str(g)) for n, g in pyogrio.list_layers(p)]
    except Exception as exc:  # pyogrio's DataSourceError and friends: not a vector file
        raise InputError(f"{path}: not a vector file GDAL can read ({_first_line(exc)}).") from None


def _existing(path: str | Path) -> str:
    return str(require_file(path, "area", "an area file (GeoJSON, KML, GeoPackage, Shapefile)"))


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0].rstrip(".") if str(exc).strip() else type(exc).__name__


def features(path: str | Path, layer: str) -> tuple[list[_Feature], str | None]:
    """Every feature of ``layer`` (2-D geometry, attribute values) and the layer's CRS."""
    _, raw = _ogr()
    try:
        meta, _, geoms, values = raw.read(_existing(path), layer=layer, force_2d=True)
    except Exception as exc:
        raise InputError(f"{path}: layer {layer!r} cannot be read ({_first_line(exc)}).") from None
    if geoms is None:  # a table without geometry (a CSV, a DBF): GDAL reads it, but it has no polygons
        raise InputError(f"{path}: layer {layer!r} has no geometry column; give a file with polygons "
                         "(GeoJSON, KML, GeoPackage, Shapefile).")
    names = [str(f) for f in meta["fields"]]
    out = []
    for i, wkb in enumerate(geoms):
        vals = {n: _plain(v[i]) for n, v in zip(names, values)}
        name = next((vals[n] for n in names if n.lower() == "name" and vals[n] not in (None, "")), None)
        label = f"feature {i}" + (f" {name!r}" if name is not None else "")
        out.append(_Feature(i, label, None if wkb is None else shapely.from_wkb(wkb), vals))
    return out, meta.get("crs")


def _plain(v):
    """An attribute value as a plain Python value (numpy scalars, NaN -> None)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and v != v:
        return None
    return v


def _as_text(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def _polygonal(f: _Feature) -> bool:
    return f.geom is not None and f.geom.geom_type in ("Polygon", "MultiPolygon") and not f.geom.is_empty


def area_text(geom, crs: str | None) -> str:
    """A polygon's area for messages: km2 on the ellipsoid (lon/lat) or in a projected CRS."""
    if crs is None:
        return f"{geom.area:.6g} square units"
    from pyproj import Geod

    from cppmodel.area.crs import parse_crs

    c = parse_crs(crs)
    a = abs(Geod(ellps="WGS84").geometry_area_perimeter(geom)[0]) if c.is_geographic else geom.area
    return f"{a / 1e6:.4g} km2"


def _describe(fs: list[_Feature], crs: str | None) -> str:
    return ", ".join(f"{f.label} ({f.geom.geom_type}, {area_text(f.geom, crs)})" for f in fs)


def choose_layer(path: str | Path, layer: str | int | None) -> str:
    """The layer named (or numbered) ``layer``; the only one, or the only one with polygons."""
    found = layers(path)
    names = [n for n, _ in found]
    if isinstance(layer, int):
        if not 0 <= layer < len(names):
            raise InputError(f"{path}: has no layer {layer}; its layers are {_listing(names)}.")
        return names[layer]
    if layer is not None:
        if layer not in names:
            raise InputError(f"{path}: has no layer {layer!r}; its layers are {_listing(names)}.")
        return layer
    if len(names) == 1:
        return names[0]
    with_polygons = [n for n in names if any(_polygonal(f) for f in features(path, n)[0])]
    if len(with_polygons) == 1:
        return with_polygons[0]
    raise InputError(f"{path}: has {len(names)} layers ({_listing(names)}); choose one with area.layer.")


def _listing(names: list[str]) -> str:
    return ", ".join(f"{i} {n!r}" for i, n in enumerate(names)) or "none"


def choose_feature(path: str | Path, layer: str, fs: list[_Feature], feature: int | str | None,
                   crs: str | None = None) -> _Feature:
    """The feature numbered or named ``feature``; the layer's only polygon when None."""
    polys = [f for f in fs if _polygonal(f)]
    where = f"{path}: layer {layer!r}"
    if feature is None:
        if len(polys) == 1:
            return polys[0]
        if not polys:
            raise InputError(f"{where} has no polygon feature ({len(fs)} features of other types).")
        raise InputError(f"{where} has {len(polys)} polygon features, {_describe(polys, crs)}; "
                         "choose one with area.feature (its index or name).")
    if isinstance(feature, int):
        if not 0 <= feature < len(fs):
            raise InputError(f"{where} has no feature {feature} (it has {len(fs)}, from 0); its polygon features "
                             f"are {_describe(polys, crs) or 'none'}.")
        chosen = [fs[feature]]
    else:
        chosen = [f for f in fs if any(k.lower() in NAME_FIELDS and v is not None and _as_text(v) == feature
                                       for k, v in f.values.items())]
        if not chosen:
            raise InputError(f"{where} has no feature whose {'/'.join(NAME_FIELDS)} is {feature!r}; "
                             f"its polygon features are {_describe(polys, crs) or 'none'}.")
        if len(chosen) > 1:
            raise InputError(f"{where} has {len(chosen)} features named {feature!r} ({_describe(chosen, crs)}); "
                             "choose one by its index with area.feature.")
    f = chosen[0]
    if not _polygonal(f):
        kind = "no geometry" if f.geom is None else f"a {f.geom.geom_type}"
        raise InputError(f"{where}: {f.label} is {kind}, not a polygon; its polygon features are "
                         f"{_describe(polys, crs) or 'none'}.")
    return f


def _one_polygon(path: str | Path, f: _Feature, crs: str | None) -> Polygon:
    g = f.geom
    if isinstance(g, MultiPolygon):
        parts = list(g.geoms)
        if len(parts) > 1:
            areas = ", ".join(area_text(p, crs) for p in parts)
            raise InputError(f"{path}: {f.label} is a MultiPolygon of {len(parts)} polygons ({areas}); cppmodel "
                             "plans one polygon: split it into single parts and choose one with area.feature.")
        g = parts[0]
    if not g.is_valid:
        raise InputError(f"{path}: {f.label} is not a simple polygon ({explain_validity(g)}); fix it in the file.")
    return g


def _ring(coords) -> tuple[Point, ...]:
    pts = [(float(x), float(y)) for x, y in np.asarray(coords)[:, :2]]
    if len(pts) > 3 and pts[0] == pts[-1]:
        pts = pts[:-1]
    return tuple(pts)


SIDECARS = (".shx", ".dbf", ".prj", ".cpg", ".qix", ".sbn", ".sbx")  # a Shapefile is read with these beside it


def area_files(path: str | Path) -> list[Path]:
    """The files an area file is read from: itself, and for a Shapefile its sidecars (any case)."""
    f = Path(path)
    if f.suffix.lower() != ".shp" or not f.parent.is_dir():
        return [f]
    return [f] + sorted(q for q in f.parent.iterdir() if q.stem == f.stem and q.suffix.lower() in SIDECARS)


def read_area(path: str | Path, layer: str | int | None = None, feature: int | str | None = None) -> VectorArea:
    """Read one polygon (holes included) from a vector file.

    Parameters
    ----------
    path : str or Path
        A GeoJSON, KML, GeoPackage, Shapefile or other file GDAL reads.
    layer : str or int, optional
        The layer's name or index (needed only where several layers hold polygons).
    feature : int or str, optional
        The feature's index in the layer (from 0) or the value of its name/id attribute
        (needed only where the layer holds several polygons).

    Raises
    ------
    InputError
        One sentence naming the file and the feature: a missing file, an unreadable one,
        an ambiguous choice (listing what is there), a multipolygon, an invalid polygon.
    """
    name = choose_layer(path, layer)
    fs, crs = features(path, name)
    f = choose_feature(path, name, fs, feature, crs)
    g = _one_polygon(path, f, crs)
    return VectorArea(_ring(g.exterior.coords), tuple(_ring(h.coords) for h in g.interiors),
                      None if crs is None else str(crs), str(path), name, f.label)


def in_crs(area: VectorArea, crs: str) -> VectorArea:
    """The same area with its coordinates in ``crs`` (unchanged when the file's CRS is ``crs``).

    An area file without a CRS is taken to be in ``crs`` already.

    Raises
    ------
    InputError
        If a CRS is unknown or a point cannot be converted.
    """
    from pyproj import Transformer

    from cppmodel.area.crs import parse_crs

    if area.crs is None:
        return area
    src, dst = parse_crs(area.crs), parse_crs(crs)
    if src.equals(dst, ignore_axis_order=True):
        return area
    tr = Transformer.from_crs(src, dst, always_xy=True)

    def conv(ring):
        xs, ys = tr.transform([p[0] for p in ring], [p[1] for p in ring])
        out = tuple((float(x), float(y)) for x, y in zip(xs, ys))
        if not all(np.isfinite(c) for pt in out for c in pt):
            raise InputError(f"{area.path}: {area.feature} cannot be converted from {area.crs} to {crs}.")
        return out

    return VectorArea(conv(area.shell), tuple(conv(h) for h in area.holes), crs, area.path, area.layer,
                      area.feature)
