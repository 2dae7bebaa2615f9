"""Mission exports: QGroundControl ``.plan``, ``QGC WPL 110`` waypoints, KML and GeoJSON.

:func:`export_plan` reads the plan dict written by ``cppmodel solve --json``, converts
its coordinates to WGS 84 (lon, lat) and writes one file per flying UAV (``qgc``,
``wpl``) or one file for the whole plan (``kml``, ``geojson``). :func:`plot_geojson`
draws an exported GeoJSON file, so the picture shows what was exported.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from cppmodel.app import io as cio
from cppmodel.app.export.maps import colour, geojson, kml, plot_geojson
from cppmodel.app.export.mission import Mission, flight_altitude
from cppmodel.app.export.waypoints import FIRMWARE_TYPES, missions, qgc, wpl
from cppmodel.errors import InputError, PlanRejected
from cppmodel.plans.planfile import verify_plan

FORMATS = ("qgc", "wpl", "kml", "geojson")
__all__ = ["FORMATS", "colour", "export_plan", "plot_geojson"]


def export_plan(plan: dict, fmt: str, out_dir, *, origin: tuple[float, float] | None = None,
                altitude_m: float | None = None, plan_name: str | None = None,
                firmware: str = "px4", check: bool = True, say=None,
                along: list[tuple[Path, bytes]] = ()) -> list[Path]:
    """Write a solved plan as mission files for ground stations or map viewers.

    Parameters
    ----------
    plan : dict
        The plan JSON written by ``cppmodel solve --json``.
    fmt : {"qgc", "wpl", "kml", "geojson"}
        Output format.
    out_dir : path-like
        Directory for the files (created if missing).
    origin : (lon, lat), optional
        Only for plans whose ``crs`` is null: where the local frame's (0, 0) lies.
    altitude_m : float, optional
        Flight altitude above the launch point; defaults to ``plan["altitude_m"]``.
    plan_name : str, optional
        File stem; defaults to a slug of the instance name and the method.
    firmware : {"px4", "ardupilot"}
        Autopilot recorded in ``qgc`` files.
    check : bool
        Refuse a plan that :func:`cppmodel.plans.planfile.verify_plan` rejects (edited,
        without routes, failing the checker). Only tests of the format writers turn it off.
    say : callable, optional
        Gets one line per file of an earlier export under the same stem that this export
        does not keep (a UAV or sortie this plan does not fly, any format of other missions:
        another plan, or this one at another altitude or origin, :func:`_identity`):
        such files are removed, so that the folder holds only this plan's missions.
    along : list of (path, bytes)
        Other files to write in the same set (``solve``'s plan JSON, turning points, map):
        all of them and the missions are written whole, or none is.

    Returns
    -------
    list of pathlib.Path
        The files written: one per UAV that flies (and per sortie, when it lands between
        sorties) for ``qgc``/``wpl``, else one.

    Raises
    ------
    PlanRejected
        When ``check`` and the plan must not be flown; nothing is written.
    InputError
        For an unknown format or firmware, a plan that cannot be placed on the
        map, a missing altitude or speed, or malformed plan data.
    """
    if fmt not in FORMATS:
        raise InputError(f"export format {fmt!r} is not known; use one of {', '.join(FORMATS)}.")
    if firmware not in FIRMWARE_TYPES:
        raise InputError(f"firmware {firmware!r} is not known; use one of {', '.join(FIRMWARE_TYPES)}.")
    if check:
        problems = verify_plan(plan) if isinstance(plan, dict) else ["it is not a JSON object"]
        if problems:
            name = repr(str(plan.get("instance") or "plan")) if isinstance(plan, dict) else "''"
            raise PlanRejected(f"plan {name} cannot become a mission: " + "; ".join(problems) + ".")
    m = Mission(plan, origin, altitude_m, plan_name)
    if fmt == "geojson" and altitude_m is not None:  # GeoJSON has no altitude; one given is held to the rule
        flight_altitude(altitude_m, plan.get("altitude_m"), m.name)
    out = Path(out_dir)
    files = mission_files(m, fmt, out, firmware)
    plan_id, before = _identity(plan, m, altitude_m), _recorded(out, m.stem)
    record = _record_path(out, m.stem), cio.json_bytes(_record(before, plan_id, fmt, [p for p, _ in files]))
    paths = cio.write_files([*along, *files, record])[len(along):-1]
    for old in stale_missions(out, m.stem, plan_id, fmt, paths, before):  # after the new ones are whole
        old.unlink(missing_ok=True)
        if say is not None:
            say(f"removed {old}, a mission file of an earlier export under this name (of another plan, or of this "
                "plan at another altitude or origin, or of a UAV or sortie this plan does not fly)")
    return paths


def mission_files(m: Mission, fmt: str, out: Path, firmware: str = "px4") -> list[tuple[Path, bytes]]:
    """The files of one export, as (path, bytes): written together or not at all."""
    if fmt in ("qgc", "wpl"):
        ext = EXTENSIONS[fmt]
        return [(out / f"{m.stem}_{sfx}{ext}", cio.json_bytes(qgc(m, u, firmware)) if fmt == "qgc" else
                 wpl(m, u).encode("utf-8")) for sfx, u in missions(m)]
    if fmt == "kml":
        return [(out / f"{m.stem}.kml", kml(m).encode("utf-8"))]
    return [(out / f"{m.stem}.geojson", cio.json_bytes(geojson(m)))]


EXTENSIONS = {"qgc": ".plan", "wpl": ".waypoints", "kml": ".kml", "geojson": ".geojson"}


VOLATILE = ("solve_seconds", "message", "stats", "plan_sha256", "cppmodel_version", "instance_sha256",
            "area_file_sha256")  # what differs between two solves of the same plan, and draws nothing


def _identity(plan: dict, m: Mission, altitude_m: float | None) -> str:
    """Which missions these are: a hash of the plan as the files draw it (routes, speeds, sorties,
    wind, area, rows, targets, names: every key but :data:`VOLATILE`), of the launch point on the
    map (so the frame and origin) and of the altitude.

    Solving the same instance again gives the same plan but for its solve time and checksum: its
    formats are one set, kept side by side. Another altitude or origin, or a renamed target, is
    another set: exported into the folder, it removes the files of the first.
    """
    what = {"plan": {k: v for k, v in plan.items() if k not in VOLATILE},
            "launch": [round(c, 9) for c in m.launch],
            "altitude": altitude_m if altitude_m is not None else plan.get("altitude_m")}
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode("utf-8")).hexdigest()


def _record_path(out: Path, stem: str) -> Path:
    return out / f".{stem}.missions.json"


def _recorded(out: Path, stem: str) -> dict:
    """The record of the last export under ``stem`` in ``out``: ``{"plan": id, "files": {format: [names]}}``,
    only the well-formed parts of it (a record that cannot be read is no record)."""
    try:
        rec = json.loads(_record_path(out, stem).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(rec, dict) or not isinstance(rec.get("plan"), str) or not isinstance(rec.get("files"), dict):
        return {}
    files = {f: [n for n in names if isinstance(n, str) and Path(n).name == n]
             for f, names in rec["files"].items() if f in EXTENSIONS and isinstance(names, list)}
    return {"plan": rec["plan"], "files": files}


def _record(before: dict, plan: str, fmt: str, written: list[Path]) -> dict:
    """The record after this export: this plan's other formats kept (another plan's dropped), this one's files."""
    files = before["files"] if before.get("plan") == plan else {}
    return {"plan": plan, "files": {**files, fmt: sorted(p.name for p in written)}}


def stale_missions(out: Path, stem: str, plan: str, fmt: str, written: list[Path], before: dict) -> list[Path]:
    """What an export under ``stem`` removes once its files are whole, so that the folder holds one plan's
    missions: files of this format named as it names them (``STEM_uavK[_sortieJ].plan``/``.waypoints``,
    ``STEM.kml``, ``STEM.geojson``) but not written now (a UAV or sortie this plan does not fly), and
    the files of every format that the record (``before``) lists for another plan. Without a record
    other formats are left alone, as are files no export wrote."""
    if not out.is_dir():
        return []
    keep = {p.name for p in written}
    ext = re.escape(EXTENSIONS[fmt])
    pattern = re.compile(re.escape(stem) + (rf"_uav\d+(_sortie\d+)?{ext}" if fmt in ("qgc", "wpl") else ext))
    stale = {p for p in out.iterdir() if p.is_file() and p.name not in keep and pattern.fullmatch(p.name)}
    if before and before.get("plan") != plan:
        stale |= {out / n for names in before["files"].values() for n in names if n not in keep}
    return sorted(p for p in stale if p.is_file())
