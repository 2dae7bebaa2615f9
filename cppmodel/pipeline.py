"""The pipeline in one call: instance -> rows -> graph -> a method -> a checked plan.

``run(inst, method, cfg)`` is what the CLI and ``reproduce`` call. Every plan passes the
independent checker (and, for the targets-first methods, the targets-first check)
before it is returned; a plan that does not is a bug and raises :class:`PlanError`.
"""

from __future__ import annotations

from dataclasses import dataclass

from cppmodel.checker import plan_problems
from cppmodel.config import Config
from cppmodel.errors import InputError, PlanError
from cppmodel.geometry import Sweep, generate_rows
from cppmodel.graph import Graph, build_graph
from cppmodel.instance import Instance
from cppmodel.plan import Plan, no_plan, relative_gap
from cppmodel.targets import priority_rows, target_reports, targets_first_ok

METHODS = ("exact", "milp", "priority", "priority-exact", "coverage", "uniform", "aco", "gd",
           "aco-priority", "gd-priority")
PRIORITY_METHODS = ("priority", "priority-exact", "aco-priority", "gd-priority")


@dataclass(frozen=True)
class Run:
    """A solved instance: its rows, graph and checked plan."""

    inst: Instance
    sweep: Sweep
    graph: Graph
    plan: Plan
    rule: str


def target_rule(inst: Instance, cfg: Config) -> str:
    """The config's target rule, else the instance's."""
    return cfg.target_rule or inst.target_rule


def run(inst: Instance, method: str, cfg: Config | None = None, *, seed: int = 0,
        model: str = "coverage", sweep: Sweep | None = None) -> Run:
    """Solve ``inst`` with ``method`` and return the checked plan with its context."""
    cfg = cfg or Config()
    if method not in METHODS:
        raise InputError(f"--method must be one of {', '.join(METHODS)}, got {method!r}.")
    sweep = sweep or generate_rows(inst)
    graph = build_graph(inst, sweep.rows)
    rule = target_rule(inst, cfg)
    prio = priority_rows(inst, sweep.rows, rule, cfg.max_targets_per_uav)
    if method in PRIORITY_METHODS and prio is None:
        raise InputError(f"{inst.path}: --method {method} needs [[targets]] in the instance; use --method exact.")
    name = inst.name
    if method in ("exact", "coverage"):
        from cppmodel.exact import solve_exact

        plan = solve_exact(graph, instance=name, max_rows=cfg.exact_max_rows, method=method)
    elif method == "priority-exact":
        from cppmodel.exact import solve_exact

        plan = solve_exact(graph, instance=name, prio=prio, max_rows=cfg.exact_max_rows)
    elif method == "milp":
        from cppmodel.milp import solve_milp

        start = None
        if cfg.milp_warm_start:
            from cppmodel.exact import solve_exact

            warm = solve_exact(graph, max_rows=cfg.exact_max_rows)
            start = warm.sequences() if warm.has_routes else None
        plan = solve_milp(graph, cfg, instance=name, model=model, start=start)
    elif method == "priority":
        from cppmodel.decomposition import solve_priority

        plan = solve_priority(graph, prio, cfg, instance=name)
    elif method == "uniform":
        from cppmodel.uniform import solve_uniform

        plan = solve_uniform(graph, instance=name)
    else:
        plan = _heuristic(graph, method, cfg, seed, name, prio)
    if plan.has_routes and plan.bound_min is None:
        plan = _with_proven_bound(plan, graph, prio if method in PRIORITY_METHODS else None, cfg)
    problems = plan_problems(plan, graph)
    if problems and method == "milp":  # an edited model may allow what eqs 3-9 forbid: say so
        plan = no_plan(instance=name, method="milp", status="no_solution", bound_min=plan.bound_min,
                       solve_seconds=plan.solve_seconds, solver=plan.solver, stats=plan.stats,
                       message="the model's solution breaks eqs 3-9 (" + "; ".join(problems)
                               + "); check the model's constraints")
    elif problems:
        raise PlanError(f"plan from method '{method}' failed the checker: " + "; ".join(problems))
    if plan.has_routes:
        if method in PRIORITY_METHODS:
            bad = targets_first_ok(plan, prio)
            if bad:
                raise PlanError(f"plan from method '{method}' breaks targets-first: " + "; ".join(bad))
        if inst.targets:
            plan = plan.with_(targets=target_reports(inst, sweep.rows, graph, plan, rule, sweep.footprint_m))
    return Run(inst, sweep, graph, plan, rule)


def _with_proven_bound(plan: Plan, graph: Graph, prio, cfg: Config) -> Plan:
    """A heuristic plan's bound and gap, from the exact DP's optimum of the same problem.

    Heuristics prove nothing; where the DP can run (at most ``exact.max_rows`` rows, a
    few milliseconds at paper size) its optimum is a proven lower bound, so every plan
    reports how far it is from the best possible. The status stays ``feasible``.
    """
    if graph.n_rows > cfg.exact_max_rows:
        return plan
    from cppmodel.exact import solve_exact

    best = solve_exact(graph, prio=prio, max_rows=cfg.exact_max_rows)
    if not best.has_routes or plan.makespan_min is None or plan.makespan_min <= 0:
        return plan
    return plan.with_(bound_min=best.makespan_min, gap=relative_gap(plan.makespan_min, best.makespan_min),
                      stats={**plan.stats, "bound_from": best.method})


def _heuristic(graph, method, cfg, seed, name, prio) -> Plan:
    use_prio = prio if method.endswith("-priority") else None
    if method.startswith("aco"):
        from cppmodel.aco import AcoParams, solve_aco

        plan = solve_aco(graph, instance=name, prio=use_prio, params=AcoParams.from_dict(cfg.aco), seed=seed)
    else:
        from cppmodel.gd import GdParams, solve_gd

        plan = solve_gd(graph, instance=name, prio=use_prio, params=GdParams.from_dict(cfg.gd), seed=seed)
    return plan.with_(method=method)
