"""The pipeline in one call: instance -> rows -> graph -> a method -> a checked plan.

``run(inst, method, cfg)`` is what the CLI, ``reproduce`` and ``bench`` call: build the
rows and the graph, look the method up in the registry, solve within one budget, check
the plan independently, attach a proven bound and the target reports. A plan of one of
our methods that fails the checker is a bug and raises :class:`PlanError`; a MILP model
file's plan that fails it (an edited model) becomes ``no_solution`` with the reason.
"""

from __future__ import annotations

import threading
import time

from dataclasses import dataclass, replace

from cppmodel.area.geometry import Sweep, generate_rows
from cppmodel.area.limits import check_dense, check_size
from cppmodel.area.model import Instance, Row
from cppmodel.budget import Budget
from cppmodel.config import Config
from cppmodel.errors import InputError, PlanError
from cppmodel.graph import Graph
from cppmodel.methods import registry
from cppmodel.methods.base import Method, Problem
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.plan import Plan, no_plan, relative_gap
from cppmodel.plans.targets import priority_rows, target_reports, targets_first_ok
from cppmodel.routing.split import unflyable_row

load_config = registry.load_config


@dataclass(frozen=True)
class Run:
    """A solved instance: its rows, graph and checked plan."""

    inst: Instance
    sweep: Sweep
    graph: Graph
    plan: Plan
    rule: str


def graph_of(inst: Instance, rows: tuple[Row, ...] | list[Row]) -> Graph:
    """The turning-point graph of an instance's launch point, rows, fleet and wind (:meth:`Instance.graph`)."""
    return inst.graph(rows)


def target_rule(inst: Instance, cfg: Config) -> str:
    """The config's target rule, else the instance's."""
    return cfg.target_rule or inst.target_rule


def run(inst: Instance, method: str, cfg: Config | None = None, *, seed: int = 0,
        model: str | None = None, sweep: Sweep | None = None, budget: Budget | None = None,
        time_limit_s: float | None = None, iterations: int | None = None, progress=None) -> Run:
    """Solve ``inst`` with ``method`` and return the checked plan with its context.

    ``model``, ``time_limit_s`` and ``iterations`` override the config; ``budget``, when
    given, replaces the one made from them. ``progress`` receives lines of progress.
    """
    cfg = cfg or Config()
    m = registry.get(method)
    sweep_s = 0.0
    if sweep is None:
        check_size(inst, cfg.limits.max_rows)
        note = None
        if progress is not None and _decomposes(inst):  # said only if it lasts
            note = threading.Timer(2.0, progress, (f"choosing the sweep ({inst.sweep}): the area is concave, so its "
                                                   "cell decompositions are tried (a minute on a detailed "
                                                   "coastline; --time-limit starts after it)",))
            note.daemon = True
            note.start()
        t0 = time.perf_counter()
        try:
            sweep = generate_rows(inst)
        finally:
            if note is not None:
                note.cancel()
        sweep_s = time.perf_counter() - t0
    if m.dense:
        check_dense(len(sweep.rows), inst.fleet.uavs, method, cfg.limits.max_dense_mb)
    graph = graph_of(inst, sweep.rows)
    rule = target_rule(inst, cfg)
    prio = priority_rows(inst, sweep.rows, rule, cfg.max_targets_per_uav)
    if m.needs_targets and prio is None:
        raise InputError(f"{inst.path}: method {method} needs [[targets]] in the instance; use method exact.")
    params = registry.params_for(m, cfg, model=model)
    budget = budget or registry.budget_for(m, params, cfg, time_limit_s, iterations)
    sorties = graph.multi_sortie
    solve_graph = replace(graph, max_flight_time_min=None) if sorties else graph
    problem = Problem(inst.name, solve_graph, prio if m.targets != "ignore" else None, cfg.solver, progress,
                      lambda name: registry.params_for(registry.get(name), cfg), graph if sorties else None)
    why = unflyable_row(graph)
    if why:  # the same answer from every method, before any work
        plan = no_plan(instance=inst.name, method=method, status="infeasible", message=why)
        return Run(inst, sweep, graph, plan, rule)
    plan = m.solve(problem, params, budget, seed).with_(method=method)
    if plan.has_routes and (plan.bound_min is None or m.kind == "milp"):
        plan = with_proven_bound(plan, problem, cfg)
    if sorties and plan.has_routes and not plan.stats.get("planned_sorties"):
        one_battery = plan
        plan = in_sorties(plan, graph, problem.prio)
        if m.name in SORTIE_FLEET_METHODS and plan.has_routes:
            plan = _sortie_fleet(plan, one_battery, problem, graph, cfg, budget, seed)
    plan = _checked(plan, m, graph, problem.prio)
    if sweep_s:
        plan = plan.with_(stats={**plan.stats, "sweep_seconds": round(sweep_s, 3)})
    if plan.has_routes and inst.targets:
        plan = plan.with_(targets=target_reports(inst, sweep.rows, graph, plan, rule, sweep.footprint_m))
    return Run(inst, sweep, graph, plan, rule)


def _decomposes(inst: Instance) -> bool:
    """Whether choosing the rows will try cell decompositions (the slow part of the sweep)."""
    from cppmodel.area.geometry import area_polygon
    from cppmodel.area.sweeps import is_convex

    return inst.rows is None and inst.sweep in ("auto", "cells") and not is_convex(area_polygon(inst))


def _checked(plan: Plan, m: Method, graph: Graph, prio) -> Plan:
    """The plan if it passes the checker (and targets first where the method promises it)."""
    problems = plan_problems(plan, graph)
    if problems and m.kind == "milp":  # an edited model may allow what eqs 3-9 forbid: say so
        return no_plan(instance=plan.instance, method=plan.method, status="no_solution", bound_min=plan.bound_min,
                       solve_seconds=plan.solve_seconds, solver=plan.solver, stats=plan.stats,
                       message="the model's solution breaks eqs 3-9 (" + "; ".join(problems)
                               + "); check the model's constraints")
    if problems:
        raise PlanError(f"plan from method '{plan.method}' failed the checker: " + "; ".join(problems))
    if plan.has_routes and prio is not None:
        bad = targets_first_ok(plan, prio)
        if bad and m.kind == "milp":  # a model without eqs 10-11's rule (e.g. --model coverage): say so
            return no_plan(instance=plan.instance, method=plan.method, status="no_solution",
                           bound_min=None, solve_seconds=plan.solve_seconds, solver=plan.solver,
                           stats=plan.stats, message="the model's solution breaks targets-first ("
                           + "; ".join(bad) + "); use a model that keeps it, e.g. --model priority_rows")
        if bad:
            raise PlanError(f"plan from method '{plan.method}' breaks targets-first: " + "; ".join(bad))
    return plan


def with_proven_bound(plan: Plan, problem: Problem, cfg: Config) -> Plan:
    """A heuristic plan's bound and gap: the exact DP's optimum where it fits, else :mod:`cppmodel.bounds`.

    Heuristics prove nothing; where the DP fits (``[exact]`` limits; milliseconds at
    paper size) its optimum is a proven lower bound, so the plan reports how far it is
    from the best possible. Larger problems get the best of the cheap bounds of
    :func:`cppmodel.bounds.lower_bound` (farthest row out and back, workload, reach
    across the rows), O(R log R). ``stats["bound_from"]`` names the source. The status
    stays ``feasible``.

    A MILP plan keeps its solver's bound where that is better (``bound_from`` is then
    ``solver``); otherwise the solver's own is kept as ``stats["solver_bound_min"]`` (the
    formulation's strength, which ``benchmarks/bench_models.py`` reports), so the plans
    of every solver follow one rule, whether the solver reports a bound or not.
    """
    from cppmodel.bounds import lower_bound
    from cppmodel.methods.exact import dp_graph, solve_exact, too_big

    if plan.makespan_min is None or plan.makespan_min <= 0:
        return plan
    ex = registry.params_for(registry.get("exact"), cfg)
    found = None
    dp = dp_graph(problem)
    if dp.n_rows <= ex.max_rows and not too_big(dp, ex, problem.prio):
        best = solve_exact(dp, prio=problem.prio, params=ex)
        if best.has_routes:
            found = best.makespan_min, best.method + (" with sorties" if best.stats.get("planned_sorties") else "")
    bound, name = found or lower_bound(problem.graph, problem.prio)
    if plan.bound_min is not None:  # a solver's bound
        if plan.bound_min >= bound:
            return plan.with_(stats={**plan.stats, "bound_from": "solver"})
        plan = plan.with_(stats={**plan.stats, "solver_bound_min": plan.bound_min})
    if plan.makespan_min < bound <= plan.makespan_min * (1 + 1e-9):
        bound = plan.makespan_min  # equal up to rounding: the plan is optimal
    return plan.with_(bound_min=bound, gap=relative_gap(plan.makespan_min, bound),
                      stats={**plan.stats, "bound_from": name})


RESPLIT_MAX_ROWS = 3000  # the sortie-aware re-split is O(L^2 / M) per bisection step
SORTIE_FLEET_METHODS = ("fast", "auto")  # the search that plans each sortie (cppmodel.routing.sorties)
SORTIE_FLEET_HORIZON = 1.15  # sorties that would take off after this times the plan's makespan are left out
SORTIE_FLEET_SWAPS = 1  # rounds of the UAV-order descent in fast's start (a fleet of sorties is a big fleet)


def _sortie_fleet(plan: Plan, one_battery: Plan, problem: Problem, graph: Graph, cfg: Config, budget: Budget,
                  seed: int) -> Plan:
    """``plan`` (a one-battery plan cut into sorties), or ``fast``'s plan for a fleet in which every
    sortie is a UAV of its own (:func:`~cppmodel.routing.sorties.sortie_fleet`) where that is shorter;
    up to ``RESPLIT_MAX_ROWS`` rows (3,000 rows and 20 UAVs: about 30 s against 5 s).

    The method planned as if one battery flew everything; the fleet of sorties makes
    ``fast`` weigh the flights out and home and the swaps of each sortie. Its plan, each
    UAV flying its sorties' rows in turn, is cut into sorties again by :func:`in_sorties`.
    With targets each owner of ``plan`` flies its target rows first, as it did there
    (``max_per_uav`` kept): in a sortie of their own, after which its fleet sorties launch
    (:func:`in_sorties` may then join them). ``stats.sortie_fleet_min``: the other
    candidate's makespan.
    """
    from cppmodel.plans.plan import make_plan
    from cppmodel.routing.sorties import join_sorties, sortie_fleet

    if all(len(u.sorties) <= 1 for u in plan.uavs) or graph.n_rows > RESPLIT_MAX_ROWS:
        return plan
    heads = _target_heads(plan.sequences(), problem.prio)
    first = [graph.flight(k, hd) if hd else 0.0 for k, hd in enumerate(heads)]
    if max(first) > graph.max_flight_time_min + 1e-9:
        return plan  # an owner's targets alone need more than one battery: its first sortie flies more
    ready = [graph.delay(k + 1) + (t + graph.battery_swap_min if t else 0.0) for k, t in enumerate(first)]
    fleet, owners = sortie_fleet(graph, plan.makespan_min * SORTIE_FLEET_HORIZON, ready)
    fast = registry.get("fast")
    params = replace(registry.params_for(fast, cfg), swaps=SORTIE_FLEET_SWAPS)
    found = fast.solve(replace(problem, graph=fleet, prio=None), params, budget, seed)
    if not found.has_routes:
        return plan.with_(stats={**plan.stats, "sortie_fleet_min": None})
    rest = join_sorties(owners, found.sequences(), graph.uavs)
    targets = {r for hd in heads for r, _ in hd}
    joined = make_plan(problem.graph, [hd + [x for x in seq if x[0] not in targets] for hd, seq in zip(heads, rest)],
                       instance=plan.instance, method=plan.method, status=one_battery.status,
                       bound_min=one_battery.bound_min, solve_seconds=one_battery.solve_seconds + found.solve_seconds,
                       solver=one_battery.solver, message=one_battery.message, stats=one_battery.stats)
    other = in_sorties(joined, graph, problem.prio)
    if not other.has_routes or other.makespan_min >= plan.makespan_min - 1e-9:
        return plan.with_(stats={**plan.stats, "sortie_fleet_min": other.makespan_min})
    return other.with_(stats={**other.stats, "sortie_fleet_min": other.makespan_min,
                              "sortie_fleet_from_min": plan.makespan_min},
                       message=f"{other.message}; each sortie planned as a UAV of its own "
                               f"({plan.makespan_min:.2f} min when one battery was planned)")


def _target_heads(seqs: list, prio) -> list:
    """Each UAV's target rows, which its sequence flies first (none without targets)."""
    targets = set(prio.rows) if prio is not None else set()
    return [seq[:next((i for i, (r, _) in enumerate(seq) if r not in targets), len(seq))] for seq in seqs]


def _resplit_in_sorties(graph: Graph, sorties: list, prio=None) -> list | None:
    """The UAVs' rows end to end cut again with their sorties and swaps counted
    (:func:`cppmodel.routing.sorties.split_in_sorties`), each block cut into sorties; None
    if no split fits. With targets each UAV keeps its target rows, first (its heads); the
    other rows move."""
    from cppmodel.routing.sorties import cut_sorties, split_in_sorties

    seqs = [[x for s in cut for x in s] for cut in sorties]
    heads = _target_heads(seqs, prio)
    found = split_in_sorties(graph, [x for seq, hd in zip(seqs, heads) for x in seq[len(hd):]], heads)
    if found is None:
        return None
    cuts = [cut_sorties(graph, k, block) for k, block in enumerate(found[1])]
    return None if any(c is None for c in cuts) else cuts


def in_sorties(plan: Plan, graph: Graph, prio=None) -> Plan:
    """A plan made without the flight limit, each UAV's rows cut into sorties that keep it.

    The method planned as if one battery flew everything; landing between rows costs
    ``battery_swap_min`` per landing. A row its UAV alone cannot fly within the battery
    (a slow UAV, mixed airspeeds) first goes to one that can
    (:func:`cppmodel.routing.sorties.hand_over`, ``stats.handed_over_rows``). The plan's bound
    (the relaxed problem's) stays valid, and where sorties were needed it is raised to the
    cheap bounds that charge every sortie its legs out and home and the swaps
    (:func:`cppmodel.routing.sorties.sortie_flights`); such a plan is no longer proven
    optimal (``feasible``, gap from the better bound). The UAVs' shares are then cut again
    with the swaps counted, where that is shorter, each owner keeping its target rows first
    (``stats.sortie_resplit_from_min``: the makespan before).
    """
    from cppmodel.plans.plan import make_plan
    from cppmodel.routing.sorties import cut_sorties, hand_over

    handed = hand_over(graph, plan.sequences(), prio)
    if handed is None:
        return no_plan(instance=plan.instance, method=plan.method, status="no_solution",
                       solve_seconds=plan.solve_seconds, solver=plan.solver, stats=plan.stats,
                       message="a target row that its owner cannot fly within max_flight_time_min = "
                               f"{graph.max_flight_time_min:g} has no other UAV that can and has room for its "
                               "targets (max_targets_per_uav)")
    seqs, moved = handed
    stats, status = dict(plan.stats), plan.status
    if moved:
        stats["handed_over_rows"], status = moved, "feasible"
    sorties = [cut_sorties(graph, k, seq) for k, seq in enumerate(seqs)]
    if any(cut is None for cut in sorties):
        raise PlanError("a row handed over cannot be flown by its new UAV")  # hand_over checked each one
    n = [len(s) for s in sorties]
    if max(n, default=1) <= 1:
        return make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method,
                         status=status, bound_min=plan.bound_min, solve_seconds=plan.solve_seconds,
                         solver=plan.solver, message=plan.message, stats=stats)
    from cppmodel.bounds import lower_bound

    bound = plan.bound_min
    again = _resplit_in_sorties(graph, sorties, prio) if graph.n_rows <= RESPLIT_MAX_ROWS else None
    if again is not None:
        before = make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method).makespan_min
        after = make_plan(graph, [], sorties=again, instance=plan.instance, method=plan.method).makespan_min
        if after < before - 1e-9:
            sorties, stats["sortie_resplit_from_min"] = again, before
            n = [len(s) for s in sorties]
    counted, name = lower_bound(graph, prio)
    if bound is None or counted > bound:
        bound, stats["bound_from"] = counted, f"{name} with sorties"
    handed_note = f"rows {', '.join(map(str, moved))} handed to UAVs fast enough to fly them alone, " if moved else ""
    note = (f"flown in sorties ({', '.join(f'UAV {k + 1}: {c}' for k, c in enumerate(n) if c > 1)}), {handed_note}"
            f"{graph.battery_swap_min:g} min on the ground per battery swap; the bound "
            + ("counts the sorties and swaps each UAV's flight needs" if stats.get("bound_from", "").endswith("sorties")
               else "is the one-battery problem's"))
    out = make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method, status="feasible",
                    bound_min=bound, solve_seconds=plan.solve_seconds, solver=plan.solver,
                    message="; ".join(x for x in (plan.message, note) if x), stats=stats)
    if out.makespan_min is not None and out.makespan_min < bound <= out.makespan_min * (1 + 1e-9):
        bound = out.makespan_min  # equal up to rounding
    return out.with_(bound_min=bound, gap=relative_gap(out.makespan_min, bound))
