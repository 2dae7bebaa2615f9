"""One plan type for every method: routes, times, makespan, and how it was obtained.

A method decides, for each UAV in launch order, which rows it flies, in which order and
direction (a *sequence* of ``(row, reversed)`` pairs). :func:`make_plan` turns sequences
into a :class:`Plan` with eq 3's times; :func:`cppmodel.plans.checker.check_plan` verifies
every plan independently, from coordinates, before it is returned or written.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

from cppmodel.graph import Graph

Point = tuple[float, float]
Sequence_ = list[tuple[int, bool]]

STATUSES = ("optimal", "feasible", "infeasible", "no_solution")


@dataclass(frozen=True)
class UavRoute:
    """UAV ``uav`` (1-based, launch order): its rows in flown order and its times.

    ``route`` lists the turning points from the launch point back to it (empty when
    the UAV is not used). ``reversed[i]`` says row ``rows[i]`` is flown end -> start.
    """

    uav: int
    rows: tuple[int, ...]
    reversed: tuple[bool, ...]
    route: tuple[Point, ...]
    launch_delay_min: float
    flight_min: float
    time_min: float
    sorties: tuple[float, ...] = ()  # flight minutes of each sortie when there are several

    @property
    def used(self) -> bool:
        return bool(self.rows)


@dataclass(frozen=True)
class TargetReport:
    """Where and when a target is searched: its row, entry end, UAV and detection time."""

    name: str
    priority: int
    position: Point
    row: int
    entry: Point
    uav: int | None
    detection_time_min: float | None
    offset_m: float | None = None
    in_footprint: bool | None = None


@dataclass(frozen=True)
class Plan:
    """A multi-UAV coverage plan and the facts of its solve."""

    instance: str
    method: str
    status: str
    makespan_min: float | None
    bound_min: float | None
    gap: float | None
    solve_seconds: float
    uavs: tuple[UavRoute, ...]
    solver: str | None = None
    targets: tuple[TargetReport, ...] = ()
    message: str = ""
    stats: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    @property
    def has_routes(self) -> bool:
        return self.status in ("optimal", "feasible")

    def sequences(self) -> list[Sequence_]:
        return [list(zip(u.rows, u.reversed)) for u in self.uavs]

    def with_(self, **kw) -> "Plan":
        return replace(self, **kw)


def uav_route(graph: Graph, k: int, seq: Sequence_) -> UavRoute:
    """UAV k's (1-based) route and times (eq 3) for a sequence of oriented rows."""
    if not seq:
        return UavRoute(k, (), (), (), 0.0, 0.0, 0.0)
    nodes = graph.node_path(seq) + [0]
    flight = graph.flight(k - 1, seq)
    delay = graph.delay(k)
    route = tuple((float(graph.points[i, 0]), float(graph.points[i, 1])) for i in nodes)
    return UavRoute(k, tuple(r for r, _ in seq), tuple(bool(v) for _, v in seq), route,
                    delay, flight, flight + delay)


def sortie_route(graph: Graph, k: int, sorties: Sequence[Sequence_]) -> UavRoute:
    """UAV k's (1-based) route over several sorties, landing at the launch point between them.

    Its time is eq 3's delay + every sortie's flight + ``battery_swap_min`` per landing.
    """
    sorties = [list(s) for s in sorties if s]
    if len(sorties) <= 1:
        return uav_route(graph, k, sorties[0] if sorties else [])
    nodes = [0]
    for s in sorties:
        nodes += graph.node_path(s)[1:] + [0]
    flights = tuple(graph.flight(k - 1, s) for s in sorties)
    delay = graph.delay(k)
    swaps = (graph.battery_swap_min or 0.0) * (len(sorties) - 1)
    route = tuple((float(graph.points[i, 0]), float(graph.points[i, 1])) for i in nodes)
    seq = [x for s in sorties for x in s]
    return UavRoute(k, tuple(r for r, _ in seq), tuple(bool(v) for _, v in seq), route, delay,
                    sum(flights), delay + sum(flights) + swaps, flights)


def relative_gap(makespan: float | None, bound: float | None) -> float | None:
    """``(makespan - bound) / makespan``, 0 when equal to rounding, None without a bound."""
    if bound is None or makespan is None or makespan <= 0:
        return None
    gap = max(0.0, (makespan - bound) / makespan)
    return 0.0 if gap < 1e-12 else gap  # the same number summed in another order


def make_plan(graph: Graph, sequences: Sequence[Sequence_], *, instance: str, method: str,
              status: str = "feasible", bound_min: float | None = None,
              solve_seconds: float = 0.0, solver: str | None = None, message: str = "",
              stats: dict | None = None, sorties: Sequence[Sequence[Sequence_]] | None = None) -> Plan:
    """A plan from per-UAV sequences (UAVs in launch order, missing ones unused).

    ``sorties``, when given, replaces ``sequences``: per UAV, its sorties' sequences.
    """
    if sorties is not None:
        sorties = list(sorties) + [[] for _ in range(graph.uavs - len(sorties))]
        uavs = tuple(sortie_route(graph, k + 1, s) for k, s in enumerate(sorties))
    else:
        seqs = list(sequences) + [[] for _ in range(graph.uavs - len(sequences))]
        if len(seqs) > graph.uavs:
            raise ValueError(f"{len(seqs)} routes for {graph.uavs} UAVs")
        uavs = tuple(uav_route(graph, k + 1, s) for k, s in enumerate(seqs))
    makespan = max((u.time_min for u in uavs), default=0.0)
    if status == "optimal" and bound_min is None:
        bound_min = makespan
    return Plan(instance, method, status, makespan, bound_min, relative_gap(makespan, bound_min), solve_seconds, uavs,
                solver, (), message, dict(stats or {}))


def no_plan(*, instance: str, method: str, status: str, message: str,
            bound_min: float | None = None, solve_seconds: float = 0.0,
            solver: str | None = None, stats: dict | None = None) -> Plan:
    """A plan without routes: ``infeasible`` or ``no_solution``, with the reason."""
    return Plan(instance, method, status, None, bound_min, None, solve_seconds, (), solver,
                (), message, dict(stats or {}))
