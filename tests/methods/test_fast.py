"""``--method fast``: optimal on small areas, valid, reproducible, targets first, limits kept, any size."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import graph_of, random_rows, rows_instance
from conftest import parallel_rows as _parallel_rows
from cppmodel.graph import Graph
from cppmodel.methods.exact import solve_exact
from cppmodel.methods.fast import FastParams, solve_fast
from cppmodel.methods.serpentine import solve_serpentine
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.targets import PriorityRows, targets_first_ok
from cppmodel.routing.arcs import Arcs, row_neighbours
from cppmodel.search import moves as mv
from cppmodel.search.blocks import best_blocks, boustrophedons
from cppmodel.search.routes import Routes

QUICK = FastParams(iterations=60)


def parallel_rows(rng: np.random.Generator, n: int) -> list:
    """Longer rows than the bounds tests' and wider cuts (:func:`conftest.parallel_rows`)."""
    return _parallel_rows(rng, n, min_len=600.0, gap=150.0, margin=(200.0, 300.0))


def small_graph(seed: int) -> Graph:
    """A seeded instance of 4-9 rows (parallel or random segments), 1-4 UAVs, 1-2 operators."""
    rng = np.random.default_rng(seed)
    n, uavs, ops = int(rng.integers(4, 10)), int(rng.integers(1, 5)), int(rng.integers(1, 3))
    rows = parallel_rows(rng, n) if seed % 2 == 0 else random_rows(rng, n)
    return graph_of(rows_instance(rows, uavs=uavs, operators=ops, launch=tuple(rng.uniform(-500, 1500, 2))))


def windy(g: Graph, seed: int) -> Graph:
    """The same rows with mixed airspeeds and a wind."""
    rng = np.random.default_rng(seed)
    v = g.airspeed * rng.uniform(0.8, 1.25, g.uavs)
    return Graph(g.points, v, g.setup_time_min, g.operators, g.max_flight_time_min,
                 tuple(float(w) for w in rng.uniform(-0.3, 0.3, 2) * float(v.min())))


def test_within_two_percent_of_the_optimum():
    """On 30 small random instances fast is within 2 % of exact's optimum (and at it on average)."""
    gaps = []
    for seed in range(30):
        g = small_graph(seed)
        plan = solve_fast(g, params=QUICK, seed=seed)
        assert plan_problems(plan, g) == []
        gaps.append(plan.makespan_min / solve_exact(g).makespan_min - 1)
    gaps = np.array(gaps)
    assert gaps.min() >= -1e-9
    assert gaps.max() <= 0.02, f"gaps: {np.round(np.sort(gaps)[-5:] * 100, 3)} %"
    assert gaps.mean() <= 0.002


@pytest.mark.parametrize("seed", [3, 8])
def test_wind_and_mixed_speeds_valid_and_near_optimal(seed):
    """Under wind with UAVs of different speeds, the plan is valid and within 2 % of the optimum."""
    g = windy(small_graph(seed), seed)
    plan = solve_fast(g, params=QUICK, seed=seed)
    assert plan_problems(plan, g) == []
    assert plan.makespan_min <= 1.02 * solve_exact(g).makespan_min


def test_never_worse_than_serpentine():
    """The block cut contains the serpentine split, so fast never loses to it."""
    rng = np.random.default_rng(5)
    g = graph_of(rows_instance(parallel_rows(rng, 40), uavs=5, operators=2, launch=(-300.0, -300.0)))
    assert solve_fast(g, params=QUICK).makespan_min <= solve_serpentine(g).makespan_min + 1e-9


def test_same_seed_same_plan():
    """A seed fixes the plan; the wall clock does not enter."""
    g = small_graph(12)
    a, b = (solve_fast(g, params=QUICK, seed=7) for _ in range(2))
    assert a.sequences() == b.sequences() and a.stats["iterations"] == b.stats["iterations"]
    assert a.message == ""


def test_targets_first_respected():
    """With targets, owners fly their target rows first, in priority order and entry, at most 3 targets each."""
    for seed in (20, 22, 24):
        g = small_graph(seed)
        rows = tuple(range(0, min(g.n_rows, 6), 2))
        prio = PriorityRows(rows, tuple(bool(r % 4) for r in rows), (1, 2, 1)[:len(rows)], 3)
        plan = solve_fast(g, prio=prio, params=QUICK, seed=seed)
        assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []
        for u in plan.uavs:
            assert sum(prio.counts[rows.index(r)] for r in u.rows if r in rows) <= 3
        assert plan.makespan_min >= solve_exact(g, prio=prio).makespan_min - 1e-9


def test_too_many_targets_no_solution():
    """Targets that no owner assignment fits under the cap give no_solution with a sentence."""
    g = small_graph(2)
    prio = PriorityRows((0, 1), (False, False), (3, 3), 3)
    g = dataclasses.replace(g, airspeed=g.airspeed[:1])
    plan = solve_fast(g, prio=prio, params=QUICK)
    assert plan.status == "no_solution" and plan.message.endswith(".")


def test_flight_limit_kept():
    """A binding flight limit is kept (and the plan stays above the constrained optimum)."""
    for seed in range(20):  # the first seeded instance whose limit binds and can be kept
        g0 = graph_of(rows_instance(parallel_rows(np.random.default_rng(seed), 7), uavs=3, operators=2))
        free = solve_exact(g0)
        g = dataclasses.replace(g0, max_flight_time_min=0.97 * max(u.flight_min for u in free.uavs))
        best = solve_exact(g)
        if best.has_routes and best.makespan_min > free.makespan_min + 1e-6:
            break
    assert best.has_routes and best.makespan_min > free.makespan_min + 1e-6
    plan = solve_fast(g, params=QUICK)
    assert plan_problems(plan, g) == []
    assert plan.makespan_min >= best.makespan_min - 1e-9
    assert all(u.flight_min <= g.max_flight_time_min + 1e-6 for u in plan.uavs)


def test_impossible_flight_limit_no_solution():
    """A limit below the farthest row's out-and-back gives no_solution naming the limit."""
    g = dataclasses.replace(small_graph(4), max_flight_time_min=0.5)
    plan = solve_fast(g, params=QUICK)
    assert plan.status == "no_solution" and "max_flight_time_min" in plan.message


def test_large_area_runs():
    """A 10,000-row area with 20 UAVs yields a valid plan no worse than the serpentine split."""
    rng = np.random.default_rng(1)
    y = 75.0 + 150.0 * np.arange(10_000)
    x0, x1 = rng.uniform(0, 300, y.size), rng.uniform(2000, 2600, y.size)
    rows = [((a, b), (c, b)) for a, b, c in zip(x0.tolist(), y.tolist(), x1.tolist())]
    g = graph_of(rows_instance(rows, uavs=20, operators=4, launch=(-300.0, -300.0)))
    plan = solve_fast(g, params=FastParams(iterations=5, swaps=1))
    assert plan_problems(plan, g) == []
    assert plan.makespan_min <= solve_serpentine(g).makespan_min + 1e-9


def test_the_pair_re_splits_stop_at_the_wall_limit():
    """A spent wall limit stops the neighbouring pairs' re-splits too (on 1,000 rows a pass had run a
    few tenths of a second past the limit): no pair move, the limit said, the plan valid."""
    from cppmodel.budget import Budget

    rng = np.random.default_rng(1)
    y = 75.0 + 150.0 * np.arange(400)
    x0, x1 = rng.uniform(0, 300, y.size), rng.uniform(2000, 2600, y.size)
    rows = [((a, b), (c, b)) for a, b, c in zip(x0.tolist(), y.tolist(), x1.tolist())]
    g = graph_of(rows_instance(rows, uavs=10, operators=2, launch=(-300.0, -300.0)))
    spent = solve_fast(g, clock=Budget(1e-9).start())
    assert spent.stats["pair_moves"] == 0 and spent.stats["wall_limit_hit"] and plan_problems(spent, g) == []
    assert solve_fast(g, params=QUICK).stats["pair_moves"] > 0  # where the limit does not stop them


# ---------------------------------------------------------------------------- building blocks
@pytest.mark.parametrize("seed", [0, 1, 6])
def test_move_evaluations_match_rebuilt_routes(seed):
    """Every O(1) move evaluation equals the flights of the routes it builds (wind, mixed speeds, heads)."""
    g = windy(graph_of(rows_instance(parallel_rows(np.random.default_rng(seed), 9), uavs=3, operators=2)), seed)
    cut, _ = best_blocks(g, np.arange(g.n_rows), boustrophedons(g.n_rows), [[0, 1, 2]])
    heads = [1, 0, 0] if cut.routes[0] else [0, 0, 0]
    s = Routes(Arcs(g), cut.routes, heads)
    checked = 0
    for a in range(3):
        for b in range(3):
            na, nb = len(s.r[a]), len(s.r[b])
            cands = [(mv.reverse, mv.apply_reverse, (a, i, j)) for i in range(heads[a], na) for j in range(i, na)]
            if a != b:
                cands += [(mv.relocate, mv.apply_relocate, (a, i, j, b, gap, rev)) for i in range(heads[a], na)
                          for j in range(i, min(na, i + 2)) for gap in range(heads[b], nb + 1) for rev in (0, 1)]
                cands += [(mv.tails, mv.apply_tails, (a, i, b, p)) for i in range(heads[a] - 1, na)
                          for p in range(heads[b], nb + 1)]
                cands += [(mv.cross, mv.apply_cross, (a, i, b, p)) for i in range(-1, na) for p in range(-1, nb)]
            for ev, ap, args in cands:
                ch = ev(s, *args)
                if ch is None:
                    continue
                s.checkpoint()
                ap(s, *args)
                for k, f in ch.items():
                    assert (f or 0.0) == pytest.approx(Arcs(g).flight(k, s.r[k]), abs=1e-9)
                checked += 1
                s.rollback()
    assert checked > 100


def test_neighbours_are_the_nearest_rows():
    """Grid neighbour lists equal a brute-force search by the least end-to-end distance."""
    g = graph_of(rows_instance(random_rows(np.random.default_rng(3), 60)))
    ends = g.points[1:].reshape(-1, 2, 2)
    d = np.linalg.norm(ends[:, None, :, None, :] - ends[None, :, None, :, :], axis=-1).min(axis=(2, 3))
    np.fill_diagonal(d, np.inf)
    for r, nb in enumerate(row_neighbours(g, 6)):
        assert sorted(d[r, nb]) == pytest.approx(np.sort(d[r])[:6])


def test_block_cut_matches_brute_force():
    """The block cut of a row order is the best contiguous cut with a serpentine per block."""
    import itertools

    g = graph_of(rows_instance(parallel_rows(np.random.default_rng(4), 6), uavs=2, operators=1))
    cut, _ = best_blocks(g, np.arange(6), boustrophedons(6), [[0, 1]])
    arcs, best = Arcs(g), np.inf
    for c in range(7):
        for f0, f1 in itertools.product(range(4), repeat=2):
            times = []
            for k, (lo, hi, f) in enumerate(((0, c, f0), (c, 6, f1))):
                rows = list(range(lo, hi))[::-1] if f >= 2 else list(range(lo, hi))
                codes = [2 * r + ((i + f) % 2) for i, r in enumerate(rows)]
                times.append(arcs.flight(k, codes) + arcs.delay[k] if codes else 0.0)
            best = min(best, max(times))
    assert cut.makespan == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("rows,uavs", [(1, 1), (1, 3), (2, 5), (3, 8)])
def test_tiny_areas_and_spare_uavs(rows, uavs):
    """One to three rows, as many UAVs as rows or more: valid and optimal."""
    g = graph_of(rows_instance(parallel_rows(np.random.default_rng(rows + uavs), rows), uavs=uavs, operators=2))
    plan = solve_fast(g, params=QUICK)
    assert plan_problems(plan, g) == []
    assert plan.makespan_min == pytest.approx(solve_exact(g).makespan_min, rel=1e-9)


def test_every_row_a_target():
    """When every row is a target row, the plan is all heads and keeps targets first."""
    g = graph_of(rows_instance(parallel_rows(np.random.default_rng(8), 4), uavs=3, operators=2))
    prio = PriorityRows((0, 1, 2, 3), (False, True, False, True), (1, 1, 1, 1), 3)
    plan = solve_fast(g, prio=prio, params=QUICK)
    assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []
    assert plan.makespan_min >= solve_exact(g, prio=prio).makespan_min - 1e-9
