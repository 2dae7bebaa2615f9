"""``--method milp``: a Pyomo model file with the configured solver (``milp-priority``: targets first).

Three families of model file: ``models/coverage.py`` (eqs 3-9 exactly as printed, arcs
``X[i, j, k]``), ``models/coverage_rows.py`` (the same problem at row level, which HiGHS
can prove at paper size) and ``models/priority_rows.py`` (targets first), and any edit
of one of them: :func:`family` tells them apart by their components, and the data, the
warm start and the routes follow.

This is the path a researcher's edited constraints take: the abstract model is loaded
from its file (the installed ``cppmodel.models.coverage``, or any file given with
``--model``), instantiated with the graph's data dict, solved, and its X read back into
routes, which the independent checker then verifies like every other plan.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from pathlib import Path

from dataclasses import dataclass, replace

from cppmodel.budget import Budget
from cppmodel.config import SolverConfig
from cppmodel.errors import InputError
from cppmodel.graph import Graph
from cppmodel.methods.base import Method, Problem, param
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.solvers import check_solver, solve


@dataclass(frozen=True)
class MilpParams:
    """The ``[milp]`` table (``--model`` overrides ``model``)."""

    model: str = param("coverage", "the model: a name in models/ (coverage, coverage_rows) or a .py file")
    warm_start: bool = param(False, "start the solver from the exact plan (serpentine's beyond the DP's size)")
    cutoff: bool = param(True, "with warm_start, a row model's T_upper becomes the start's makespan")


@dataclass(frozen=True)
class MilpPriorityParams:
    """The ``[milp-priority]`` table: the targets-first row model by default."""

    model: str = param("priority_rows", "the model: a name in models/ (priority_rows) or a .py file")
    warm_start: bool = param(False, "start the solver from the priority-exact plan where the DP fits")
    cutoff: bool = param(True, "with warm_start, T_upper becomes the start's makespan")


def load_model(name_or_path: str = "coverage"):
    """The module-level ``model`` of a model file: a name in ``models/`` or a path."""
    p = Path(name_or_path)
    if p.suffix == ".py":
        if not p.is_file():
            raise InputError(f"{name_or_path}: no such model file.")
        spec = importlib.util.spec_from_file_location(f"cppmodel_user_model_{p.stem}", p)
        mod = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(mod)
        except Exception as exc:  # noqa: BLE001 - a user's file: report, don't crash
            raise InputError(f"{name_or_path}: the model file does not load ({type(exc).__name__}: {exc}).") from None
    else:
        try:
            mod = importlib.import_module(f"cppmodel.models.{name_or_path}")
        except ModuleNotFoundError:
            raise InputError(f"model {name_or_path!r} is neither a file ending in .py nor a model in models/ "
                             f"(coverage, priority).") from None
    if not hasattr(mod, "model"):
        raise InputError(f"{name_or_path}: the model file defines no module-level 'model'.")
    return mod.model


class NotWholeRows(ValueError):
    """The model's X does not describe routes of whole rows from node 1 (an edited model)."""


def routes_from_x(inst, graph: Graph) -> list[list[tuple[int, bool]]]:
    """Follow X[i, j, k] from node 1 for every UAV; row-end pairs become oriented rows."""
    import pyomo.environ as pyo

    n, seqs = graph.n_nodes, []
    for k in range(1, graph.uavs + 1):
        succ = {}
        for i in range(1, n + 1):
            for j in range(1, n + 1):
                if i != j and (pyo.value(inst.X[i, j, k], exception=False) or 0) > 0.5:
                    succ.setdefault(i, []).append(j)
        path, node = [], 1
        while succ.get(node):
            node = succ[node].pop(0)
            if node == 1:
                break
            path.append(node)
            if len(path) > n:
                break
        seq = []
        for a, b in zip(path[0::2], path[1::2]):
            # paper nodes: row r has ends 2r+2 (start) and 2r+3 (end)
            if a == b or (a - 2) // 2 != (b - 2) // 2:
                raise NotWholeRows(f"UAV {k} flies node {a} -> node {b}, which is no row")
            seq.append(((a - 2) // 2, a > b))
        if len(path) % 2:
            raise NotWholeRows(f"UAV {k}'s route ends half-way along a row (node {path[-1]})")
        seqs.append(seq)
    return seqs


def warm_start(inst, graph: Graph, seqs) -> None:
    """Set X, u, m, T_k and T to the values of a known plan (a MIP start)."""
    for v in inst.X.values():
        v.set_value(0)
    order, times = 1, []
    for k, seq in enumerate(seqs, start=1):
        node = 1
        for r, rev in seq:
            a, b = (2 * r + 3, 2 * r + 2) if rev else (2 * r + 2, 2 * r + 3)
            inst.X[node, a, k].set_value(1)
            inst.X[a, b, k].set_value(1)
            inst.u[a].set_value(order)
            inst.u[b].set_value(order + 1)
            order += 2
            node = b
        if seq:
            inst.X[node, 1, k].set_value(1)
        times.append(graph.flight(k - 1, seq) + (graph.delay(k) if seq else 0.0))
        inst.T_k[k].set_value(times[-1])
    inst.m.set_value(sum(1 for s in seqs if s))
    inst.T.set_value(max(times, default=0.0))


def family(am) -> str:
    """Which data a model file takes: ``rows`` (``models/coverage_rows.py`` and edits of it),
    ``priority_rows`` (``models/priority_rows.py``, targets first) or ``arcs`` (eqs 3-9 as printed)."""
    if hasattr(am, "ROWS") and hasattr(am, "z"):
        return "priority_rows" if hasattr(am, "q") else "rows"
    return "arcs"


def model_data(am, graph: Graph, prio=None) -> dict:
    """The data dict of a model file's family for ``graph`` (and the target rows)."""
    from cppmodel.methods import rowmodel

    fam = family(am)
    if fam == "arcs":
        return graph.to_pyomo_data()
    try:
        if fam == "rows":
            return rowmodel.pyomo_data(graph)
        if prio is None:
            raise InputError("this model flies targets first (models/priority_rows.py): use method milp-priority "
                             "on an instance with [[targets]].")
        return rowmodel.priority_data(graph, prio)
    except InputError:
        raise
    except ValueError as exc:  # e.g. the row models need times that are the same both ways
        raise InputError(str(exc)) from None


def solve_milp(graph: Graph, solver: SolverConfig, *, instance: str = "", model: str = "coverage",
               start: list | None = None, prio=None, cutoff: bool = True, method: str = "milp") -> Plan:
    """Solve a model file; the plan carries the solver's bound and gap."""
    from cppmodel.methods import rowmodel

    check_solver(solver)
    am = load_model(model)
    rows = family(am) != "arcs"
    t0 = time.perf_counter()
    data = model_data(am, graph, prio)
    try:
        inst = am.create_instance(data)
    except Exception as exc:  # noqa: BLE001 - an edited model that does not fit the data
        raise InputError(f"model '{model}' does not accept cppmodel's data ({type(exc).__name__}: {exc}).") from None
    build = time.perf_counter() - t0
    if start is not None:
        (rowmodel.warm_start(inst, graph, start, cutoff=cutoff) if rows else warm_start(inst, graph, start))
    res = solve(inst, solver, warm_start=start is not None)
    stats = {"build_seconds": build, "nodes": res.nodes, "solver_message": res.message, "model": model}
    common = dict(instance=instance, method=method, bound_min=res.bound, solve_seconds=res.seconds,
                  solver=solver.name, stats=stats)
    if res.status in ("infeasible", "no_solution"):
        msg = res.message
        if res.status == "infeasible" and graph.max_flight_time_min is not None:
            msg = (f"the model is infeasible: no split of the rows keeps every UAV within "
                   f"max_flight_time_min = {graph.max_flight_time_min:g} min")
        return no_plan(status=res.status, message=msg, **common)
    try:
        seqs = rowmodel.routes(inst, graph) if rows else routes_from_x(inst, graph)
    except ValueError as exc:  # NotWholeRows, or the row models' own sentence
        return no_plan(status="no_solution", message=f"the model's solution is not a set of whole-row routes "
                       f"from the launch point: {exc} (the model keeps rows whole; check your edits)", **common)
    return make_plan(graph, seqs, status=res.status, message=res.message, **common)


def _start(problem: Problem) -> list | None:
    """A warm start: the exact plan where the DP fits, else the serpentine split."""
    from cppmodel.methods.exact import ExactParams, solve_exact, too_big
    from cppmodel.methods.serpentine import solve_serpentine

    ex = problem.params_of("exact") if problem.params_of is not None else ExactParams()
    if too_big(problem.graph, ex, problem.prio) is None:
        warm = solve_exact(problem.graph, prio=problem.prio, params=ex)
    else:
        warm = solve_serpentine(problem.graph)
    return warm.sequences() if warm.has_routes else None


def _solve(problem: Problem, params: MilpParams, budget: Budget, seed: int) -> Plan:
    solver = replace(problem.solver, time_limit_s=budget.wall_s or problem.solver.time_limit_s)
    start = _start(problem) if params.warm_start else None
    name = "milp-priority" if problem.prio is not None else "milp"
    return solve_milp(problem.graph, solver, instance=problem.name, model=params.model, start=start,
                      prio=problem.prio, cutoff=params.cutoff, method=name)


METHOD = Method("milp", "milp", "a Pyomo model file (models/coverage.py as printed, models/coverage_rows.py, "
                "or your edit) with the configured solver", _solve, MilpParams, "milp", uses_solver=True, dense=True)
PRIORITY = Method("milp-priority", "milp", "a targets-first Pyomo model file (models/priority_rows.py, or your "
                  "edit) with the configured solver", _solve, MilpPriorityParams, "milp-priority", targets="need",
                  uses_solver=True, dense=True)
