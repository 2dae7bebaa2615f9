"""Coordinate reference systems: from an instance's CRS to metres and to lon/lat.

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
        projector with :meth:`for_points`, which picks the UTM zone of the points.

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
        """Build a projector whose local CRS is the UTM zone of the points' centroid.

        The points (in ``crs``) are converted to lon/lat first; the centroid is the
        mean latitude and the circular mean longitude (safe across the antimeridian).
        An explicit ``local_crs`` wins over the automatic choice.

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
            lons = np.radians([p[0] for p in lonlat])
            lon = math.degrees(math.atan2(np.sin(lons).mean(), np.cos(lons).mean()))
            lat = float(np.mean([p[1] for p in lonlat]))
            local_crs = utm_crs_for(max(-180.0, min(180.0, lon)), lat)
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
