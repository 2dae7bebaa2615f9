"""Instance files: TOML in, a validated, immutable :class:`~cppmodel.area.model.Instance` out.

The keys are documented in ``instances/README.md``. Every check raises
:class:`~cppmodel.errors.InputError` with one sentence naming the file, the key and what
is allowed (through :class:`cppmodel.tables.Table`), so every command that reads an
instance exits with status 2 and no traceback.

Coordinates: when an instance names a ``crs`` (lon/lat, or any CRS pyproj knows) the
loader projects everything to a local metric frame for planning -- an azimuthal
equidistant frame centred on the area unless ``local_crs`` names one -- (``Instance``
then holds metres) and keeps a projector to bring every output back to the instance's
own CRS. The area may come from a vector file (``[area] file``, :mod:`cppmodel.area.vector`),
whose CRS is then the instance's unless the instance names another.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path

from cppmodel.area.model import (MAX_FOOTPRINT_M, MAX_SPEED, MAX_UAVS, MIN_SPEED, SWEEP_METHODS, TARGET_RULES,
                                 Fleet, Instance, Row, Sensor, Target, Wind)
from cppmodel.errors import InputError
from cppmodel.tables import Table, read_toml

KEYS = {"name", "source", "synthetic", "launch", "crs", "local_crs", "area", "sensor", "fleet",
        "targets", "rows", "options", "wind"}
FOOTPRINT_TOL = 1e-6  # relative: footprint_m and eq 1 must agree when both are given


def load_instance(path: str | Path) -> Instance:
    """Load and validate an instance file."""
    return parse_instance(read_toml(path), str(path))


def parse_instance(data: dict, path: str = "<instance>") -> Instance:
    """Validate the dict form of an instance file (as read from TOML)."""
    t = Table(data, path).only(KEYS)
    name = t.string("name", Path(path).stem)
    source = t.get("source", "")
    if not isinstance(source, str):
        raise t.fail("source", "must be a string")
    synthetic = t.boolean("synthetic")
    if "launch" not in t:
        raise t.fail("launch", "is missing (the launch point [x, y])")
    launch = t.point(t.get("launch"), "launch")
    crs = t.string("crs", what='a string such as "EPSG:4326"')
    local_crs = t.string("local_crs", what='a string such as "EPSG:32649"')
    polygon, holes, crs, area_file = _area(t, path, crs)
    rows = _rows(t)
    if rows is not None and polygon is not None:
        raise t.fail("rows", "and [area] are both given: rows come from the area (with [sensor]) or are "
                             "listed by hand, not both; remove one")
    sensor = _sensor(t)
    if rows is None and (polygon is None or sensor is None):
        raise t.fail("area", "and [sensor] are both needed when no [[rows]] are given")
    sweep, extend, rule = _options(t)
    fleet = _fleet(t)
    inst = Instance(name=name, path=path, launch=launch, fleet=fleet, polygon=polygon, holes=holes,
                    sensor=sensor, targets=_targets(t), rows=rows, source=source, synthetic=synthetic,
                    crs=crs, sweep=sweep, extend_rows=extend, target_rule=rule, wind=_wind(t, fleet),
                    area_file=area_file)
    if local_crs is not None and crs is None:
        raise t.fail("local_crs", "needs crs: it names the metric CRS to plan in for coordinates given in crs")
    if crs is not None:
        inst = _project(inst, local_crs)
    _launch_near(inst, t)
    if polygon is not None:
        from cppmodel.area.geometry import validate_area

        validate_area(inst)
    return inst


def _area(t: Table, path: str, crs: str | None) -> tuple[tuple | None, tuple, str | None, str | None]:
    """The area (shell, holes), the instance's CRS and the area file (None when typed in): typed
    in, or read from ``[area] file``."""
    area = t.sub("area")
    if area is None:
        return None, (), crs, None
    area.only(("polygon", "holes", "file", "layer", "feature"))
    if "file" in area:
        return _area_file(area, path, crs)
    for key in ("layer", "feature"):
        if key in area:
            raise area.fail(key, "needs area.file (it chooses a layer or feature of a vector file)")
    if "polygon" not in area:
        raise area.fail("polygon", "is missing (give polygon = [[x, y], ...], or file = a GeoJSON/KML/GeoPackage file)")
    polygon = area.ring(area.get("polygon"), "polygon")
    hv = area.get("holes", [])
    if not isinstance(hv, list):
        raise area.fail("holes", "must be a list of rings [[[x, y], ...], ...]")
    return polygon, tuple(area.ring(h, f"holes[{i}]") for i, h in enumerate(hv)), crs, None


def _area_file(area: Table, path: str, crs: str | None) -> tuple[tuple, tuple, str | None, str]:
    """``[area] file, layer, feature``: one polygon of a vector file, in the instance's CRS.

    The file's CRS becomes the instance's ``crs`` unless the instance names one, into
    which the area is then converted (launch and targets are given in ``crs``).
    """
    from cppmodel.area.vector import in_crs, read_area

    for key in ("polygon", "holes"):
        if key in area:
            raise area.fail(key, "and area.file are both given: the area comes from the file or is typed in, not both")
    name = area.string("file", what="a path to a GeoJSON, KML, GeoPackage or Shapefile file")
    choice = {}
    for key in ("layer", "feature"):
        v = area.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, str)) or (isinstance(v, int) and v < 0)):
            raise area.fail(key, f"must be an index from 0 or a name, got {v!r}")
        choice[key] = v
    file = Path(name) if Path(name).is_absolute() else Path(os.path.normpath(Path(path).parent / name))
    if not file.is_file():
        raise area.fail("file", f"names no file: {file} (a path relative to the instance file)")
    try:
        va = read_area(file, choice["layer"], choice["feature"])
        if crs is not None:
            va = in_crs(va, crs)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    return va.shell, va.holes, crs if crs is not None else va.crs, str(file.resolve())


def _sensor(t: Table) -> Sensor | None:
    """Eq 1: the footprint, given, or from sensor width, focal length and altitude."""
    st = t.sub("sensor")
    if st is None:
        return None
    st.only(("footprint_m", "overlap", "sensor_width_mm", "focal_length_mm", "altitude_m"))
    overlap = st.number("overlap", lo=0.0, hi=1.0, hi_open=True, required=False, default=0.0)
    altitude = st.number("altitude_m", lo=0.0, lo_open=True, required=False)
    eq1 = None
    if "sensor_width_mm" in st or "focal_length_mm" in st:
        a = st.number("sensor_width_mm", lo=0.0, lo_open=True)
        b = st.number("focal_length_mm", lo=0.0, lo_open=True)
        if altitude is None:
            raise st.fail("altitude_m", "is missing (eq 1 needs H with sensor_width_mm and focal_length_mm)")
        eq1 = altitude * a / b  # eq 1: L = H a / b
        if not 0 < eq1 <= MAX_FOOTPRINT_M:
            raise st.fail("sensor_width_mm", f"with focal_length_mm and altitude_m gives a footprint of {eq1:g} m "
                                             f"by eq 1; it must lie in (0, {MAX_FOOTPRINT_M:g}] m")
    if "footprint_m" in st:
        footprint = st.number("footprint_m", lo=0.0, lo_open=True, hi=MAX_FOOTPRINT_M)
        if eq1 is not None and abs(footprint - eq1) > FOOTPRINT_TOL * eq1:
            raise st.fail("footprint_m", f"= {footprint:g} m contradicts eq 1, altitude_m * sensor_width_mm / "
                                         f"focal_length_mm = {eq1:g} m; give one or make them agree")
    elif eq1 is not None:
        footprint = eq1
    else:
        raise st.fail("footprint_m", "is missing (give footprint_m, or sensor_width_mm + focal_length_mm + altitude_m)")
    return Sensor(footprint, overlap, altitude)


def _fleet(t: Table) -> Fleet:
    """Eq 3's fleet: M UAVs, O operators, t_s, speeds and the optional endurance."""
    ft = t.sub("fleet", required=True)
    ft.only(("uavs", "operators", "setup_time_min", "speed_m_per_s", "max_flight_time_min",
             "battery_swap_min"))
    uavs = ft.integer("uavs", hi=MAX_UAVS)
    operators = ft.integer("operators", required=False, default=1, hi=MAX_UAVS)
    setup = ft.number("setup_time_min", lo=0.0, required=False, default=0.0)
    sv = ft.get("speed_m_per_s")
    if sv is None:
        raise ft.fail("speed_m_per_s", "is missing")
    if isinstance(sv, list):
        if len(sv) != uavs:
            raise ft.fail("speed_m_per_s", f"lists {len(sv)} speed{'s' * (len(sv) != 1)} for {uavs} UAVs; give one number or one per UAV")
        speeds = tuple(ft.check_number(s, f"speed_m_per_s[{i}]", lo=MIN_SPEED, hi=MAX_SPEED) for i, s in enumerate(sv))
    else:
        speeds = (ft.number("speed_m_per_s", lo=MIN_SPEED, hi=MAX_SPEED),) * uavs
    endurance = ft.number("max_flight_time_min", lo=0.0, lo_open=True, required=False)
    swap = ft.number("battery_swap_min", lo=0.0, required=False)
    if swap is not None and endurance is None:
        raise ft.fail("battery_swap_min", "needs max_flight_time_min: sorties are what one battery flies")
    return Fleet(uavs, operators, setup, speeds, endurance, swap)


def _rows(t: Table) -> tuple[Row, ...] | None:
    """Rows given by hand: ``[[rows]]`` with start, end and an optional label."""
    if "rows" not in t:
        return None
    tables = t.tables("rows", " with start and end")
    if not tables:
        raise t.fail("rows", "must be an array of tables [[rows]] with start and end")
    out = []
    for i, row in enumerate(tables):
        row.only(("start", "end", "label"))
        for key in ("start", "end"):
            if key not in row:
                raise row.fail(key, "is missing")
        a, b = row.point(row.get("start"), "start"), row.point(row.get("end"), "end")
        if math.dist(a, b) <= 1e-9:
            raise t.fail(f"rows[{i}]", "has zero length (start and end are the same point)")
        label = row.get("label")
        if label is not None and not isinstance(label, str):
            raise row.fail("label", "must be a string")
        out.append(Row(a, b, label))
    return tuple(out)


def _targets(t: Table) -> tuple[Target, ...]:
    targets = []
    for i, tt in enumerate(t.tables("targets", "")):
        tt.only(("name", "position", "priority"))
        name = tt.string("name", f"target {i + 1}")
        if "position" not in tt:
            raise tt.fail("position", "is missing")
        targets.append(Target(name, tt.point(tt.get("position"), "position"), tt.integer("priority")))
    pris = [x.priority for x in targets]
    if len(set(pris)) != len(pris):
        dup = sorted({p for p in pris if pris.count(p) > 1})
        raise t.fail("targets.priority", f"must be distinct positive integers; {dup} repeated")
    names = [x.name for x in targets]
    if len(set(names)) != len(names):  # the plan's target reports are keyed by name
        dup = sorted({n for n in names if names.count(n) > 1})
        raise t.fail("targets.name", f"must be distinct (the plan reports each target by its name; one without a "
                                     f"name is 'target N', N its place in the file); {dup} repeated")
    return tuple(targets)


def _options(t: Table) -> tuple[str, bool, str]:
    opts = t.sub("options")
    if opts is None:
        return "auto", False, "paper"
    opts.only(("sweep", "extend_rows", "target_rule"))
    return (opts.string("sweep", "auto", choices=SWEEP_METHODS), opts.boolean("extend_rows"),
            opts.string("target_rule", "paper", choices=TARGET_RULES))


def _wind(t: Table, fleet: Fleet) -> Wind | None:
    """``[wind] speed_m_per_s, from_deg``: meteorological, the direction it blows from."""
    w = t.sub("wind")
    if w is None:
        return None
    w.only(("speed_m_per_s", "from_deg"))
    speed = w.number("speed_m_per_s", lo=0.0)
    from_deg = w.number("from_deg", lo=0.0, hi=360.0)
    slowest = min(fleet.speeds_m_per_s)
    if speed >= slowest:
        raise w.fail("speed_m_per_s", f"= {speed:g} m/s is at or above the airspeed of a UAV ({slowest:g} m/s); "
                                      "it could not hold its course")
    return Wind(speed, from_deg)


MAX_LAUNCH_KM = 1_000  # a launch point farther from the area is a slip (a sign, lon and lat swapped)


def _launch_near(inst: Instance, t: Table) -> None:
    """Refuse a launch point more than ``MAX_LAUNCH_KM`` from the area (or the rows), in ground metres."""
    import math

    from shapely.geometry import MultiPoint, Point, Polygon

    if inst.polygon is not None:
        near = Polygon(inst.polygon)
    else:
        near = MultiPoint([p for r in inst.rows or () for p in (r.start, r.end)])
    far = near.distance(Point(inst.launch)) if not near.is_empty else 0.0
    if math.isfinite(far) and far > MAX_LAUNCH_KM * 1000.0:
        raise t.fail("launch", f"is {far / 1000.0:,.0f} km from the {'area' if inst.polygon is not None else 'rows'}; "
                               f"a launch point more than {MAX_LAUNCH_KM:,} km away is taken for a slip (check the "
                               f"order and signs of its coordinates{', lon then lat' if inst.crs else ''})")


def _project(inst: Instance, local_crs: str | None) -> Instance:
    """Every coordinate of a ``crs`` instance in its local metric frame, with the projector."""
    from cppmodel.area.crs import Projector

    pts = list(inst.polygon or ())  # the frame is the area's: a launch point far off neither moves nor bends it
    if inst.rows:
        pts += [p for row in inst.rows for p in (row.start, row.end)]
    pts = pts or [inst.launch]
    try:
        projector = Projector.for_points(inst.crs, pts, local_crs=local_crs)
    except InputError as exc:  # a bad crs or local_crs, or a point of the area (the rows) it cannot place
        text = str(exc)
        where = ("crs" if text.startswith("crs ") else "local_crs" if text.startswith("local_crs ") else
                 "area.polygon" if inst.polygon else ("rows" if inst.rows else "launch"))
        raise InputError(f"{inst.path}: key '{where}': {text}") from None

    def loc(p, key: str):
        try:
            return tuple(projector.to_local([p])[0])
        except InputError:
            order = " (lon first, then lat, in degrees)" if projector.crs.upper() in ("EPSG:4326", "OGC:CRS84") else ""
            raise InputError(f"{inst.path}: key '{key}' has the point {list(p)}, which {inst.crs} cannot place on "
                             f"the globe{order}; check its coordinates.") from None

    return replace(
        inst, projector=projector, launch=loc(inst.launch, "launch"),
        polygon=None if inst.polygon is None else tuple(loc(p, "area.polygon") for p in inst.polygon),
        holes=tuple(tuple(loc(p, f"area.holes[{i}]") for p in h) for i, h in enumerate(inst.holes)),
        rows=None if inst.rows is None else tuple(Row(loc(r.start, f"rows[{i}].start"), loc(r.end, f"rows[{i}].end"),
                                                      r.label) for i, r in enumerate(inst.rows)),
        targets=tuple(Target(x.name, loc(x.position, f"targets[{i}].position"), x.priority)
                      for i, x in enumerate(inst.targets)))
