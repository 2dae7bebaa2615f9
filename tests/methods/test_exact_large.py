"""Tests for the chunked, pruned partition of the exact DP: the same values as the dense one."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import graph_of, random_rows, rows_instance
from cppmodel.graph import build_graph
from cppmodel.methods.exact import ExactParams, memory_mb, solve_exact, too_big
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.targets import PriorityRows, targets_first_ok
from cppmodel.routing.partition import convolve, convolve_dense, partition, submask_pairs, submasks


def _random_costs(rng, R, p_inf=0.2):
    """Random non-negative set costs with some infinities and c(empty) = 0."""
    c = rng.uniform(0.0, 10.0, 1 << R)
    c[rng.random(1 << R) < p_inf] = np.inf
    c[0] = 0.0
    return c


def _dense_partition(costs):
    """The first version's stage 2: every layer over all 3^R pairs, then g_M(all rows)."""
    g = costs[0]
    for c in costs[1:]:
        g = convolve_dense(g, c)
    return float(g[-1])


def test_submasks_and_pairs():
    """submasks lists every subset once; there are 3^R pairs (S, T ⊆ S)."""
    assert sorted(submasks(0b1011).tolist()) == [0, 1, 2, 3, 8, 9, 10, 11]
    S, T = submask_pairs(5)
    assert len(S) == 3 ** 5 and np.all(T & ~S == 0)
    assert len(set(zip(S.tolist(), T.tolist()))) == 3 ** 5


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("low_bits", [0, 1, 2, 3, 10])
def test_chunked_convolution_equals_the_dense_one(seed, low_bits):
    """Any chunk size gives exactly (bit for bit) the values of the all-pairs convolution."""
    rng = np.random.default_rng(seed)
    R = int(rng.integers(1, 8))
    a, b = _random_costs(rng, R), _random_costs(rng, R)
    assert np.array_equal(convolve(a, b, low_bits=low_bits), convolve_dense(a, b))


@pytest.mark.parametrize("seed", range(12))
def test_pruned_convolution_keeps_every_entry_at_most_z(seed):
    """With an incumbent z, entries <= z are exact and entries above it become infinity."""
    rng = np.random.default_rng(100 + seed)
    R = int(rng.integers(2, 8))
    a, b = _random_costs(rng, R), _random_costs(rng, R)
    dense = convolve_dense(a, b)
    z = float(np.quantile(dense[np.isfinite(dense)], rng.uniform(0.1, 0.9)))
    got = convolve(np.where(a > z, np.inf, a), np.where(b > z, np.inf, b), z, low_bits=int(rng.integers(0, 4)))
    keep = dense <= z
    assert np.array_equal(got[keep], dense[keep]) and np.all(np.isinf(got[~keep]))


@pytest.mark.parametrize("seed", range(20))
def test_partition_equals_the_dense_partition(seed):
    """The pruned, chunked partition's optimum is the dense one; its sets partition the rows at that cost."""
    rng = np.random.default_rng(200 + seed)
    R, M = int(rng.integers(1, 8)), int(rng.integers(1, 6))
    costs = [_random_costs(rng, R, 0.1) for _ in range(M)]
    expect = _dense_partition(costs)
    for z, low in [(np.inf, 10), (np.inf, 1), (expect, 2), (expect * 1.5, 0)]:
        best, masks = partition(costs, z, low)
        assert best == expect
        if np.isfinite(best):
            assert sum(masks) == (1 << R) - 1 and all(m & n == 0 for i, m in enumerate(masks) for n in masks[i + 1:])
            assert max(costs[k][m] for k, m in enumerate(masks)) == best


@pytest.mark.parametrize("seed", range(16))
def test_exact_is_the_same_chunked_pruned_or_not(seed):
    """On random rows, fleets and targets, tiny chunks and no pruning give the same optimum."""
    rng = np.random.default_rng(300 + seed)
    rows = random_rows(rng, int(rng.integers(2, 9)))
    m, o = int(rng.integers(1, 6)), int(rng.integers(1, 3))
    speeds = [float(v) for v in rng.uniform(8.0, 15.0, m)] if seed % 3 == 0 else 12.5
    g = graph_of(rows_instance(rows, uavs=m, operators=o, speed=speeds))
    prio = None
    if seed % 2:
        r = tuple(int(x) for x in rng.choice(len(rows), min(2, len(rows)), replace=False))
        prio = PriorityRows(r, tuple(bool(v) for v in rng.integers(0, 2, len(r))), (1,) * len(r), 3)
    ref = solve_exact(g, prio=prio, prune=False, low_bits=1)
    for kw in ({}, {"low_bits": 2}, {"prune": False}):
        plan = solve_exact(g, prio=prio, **kw)
        assert plan.makespan_min == pytest.approx(ref.makespan_min, abs=1e-9)
        assert plan.bound_min == ref.bound_min
        assert plan_problems(plan, g) == [] and targets_first_ok(plan, prio) == []


def test_a_large_fleet_keeps_only_the_uavs_that_can_matter():
    """1,000 UAVs on 6 rows: the DP keeps a few, the optimum is that of the first R, nobody waits behind an idle UAV."""
    rows = random_rows(np.random.default_rng(5), 6)
    big = solve_exact(graph_of(rows_instance(rows, uavs=1000, operators=1)))
    small = solve_exact(graph_of(rows_instance(rows, uavs=6, operators=1)))
    assert big.makespan_min == pytest.approx(small.makespan_min, abs=1e-9)
    assert big.stats["uavs_in_dp"] <= 6
    used = [u.uav for u in big.uavs if u.used]
    assert used == list(range(1, len(used) + 1))


def test_sixteen_rows_fit_the_defaults_and_are_valid():
    """16 parallel rows and 4 UAVs: under the default guards, optimal, valid, no worse than its incumbent."""
    rows = [((0.0, 150.0 * i), (1200.0 + 37.0 * (i % 5), 150.0 * i)) for i in range(16)]
    g = build_graph((-200.0, -300.0), rows, speeds_m_per_s=[12.5] * 4, setup_time_min=2.0, operators=2)
    assert too_big(g, ExactParams()) is None and ExactParams().max_rows == 16
    assert memory_mb(16, 1, 4, 1) < 2048
    plan = solve_exact(g)
    assert plan.status == "optimal" and plan_problems(plan, g) == []
    assert plan.makespan_min <= plan.stats["incumbent"] + 1e-9


def test_refusal_gives_the_estimate():
    """Over max_rows or max_memory_mb the refusal names the MB it would need."""
    rows = [((0.0, 150.0 * i), (1000.0, 150.0 * i)) for i in range(18)]
    g = build_graph((0.0, 0.0), rows, speeds_m_per_s=[12.5] * 3, setup_time_min=2.0, operators=1)
    why = too_big(g, ExactParams())
    assert "18 rows exceed" in why and "MB" in why and "s and" in why
    why = too_big(g, ExactParams(max_rows=30, max_memory_mb=10))
    assert "max_memory_mb = 10" in why and f"{memory_mb(18, 1, 3, 1):,.0f} MB" in why
    assert solve_exact(g).status == "no_solution"
