"""``--method exact``: the proven optimum of eqs 3-9 by dynamic programming over row sets.

Why this is eqs 3-9 and not an approximation of them: with eq 4 (every row end entered
once), eq 5 (flow conservation per UAV) and eq 7 (the two ends of a row joined by one
arc), a UAV that enters a row end must leave through its partner, so every feasible X of
the model is a set of closed routes from node 1, each a sequence of whole rows flown in
one direction. Eq 6 removes the cycles that avoid node 1. A solution is therefore fully
described by (a) which rows each UAV flies, (b) their order and direction; its cost is
eq 3's ``T_k`` and its objective ``max_k T_k``. The two stages below enumerate exactly
this space, with dominance only, so the value they return is the optimum of the model.

1. Held-Karp over oriented rows: for every row set S and every last oriented row, the
   shortest flight from the launch point covering S; closing the route back to node 1
   gives ``tour_k(S)``, the best flight of UAV k over S (one table per distinct speed
   matrix ``C/V^k``). A flight-time limit makes ``tour_k(S)`` infinite where exceeded.
2. Min-max partition over UAVs in launch order: ``g_k(S) = min over T ⊆ S of
   max(g_{k-1}(S minus T), tour_k(T) + d_k)``, with ``d_k = t_s ceil(k/O)`` when T is not
   empty and 0 otherwise (eq 3), ``g_0(empty) = 0``. ``g_M(all rows)`` is the optimum.

Targets first (``priority-exact``) changes stage 1 only: a UAV owning target rows flies
them first, in priority order and from their entry ends, then the rest of its set.

Cost: stage 1 is O(2^R R^2), stage 2 O(M 3^R); 12 rows and 4 UAVs take well under a
second with numpy, and ``max_rows`` (default 14) guards memory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cppmodel.budget import Budget
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.heldkarp import HeldKarp
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.plans.targets import PriorityRows

INF = np.inf


def _speed_classes(graph: Graph) -> list[int]:
    """For each UAV, the index of the first UAV with the same times (the same airspeed)."""
    return [graph.speed_class(k) for k in range(graph.uavs)]


class _Tours:
    """``tour_k(S)`` for every UAV k and row set S, and the sequence behind each."""

    def __init__(self, graph: Graph, prio: PriorityRows | None) -> None:
        self.graph, self.prio = graph, prio
        R = graph.n_rows
        self.cls = _speed_classes(graph)
        self.hk: dict[tuple[int, int], HeldKarp] = {}
        self.tour: dict[int, np.ndarray] = {}
        for c in sorted(set(self.cls)):
            t = np.asarray(graph.times[c])
            base = self._hk(c, 0)
            if prio is None or not prio.rows:
                self.tour[c] = base.tour.copy()
                continue
            tour = np.full(1 << R, INF)
            tmask = sum(1 << r for r in prio.rows)
            free = np.array([m for m in range(1 << R) if m & tmask == 0])
            for sub in range(1 << len(prio.rows)):
                chosen = [i for i in range(len(prio.rows)) if sub >> i & 1]
                if prio.max_per_uav is not None and sum(prio.counts[i] for i in chosen) > prio.max_per_uav:
                    continue
                pmask = sum(1 << prio.rows[i] for i in chosen)
                if not chosen:
                    tour[free] = base.tour[free]
                    continue
                pre, node = self._prefix(t, chosen)
                hk = self._hk(c, node)
                tour[free | pmask] = pre + hk.tour[free]
            self.tour[c] = tour

    def _hk(self, c: int, start: int) -> HeldKarp:
        if (c, start) not in self.hk:
            self.hk[c, start] = HeldKarp(np.asarray(self.graph.times[c]), self.graph.n_rows, start)
        return self.hk[c, start]

    def _prefix(self, t: np.ndarray, chosen: list[int]) -> tuple[float, int]:
        """Flight from the launch point through the chosen target rows, and where it ends."""
        nodes = self.graph.node_path([(self.prio.rows[i], self.prio.reversed[i]) for i in chosen])
        return float(sum(t[i, j] for i, j in zip(nodes, nodes[1:]))), nodes[-1]

    def sequence(self, k: int, mask: int) -> list[tuple[int, bool]]:
        """UAV k's (0-based) best sequence over ``mask``, target rows first."""
        c = self.cls[k]
        prio = self.prio
        if prio is None or not prio.rows:
            return self._hk(c, 0).sequence(mask)
        chosen = [i for i, r in enumerate(prio.rows) if mask >> r & 1]
        head = [(prio.rows[i], prio.reversed[i]) for i in chosen]
        rest = mask & ~sum(1 << prio.rows[i] for i in chosen)
        start = self._prefix(np.asarray(self.graph.times[c]), chosen)[1] if chosen else 0
        return head + self._hk(c, start).sequence(rest)


def _submask_pairs(R: int) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (S, T) with T a subset of S, as two arrays (3^R of them)."""
    S = np.zeros(1, dtype=np.int64)
    T = np.zeros(1, dtype=np.int64)
    for b in range(R):
        bit = 1 << b
        S = np.concatenate([S, S | bit, S | bit])
        T = np.concatenate([T, T, T | bit])
    return S, T


@dataclass(frozen=True)
class ExactParams:
    """The ``[exact]`` table: guards on the DP's size."""

    max_rows: int = param(14, "largest row count the DP takes (memory grows as 3^R)")
    max_memory_mb: int = param(4096, "refuse, before allocating, a DP that would need more")

    def __post_init__(self) -> None:
        if self.max_rows < 1 or self.max_memory_mb < 1:
            raise ValueError("max_rows" if self.max_rows < 1 else "max_memory_mb", "must be at least 1")


def memory_mb(n_rows: int, n_classes: int = 1) -> float:
    """The DP's peak memory estimate: Held-Karp tables plus the 3^R submask pairs."""
    hk = (1 << n_rows) * 2 * max(n_rows, 1) * 8 * 2 * n_classes
    return (hk + 3 ** n_rows * 48) / 2 ** 20


def too_big(graph: Graph, params: ExactParams) -> str | None:
    """Why the DP must not run on ``graph`` (one sentence), or None when it fits."""
    R = graph.n_rows
    need = memory_mb(R, len(set(_speed_classes(graph))))
    if R > params.max_rows:
        return (f"{R} rows exceed the exact method's max_rows = {params.max_rows} (its memory grows as 3^R: "
                f"about {need:,.0f} MB here); use --method fast or auto, or raise [exact] max_rows and max_memory_mb.")
    if need > params.max_memory_mb:
        return (f"the exact method would need about {need:,.0f} MB for {R} rows, more than [exact] "
                f"max_memory_mb = {params.max_memory_mb}; use --method fast or auto.")
    return None


def solve_exact(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
                max_rows: int = 14, method: str | None = None,
                params: ExactParams | None = None) -> Plan:
    """The proven optimum of eqs 3-9 (plus targets first when ``prio`` is given)."""
    t0 = time.perf_counter()
    method = method or ("priority-exact" if prio else "exact")
    params = params or ExactParams(max_rows=max_rows)
    why = too_big(graph, params)
    if why:
        return no_plan(instance=instance, method=method, status="no_solution", message=why,
                       solve_seconds=time.perf_counter() - t0)
    tours = _Tours(graph, prio)
    cost = _costs(graph, tours)
    gs = _partition(graph.n_rows, cost)
    best = float(gs[-1][-1])
    if not np.isfinite(best):
        return no_plan(instance=instance, method=method, status="infeasible",
                       message=_why_infeasible(graph, tours, cost, prio),
                       solve_seconds=time.perf_counter() - t0)
    masks = _used_first(graph, tours.cls, _reconstruct(graph.n_rows, gs, cost))
    seqs = [tours.sequence(k, masks[k]) for k in range(graph.uavs)]
    R = graph.n_rows
    return make_plan(graph, seqs, instance=instance, method=method, status="optimal",
                     bound_min=best, solve_seconds=time.perf_counter() - t0, solver="dp",
                     stats={"states": 3 ** R * graph.uavs + (1 << R) * 2 * R})


def _costs(graph: Graph, tours: _Tours) -> list[np.ndarray]:
    """Per UAV: eq 3's T_k of flying each row set (inf over the flight limit, 0 when empty)."""
    lim, cost = graph.max_flight_time_min, []
    for k in range(graph.uavs):
        tour = tours.tour[tours.cls[k]]
        c = tour + graph.delay(k + 1)
        if lim is not None:
            c = np.where(tour > lim + 1e-9, INF, c)
        c[0] = 0.0
        cost.append(c)
    return cost


def _partition(R: int, cost: list[np.ndarray]) -> list[np.ndarray]:
    """Stage 2: ``g_k(S)`` for k = 0..M (the last entry's full set is the optimum)."""
    S, T = _submask_pairs(R)
    g_prev = np.full(1 << R, INF)
    g_prev[0] = 0.0
    gs = [g_prev]
    for c in cost:
        vals = np.maximum(g_prev[S ^ T], c[T])
        g = np.full(1 << R, INF)
        np.minimum.at(g, S, vals)
        gs.append(g)
        g_prev = g
    return gs


def _reconstruct(R: int, gs: list[np.ndarray], cost: list[np.ndarray]) -> list[int]:
    """Each UAV's row set of an optimal partition, last UAV first."""
    M = len(cost)
    masks, rest = [0] * M, (1 << R) - 1
    for k in range(M, 0, -1):
        target, sub = gs[k][rest], rest
        while max(gs[k - 1][rest ^ sub], cost[k - 1][sub]) > target + 1e-12:
            if sub == 0:
                raise AssertionError("partition reconstruction failed")
            sub = (sub - 1) & rest
        masks[k - 1] = sub
        rest ^= sub
    return masks


def _used_first(graph: Graph, cls: list[int], masks: list[int]) -> list[int]:
    """Among interchangeable UAVs (same delay, same speeds), give the rows to the first ones.

    They cost the same, so the optimum is unchanged; plans then never show UAV 3 idle
    while UAV 4, launched in the same batch, flies.
    """
    out = list(masks)
    groups: dict[tuple[float, int], list[int]] = {}
    for k in range(graph.uavs):
        groups.setdefault((graph.delay(k + 1), cls[k]), []).append(k)
    for ks in groups.values():
        used = [out[k] for k in ks if out[k]] + [0] * sum(1 for k in ks if not out[k])
        for k, m in zip(ks, used):
            out[k] = m
    return out


def _why_infeasible(graph: Graph, tours: _Tours, cost: list[np.ndarray], prio) -> str:
    lim = graph.max_flight_time_min
    if lim is not None:
        single = [min(tours.tour[c][1 << r] for c in set(tours.cls)) for r in range(graph.n_rows)]
        worst = int(np.argmax(single))
        if single[worst] > lim + 1e-9:
            return (f"row {worst} alone needs {single[worst]:.2f} min of flight (out and back), more than "
                    f"max_flight_time_min = {lim:g}; no plan can keep the endurance limit.")
        return (f"the rows cannot be split among {graph.uavs} UAVs so that each flies at most "
                f"max_flight_time_min = {lim:g} min; add UAVs or raise the limit.")
    if prio is not None and prio.max_per_uav is not None:
        return (f"{sum(prio.counts)} targets cannot be shared among {graph.uavs} UAVs with at most "
                f"{prio.max_per_uav} targets each; add UAVs or cluster the targets.")
    return "no feasible plan exists."


def _solve(problem: Problem, params: ExactParams, budget: Budget, seed: int) -> Plan:
    return solve_exact(problem.graph, instance=problem.name, prio=problem.prio, params=params)


EXACT = Method("exact", "exact", "eqs 3-9, proven optimum by dynamic programming (Held-Karp + min-max partition)",
               _solve, ExactParams, "exact")
COVERAGE = Method("coverage", "exact", "the same as exact: coverage without priority, proven (the paper's name)",
                  _solve, ExactParams, "exact")
PRIORITY_EXACT = Method("priority-exact", "exact",
                        "targets first (each UAV flies its target rows first, in priority order), proven optimum",
                        _solve, ExactParams, "exact", targets="need")
