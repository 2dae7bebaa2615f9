"""The independent checker every plan passes before it is returned or written.

It trusts nothing a method computed: it reads the route coordinates, finds which row
each pair of consecutive turning points is, and recomputes every time from the
coordinates with ``math.dist`` and the UAV's speed, and every launch delay from eq 3.

Checks: every row is flown exactly once and whole (its two ends consecutive in one
route); each route starts and ends at the launch point and alternates transit legs and
rows; the launch delay is ``t_s * ceil(k/O)`` for a used UAV and 0 otherwise; each
reported time equals the recomputed one; the makespan is the largest time; the
flight-time limit, when there is one, is kept.
"""

from __future__ import annotations

import math

from cppmodel.errors import PlanError
from cppmodel.graph import Graph
from cppmodel.plan import Plan

TOL_MIN = 1e-6  # minutes
TOL_M = 1e-6    # metres


def node_of(graph: Graph, p, tol_m: float = TOL_M) -> int | None:
    """The node of ``graph`` within ``tol_m`` of point ``p``, or None."""
    for i in range(graph.n_nodes):
        if math.dist(p, graph.points[i]) <= tol_m:
            return i
    return None


def route_rows(graph: Graph, inner, tol_m: float = TOL_M) -> tuple[list[tuple[int, bool]], list[tuple]]:
    """The oriented rows that consecutive pairs of turning points fly, and the pairs that are no row."""
    rows, bad = [], []
    for a, b in zip(inner[0::2], inner[1::2]):
        ia, ib = node_of(graph, a, tol_m), node_of(graph, b, tol_m)
        if ia is None or ib is None or ia == 0 or ib == 0 or (ia - 1) // 2 != (ib - 1) // 2 or ia == ib:
            bad.append((a, b))
            continue
        rows.append(((ia - 1) // 2, ia > ib))
    return rows, bad


def plan_problems(plan: Plan, graph: Graph, tol_m: float = TOL_M) -> list[str]:
    """Every way ``plan`` breaks the rules of eqs 3-9 (empty when it is valid)."""
    if not plan.has_routes:
        return []
    problems: list[str] = []
    launch = graph.launch

    flown: dict[int, int] = {}
    if len(plan.uavs) > graph.uavs:
        problems.append(f"the plan has {len(plan.uavs)} UAVs, the fleet {graph.uavs}")
    for k, u in enumerate(plan.uavs, start=1):
        if u.uav != k:
            problems.append(f"UAV number {u.uav} is listed in place {k}")
        if not u.route:
            if u.rows or abs(u.time_min) > TOL_MIN or abs(u.launch_delay_min) > TOL_MIN:
                problems.append(f"UAV {k} has no route but rows or a time")
            continue
        pts = list(u.route)
        if math.dist(pts[0], launch) > tol_m or math.dist(pts[-1], launch) > tol_m:
            problems.append(f"UAV {k}'s route does not start and end at the launch point")
        inner = pts[1:-1]
        if len(inner) % 2 or not inner:
            why = "an odd number of turning points" if inner else "no turning points"
            problems.append(f"UAV {k}'s route has {why}: it does not consist of whole rows")
            continue
        rows_here, bad = route_rows(graph, inner, tol_m)
        for a, b in bad:
            problems.append(f"UAV {k} flies {list(a)} -> {list(b)}, which is no row (tolerance {tol_m:g} m)")
        for r, _ in rows_here:
            flown[r] = flown.get(r, 0) + 1
        if [r for r, _ in rows_here] != list(u.rows) or [v for _, v in rows_here] != list(u.reversed):
            problems.append(f"UAV {k}'s rows {list(u.rows)} do not match its route")
        if k > graph.uavs:
            continue  # already reported: the fleet has no speed or delay for this UAV
        # times from coordinates
        flight = 0.0
        for p, q in zip(pts, pts[1:]):
            i, j = node_of(graph, p, tol_m), node_of(graph, q, tol_m)
            if i is None or j is None:
                break
            flight += math.dist(p, q) / float(graph.speeds[k - 1, i, j])
        delay = graph.setup_time_min * math.ceil(k / graph.operators)
        if abs(u.launch_delay_min - delay) > TOL_MIN:
            problems.append(f"UAV {k}'s launch delay is {u.launch_delay_min:.6f}, eq 3 says {delay:.6f}")
        if abs(u.flight_min - flight) > TOL_MIN:
            problems.append(f"UAV {k}'s flight time is {u.flight_min:.6f}, its route gives {flight:.6f}")
        if abs(u.time_min - (flight + delay)) > TOL_MIN:
            problems.append(f"UAV {k}'s time is {u.time_min:.6f}, its route and delay give {flight + delay:.6f}")
        lim = graph.max_flight_time_min
        if lim is not None and flight > lim + TOL_MIN:
            problems.append(f"UAV {k} flies {flight:.3f} min, over max_flight_time_min = {lim:g}")
    for r in range(graph.n_rows):
        c = flown.get(r, 0)
        if c != 1:
            problems.append(f"row {r} is flown {c} times")
    times = [u.time_min for u in plan.uavs]
    if plan.makespan_min is None or abs(plan.makespan_min - max(times, default=0.0)) > TOL_MIN:
        problems.append(f"the makespan {plan.makespan_min} is not the largest UAV time {max(times, default=0.0)}")
    if plan.bound_min is not None and plan.bound_min > plan.makespan_min + 1e-6 * max(1.0, plan.makespan_min):
        problems.append(f"the bound {plan.bound_min} lies above the makespan {plan.makespan_min}")
    return problems


def check_plan(plan: Plan, graph: Graph) -> Plan:
    """Return ``plan`` if it is valid; raise :class:`PlanError` listing what is wrong."""
    problems = plan_problems(plan, graph)
    if problems:
        raise PlanError(f"plan from method '{plan.method}' failed the checker: " + "; ".join(problems))
    return plan
