"""Instance files: TOML in, a validated, immutable :class:`Instance` out.

The keys are documented in ``instances/README.md``. Every check raises
:class:`~cppmodel.errors.InputError` with one sentence naming the file, the key and what
is allowed, so that every command that reads an instance can exit with status 2 and no
traceback.

Coordinates: when an instance names a ``crs`` (lon/lat, or any CRS pyproj knows) the
loader projects everything to a local metric CRS for planning (``Instance`` then holds
metres) and keeps a projector to bring every output back to the instance's own CRS.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cppmodel.errors import InputError

Point = tuple[float, float]

SWEEP_METHODS = ("calipers", "degrees")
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

    @property
    def speed_m_per_s(self) -> float:
        """The first UAV's speed (all UAVs share it unless ``speeds_m_per_s`` is a list)."""
        return self.speeds_m_per_s[0]

    def with_size(self, uavs: int | None = None, operators: int | None = None) -> "Fleet":
        """This fleet with another number of UAVs and/or operators."""
        m = self.uavs if uavs is None else uavs
        o = self.operators if operators is None else operators
        if m < 1:
            raise InputError(f"--uavs must be a positive integer, got {m}.")
        if o < 1:
            raise InputError(f"--operators must be a positive integer, got {o}.")
        speeds = self.speeds_m_per_s
        if len(speeds) != m:
            if len(set(speeds)) > 1:
                raise InputError(
                    f"the fleet lists {len(speeds)} different speeds; --uavs {m} needs as many."
                )
            speeds = (speeds[0],) * m
        return Fleet(m, o, self.setup_time_min, speeds, self.max_flight_time_min)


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
    sweep: str = "calipers"
    extend_rows: bool = False
    target_rule: str = "paper"

    def with_fleet(self, uavs: int | None = None, operators: int | None = None) -> "Instance":
        """The same instance with another fleet size (the ``--uavs``/``--operators`` flags)."""
        from dataclasses import replace

        return replace(self, fleet=self.fleet.with_size(uavs, operators))

    def to_output(self, points: Any) -> list[list[float]]:
        """Planning coordinates -> the instance's own coordinates (identity without a crs)."""
        pts = [(float(x), float(y)) for x, y in points]
        if self.projector is not None:
            pts = self.projector.from_local(pts)
        return [[float(x), float(y)] for x, y in pts]


# ---------------------------------------------------------------------------- loading


class _Reader:
    """Typed access to a TOML table with messages that name the file and the key."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, key: str, what: str) -> InputError:
        return InputError(f"{self.path}: key '{key}' {what}.")

    def number(self, table: dict, key: str, prefix: str, *, lo: float | None = None,
               hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
               required: bool = True, default: float | None = None) -> float | None:
        name = f"{prefix}{key}"
        if key not in table:
            if required:
                raise self.fail(name, "is missing")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.fail(name, f"must be a number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise self.fail(name, f"must be a finite number, got {v}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise self.fail(name, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and (v >= hi if hi_open else v > hi):
            raise self.fail(name, f"must be {'<' if hi_open else '<='} {hi:g}, got {v:g}")
        return v

    def integer(self, table: dict, key: str, prefix: str, *, lo: int = 1,
                required: bool = True, default: int | None = None) -> int | None:
        name = f"{prefix}{key}"
        if key not in table:
            if required:
                raise self.fail(name, "is missing")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(name, f"must be an integer, got {v!r}")
        if v < lo:
            raise self.fail(name, f"must be an integer >= {lo}, got {v}")
        return v

    def point(self, v: Any, name: str) -> Point:
        if (not isinstance(v, list) or len(v) != 2
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in v)):
            raise self.fail(name, f"must be a point [x, y] of two numbers, got {v!r}")
        x, y = float(v[0]), float(v[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise self.fail(name, f"must have finite coordinates, got {v!r}")
        return (x, y)

    def ring(self, v: Any, name: str) -> tuple[Point, ...]:
        if not isinstance(v, list) or len(v) < 3:
            raise self.fail(name, "must be a list of at least three points [[x, y], ...]")
        pts = [self.point(p, f"{name}[{i}]") for i, p in enumerate(v)]
        if len(pts) > 3 and pts[0] == pts[-1]:
            pts = pts[:-1]  # tolerate a closed ring
        return tuple(pts)

    def table(self, data: dict, key: str, *, required: bool = True) -> dict | None:
        if key not in data:
            if required:
                raise self.fail(key, "is missing (a table [" + key + "] is required)")
            return None
        v = data[key]
        if not isinstance(v, dict):
            raise self.fail(key, "must be a table")
        return v


def read_toml(path: str | Path, what: str = "instance") -> dict:
    """Read a TOML file or raise one clear :class:`InputError`."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such {what} file.")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file; a TOML {what} file is expected.") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc}).") from None


def load_instance(path: str | Path) -> Instance:
    """Load and validate an instance file."""
    return parse_instance(read_toml(path), str(path))


def parse_instance(data: dict, path: str = "<instance>") -> Instance:
    """Validate the dict form of an instance file (as read from TOML)."""
    r = _Reader(path)
    known = {"name", "source", "synthetic", "launch", "crs", "local_crs", "area", "sensor",
             "fleet", "targets", "rows", "options"}
    for key in data:
        if key not in known:
            raise r.fail(key, f"is not a known key; allowed: {', '.join(sorted(known))}")
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str) or not name.strip():
        raise r.fail("name", "must be a non-empty string")
    source = data.get("source", "")
    if not isinstance(source, str):
        raise r.fail("source", "must be a string")
    synthetic = data.get("synthetic", False)
    if not isinstance(synthetic, bool):
        raise r.fail("synthetic", "must be true or false")
    if "launch" not in data:
        raise r.fail("launch", "is missing (the launch point [x, y])")
    launch = r.point(data["launch"], "launch")

    crs = data.get("crs")
    if crs is not None and not isinstance(crs, str):
        raise r.fail("crs", 'must be a string such as "EPSG:4326"')
    local_crs = data.get("local_crs")
    if local_crs is not None and not isinstance(local_crs, str):
        raise r.fail("local_crs", 'must be a string such as "EPSG:32649"')

    # area
    polygon: tuple[Point, ...] | None = None
    holes: tuple[tuple[Point, ...], ...] = ()
    area = r.table(data, "area", required=False)
    if area is not None:
        for key in area:
            if key not in ("polygon", "holes"):
                raise r.fail(f"area.{key}", "is not a known key; allowed: polygon, holes")
        if "polygon" not in area:
            raise r.fail("area.polygon", "is missing")
        polygon = r.ring(area["polygon"], "area.polygon")
        hv = area.get("holes", [])
        if not isinstance(hv, list):
            raise r.fail("area.holes", "must be a list of rings [[[x, y], ...], ...]")
        holes = tuple(r.ring(h, f"area.holes[{i}]") for i, h in enumerate(hv))

    # sensor (eq 1)
    sensor = None
    st = r.table(data, "sensor", required=False)
    if st is not None:
        allowed = {"footprint_m", "overlap", "sensor_width_mm", "focal_length_mm", "altitude_m"}
        for key in st:
            if key not in allowed:
                raise r.fail(f"sensor.{key}", f"is not a known key; allowed: {', '.join(sorted(allowed))}")
        overlap = r.number(st, "overlap", "sensor.", lo=0.0, hi=1.0, hi_open=True,
                           required=False, default=0.0)
        altitude = r.number(st, "altitude_m", "sensor.", lo=0.0, lo_open=True, required=False)
        if "footprint_m" in st:
            footprint = r.number(st, "footprint_m", "sensor.", lo=0.0, lo_open=True)
        elif "sensor_width_mm" in st or "focal_length_mm" in st:
            a = r.number(st, "sensor_width_mm", "sensor.", lo=0.0, lo_open=True)
            b = r.number(st, "focal_length_mm", "sensor.", lo=0.0, lo_open=True)
            if altitude is None:
                raise r.fail("sensor.altitude_m", "is missing (eq 1 needs H with sensor_width_mm and focal_length_mm)")
            from cppmodel.geometry import footprint_width

            footprint = footprint_width(altitude, a, b)
        else:
            raise r.fail("sensor.footprint_m",
                         "is missing (give footprint_m, or sensor_width_mm + focal_length_mm + altitude_m)")
        sensor = Sensor(footprint, overlap, altitude)

    # fleet (eq 3)
    ft = r.table(data, "fleet")
    allowed = {"uavs", "operators", "setup_time_min", "speed_m_per_s", "max_flight_time_min"}
    for key in ft:
        if key not in allowed:
            raise r.fail(f"fleet.{key}", f"is not a known key; allowed: {', '.join(sorted(allowed))}")
    uavs = r.integer(ft, "uavs", "fleet.")
    operators = r.integer(ft, "operators", "fleet.", required=False, default=1)
    setup = r.number(ft, "setup_time_min", "fleet.", lo=0.0, required=False, default=0.0)
    sv = ft.get("speed_m_per_s")
    if sv is None:
        raise r.fail("fleet.speed_m_per_s", "is missing")
    if isinstance(sv, list):
        if len(sv) != uavs:
            raise r.fail("fleet.speed_m_per_s", f"lists {len(sv)} speeds for {uavs} UAVs; give one number or one per UAV")
        speeds = tuple(r.number({"s": s}, "s", "", lo=0.0, lo_open=True) for s in sv)
    else:
        speeds = (r.number(ft, "speed_m_per_s", "fleet.", lo=0.0, lo_open=True),) * uavs
    endurance = r.number(ft, "max_flight_time_min", "fleet.", lo=0.0, lo_open=True, required=False)
    fleet = Fleet(uavs, operators, setup, speeds, endurance)

    # rows given by hand
    rows = None
    if "rows" in data:
        rv = data["rows"]
        if not isinstance(rv, list) or not rv or not all(isinstance(x, dict) for x in rv):
            raise r.fail("rows", "must be an array of tables [[rows]] with start and end")
        out = []
        for i, row in enumerate(rv):
            for key in row:
                if key not in ("start", "end", "label"):
                    raise r.fail(f"rows[{i}].{key}", "is not a known key; allowed: start, end, label")
            for key in ("start", "end"):
                if key not in row:
                    raise r.fail(f"rows[{i}].{key}", "is missing")
            a, b = r.point(row["start"], f"rows[{i}].start"), r.point(row["end"], f"rows[{i}].end")
            if math.dist(a, b) <= 1e-9:
                raise r.fail(f"rows[{i}]", "has zero length (start and end are the same point)")
            label = row.get("label")
            if label is not None and not isinstance(label, str):
                raise r.fail(f"rows[{i}].label", "must be a string")
            out.append(Row(a, b, label))
        rows = tuple(out)
    if rows is None and (polygon is None or sensor is None):
        raise r.fail("area", "and [sensor] are both needed when no [[rows]] are given")

    # targets
    targets = []
    tv = data.get("targets", [])
    if not isinstance(tv, list) or not all(isinstance(x, dict) for x in tv):
        raise r.fail("targets", "must be an array of tables [[targets]]")
    for i, t in enumerate(tv):
        for key in t:
            if key not in ("name", "position", "priority"):
                raise r.fail(f"targets[{i}].{key}", "is not a known key; allowed: name, position, priority")
        tname = t.get("name", f"target {i + 1}")
        if not isinstance(tname, str) or not tname:
            raise r.fail(f"targets[{i}].name", "must be a non-empty string")
        if "position" not in t:
            raise r.fail(f"targets[{i}].position", "is missing")
        pos = r.point(t["position"], f"targets[{i}].position")
        pri = r.integer(t, "priority", f"targets[{i}].")
        targets.append(Target(tname, pos, pri))
    pris = [t.priority for t in targets]
    if len(set(pris)) != len(pris):
        dup = sorted({p for p in pris if pris.count(p) > 1})
        raise r.fail("targets.priority", f"must be distinct positive integers; {dup} repeated")

    # options
    opts = r.table(data, "options", required=False) or {}
    for key in opts:
        if key not in ("sweep", "extend_rows", "target_rule"):
            raise r.fail(f"options.{key}", "is not a known key; allowed: sweep, extend_rows, target_rule")
    sweep = opts.get("sweep", "calipers")
    if sweep not in SWEEP_METHODS:
        raise r.fail("options.sweep", f"must be one of {', '.join(SWEEP_METHODS)}, got {sweep!r}")
    extend = opts.get("extend_rows", False)
    if not isinstance(extend, bool):
        raise r.fail("options.extend_rows", "must be true or false")
    rule = opts.get("target_rule", "paper")
    if rule not in TARGET_RULES:
        raise r.fail("options.target_rule", f"must be one of {', '.join(TARGET_RULES)}, got {rule!r}")

    if local_crs is not None and crs is None:
        raise r.fail("local_crs", "needs crs: it names the metric CRS to plan in for coordinates given in crs")
    projector = None
    if crs is not None:
        from cppmodel.geo import Projector

        pts = list(polygon or ()) + [launch]
        if rows:
            pts += [p for row in rows for p in (row.start, row.end)]
        try:
            projector = Projector.for_points(crs, pts, local_crs=local_crs)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        loc = projector.to_local
        launch = tuple(loc([launch])[0])
        if polygon is not None:
            polygon = tuple(tuple(p) for p in loc(list(polygon)))
            holes = tuple(tuple(tuple(p) for p in loc(list(h))) for h in holes)
        if rows is not None:
            rows = tuple(Row(tuple(loc([rw.start])[0]), tuple(loc([rw.end])[0]), rw.label) for rw in rows)
        targets = [Target(t.name, tuple(loc([t.position])[0]), t.priority) for t in targets]

    inst = Instance(name=name, path=path, launch=launch, fleet=fleet, polygon=polygon,
                    holes=holes, sensor=sensor, targets=tuple(targets), rows=rows,
                    source=source, synthetic=synthetic, crs=crs, projector=projector,
                    sweep=sweep, extend_rows=extend, target_rule=rule)
    if polygon is not None:
        from cppmodel.geometry import validate_area

        validate_area(inst)
    return inst
