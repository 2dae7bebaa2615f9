"""Tests for cppmodel.methods.milp: the as-written eqs 3-9 model solved by HiGHS agrees with the DP."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
import pyomo.environ as pyo

from conftest import DATA, cli, cli_json, random_rows, rows_instance, graph_of
from cppmodel.area.reader import load_instance
from cppmodel.config import Config, SolverConfig
from cppmodel.errors import InputError, SolverUnavailable
from cppmodel.methods.exact import solve_exact
from cppmodel.methods.milp import load_model, solve_milp
from cppmodel.plans.checker import plan_problems

CFG = SolverConfig(time_limit_s=30.0)

# (seed, rows, UAVs, operators): 3-4 rows with 2 UAVs, and 3 rows with 3 UAVs
CASES = [(0, 3, 2, 1), (1, 3, 2, 2), (2, 4, 2, 1), (3, 4, 2, 2), (4, 3, 3, 1), (5, 3, 3, 2)]


@pytest.mark.parametrize("seed, n_rows, m, o", CASES)
def test_milp_agrees_with_exact(seed, n_rows, m, o):
    """Where HiGHS proves optimality of eqs 3-9 as written, its optimum is the DP's; its plan is valid."""
    rng = np.random.default_rng(seed)
    g = graph_of(rows_instance(random_rows(rng, n_rows), uavs=m, operators=o))
    plan = solve_milp(g, CFG)
    best = solve_exact(g)
    assert plan.status == "optimal", plan.message
    assert plan.makespan_min == pytest.approx(best.makespan_min, abs=1e-6)
    assert plan.gap is not None and plan.gap <= 1e-6
    assert plan_problems(plan, g) == []


def test_milp_with_warm_start_agrees_with_exact():
    """A warm start from the exact plan does not change the proven optimum."""
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    best = solve_exact(g)
    plan = solve_milp(g, CFG, start=best.sequences())
    assert plan.status == "optimal"
    assert plan.makespan_min == pytest.approx(best.makespan_min, abs=1e-6)


def test_milp_endurance_too_short_is_infeasible_with_a_reason():
    """An endurance no UAV can keep: the MILP says 'infeasible' and why."""
    g = graph_of(load_instance(DATA / "tiny_endurance.toml"))
    plan = solve_milp(g, CFG)
    assert plan.status == "infeasible" and not plan.has_routes
    assert "max_flight_time_min" in plan.message


def test_time_limit_too_short_for_a_proof():
    """0.05 s on 6 rows and 3 UAVs: 'feasible' with a positive gap, or 'no_solution', never optimal."""
    g = graph_of(load_instance(DATA / "tiny_rows6_3uav.toml"))
    plan = solve_milp(g, SolverConfig(time_limit_s=0.05))
    assert plan.status in ("feasible", "no_solution")
    if plan.status == "feasible":
        assert plan.gap is not None and plan.gap > 0
        assert plan_problems(plan, g) == []
    else:
        assert plan.makespan_min is None and plan.message
    assert plan.bound_min is None or math.isfinite(plan.bound_min)


def test_time_limit_via_cli_reports_status_and_gap():
    """cppmodel solve --method milp --time-limit 0.05: status not optimal, gap given when feasible, strict JSON."""
    d, proc = cli_json("solve", DATA / "tiny_rows6_3uav.toml", "--method", "milp", "--time-limit", "0.05")
    assert d["status"] in ("feasible", "no_solution"), d["status"]
    if d["status"] == "feasible":
        assert proc.returncode == 0
        assert d["gap"] is not None and d["gap"] > 0
    else:
        assert proc.returncode == 1
        assert d["makespan_min"] is None and d["message"]


def test_solver_unavailable_before_any_model_is_built(monkeypatch):
    """An unknown solver raises SolverUnavailable before the model file is even loaded."""
    import cppmodel.methods.milp as milp

    def boom(*a, **k):
        raise AssertionError("the model was loaded although the solver is unavailable")

    monkeypatch.setattr(milp, "load_model", boom)
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    with pytest.raises(SolverUnavailable, match="no_such_solver"):
        solve_milp(g, SolverConfig(name="no_such_solver"))


def test_load_coverage_and_priority_models():
    """Both model files load as Pyomo AbstractModels with their equations named after the paper."""
    cov = load_model("coverage")
    pri = load_model("priority")
    assert isinstance(cov, pyo.AbstractModel) and isinstance(pri, pyo.AbstractModel)
    for name in ("eq3_time", "eq4_enter_once", "eq5_flow", "eq6_mtz", "eq7_row_pairing",
                 "eq8_uavs_launched", "eq9_fleet_size"):
        assert hasattr(cov, name), name
    for name in ("eq10_11_time", "decomposition", "one_region_per_uav", "w"):
        assert hasattr(pri, name), name


def test_load_model_from_a_path(tmp_path):
    """A model given as a .py path loads; a missing file or one without 'model' is an InputError."""
    from conftest import ROOT

    assert isinstance(load_model(str(ROOT / "models" / "coverage.py")), pyo.AbstractModel)
    with pytest.raises(InputError, match="no such model file"):
        load_model(str(tmp_path / "nothing.py"))
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    with pytest.raises(InputError, match="no module-level 'model'"):
        load_model(str(empty))
    broken = tmp_path / "broken.py"
    broken.write_text("raise RuntimeError('oops')\n")
    with pytest.raises(InputError, match="does not load"):
        load_model(str(broken))


def test_edited_model_file_is_what_milp_solves(tmp_path):
    """--model FILE: a copy of coverage.py with a tighter endurance is solved as edited."""
    from conftest import ROOT

    src = (ROOT / "models" / "coverage.py").read_text()
    edited = src.replace('model.T_flight = pyo.Param(within=pyo.Any, default=math.inf,',
                         'model.T_flight = pyo.Param(within=pyo.Any, default=0.5,')
    assert edited != src
    path = tmp_path / "edited.py"
    path.write_text(edited)
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    plan = solve_milp(g, CFG, model=str(path))  # the edit's infeasibility: no plan, not an infeasible instance
    assert plan.status == "no_solution" and plan.stats["own_model_status"] == "infeasible"
    assert solve_milp(g, CFG, model=str(ROOT / "models" / "coverage.py")).status == "optimal"


@pytest.mark.skipif(shutil.which("pyomo") is None, reason="the pyomo command is not installed")
def test_pyomo_solve_on_a_dat_file_from_cppmodel_dat(tmp_path):
    """`pyomo solve models/coverage.py DATA.dat --solver=highs` proves the DP's optimum on a .dat from `cppmodel dat`."""
    from conftest import ROOT

    inst_path = DATA / "tiny_rows3.toml"
    dat = tmp_path / "tiny.dat"
    proc = cli("dat", inst_path, "-o", dat)
    assert proc.returncode == 0, proc.stderr
    assert dat.read_text().startswith("# cppmodel")
    res = subprocess.run(["pyomo", "solve", str(ROOT / "models" / "coverage.py"), str(dat), "--solver=highs",
                          "--json", "--save-results=results.json"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "ERROR" not in res.stdout + res.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["Solver"][0]["Termination condition"] == "optimal"
    best = solve_exact(graph_of(load_instance(inst_path))).makespan_min
    assert results["Problem"][0]["Upper bound"] == pytest.approx(best, abs=1e-6)
    assert results["Problem"][0]["Lower bound"] == pytest.approx(best, abs=1e-6)


def test_priority_model_instantiates_with_decomposition_data():
    """models/priority.py takes the decomposition's data dict and its solution is a valid plan."""
    from cppmodel.methods.priority import solve_priority
    from cppmodel.plans.targets import PriorityRows
    from cppmodel.plans.targets import targets_first_ok

    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    prio = PriorityRows((2,), (True,), (1,), 3)
    plan = solve_priority(g, prio, CFG)
    assert plan.stats["model_status"] == "optimal"
    assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []
    # the model's objective is eqs 10-11's T_sz, which the recomputed makespan equals
    assert plan.stats["model_objective"] == pytest.approx(plan.makespan_min, abs=1e-6)


@pytest.mark.skipif(shutil.which("pyomo") is None, reason="the pyomo command is not installed")
def test_pyomo_solve_priority_model_on_cppmodel_dat(tmp_path):
    """`pyomo solve models/priority.py` on `cppmodel dat --model priority` finds the decomposition's T_sz."""
    from conftest import ROOT

    from cppmodel.config import Config
    from cppmodel.pipeline import run

    inst_path = ROOT / "instances" / "hongxiu.toml"
    dat = tmp_path / "hx_priority.dat"
    proc = cli("dat", inst_path, "--model", "priority", "-o", dat)
    assert proc.returncode == 0, proc.stderr
    res = subprocess.run(["pyomo", "solve", str(ROOT / "models" / "priority.py"), str(dat), "--solver=highs",
                          "--json", "--save-results=results.json"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["Solver"][0]["Termination condition"] == "optimal"
    plan = run(load_instance(inst_path), "priority", Config()).plan
    assert results["Problem"][0]["Upper bound"] == pytest.approx(plan.makespan_min, abs=1e-6)


def test_warm_start_gives_the_exact_incumbent_at_once():
    """With milp.warm_start HiGHS starts from the DP's plan: stopped at 1 s it is feasible, optimal value, its
    own bound below it; the plan's bound is the DP's optimum (one rule for every solver), the solver's kept."""
    from cppmodel.config import Config, SolverConfig
    from cppmodel.pipeline import run

    inst = load_instance(DATA / "tiny_rows6_3uav.toml")
    cfg = Config(solver=SolverConfig(time_limit_s=1.0), sections={"milp": {"warm_start": True}})
    plan = run(inst, "milp", cfg).plan
    # proving this one takes HiGHS well over 10 s here: at 1 s it must stop feasible, with a gap
    assert plan.status == "feasible" and plan.stats["solver_bound_min"] < plan.makespan_min
    best = solve_exact(graph_of(inst)).makespan_min
    assert plan.makespan_min == pytest.approx(best, abs=1e-6)
    assert plan.bound_min == pytest.approx(best, abs=1e-9) and plan.stats["bound_from"] == "exact"
    assert plan.gap == pytest.approx(0.0, abs=1e-9)


def spy_on_solve(monkeypatch):
    """Record the keyword arguments of every solve() that solve_milp makes (the solve still runs)."""
    import cppmodel.methods.milp as milp

    calls, real = [], milp.solve

    def spy(inst, cfg, **kw):
        calls.append({**kw, "time_limit_s": cfg.time_limit_s})
        return real(inst, cfg, **kw)

    monkeypatch.setattr(milp, "solve", spy)
    return calls


def test_the_solver_is_told_whether_the_start_is_feasible(monkeypatch, tmp_path):
    """warm_start=... is what rowmodel.warm_start returned: a start an edited model forbids is not passed on."""
    from conftest import ROOT

    calls = spy_on_solve(monkeypatch)
    g = graph_of(rows_instance(random_rows(np.random.default_rng(8), 4), uavs=2, operators=1))
    start = [[(0, False), (1, False)], [(2, False), (3, False)]]  # UAV 1 flies row 0
    plan = solve_milp(g, CFG, model="coverage_rows", start=start)
    assert calls[-1]["warm_start"] is True and plan.stats["warm_start_used"] is True
    edited = tmp_path / "no_row0_uav1.py"
    edited.write_text((ROOT / "models" / "coverage_rows.py").read_text()
                      + "\nmodel.no_row_0_for_uav_1 = pyo.Constraint(rule=lambda m: m.z[0, 1] == 0)\n")
    plan = solve_milp(g, CFG, model=str(edited), start=start)
    assert calls[-1]["warm_start"] is False and plan.stats["warm_start_used"] is False
    assert plan.stats["own_model_status"] == "optimal" and 0 not in plan.uavs[0].rows
    assert "breaks the model's constraints" in plan.message


ROWS11 = rows_instance(random_rows(np.random.default_rng(3), 11), uavs=3, operators=2)
QUICK = {"fast": {"iterations": 20}}


@pytest.mark.parametrize("n_rows, milp, source", [
    (11, {"model": "coverage_rows"}, "fast"),                          # auto, above 10 rows
    (10, {"model": "coverage_rows"}, "none"),                          # auto, 10 rows
    (11, {"model": "coverage_rows", "warm_start": False}, "none"),     # set explicitly: no start
    (11, {"model": "coverage_rows", "warm_start": True}, "exact"),     # set explicitly: the DP's plan
    (11, {"model": "coverage"}, "none")])                              # auto: row models only
def test_warm_start_is_auto_from_fast_above_ten_rows(monkeypatch, n_rows, milp, source):
    """The default warm_start = "auto": fast's plan for a row model above 10 rows, unless set explicitly."""
    import cppmodel.methods.milp as milp_module
    from cppmodel.pipeline import run
    from cppmodel.modeling.solvers import SolveResult

    calls = []
    monkeypatch.setattr(milp_module, "solve", lambda inst, cfg, **kw: calls.append(kw) or SolveResult(
        "no_solution", None, None, None, 0.0, None, "not solved in this test"))
    inst = ROWS11 if n_rows == 11 else rows_instance(random_rows(np.random.default_rng(3), 10), uavs=3, operators=2)
    plan = run(inst, "milp", Config(sections={"milp": milp, **QUICK})).plan
    assert plan.stats["warm_start"] == source
    assert calls[0]["warm_start"] is (source != "none")


def test_auto_warm_start_gives_an_incumbent_within_the_budget():
    """11 rows, 1.5 s: the row model starts from fast's plan, so it returns a plan at least as good, in time."""
    from cppmodel.methods.fast import FastParams, solve_fast
    from cppmodel.pipeline import run

    cfg = Config(solver=SolverConfig(time_limit_s=1.5), sections={"milp": {"model": "coverage_rows"}, **QUICK})
    plan = run(ROWS11, "milp", cfg).plan
    fast = solve_fast(graph_of(ROWS11), params=FastParams(iterations=20))
    assert plan.status in ("optimal", "feasible") and plan.stats["warm_start_used"] is True
    assert plan.makespan_min <= fast.makespan_min + 1e-6
    assert plan.solve_seconds < 3.0


@pytest.mark.parametrize("text, ok", [("true", True), ("false", True), ('"auto"', True), ('"yes"', False),
                                      ("1", False)])
def test_warm_start_and_symmetry_keys_take_true_false_or_auto(tmp_path, text, ok):
    """[milp] warm_start / symmetry: true, false (the contract) or "auto"; anything else names the key."""
    from cppmodel.methods import registry

    for key in ("warm_start", "symmetry"):
        p = tmp_path / "c.toml"
        p.write_text(f"[milp]\n{key} = {text}\n")
        if ok:
            params = registry.params_for(registry.get("milp"), registry.load_config(p))
            assert getattr(params, key) == {"true": True, "false": False}.get(text, "auto")
        else:
            with pytest.raises(InputError, match=rf"'milp\.{key}' must be true, false or \"auto\""):
                registry.load_config(p)


def test_a_model_without_routes_is_refused():
    """models/priority.py (eqs 10-11 over regions) has no X: one sentence, exit 2, not a traceback."""
    proc = cli("solve", "instances/jinghong.toml", "--method", "milp", "--model", "priority")
    assert proc.returncode == 2 and "has no route variables" in proc.stderr and "Traceback" not in proc.stderr


def test_a_model_breaking_targets_first_is_no_solution():
    """milp-priority with a model that lacks eqs 10-11's rule: the plan it returns (here the coverage
    optimum, which flies Jinghong's target row late) is reported as no_solution, not a crash."""
    from cppmodel import pipeline
    from cppmodel.methods import registry
    from cppmodel.plans.targets import priority_rows, targets_first_ok

    inst = load_instance("instances/jinghong.toml")
    sw = pipeline.generate_rows(inst)
    graph = inst.graph(sw.rows)
    prio = priority_rows(inst, sw.rows, "paper", None)
    from cppmodel.plans.plan import make_plan

    seqs = [list(zip(u.rows, u.reversed)) for u in solve_exact(graph).uavs]
    t = prio.rows[0]
    k = next(k for k, s in enumerate(seqs) if t in dict(s))
    seqs[k] = [x for x in seqs[k] if x[0] != t] + [(t, not prio.reversed[0])]  # last, and from the wrong end
    plan = make_plan(graph, seqs, instance="Jinghong", method="milp-priority", status="optimal")  # a valid plan whose target row is not flown first
    assert not plan_problems(plan, graph) and targets_first_ok(plan, prio)
    out = pipeline._checked(plan.with_(method="milp-priority"), registry.get("milp-priority"), graph, prio)
    assert out.status == "no_solution" and "breaks targets-first" in out.message and not out.has_routes
    with pytest.raises(Exception, match="breaks targets-first"):  # one of our own methods: a bug, said loudly
        pipeline._checked(plan.with_(method="exact"), registry.get("priority-exact"), graph, prio)


def test_a_model_file_that_exits_is_an_error(tmp_path):
    """A model file calling sys.exit(0) made solve exit 0 and print nothing: now one sentence, exit 2."""
    model = tmp_path / "m.py"
    model.write_text("import sys\nsys.exit(0)\n")
    proc = cli("solve", "instances/jinghong.toml", "--method", "milp", "--model", model)
    assert proc.returncode == 2 and "does not load (SystemExit" in proc.stderr


def test_a_model_too_big_to_build_within_the_limit_is_not_built():
    """The arc model's N^2 M binaries take Pyomo longer to build than a short limit: no_solution at once,
    saying so (600 rows ran 230 s on a 30 s limit before)."""
    import time as _time
    from dataclasses import replace as _replace

    graph = graph_of(rows_instance(random_rows(np.random.default_rng(1), 120), uavs=3, operators=2))
    t0 = _time.perf_counter()
    plan = solve_milp(graph, _replace(CFG, time_limit_s=1.0))
    assert plan.status == "no_solution" and "building them alone takes" in plan.message
    assert _time.perf_counter() - t0 < 5


def test_a_proven_milp_is_bounded_as_every_solver_is():
    """Solved to optimality, the MILP plan's bound is the DP's optimum (bound_from 'exact'), the solver's
    own kept in stats.solver_bound_min, whether the solver's bound lies a hair below the optimum (HiGHS)
    or at it (glpk had 'solver' and no solver_bound_min); the solver's stands only where it proves more."""
    from dataclasses import replace as _replace

    from cppmodel.config import Config
    from cppmodel.methods.base import Problem
    from cppmodel.pipeline import run, with_proven_bound

    inst = load_instance(DATA / "tiny_rows3.toml")
    best = solve_exact(graph_of(inst)).makespan_min
    plan = run(inst, "milp", Config()).plan
    assert plan.status == "optimal" and plan.stats["bound_from"] == "exact"
    assert plan.stats["solver_bound_min"] == pytest.approx(best, rel=1e-5) and plan.bound_min == pytest.approx(best)
    problem = Problem(inst.name, graph_of(inst), None, Config().solver)
    for said, source in ((best, "exact"), (best * (1 + 1e-12), "exact"), (best * 1.01, "solver")):
        got = with_proven_bound(_replace(plan, bound_min=said, stats={}), problem, Config())
        assert got.stats["bound_from"] == source
        assert got.bound_min == pytest.approx(best if source == "exact" else said, rel=1e-9)


def test_a_model_of_your_own_is_judged_for_eqs_3_9(tmp_path):
    """An edit that drops eq 3's delay: its solver says optimal at its own objective, but the plan's
    real makespan (timed with the delays) is above exact's optimum, so the plan is feasible with the
    DP's optimum as its bound; an edit that adds a constraint keeps its solver's bound in stats only
    (above the optimum, it bounds the edit, not eqs 3-9). A copy left as it is proves optimal."""
    from conftest import ROOT
    from cppmodel import pipeline
    from cppmodel.area.reader import load_instance
    from cppmodel.config import Config

    inst = load_instance(ROOT / "instances" / "printed" / "hongxiu_printed.toml").with_fleet(3, 1)
    best = pipeline.run(inst, "exact").plan.makespan_min
    text = (ROOT / "models" / "coverage_rows.py").read_text()
    arcs = (ROOT / "models" / "coverage.py").read_text()
    cases = {"nodelay": arcs.replace("flight(m, k) + m.t_s * math.ceil(k / m.O) * launched(m, k)", "flight(m, k)"),
             "forced": text + "\nmodel.forced = pyo.Constraint(rule=lambda m: m.z[0, 2] == 1)\n", "copy": text}
    assert cases["nodelay"] != arcs
    got = {}
    for name, body in cases.items():
        path = tmp_path / f"{name}.py"
        path.write_text(body)
        cfg = Config(sections={"milp": {"model": str(path)}})
        got[name] = pipeline.run(inst, "milp", cfg).plan
    nodelay, forced, copy = got["nodelay"], got["forced"], got["copy"]
    assert nodelay.stats["own_model_status"] == "optimal" and nodelay.status == "feasible"
    assert nodelay.makespan_min > best + 1e-6 and nodelay.bound_min == pytest.approx(best)
    assert forced.stats["solver_bound_min"] is not None and forced.bound_min <= best * (1 + 1e-9)
    assert copy.status == "optimal" and copy.makespan_min == pytest.approx(best) and copy.gap == 0


def test_a_model_of_your_own_that_is_infeasible_says_so_and_not_that_the_instance_is(tmp_path):
    """An edit that allows no UAV (eq 9 as m <= 0): the solver says infeasible; the plan is no_solution
    with that status in stats.own_model_status and a message naming the edit, not 'infeasible', which
    would say the instance has no plan (exact finds one)."""
    from conftest import ROOT
    from cppmodel import pipeline
    from cppmodel.area.reader import load_instance
    from cppmodel.config import Config

    inst = load_instance(ROOT / "instances" / "hongxiu.toml")
    text = (ROOT / "models" / "coverage_rows.py").read_text()
    edited = text.replace("rule=lambda m: m.m <= m.M", "rule=lambda m: m.m <= 0")
    assert edited != text
    path = tmp_path / "zero_uav.py"
    path.write_text(edited)
    plan = pipeline.run(inst, "milp", Config(sections={"milp": {"model": str(path)}})).plan
    assert plan.status == "no_solution" and plan.stats["own_model_status"] == "infeasible"
    assert plan.message.startswith("your model file is infeasible on this instance") and not plan.has_routes
    assert "tells whether the instance has a plan" in plan.message  # no claim that it has one
    assert pipeline.run(inst, "exact").plan.status == "optimal"


@pytest.mark.parametrize("edit, phrase", [
    ("\nmodel.del_component(model.makespan)\n", "0 active objectives"),
    ("\nmodel.second = pyo.Objective(expr=model.T)\n", "2 active objectives"),
    ("\nmodel.square = pyo.Constraint(rule=lambda m: m.T * m.T >= 1)\n", "square is not linear"),
    ("\nc = pyo.ConcreteModel()\nc.X = pyo.Var([1])\nc.o = pyo.Objective(expr=c.X[1])\nmodel = c\n",
     "not a pyomo AbstractModel"),
])
def test_a_model_file_a_milp_solver_cannot_take_is_bad_input(tmp_path, edit, phrase):
    """No objective, two, a nonlinear constraint, a ConcreteModel: one sentence (exit 2), not a solver's
    'no incumbent' after a minute or 'HiGHS failed' (exit 1)."""
    from conftest import ROOT, DATA
    from cppmodel.area.reader import load_instance

    path = tmp_path / "m.py"
    path.write_text((ROOT / "models" / "coverage_rows.py").read_text() + edit)
    g = graph_of(load_instance(DATA / "tiny_rows3.toml"))
    with pytest.raises(InputError, match=phrase):
        solve_milp(g, CFG, model=str(path))


def test_no_solution_says_where_its_bound_comes_from(monkeypatch):
    """A solve that ends without an incumbent keeps the solver's bound and says it is the solver's
    (it had no bound_from, unlike every plan with routes)."""
    import cppmodel.methods.milp as milp
    from cppmodel.modeling.solvers import SolveResult

    g = graph_of(rows_instance(random_rows(np.random.default_rng(8), 4), uavs=2, operators=1))
    monkeypatch.setattr(milp, "solve", lambda inst, cfg, **kw: SolveResult("no_solution", None, 3.5, None, 1.0,
                                                                           message="no incumbent"))
    plan = solve_milp(g, CFG, model="coverage_rows")
    assert plan.status == "no_solution" and plan.bound_min == 3.5 and plan.stats["bound_from"] == "solver"


def test_no_solution_of_a_model_of_your_own_claims_no_bound(monkeypatch, tmp_path):
    """Without an incumbent, a model file of your own keeps its solver's bound in stats only: it bounds
    the edit, not eqs 3-9."""
    from conftest import ROOT
    import cppmodel.methods.milp as milp
    from cppmodel.modeling.solvers import SolveResult

    path = tmp_path / "mine.py"
    path.write_text((ROOT / "models" / "coverage_rows.py").read_text())
    g = graph_of(rows_instance(random_rows(np.random.default_rng(8), 4), uavs=2, operators=1))
    monkeypatch.setattr(milp, "solve", lambda inst, cfg, **kw: SolveResult("no_solution", None, 99.0, None, 1.0,
                                                                           message="no incumbent"))
    plan = solve_milp(g, CFG, model=str(path))
    assert plan.status == "no_solution" and plan.bound_min is None and plan.stats["solver_bound_min"] == 99.0
    assert "bound_from" not in plan.stats


def test_shipped_is_the_shipped_files_only(tmp_path):
    """A model is shipped by name or as that very file: an edit saved beside them in models/, or a file
    of a shipped name elsewhere, is a model of your own (it skipped the checks and kept its bound)."""
    from conftest import ROOT
    from cppmodel.methods.milp import shipped

    assert shipped("coverage_rows") and shipped(str(ROOT / "models" / "coverage.py"))
    assert not shipped(str(ROOT / "models" / "my_coverage_edit.py"))
    (tmp_path / "coverage.py").write_text((ROOT / "models" / "coverage.py").read_text())
    assert not shipped(str(tmp_path / "coverage.py"))
