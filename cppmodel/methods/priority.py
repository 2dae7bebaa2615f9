"""``--method priority``: the paper's multi-location domain decomposition with eqs 10-11.

Every block of adjacent rows is a candidate region. For each region and UAV this module
computes the parts of eqs 10-11 (``models/priority.py`` explains them); the Pyomo model
then picks the regions, gives them to UAVs and picks the join way, min-max with eq 3's
delays, solved by the configured MILP solver (HiGHS by default).

Two ways to the same optimum:
- up to ``[decomposition] solver_max_rows`` (30) rows, the Pyomo model itself, over the
  UAVs and (region, UAV) pairs that can beat an incumbent (a launch-order cut): the rest
  cannot be in a better solution, and a fleet of 1,000 becomes the few UAVs that launch
  early enough. A time limit that stops the solver is said (status ``feasible``,
  ``stats["limit_hit"]``, the message); the exact DP below then supplies the
  decomposition if the solver's is worse or missing;
- beyond, :mod:`cppmodel.routing.decompose`: every region priced at once
  (:mod:`cppmodel.routing.sweeps`) and the regions and owners chosen by an exact DP over
  cut points (:mod:`cppmodel.routing.blockdp`): about a second at 1,000 rows and 10 targets.
The tests check that both give the model's optimum where both run. Either way, regions
go to the earliest UAVs that fly them no later, never to a late launch while an earlier
UAV idles.

Our reading of the paper's vague points (README, "Reading the paper"):
- a region is a block of adjacent rows; it may hold at most ``max_targets_per_uav``
  targets (the paper: "no more than three");
- G_q is the rows of the region before the last search row (across the area), G_v+1 the
  rows after it; target rows already flown belong to neither;
- each of G_q, G_v+1 is swept boustrophedon, outward from the row next to the last search
  row (n_A) to the boundary row (n_B); each row is entered at the side where the UAV is
  (the parity rule); the two join orders are the min(., .) of eqs 10-11;
- a region with no target is covered by its optimal route (eqs 3-9 on that region).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from cppmodel.budget import Budget
from cppmodel.config import SolverConfig
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.decompose import (class_tables, decompose, fleet_groups, incumbent, no_idle_before,
                                        region_time)
from cppmodel.graph import Graph
from cppmodel.modeling.solvers import solve
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.plans.targets import PriorityRows, unshareable
from cppmodel.routing.heldkarp import HeldKarp
from cppmodel.routing.regions import region_parts
from cppmodel.routing.sweeps import LazyTimes
from cppmodel.routing.tours import speed_classes

Seq = list[tuple[int, bool]]


@dataclass(frozen=True)
class DecompositionParams:
    """The ``[decomposition]`` table."""

    max_rows: int = param(14, "up to this many rows a region without targets is flown by its optimal "
                              "route (Held-Karp), beyond by the better boustrophedon")
    solver_max_rows: int = param(30, "up to this many rows the Pyomo model models/priority.py picks the regions "
                                     "(configured solver); beyond, the exact DP over cut points (same optimum)")

    def __post_init__(self) -> None:
        if not 0 <= self.max_rows <= 18:  # Held-Karp holds 2^R R times per region: 18 rows is ~5 M
            raise ValueError("max_rows", "must lie in 0-18 (Held-Karp's table grows as 2^R R)")
        if self.solver_max_rows < 0:
            raise ValueError("solver_max_rows", "must be at least 0")


def decomposition_data(graph: Graph, prio: PriorityRows | None, max_rows: int = 14,
                       uavs: list[int] | None = None, z: float | None = None) -> tuple[dict, dict]:
    """Pyomo's data dict for ``models/priority.py``, and the routes behind each entry.

    Returns ``(data, parts)``: ``data`` in the plain-dict form ``{None: {...}}``;
    ``parts[b, k]["ways"][w][3]`` is the sequence of region b flown by UAV k joined by way w.
    ``uavs`` (0-based) restricts the fleet (default: every UAV, the paper's model as it
    stands); with an incumbent makespan ``z`` only the (region, UAV) pairs that could
    beat it are candidates (set ``BK``), which removes variables but no better solution.
    """
    R = graph.n_rows
    uavs = list(range(graph.uavs)) if uavs is None else list(uavs)
    blocks = all_blocks(R)
    by_class: dict[int, list] = {}
    parts = {}
    cls = speed_classes(graph)
    for k in uavs:
        c = cls[k]
        if c not in by_class:
            hk = HeldKarp(np.asarray(graph.times[c]), R) if R <= max_rows else None
            by_class[c] = [region_parts(graph, c, blk, prio, hk) for blk in blocks]
        for bi, p in enumerate(by_class[c]):
            if p is not None:
                parts[bi, k + 1] = p
    K = [k + 1 for k in uavs]
    B = sorted({bi for bi, _ in parts})
    data = {"K": {None: K}, "B": {None: B}, "R": {None: list(range(R))},
            "d": {k: graph.delay(k) for k in K}, "covers": {}, "T_chain": {}, "T_Gq": {}, "T_Gv1": {},
            "T_link": {}}
    for bi in B:
        for r in blocks[bi]:
            data["covers"][bi, r] = 1
        for k in K:
            p = parts.get((bi, k))
            data["T_chain"][bi, k] = p["chain"] if p else _PRICED_OUT
            for w in (1, 2):
                tq, tv, link, _ = p["ways"][w] if p else (0.0, 0.0, 0.0, None)
                data["T_Gq"][bi, k, w], data["T_Gv1"][bi, k, w], data["T_link"][bi, k, w] = tq, tv, link
    if z is not None and np.isfinite(z):
        data["BK"] = {None: [(bi, k) for (bi, k), p in sorted(parts.items())
                             if region_time(p) + graph.delay(k) <= z * (1 + 1e-9)]}
    if graph.max_flight_time_min is not None:
        data["T_flight"] = {None: graph.max_flight_time_min}
    return {None: data}, parts


_PRICED_OUT = 1e6  # the time of a region a UAV may not own (a UAV-specific limit)
NOTE = ("domain decomposition (eqs 10-11): a heuristic for the targets-first optimum; "
        "see priority-exact for the proven one")


def solve_priority(graph: Graph, prio: PriorityRows | None, solver: SolverConfig, *,
                   instance: str = "", max_rows: int = 14, solver_max_rows: int = 30) -> Plan:
    """The decomposition plan: regions, owners and join ways of models/priority.py's optimum.

    Up to ``solver_max_rows`` rows the model itself is solved (configured solver); beyond,
    :func:`cppmodel.routing.decompose.decompose` finds the same optimum by DP.
    """
    t0 = time.perf_counter()
    if graph.n_rows > solver_max_rows:
        dec = decompose(graph, prio, max_rows)
        stats = {"decomposition": "dp", "model_objective": dec.value, "restricted": dec.restricted,
                 "limit_hit": False}
        note = NOTE + ("; too many distinct UAVs for the DP: only the earliest were considered"
                       if dec.restricted else "")
        return _plan(graph, prio, dec.blocks, max_rows, t0, instance, "dp", note, stats)
    return _by_model(graph, prio, solver, instance, max_rows, t0)


def _by_model(graph: Graph, prio: PriorityRows | None, solver: SolverConfig, instance: str,
              max_rows: int, t0: float) -> Plan:
    """Solve models/priority.py over the UAVs and pairs that can beat a launch-order incumbent."""
    import pyomo.environ as pyo

    from cppmodel.methods.milp import load_model

    cls = speed_classes(graph)
    tables = class_tables(graph, prio, max_rows, set(cls))
    z = incumbent(graph, tables)
    if not np.isfinite(z) and not np.isfinite(decompose(graph, prio, max_rows, tables).value):
        return _plan(graph, prio, (), max_rows, t0, instance, solver.name, NOTE, {"decomposition": "dp"})
    groups, _ = fleet_groups(graph, tables, z, max_states=2 ** 62)
    uavs = sorted(k for g in groups for k in g.uavs) or [0]
    pdata, parts = decomposition_data(graph, prio, max_rows, uavs, z)
    m = load_model("priority").create_instance(pdata)
    build = time.perf_counter() - t0
    res = solve(m, solver)
    limit = res.status in ("feasible", "no_solution") and "limit" in res.message.lower()
    stats = {"decomposition": "milp", "regions": len(pdata[None]["B"][None]), "build_seconds": build,
             "nodes": res.nodes, "uavs_in_model": len(uavs), "model_objective": res.objective,
             "model_status": res.status, "limit_hit": limit}
    if res.objective is not None and res.objective < _PRICED_OUT / 2:
        every = all_blocks(graph.n_rows)
        blocks = [(every[bi].start, every[bi].stop, k - 1) for (bi, k, w), var in m.w.items()
                  if (pyo.value(var) or 0) > 0.5]
        value = max((float(tables[cls[k]][p, e - p - 1]) + graph.delay(k + 1)
                     for p, e, k in blocks), default=0.0)
    else:
        blocks, value = None, np.inf
    note = NOTE
    if limit:
        note = (f"the solver's time limit ({solver.time_limit_s:g} s) stopped the decomposition model before it "
                f"proved its optimum" + (f" (gap {res.gap:.1%})" if res.gap is not None else ""))
        dec = decompose(graph, prio, max_rows, tables)
        if np.isfinite(dec.value) and (blocks is None or dec.value < value - 1e-9 * max(1.0, value)):
            note += ("; the DP over cut points solved the same model" + (" (the solver had no solution)"
                     if blocks is None else f" better ({dec.value:.4f} against {value:.4f} min)") + ", used here")
            blocks, stats["dp_objective"] = list(dec.blocks), dec.value
    if blocks is None and res.status != "infeasible" and not limit:
        return no_plan(instance=instance, method="priority", status="no_solution", message=res.message,
                       solve_seconds=time.perf_counter() - t0, solver=solver.name, stats=stats)
    blocks = no_idle_before(graph, tables, blocks) if blocks else blocks
    return _plan(graph, prio, blocks or (), max_rows, t0, instance, solver.name, note, stats)


def all_blocks(n_rows: int) -> list[range]:
    """Every block of adjacent rows, in the order of the model's set B (its index)."""
    return [range(a, b) for a in range(n_rows) for b in range(a + 1, n_rows + 1)]


def _why_no_regions(graph: Graph, prio: PriorityRows | None) -> tuple[str, str]:
    """The status and sentence when no decomposition exists: ``infeasible`` where no owners can share
    the targets at all (:func:`~cppmodel.plans.targets.unshareable`, which the pipeline asks first),
    else ``no_solution``: these regions of consecutive rows found none, and another method may."""
    why = unshareable(prio, graph.uavs)
    if why:
        return "infeasible", why
    if prio is not None and prio.max_per_uav is not None:
        limit = " and keeps the flight-time limit" if graph.max_flight_time_min else ""
        return "no_solution", (f"priority: no decomposition into {graph.uavs} regions of consecutive rows gives each "
                               f"UAV at most {prio.max_per_uav} targets{limit}; the targets can be shared otherwise: "
                               "--method fast plans without regions.")
    if graph.max_flight_time_min is not None:
        return "no_solution", (f"priority: no decomposition keeps every UAV within max_flight_time_min = "
                               f"{graph.max_flight_time_min:g}; --method fast plans without regions.")
    return "no_solution", "no decomposition exists"


def _plan(graph: Graph, prio: PriorityRows | None, blocks, max_rows: int, t0: float, instance: str,
          solver: str, note: str, stats: dict) -> Plan:
    """The plan of regions ``(first row, stop row, UAV 0-based)``, each by its cheaper way; or why none."""
    if not blocks:
        status, why = _why_no_regions(graph, prio)
        return no_plan(instance=instance, method="priority", status=status, message=why,
                       solve_seconds=time.perf_counter() - t0, solver=solver, stats=stats)
    small = graph.n_rows <= max_rows
    hks: dict[int, HeldKarp | None] = {}
    seqs: list[Seq] = [[] for _ in range(graph.uavs)]
    cls = speed_classes(graph)
    for p, e, k in blocks:
        c = cls[k]
        if c not in hks:
            hks[c] = HeldKarp(np.asarray(graph.times[c]), graph.n_rows) if small else None
        parts = region_parts(graph, k, range(p, e), prio, hks[c], None if small else LazyTimes(graph, k))
        way = min(parts["ways"].values(), key=lambda w: ((parts["chain"] + w[0]) + w[1]) + w[2])
        seqs[k] = list(way[3])
    return make_plan(graph, seqs, instance=instance, method="priority", status="feasible", bound_min=None,
                     solve_seconds=time.perf_counter() - t0, solver=solver, message=note, stats=stats)


def _solve(problem: Problem, params: DecompositionParams, budget: Budget, seed: int) -> Plan:
    solver = replace(problem.solver, time_limit_s=budget.wall_s or problem.solver.time_limit_s)
    return solve_priority(problem.graph, problem.prio, solver, instance=problem.name, max_rows=params.max_rows,
                          solver_max_rows=params.solver_max_rows)


METHOD = Method("priority", "heuristic", "the paper's method: multi-location domain decomposition with eqs 10-11 "
                "(models/priority.py, configured solver; an exact DP over cut points for large areas)",
                _solve, DecompositionParams, "decomposition", targets="need", uses_solver=True)
