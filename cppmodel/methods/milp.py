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

``warm_start`` (true, false or "auto", the default) and ``symmetry`` (the same) are
switches of ``[milp]`` and ``[milp-priority]``: by default a row model above
:data:`AUTO_WARM_ROWS` rows starts from ``fast``'s plan, and its ``sym_batch`` (valid only
while the UAVs of one launch batch are interchangeable) is kept in the shipped models and
deactivated in a model file of your own; the plan's message and stats say what was done.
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
from cppmodel.modeling.arcmodel import NotWholeRows, routes_from_x, warm_start  # noqa: F401 - re-exported
from cppmodel.modeling.solvers import check_solver, solve
from cppmodel.plans.plan import Plan, make_plan, no_plan


SWITCH = (True, False, "auto")
AUTO_WARM_ROWS = 10  # warm_start = "auto": a row model above this many rows starts from fast's plan


@dataclass(frozen=True)
class MilpParams:
    """The ``[milp]`` table (``--model`` overrides ``model``)."""

    model: str = param("coverage", "the model: a name in models/ (coverage, coverage_rows) or a .py file")
    warm_start: bool | str = param("auto", "true: start the solver from the exact plan (serpentine's beyond the "
                                   "DP's size); auto: from fast's plan for a row model above 10 rows; false: never",
                                   SWITCH)
    cutoff: bool = param(True, "with warm_start, a row model's T_upper becomes the start's makespan")
    symmetry: bool | str = param("auto", "a row model's sym_batch: auto keeps it in the shipped models and "
                                 "deactivates it in a model file of your own; true keeps it, false deactivates it",
                                 SWITCH)


@dataclass(frozen=True)
class MilpPriorityParams:
    """The ``[milp-priority]`` table: the targets-first row model by default."""

    model: str = param("priority_rows", "the model: a name in models/ (priority_rows) or a .py file")
    warm_start: bool | str = param("auto", "true: start the solver from the priority-exact plan where the DP fits; "
                                   "auto: from fast's plan above 10 rows; false: never", SWITCH)
    cutoff: bool = param(True, "with warm_start, T_upper becomes the start's makespan")
    symmetry: bool | str = param("auto", "sym_batch: auto keeps it in the shipped model and deactivates it in a "
                                 "model file of your own; true keeps it, false deactivates it", SWITCH)


SHIPPED_MODELS = ("coverage", "coverage_rows", "priority", "priority_rows")  # models/: the paper's, and ours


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
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - a user's file: report, don't crash (or exit 0)
            raise InputError(f"{name_or_path}: the model file does not load ({type(exc).__name__}: {exc}).") from None
    else:
        try:
            mod = importlib.import_module(f"cppmodel.models.{name_or_path}")
        except ModuleNotFoundError:
            raise InputError(f"model {name_or_path!r} is neither a file ending in .py nor a model in models/ "
                             f"({', '.join(SHIPPED_MODELS)}).") from None
    if not hasattr(mod, "model"):
        raise InputError(f"{name_or_path}: the model file defines no module-level 'model'.")
    return mod.model


def family(am) -> str:
    """Which data a model file takes: ``rows`` (``models/coverage_rows.py`` and edits of it),
    ``priority_rows`` (``models/priority_rows.py``, targets first) or ``arcs`` (eqs 3-9 as printed)."""
    if hasattr(am, "ROWS") and hasattr(am, "z"):
        return "priority_rows" if hasattr(am, "q") else "rows"
    return "arcs"


def model_data(am, graph: Graph, prio=None, *, instance: str = "", model: str = "", path: str = "") -> dict:
    """The data dict of a model file's family for ``graph`` (and the target rows)."""
    from cppmodel.modeling import rowmodel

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
    except rowmodel.AsymmetricTimes:
        way_out = ("solve --method priority-exact (no targets-first model file takes a wind)" if fam == "priority_rows"
                   else "--model coverage (eqs 3-9 as printed, which take any times), or solve --method exact")
        where = f"{path}: key 'wind'" if path and graph.has_wind else (path or instance or "this instance")
        raise InputError(f"{where}: the row model{f' {model!r}' if model else ''} needs flight times that are the "
                         f"same both ways, and a wind (or per-arc speeds) makes this instance's depend on the "
                         f"direction; use {way_out}.") from None
    except ValueError as exc:
        raise InputError(str(exc)) from None


def shipped(model: str) -> bool:
    """Whether ``model`` is one of the models shipped in ``models/`` (by name, or that very file)."""
    p = Path(model)
    if p.suffix != ".py":
        return True
    import cppmodel.models

    home = Path(cppmodel.models.__file__).resolve().parent
    return p.stem in SHIPPED_MODELS and p.resolve() == (home / p.name).resolve()  # not an edit saved beside them


def symmetry_note(inst, model: str, symmetry, section: str = "milp") -> str:
    """Deactivate a row model's ``sym_batch`` where it may not hold; the sentence saying so ("" if kept).

    ``sym_batch`` is valid only while the UAVs of one launch batch are interchangeable,
    which an edit can break (a row forbidden to one of them): ``symmetry = "auto"`` keeps
    it in the shipped models only; ``true`` keeps it, ``false`` deactivates it.
    """
    block = getattr(inst, "sym_batch", None)
    if block is None or not block.active or symmetry is True or (symmetry == "auto" and shipped(model)):
        return ""
    block.deactivate()
    why = f"[{section}] symmetry = false" if symmetry is False else f"{model} is a model file of your own"
    return (f"sym_batch deactivated: {why}, and sym_batch holds only while the UAVs of one launch batch are "
            f"interchangeable (set [{section}] symmetry = true if your edit keeps them so)")


BUILD_RATE = 1e5  # X variables Pyomo creates per second, about 3x what was measured here (2.9 M in 95 s)


def _instance(am, data: dict, model: str):
    import pyomo.environ as pyo

    if not isinstance(am, pyo.AbstractModel):
        raise InputError(f"model '{model}': its 'model' is a {type(am).__name__}, not a pyomo AbstractModel; "
                         "cppmodel gives the model its data (start from models/coverage.py).")
    try:
        inst = am.create_instance(data)
    except Exception as exc:  # noqa: BLE001 - an edited model that does not fit the data
        cause = exc
        while cause is not None:  # Pyomo wraps a Ctrl-C while it builds: that is no bad model
            if isinstance(cause, KeyboardInterrupt):  # Ctrl-C, or the CLI's SIGTERM
                raise cause from None
            cause = cause.__cause__ or cause.__context__
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        raise InputError(f"model '{model}' does not accept cppmodel's data ({type(exc).__name__}: {first}).") from None
    if not shipped(model):  # the shipped models are linear with one objective
        _check_linear(inst, model)
    return inst


def _check_linear(inst, model: str) -> None:
    """A model file cppmodel can hand to a MILP solver: one active objective, every expression linear."""
    import pyomo.environ as pyo

    objectives = list(inst.component_data_objects(pyo.Objective, active=True))
    if len(objectives) != 1:
        raise InputError(f"model '{model}' has {len(objectives)} active objectives; it needs one (eq 3's "
                         "makespan: model.makespan = Objective(expr=model.T)).")
    for c in [*objectives, *inst.component_data_objects(pyo.Constraint, active=True)]:
        degree = c.expr.polynomial_degree() if hasattr(c, "expr") else None
        if degree is None or degree > 1:
            raise InputError(f"model '{model}': {c.name} is not linear (degree {degree}); a MILP solver takes "
                             "linear objectives and constraints only.")


def _set_start(inst, graph: Graph, fam: str, solver: SolverConfig, start, cutoff: bool):
    """Apply the warm start: (solver with the time left, whether a start was set, its source, notes,
    the start's sequences or None)."""
    from cppmodel.modeling import rowmodel

    source = "given"
    if callable(start):
        t0 = time.perf_counter()
        start, source = start(fam, solver.time_limit_s)
        solver = replace(solver, time_limit_s=max(0.1, solver.time_limit_s - (time.perf_counter() - t0)))
    if start is None:
        return solver, False, "none", [], None
    if fam == "arcs":
        warm_start(inst, graph, start)
        return solver, True, source, [f"warm start from {source}'s plan"], start
    ok = rowmodel.warm_start(inst, graph, start, cutoff=cutoff)
    note = f"warm start from {source}'s plan" + ("" if ok else ", which breaks the model's constraints: not used")
    return solver, ok, source, [note], start if ok else None


def solve_milp(graph: Graph, solver: SolverConfig, *, instance: str = "", model: str = "coverage",
               start=None, prio=None, cutoff: bool = True, method: str = "milp", symmetry="auto",
               say=None, path: str = "") -> Plan:
    """Solve a model file; the plan carries the solver's bound and gap.

    ``start`` is a plan's sequences to start from, or ``start(family, seconds)`` that
    returns ``(sequences or None, source)`` once the data are accepted (its time is taken
    from the solver's). ``symmetry``: see :func:`symmetry_note`. What was done to the
    model is in ``stats``, the plan's message and ``say`` (progress lines).
    """
    from cppmodel.modeling import rowmodel

    check_solver(solver)
    am = load_model(model)
    fam = family(am)
    if fam == "arcs":
        if not hasattr(am, "X"):
            raise InputError(f"model {model!r} has no route variables: {method} takes X[i, j, k] (eqs 3-9, "
                             "models/coverage.py) or the row models' x and z (coverage_rows, priority_rows); "
                             "models/priority.py is eqs 10-11 over regions, without routes.")
        xs = graph.n_nodes ** 2 * graph.uavs  # eqs 3-9 as printed: N^2 M binaries, ~1e5 a second at best
        if xs / BUILD_RATE > solver.time_limit_s:
            return no_plan(instance=instance, method=method, status="no_solution", solver=solver.name,
                           stats={"model": model, "x_variables": xs},
                           message=f"the model has {xs:,} variables X[i, j, k]; building them alone takes more than "
                                   f"{xs / BUILD_RATE:.2g} s, beyond the {solver.time_limit_s:g} s time limit, so "
                                   "nothing was built (raise --time-limit, or use --model coverage_rows or method "
                                   "auto on this size)")
    t0 = time.perf_counter()
    inst = _instance(am, model_data(am, graph, prio, instance=instance, model=model, path=path), model)
    build = time.perf_counter() - t0
    if build >= solver.time_limit_s:  # the limit is the whole call's: building counts
        return no_plan(instance=instance, method=method, status="no_solution", solver=solver.name,
                       solve_seconds=build, stats={"build_seconds": build, "model": model},
                       message=f"building the model took {build:.1f} s, all of the {solver.time_limit_s:g} s "
                               "time limit; nothing was solved (raise --time-limit, or use a row model or "
                               "method auto on this size)")
    solver = replace(solver, time_limit_s=solver.time_limit_s - build)
    sym = symmetry_note(inst, model, symmetry, method)
    solver, started, source, notes, seqs0 = _set_start(inst, graph, fam, solver, start, cutoff)
    notes = [sym] * bool(sym) + notes
    for note in notes:
        (say or (lambda line: None))(f"{method}: {note}")
    res = solve(inst, solver, warm_start=started)
    if started and not res.warm_started:  # glpk takes no start through Pyomo
        notes = [n for n in notes if not n.startswith("warm start from")] + [
            f"solver '{solver.name}' takes no warm start: {source}'s plan was not handed to it"]
    stats = {"build_seconds": build, "nodes": res.nodes, "solver_message": res.message, "model": model,
             "warm_start": source, "warm_start_used": started and res.warm_started}
    if hasattr(inst, "sym_batch"):
        stats["sym_batch"] = "deactivated" if sym else "active"
    status, bound = res.status, res.bound
    own = not shipped(model)
    if own:  # the solver's bound is the edit's, not eqs 3-9's
        stats["solver_bound_min"], bound = bound, None
    if own and status in ("optimal", "feasible"):  # and so is its status
        stats["own_model_status"], status = status, "feasible"
        notes.append("a model file of your own: the solver's status and bound are its model's (stats), and the "
                     "plan is timed and bounded for eqs 3-9")
    common = dict(instance=instance, method=method, bound_min=bound, solve_seconds=res.seconds,
                  solver=solver.name, stats=stats)
    message = "; ".join([res.message] + notes)
    if own and status == "infeasible":  # the edit's infeasibility, not the instance's: no plan found
        stats["own_model_status"] = status  # (common holds this stats dict)
        return no_plan(status="no_solution", message="; ".join(
            ["your model file is infeasible on this instance (stats.own_model_status); a model of your own says "
             f"nothing of eqs 3-9: --method {'priority-exact' if prio is not None else 'exact'} or a shipped model "
             "tells whether the instance has a plan"] + notes),
            **common)
    if res.status == "no_solution" and not res.failed and seqs0 is not None:  # stopped, and the model holds it
        return make_plan(graph, seqs0, status="feasible", message=f"{res.message}: the solver found no incumbent, "
                         f"so the plan is the warm start's ({source})" + "".join(f"; {n}" for n in notes), **common)
    if res.status in ("infeasible", "no_solution"):
        if res.status == "infeasible" and graph.max_flight_time_min is not None:
            message = "; ".join([f"the model is infeasible: no split of the rows keeps every UAV within "
                                 f"max_flight_time_min = {graph.max_flight_time_min:g} min"] + notes)
        if bound is not None:  # a plan with routes gets bound_from from the pipeline's proven bound
            stats["bound_from"] = "solver"
        return no_plan(status=res.status, message=message, **common)
    try:
        seqs = rowmodel.routes(inst, graph) if fam != "arcs" else routes_from_x(inst, graph)
    except ValueError as exc:  # NotWholeRows, or the row models' own sentence
        return no_plan(status="no_solution", message=f"the model's solution is not a set of whole-row routes "
                       f"from the launch point: {exc} (the model keeps rows whole; check your edits)", **common)
    return make_plan(graph, seqs, status=status, message=message, **common)


def _start(problem: Problem) -> tuple[list | None, str]:
    """A warm start: the exact plan where the DP fits, else the serpentine split."""
    from cppmodel.methods.exact import ExactParams, solve_exact, too_big
    from cppmodel.methods.serpentine import solve_serpentine

    ex = problem.params_of("exact") if problem.params_of is not None else ExactParams()
    if too_big(problem.graph, ex, problem.prio) is None:
        warm = solve_exact(problem.graph, prio=problem.prio, params=ex)
    else:
        warm = solve_serpentine(problem.graph)
    return (warm.sequences() if warm.has_routes else None), warm.method


def _fast_start(problem: Problem, seed: int, seconds: float) -> tuple[list | None, str]:
    """``fast``'s plan (its ``[fast]`` settings), within a quarter of the solver's time."""
    from cppmodel.methods.fast import FastParams, solve_fast

    fp = problem.params_of("fast") if problem.params_of is not None else FastParams()
    clock = Budget(min(fp.time_limit_s, max(0.1, seconds / 4))).start()
    warm = solve_fast(problem.graph, instance=problem.name, prio=problem.prio, params=fp, seed=seed, clock=clock)
    return (warm.sequences() if warm.has_routes else None), "fast"


def _start_of(problem: Problem, params: MilpParams, seed: int):
    """What ``warm_start`` asks for: a start made once the model is known, or None."""
    if params.warm_start is True:
        return lambda fam, seconds: _start(problem)
    if params.warm_start == "auto" and problem.graph.n_rows > AUTO_WARM_ROWS:
        return lambda fam, seconds: _fast_start(problem, seed, seconds) if fam != "arcs" else (None, "none")
    return None


def _solve(problem: Problem, params: MilpParams, budget: Budget, seed: int) -> Plan:
    solver = replace(problem.solver, time_limit_s=budget.wall_s or problem.solver.time_limit_s)
    name = "milp-priority" if problem.prio is not None else "milp"
    return solve_milp(problem.graph, solver, instance=problem.name, model=params.model,
                      start=_start_of(problem, params, seed), prio=problem.prio, cutoff=params.cutoff,
                      method=name, symmetry=params.symmetry, say=problem.say, path=problem.path)


METHOD = Method("milp", "milp", "a Pyomo model file (models/coverage.py as printed, models/coverage_rows.py, "
                "or your edit) with the configured solver", _solve, MilpParams, "milp", uses_solver=True, dense=True)
PRIORITY = Method("milp-priority", "milp", "a targets-first Pyomo model file (models/priority_rows.py, or your "
                  "edit) with the configured solver", _solve, MilpPriorityParams, "milp-priority", targets="need",
                  uses_solver=True, dense=True)
