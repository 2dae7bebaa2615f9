"""Tests for models/coverage_rows.py, models/priority_rows.py and cppmodel.modeling.rowmodel."""

from __future__ import annotations

import itertools
import json
import math
import shutil
import subprocess

import numpy as np
import pyomo.environ as pyo
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT, best_flight, eq3_delay, graph_of, random_rows, rows_instance, SPEED_M_PER_MIN
from cppmodel.config import SolverConfig
from cppmodel.datfile import dat_text
from cppmodel.methods.exact import solve_exact
from cppmodel.methods.milp import load_model
from cppmodel.modeling import rowmodel
from cppmodel.modeling.solvers import solve
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.plan import make_plan
from cppmodel.plans.targets import PriorityRows, targets_first_ok

SOLVER = SolverConfig(time_limit_s=30.0)
ROWS_MODEL = ROOT / "models" / "coverage_rows.py"
PRIORITY_MODEL = ROOT / "models" / "priority_rows.py"

# (seed, rows, UAVs, operators, endurance)
CASES = [(0, 3, 2, 1, None), (1, 4, 2, 2, None), (2, 5, 3, 1, None), (3, 5, 3, 2, None), (4, 6, 2, 1, None),
         (5, 6, 4, 2, None), (6, 4, 3, 2, 9.0), (7, 1, 2, 1, None)]


def tiny_graph(seed, n_rows, uavs, operators, max_flight=None):
    """The graph of ``n_rows`` seeded random rows."""
    rows = random_rows(np.random.default_rng(seed), n_rows)
    return graph_of(rows_instance(rows, uavs=uavs, operators=operators, max_flight=max_flight)), rows


def solve_rows(graph, data=None, model=ROWS_MODEL, edit=None):
    """Instantiate a row model, apply ``edit(instance)``, solve it; the result, instance and plan."""
    inst = load_model(str(model)).create_instance(data or rowmodel.pyomo_data(graph))
    if edit is not None:
        edit(inst)
    res = solve(inst, SOLVER)
    plan = None
    if res.status in ("optimal", "feasible"):
        plan = make_plan(graph, rowmodel.routes(inst, graph), instance="t", method="milp", status=res.status,
                         bound_min=res.bound)
    return res, inst, plan


@pytest.mark.parametrize("seed, n_rows, uavs, operators, max_flight", CASES)
def test_row_model_optimum_is_the_dp_optimum(seed, n_rows, uavs, operators, max_flight):
    """HiGHS proves the row model's optimum, which is the DP's; the plan passes the checker."""
    g, _ = tiny_graph(seed, n_rows, uavs, operators, max_flight)
    res, _, plan = solve_rows(g)
    best = solve_exact(g)
    assert res.status == "optimal", res.message
    assert plan.makespan_min == pytest.approx(best.makespan_min, abs=1e-6)
    assert res.bound == pytest.approx(best.makespan_min, abs=1e-6)
    assert plan_problems(plan, g) == []


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), n_rows=st.integers(2, 5), uavs=st.integers(1, 4), operators=st.integers(1, 2))
def test_row_model_agrees_with_the_dp_on_random_rows(seed, n_rows, uavs, operators):
    """On random rows and fleets the row model's proven optimum equals the DP's."""
    g, _ = tiny_graph(seed, n_rows, uavs, operators)
    res, _, plan = solve_rows(g)
    assert res.status == "optimal"
    assert plan.makespan_min == pytest.approx(solve_exact(g).makespan_min, abs=1e-6)


def test_an_endurance_no_uav_can_keep_is_infeasible():
    """A flight limit shorter than any out-and-back: HiGHS reports the row model infeasible."""
    g, _ = tiny_graph(51, 3, 2, 1, max_flight=1.0)
    res, _, plan = solve_rows(g)
    assert res.status == "infeasible" and plan is None


@pytest.mark.parametrize("path", [ROWS_MODEL, PRIORITY_MODEL])
def test_components_are_named_after_the_equations_and_documented(path):
    """Both row models carry eqs 3-9 by name, and every component has a doc."""
    am = load_model(str(path))
    for name in ("eq3_time", "eq4_7_row_once", "eq5_turning_point", "eq5_launch_point", "eq6_flow_source",
                 "eq6_flow_balance", "eq6_flow_capacity", "eq8_uavs_launched", "eq9_fleet_size", "sym_batch"):
        assert hasattr(am, name), name
    undocumented = [c.name for c in am.component_objects(descend_into=False) if not c.doc]
    assert undocumented == []


def brute_force_without(rows, uavs, operators, forbidden):
    """Optimum of eqs 3-9 over every row -> UAV assignment that avoids ``forbidden`` (row, UAV) pairs."""
    best = math.inf
    for assign in itertools.product(range(1, uavs + 1), repeat=len(rows)):
        if any(assign[r] == k for r, k in forbidden):
            continue
        worst = 0.0
        for k in range(1, uavs + 1):
            mine = [r for r in range(len(rows)) if assign[r] == k]
            if mine:
                worst = max(worst, best_flight(rows, mine, (0.0, 0.0), SPEED_M_PER_MIN) + eq3_delay(k, operators))
        best = min(best, worst)
    return best


def forbid_row_0_to_uav_1(inst):
    """A researcher's edit: row 0 may not be flown by UAV 1 (its twin symmetry no longer holds)."""
    inst.sym_batch.deactivate()
    inst.no_row_0_for_uav_1 = pyo.Constraint(expr=inst.z[0, 1] == 0)


@pytest.mark.parametrize("seed, operators", [(11, 1), (12, 2), (13, 2)])
def test_an_edited_constraint_is_obeyed_and_its_optimum_is_brute_force(seed, operators):
    """Row 0 forbidden to UAV 1: the plan is valid, UAV 1 avoids row 0, the optimum is brute force's."""
    g, rows = tiny_graph(seed, 4, 2, operators)
    res, _, plan = solve_rows(g, edit=forbid_row_0_to_uav_1)
    assert res.status == "optimal"
    assert plan_problems(plan, g) == []
    assert 0 not in plan.uavs[0].rows
    assert plan.makespan_min == pytest.approx(brute_force_without(rows, 2, operators, [(0, 1)]), abs=1e-6)
    assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-9


def test_warm_start_sets_a_feasible_start_and_the_cutoff():
    """A DP plan is a feasible start: T_upper becomes its makespan and the proof still ends at it."""
    g, _ = tiny_graph(21, 5, 3, 2)
    best = solve_exact(g)
    inst = load_model(str(ROWS_MODEL)).create_instance(rowmodel.pyomo_data(g))
    assert rowmodel.warm_start(inst, g, best.sequences())
    assert pyo.value(inst.T) == pytest.approx(best.makespan_min)
    assert best.makespan_min <= pyo.value(inst.T_upper) <= best.makespan_min * (1 + 1e-5)
    res = solve(inst, SOLVER, warm_start=True)
    assert res.status == "optimal" and res.objective == pytest.approx(best.makespan_min, abs=1e-6)


def test_warm_start_that_breaks_an_edit_sets_no_cutoff():
    """A plan that an edited model forbids is reported infeasible and leaves T_upper alone."""
    g, _ = tiny_graph(22, 4, 2, 1)
    best = solve_exact(g)
    inst = load_model(str(ROWS_MODEL)).create_instance(rowmodel.pyomo_data(g))
    owner = next(u.uav for u in best.uavs if 0 in u.rows)
    inst.no_row_0 = pyo.Constraint(expr=inst.z[0, owner] == 0)
    before = pyo.value(inst.T_upper)
    assert not rowmodel.warm_start(inst, g, best.sequences())
    assert pyo.value(inst.T_upper) == before


def test_routes_refuse_a_solution_that_is_not_whole_row_routes():
    """A row owned by a UAV that never leaves the launch point, or a loop, is a ValueError with a reason."""
    g, _ = tiny_graph(23, 3, 2, 1)
    inst = load_model(str(ROWS_MODEL)).create_instance(rowmodel.pyomo_data(g))
    rowmodel.warm_start(inst, g, [[(0, False), (1, False), (2, False)], []])
    inst.z[2, 1].set_value(0)
    inst.z[2, 2].set_value(1)
    with pytest.raises(ValueError, match="UAV 1 reaches row 2"):
        rowmodel.routes(inst, g)
    rowmodel.warm_start(inst, g, [[(0, False)], [(1, False), (2, False)]])
    for (i, j, k), var in inst.x.items():  # UAV 2: rows 1 and 2 closed on themselves
        var.set_value(1 if k == 2 and (i, j) in ((3, 5), (4, 6)) else (var.value if k == 1 else 0))
    with pytest.raises(ValueError, match="launch point"):
        rowmodel.routes(inst, g)


def test_times_that_differ_by_direction_are_refused():
    """A wind makes times direction-dependent: pyomo_data refuses and names the printed model."""
    from cppmodel.graph import build_graph

    g = build_graph((0.0, 0.0), [((100.0, 0.0), (900.0, 0.0)), ((100.0, 150.0), (900.0, 150.0))],
                    speeds_m_per_s=[12.5, 12.5], setup_time_min=2.0, operators=1, wind_m_per_s=(4.0, 0.0))
    with pytest.raises(ValueError, match="models/coverage.py"):
        rowmodel.pyomo_data(g)


@pytest.mark.parametrize("seed, n_rows, uavs, operators, rows, rev, counts, cap", [
    (31, 5, 2, 1, (3,), (True,), (1,), 3), (32, 5, 3, 2, (4, 0), (False, True), (1, 1), 3),
    (33, 6, 3, 1, (5, 2, 1), (True, False, False), (2, 1, 1), 3), (34, 4, 2, 2, (1, 3), (False, False), (1, 1), 1)])
def test_priority_rows_optimum_is_priority_exact(seed, n_rows, uavs, operators, rows, rev, counts, cap):
    """Targets first at row level: the proven optimum is priority-exact's and every UAV flies its targets first."""
    g, _ = tiny_graph(seed, n_rows, uavs, operators)
    prio = PriorityRows(rows, rev, counts, cap)
    res, _, plan = solve_rows(g, data=rowmodel.priority_data(g, prio), model=PRIORITY_MODEL)
    assert res.status == "optimal"
    assert plan.makespan_min == pytest.approx(solve_exact(g, prio=prio).makespan_min, abs=1e-6)
    assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []


@pytest.mark.skipif(shutil.which("pyomo") is None, reason="the pyomo command is not installed")
@pytest.mark.parametrize("model", ["coverage_rows", "priority_rows"])
def test_pyomo_solve_on_a_written_dat(tmp_path, model):
    """`pyomo solve models/<model>.py DATA.dat --solver=highs` proves the DP's optimum on a .dat from pyomo_data."""
    g, _ = tiny_graph(41, 4, 2, 2)
    prio = PriorityRows((2,), (False,), (1,), 3)
    data = rowmodel.pyomo_data(g) if model == "coverage_rows" else rowmodel.priority_data(g, prio)
    dat = tmp_path / "rows.dat"
    dat.write_text(dat_text(data, "cppmodel row-model data: node 0 = launch point, (2r+1, 2r+2) = row r's ends"))
    res = subprocess.run(["pyomo", "solve", str(ROOT / "models" / f"{model}.py"), str(dat), "--solver=highs",
                          "--json", "--save-results=results.json"], capture_output=True, text=True, cwd=tmp_path,
                         timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["Solver"][0]["Termination condition"] == "optimal"
    best = solve_exact(g, prio=None if model == "coverage_rows" else prio).makespan_min
    assert results["Problem"][0]["Upper bound"] == pytest.approx(best, abs=1e-6)
    assert results["Problem"][0]["Lower bound"] == pytest.approx(best, abs=1e-6)


FORBID_EDIT = "\nmodel.no_row_0_for_uav_1 = pyo.Constraint(rule=lambda m: m.z[0, 1] == 0, doc='an edit')\n"


def edited_rows_model(tmp_path, edit=FORBID_EDIT):
    """A researcher's copy of models/coverage_rows.py with ``edit`` appended."""
    path = tmp_path / "my_rows.py"
    path.write_text(ROWS_MODEL.read_text() + edit)
    return path


def test_a_model_file_of_your_own_runs_without_sym_batch(tmp_path):
    """Row 0 forbidden to UAV 1 of a twin batch: with sym_batch the edit is infeasible; cppmodel deactivates
    it for a model file of your own, says so, and proves brute force's optimum (of the edit: the plan
    is feasible for eqs 3-9, and the solver's optimal status and bound are in stats)."""
    from cppmodel.methods.milp import solve_milp

    g, rows = tiny_graph(12, 4, 2, 2)
    path = edited_rows_model(tmp_path)
    kept = solve_milp(g, SOLVER, model=str(path), symmetry=True)
    assert kept.status == "no_solution" and kept.stats["own_model_status"] == "infeasible"
    assert kept.stats["sym_batch"] == "active"
    lines = []
    plan = solve_milp(g, SOLVER, model=str(path), say=lines.append)
    assert plan.stats["own_model_status"] == "optimal" and plan.stats["sym_batch"] == "deactivated"
    assert plan.status == "feasible" and plan.bound_min is None  # the edit's optimum, not eqs 3-9's
    assert "sym_batch deactivated" in plan.message and any("sym_batch deactivated" in s for s in lines)
    assert plan.makespan_min == pytest.approx(brute_force_without(rows, 2, 2, [(0, 1)]), abs=1e-6)


@pytest.mark.parametrize("model, symmetry, state", [("coverage_rows", "auto", "active"),
                                                    (str(ROWS_MODEL), "auto", "active"),
                                                    ("coverage_rows", False, "deactivated"),
                                                    ("copy", True, "active"), ("copy", "auto", "deactivated")])
def test_shipped_models_keep_sym_batch(tmp_path, model, symmetry, state):
    """The shipped model, by name or by its file, keeps sym_batch; a copy loses it unless symmetry = true."""
    from cppmodel.methods.milp import solve_milp

    g, _ = tiny_graph(13, 3, 2, 2)
    model = str(edited_rows_model(tmp_path, "")) if model == "copy" else model
    plan = solve_milp(g, SOLVER, model=model, symmetry=symmetry)
    assert plan.stats.get("own_model_status", plan.status) == "optimal" and plan.stats["sym_batch"] == state
    assert ("sym_batch deactivated" in plan.message) == (state == "deactivated")


def test_wind_is_refused_with_one_sentence_naming_the_instance():
    """The row models with direction-dependent times: InputError naming the instance and --model coverage."""
    from cppmodel.errors import InputError
    from cppmodel.graph import build_graph
    from cppmodel.methods.milp import solve_milp
    from cppmodel.plans.targets import PriorityRows

    g = build_graph((0.0, 0.0), [((100.0, 0.0), (900.0, 0.0)), ((100.0, 150.0), (900.0, 150.0))],
                    speeds_m_per_s=[12.5, 12.5], setup_time_min=2.0, operators=1, wind_m_per_s=(4.0, 0.0))
    with pytest.raises(InputError, match=r"^windy isle: .*same both ways.*use --model coverage") as exc:
        solve_milp(g, SOLVER, instance="windy isle", model="coverage_rows")
    assert str(exc.value).count(". ") == 0 and str(exc.value).endswith(".")
    with pytest.raises(InputError, match="windy isle: .*use solve --method priority-exact"):
        solve_milp(g, SOLVER, instance="windy isle", model="priority_rows", prio=PriorityRows((1,), (False,), (1,), 3))
    assert solve_milp(g, SOLVER, instance="windy isle", model="coverage").status == "optimal"
    with pytest.raises(InputError, match=r"^isle.toml: key 'wind': the row model"):  # given the file, it names it
        solve_milp(g, SOLVER, instance="windy isle", model="coverage_rows", path="isle.toml")
