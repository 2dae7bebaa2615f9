"""Tests for cppmodel.methods.exact: the DP's optimum equals brute force over eqs 3-9 (and targets first)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import (SPEED_M_PER_MIN, brute_force_makespan, convex_polygons, eq3_time, graph_of,
                      make_instance, min_width_brute, random_rows, rows_instance)
from cppmodel.plans.checker import check_plan, plan_problems
from cppmodel.config import Config, SolverConfig
from cppmodel.methods.priority import solve_priority
from cppmodel.methods.exact import solve_exact
from cppmodel.plans.targets import PriorityRows
from cppmodel.area.geometry import generate_rows
from cppmodel.pipeline import graph_of as build_graph
from cppmodel.plans.targets import priority_rows, targets_first_ok

SEEDS = range(40)
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def fleet_for(rng):
    """A random tiny fleet: 1-3 UAVs, 1-2 operators."""
    return int(rng.integers(1, 4)), int(rng.integers(1, 3))


def random_prio(rng, n_rows, cap=3):
    """1-3 distinct target rows in random priority order, random entry ends, one target each."""
    n = int(rng.integers(1, min(3, n_rows) + 1))
    rows = tuple(int(r) for r in rng.choice(n_rows, n, replace=False))
    rev = tuple(bool(v) for v in rng.integers(0, 2, n))
    return PriorityRows(rows, rev, (1,) * n, cap)


def assert_times_from_coordinates(plan, inst):
    """Every UAV's time recomputed from its route with eq 3 equals the reported one."""
    o = inst.fleet.operators
    for u in plan.uavs:
        v = inst.fleet.speeds_m_per_s[u.uav - 1] * 60.0
        expect = eq3_time(u.route[1:-1], inst.launch, u.uav, o, speed_m_per_min=v,
                          setup=inst.fleet.setup_time_min)
        assert u.time_min == pytest.approx(expect, abs=1e-9)
    assert plan.makespan_min == pytest.approx(max(u.time_min for u in plan.uavs), abs=1e-12)


# ---------------------------------------------------------------- eqs 3-9

@pytest.mark.parametrize("seed", SEEDS)
def test_exact_equals_brute_force_on_random_rows(seed):
    """On 2-5 random rows, 1-3 UAVs and 1-2 operators the DP's optimum is brute force's minimum."""
    rng = np.random.default_rng(seed)
    rows = random_rows(rng, int(rng.integers(2, 6)))
    m, o = fleet_for(rng)
    launch = tuple(map(float, rng.uniform(-500, 500, 2)))
    inst = rows_instance(rows, uavs=m, operators=o, launch=launch)
    plan = solve_exact(graph_of(inst))
    assert plan.status == "optimal" and plan.gap <= 1e-12  # DP value vs re-summed route: float noise only
    assert plan.bound_min == pytest.approx(plan.makespan_min, abs=1e-9)
    assert plan.makespan_min == pytest.approx(brute_force_makespan(rows, m, o, launch=launch), abs=1e-6)
    check_plan(plan, graph_of(inst))
    assert_times_from_coordinates(plan, inst)


@pytest.mark.parametrize("seed", range(12))
def test_exact_equals_brute_force_in_wind(seed):
    """In wind, with 2-3 UAVs of mixed airspeeds, the DP's optimum is brute force's minimum, every
    leg timed by bisection on the wind triangle (the bound tests trust exact in wind)."""
    from cppmodel.graph import Graph

    rng = np.random.default_rng(100 + seed)
    rows = random_rows(rng, int(rng.integers(3, 6)))
    m, o = int(rng.integers(2, 4)), int(rng.integers(1, 3))
    launch = tuple(map(float, rng.uniform(-500, 500, 2)))
    g0 = graph_of(rows_instance(rows, uavs=m, operators=o, launch=launch))
    speeds = [float(v) for v in g0.airspeed * rng.uniform(0.7, 1.4, m)]
    wind = tuple(float(w) for w in rng.uniform(-0.4, 0.4, 2) * min(speeds))
    g = Graph(g0.points, np.asarray(speeds), g0.setup_time_min, g0.operators, None, wind)
    plan = solve_exact(g)
    assert plan.status == "optimal"
    want = brute_force_makespan(rows, m, o, launch=launch, speed=speeds, setup=g0.setup_time_min, wind=wind)
    assert plan.makespan_min == pytest.approx(want, rel=1e-9)
    check_plan(plan, g)


@PROPERTY
@given(coords=convex_polygons(), n=st.integers(2, 5), m=st.integers(1, 3), o=st.integers(1, 2),
       launch=st.tuples(st.floats(-1500, 1500), st.floats(-1500, 1500)))
def test_exact_equals_brute_force_on_random_polygons(coords, n, m, o, launch):
    """On the rows of random convex areas (2-5 rows) the DP's optimum is brute force's minimum."""
    h = min_width_brute(coords)
    inst = make_instance({"launch": list(launch), "area": {"polygon": [list(c) for c in coords]},
                          "sensor": {"footprint_m": h / (n - 0.5), "overlap": 0.0},
                          "fleet": {"uavs": m, "operators": o, "setup_time_min": 2.0, "speed_m_per_s": 12.5}})
    s = generate_rows(inst)
    assert len(s.rows) == n
    rows = [(r.start, r.end) for r in s.rows]
    plan = solve_exact(build_graph(inst, s.rows))
    assert plan.makespan_min == pytest.approx(brute_force_makespan(rows, m, o, launch=launch), abs=1e-6)


@pytest.mark.parametrize("seed", range(8))
def test_exact_equals_brute_force_with_per_uav_speeds(seed):
    """With a different speed per UAV the DP still finds brute force's minimum."""
    rng = np.random.default_rng(100 + seed)
    rows = random_rows(rng, int(rng.integers(2, 5)))
    speeds = [float(v) for v in rng.uniform(5.0, 20.0, 2)]
    inst = rows_instance(rows, uavs=2, operators=1, speed=speeds)
    plan = solve_exact(graph_of(inst))
    expect = brute_force_makespan(rows, 2, 1, speed=[v * 60 for v in speeds])
    assert plan.makespan_min == pytest.approx(expect, abs=1e-6)
    assert_times_from_coordinates(plan, inst)


@pytest.mark.parametrize("seed", range(12))
def test_exact_equals_brute_force_under_an_endurance_limit(seed):
    """With a flight-time limit the DP matches brute force: the same optimum, or both infeasible."""
    rng = np.random.default_rng(200 + seed)
    rows = random_rows(rng, int(rng.integers(2, 5)))
    m, o = fleet_for(rng)
    free = solve_exact(graph_of(rows_instance(rows, uavs=m, operators=o)))
    longest = max(u.flight_min for u in free.uavs)
    limit = float(longest * rng.uniform(0.4, 1.1))
    inst = rows_instance(rows, uavs=m, operators=o, max_flight=limit)
    plan = solve_exact(graph_of(inst))
    expect = brute_force_makespan(rows, m, o, max_flight=limit)
    if math.isinf(expect):
        assert plan.status == "infeasible" and "max_flight_time_min" in plan.message
    else:
        assert plan.status == "optimal"
        assert plan.makespan_min == pytest.approx(expect, abs=1e-6)
        assert all(u.flight_min <= limit + 1e-9 for u in plan.uavs)
        assert plan_problems(plan, graph_of(inst)) == []


def test_unused_uavs_are_allowed():
    """One short row and three UAVs: one UAV flies it, the others stay on the ground (no delay)."""
    inst = rows_instance([((100, 0), (200, 0))], uavs=3, operators=1)
    plan = solve_exact(graph_of(inst))
    used = [u for u in plan.uavs if u.used]
    assert len(used) == 1 and used[0].uav == 1
    assert plan.makespan_min == pytest.approx(2.0 + 400.0 / SPEED_M_PER_MIN)
    assert plan.bound_min == pytest.approx(plan.makespan_min)  # idle UAVs add no delay to the optimum
    assert all(u.time_min == 0 and u.launch_delay_min == 0 for u in plan.uavs if not u.used)


def test_endurance_too_short_is_infeasible_with_a_reason():
    """An endurance shorter than any row's round trip gives 'infeasible' and names the row that needs most."""
    inst = rows_instance([((100, 0), (900, 0)), ((100, 150), (900, 150))], max_flight=0.5)
    plan = solve_exact(graph_of(inst))
    assert plan.status == "infeasible" and not plan.has_routes
    assert plan.makespan_min is None
    assert "row 1 alone" in plan.message and "max_flight_time_min = 0.5" in plan.message  # the worst row: farther out


def test_max_rows_guard():
    """More rows than max_rows gives 'no_solution' with advice instead of exhausting memory."""
    rng = np.random.default_rng(7)
    plan = solve_exact(graph_of(rows_instance(random_rows(rng, 5))), max_rows=4)
    assert plan.status == "no_solution" and "max_rows" in plan.message


# ---------------------------------------------------------------- targets first

@pytest.mark.parametrize("seed", SEEDS)
def test_priority_exact_equals_brute_force(seed):
    """Targets first: the DP's optimum is brute force's with each UAV's target rows first, in order."""
    rng = np.random.default_rng(1000 + seed)
    rows = random_rows(rng, int(rng.integers(2, 6)))
    m, o = fleet_for(rng)
    prio = random_prio(rng, len(rows))
    inst = rows_instance(rows, uavs=m, operators=o)
    g = graph_of(inst)
    plan = solve_exact(g, prio=prio)
    expect = brute_force_makespan(rows, m, o, prio=(prio.rows, prio.reversed, prio.counts, prio.max_per_uav))
    assert plan.status == "optimal" and plan.method == "priority-exact"
    assert plan.makespan_min == pytest.approx(expect, abs=1e-6)
    assert plan.bound_min == pytest.approx(plan.makespan_min, abs=1e-9)
    assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-9
    check_plan(plan, g)
    assert targets_first_ok(plan, prio) == []


@pytest.mark.parametrize("seed", range(10))
def test_priority_exact_respects_the_target_cap(seed):
    """With two targets per row and at most three per UAV, no UAV owns two target rows."""
    rng = np.random.default_rng(2000 + seed)
    rows = random_rows(rng, 4)
    prio = PriorityRows((0, 2), (False, True), (2, 2), 3)
    inst = rows_instance(rows, uavs=2, operators=1)
    plan = solve_exact(graph_of(inst), prio=prio)
    expect = brute_force_makespan(rows, 2, 1, prio=(prio.rows, prio.reversed, prio.counts, 3))
    assert plan.makespan_min == pytest.approx(expect, abs=1e-6)
    for u in plan.uavs:
        assert not {0, 2} <= set(u.rows)


def test_priority_exact_infeasible_when_targets_exceed_the_cap():
    """Four targets and a single UAV allowed three: infeasible, with a sentence saying so."""
    inst = rows_instance(random_rows(np.random.default_rng(3), 3), uavs=1)
    plan = solve_exact(graph_of(inst), prio=PriorityRows((0, 1), (False, False), (2, 2), 3))
    assert plan.status == "infeasible" and "targets" in plan.message


@pytest.mark.parametrize("seed", range(20))
def test_decomposition_is_never_below_the_targets_first_optimum(seed):
    """Every 'priority' plan is valid, flies targets first, and is no faster than priority-exact."""
    rng = np.random.default_rng(3000 + seed)
    rows = random_rows(rng, int(rng.integers(2, 6)))
    m, o = fleet_for(rng)
    prio = random_prio(rng, len(rows))
    inst = rows_instance(rows, uavs=m, operators=o)
    g = graph_of(inst)
    cfg = Config(solver=SolverConfig(time_limit_s=20.0))
    plan = solve_priority(g, prio, cfg.solver)
    best = solve_exact(g, prio=prio)
    assert plan.has_routes
    check_plan(plan, g)
    assert targets_first_ok(plan, prio) == []
    assert plan.makespan_min >= best.makespan_min - 1e-9


@PROPERTY
@given(coords=convex_polygons(), n=st.integers(2, 5), m=st.integers(1, 3), o=st.integers(1, 2),
       fx=st.floats(0.05, 0.95), fy=st.floats(0.05, 0.95), rule=st.sampled_from(["paper", "footprint"]))
def test_targets_from_positions_on_random_polygons(coords, n, m, o, fx, fy, rule):
    """A target placed in a random area: priority-exact equals brute force; decomposition is no better."""
    from shapely.geometry import Point, Polygon

    poly = Polygon(coords)
    minx, miny, maxx, maxy = poly.bounds
    p = Point(minx + fx * (maxx - minx), miny + fy * (maxy - miny))
    if not poly.contains(p):
        p = poly.representative_point()
    h = min_width_brute(coords)
    inst = make_instance({"launch": [0.0, 0.0], "area": {"polygon": [list(c) for c in coords]},
                          "sensor": {"footprint_m": h / (n - 0.5), "overlap": 0.0},
                          "fleet": {"uavs": m, "operators": o, "setup_time_min": 2.0, "speed_m_per_s": 12.5},
                          "targets": [{"name": "t", "position": [p.x, p.y], "priority": 1}],
                          "options": {"target_rule": rule}})
    s = generate_rows(inst)
    g = build_graph(inst, s.rows)
    prio = priority_rows(inst, s.rows, rule)
    rows = [(r.start, r.end) for r in s.rows]
    best = solve_exact(g, prio=prio)
    expect = brute_force_makespan(rows, m, o, prio=(prio.rows, prio.reversed, prio.counts, prio.max_per_uav))
    assert best.makespan_min == pytest.approx(expect, abs=1e-6)
    plan = solve_priority(g, prio, SolverConfig(time_limit_s=20.0))
    check_plan(plan, g)
    assert targets_first_ok(plan, prio) == []
    assert plan.makespan_min >= best.makespan_min - 1e-9


def test_an_unused_uav_that_holds_a_launch_turn_is_said_with_what_listing_it_last_gives():
    """Eq 3 numbers the UAVs as the fleet lists them: with speeds [0.5, 15] the slow UAV 1 flies nothing
    yet holds the first turn, so UAV 2 launches at 4 min. The plan says so, with the makespan of the
    same routes were UAV 1 listed last, which is the optimum of the fleet listed [15, 0.5]."""
    from cppmodel.pipeline import run

    rows = [((200.0, 100.0), (1200.0, 100.0)), ((200.0, 250.0), (1200.0, 250.0))]
    slow_first = run(rows_instance(rows, uavs=2, operators=1, setup=2.0, speed=[0.5, 15.0]), "exact").plan
    fast_first = run(rows_instance(rows, uavs=2, operators=1, setup=2.0, speed=[15.0, 0.5]), "exact").plan
    assert not slow_first.uavs[0].used and slow_first.uavs[1].launch_delay_min == pytest.approx(4.0)
    assert "UAV 1 flies nothing but holds its launch turn" in slow_first.message
    assert slow_first.stats["makespan_with_idle_listed_last_min"] == pytest.approx(fast_first.makespan_min, abs=1e-6)
    assert "launch turn" not in fast_first.message and fast_first.makespan_min < slow_first.makespan_min - 1.9
    same = run(rows_instance(rows, uavs=3, operators=1, setup=2.0, speed=12.5), "exact").plan
    assert "launch turn" not in same.message  # one speed: the used UAVs come first
