"""``cppmodel init AREA_FILE --launch LON,LAT``: an instance file for an area drawn in a GIS.

Operators draw their areas in QGIS, Google Earth or geojson.io; this writes the instance
TOML that plans one of them: ``[area] file`` pointing at the drawing (relative to the
instance), the launch point, and the sensor and fleet keys with what each means and its
unit in a comment beside it. The file it writes is loaded back before it is kept, so
it is valid as written (an ambiguous area file fails here, listing its layers or
polygons). The lead wires it into :mod:`cppmodel.app.cli` with
``add_init_parser(sub)``; ``args.func`` is :func:`cmd_init`.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from cppmodel.area.model import MAX_FOOTPRINT_M, MAX_SPEED, MAX_UAVS, MIN_SPEED
from cppmodel.errors import InputError

DEFAULTS = {"uavs": 2, "operators": 1, "setup_time_min": 2.0, "speed_m_per_s": 12.5,
            "footprint_m": 120.0, "overlap": 0.2, "altitude_m": 80.0}


def _q(text: str) -> str:
    """A TOML basic string (JSON's escapes are TOML's)."""
    return json.dumps(text, ensure_ascii=False)


def _num(v: float) -> str:
    return str(int(v)) if isinstance(v, int) else repr(float(v))


def _lonlat(text: str, flag: str = "--launch") -> tuple[float, float]:
    """``LON,LAT`` degrees, checked."""
    try:
        lon, lat = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"{flag} must be LON,LAT in degrees (e.g. 114.4755,10.368), got {text!r}.") from None
    if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180 and -90 <= lat <= 90):
        raise InputError(f"{flag} must be LON,LAT with longitude in [-180, 180] and latitude in [-90, 90], "
                         f"got {text!r}.")
    return lon, lat


def _kv(key: str, value: str, comment: str) -> str:
    """``key = value`` with its comment in the column every line of the file uses."""
    return f"{key + ' = ' + value:<35} # {comment}"


def _sensor_lines(footprint_m, overlap, altitude_m, sensor_width_mm, focal_length_mm) -> list[str]:
    lines = [f"{'[sensor]':<35} # eq 1: footprint L = altitude_m * sensor_width_mm / focal_length_mm"]
    if sensor_width_mm is not None and focal_length_mm is not None:
        lines += [_kv("sensor_width_mm", _num(sensor_width_mm), "a: the sensor's width across the rows (mm)"),
                  _kv("focal_length_mm", _num(focal_length_mm), "b: the lens's focal length (mm)")]
    else:
        lines.append(_kv("footprint_m", _num(footprint_m),
                         "L: the ground width one row images (m); or sensor_width_mm + focal_length_mm"))
    return lines + [
        _kv("overlap", _num(overlap), "c in [0, 1): side overlap; rows are at most L (1 - c) apart (eq 2)"),
        _kv("altitude_m", _num(altitude_m), "H: flight altitude above ground (m), also for mission exports")]


def _fleet_lines(uavs, operators, setup_time_min, speed_m_per_s) -> list[str]:
    return [
        "[fleet]",
        _kv("uavs", str(uavs), "M: UAVs available (a plan may use fewer)"),
        _kv("operators", str(operators), "O: operators; each launches its UAVs one after another"),
        _kv("setup_time_min", _num(setup_time_min), "t_s: minutes an operator needs per UAV before it flies"),
        _kv("speed_m_per_s", _num(speed_m_per_s), "airspeed (m/s): one number, or a list, one per UAV"),
        _kv("# max_flight_time_min", "25", "endurance: minutes of flight per sortie (launch delay not counted)"),
        _kv("# battery_swap_min", "5", "minutes on the ground between sorties (needs max_flight_time_min)"),
    ]


def _header(area_file: Path, va, name: str | None, launch: tuple[float, float]) -> list[str]:
    from shapely.geometry import Polygon

    from cppmodel.area.vector import area_text

    size = area_text(Polygon(va.shell, va.holes), va.crs)
    source = (f"Area: {area_file.name}, layer {va.layer!r}, {va.feature} ({size}). "
              "Launch point, camera and fleet: set by the operator.")
    lines = [f"# cppmodel instance for {area_file.name}, written by `cppmodel init`. Keys: instances/README.md.",
             "# Check it with `cppmodel rows THIS.toml`; plan with `cppmodel solve THIS.toml --out DIR`.",
             f"name = {_q(name or area_file.stem)}", f"source = {_q(source)}"]
    point = f"launch = [{_num(launch[0])}, {_num(launch[1])}]"
    if va.crs is not None:
        lines += [_kv("crs", '"EPSG:4326"', "launch and targets in lon/lat (the area is converted from its "
                      "file's CRS)"), f"{point:<35} # the launch point (lon, lat)"]
    else:
        lines.append(f"{point:<35} # the launch point, in the area file's units (it has no CRS: metres)")
    return lines


def _area_lines(rel: str, va, layer, feature) -> list[str]:
    """``[area]``: the file, and the layer/feature (commented out where the file needs no choice)."""
    lay = _q(layer) if isinstance(layer, str) else str(layer if layer is not None else _q(va.layer))
    if feature is not None:
        feat = _q(feature) if isinstance(feature, str) else str(feature)
    else:
        feat = va.feature.split()[1]  # "feature 3 'Name'" -> 3
    lay_line, feat_line = f"layer = {lay}", f"feature = {feat}"
    return ["[area]", _kv("file", _q(rel), "relative to this file: GeoJSON, KML, GeoPackage, Shapefile"),
            (f"{lay_line:<35} # the layer (name, or index from 0)" if layer is not None else
             f"# {lay_line:<33} # only where the file has several layers (name, or index from 0)"),
            (f"{feat_line:<35} # the polygon (index from 0 in the layer, or its name/id)" if feature is not None
             else f"# {feat_line:<33} # only where the layer has several polygons (index from 0, or name/id)")]


TAIL = ["# [wind]                            # a steady wind (meteorological)",
        "# speed_m_per_s = 4.0               # below every UAV's airspeed",
        "# from_deg = 270.0                  # the direction it blows FROM, degrees clockwise from north",
        "", "# [[targets]]                       # important targets, searched first (eqs 10-11)",
        "# name = \"Beacon\"", "# position = [lon, lat]             # inside the area",
        "# priority = 1                      # 1 first; distinct positive integers",
        "", "[options]",
        "sweep = \"auto\"                      # auto | calipers | degrees | rows | length | cells "
        "(instances/README.md)",
        "target_rule = \"footprint\"             # a target's row is the one whose strip images it "
        "(\"paper\": the paper's nearest turning point, whose detections can be nominal)"]


def write_instance_toml(area_file: str | os.PathLike, launch_lonlat: tuple[float, float], *,
                        instance_path: str | os.PathLike | None = None, name: str | None = None,
                        layer: str | int | None = None, feature: str | int | None = None,
                        sensor: dict | None = None, fleet: dict | None = None) -> str:
    """The text of an instance TOML planning one polygon of ``area_file``.

    Parameters
    ----------
    area_file : path
        A GeoJSON, KML, GeoPackage or Shapefile file (anything GDAL reads).
    launch_lonlat : (lon, lat)
        The launch point, WGS 84 degrees (for an area file without a CRS: its x, y).
    instance_path : path, optional
        Where the TOML will be written: ``area.file`` is made relative to its folder
        (default: the area file with ``.toml``).
    name, layer, feature : optional
        The instance's name (default: the area file's stem) and the layer/feature choice
        (needed only where the file holds several polygons).
    sensor : dict, optional
        ``footprint_m``, ``overlap``, ``altitude_m`` (defaults :data:`DEFAULTS`), or
        ``sensor_width_mm`` + ``focal_length_mm`` for eq 1 instead of ``footprint_m``.
    fleet : dict, optional
        ``uavs``, ``operators``, ``setup_time_min``, ``speed_m_per_s``.

    Raises
    ------
    InputError
        The area file cannot be read or is ambiguous (the message lists its layers or
        polygons), or the values make no valid instance.
    """
    import tomllib

    from cppmodel.area.reader import parse_instance
    from cppmodel.area.vector import read_area

    area_file = Path(area_file)
    target = Path(instance_path) if instance_path is not None else area_file.with_suffix(".toml")
    try:
        va = read_area(area_file, layer, feature)
    except InputError as exc:  # the reader names the instance's keys; init takes them as flags
        raise InputError(str(exc).replace("area.layer", "--layer").replace("area.feature", "--feature")) from None
    rel = Path(os.path.relpath(area_file.resolve(), target.resolve().parent)).as_posix()
    sv = {k: DEFAULTS[k] for k in ("footprint_m", "overlap", "altitude_m")} | {
        "sensor_width_mm": None, "focal_length_mm": None} | (sensor or {})
    fv = {k: DEFAULTS[k] for k in ("uavs", "operators", "setup_time_min", "speed_m_per_s")} | (fleet or {})
    lines = (_header(area_file, va, name, launch_lonlat) + [""] + _area_lines(rel, va, layer, feature) + [""]
             + _sensor_lines(**sv) + [""] + _fleet_lines(**fv) + [""] + TAIL)
    text = "\n".join(lines) + "\n"
    try:
        parse_instance(tomllib.loads(text), str(target))  # valid as written, or an InputError now
    except InputError as exc:  # the file is not written: name the flag that gave the value
        raise InputError(str(exc).replace(f"{target}: key 'launch'", "--launch")) from None
    return text


def add_init_parser(subparsers) -> None:
    """``cppmodel init AREA_FILE --launch LON,LAT [...]`` on the CLI's sub-parsers."""
    p = subparsers.add_parser("init", help="write an instance TOML for an area file (GeoJSON, KML, GeoPackage, ...)")
    p.add_argument("area_file", help="a GeoJSON, KML, GeoPackage or Shapefile file with the area's polygon")
    p.add_argument("--launch", required=True, help="LON,LAT of the launch point (WGS 84 degrees)")
    p.add_argument("-o", "--output", help="the instance file to write (default: AREA_FILE with .toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing instance file")
    p.add_argument("--name", help="the instance's name (default: the area file's stem)")
    p.add_argument("--layer", help="the layer (name, or index from 0) where the file has several")
    p.add_argument("--feature", help="the polygon (index from 0, or name/id) where the layer has several")
    p.add_argument("--uavs", type=int, default=DEFAULTS["uavs"], help="M, UAVs available")
    p.add_argument("--operators", type=int, default=DEFAULTS["operators"], help="O, operators")
    p.add_argument("--setup", type=float, default=DEFAULTS["setup_time_min"], help="t_s, minutes per UAV")
    p.add_argument("--speed", type=float, default=DEFAULTS["speed_m_per_s"], help="airspeed, m/s")
    p.add_argument("--footprint", type=float, help=f"L, metres imaged across a row (default {DEFAULTS['footprint_m']:g})")
    p.add_argument("--overlap", type=float, default=DEFAULTS["overlap"], help="c, side overlap in [0, 1)")
    p.add_argument("--altitude", type=float, default=DEFAULTS["altitude_m"], help="H, flight altitude in metres")
    p.add_argument("--sensor-width", type=float, help="a, sensor width in mm (with --focal-length: eq 1)")
    p.add_argument("--focal-length", type=float, help="b, focal length in mm (with --sensor-width: eq 1)")
    p.set_defaults(func=cmd_init)


def _index_or_name(v: str | None) -> str | int | None:
    return int(v) if v is not None and v.isdigit() else v


def _check_flags(args) -> None:
    """The numeric flags in the instance file's ranges, each named (not the file that would be written)."""
    # flag, value, lowest, whether the lowest itself is allowed, highest (exclusive for --overlap), integer
    for flag, v, lo, lo_ok, hi, whole in (
            ("--uavs", args.uavs, 1, True, MAX_UAVS, True), ("--operators", args.operators, 1, True, MAX_UAVS, True),
            ("--setup", args.setup, 0.0, True, None, False),
            ("--speed", args.speed, MIN_SPEED, True, MAX_SPEED, False),
            ("--footprint", args.footprint, 0.0, False, MAX_FOOTPRINT_M, False),
            ("--overlap", args.overlap, 0.0, True, 1.0, False),
            ("--altitude", args.altitude, 0.0, False, None, False),
            ("--sensor-width", args.sensor_width, 0.0, False, None, False),
            ("--focal-length", args.focal_length, 0.0, False, None, False)):
        if v is None:
            continue
        above = v >= lo if lo_ok else v > lo
        below = hi is None or (v < hi if flag == "--overlap" else v <= hi)
        if not (math.isfinite(v) and above and below):
            low = f"{'at least' if lo_ok else 'above'} {lo:g}"
            top = "" if hi is None else (f"{int(hi):,}" if float(hi).is_integer() else f"{hi:g}")
            rng = low if hi is None else ("in [0, 1)" if flag == "--overlap" else
                                          f"{'from ' + format(lo, 'g') if lo_ok else 'above ' + format(lo, 'g')} "
                                          f"{'to' if lo_ok else 'and at most'} {top}")
            raise InputError(f"{flag} must be {'an integer' if whole else 'a number'} {rng}, got {v:g}.")


def cmd_init(args) -> int:
    """Write the instance file (whole or not at all) and print its path; exit status 0."""
    from cppmodel.app.io import check_output_file, write_text

    area = Path(args.area_file)
    out = Path(args.output) if args.output else area.with_suffix(".toml")
    if out.resolve() == area.resolve():
        raise InputError(f"--output {out}: is the area file itself; give another name.")
    if out.exists() and not args.force:
        raise InputError(f"--output {out}: exists; give another name or --force to overwrite it.")
    check_output_file(out, "--output")
    if (args.sensor_width is None) != (args.focal_length is None):
        raise InputError("--sensor-width and --focal-length go together (eq 1: L = H a / b); give both or neither.")
    _check_flags(args)
    if args.footprint is not None and args.sensor_width is not None:
        eq1 = args.altitude * args.sensor_width / args.focal_length
        if abs(args.footprint - eq1) > 1e-6 * eq1:
            raise InputError(f"--footprint {args.footprint:g} contradicts eq 1, --altitude * --sensor-width / "
                             f"--focal-length = {eq1:g} m; give one or make them agree.")
    footprint = DEFAULTS["footprint_m"] if args.footprint is None else args.footprint
    sensor = {"footprint_m": footprint, "overlap": args.overlap, "altitude_m": args.altitude,
              "sensor_width_mm": args.sensor_width, "focal_length_mm": args.focal_length}
    fleet = {"uavs": args.uavs, "operators": args.operators, "setup_time_min": args.setup,
             "speed_m_per_s": args.speed}
    text = write_instance_toml(area, _lonlat(args.launch), instance_path=out, name=args.name,
                               layer=_index_or_name(args.layer), feature=_index_or_name(args.feature),
                               sensor=sensor, fleet=fleet)
    write_text(out, text)
    print(out)
    return 0
