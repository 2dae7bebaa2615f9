"""Plans as JSON, turning-point tables like Appendix B, and readable summaries."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from cppmodel.pipeline import Run
from cppmodel.plans.planfile import area_sha256, file_sha256, with_checksum

if TYPE_CHECKING:
    import pandas


def _r(x, nd=6):
    return None if x is None else round(float(x), nd)


def _resolved(path: str) -> str:
    """``path`` made absolute when it names a file (a label, such as a campaign's, stays as it is)."""
    p = Path(path)
    return str(p.resolve()) if p.is_file() else path


def plan_dict(run: Run) -> dict:
    """The plan JSON of ``cppmodel solve --json`` (routes in the instance's coordinates)."""
    inst, plan = run.inst, run.plan
    out = inst.to_output
    d = {
        "instance": inst.name,
        "instance_file": _resolved(inst.path),  # absolute: export checks the file from any folder
        "method": plan.method,
        "solver": plan.solver,
        "status": plan.status,
        "makespan_min": _r(plan.makespan_min),
        "bound_min": _r(plan.bound_min),
        "gap": _r(plan.gap, 9),
        "solve_seconds": _r(plan.solve_seconds, 4),
        "message": plan.message,
        "uavs_available": inst.fleet.uavs,
        "operators": inst.fleet.operators,
        "setup_time_min": inst.fleet.setup_time_min,
        "speed_m_per_s": inst.fleet.speed_m_per_s,
        "max_flight_time_min": inst.fleet.max_flight_time_min,
        "battery_swap_min": inst.fleet.battery_swap_min,
        "wind": None if inst.wind is None else {"speed_m_per_s": inst.wind.speed_m_per_s,
                                                "from_deg": inst.wind.from_deg},
        "wind_m_per_s": list(inst.wind_vector_m_per_s),
        "altitude_m": inst.sensor.altitude_m if inst.sensor else None,
        "crs": inst.crs,
        "local_crs": inst.projector.local_crs if inst.projector is not None else None,
        "launch": out([inst.launch])[0],
        "area": None if inst.polygon is None else {
            "polygon": out(inst.polygon), "holes": [out(h) for h in inst.holes]},
        "sweep": run.sweep.choice(),
        "row_segments": [{"start": s, "end": e} for s, e in
                         (out([r.start, r.end]) for r in run.sweep.rows)],
        "target_rule": run.rule,
        "targets": [
            {"name": t.name, "priority": t.priority, "position": out([t.position])[0], "row": t.row,
             "entry": out([t.entry])[0], "uav": t.uav, "detection_time_min": _r(t.detection_time_min),
             "offset_m": _r(t.offset_m, 6), "in_footprint": t.in_footprint}
            for t in plan.targets],
        "uavs": [
            {"uav": u.uav, "launch_delay_min": _r(u.launch_delay_min), "flight_min": _r(u.flight_min),
             "speed_m_per_s": inst.fleet.speeds_m_per_s[u.uav - 1],
             "time_min": _r(u.time_min), "route": out(u.route), "rows": list(u.rows),
             "reversed": list(u.reversed), "sorties": [_r(f) for f in u.sorties]}
            for u in plan.uavs],
        "stats": {k: v for k, v in plan.stats.items() if isinstance(v, (int, float, str, type(None)))},
        "instance_sha256": file_sha256(inst.path),
        **({"area_file": inst.area_file, "area_file_sha256": area_sha256(inst.area_file)} if inst.area_file else {}),
        "cppmodel_version": _version(),
    }
    return with_checksum(d)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cppmodel")
    except PackageNotFoundError:
        return "unknown"


def turning_points(d: dict, **extra) -> "pandas.DataFrame":
    """Each UAV's turning points in flown order (launch point excluded), like Appendix B, with the
    sortie (1, 2, ... between battery swaps) that flies each.

    ``d`` is a plan dict (:func:`plan_dict`): points in the instance's own coordinates
    (lon/lat under ``x``, ``y`` for an instance with a ``crs``).
    """
    rows, places = [], 9 if d.get("crs") else 6  # degrees need 9 decimals for 0.1 mm; metres 6 for a micron
    for u in d["uavs"]:
        i, sortie = 0, 1
        for p in u["route"][1:-1]:
            if p == d["launch"]:  # a landing between sorties is no turning point; the next sortie begins
                sortie += 1
                continue
            i += 1
            rows.append({**extra, "uav": u["uav"], "point": i, "x": round(p[0], places), "y": round(p[1], places),
                         "row": u["rows"][(i - 1) // 2], "sortie": sortie})
    import pandas as pd  # here, not at the top: solve and export need no pandas

    return pd.DataFrame(rows, columns=[*extra, "uav", "point", "x", "y", "row", "sortie"])


def summary(run: Run) -> str:
    """A readable plan summary."""
    p = run.plan
    lines = [f"{run.inst.name}: method {p.method} ({p.solver or '-'}), {run.graph.n_rows} rows, "
             f"{run.graph.uavs} UAVs, {run.inst.fleet.operators} operator(s)"]
    if not p.has_routes:
        lines.append(f"status {p.status}: {p.message}")
        return "\n".join(lines)
    gap = "-" if p.gap is None else f"{100 * p.gap:.3f} %"
    bound = "-" if p.bound_min is None else f"{p.bound_min:.4f}"
    lines.append(f"status {p.status}   makespan {p.makespan_min:.4f} min   bound {bound}   gap {gap}   "
                 f"solve {p.solve_seconds:.3f} s"
                 + (f" (choosing the rows: {p.stats['sweep_seconds']:.1f} s)" if p.stats.get("sweep_seconds", 0) >= 0.1
                    else ""))
    lines.append(f"{'UAV':>4} {'delay':>7} {'flight':>8} {'time':>8}  rows (r = flown end -> start)")
    for u in p.uavs:
        rows = " ".join(f"{r}{'r' if v else ''}" for r, v in zip(u.rows, u.reversed)) or "(not used)"
        lines.append(f"{u.uav:>4} {u.launch_delay_min:>7.3f} {u.flight_min:>8.4f} {u.time_min:>8.4f}  {rows}")
        if len(u.sorties) > 1:
            lines.append(f"{'':>30}{len(u.sorties)} sorties of " + ", ".join(f"{f:.2f}" for f in u.sorties)
                         + f" min, {len(u.sorties) - 1} battery swap{'s' if len(u.sorties) > 2 else ''}")
    for t in p.targets:
        when = "-" if t.detection_time_min is None else f"{t.detection_time_min:.3f} min"
        seen = "" if t.in_footprint is not False else f" (nominal: row {t.row} passes {t.offset_m:.0f} m away, outside the footprint)"
        lines.append(f"target {t.priority} {t.name!r}: row {t.row}, UAV {t.uav}, detected at {when}{seen}")
    if p.message:  # what the method, the sorties and the limits did (the JSON's message)
        lines.append(f"note: {p.message}")
    return "\n".join(lines)
