"""The instance as data: area, launch point, camera, fleet, targets (metres, minutes).

Immutable value types only; :mod:`cppmodel.area.reader` makes them from an instance
file and :mod:`cppmodel.area.geometry` turns them into rows. Nothing here imports
shapely, pyproj or Pyomo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from cppmodel.errors import InputError
from cppmodel.graph import Graph, build_graph

Point = tuple[float, float]

# Sanity ranges of the reader, `init` and the benchmark families: beyond them a value is a
# typo, and the arithmetic over- or underflows
MAX_UAVS = 10_000
MIN_SPEED, MAX_SPEED = 0.01, 1000.0  # m/s
MAX_FOOTPRINT_M = 1e6

SWEEP_METHODS = ("auto", "calipers", "degrees", "rows", "length", "cells")  # cppmodel.area.sweeps
TARGET_RULES = ("paper", "footprint")


@dataclass(frozen=True)
class Sensor:
    """The camera: footprint width L (eq 1) and the side overlap c of eq 2."""

    footprint_m: float
    overlap: float
    altitude_m: float | None = None


@dataclass(frozen=True)
class Fleet:
    """M UAVs, O operators, setup time t_s, speed(s) and optional endurance."""

    uavs: int
    operators: int
    setup_time_min: float
    speeds_m_per_s: tuple[float, ...]
    max_flight_time_min: float | None = None
    battery_swap_min: float | None = None  # ground time between sorties; None: one sortie

    @property
    def speed_m_per_s(self) -> float:
        """The first UAV's speed (all UAVs share it unless ``speeds_m_per_s`` is a list)."""
        return self.speeds_m_per_s[0]

    def with_size(self, uavs: int | None = None, operators: int | None = None) -> "Fleet":
        """This fleet with another number of UAVs and/or operators."""
        m = self.uavs if uavs is None else uavs
        o = self.operators if operators is None else operators
        if not 1 <= m <= MAX_UAVS:
            raise InputError(f"the number of UAVs (--uavs) must be an integer from 1 to {MAX_UAVS:,}, got {m}.")
        if o < 1:
            raise InputError(f"the number of operators must be a positive integer, got {o}.")
        speeds = self.speeds_m_per_s
        if len(speeds) != m:
            if len(set(speeds)) > 1:
                raise InputError(
                    f"--uavs {m}: key 'fleet.speed_m_per_s' lists {len(speeds)} speeds, not all equal, one per UAV; "
                    f"give {m} speeds there, or --uavs {len(speeds)}."
                )
            speeds = (speeds[0],) * m
        return replace(self, uavs=m, operators=o, speeds_m_per_s=speeds)


@dataclass(frozen=True)
class Target:
    """An important target O_i: searched first, priority 1 before 2 before 3."""

    name: str
    position: Point
    priority: int


@dataclass(frozen=True)
class Row:
    """A row segment flown whole: ``start`` and ``end`` are its two turning points."""

    start: Point
    end: Point
    label: str | None = field(default=None, compare=False)

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Wind:
    """A steady wind: its speed and the direction it blows *from* (degrees clockwise from north)."""

    speed_m_per_s: float
    from_deg: float

    @property
    def vector(self) -> Point:
        """The direction the air moves, (east, north) components in m/s."""
        a = math.radians(self.from_deg)
        return (-self.speed_m_per_s * math.sin(a), -self.speed_m_per_s * math.cos(a))


@dataclass(frozen=True)
class Instance:
    """A search area, its launch point, camera, fleet and targets (metres, minutes).

    ``polygon``/``holes`` may be absent when ``rows`` are given by hand. When the file
    names a ``crs``, all coordinates here are in ``projector.local_crs`` (metres) and
    ``projector`` converts back.
    """

    name: str
    path: str
    launch: Point
    fleet: Fleet
    polygon: tuple[Point, ...] | None = None
    holes: tuple[tuple[Point, ...], ...] = ()
    sensor: Sensor | None = None
    targets: tuple[Target, ...] = ()
    rows: tuple[Row, ...] | None = None
    source: str = ""
    synthetic: bool = False
    crs: str | None = None
    projector: Any = field(default=None, compare=False, repr=False)
    sweep: str = "auto"
    extend_rows: bool = False
    target_rule: str = "paper"
    wind: "Wind | None" = None
    area_file: str | None = None  # the [area] file the polygon was read from (absolute), for the plan's record

    @property
    def wind_vector_m_per_s(self) -> Point:
        """The wind as the vector the air moves along, planning frame (y north), m/s."""
        return (0.0, 0.0) if self.wind is None else self.wind.vector

    def graph(self, rows: "tuple[Row, ...] | list[Row]") -> Graph:
        """The turning-point graph of the launch point, ``rows``, the fleet and the wind.

        Raises :class:`InputError` when two of its points coincide (:func:`distinct_points`).
        """
        distinct_points(self.launch, rows, self.path or self.name)
        f = self.fleet
        return build_graph(self.launch, rows, speeds_m_per_s=f.speeds_m_per_s, setup_time_min=f.setup_time_min,
                           operators=f.operators, max_flight_time_min=f.max_flight_time_min,
                           wind_m_per_s=self.wind_vector_m_per_s, battery_swap_min=f.battery_swap_min)

    def with_fleet(self, uavs: int | None = None, operators: int | None = None) -> "Instance":
        """The same instance with another fleet size (the ``--uavs``/``--operators`` flags)."""
        try:
            return replace(self, fleet=self.fleet.with_size(uavs, operators))
        except InputError as exc:  # a fleet that lists its speeds: name the file
            raise InputError(f"{self.path}: {exc}") from None

    def quote(self, p, places: int | None = None) -> str:
        """A planning-frame point as a sentence quotes it, in the instance's own coordinates:
        lon/lat to 1e-7 degrees (about 1 cm), metres to ``places`` decimals or as written."""
        x, y = self.to_output([p])[0]
        if self.crs is not None:
            return f"[{x:.7f}, {y:.7f}]"
        return f"[{x:.{places}f}, {y:.{places}f}]" if places is not None else f"[{x!r}, {y!r}]"

    def to_output(self, points: Any) -> list[list[float]]:
        """Planning coordinates -> the instance's own coordinates (identity without a crs)."""
        pts = [(float(x), float(y)) for x, y in points]
        if self.projector is not None:
            pts = self.projector.from_local(pts)
        return [[float(x), float(y)] for x, y in pts]


APART_M = 1e-3  # turning points closer than this are one point to a reader of the routes


def distinct_points(launch: Point, rows, where: str) -> None:
    """Refuse a launch point on a row end, and rows that share an end, in one sentence.

    A route is a list of coordinates: a point at the launch point is a landing between
    sorties, and a pair of consecutive row ends is a row. Where two of these points
    coincide, the checker, the mission exports and ``evaluate`` could not tell which is
    meant, so they must lie ``APART_M`` apart. O(R) with a hash grid.
    """
    cells: dict[tuple[int, int], list[tuple[int, Point]]] = {}
    pts = [(-1, tuple(launch))] + [(r, tuple(p)) for r, row in enumerate(rows) for p in (row.start, row.end)]
    for r, p in pts:
        cx, cy = math.floor(p[0] / APART_M), math.floor(p[1] / APART_M)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for q, pq in cells.get((cx + dx, cy + dy), ()):
                    if q != r and math.dist(p, pq) < APART_M:
                        at = f"[{p[0]:g}, {p[1]:g}]"
                        if q == -1:
                            raise InputError(f"{where}: the launch point lies on an end of row {r} ({at}); a route "
                                             "could not tell a landing there from that row: move the launch point "
                                             "at least 1 mm off the row ends.")
                        raise InputError(f"{where}: rows {q} and {r} share the end {at}; every row end must be its "
                                         "own point (join the two rows into one, or drop one if they are the same).")
        cells.setdefault((cx, cy), []).append((r, p))
