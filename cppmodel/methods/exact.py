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
   matrix ``C/V^k``; :mod:`cppmodel.routing.tours`). A flight-time limit makes
   ``tour_k(S)`` infinite where exceeded.
2. Min-max partition over UAVs in launch order: ``g_k(S) = min over T ⊆ S of
   max(g_{k-1}(S minus T), tour_k(T) + d_k)``, with ``d_k = t_s ceil(k/O)`` when T is not
   empty and 0 otherwise (eq 3), ``g_0(empty) = 0``. ``g_M(all rows)`` is the optimum.

Battery swaps (a flight limit and ``battery_swap_min``) change stage 1 only: ``tour_k(S)``
becomes the best sorties over S, ``s(S) = min(t(S), min over T ⊂ S of t(T) + swap +
s(S minus T))`` with t the one-sortie flight (inf above the limit), a (min, +) subset
convolution repeated once per sortie the best plans need; with targets, a UAV's target
rows open its first sortie, or its first few sorties (:func:`~cppmodel.routing.sortietours.sortie_table`). The plan
lists each UAV's sorties (``stats.planned_sorties``) and is the optimum with sorties.
About 1-2 s at 16 rows, two to three times the one-battery DP.

Targets first (``priority-exact``) changes stage 1 only: a UAV owning target rows flies
them first, in priority order and from their entry ends, then the rest of its set.

How it is kept small (none of it changes the value):
- stage 2 runs in chunks of low bits (:mod:`cppmodel.routing.partition`), so memory is
  O(M 2^R) and not 48 bytes x 3^R; the last UAV needs only the full set (O(2^R));
- an incumbent -- the best split of the rows into contiguous blocks, UAVs in launch
  order, priced with the same tours -- prunes every entry and pair above its value;
- UAVs that cannot fly any row set within the incumbent (a long launch delay) are left
  out, and of interchangeable UAVs (same delay and speeds) at most R are kept;
- with targets, Held-Karp runs over the rows without targets only (after the prefix of
  target rows nothing else is forced), 2^(R-T) sets per table.

Rows go, among optimal plans, to the earliest UAVs that fly them no later: no plan shows
a row waiting for a late launch while an earlier UAV of the same kind idles.

Cost: stage 1 is O(2^R R^2), stage 2 O(M 3^R) at worst; 16 rows and 4 UAVs took 1-2 s
and 72 MB (whole process) here, 18 rows about 3 s and 200 MB. ``max_rows`` (default 16) and ``max_memory_mb`` guard it,
with the estimate of :func:`memory_mb` checked before anything is allocated.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cppmodel.budget import Budget
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.partition import DEFAULT_LOW_BITS, partition
from cppmodel.routing.sortietours import one_sortie, sortie_table, sorties_of
from cppmodel.routing.split import unflyable_row
from cppmodel.routing.tours import Tours, speed_classes
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.plans.targets import PriorityRows

INF = np.inf


@dataclass(frozen=True)
class ExactParams:
    """The ``[exact]`` table: guards on the DP's size."""

    max_rows: int = param(16, "largest row count the DP takes (time grows as 3^R, memory as 2^R R)")
    max_memory_mb: int = param(4096, "refuse, before allocating, a DP that would need more")

    def __post_init__(self) -> None:
        if self.max_rows < 1 or self.max_memory_mb < 1:
            raise ValueError("max_rows" if self.max_rows < 1 else "max_memory_mb", "must be at least 1")


def memory_mb(n_rows: int, n_classes: int = 1, n_uavs: int = 1, n_starts: int = 1,
              n_free: int | None = None) -> float:
    """The DP's peak memory estimate (MB), Python itself not included.

    Held-Karp keeps one table of 2^F x 2F floats per speed class and start node, over the
    F rows without targets (targets first adds one start per target row), and a
    temporary of the same size while it is built; the partition keeps, per UAV in it, its
    costs and one layer (2^R floats each), plus one chunk of low pairs
    (:mod:`cppmodel.routing.partition`, about 40 bytes x 3^l).
    """
    R = min(max(n_rows, 1), 200)                 # beyond, the number only grows: no overflow
    F = R if n_free is None else min(max(n_free, 1), 200)
    hk = 2.0 ** F * 2 * F * 8 * (n_classes * n_starts + 1)
    layers = 2.0 ** R * 8 * (2 * max(n_uavs, 1) + 4 * n_classes)
    chunk = 3.0 ** min(R, DEFAULT_LOW_BITS) * 40
    return (hk + layers + chunk) / 2 ** 20


def _fleet_bound(graph: Graph) -> int:
    """How many UAVs can matter, known before any table: those launched before one UAV could finish.

    UAV 1 flying every row boustrophedon is a plan; a UAV whose delay alone reaches its
    time flies nothing in an optimum. Without that plan (flight limit) every UAV counts.
    """
    R, M = graph.n_rows, graph.uavs
    seq = [(r, bool(r % 2)) for r in range(R)]
    flight = graph.flight(0, seq)
    lim = graph.max_flight_time_min
    if lim is not None and flight > lim:
        return M
    z = flight + graph.delay(1)
    return sum(1 for k in range(1, M + 1) if graph.delay(k) < z) or 1


def seconds_estimate(n_rows: int, n_tables: int = 1, n_uavs: int = 2) -> float:
    """The DP's time without pruning (s), from measurements on one core of a 2-core machine.

    Held-Karp took 0.2 s per table at 16 rows (it grows as 2^R R^2), one full partition
    layer 0.12 s (as 3^R); M UAVs need M - 2 layers. Pruning by the incumbent usually
    saves a good part of the layers; two shared cores vary up to 3x.
    """
    R = min(max(n_rows, 1), 200)
    hk = 0.2 * n_tables * 2.0 ** (R - 16) * R * R / 256
    layers = 0.12 * max(n_uavs - 2, 0) * 3.0 ** (R - 16)
    return hk + layers


def _amount(x: float) -> str:
    """A count for a sentence: grouped digits, or two significant ones when huge."""
    return f"{x:,.0f}" if x < 1e7 else f"{x:.1e}"


def too_big(graph: Graph, params: ExactParams, prio: PriorityRows | None = None) -> str | None:
    """Why the DP must not run on ``graph`` (one sentence), or None when it fits."""
    R = graph.n_rows
    classes = len(set(speed_classes(graph)))
    starts = 1 + (len(prio.rows) if prio is not None else 0)
    free = R - (len(set(prio.rows)) if prio is not None else 0)
    uavs = min(graph.uavs, _fleet_bound(graph))
    need = memory_mb(R, classes, uavs, starts, free)
    if R > params.max_rows:
        secs = seconds_estimate(R, classes * starts, uavs)
        return (f"{R} rows exceed the exact method's max_rows = {params.max_rows} (its time grows as 3^R: "
                f"about {_amount(secs)} s and {_amount(need)} MB here); use --method fast or auto, "
                f"or raise [exact] max_rows.")
    if need > params.max_memory_mb:
        return (f"the exact method would need about {_amount(need)} MB for {R} rows, more than [exact] "
                f"max_memory_mb = {params.max_memory_mb}; use --method fast or auto.")
    return None


def solve_exact(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
                max_rows: int = 16, method: str | None = None,
                params: ExactParams | None = None, low_bits: int = DEFAULT_LOW_BITS,
                prune: bool = True) -> Plan:
    """The proven optimum of eqs 3-9 (plus targets first when ``prio`` is given).

    ``low_bits`` and ``prune`` change how the partition is computed, never its value
    (tests force tiny chunks and no pruning to check that).
    """
    t0 = time.perf_counter()
    method = method or ("priority-exact" if prio else "exact")
    params = params or ExactParams(max_rows=max_rows)
    why = too_big(graph, params, prio)
    if why:
        return no_plan(instance=instance, method=method, status="no_solution", message=why,
                       solve_seconds=time.perf_counter() - t0)
    tours = Tours(graph, prio)
    flights = _flights(graph, tours)
    z = _block_incumbent(graph, tours, flights) if prune else INF
    kept = _useful_uavs(graph, tours, flights, z)
    best, part = partition([_cost(graph, tours, flights, k) for k in kept], z, low_bits)
    if not np.isfinite(best):
        return no_plan(instance=instance, method=method, status="infeasible",
                       message=_why_infeasible(graph, tours, prio),
                       solve_seconds=time.perf_counter() - t0)
    masks = [0] * graph.uavs
    for k, m in zip(kept, part):
        masks[k] = m
    masks = _used_first(graph, tours, flights, masks)
    R = graph.n_rows
    stats = {"states": 3 ** R * max(len(kept) - 2, 0) + (1 << R) * 2 * R, "uavs_in_dp": len(kept),
             "incumbent": float(z)}
    done = dict(instance=instance, method=method, status="optimal", bound_min=best,
                solve_seconds=time.perf_counter() - t0, solver="dp")
    if graph.multi_sortie:
        sorties = [[tours.sequence(k, a) for a in sorties_of(graph, tours, flights, k, masks[k])]
                   for k in range(graph.uavs)]
        return make_plan(graph, [], sorties=sorties, stats={**stats, "planned_sorties": True}, **done)
    return make_plan(graph, [tours.sequence(k, masks[k]) for k in range(graph.uavs)], stats=stats, **done)


def _flights(graph: Graph, tours: Tours) -> dict[int, np.ndarray]:
    """Per speed class, every row set's least flight within the flight limit (inf where none keeps it).

    One closed route (``tours.tour``); with battery swaps, the best sorties and swaps
    between them, :func:`~cppmodel.routing.sortietours.sortie_table`.
    """
    out = {}
    for c in tours.tour:
        one = one_sortie(graph, tours, c)
        out[c] = sortie_table(graph, tours, one) if graph.multi_sortie else one
    return out


def _cost(graph: Graph, tours: Tours, flights: dict, k: int, masks: np.ndarray | None = None) -> np.ndarray:
    """Eq 3's T_k of UAV k (0-based) flying each row set (inf over the flight limit, 0 when empty).

    ``masks`` picks some row sets (the default: all 2^R, indexed by mask); ``flights`` is
    :func:`_flights` (with battery swaps, its sorties and swaps).
    """
    flight = flights[tours.cls[k]]
    if masks is not None:
        flight = flight[masks]
    c = flight + graph.delay(k + 1)
    if masks is None:
        c[0] = 0.0
        return c
    return np.where(masks == 0, 0.0, c)


def _block_incumbent(graph: Graph, tours: Tours, flights: dict) -> float:
    """A feasible plan's value in the DP's own arithmetic: contiguous blocks, UAVs in launch order.

    The rows (in index order, then reversed) are cut into blocks of adjacent rows; UAV k
    flies the k-th block by its best route. The best cut is a DP over cut points,
    O(M R^2); its value is that of a partition the DP also considers, so it bounds the
    optimum from above exactly, and :func:`cppmodel.routing.partition.partition` prunes with it.
    """
    R = graph.n_rows
    best = INF
    for order in (range(R), range(R - 1, -1, -1)):
        pre = np.concatenate([[0], np.cumsum([1 << r for r in order])]).astype(np.int64)
        blk = pre[None, :] ^ pre[:, None]              # blk[i, j]: rows i..j-1 of the order
        below = np.tril(np.ones((R + 1, R + 1), dtype=bool), -1)
        h = np.full(R + 1, INF)
        h[0] = 0.0
        for k in range(min(graph.uavs, R)):
            C = np.where(below, INF, _cost(graph, tours, flights, k, blk))
            h = np.min(np.maximum(h[:, None], C), axis=0)
        best = min(best, float(h[R]))
    return best


def _useful_uavs(graph: Graph, tours: Tours, flights: dict, z: float) -> list[int]:
    """The UAVs (0-based) that can fly rows in a plan of value at most ``z``.

    A UAV whose cheapest non-empty row set already costs more than ``z`` flies nothing
    in an optimum; of interchangeable UAVs (same delay, same speeds) at most R are ever
    used, and the first R of them are as good as any others.
    """
    R = graph.n_rows
    cheapest: dict[int, float] = {}
    seen: dict[tuple[float, int], int] = {}
    kept = []
    for k in range(graph.uavs):
        c = tours.cls[k]
        if c not in cheapest:
            cheapest[c] = float(flights[c][1:].min()) if R else INF
        key = (graph.delay(k + 1), c)
        if cheapest[c] + graph.delay(k + 1) > z or seen.get(key, 0) >= R:
            continue
        seen[key] = seen.get(key, 0) + 1
        kept.append(k)
    return kept or [0]


def _used_first(graph: Graph, tours: Tours, flights: dict, masks: list[int]) -> list[int]:
    """Give each used UAV's rows to an earlier idle UAV that flies them no later (eq 3 time).

    No UAV's time grows, so the optimum is unchanged; plans then never show a row waiting
    for a late launch while an earlier UAV of the same (or a faster) kind stays idle.
    """
    def cost(k: int, m: int) -> float:
        return float(flights[tours.cls[k]][m]) + graph.delay(k + 1)

    out = list(masks)
    moved = True
    while moved:
        moved = False
        idle = [k for k in range(graph.uavs) if not out[k]]
        for j in (k for k in range(graph.uavs) if out[k]):
            i = next((i for i in idle if i < j and cost(i, out[j]) <= cost(j, out[j])), None)
            if i is not None:
                out[i], out[j], moved = out[j], 0, True
                break
    return out


def _why_infeasible(graph: Graph, tours: Tours, prio: PriorityRows | None) -> str:
    """One sentence on why no plan exists (the flight limit or the target cap)."""
    lim = graph.max_flight_time_min
    why = unflyable_row(graph) if lim is not None else None
    if why:
        return why
    cap = prio.max_per_uav if prio is not None else None
    if cap is not None and (max(prio.counts) > cap or sum(prio.counts) > cap * graph.uavs):
        return (f"{sum(prio.counts)} targets cannot be shared among {graph.uavs} UAVs with at most "
                f"{cap} targets each{' (one row holds %d)' % max(prio.counts) if max(prio.counts) > cap else ''}; "
                "add UAVs or cluster the targets.")
    if lim is not None and not graph.multi_sortie:
        return (f"the rows cannot be split among {graph.uavs} UAVs so that each flies at most "
                f"max_flight_time_min = {lim:g} min; add UAVs or raise the limit.")
    if prio is not None:
        return (f"no feasible plan exists: the targets cannot be shared among {graph.uavs} UAVs within "
                "max_targets_per_uav, or no owner can fly its target rows first within max_flight_time_min.")
    return "no feasible plan exists."


def dp_graph(problem: Problem) -> Graph:
    """The graph the DP solves: the one with the flight limit and battery swaps when there are swaps."""
    return problem.sorties if problem.sorties is not None else problem.graph


def _solve(problem: Problem, params: ExactParams, budget: Budget, seed: int) -> Plan:
    return solve_exact(dp_graph(problem), instance=problem.name, prio=problem.prio, params=params)


EXACT = Method("exact", "exact", "eqs 3-9, proven optimum by dynamic programming (Held-Karp + min-max partition)",
               _solve, ExactParams, "exact")
COVERAGE = Method("coverage", "exact", "the same as exact: coverage without priority, proven (the paper's name)",
                  _solve, ExactParams, "exact")
PRIORITY_EXACT = Method("priority-exact", "exact",
                        "targets first (each UAV flies its target rows first, in priority order), proven optimum",
                        _solve, ExactParams, "exact", targets="need")
