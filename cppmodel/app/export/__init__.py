"""Mission exports: QGroundControl ``.plan``, ``QGC WPL 110`` waypoints, KML and GeoJSON.

:func:`export_plan` reads the plan dict written by ``cppmodel solve --json``, converts
its coordinates to WGS 84 (lon, lat) and writes one file per flying UAV (``qgc``,
``wpl``) or one file for the whole plan (``kml``, ``geojson``). :func:`plot_geojson`
draws an exported GeoJSON file, so the picture shows what was exported.
"""

from __future__ import annotations

import re
from pathlib import Path

from cppmodel.app import io as cio
from cppmodel.app.export.maps import colour, geojson, kml, plot_geojson
from cppmodel.app.export.mission import Mission
from cppmodel.app.export.waypoints import FIRMWARE_TYPES, missions, qgc, wpl
from cppmodel.errors import InputError, PlanRejected
from cppmodel.plans.planfile import verify_plan

FORMATS = ("qgc", "wpl", "kml", "geojson")
__all__ = ["FORMATS", "colour", "export_plan", "plot_geojson"]


def export_plan(plan: dict, fmt: str, out_dir, *, origin: tuple[float, float] | None = None,
                altitude_m: float | None = None, plan_name: str | None = None,
                firmware: str = "px4", check: bool = True, say=None) -> list[Path]:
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
        Gets one line per mission file of an earlier export under the same stem that this
        plan does not write (a UAV or sortie it does not fly): such files are removed, so
        that the folder holds only this plan's missions.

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
    out = Path(out_dir)
    if fmt in ("qgc", "wpl"):
        ext = ".plan" if fmt == "qgc" else ".waypoints"
        paths = [cio.write_json(out / f"{m.stem}_{sfx}{ext}", qgc(m, u, firmware)) if fmt == "qgc" else
                 cio.write_text(out / f"{m.stem}_{sfx}{ext}", wpl(m, u)) for sfx, u in missions(m)]
        for old in stale_missions(out, m.stem, ext, paths):  # after the new ones are whole
            old.unlink()
            if say is not None:
                say(f"removed {old}, a mission of an earlier export under this name that this plan does not fly")
        return paths
    if fmt == "kml":
        return [cio.write_text(out / f"{m.stem}.kml", kml(m))]
    return [cio.write_json(out / f"{m.stem}.geojson", geojson(m))]


def stale_missions(out: Path, stem: str, ext: str, written: list[Path]) -> list[Path]:
    """Files in ``out`` named as this export names its missions (``STEM_uavK[_sortieJ]EXT``) but not written now."""
    if not out.is_dir():
        return []
    pattern = re.compile(re.escape(stem) + r"_uav\d+(_sortie\d+)?" + re.escape(ext) + "$")
    keep = {p.name for p in written}
    return sorted(p for p in out.iterdir() if p.is_file() and p.name not in keep and pattern.fullmatch(p.name))
