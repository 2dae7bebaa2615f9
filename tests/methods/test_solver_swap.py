"""Solver swapping through the config: any solver Pyomo knows runs the same model file.

Runs for each of glpk and cbc that is installed (``.ci/run`` installs both from Debian's
packages when it can); each must agree with the exact DP on a tiny instance, and a time
limit too short for a proof must give ``feasible`` (or ``no_solution``), never ``optimal``.
"""

from __future__ import annotations

import re
import shutil

import pytest
from conftest import DATA, graph_of

from cppmodel.config import Config, SolverConfig
from cppmodel.errors import InputError
from cppmodel.pipeline import load_config
from cppmodel.methods.exact import solve_exact
from cppmodel.area.reader import load_instance
from cppmodel.methods.milp import solve_milp
from cppmodel.pipeline import run

SOLVERS = [pytest.param(name, marks=pytest.mark.skipif(shutil.which(exe) is None, reason=f"{exe} not installed"))
           for name, exe in (("glpk", "glpsol"), ("cbc", "cbc"))]


@pytest.mark.parametrize("name", SOLVERS)
def test_swapped_solver_agrees_with_exact(name):
    """The configured solver proves the same optimum of eqs 3-9 as the DP on three rows."""
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    plan = solve_milp(g, SolverConfig(name=name, time_limit_s=60))
    assert plan.status == "optimal" and plan.solver == name
    assert plan.makespan_min == pytest.approx(solve_exact(g).makespan_min, abs=1e-6)


@pytest.mark.parametrize("name", SOLVERS)
def test_swapped_solver_time_limit_is_not_optimal(name):
    """One second on six rows and three UAVs is too short for a proof: feasible or no_solution."""
    g = graph_of(load_instance(DATA / "tiny_rows6_3uav.toml"))
    plan = solve_milp(g, SolverConfig(name=name, time_limit_s=1))
    assert plan.status in ("feasible", "no_solution")
    if plan.status == "feasible":
        assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-6


@pytest.mark.parametrize("name", SOLVERS)
def test_swapped_solver_runs_the_decomposition(name):
    """models/priority.py solved by the swapped solver gives the same T_sz as with HiGHS."""
    inst = load_instance(DATA.parents[1] / "instances" / "hongxiu.toml")
    ours = run(inst, "priority", Config(solver=SolverConfig(name=name))).plan
    assert ours.solver == name
    assert ours.makespan_min == pytest.approx(run(inst, "priority", Config()).plan.makespan_min, abs=1e-6)


@pytest.mark.parametrize("text, key", [('[solver.options]\npresolve = ["on"]\n', "solver.options.presolve"),
                                       ("[solver.options]\nx = {a = 1}\n", "solver.options.x"),
                                       ("[solver]\nthreads = 100000\n", "solver.threads")])
def test_solver_settings_that_no_solver_takes_are_refused(tmp_path, text, key):
    """A list or table as a solver option (highspy raised TypeError), 100,000 threads: one sentence."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    with pytest.raises(InputError, match=re.escape(f"config key '{key}'")):
        load_config(cfg)


@pytest.mark.skipif(shutil.which("glpsol") is None, reason="glpk is not installed")
def test_solver_errors_do_not_spoil_the_json(tmp_path):
    """Pyomo logs a failing solver's errors: they join the plan's one message (glpk's own complaint
    about the option), so --json stays one object and stderr carries no raw Pyomo lines."""
    from conftest import cli_json

    cfg = tmp_path / "c.toml"
    cfg.write_text('[solver]\nname = "glpk"\n[solver.options]\nnonsense = 1\n')
    d, proc = cli_json("solve", DATA / "tiny_rows3.toml", "--method", "milp", "--config", cfg)
    assert d["status"] == "no_solution" and proc.returncode == 1
    assert "solver 'glpk' failed" in d["message"] and "nonsense" in d["message"]
    assert "ERROR:" not in proc.stderr and "Solver log" not in proc.stderr


@pytest.mark.parametrize("name", SOLVERS)
def test_swapped_solver_is_handed_the_warm_start_if_it_takes_one(name):
    """cbc takes a warm start through Pyomo and glpk none: the stats say whether it was handed over
    (warm_start_used was true for both), and glpk's message says it was not."""
    g = graph_of(load_instance(DATA / "tiny_rows6_3uav.toml"))
    start = solve_exact(g).sequences()
    plan = solve_milp(g, SolverConfig(name=name, time_limit_s=30), model="coverage_rows", start=start)
    assert plan.stats["warm_start_used"] is (name == "cbc")
    assert ("takes no warm start" in plan.message) is (name == "glpk")
    assert plan.makespan_min == pytest.approx(solve_exact(g).makespan_min, abs=1e-6)


def test_no_incumbent_with_a_warm_start_flies_the_start(monkeypatch):
    """A solver that stops without an incumbent while the model holds a warm start: the plan is the
    start (feasible, said so), not no_solution."""
    import cppmodel.methods.milp as milp
    from cppmodel.modeling.solvers import SolveResult

    g = graph_of(load_instance(DATA / "tiny_rows6_3uav.toml"))
    best = solve_exact(g)
    monkeypatch.setattr(milp, "solve", lambda inst, cfg, **kw: SolveResult("no_solution", None, None, None, 1.0,
                                                                           message="no incumbent (maxTimeLimit)"))
    plan = solve_milp(g, SolverConfig(time_limit_s=5), model="coverage_rows", start=best.sequences())
    assert plan.status == "feasible" and "the plan is the warm start's (given)" in plan.message
    assert plan.makespan_min == pytest.approx(best.makespan_min, abs=1e-9)
    plan = solve_milp(g, SolverConfig(time_limit_s=5), model="coverage_rows")
    assert plan.status == "no_solution"
    monkeypatch.setattr(milp, "solve", lambda inst, cfg, **kw: SolveResult("no_solution", None, None, None, 1.0,
                                                                           message="HiGHS failed: x", failed=True))
    plan = solve_milp(g, SolverConfig(time_limit_s=5), model="coverage_rows", start=best.sequences())
    assert plan.status == "no_solution" and plan.message.startswith("HiGHS failed")  # an error is not hidden


@pytest.mark.skipif(shutil.which("cbc") is None, reason="cbc not installed")
def test_a_solver_without_a_known_time_limit_option_says_so(monkeypatch):
    """A solver name whose time-limit option cppmodel does not know (appsi_cbc ran past --time-limit 2
    for 40 s, silently): the limit cannot be passed on, and the plan's message says so."""
    import cppmodel.modeling.solvers as solvers

    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    assert "not passed on" not in solve_milp(g, SolverConfig(name="cbc", time_limit_s=30)).message
    monkeypatch.setattr(solvers, "_TIME_LIMIT_OPTION", {k: v for k, v in solvers._TIME_LIMIT_OPTION.items() if k != "cbc"})
    plan = solve_milp(g, SolverConfig(name="cbc", time_limit_s=30))
    assert plan.status == "optimal" and "knows no time-limit option of solver 'cbc'" in plan.message


@pytest.mark.skipif(shutil.which("cbc") is None, reason="cbc not installed")
def test_a_solver_program_that_outlives_the_limit_is_stopped(monkeypatch):
    """cbc's root LP does not look at its -sec (14-21 s for --time-limit 2): Pyomo runs the program
    with the time limit (and its 1 s of grace), and one that outlives it is no_solution, said so."""
    import subprocess

    import pyomo.opt.solver.shellcmd as shellcmd

    asked = []

    def too_long(cmd, **kw):
        asked.append(kw.get("timeout"))
        raise subprocess.TimeoutExpired(cmd, kw.get("timeout"))

    from pyomo.common.tempfiles import TempfileManager

    monkeypatch.setattr(shellcmd.subprocess, "run", too_long)
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    depth = len(TempfileManager._context_stack)
    plan = solve_milp(g, SolverConfig(name="cbc", time_limit_s=7))
    assert plan.status == "no_solution" and "ran past the time limit" in plan.message
    assert asked and 7 < asked[0] <= 7 + 2
    assert len(TempfileManager._context_stack) == depth  # cbc's two temp-file contexts (its LP file) closed
