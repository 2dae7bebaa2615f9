"""The heuristic baselines ``aco`` and ``gd`` and the split DP they share."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import MultiPoint, Polygon

from conftest import eq3_time
from cppmodel.methods.aco import AcoParams, solve_aco
from cppmodel.plans.checker import check_plan
from cppmodel.errors import InputError
from cppmodel.methods.exact import solve_exact
from cppmodel.plans.targets import PriorityRows
from cppmodel.methods.gd import GdParams, solve_gd
from cppmodel.area.geometry import generate_rows, min_width_direction
from cppmodel.graph import Graph
from cppmodel.pipeline import graph_of as build_graph
from cppmodel.area.reader import load_instance, parse_instance
from cppmodel.plans.plan import make_plan
from cppmodel.routing.codes import decode, encode, makespan, route_flight
from cppmodel.routing.heads import head_arrays
from cppmodel.routing.split import best_split, piece_costs, split_makespans
from cppmodel.tables import Table

ROOT = Path(__file__).resolve().parents[2]
FAST_ACO = AcoParams(ants=16, iterations=60)
FAST_GD = GdParams(restarts=5)
SOLVERS = {
    "aco": lambda g, **kw: solve_aco(g, params=FAST_ACO, **kw),
    "gd": lambda g, **kw: solve_gd(g, params=FAST_GD, **kw),
}
# (seed, rows, uavs, operators): 3-7 rows, 1-3 UAVs, 1-2 operators
SMALL = [(0, 3, 1, 1), (1, 4, 2, 1), (2, 5, 2, 2), (3, 6, 3, 2), (4, 7, 3, 1), (5, 7, 2, 1)]


def random_graph(seed: int, n_rows: int, uavs: int, operators: int,
                 limit: float | None = None) -> Graph:
    """A seeded random convex area cut into exactly ``n_rows`` rows."""
    rng = np.random.default_rng(seed)
    hull = MultiPoint([tuple(p) for p in rng.uniform(0, 1500, size=(8, 2))]).convex_hull
    ring = [[float(x), float(y)] for x, y in np.asarray(hull.exterior.coords)[:-1]]
    _, h_min = min_width_direction(Polygon(ring))
    fleet = {"uavs": uavs, "operators": operators, "setup_time_min": 2.0, "speed_m_per_s": 10.0}
    if limit is not None:
        fleet["max_flight_time_min"] = limit
    data = {"name": f"random-{seed}", "launch": [float(v) for v in rng.uniform(-300, 1800, 2)],
            "area": {"polygon": ring}, "fleet": fleet,
            "sensor": {"footprint_m": h_min / n_rows * 1.0001, "overlap": 0.0}}
    inst = parse_instance(data)
    rows = generate_rows(inst).rows
    assert len(rows) == n_rows
    return build_graph(inst, rows)


def printed_jinghong(uavs: int, operators: int) -> Graph:
    """The printed Jinghong rows with another fleet."""
    inst = load_instance(ROOT / "instances/printed/jinghong_printed.toml").with_fleet(uavs, operators)
    return build_graph(inst, generate_rows(inst).rows)


def assert_targets_first(plan, prio: PriorityRows) -> None:
    """Each UAV flies its target rows first, in priority order and direction, within the cap."""
    for u in plan.uavs:
        mine = [i for i, r in enumerate(prio.rows) if r in u.rows]
        head = list(zip(u.rows, u.reversed))[:len(mine)]
        assert head == [(prio.rows[i], prio.reversed[i]) for i in mine]
        if prio.max_per_uav is not None:
            assert sum(prio.counts[i] for i in mine) <= prio.max_per_uav


def brute_split(graph: Graph, giant: list[int], heads: list[list[int]]) -> float:
    """Min-max over every choice of cut points, times from :func:`route_flight`."""
    M, L, lim = graph.uavs, len(giant), graph.max_flight_time_min
    best = np.inf
    for cuts in itertools.combinations_with_replacement(range(L + 1), M - 1):
        bounds = (0, *cuts, L)
        worst = 0.0
        for k in range(M):
            seq = decode(heads[k] + giant[bounds[k]:bounds[k + 1]])
            fl = route_flight(graph, k, seq)
            if lim is not None and fl > lim + 1e-9:
                worst = np.inf
            elif seq:
                worst = max(worst, fl + graph.delay(k + 1))
        best = min(best, worst)
    return best


# ---------------------------------------------------------------------------- split
@pytest.mark.parametrize("seed,rows,uavs,ops,limit,heads", [
    (10, 3, 1, 1, None, False), (11, 4, 2, 1, None, False), (12, 4, 3, 2, None, False),
    (13, 5, 3, 1, None, True), (14, 4, 2, 2, 7.0, False), (15, 5, 3, 2, 8.0, True)])
def test_split_matches_brute_force(seed, rows, uavs, ops, limit, heads):
    """The split DP equals brute force over all cut points, with heads and flight limits."""
    g = random_graph(seed, rows, uavs, ops, limit)
    rng = np.random.default_rng(seed)
    for _ in range(6):
        perm = rng.permutation(rows)
        codes = [int(2 * r + rng.integers(2)) for r in perm]
        hd = [[] for _ in range(uavs)]
        if heads:
            hd[int(rng.integers(uavs))] = codes[:1]
            codes = codes[1:]
        want = brute_split(g, codes, hd)
        hf, he, hu = (a[None] for a in head_arrays(g, hd))
        got = float(split_makespans(piece_costs(g, np.array([codes], dtype=int), hf, he, hu))[0])
        sp = best_split(g, codes, hd)
        assert got == pytest.approx(want, abs=1e-9) or (np.isinf(got) and np.isinf(want))
        assert sp.makespan == pytest.approx(got, abs=1e-12) or np.isinf(got)
        if np.isfinite(got):
            assert makespan(g, [decode(r) for r in sp.routes]) == pytest.approx(want, abs=1e-9)


def test_split_over_limit_is_infeasible():
    """A flight limit below any single row makes every split infeasible."""
    g = random_graph(3, 4, 2, 1, limit=0.01)
    sp = best_split(g, [0, 2, 4, 6])
    assert np.isinf(sp.makespan) and sp.routes == ()


def test_route_flight_and_makespan_match_the_coordinates():
    """``route_flight``, ``makespan`` and the plan's times equal eq 3 recomputed from the rows' ends
    (launch -> each row's entry -> its exit -> ... -> launch at 600 m/min, plus t_s ceil(k/O))."""
    g = random_graph(7, 5, 3, 2)
    seqs = [[(0, False), (2, True)], [], [(4, True), (1, False), (3, False)]]
    launch = tuple(g.points[0])
    plan = make_plan(g, seqs, instance="t", method="t")
    times = []
    for k, seq in enumerate(seqs, start=1):
        pts = [p for r, rev in seq for p in ((tuple(g.points[2 + 2 * r]), tuple(g.points[1 + 2 * r])) if rev
                                               else (tuple(g.points[1 + 2 * r]), tuple(g.points[2 + 2 * r])))]
        t = eq3_time(pts, launch, k, 2, speed_m_per_min=600.0, setup=2.0)
        times.append(t)
        assert route_flight(g, k - 1, seq) == pytest.approx(t - (2.0 * ((k + 1) // 2) if seq else 0.0), abs=1e-9)
        assert plan.uavs[k - 1].time_min == pytest.approx(t, abs=1e-9)
    assert makespan(g, seqs) == pytest.approx(max(times), abs=1e-9)
    assert plan.makespan_min == pytest.approx(max(times), abs=1e-9)
    assert decode(encode(seqs[2])) == seqs[2]


# ---------------------------------------------------------------------------- solvers
@pytest.mark.parametrize("name", SOLVERS)
@pytest.mark.parametrize("seed,rows,uavs,ops", SMALL)
def test_plan_valid_and_not_below_exact(name, seed, rows, uavs, ops):
    """Every plan passes the checker and is no better than the proven optimum."""
    g = random_graph(seed, rows, uavs, ops)
    plan = check_plan(SOLVERS[name](g, seed=seed), g)
    assert plan.status == "feasible" and plan.solver == name and plan.bound_min is None
    assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-9
    assert {"iterations", "evaluations", "seed"} <= set(plan.stats) and plan.solve_seconds > 0


@pytest.mark.parametrize("name", SOLVERS)
def test_same_seed_same_plan(name):
    """The same seed gives the identical plan; other seeds still give valid plans."""
    g = random_graph(21, 7, 3, 2)
    a, b = SOLVERS[name](g, seed=5), SOLVERS[name](g, seed=5)
    assert a.sequences() == b.sequences() and a.makespan_min == b.makespan_min
    for s in (6, 7):
        check_plan(SOLVERS[name](g, seed=s), g)


@pytest.mark.parametrize("solve", [solve_aco, solve_gd], ids=["aco", "gd"])
@pytest.mark.parametrize("uavs,ops", [(2, 1), (3, 2)])
def test_printed_jinghong_within_10_percent(solve, uavs, ops):
    """With default params both baselines are within 10 % of exact on printed Jinghong."""
    g = printed_jinghong(uavs, ops)
    plan = check_plan(solve(g, instance="jinghong_printed"), g)
    best = solve_exact(g).makespan_min
    assert best - 1e-9 <= plan.makespan_min <= 1.10 * best


@pytest.mark.parametrize("name", SOLVERS)
@pytest.mark.parametrize("seed,rows,uavs,ops,targets", [
    (30, 5, 2, 1, ((3, True, 1),)), (31, 6, 3, 2, ((0, False, 2), (4, True, 2))),
    (32, 7, 2, 1, ((6, False, 1), (2, True, 1))), (33, 4, 1, 1, ((1, True, 3),))])
def test_targets_first(name, seed, rows, uavs, ops, targets):
    """With targets the invariant holds and the plan is no better than the priority optimum."""
    g = random_graph(seed, rows, uavs, ops)
    prio = PriorityRows(*(tuple(x) for x in zip(*targets)), max_per_uav=3)
    plan = check_plan(SOLVERS[name](g, prio=prio, seed=seed), g)
    assert_targets_first(plan, prio)
    assert plan.makespan_min >= solve_exact(g, prio=prio).makespan_min - 1e-9


@pytest.mark.parametrize("name", SOLVERS)
def test_target_cap_splits_targets(name):
    """Two targets of 2 each with ``max_per_uav = 3`` go to two different UAVs."""
    g = printed_jinghong(3, 2)
    prio = PriorityRows((7, 2), (False, True), (2, 2), 3)
    plan = check_plan(SOLVERS[name](g, prio=prio), g)
    assert_targets_first(plan, prio)
    owners = [k for k, u in enumerate(plan.uavs) for r in u.rows if r in prio.rows]
    assert len(set(owners)) == 2


@pytest.mark.parametrize("name", SOLVERS)
def test_too_many_targets_no_solution(name):
    """Targets that no assignment can fit under the cap give ``no_solution``."""
    g = random_graph(34, 4, 1, 1)
    plan = SOLVERS[name](g, prio=PriorityRows((0, 2), (False, False), (2, 2), 3))
    assert plan.status == "no_solution" and plan.message.endswith(".")


@pytest.mark.parametrize("name", SOLVERS)
def test_flight_limit_kept(name):
    """A binding but feasible flight limit is kept and the plan stays above the optimum."""
    g0 = random_graph(40, 6, 3, 2)
    free = solve_exact(g0)
    lim = 0.99 * max(u.flight_min for u in free.uavs)
    g = dataclasses.replace(g0, max_flight_time_min=lim)
    best = solve_exact(g)
    assert best.has_routes and best.makespan_min > free.makespan_min + 1e-6  # it binds
    plan = check_plan(SOLVERS[name](g, seed=1), g)
    assert plan.makespan_min >= best.makespan_min - 1e-9
    assert all(u.flight_min <= lim + 1e-6 for u in plan.uavs)


@pytest.mark.parametrize("name", SOLVERS)
def test_impossible_flight_limit_no_solution(name):
    """A flight limit that no split keeps gives ``no_solution`` with a sentence."""
    g = random_graph(41, 5, 2, 1, limit=0.5)
    plan = SOLVERS[name](g)
    assert plan.status == "no_solution" and not plan.has_routes
    assert "max_flight_time_min" in plan.message and plan.message.endswith(".")


# ---------------------------------------------------------------------------- params
def from_table(cls, d, section):
    """Params from a config table, as the registry builds them."""
    return Table(d, "<config>", f"{section}.", "config key").dataclass(cls)


@pytest.mark.parametrize("cls,section", [(AcoParams, "aco"), (GdParams, "gd")])
def test_unknown_params_key_rejected(cls, section):
    """An unknown config key raises InputError naming it and the allowed keys."""
    with pytest.raises(InputError, match=rf"config key '{section}\.bogus' is not known; allowed: "):
        from_table(cls, {"bogus": 1}, section)


@pytest.mark.parametrize("cls,d", [(AcoParams, {"rho": 0.0}), (AcoParams, {"ants": 2.5}),
                                   (GdParams, {"restarts": 0}), (GdParams, {"time_limit_s": "x"})])
def test_bad_params_value_rejected(cls, d):
    """An out-of-range or mistyped value raises InputError."""
    with pytest.raises(InputError, match="config key"):
        from_table(cls, d, "x")


def test_params_from_dict_known_keys():
    """Known keys are taken as given; the others keep their defaults."""
    p = from_table(AcoParams, {"ants": 8, "beta": 2}, "aco")
    assert p.ants == 8 and p.beta == 2.0 and p.rho == AcoParams().rho
    assert from_table(GdParams, {"restarts": 3}, "gd").restarts == 3


@pytest.mark.parametrize("method", ["gd", "aco", "uniform", "priority", "gd-priority"])
def test_heuristic_plans_report_the_proven_bound(method):
    """Through the pipeline, a heuristic plan's bound is the DP's optimum of the same problem, its gap from it."""
    from cppmodel.config import Config
    from cppmodel.methods.registry import get
    from cppmodel.pipeline import run
    from cppmodel.plans.targets import priority_rows

    inst = load_instance(ROOT / "instances" / "hongxiu.toml").with_fleet(2, 1)
    cfg = Config(sections={"aco": {"iterations": 20, "ants": 8}})
    r = run(inst, method, cfg)
    prio = priority_rows(inst, r.sweep.rows, r.rule) if get(method).needs_targets else None
    best = solve_exact(r.graph, prio=prio).makespan_min
    assert r.plan.status == "feasible"
    assert r.plan.bound_min == pytest.approx(best)
    assert r.plan.gap == pytest.approx((r.plan.makespan_min - best) / r.plan.makespan_min, abs=1e-12)


@pytest.mark.parametrize("alpha, beta", [(1.0, 200.0), (1.0, 1e6), (1e300, 3.0), (0.0, 0.0)])
def test_aco_extreme_weights_still_give_valid_plans(alpha, beta):
    """tau^alpha eta^beta over- or underflows for large exponents: the draws work on scaled logs, so
    every ant still builds a whole plan (beta = 200 once flew row 0 eight times)."""
    g = random_graph(3, 7, 2, 1)
    plan = check_plan(solve_aco(g, seed=1, params=AcoParams(alpha=alpha, beta=beta, ants=8, iterations=5)), g)
    assert plan.status == "feasible"
    assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-9
