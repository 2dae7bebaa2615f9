"""The exact cut over all UAV orders of cppmodel.search.foldcut against enumeration.

Block flights are checked against :meth:`cppmodel.search.window.Line.block` for every
block (wind and mixed speeds too); the cut against the min-max over every UAV order and
every composition of the rows into consecutive (possibly empty) blocks, each priced by
``Line.block``; the returned routes are timed independently by :meth:`Arcs.flight`.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import graph_of, rows_instance
from cppmodel.graph import Graph
from cppmodel.routing.arcs import Arcs
from cppmodel.search.foldcut import block_flights, fold_cut, kinds, states
from cppmodel.search.window import Line


def _graph(seed: int, n: int, uavs: int, operators: int, wind: bool, limit=None) -> Graph:
    """n parallel rows 150 m apart with ragged ends, launch off to one side; optionally wind and mixed speeds."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n):
        x0 = float(rng.uniform(0, 300))
        rows.append(((x0, 75.0 + 150 * p), (x0 + float(rng.uniform(500, 900)), 75.0 + 150 * p)))
    g = graph_of(rows_instance(rows, uavs=uavs, operators=operators, launch=(-900.0, -300.0)))
    v = g.airspeed * (rng.uniform(0.8, 1.25, g.uavs) if wind else 1.0)
    return Graph(g.points, v, g.setup_time_min, g.operators, limit, (3.0, -2.0) if wind else (0.0, 0.0))


@pytest.mark.parametrize("wind", [False, True])
def test_block_flights_match_line(wind):
    g = _graph(1, 9, 2, 1, wind)
    A = Arcs(g)
    rows = [3, 1, 4, 0, 5, 8, 2, 6, 7]
    for k in range(g.uavs):
        C = block_flights(g, k, rows, 3)
        line = Line(A.of(k), A.row[A.cls[k]], rows)
        for i in range(len(rows)):
            for j in range(i + 1, len(rows) + 1):
                f, pat = line.block(i, j, 3)
                assert C[i, j] == pytest.approx(f, rel=1e-9)
                assert A.flight(k, line.codes(i, j, pat)) == pytest.approx(f, rel=1e-9)
        assert np.isinf(C[np.tril_indices(len(rows) + 1)]).all()


def _enumerate(g: Graph, rows, fold: int) -> float:
    """Min over UAV orders and cuts into consecutive blocks of the largest delay + block flight."""
    A, L, lim = Arcs(g), len(rows), g.max_flight_time_min
    lines = [Line(A.of(k), A.row[A.cls[k]], rows) for k in range(g.uavs)]
    best = np.inf
    for perm in itertools.permutations(range(g.uavs)):
        for cuts in itertools.combinations_with_replacement(range(L + 1), g.uavs - 1):
            ends = (0, *cuts, L)
            worst = 0.0
            for q, k in enumerate(perm):
                i, j = ends[q], ends[q + 1]
                if i < j:
                    f = lines[k].block(i, j, fold)[0]
                    worst = max(worst, np.inf if lim is not None and f > lim else A.delay[k] + f)
            best = min(best, worst)
    return best


@pytest.mark.parametrize("seed,uavs,operators,wind,limit", [(0, 3, 1, False, None), (1, 4, 2, False, None),
                                                            (2, 3, 1, True, None), (3, 4, 2, False, 9.0)])
def test_fold_cut_is_the_best_over_orders_and_cuts(seed, uavs, operators, wind, limit):
    g = _graph(seed, 7, uavs, operators, wind, limit)
    rows = list(np.random.default_rng(seed).permutation(7))
    cut, order = fold_cut(g, rows, 2)
    want = _enumerate(g, rows, 2)
    assert cut.makespan == pytest.approx(want, rel=1e-9)
    assert sorted(order) == list(range(g.uavs))
    A = Arcs(g)
    got = [o >> 1 for r in cut.routes for o in r]
    assert sorted(got) == sorted(rows)
    times = [A.delay[k] + A.flight(k, list(r)) for k, r in enumerate(cut.routes) if r]
    assert max(times) == pytest.approx(want, rel=1e-9)
    if limit is not None:
        assert all(A.flight(k, list(r)) <= limit + 1e-9 for k, r in enumerate(cut.routes))
    assert states(g) == int(np.prod([len(x) + 1 for x in kinds(g)]))
