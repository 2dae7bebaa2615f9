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
from cppmodel.bounds import lower_bound
from cppmodel.bounds.flysets import stopped_by_time
from cppmodel.budget import Budget
from cppmodel.config import Config
from cppmodel.errors import InputError, PlanError
from cppmodel.graph import Graph
from cppmodel.methods import registry
from cppmodel.methods.base import Method, Problem
from cppmodel.modeling.solvers import PROVEN_GAP
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.plan import Plan, no_plan, relative_gap
from cppmodel.plans.targets import priority_rows, target_reports, targets_first_ok, unowned, unshareable
from cppmodel.routing.split import unflyable_row
from cppmodel.sortieplan import in_sorties, sortie_fleet
from cppmodel.sortiesets import set_partition

load_config = registry.load_config
SWEEP_SHARE = 0.5  # of --time-limit, at most, for choosing the rows (the search among cell decompositions)
METHOD_SHARE = 0.1  # of --time-limit, at least, for the method, however long the row choice took
SORTIE_FLEET_METHODS = ("fast", "auto")  # also plan each sortie as a UAV (cppmodel.sortieplan.sortie_fleet)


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
    sweep_s, limit_s = 0.0, time_limit_s
    if sweep is None:
        check_size(inst, cfg.limits.max_rows)
        share = None if time_limit_s is None else time_limit_s * SWEEP_SHARE
        sweep, sweep_s = choose_rows(inst, progress, "" if share is None else
                                     f"; --time-limit gives it {share:g} s", wall_s=share)
        if time_limit_s is not None:  # the method has what the row choice left
            time_limit_s = max(time_limit_s - sweep_s, time_limit_s * METHOD_SHARE)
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
                      lambda name: registry.params_for(registry.get(name), cfg), graph if sorties else None,
                      inst.path)
    why = unflyable_row(graph) or (unshareable(problem.prio, graph.uavs) or unowned(problem.prio, graph)
                                   if m.targets != "ignore" else None)
    if why:  # the same answer from every method, before any work
        plan = no_plan(instance=inst.name, method=method, status="infeasible", message=why)
        return Run(inst, sweep, graph, plan, rule)
    started = time.perf_counter()
    plan = m.solve(problem, params, budget, seed).with_(method=method)
    if plan.has_routes and (plan.bound_min is None or m.kind == "milp"):
        plan = with_proven_bound(plan, problem, cfg)
    if sorties and plan.has_routes and not plan.stats.get("planned_sorties"):
        deadline = None  # the user's limit, not a method's safety net; at least a tenth of it after the method
        if limit_s is not None:
            deadline = max(started + (budget.wall_s or 0.0), time.perf_counter() + METHOD_SHARE * limit_s)
        counted = lower_bound(graph, problem.prio, cfg.limits.flyable_sets, deadline)  # once, for both cuts
        cut_at = time.perf_counter()
        one_battery, plan = plan, in_sorties(plan, graph, problem.prio, counted)
        if m.name in SORTIE_FLEET_METHODS and plan.has_routes:
            plan = _sortie_stages(plan, one_battery, problem, graph, cfg, budget, started, seed, counted, limit_s,
                                  time.perf_counter() - cut_at)
        if stopped_by_time(graph):
            said = (f"the time limit of {limit_s:g} s stopped the listing of the row sets one battery flies, which the "
                    + ("flyable-set bound and the set partition need" if m.name in SORTIE_FLEET_METHODS
                       else "flyable-set bound needs"))
            plan = plan.with_(message=f"{plan.message}; {said}" if plan.message else said,
                              stats={**plan.stats, "flyable_sets_stopped": True})
    plan = _checked(plan, m, graph, problem.prio)
    plan = _idle_turns(plan, graph)
    if sweep_s:
        plan = plan.with_(stats={**plan.stats, "sweep_seconds": round(sweep_s, 3)})
    if sweep.cut_short:
        said = (f"the time limit of {limit_s:g} s stopped the search for the sweep after {sweep_s:.2g} s (the best "
                "of the sweeps tried); the method had the rest")
        plan = plan.with_(message=f"{plan.message}; {said}" if plan.message else said)
    if plan.has_routes and inst.targets:
        plan = plan.with_(targets=target_reports(inst, sweep.rows, graph, plan, rule, sweep.footprint_m))
    return Run(inst, sweep, graph, plan, rule)


def _sortie_stages(plan: Plan, one_battery: Plan, problem: Problem, graph: Graph, cfg: Config, budget: Budget,
                   started: float, seed: int, counted, limit_s: float | None = None, cut_s: float = 0.0) -> Plan:
    """``fast``'s and ``auto``'s plan in sorties improved by the fleet of sorties and the set partition,
    within what is left of the run's one time limit (``started``: when the method began); a stage
    the limit leaves no time for is skipped, and the plan says so.

    The fleet of sorties' plans are cut into sorties after its search, as the method's plan was
    (in ``cut_s`` seconds; on 1,000 rows a quarter of a second): its search has what is left
    less that much per candidate (two with targets), so the cuts too end within the limit.
    """
    fleet = budget.left(started, cut_s * (2 if problem.prio is not None else 1))
    skipped = []
    if fleet is not None:
        plan = sortie_fleet(plan, one_battery, problem, graph, cfg, fleet, seed, counted)
    else:
        skipped.append("to plan each sortie as a UAV of its own")
    rest = budget.left(started)
    if rest is not None:  # the set partition cuts nothing after it: what is left is its own
        plan = set_partition(plan, graph, problem.prio, wall_s=rest.wall_s, max_sets=cfg.limits.flyable_sets)
    else:
        skipped.append("to choose among the row sets one battery flies")
    if not skipped:
        return plan
    limit = budget.wall_s if limit_s is None else limit_s  # as the user gave it (the rows' choice had a share)
    return plan.with_(message=f"{plan.message}; the time limit of {limit:g} s left no time {' or '.join(skipped)}")


def choose_rows(inst: Instance, progress=None, aside: str = "", wall_s: float | None = None
                ) -> tuple[Sweep, float]:
    """The instance's rows (:func:`generate_rows`) and the seconds it took to choose them.

    Where the area is concave and the sweep tries cell decompositions, ``progress`` is
    told so if the choice lasts over 2 s (``aside`` is added to that line). ``wall_s``
    limits their search (the best sweep found then, ``cut_short``).
    """
    note = None
    if progress is not None and _decomposes(inst):  # said only if it lasts
        note = threading.Timer(2.0, progress, (f"choosing the sweep ({inst.sweep}): the area is concave, so its cell "
                                               "decompositions are tried (up to half a minute on a detailed "
                                               f"coastline{aside})",))
        note.daemon = True
        note.start()
    t0 = time.perf_counter()
    try:
        sweep = generate_rows(inst, None if wall_s is None else t0 + wall_s)
    finally:
        if note is not None:
            note.cancel()
    return sweep, time.perf_counter() - t0


def _decomposes(inst: Instance) -> bool:
    """Whether choosing the rows will try cell decompositions (the slow part of the sweep)."""
    from cppmodel.area.geometry import area_polygon
    from cppmodel.area.sweeps import is_convex

    return inst.rows is None and inst.sweep in ("auto", "cells") and not is_convex(area_polygon(inst))


def _idle_turns(plan: Plan, graph: Graph) -> Plan:
    """The plan, its message saying so where an unused UAV of a mixed fleet holds a launch turn.

    Eq 3 numbers the UAVs in the order the fleet lists them, and a UAV's delay is its turn
    whether or not the ones before it fly (the paper's UAVs are alike, so the used ones come
    first). With mixed speeds a method may leave an early, slow UAV unused; listed after
    the UAVs that fly, it would hold no turn before theirs, and the same routes would end by
    the makespan given here (each used UAV launched at its rank among the used ones).
    """
    if not plan.has_routes or len(set(graph.airspeed.tolist())) < 2 or graph.delays is not None:
        return plan
    used = [u for u in plan.uavs if u.used]
    idle = [u.uav for u in plan.uavs if not u.used and any(v.uav > u.uav for v in used)]
    if not idle:
        return plan
    sooner = max(u.time_min - u.launch_delay_min + graph.delay(i) for i, u in enumerate(used, start=1))
    if sooner >= plan.makespan_min - 1e-9:
        return plan
    said = (f"UAV{'s' * (len(idle) > 1)} {', '.join(map(str, idle))} fl{'ies' if len(idle) == 1 else 'y'} nothing "
            f"but hold{'s' * (len(idle) == 1)} {'its' if len(idle) == 1 else 'their'} launch turn (eq 3 numbers the "
            f"UAVs as fleet.speed_m_per_s lists them): listed after the UAVs that fly, the same routes would end by "
            f"{sooner:.4f} min")
    return plan.with_(message=f"{plan.message}; {said}" if plan.message else said,
                      stats={**plan.stats, "makespan_with_idle_listed_last_min": round(sooner, 6)})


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

    A MILP plan keeps its solver's bound where that proves more (``bound_from`` is then
    ``solver``); otherwise, equal ones too, the solver's own is kept as
    ``stats["solver_bound_min"]`` (the formulation's strength, which
    ``benchmarks/bench_models.py`` reports), so the plans of every solver follow one rule,
    whether the solver reports a bound or not, and a proven optimum is ``exact``'s for all.
    """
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
    bound, name = found or lower_bound(problem.graph, problem.prio, cfg.limits.flyable_sets)
    if plan.bound_min is not None:  # a solver's bound: it stands where it proves more (beyond rounding)
        if plan.bound_min > bound * (1 + 1e-9):
            return plan.with_(stats={**plan.stats, "bound_from": "solver"})
        plan = plan.with_(stats={**plan.stats, "solver_bound_min": plan.bound_min})
    if plan.makespan_min < bound <= plan.makespan_min * (1 + 1e-9):
        bound = plan.makespan_min  # equal up to rounding: the plan is optimal
    gap = relative_gap(plan.makespan_min, bound)
    status = plan.status  # a model file of the user's own solved to its optimum is optimal if the bound says so
    if plan.stats.get("own_model_status") == "optimal" and gap is not None and gap <= PROVEN_GAP:
        status = "optimal"
    return plan.with_(bound_min=bound, gap=gap, status=status, stats={**plan.stats, "bound_from": name})
