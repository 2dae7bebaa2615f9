"""Tests for the decomposition at scale: vectorised region times, the DP over cut points, large fleets."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from conftest import INSTANCES
from cppmodel.area.reader import load_instance
from cppmodel.config import Config, SolverConfig
from cppmodel.graph import build_graph
from cppmodel.methods.priority import decomposition_data, solve_priority
from cppmodel.methods.uniform import solve_uniform
from cppmodel.pipeline import run
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.targets import PriorityRows, targets_first_ok
from cppmodel.routing.blockdp import BlockDP, Group
from cppmodel.routing.decompose import region_time
from cppmodel.routing.regions import region_parts
from cppmodel.routing.sweeps import block_table

CFG = SolverConfig(time_limit_s=60.0)


def _graph(rng, R, M, O, wind=(0.0, 0.0), parallel=True, speeds=None):
    """Parallel rows of random lengths (or random segments), launch below the area."""
    if parallel:
        rows = [((float(rng.uniform(0, 300)), 150.0 * i), (float(rng.uniform(1200, 1800)), 150.0 * i))
                for i in range(R)]
    else:
        rows = [(tuple(rng.uniform(-1000, 2000, 2)), tuple(rng.uniform(-1000, 2000, 2))) for _ in range(R)]
    return build_graph((float(rng.uniform(-500, 500)), -300.0), rows, speeds_m_per_s=speeds or [12.5] * M,
                       setup_time_min=2.0, operators=O, wind_m_per_s=wind)


def _prio(rng, R, n_max=5, cap=3):
    """1..n_max distinct target rows, random entry ends, one or two targets each."""
    n = int(rng.integers(1, min(R, n_max) + 1))
    rows = tuple(int(r) for r in rng.choice(R, n, replace=False))
    return PriorityRows(rows, tuple(bool(v) for v in rng.integers(0, 2, n)),
                        tuple(int(c) for c in rng.integers(1, 3, n)), cap)


def _model_status(g, prio):
    """HiGHS's verdict on models/priority.py with the full data (every UAV, every pair)."""
    from cppmodel.methods.milp import load_model
    from cppmodel.modeling.solvers import solve

    data, _ = decomposition_data(g, prio)
    return solve(load_model("priority").create_instance(data), CFG).status


def _assert_valid(plan, g, prio):
    """The plan has routes, passes the checker and flies targets first."""
    assert plan.has_routes, plan.message
    assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []


# ---------------------------------------------------------------- region times

@pytest.mark.parametrize("seed", range(16))
def test_block_table_equals_region_parts(seed):
    """The vectorised table holds, bit for bit, region_parts' eqs 10-11 time of every block (cheaper way)."""
    rng = np.random.default_rng(seed)
    R = int(rng.integers(1, 12))
    wind = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))) if seed % 3 == 0 else (0.0, 0.0)
    g = _graph(rng, R, 2, 1, wind, parallel=seed % 2 == 0, speeds=[12.5, 9.0])
    prio = _prio(rng, R) if seed % 4 else None
    for k in range(2):
        table = block_table(g, k, prio)
        for p in range(R):
            for j in range(R):
                want = region_time(region_parts(g, k, range(p, p + j + 1), prio, None)) if p + j < R else math.inf
                assert table[p, j] == want, (k, p, j)


# ---------------------------------------------------------------- the DP over cut points

def _brute(tables, groups, R):
    """Every cut of the rows into blocks and every injective owner map: the min-max value."""
    uavs = [(g.delay, g.cls) for g in groups for _ in g.uavs]
    best = math.inf
    for cuts in itertools.product((0, 1), repeat=R - 1):
        ends = [i + 1 for i, c in enumerate(cuts) if c] + [R]
        blocks = list(zip([0] + ends[:-1], ends))
        for owners in itertools.permutations(range(len(uavs)), len(blocks)):
            v = max(tables[uavs[o][1]][p, e - p - 1] + uavs[o][0] for (p, e), o in zip(blocks, owners))
            best = min(best, v)
    return best


@pytest.mark.parametrize("seed", range(40))
def test_block_dp_equals_brute_force_on_any_table(seed):
    """On random block times (not monotone, some forbidden), the DP's optimum is brute force's."""
    rng = np.random.default_rng(500 + seed)
    R = int(rng.integers(1, 7))
    tables = {}
    for c in (0, 1):
        t = rng.uniform(1.0, 10.0, (R, R))
        t[rng.random((R, R)) < 0.15] = math.inf
        t[np.arange(R)[:, None] + np.arange(R)[None, :] >= R] = math.inf
        tables[c] = t
    groups = [Group(float(d), int(c), tuple(range(n))) for d, c, n in
              [(0.0, 0, int(rng.integers(1, 3))), (2.0, 1, int(rng.integers(0, 2))), (4.0, 0, 1)] if n]
    expect = _brute(tables, groups, R)
    dp = BlockDP(tables, groups)
    hi = max(float(t[np.isfinite(t)].max(initial=0.0)) for t in tables.values()) + 4.0
    got = dp.solve(hi)
    assert got == expect
    if math.isfinite(got):
        blocks = dp.blocks(got)
        assert [b[0] for b in blocks] == [0] + [b[1] for b in blocks[:-1]] and blocks[-1][1] == R
        assert max(tables[groups[g].cls][p, e - p - 1] + groups[g].delay for p, e, g in blocks) <= got
        used = [g for _, _, g in blocks]
        assert all(used.count(g) <= len(groups[g].uavs) for g in set(used))


@pytest.mark.parametrize("seed", range(30))
def test_dp_path_equals_the_pyomo_model(seed):
    """Where HiGHS proves the model's optimum, the DP over cut points finds the same value; both plans are valid."""
    rng = np.random.default_rng(700 + seed)
    R, M, O = int(rng.integers(2, 9)), int(rng.integers(1, 5)), int(rng.integers(1, 3))
    speeds = [float(v) for v in rng.uniform(8.0, 15.0, M)] if seed % 3 == 0 else None
    g = _graph(rng, R, M, O, parallel=seed % 2 == 0, speeds=speeds)
    prio = _prio(rng, R)
    by_model = solve_priority(g, prio, CFG)
    by_dp = solve_priority(g, prio, CFG, solver_max_rows=0)
    assert by_model.status == by_dp.status and by_dp.stats["decomposition"] == "dp"
    if not by_model.has_routes:          # the DP proved it first; the model agrees
        assert _model_status(g, prio) == "infeasible"
    else:
        assert by_model.stats["decomposition"] == "milp"
        assert by_model.stats["model_status"] == "optimal"
        assert by_dp.stats["model_objective"] == pytest.approx(by_model.stats["model_objective"], abs=1e-6)
        assert by_dp.makespan_min == pytest.approx(by_model.makespan_min, abs=1e-6)
        _assert_valid(by_model, g, prio)
        _assert_valid(by_dp, g, prio)


@pytest.mark.parametrize("seed", range(3))
def test_dp_path_equals_the_model_beyond_held_karp(seed):
    """At 16-22 rows (regions swept boustrophedon) the DP and the model agree."""
    rng = np.random.default_rng(800 + seed)
    g = _graph(rng, int(rng.integers(16, 23)), 3, 2)
    prio = _prio(rng, g.n_rows, n_max=4)
    a, b = solve_priority(g, prio, CFG), solve_priority(g, prio, CFG, solver_max_rows=0)
    assert a.stats["model_status"] == "optimal"
    assert b.stats["model_objective"] == pytest.approx(a.stats["model_objective"], abs=1e-6)


def test_candidate_pairs_keep_the_models_optimum():
    """The model over all UAVs and pairs and the model over those that can beat the incumbent: one optimum."""
    import pyomo.environ as pyo

    from cppmodel.methods.milp import load_model
    from cppmodel.modeling.solvers import solve

    rng = np.random.default_rng(11)
    g = _graph(rng, 7, 4, 2)
    prio = _prio(rng, 7)
    full, _ = decomposition_data(g, prio)
    m = load_model("priority").create_instance(full)
    res = solve(m, CFG)
    assert res.status == "optimal" and len(m.BK) == len(full[None]["B"][None]) * 4
    plan = solve_priority(g, prio, CFG)
    assert plan.stats["model_objective"] == pytest.approx(pyo.value(m.T), abs=1e-6)


def test_a_time_limit_is_said_and_the_plan_is_still_the_models_optimum():
    """Stopped by a tiny time limit: status feasible, limit_hit, a sentence, and the DP's decomposition."""
    rng = np.random.default_rng(3)
    g = _graph(rng, 30, 10, 2)
    prio = _prio(rng, 30, n_max=10)
    plan = solve_priority(g, prio, SolverConfig(time_limit_s=1e-3))
    _assert_valid(plan, g, prio)
    assert plan.status == "feasible" and plan.stats["limit_hit"] is True
    assert "time limit (0.001 s) stopped" in plan.message
    best = solve_priority(g, prio, CFG, solver_max_rows=0)
    assert plan.makespan_min == pytest.approx(best.makespan_min, abs=1e-9)


def test_three_hundred_rows_with_ten_targets():
    """300 rows, 10 targets, 6 UAVs: the DP path gives a valid targets-first plan."""
    rng = np.random.default_rng(4)
    g = _graph(rng, 300, 6, 2)
    prio = _prio(rng, 300, n_max=10)
    plan = solve_priority(g, prio, CFG)
    _assert_valid(plan, g, prio)
    assert plan.stats["decomposition"] == "dp" and not plan.stats["restricted"]


# ---------------------------------------------------------------- large fleets

def _no_row_after_an_idle_uav(plan):
    """No UAV flies while an earlier one (same speeds here) stays on the ground."""
    used = [u.used for u in plan.uavs]
    return all(used[:i].count(False) == 0 for i, u in enumerate(used) if u)


@pytest.mark.parametrize("operators", [1, 2])
@pytest.mark.parametrize("name", ["hongxiu", "dunqian_shazhou"])
def test_a_thousand_uavs_on_five_rows(name, operators):
    """1,000 UAVs on a 5-row island: the plan of the first five, near priority-exact, no limit hit, no late UAV flies."""
    inst = load_instance(INSTANCES / f"{name}.toml")
    big = run(inst.with_fleet(1000, operators), "priority", Config()).plan
    small = run(inst.with_fleet(5, operators), "priority", Config()).plan
    best = run(inst.with_fleet(1000, operators), "priority-exact", Config()).plan
    assert big.status == "feasible" and big.stats["limit_hit"] is False
    assert big.makespan_min == pytest.approx(small.makespan_min, abs=1e-9)
    assert best.makespan_min - 1e-9 <= big.makespan_min <= 1.25 * best.makespan_min
    assert big.stats["uavs_in_model"] <= 10          # of 1,000: the rest launch too late to matter
    assert _no_row_after_an_idle_uav(big) and _no_row_after_an_idle_uav(best)


def test_idle_uavs_take_regions_of_later_ones():
    """A region owned by a later UAV moves to an earlier idle one of the same kind (no time grows)."""
    from cppmodel.routing.decompose import class_tables, no_idle_before

    rng = np.random.default_rng(9)
    g = _graph(rng, 6, 6, 1)
    tables = class_tables(g, None, 14, {0})
    moved = no_idle_before(g, tables, [(0, 3, 4), (3, 6, 1)])
    assert sorted(k for _, _, k in moved) == [0, 1]


@pytest.mark.parametrize("uavs, operators", [(1000, 1), (6, 3), (7, 1)])
def test_uniform_never_leaves_an_earlier_uav_idle(uavs, operators):
    """Uniform blocks go to the first UAVs, whatever the fleet size."""
    rng = np.random.default_rng(uavs)
    g = _graph(rng, 5, uavs, operators)
    plan = solve_uniform(g)
    assert plan_problems(plan, g) == [] and _no_row_after_an_idle_uav(plan)
