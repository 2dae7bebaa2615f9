"""The independent checker every plan passes before it is returned or written.

It trusts nothing a method computed: it reads the route coordinates, finds which row
each pair of consecutive turning points is, and recomputes every time from the
coordinates with ``math.dist`` and the UAV's speed, and every launch delay from eq 3.

Checks: every row is flown exactly once and whole (its two ends consecutive in one
route); each route starts and ends at the launch point and alternates transit legs and
rows (a route may return to the launch point between rows: a new sortie, after a
battery swap of ``battery_swap_min``, each sortie within the flight limit); the launch delay is ``t_s * ceil(k/O)`` for a used UAV and 0 otherwise; each
reported time equals the recomputed one; the makespan is the largest time; the
flight-time limit, when there is one, is kept.
"""

from __future__ import annotations

import math

from cppmodel.errors import PlanError
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan

TOL_MIN = 1e-6  # minutes
TOL_M = 1e-6    # metres


class NodeIndex:
    """The graph's nodes in a hash grid of cells ``tol_m`` wide: which node a point is, in O(1)."""

    def __init__(self, graph: Graph, tol_m: float = TOL_M) -> None:
        self.graph, self.tol, self.cell = graph, tol_m, max(tol_m, 1e-9)
        self.cells: dict[tuple[int, int], list[int]] = {}
        for i, (x, y) in enumerate(graph.points.tolist()):
            self.cells.setdefault((math.floor(x / self.cell), math.floor(y / self.cell)), []).append(i)

    def __call__(self, p) -> int | None:
        """The first node (by index) within ``tol_m`` of ``p``, or None."""
        x, y = float(p[0]), float(p[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        cx, cy = math.floor(x / self.cell), math.floor(y / self.cell)
        near = [i for dx in (-1, 0, 1) for dy in (-1, 0, 1) for i in self.cells.get((cx + dx, cy + dy), ())]
        for i in sorted(near):
            if math.dist((x, y), self.graph.points[i]) <= self.tol:
                return i
        return None


def node_of(graph: Graph, p, tol_m: float = TOL_M) -> int | None:
    """The node of ``graph`` within ``tol_m`` of point ``p``, or None."""
    return NodeIndex(graph, tol_m)(p)


def leg_minutes(p, q, airspeed_m_per_min: float, wind=(0.0, 0.0)) -> float:
    """Minutes from p to q holding the course at the airspeed in the wind (crab angle).

    Written out here, apart from :mod:`cppmodel.graph`, so the checker trusts nothing:
    the ground velocity ``g u`` satisfies ``|g u - w| = v``, hence
    ``g = w.u + sqrt(v^2 - |w|^2 + (w.u)^2)``.
    """
    d = math.dist(p, q)
    if d == 0.0:
        return 0.0
    ux, uy = (q[0] - p[0]) / d, (q[1] - p[1]) / d
    along = wind[0] * ux + wind[1] * uy
    g = along + math.sqrt(airspeed_m_per_min ** 2 - (wind[0] ** 2 + wind[1] ** 2) + along ** 2)
    return d / g


def route_rows(graph: Graph, inner, tol_m: float = TOL_M,
               index: NodeIndex | None = None) -> tuple[list[tuple[int, bool]], list[tuple]]:
    """The oriented rows that consecutive pairs of turning points fly, and the pairs that are no row."""
    node = index or NodeIndex(graph, tol_m)
    rows, bad = [], []
    for a, b in zip(inner[0::2], inner[1::2]):
        ia, ib = node(a), node(b)
        if ia is None or ib is None or ia == 0 or ib == 0 or (ia - 1) // 2 != (ib - 1) // 2 or ia == ib:
            bad.append((a, b))
            continue
        rows.append(((ia - 1) // 2, ia > ib))
    return rows, bad


def plan_problems(plan: Plan, graph: Graph, tol_m: float = TOL_M, tol_min: float = TOL_MIN,
                  where=None) -> list[str]:
    """Every way ``plan`` breaks the rules of eqs 3-9 (empty when it is valid); ``where(point)`` words
    a point for the messages (default: its planning-frame metres to the centimetre)."""
    if not plan.has_routes:
        return []
    problems: list[str] = []
    node = NodeIndex(graph, tol_m)
    flown: dict[int, int] = {}
    if len(plan.uavs) > graph.uavs:
        problems.append(f"the plan has {len(plan.uavs)} UAVs, the fleet {graph.uavs}")
    for k, u in enumerate(plan.uavs, start=1):
        if u.uav != k:
            problems.append(f"UAV number {u.uav} is listed in place {k}")
        problems += _uav_problems(k, u, graph, node, flown, tol_m, tol_min, where or _metres)
    for r in range(graph.n_rows):
        c = flown.get(r, 0)
        if c != 1:
            problems.append(f"row {r} is flown {c} times")
    times = [u.time_min for u in plan.uavs]
    if plan.makespan_min is None or abs(plan.makespan_min - max(times, default=0.0)) > tol_min:
        problems.append(f"the makespan {plan.makespan_min} is not the largest UAV time {max(times, default=0.0)}")
    if plan.bound_min is not None and plan.bound_min > plan.makespan_min + 1e-6 * max(1.0, plan.makespan_min):
        problems.append(f"the bound {plan.bound_min} lies above the makespan {plan.makespan_min}")
    return problems


def sorties_of(pts: list, launch, tol_m: float) -> list[list]:
    """A closed route cut at its returns to the launch point: one point list per sortie."""
    out, cur = [], [pts[0]]
    for p in pts[1:]:
        cur.append(p)
        if math.dist(p, launch) <= tol_m and len(cur) > 1:
            out.append(cur)
            cur = [p]
    if len(cur) > 1:
        out.append(cur)
    return out


def _metres(p) -> str:
    return f"[{p[0]:.2f}, {p[1]:.2f}]"


def _uav_problems(k: int, u, graph: Graph, node: NodeIndex, flown: dict, tol_m: float, tol_min: float,
                  where=_metres) -> list[str]:
    """UAV k's problems: sorties from and back to the launch point, whole rows, times from coordinates."""
    if not u.route:
        if u.rows or abs(u.time_min) > tol_min or abs(u.launch_delay_min) > tol_min:
            return [f"UAV {k} has no route but rows or a time"]
        return []
    pts, launch = list(u.route), graph.launch
    if math.dist(pts[0], launch) > tol_m or math.dist(pts[-1], launch) > tol_m:
        return [f"UAV {k}'s route does not start and end at the launch point"]
    problems, seq = [], []
    sorties = sorties_of(pts, launch, tol_m)
    for s in sorties:
        inner = s[1:-1]
        if len(inner) % 2 or not inner:
            why = "an odd number of turning points" if inner else "no turning points"
            return [f"UAV {k}'s route has a sortie with {why}: it does not consist of whole rows"]
        rows_here, bad = route_rows(graph, inner, tol_m, node)
        problems += [f"UAV {k} flies {where(a)} -> {where(b)}, which is no row (tolerance {tol_m:g} m)"
                     for a, b in bad]
        seq += rows_here
    for r, _ in seq:
        flown[r] = flown.get(r, 0) + 1
    if [r for r, _ in seq] != list(u.rows) or [v for _, v in seq] != list(u.reversed):
        problems.append(f"UAV {k}'s rows {list(u.rows)} do not match its route")
    if k > graph.uavs:
        return problems  # already reported: the fleet has no speed or delay for this UAV
    return problems + _time_problems(k, u, graph, sorties, tol_min)


def _time_problems(k: int, u, graph: Graph, sorties: list[list], tol_min: float) -> list[str]:
    """Times recomputed from coordinates: each sortie's flight, the swaps, the delay, the total."""
    problems = []
    v = float(graph.airspeed[k - 1])
    flights = [sum(leg_minutes(p, q, v, graph.wind) for p, q in zip(s, s[1:])) for s in sorties]
    flight = sum(flights)
    swaps = 0.0
    if len(sorties) > 1:
        if graph.battery_swap_min is None:
            return [f"UAV {k} returns to the launch point between rows ({len(sorties)} sorties), "
                    "but the fleet has no battery_swap_min"]
        swaps = graph.battery_swap_min * (len(sorties) - 1)
        given = list(u.sorties)
        if len(given) != len(flights) or any(abs(a - b) > tol_min for a, b in zip(given, flights)):
            problems.append(f"UAV {k}'s sorties {given} are not its route's {[round(f, 6) for f in flights]}")
    delay = graph.setup_time_min * math.ceil(k / graph.operators)
    if abs(u.launch_delay_min - delay) > tol_min:
        problems.append(f"UAV {k}'s launch delay is {u.launch_delay_min:.6f}, eq 3 says {delay:.6f}")
    if abs(u.flight_min - flight) > tol_min:
        problems.append(f"UAV {k}'s flight time is {u.flight_min:.6f}, its route gives {flight:.6f}")
    if abs(u.time_min - (flight + delay + swaps)) > tol_min:
        problems.append(f"UAV {k}'s time is {u.time_min:.6f}, its route, delay and swaps give "
                        f"{flight + delay + swaps:.6f}")
    lim = graph.max_flight_time_min
    for i, f in enumerate(flights):
        if lim is not None and f > lim + tol_min:
            what = f"sortie {i + 1} flies" if len(flights) > 1 else "flies"
            problems.append(f"UAV {k} {what} {f:.3f} min, over max_flight_time_min = {lim:g}")
    return problems


def check_plan(plan: Plan, graph: Graph) -> Plan:
    """Return ``plan`` if it is valid; raise :class:`PlanError` listing what is wrong."""
    problems = plan_problems(plan, graph)
    if problems:
        raise PlanError(f"plan from method '{plan.method}' failed the checker: " + "; ".join(problems))
    return plan
