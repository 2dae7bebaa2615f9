"""Coordinate reference systems: from an instance's CRS to metres and to lon/lat.

Planning frame: a lon/lat (or any) instance is planned in a local azimuthal
equidistant frame centred on its points (``+proj=aeqd``, WGS 84 ellipsoid,
:func:`aeqd_crs_for`), where straight-line metres agree with the geodesic to better
than 1e-5 relative for points within about 45 km of the centre, an area some 60 km
across (measured: 2e-6 at 20 km, 8e-6 at 50 km corners; the scale error grows as
``(rho / R)**2 / 6``). UTM grid metres, the frame before, are off by the
zone's scale factor (0.9996 on the central meridian, up to 1.001 at its edges):
0.054 % on the synthetic Spratly cay of instances/geo. An explicit ``local_crs`` still wins.

Every transformer here is built with ``always_xy=True``, so points are always
``(x, y)`` pairs and geographic points are always ``(lon, lat)``, whatever axis
order the CRS's own definition uses (EPSG:4326 officially says lat, lon).

Bad input (an unknown CRS, a CRS that is not metric where metres are needed, a
point that cannot be converted) raises :class:`~cppmodel.errors.InputError`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from pyproj import CRS, Transformer
from pyproj.exceptions import CRSError, ProjError

from cppmodel.errors import InputError

WGS84 = "EPSG:4326"

Point = tuple[float, float]

__all__ = [
    "WGS84",
    "Projector",
    "aeqd_crs_for",
    "frame_centre",
    "local_frame_lonlat",
    "parse_crs",
    "to_wgs84",
    "utm_crs_for",
]


def parse_crs(crs: str) -> CRS:
    """Return the pyproj CRS for ``crs``.

    Raises
    ------
    InputError
        If pyproj does not know ``crs``.
    """
    try:
        return CRS.from_user_input(crs)
    except (CRSError, TypeError, ValueError):
        raise InputError(
            f"crs {crs!r} is not a coordinate reference system pyproj knows; "
            'use e.g. "EPSG:4326".'
        ) from None


def _is_metric(crs: CRS) -> bool:
    """True when ``crs`` is projected with both horizontal axes in metres."""
    axes = crs.axis_info[:2]
    return crs.is_projected and len(axes) == 2 and all(a.unit_name in ("metre", "meter") for a in axes)


def _check_lonlat(lon: float, lat: float, what: str) -> None:
    """Raise InputError unless (lon, lat) is a finite point on the globe."""
    if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180 and -90 <= lat <= 90):
        raise InputError(
            f"{what} ({lon}, {lat}) is not a (lon, lat) point; "
            "longitude must be in [-180, 180] and latitude in [-90, 90] degrees."
        )


def utm_crs_for(lon: float, lat: float) -> str:
    """Return the EPSG code of the WGS 84 UTM zone containing a point.

    Standard 6-degree zones are used (as in the EPSG definitions of the zones; the
    Norway and Svalbard exceptions of the military grid are not applied).

    Parameters
    ----------
    lon, lat : float
        Longitude and latitude in degrees (WGS 84).

    Returns
    -------
    str
        ``"EPSG:326NN"`` north of the equator (and on it), ``"EPSG:327NN"`` south.
    """
    _check_lonlat(lon, lat, "point")
    zone = min(math.floor(lon / 6.0) + 31, 60)  # not (lon + 180) / 6: that rounds -1e-20 to zone 31
    return f"EPSG:{32600 + zone if lat >= 0 else 32700 + zone}"


def aeqd_crs_for(lon: float, lat: float) -> str:
    """Return the PROJ string of an azimuthal equidistant frame centred on a point.

    Distances and bearings from the centre are exact on the WGS 84 ellipsoid; other
    distances within a few tens of km agree with the geodesic to about 1e-6.

    Parameters
    ----------
    lon, lat : float
        The centre, degrees (WGS 84); rounded to 1e-7 degrees (1 cm) for a readable name.

    Returns
    -------
    str
        ``"+proj=aeqd +lat_0=.. +lon_0=.. +datum=WGS84 +units=m +no_defs"``.
    """
    _check_lonlat(lon, lat, "centre")
    return f"+proj=aeqd +lat_0={lat:.7f} +lon_0={lon:.7f} +datum=WGS84 +units=m +no_defs"


def frame_centre(lonlat: Sequence[Sequence[float]]) -> Point:
    """The centre of the points' lon/lat bounding box (safe across the antimeridian).

    Longitudes are unwrapped around their circular mean before the box is taken, so
    points either side of 180 degrees have their centre near 180, not near 0.
    """
    lons = np.asarray([p[0] for p in lonlat], float)
    lats = np.asarray([p[1] for p in lonlat], float)
    r = np.radians(lons)
    mean = math.degrees(math.atan2(np.sin(r).mean(), np.cos(r).mean()))
    unwrapped = mean + (lons - mean + 180.0) % 360.0 - 180.0
    lon = (unwrapped.min() + unwrapped.max()) / 2.0
    lon = (lon + 180.0) % 360.0 - 180.0
    return float(lon), float((lats.min() + lats.max()) / 2.0)


def _transform(transformer: Transformer, points: Iterable[Sequence[float]], what: str) -> list[Point]:
    """Apply ``transformer`` to (x, y) points, refusing results that are not finite."""
    arr = np.asarray([(float(p[0]), float(p[1])) for p in points], dtype=float).reshape(-1, 2)
    if len(arr) == 0:
        return []
    try:
        xs, ys = transformer.transform(arr[:, 0], arr[:, 1], errcheck=True)
    except ProjError:
        xs = ys = np.array([np.inf])
    xs, ys = np.atleast_1d(xs), np.atleast_1d(ys)
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        raise InputError(f"some points cannot be converted {what}; check the coordinates and the crs.")
    return [(float(x), float(y)) for x, y in zip(xs, ys)]


def to_wgs84(points: Iterable[Sequence[float]], crs: str) -> list[Point]:
    """Convert (x, y) points in ``crs`` to (lon, lat) degrees in WGS 84.

    Raises
    ------
    InputError
        If ``crs`` is unknown or a point cannot be converted or lands off the globe.
    """
    src = parse_crs(crs)
    transformer = Transformer.from_crs(src, CRS.from_user_input(WGS84), always_xy=True)
    out = _transform(transformer, points, f"from {crs} to lon/lat")
    for lon, lat in out:
        _check_lonlat(lon, lat, f"converted point from {crs}")
    return out


@dataclass(frozen=True)
class Projector:
    """Converts between an instance's CRS, a metric local CRS and WGS 84 lon/lat.

    Parameters
    ----------
    crs : str
        The instance's CRS, anything pyproj understands (``"EPSG:4326"``, ...).
    local_crs : str, optional
        A projected CRS with metre axes used for distances. If omitted, ``crs``
        itself is used when it is metric; for a geographic ``crs`` build the
        projector with :meth:`for_points`, which centres an azimuthal equidistant
        frame on the points.

    Raises
    ------
    InputError
        If a CRS is unknown, ``local_crs`` is not metric, or ``local_crs`` is
        omitted while ``crs`` is not metric.
    """

    crs: str
    local_crs: str | None = None
    _to_local: Transformer = field(init=False, repr=False, compare=False)
    _from_local: Transformer = field(init=False, repr=False, compare=False)
    _to_lonlat: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        src = parse_crs(self.crs)
        local_name = self.local_crs
        if local_name is None:
            if not _is_metric(src):
                raise InputError(
                    f"crs {self.crs!r} is not in metres, so a local metric crs is needed; "
                    "give local_crs (e.g. a UTM zone such as \"EPSG:32649\") or use Projector.for_points."
                )
            local_name = self.crs
        local = parse_crs(local_name)
        if not _is_metric(local):
            raise InputError(
                f"local_crs {local_name!r} is not a projected crs in metres; "
                'use e.g. a UTM zone such as "EPSG:32649".'
            )
        object.__setattr__(self, "local_crs", local_name)
        object.__setattr__(self, "_to_local", Transformer.from_crs(src, local, always_xy=True))
        object.__setattr__(self, "_from_local", Transformer.from_crs(local, src, always_xy=True))
        wgs84 = CRS.from_user_input(WGS84)
        object.__setattr__(self, "_to_lonlat", Transformer.from_crs(local, wgs84, always_xy=True))

    @classmethod
    def for_points(
        cls, crs: str, points: Iterable[Sequence[float]], local_crs: str | None = None
    ) -> Projector:
        """Build a projector whose local CRS is an azimuthal equidistant frame on the points.

        The points (in ``crs``) are converted to lon/lat first; the frame is centred on
        their lon/lat bounding box (:func:`frame_centre`), so ground distances within
        the area are true to the geodesic (see the module docstring). An explicit
        ``local_crs`` (for instance a UTM zone, :func:`utm_crs_for`) wins.

        Raises
        ------
        InputError
            If ``points`` is empty (and ``local_crs`` is not given) or a CRS is bad.
        """
        if local_crs is None:
            lonlat = to_wgs84(points, crs)
            if not lonlat:
                raise InputError(
                    f"no points to choose a local crs from for crs {crs!r}; give local_crs explicitly."
                )
            local_crs = aeqd_crs_for(*frame_centre(lonlat))
        return cls(crs, local_crs)

    def to_local(self, points: Iterable[Sequence[float]]) -> list[Point]:
        """Convert points from the instance CRS to the metric local CRS."""
        return _transform(self._to_local, points, f"from {self.crs} to {self.local_crs}")

    def from_local(self, points: Iterable[Sequence[float]]) -> list[Point]:
        """Convert points from the metric local CRS back to the instance CRS."""
        return _transform(self._from_local, points, f"from {self.local_crs} to {self.crs}")

    def to_lonlat(self, points_local: Iterable[Sequence[float]]) -> list[Point]:
        """Convert points from the metric local CRS to WGS 84 (lon, lat) degrees."""
        return _transform(self._to_lonlat, points_local, f"from {self.local_crs} to lon/lat")


def local_frame_lonlat(
    points_xy: Iterable[Sequence[float]], origin_lonlat: Sequence[float]
) -> list[Point]:
    """Place a plain metre frame on the globe: (x, y) are east/north metres from an origin.

    Uses an azimuthal equidistant projection centred at the origin, so the distance
    and bearing of every point from the origin are exact.

    Parameters
    ----------
    points_xy : iterable of (x, y)
        East and north offsets in metres.
    origin_lonlat : (lon, lat)
        Where (0, 0) lies, in WGS 84 degrees.

    Returns
    -------
    list of (lon, lat)

    Raises
    ------
    InputError
        If the origin is not a valid (lon, lat) point.
    """
    try:
        lon0, lat0 = (float(v) for v in origin_lonlat)
    except (TypeError, ValueError):
        raise InputError(
            f"origin {origin_lonlat!r} is not a (lon, lat) pair; give it as LON,LAT in degrees."
        ) from None
    _check_lonlat(lon0, lat0, "origin")
    aeqd = CRS.from_proj4(f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +datum=WGS84 +units=m")
    transformer = Transformer.from_crs(aeqd, CRS.from_user_input(WGS84), always_xy=True)
    return _transform(transformer, points_xy, f"from the local metre frame at origin ({lon0}, {lat0})")
