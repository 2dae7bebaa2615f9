"""Oriented-row codes and fast route times, shared by the local searches.

Oriented rows are coded as integers ``o = 2 r + rev``: row ``r`` flown start -> end
(``rev = 0``) or end -> start (``rev = 1``). With the graph's numbering (row ``r``'s
ends are nodes ``2r+1`` and ``2r+2``) the entry node of ``o`` is ``o + 1`` and its exit
node ``(o ^ 1) + 1``.
"""

from __future__ import annotations

from typing import Sequence

from cppmodel.graph import Graph

TOL = 1e-9
Key = tuple[float, float, float]  # (flight-limit excess, makespan, sum of times)


def encode(seq: Sequence[tuple[int, bool]]) -> list[int]:
    """``(row, reversed)`` pairs -> oriented-row codes."""
    return [2 * int(r) + int(bool(v)) for r, v in seq]


def decode(codes: Sequence[int]) -> list[tuple[int, bool]]:
    """Oriented-row codes -> ``(row, reversed)`` pairs."""
    return [(int(o) // 2, bool(int(o) % 2)) for o in codes]


def route_flight(graph: Graph, k: int, seq: Sequence[tuple[int, bool]]) -> float:
    """Closed-route flight minutes of one UAV, launch point to launch point.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    k : int
        UAV index, 0-based (``graph.times[k]``).
    seq : sequence of (int, bool)
        ``(row, reversed)`` pairs in flown order.

    Returns
    -------
    float
        Flight minutes without the launch delay; 0 for an empty sequence.
    """
    return graph.flight(k, seq)


def makespan(graph: Graph, seqs: Sequence[Sequence[tuple[int, bool]]]) -> float:
    """Eq 3's ``max_k T_k``, ``T_k`` = flight + ``d_k`` for a used UAV, 0 for an unused one.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    seqs : sequence of sequences of (int, bool)
        One sequence per UAV in launch order.

    Returns
    -------
    float
        The largest UAV time in minutes (0 when no UAV flies).
    """
    return max((route_flight(graph, k, s) + graph.delay(k + 1)
                for k, s in enumerate(seqs) if s), default=0.0)


class RouteTimer:
    """Fast pure-Python flight times of coded routes, for local search."""

    def __init__(self, graph: Graph) -> None:
        self.t = [graph.times[k].tolist() for k in range(graph.uavs)]
        self.delay = [graph.delay(k + 1) for k in range(graph.uavs)]
        self.limit = graph.max_flight_time_min

    def flight(self, k: int, codes: Sequence[int]) -> float:
        """Closed-route flight of UAV ``k`` (0-based) over ``codes``."""
        if not codes:
            return 0.0
        t, node, total = self.t[k], 0, 0.0
        for o in codes:
            e, x = o + 1, (o ^ 1) + 1
            total += t[node][e] + t[e][x]
            node = x
        return total + t[node][0]

    def cost(self, k: int, codes: Sequence[int]) -> tuple[float, float]:
        """(T_k, flight over the limit) of UAV ``k`` flying ``codes`` (0, 0 when unused)."""
        if not codes:
            return 0.0, 0.0
        f = self.flight(k, codes)
        return f + self.delay[k], (max(0.0, f - self.limit) if self.limit is not None else 0.0)

    @staticmethod
    def key(costs: Sequence[tuple[float, float]]) -> Key:
        """(total excess over the flight limit, makespan, sum of times) of a plan."""
        return (sum(e for _, e in costs), max(t for t, _ in costs), sum(t for t, _ in costs))


def better(new: Key, old: Key) -> bool:
    """Whether ``new`` improves on ``old`` lexicographically (excess, makespan, sum).

    No criterion may drift up (ties need ``<=``), so a descent that only takes
    improving moves cannot cycle.
    """
    if new[0] < old[0] - TOL:
        return True
    if new[0] > old[0]:
        return False
    if new[1] < old[1] - TOL:
        return True
    return new[1] <= old[1] and new[2] < old[2] - TOL
