"""``--method fast``: a large-area planner for eqs 3-9 (and targets first), 20 to 10,000 rows.

Four stages, each exploiting that rows lie side by side across the area:

1. *Blocks.* The rows, in their order across the area (and in boustrophedon-cell order
   when lines meet the area in several segments, :mod:`cppmodel.search.order`), are cut
   into launch-ordered blocks by the exact min-max cut of :mod:`cppmodel.search.blocks`:
   each block flown as the best of four serpentines (either end first, either direction
   first), eq 3's delays and the flight limit included, then a descent over the order
   of the UAVs along the area. The serpentine baseline is one of these cuts, so ``fast``
   never does worse. O(P M R) per bisection step.
2. *Descent* (:mod:`cppmodel.search.descent`): first-improvement local search on
   (excess over the flight limit, makespan, sum of times) with 2-opt and direction
   flips inside a route, or-opt, relocation of 1-3 consecutive rows to another route
   (or a spare UAV), tail exchanges (2-opt*) and crossed exchanges between routes; all
   evaluated in O(1) from prefix sums and on-demand arcs, candidates from the 8 nearest
   rows; don't-look bits keep a pass near O(R).
3. *Re-split* (:mod:`cppmodel.search.resplit`): the routes joined and cut again
   optimally, which moves work along chains of UAVs that no two-route move can.
4. *Ruin and recreate* (:mod:`cppmodel.search.lns`): strings of rows around a seed are
   taken out of neighbouring routes (or rows anywhere, ``scatter``), put back where they
   hurt least and repaired by the descent; one step in ``swap_every`` instead gives two
   UAVs of different delay or speed each other's routes, or each other's places along
   the area (then re-split), and with targets one in four hands a target row to another UAV;
   kept by record-to-record travel, the best plan remembered, re-split every
   ``resplit_every`` steps and, on small areas, balanced against every gap
   (:mod:`cppmodel.search.engine`, :mod:`cppmodel.search.balance`).
5. *Pair re-split* (:mod:`cppmodel.search.window`), after the search (and before it
   on big areas, where few steps follow): two routes next to each other along the
   area cut again near their boundary, each side flown as a serpentine or a *folded*
   serpentine (out on some rows, back on the others, so that it starts and ends near
   the launch point whatever its row count), which no block cut can express.
6. *Rival* (:mod:`cppmodel.search.foldcut`, without targets, up to ``exact_work``):
   the exact cut over *all* UAV orders with folded blocks (a programme over how many
   UAVs of each delay are used), polished at the end and kept if it beats the search.

Targets first: target rows are heads (owned rows first, priority order, fixed entry;
at most ``max_per_uav`` targets per UAV), never moved by stages 2-4 except by the
ownership step and the route exchange (heads travel with their routes); owners start
from the UAV that covers each target in a plan without targets (or from the best two of
every assignment, when there are few).

Deterministic for a seed: steps are counted (``iterations``, ``--iterations``; fewer on
big areas, ``row_steps``) and so is the work (``evaluations``: move evaluations, the
same on any machine); the wall clock is only a safety net that the plan reports.
Memory O(R (M + neighbours)); no R x R array is ever built.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from cppmodel.budget import Budget, Clock
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, Problem, param
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.plans.targets import PriorityRows
from cppmodel.routing.codes import TOL, decode
from cppmodel.routing.split import limit_message, wall_note
from cppmodel.search import owners as own
from cppmodel.search.blocks import BlockSplit, best_blocks, boustrophedons
from cppmodel.search.engine import Search
from cppmodel.search.foldcut import fold_cut, kinds, states
from cppmodel.search.order import cell_order


@dataclass(frozen=True)
class FastParams:
    """Settings of ``fast`` (the ``[fast]`` config table); ``--iterations`` overrides ``iterations``."""

    iterations: int = param(1000, "improvement steps at most (--iterations)")
    row_steps: int = param(30_000, "and at most row_steps / rows of them (fewer on big areas), at least 20")
    evaluations: int = param(300_000, "and this much work in them: move evaluations, a quarter per row rebuilt")
    neighbours: int = param(8, "nearest rows each row is tried next to")
    segment: int = param(3, "longest run of rows a relocation moves")
    ruin: int = param(8, "rows taken out per ruin")
    scatter: float = param(0.4, "share of ruins that take rows anywhere instead of around one row")
    slack: float = param(0.005, "record-to-record travel: keep a step within this fraction of the best")
    resplit_every: int = param(50, "steps between re-splits of the best plan")
    swap_every: int = param(10, "one step in this many exchanges two UAVs (routes or places) instead of a ruin")
    swaps: int = param(5, "descent rounds over the UAV order of a cut")
    balance_rows: int = param(150, "up to this many rows, the critical route is balanced against every gap")
    window: int = param(8, "pair re-split: cut points tried either side of two neighbouring routes' boundary (0: off)")
    fold: int = param(10, "pair re-split: folds of a serpentine tried within this many rows of a block's ends")
    exact_work: int = param(20_000_000, "rival start: exact folded cut over all UAV orders, up to this table work "
                                        "(0: off)")
    time_limit_s: float = param(60.0, "wall-clock safety net in seconds (reported when it stops the search)")

    def __post_init__(self) -> None:
        for name in ("iterations", "row_steps", "evaluations", "neighbours", "segment", "ruin", "resplit_every",
                     "swap_every"):
            if getattr(self, name) < 1:
                raise ValueError(name, "must be at least 1")
        for name in ("swaps", "balance_rows", "window", "fold", "exact_work"):
            if getattr(self, name) < 0:
                raise ValueError(name, "must be at least 0")
        for name in ("slack", "scatter"):
            if not 0 <= getattr(self, name) < 1:
                raise ValueError(name, "must lie in [0, 1)")
        if self.time_limit_s <= 0:
            raise ValueError("time_limit_s", "must be positive")


def _orders(graph: Graph) -> list[np.ndarray]:
    """Row orders across the area: by index, and by boustrophedon cells when they differ."""
    cells = cell_order(graph)
    return [np.arange(graph.n_rows)] + ([np.asarray(cells)] if cells is not None else [])


def _ranks(graph: Graph) -> list[list[int]]:
    """Position of every row in each row order of :func:`_orders`."""
    out = []
    for rows in _orders(graph):
        rank = np.empty(graph.n_rows, dtype=np.int64)
        rank[rows] = np.arange(graph.n_rows)
        out.append(rank.tolist())
    return out


def _cut(graph: Graph, rows: np.ndarray, heads, swaps: int) -> tuple[BlockSplit, list[int]]:
    M = graph.uavs
    return best_blocks(graph, rows, boustrophedons(len(rows)), [list(range(M)), list(range(M))[::-1]],
                       heads, swaps)


def start(graph: Graph, prio: PriorityRows | None, swaps: int
          ) -> tuple[BlockSplit, list[int], list[int], np.ndarray] | None:
    """The best block cut over row orders (and owner starts): (cut, UAV order, head lengths, row order).

    None when the targets cannot be shared within ``max_per_uav``. The cut's makespan is
    ``inf`` when no cut keeps the flight limit.
    """
    M = graph.uavs
    best = (BlockSplit(np.inf, ()), list(range(M)), [0] * M, np.arange(graph.n_rows))
    for rows in _orders(graph):
        cut, order = _cut(graph, rows, None, swaps)
        if prio is None:
            if cut.makespan < best[0].makespan:
                best = (cut, order, [0] * M, rows)
            continue
        routes = cut.routes or _cut(dataclasses.replace(graph, max_flight_time_min=None), rows, None, 0)[0].routes
        natural = own.natural_owners(graph, prio, routes)
        if natural is None:
            return None
        targets = set(prio.rows)
        free = np.asarray([r for r in rows.tolist() if r not in targets], dtype=np.int64)
        owners = own.owner_starts(prio, M, natural, limit=max(24, 4000 // max(graph.n_rows, 1)))
        quick = sorted(((_cut(graph, free, own.heads(prio, o, M), 0)[0].makespan, n) for n, o in enumerate(owners)))
        for _, n in quick[:2]:  # the two best owner assignments, cut again with UAV-order swaps
            hd = own.heads(prio, owners[n], M)
            cut, order = _cut(graph, free, hd, swaps)
            if cut.makespan < best[0].makespan or not best[0].routes:
                best = (cut, order, [len(h) for h in hd], rows)
    return best


def rival(graph: Graph, prio: PriorityRows | None, fold: int, work: int, than: float
          ) -> tuple[tuple, list[int], float] | None:
    """The exact cut over all UAV orders with folded blocks (:func:`~cppmodel.search.foldcut.fold_cut`),
    best over the row orders, as (routes, UAV order, makespan); None unless it beats makespan ``than``.

    Only without targets and when the programme's table work (count vectors x kinds x
    (rows + 1)^2) stays within ``work``.
    """
    if prio is not None or not 0 < states(graph) * len(kinds(graph)) * (graph.n_rows + 1) ** 2 <= work:
        return None
    cuts = [fold_cut(graph, rows, fold) for rows in _orders(graph)]
    cut, order = min(cuts, key=lambda c: c[0].makespan)
    return (cut.routes, order, cut.makespan) if cut.makespan < than - TOL else None


def _relaxed_start(graph: Graph, prio: PriorityRows | None
                   ) -> tuple[BlockSplit, list[int], list[int], np.ndarray] | None:
    """A start that ignores the flight limit (the descent then works the excess away)."""
    return start(dataclasses.replace(graph, max_flight_time_min=None), prio, 0)


def solve_fast(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
               params: FastParams = FastParams(), seed: int = 0, clock: Clock | None = None) -> Plan:
    """A min-max coverage plan for large areas (see the module docstring).

    Parameters
    ----------
    graph : Graph
        The turning-point graph (fleet, delays, optional flight limit).
    instance : str
        Instance name recorded in the plan.
    prio : PriorityRows, optional
        Target rows in priority order, flown first by their owners.
    params : FastParams
        Settings; see the class.
    seed : int
        Seed of the only random generator: the same seed gives the same plan (unless the
        wall-clock safety net stops the search, which the plan's message says).
    clock : Clock, optional
        The budget's clock (default: ``params.time_limit_s`` from now).

    Returns
    -------
    Plan
        ``feasible``, ``solver="fast"``, stats on the search; or ``no_solution`` with one
        sentence when the flight limit or the target cap cannot be kept.
    """
    t0 = time.perf_counter()
    clock = clock or Budget(params.time_limit_s).start()
    first = start(graph, prio, params.swaps)
    if first is not None and not np.isfinite(first[0].makespan):
        first = _relaxed_start(graph, prio)
    if first is None:
        msg = (f"fast: {sum(prio.counts)} targets cannot be shared among {graph.uavs} UAVs with at most "
               f"{prio.max_per_uav} targets each; add UAVs or cluster the targets.")
        return no_plan(instance=instance, method="fast", status="no_solution", message=msg,
                       solve_seconds=time.perf_counter() - t0, solver="fast")
    steps = clock.iterations(min(params.iterations, max(20, params.row_steps // max(graph.n_rows, 1))))
    other = rival(graph, prio, params.fold, params.exact_work, first[0].makespan)
    search = Search(graph, prio, first[0].routes, first[2], first[1], params, seed, clock, _ranks(graph),
                    other)
    done = search.run(steps, params.evaluations)
    s = search.s
    stats = {"iterations": done, "accepted": search.lns.accepted, "evaluations": search.d.evaluations,
             "moves": search.d.moves, "resplits": search.resplits, "owner_moves": search.owner_moves,
             "route_swaps": search.swaps, "pair_moves": search.pair_moves,
             "rival_wins": search.rivals, "start_min": float(first[0].makespan), "seed": seed,
             "wall_limit_hit": clock.hit}
    if s.excess > TOL:
        return no_plan(instance=instance, method="fast", status="no_solution", message=limit_message(graph, "fast"),
                       solve_seconds=time.perf_counter() - t0, solver="fast", stats=stats)
    return make_plan(graph, [decode(r) for r in s.routes()], instance=instance, method="fast", status="feasible",
                     solve_seconds=time.perf_counter() - t0, solver="fast", stats=stats,
                     message=wall_note(clock, f"{done} ruin-and-recreate steps"))


def _solve(problem: Problem, params: FastParams, budget: Budget, seed: int) -> Plan:
    return solve_fast(problem.graph, instance=problem.name, prio=problem.prio, params=params, seed=seed,
                      clock=budget.start())


METHOD = Method("fast", "heuristic", "large areas: best block cut, then descent, re-splits and ruin-and-recreate "
                "(seeded, 20 to 10,000 rows)", _solve, FastParams, "fast", targets="use", stochastic=True)
