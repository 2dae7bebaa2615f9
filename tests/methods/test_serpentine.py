"""The serpentine baseline and the O(M R) split it stands on."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import graph_of, random_rows, rows_instance
from cppmodel.methods.exact import solve_exact
from cppmodel.methods.serpentine import serpentines, solve_serpentine
from cppmodel.plans.checker import plan_problems
from cppmodel.routing.codes import decode
from cppmodel.routing.linear import split_linear


def brute_split(graph, giant) -> float:
    """The best split of ``giant`` by trying every assignment of consecutive pieces to UAVs."""
    L, M = len(giant), graph.uavs
    best = np.inf
    for cuts in itertools.combinations_with_replacement(range(L + 1), M - 1):
        bounds = (0, *cuts, L)
        times = []
        for k in range(M):
            piece = decode(giant[bounds[k]:bounds[k + 1]])
            if piece:
                f = graph.flight(k, piece)
                lim = graph.max_flight_time_min
                times.append(np.inf if lim is not None and f > lim + 1e-9 else f + graph.delay(k + 1))
        best = min(best, max(times, default=0.0))
    return best


@pytest.mark.parametrize("seed", range(8))
def test_linear_split_is_the_best_split(seed):
    """split_linear's makespan equals the brute-force best split of the same giant."""
    rng = np.random.default_rng(seed)
    R, M, O = int(rng.integers(2, 7)), int(rng.integers(1, 4)), int(rng.integers(1, 3))
    g = graph_of(rows_instance(random_rows(rng, R), uavs=M, operators=O))
    giant = [int(2 * r + rng.integers(0, 2)) for r in rng.permutation(R)]
    assert split_linear(g, giant).makespan == pytest.approx(brute_split(g, giant), rel=1e-9)


def test_linear_split_keeps_the_flight_limit():
    """With a flight limit the split never gives a UAV more than it can fly, or says none exists."""
    rng = np.random.default_rng(5)
    rows = random_rows(rng, 6)
    free = graph_of(rows_instance(rows, uavs=3))
    giant = serpentines(6)[0].tolist()
    one = max(free.flight(k, [(r, False)]) for k in range(3) for r in range(6))
    for lim in (one * 1.01, one * 2.0):
        g = graph_of(rows_instance(rows, uavs=3, max_flight=lim))
        s = split_linear(g, giant)
        assert s.makespan == pytest.approx(brute_split(g, giant), rel=1e-9)
    tight = graph_of(rows_instance(rows, uavs=3, max_flight=one * 0.5))
    assert not np.isfinite(split_linear(tight, giant).makespan)


@pytest.mark.parametrize("seed", range(6))
def test_serpentine_plans_are_valid_and_never_beat_the_optimum(seed):
    """Serpentine plans pass the checker and lie at or above the proven optimum."""
    rng = np.random.default_rng(100 + seed)
    g = graph_of(rows_instance(random_rows(rng, int(rng.integers(3, 8))), uavs=int(rng.integers(1, 4)),
                               operators=int(rng.integers(1, 3))))
    plan = solve_serpentine(g)
    assert plan_problems(plan, g) == []
    assert plan.makespan_min >= solve_exact(g).makespan_min - 1e-9


def test_serpentine_at_ten_thousand_rows():
    """10,000 rows and 20 UAVs: a valid plan, in memory linear in the rows."""
    xs = 100.0 + np.arange(10_000) * 30.0
    rows = [((float(x), 50.0), (float(x), 850.0)) for x in xs]
    g = graph_of(rows_instance(rows, uavs=20, operators=2))
    plan = solve_serpentine(g)
    assert plan.status == "feasible" and sum(len(u.rows) for u in plan.uavs) == 10_000
    assert plan_problems(plan, g) == []
