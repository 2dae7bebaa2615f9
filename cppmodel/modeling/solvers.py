"""Solving a Pyomo model with the configured solver; one status for every solver.

HiGHS (``name = "highs"``, the default) runs in-process through highspy via Pyomo's
APPSI interface, used directly: it honours time limit, gap, threads, warm starts and free
HiGHS options (``SolverFactory('appsi_highs').solve`` rewrites its config from keyword
arguments and ignores a time limit set on it, so it is not used for the default).
Any other name goes to Pyomo's ``SolverFactory`` (cbc, glpk, gurobi, cplex, scip,
appsi_highs, ...). Availability is checked before any model is built.

Every outcome maps onto one status: ``optimal`` (a relative gap of at most 1e-6); ``feasible`` (a limit stopped the
solver with an incumbent); ``infeasible``; ``no_solution`` (a limit, or an error, with no
incumbent). Incumbent, bound and gap are always reported where the solver gives them.
"""

from __future__ import annotations

import contextlib
import logging
import math
import subprocess
import sys
import time
from dataclasses import dataclass, replace

from cppmodel.config import SolverConfig
from cppmodel.errors import InputError, SolverUnavailable

# time-limit option names of common solvers on Pyomo's legacy interface
_TIME_LIMIT_OPTION = {"cbc": "sec", "_cbc_shell": "sec", "appsi_cbc": "sec", "glpk": "tmlim", "gurobi": "TimeLimit", "gurobi_direct": "TimeLimit",
                      "cplex": "timelimit", "cplex_direct": "timelimit", "scip": "limits/time",
                      "appsi_highs": "time_limit", "xpress": "maxtime", "mosek": "dparam.optimizer_max_time"}
_STOPPED_AT_THE_LIMIT = ("cbc", "_cbc_shell")  # cbc's root LP does not look at -sec; Pyomo stops the program
# (glpk's shell would pass the limit again, as a whole number of seconds it must be, and glpsol keeps tmlim)
_GAP_OPTION = {"cbc": "ratioGap", "glpk": "mipgap", "gurobi": "MIPGap", "gurobi_direct": "MIPGap",
               "cplex": "mipgap", "cplex_direct": "mipgap", "scip": "limits/gap", "appsi_highs": "mip_rel_gap"}


@dataclass(frozen=True)
class SolveResult:
    """What a solver said, in one vocabulary."""

    status: str                 # optimal | feasible | infeasible | no_solution
    objective: float | None     # incumbent
    bound: float | None         # best bound
    gap: float | None
    seconds: float
    nodes: int | None = None
    message: str = ""
    warm_started: bool = False  # the start was handed to the solver
    failed: bool = False  # the solver did not run (an error, not a limit)


def check_solver(cfg: SolverConfig, flag: str = "solver.name") -> None:
    """Raise :class:`SolverUnavailable` (exit 2) if ``cfg.name`` cannot be run here.

    ``flag`` names where the name came from in the message (a config key or a CLI flag).
    """
    if cfg.name == "highs":
        try:
            from pyomo.contrib.appsi.solvers.highs import Highs

            if Highs().available():
                return
        except Exception:  # noqa: BLE001 - any import trouble means unavailable
            pass
        raise SolverUnavailable("solver 'highs' is not available: install it with 'pip install highspy'.")
    import pyomo.environ as pyo

    logging.getLogger("pyomo.solvers").setLevel(logging.ERROR)
    logging.getLogger("pyomo.opt").setLevel(logging.ERROR)
    try:
        opt = pyo.SolverFactory(cfg.name)
        ok = opt is not None and opt.available(exception_flag=False)
    except Exception:  # noqa: BLE001
        ok = False
    if not ok:
        raise SolverUnavailable(
            f"solver '{cfg.name}' ({'config key ' if flag.startswith('solver.name') else ''}{flag}) is not available here: it is not installed or "
            f"Pyomo does not know it; install it, or use name = \"highs\" (pip install highspy)."
        )


PROVEN_GAP = 1e-6  # a solver's "optimal" at a larger relative gap is reported as feasible


def _status(optimal: bool, gap: float | None) -> str:
    return "optimal" if optimal and (gap is None or gap <= PROVEN_GAP) else "feasible"


def _gap(obj, bound):
    if obj is None or bound is None or not math.isfinite(bound):
        return None
    if abs(obj) < 1e-12:
        return 0.0
    return max(0.0, (obj - bound) / abs(obj))


def solve(m, cfg: SolverConfig, *, warm_start: bool = False) -> SolveResult:
    """Solve the concrete model ``m`` (variables are loaded when there is an incumbent)."""
    check_solver(cfg)
    with _logs_to_stderr():
        if cfg.name == "highs":
            return replace(_solve_highs(m, cfg, warm_start), warm_started=warm_start)
        return _solve_legacy(m, cfg, warm_start)


@contextlib.contextmanager
def _logs_to_stderr():
    """Pyomo logs to stdout; stdout is the CLI's, for the plan or its JSON alone, so Pyomo's log goes
    to stderr while a solver runs. (sys.stdout itself stays: Pyomo's TeeStream, which captures
    the solvers' output, deadlocks when it is redirected.)"""
    handlers = [h for h in logging.getLogger("pyomo").handlers if isinstance(h, logging.StreamHandler)]
    old = [_point(h, sys.stderr) for h in handlers]
    try:
        yield
    finally:
        for h, stream in zip(handlers, old):
            if stream is not None:  # None: it wrote to stderr already
                _point(h, stream)


def _point(handler: logging.StreamHandler, stream):
    """``handler.setStream(stream)``, without flushing an old stream that is closed (a caller's
    captured stdout, long gone: ``setStream`` would raise); returns the old stream, None if unchanged."""
    if handler.stream is stream:
        return None
    handler.acquire()
    try:
        old, handler.stream = handler.stream, stream
    finally:
        handler.release()
    if old is not None and not getattr(old, "closed", False) and hasattr(old, "flush"):
        old.flush()
    return old


def _solve_highs(m, cfg: SolverConfig, warm_start: bool) -> SolveResult:
    from pyomo.contrib.appsi.base import TerminationCondition as TC
    from pyomo.contrib.appsi.solvers.highs import Highs

    opt = Highs()
    opt.config.time_limit = cfg.time_limit_s
    opt.config.mip_gap = cfg.mip_gap
    opt.config.load_solution = False
    opt.config.stream_solver = cfg.tee
    opt.config.warmstart = warm_start
    opt.highs_options = {"threads": cfg.threads, **cfg.options}
    t0 = time.perf_counter()
    try:
        opt.set_instance(m)
        interrupted = _interruptible(opt._solver_model)
        quiet = logging.getLogger("pyomo.contrib.appsi.solvers.highs")
        level = quiet.level
        quiet.setLevel(logging.ERROR)  # after Ctrl-C it warns of an "unhandled status kInterrupt"
        try:
            res = opt.solve(m)
        finally:
            quiet.setLevel(level)
    except Exception as exc:  # noqa: BLE001 - solver errors become an outcome, not a crash
        return SolveResult("no_solution", None, None, None, time.perf_counter() - t0, None,
                           f"HiGHS failed: {exc}", failed=True)
    if interrupted["hit"]:
        raise interrupted["hit"]  # the user stopped it (Ctrl-C: exit 130, SIGTERM: 143), nothing written
    secs = time.perf_counter() - t0
    obj, bound = res.best_feasible_objective, res.best_objective_bound
    if bound is not None and not math.isfinite(bound):
        bound = None  # HiGHS reports -inf when it has no bound yet: that is "no bound"
    nodes = None
    try:
        info = opt._solver_model.getInfo()
        nodes = int(info.mip_node_count)
    except Exception:  # noqa: BLE001
        pass
    tc = res.termination_condition
    if tc == TC.infeasible:
        return SolveResult("infeasible", None, None, None, secs, nodes, "the model is infeasible")
    if obj is not None:
        res.solution_loader.load_vars()
        if tc == TC.optimal and bound is None:
            bound = obj
        gap = _gap(obj, bound)
        return SolveResult(_status(tc == TC.optimal, gap), obj, bound, gap, secs, nodes, str(tc.name))
    return SolveResult("no_solution", None, bound, None, secs, nodes,
                       f"no incumbent ({tc.name}) within the {cfg.time_limit_s:.3g} s left for the solver")


def _interruptible(sm) -> dict:
    """Let Ctrl-C stop HiGHS within a moment: its run() in a thread, the main thread waiting.

    HiGHS's own run() holds the interpreter for the whole solve, so a Ctrl-C is only seen
    when it ends (up to the time limit). Here the main thread waits in 0.1 s steps, and on
    Ctrl-C asks HiGHS to stop (``cancelSolve``, honoured at its next interrupt callback,
    which Pyomo's interface registers); the caller then raises KeyboardInterrupt.
    """
    state = {"hit": False}

    def run():
        sm.startSolve()
        while True:
            try:
                done, status = sm.wait(0.1)
                if done:
                    return status
            except KeyboardInterrupt as exc:  # Ctrl-C, or the CLI's SIGTERM
                state["hit"] = exc
                sm.cancelSolve()

    sm.run = run
    return state


def check_options(cfg: SolverConfig, path: str = "<config>") -> None:
    """Refuse, before any model is built, a HiGHS option name or value HiGHS does not take."""
    if cfg.name != "highs" or not cfg.options:
        return
    import highspy
    from pyomo.common.tee import capture_output

    with capture_output(capture_fd=True):  # HiGHS prints its banner on stdout when made
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    for name, value in cfg.options.items():
        status, _ = h.getOptionType(name)
        if status != highspy.HighsStatus.kOk:
            raise InputError(f"{path}: config key 'solver.options.{name}' is not a HiGHS option; see HiGHS's "
                             "documentation for option names (e.g. presolve, mip_rel_gap, mip_heuristic_effort).")
        if h.setOptionValue(name, value) != highspy.HighsStatus.kOk:
            raise InputError(f"{path}: config key 'solver.options.{name}' = {value!r} is not a value HiGHS "
                             f"takes for {name}.")


def _solve_legacy(m, cfg: SolverConfig, warm_start: bool = False) -> SolveResult:
    import pyomo.environ as pyo

    opt = pyo.SolverFactory(cfg.name)
    capable = getattr(opt, "warm_start_capable", None)
    warm = bool(warm_start and callable(capable) and capable())  # glpk takes none: the start is not handed over
    extra = {"warmstart": True} if warm else {}
    if cfg.name in _STOPPED_AT_THE_LIMIT:  # the program is stopped if it outlives the limit (+1 s)
        extra["timelimit"] = cfg.time_limit_s
    options = dict(cfg.options)
    if cfg.name in _TIME_LIMIT_OPTION:
        limit = cfg.time_limit_s
        if cfg.name == "glpk":  # glpsol takes whole seconds
            limit = max(1, math.ceil(limit))
        options.setdefault(_TIME_LIMIT_OPTION[cfg.name], limit)
    if cfg.name in _GAP_OPTION:
        options.setdefault(_GAP_OPTION[cfg.name], cfg.mip_gap)
    t0 = time.perf_counter()
    from pyomo.common.tempfiles import TempfileManager

    ours = TempfileManager.push()  # the solve's own contexts open above it; a timeout leaves them open
    said: list[str] = []
    try:
        with _pyomo_errors_into(said):
            results = opt.solve(m, load_solutions=False, tee=cfg.tee, options=options, **extra)
    except subprocess.TimeoutExpired:  # cbc's root LP does not look at its -sec
        return SolveResult("no_solution", None, None, None, time.perf_counter() - t0, None,
                           f"solver '{cfg.name}' ran past the time limit ({cfg.time_limit_s:.3g} s left for it) "
                           "and was stopped (no incumbent)")
    except Exception as exc:  # noqa: BLE001
        log = next((" ".join(text.split("Solver log:", 1)[1].split())[:300] for text in said if "Solver log:" in text),
                   "")
        return SolveResult("no_solution", None, None, None, time.perf_counter() - t0, None,
                           f"solver '{cfg.name}' failed: {exc}" + (f" (it said: {log})" if log else ""), failed=True)
    finally:
        _close_temp_files(ours)
    res = _legacy_result(m, results, time.perf_counter() - t0, warm)
    if cfg.name not in _TIME_LIMIT_OPTION:  # said with whatever came of the solve
        res = replace(res, message=f"{res.message}; cppmodel knows no time-limit option of solver '{cfg.name}', "
                      f"so the {cfg.time_limit_s:g} s limit was not passed on (give the solver's own in "
                      "[solver.options])")
    return res


@contextlib.contextmanager
def _pyomo_errors_into(said: list[str]):
    """Pyomo's log records while a solver program runs go into ``said``, not onto stderr: a failing
    program's complaint ("Solver log: Invalid option ...") then joins the plan's one message."""
    class Into(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            said.append(record.getMessage())

    log = logging.getLogger("pyomo")
    streams = [h for h in log.handlers if isinstance(h, logging.StreamHandler)]
    levels = [h.level for h in streams]
    into = Into(logging.WARNING)
    log.addHandler(into)
    for h in streams:
        h.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        log.removeHandler(into)
        for h, level in zip(streams, levels):
            h.setLevel(level)


def _close_temp_files(ours) -> None:
    """Close the temp-file contexts down to ``ours`` and delete their files: Pyomo opens contexts
    before it runs a solver's program (cbc two) and closes them after reading its results, which a
    timeout or an error skips."""
    from pyomo.common.tempfiles import TempfileManager

    while True:
        try:
            if TempfileManager.pop(remove=True) is ours:
                return
        except IndexError:  # not found: another thread's stack, nothing of ours to close
            return


def _legacy_result(m, results, secs: float, warm: bool) -> SolveResult:
    """A Pyomo results object (its solution not yet loaded) in the vocabulary of :class:`SolveResult`."""
    import pyomo.environ as pyo
    from pyomo.opt import SolutionStatus, TerminationCondition as TC

    tc = results.solver.termination_condition
    if tc in (TC.infeasible, TC.infeasibleOrUnbounded):
        return SolveResult("infeasible", None, None, None, secs, None, "the model is infeasible")
    has_sol = len(results.solution) > 0 and results.solution(0).status in (
        SolutionStatus.optimal, SolutionStatus.feasible, SolutionStatus.bestSoFar, SolutionStatus.stoppedByLimit)
    if not has_sol:
        return SolveResult("no_solution", None, None, None, secs, None, f"no incumbent ({tc})")
    quiet = logging.getLogger("pyomo.core")  # "loading an 'aborted' result": expected at a limit
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        m.solutions.load_from(results)
    finally:
        quiet.setLevel(level)
    obj = pyo.value(next(m.component_objects(pyo.Objective, active=True)))
    lb = results.problem.lower_bound
    bound = float(lb) if lb is not None and math.isfinite(float(lb)) else None
    if tc == TC.optimal and bound is None:
        bound = obj
    gap = _gap(obj, bound)
    return SolveResult(_status(tc == TC.optimal, gap), obj, bound, gap, secs, None, str(tc), warm)
