"""``cppmodel evaluate``: time a given plan with eq 3's rule and check it against the rows.

A plan is ``{"uavs": [{"route": [[x, y], ...]}, ...]}``, UAVs in launch order, routes in
the instance's coordinates. Published tables (the paper's Appendix B) list turning points
only: a route that does not start (end) at the launch point is taken to fly from (back
to) it, and the report says so. Times come from the coordinates as given:
``T_k = t_s ceil(k/O) + (|P0 p1| + sum of legs + |p_last P0|) / v_k``.

The check matches each consecutive pair of turning points to a row within ``tolerance_m``
(published coordinates are rounded, regenerated rows differ by metres): every row must be
flown exactly once and whole.

A plan written by ``solve`` also states its times and rows; where they are not what its
routes fly, the report says so in a note (an edited figure). With targets, the report
gives each target's search row, UAV and detection time along the routes as given.
"""

from __future__ import annotations

import math

from cppmodel.plans.checker import NodeIndex, leg_minutes, plan_problems, route_rows, sorties_of
from cppmodel.errors import InputError
from cppmodel.area.geometry import generate_rows
from cppmodel.area.model import Instance, Row
from cppmodel.plans.plan import Plan, UavRoute
from cppmodel.plans.targets import target_reports

STATED_TOL_MIN = 1e-4  # a stated time further than this from the routes' (solve rounds to 1e-6)


def evaluate(inst: Instance, data: dict, *, operators: int | None = None, tolerance_m: float = 5.0) -> dict:
    """Times and checks of a plan's routes on ``inst``.

    Operators: ``operators``, else the plan's own ``"operators"``, else the instance's.
    The times are eq 3's, from the coordinates as given; the checks are the independent
    checker's (:func:`cppmodel.plans.checker.plan_problems`), with ``tolerance_m`` for matching
    turning points to the instance's rows.
    """
    if not (math.isfinite(tolerance_m) and tolerance_m > 0):
        raise InputError(f"the tolerance must be a positive number of metres, got {tolerance_m}.")
    o = operators if operators is not None else data.get("operators", inst.fleet.operators)
    if isinstance(o, bool) or not isinstance(o, int) or o < 1:
        raise InputError(f"operators must be a positive integer, got {o!r}.")
    named = data.get("instance")
    if isinstance(named, str) and named != inst.name:
        raise InputError(f"{inst.path}: this is instance {inst.name!r}, and the plan is of instance {named!r}; "
                         "evaluate a plan on its own instance file.")
    if not data["uavs"]:  # solve's plan without routes (read_plan lets only those through)
        return {"instance": inst.name, "operators": o, "makespan_min": None, "valid": False,
                "problems": [f"its status is {data.get('status')!r}: it has no routes to evaluate"],
                "notes": [], "targets": [], "uavs": []}
    inst = inst.with_fleet(operators=o)
    to_local = inst.projector.to_local if inst.projector is not None else (lambda pts: pts)
    rows, notes = _rows(inst, data, to_local)
    graph = inst.graph(rows)
    launch = inst.launch
    speeds = inst.fleet.speeds_m_per_s
    routes = []
    for k, u in enumerate(data["uavs"], start=1):
        pts = [tuple(map(float, q)) for q in to_local([tuple(q) for q in u["route"]])]
        if not pts:
            routes.append(UavRoute(k, (), (), (), 0.0, 0.0, 0.0))
            continue
        if math.dist(pts[0], launch) > tolerance_m:
            pts.insert(0, launch)
            notes.append(f"UAV {k}'s route is taken to fly out from the launch point")
        if math.dist(pts[-1], launch) > tolerance_m:
            pts.append(launch)
            notes.append(f"UAV {k}'s route is taken to fly back to the launch point")
        routes.append(_timed(k, pts, graph, speeds[min(k, len(speeds)) - 1] * 60.0, tolerance_m))
    makespan = max(u.time_min for u in routes)
    plan = Plan(inst.name, "evaluate", "feasible", makespan, None, None, 0.0, tuple(routes))
    problems = plan_problems(plan, graph, tol_m=tolerance_m, where=lambda p: inst.quote(p, places=2))
    notes += _stated(data, makespan, routes, data.get("operators", o) == o)
    targets = () if problems or not inst.targets else target_reports(  # on the rows' own ends
        inst, rows, graph, _snapped(plan, graph, tolerance_m), inst.target_rule,
        inst.sensor.footprint_m if inst.sensor else None)
    return {"instance": inst.name, "operators": o, "makespan_min": makespan, "valid": not problems,
            "problems": problems, "notes": notes,
            "targets": [{"name": t.name, "priority": t.priority, "row": t.row, "uav": t.uav,
                         "detection_time_min": t.detection_time_min} for t in targets],
            "uavs": [{"uav": u.uav, "launch_delay_min": u.launch_delay_min, "flight_min": u.flight_min,
                      "time_min": u.time_min, "rows": list(u.rows), "reversed": list(u.reversed),
                      "sorties": list(u.sorties)} for u in routes]}


def _timed(k: int, pts: list, graph, v: float, tol_m: float) -> UavRoute:
    """UAV k's route timed by eq 3: its sorties' flights, a battery swap per landing, the delay."""
    sorties = sorties_of(pts, graph.launch, tol_m)
    flights = [sum(leg_minutes(a, b, v, graph.wind) for a, b in zip(s, s[1:])) for s in sorties]
    seq = [x for s in sorties for x in route_rows(graph, s[1:-1], tol_m)[0]]
    delay = graph.delay(k)
    swaps = (graph.battery_swap_min or 0.0) * (len(sorties) - 1)
    return UavRoute(k, tuple(r for r, _ in seq), tuple(rv for _, rv in seq), tuple(pts), delay, sum(flights),
                    sum(flights) + delay + swaps, tuple(flights) if len(flights) > 1 else ())


def _rows(inst: Instance, data: dict, to_local) -> tuple[tuple[Row, ...], list[str]]:
    """The rows to check the plan against: the instance's, unless the plan's own sweep was cut short
    by a time limit (``sweep.cut_short``): a whole search would give other rows, so its own
    ``row_segments`` are used, and a note says so."""
    sweep = data.get("sweep")
    segments = data.get("row_segments")
    if not (isinstance(sweep, dict) and sweep.get("cut_short") is True and isinstance(segments, list) and segments):
        return generate_rows(inst).rows, []
    try:
        rows = tuple(Row(*(tuple(map(float, p)) for p in to_local([tuple(s["start"]), tuple(s["end"])])))
                     for s in segments)
    except (KeyError, TypeError, ValueError):
        raise InputError("the plan's row_segments must be a list of {start: [x, y], end: [x, y]}.") from None
    return rows, ["the plan's sweep was cut short by its time limit, so it is checked against its own rows "
                  f"(row_segments, {len(rows)}), not those a whole search gives"]


def _snapped(plan: Plan, graph, tol_m: float) -> Plan:
    """The plan with each route point within ``tol_m`` of a node (a row end, the launch point) moved
    onto it (the points as given are rounded, or converted from lon/lat)."""
    from dataclasses import replace

    node = NodeIndex(graph, tol_m)

    def snap(p):
        i = node(p)
        return p if i is None else tuple(map(float, graph.points[i]))

    return replace(plan, uavs=tuple(replace(u, route=tuple(snap(p) for p in u.route)) for u in plan.uavs))


def _stated(data: dict, makespan: float, routes: list[UavRoute], same_fleet: bool = True) -> list[str]:
    """Notes where the plan's stated makespan, UAV times or rows are not what its routes fly (the
    makespan and the UAVs' times only when evaluated with the plan's own operators: other
    operators give other launch delays)."""
    def number(v):
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None

    out = []
    said = number(data.get("makespan_min")) if same_fleet else None
    if said is not None and abs(said - makespan) > STATED_TOL_MIN:
        out.append(f"the plan states a makespan of {said:.4f} min; its routes fly {makespan:.4f} min")
    for u, d in zip(routes, data["uavs"]):
        timed = (("time_min", "time", u.time_min),) if same_fleet else ()
        for key, label, value in (*timed, ("flight_min", "flight", u.flight_min)):
            said = number(d.get(key))
            if said is not None and abs(said - value) > STATED_TOL_MIN:
                out.append(f"the plan states UAV {u.uav}'s {label} as {said:.4f} min; its route flies {value:.4f} min")
        if isinstance(d.get("rows"), list) and d["rows"] != list(u.rows):
            out.append(f"the plan lists UAV {u.uav}'s rows as {d['rows']}; its route flies rows {list(u.rows)}")
    return out
