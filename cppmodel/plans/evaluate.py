"""``cppmodel evaluate``: time a given plan with eq 3's rule and check it against the rows.

A plan is ``{"uavs": [{"route": [[x, y], ...]}, ...]}``, UAVs in launch order, routes in
the instance's coordinates. Published tables (the paper's Appendix B) list turning points
only: a route that does not start (end) at the launch point is taken to fly from (back
to) it, and the report says so. Times come from the coordinates as given:
``T_k = t_s ceil(k/O) + (|P0 p1| + sum of legs + |p_last P0|) / v_k``.

The check matches each consecutive pair of turning points to a row within ``tolerance_m``
(published coordinates are rounded, regenerated rows differ by metres): every row must be
flown exactly once and whole.
"""

from __future__ import annotations

import math

from cppmodel.plans.checker import leg_minutes, plan_problems, route_rows, sorties_of
from cppmodel.errors import InputError
from cppmodel.area.geometry import generate_rows
from cppmodel.area.model import Instance
from cppmodel.plans.plan import Plan, UavRoute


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
    inst = inst.with_fleet(operators=o)
    rows = generate_rows(inst).rows
    graph = inst.graph(rows)
    launch = inst.launch
    to_local = inst.projector.to_local if inst.projector is not None else (lambda pts: pts)
    speeds = inst.fleet.speeds_m_per_s
    routes, notes = [], []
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
    problems = plan_problems(plan, graph, tol_m=tolerance_m)
    return {"instance": inst.name, "operators": o, "makespan_min": makespan, "valid": not problems,
            "problems": problems, "notes": notes,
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
