"""The pair re-split of cppmodel.search.window against enumeration and on strip-50r-6u-s0.

Every check recomputes flights independently: the patterns are built as explicit code
lists and timed by :meth:`cppmodel.routing.arcs.Arcs.flight`, and the best pair cut is
found by enumerating every cut, both UAV orders and every pattern of each side.
"""

from __future__ import annotations

import importlib.util
import itertools
import sys

import numpy as np
import pytest
import tomllib

from conftest import ROOT, graph_of, rows_instance
from cppmodel.graph import Graph
from cppmodel.routing.arcs import Arcs
from cppmodel.search.routes import Routes
from cppmodel.search.window import Line, neighbour_pairs, pair_split


def _graph(seed: int, n: int, uavs: int, wind: bool) -> Graph:
    """n parallel rows 150 m apart with ragged ends, launch off to one side; optionally wind and mixed speeds."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n):
        x0 = float(rng.uniform(0, 300))
        rows.append(((x0, 75.0 + 150 * p), (x0 + float(rng.uniform(500, 900)), 75.0 + 150 * p)))
    g = graph_of(rows_instance(rows, uavs=uavs, operators=1, launch=(-900.0, -300.0)))
    if not wind:
        return g
    v = g.airspeed * rng.uniform(0.8, 1.25, g.uavs)
    return Graph(g.points, v, g.setup_time_min, g.operators, g.max_flight_time_min, (3.0, -2.0))


def _run(rows, first: int) -> list[int]:
    """A serpentine over ``rows`` in the given order, the first row oriented ``first``."""
    return [2 * r + ((n + first) & 1) for n, r in enumerate(rows)]


def _patterns(rows) -> list[list[int]]:
    """Every serpentine and every folded serpentine over ``rows`` (a list in order along the area)."""
    out = [_run(seq, f) for seq in (rows, rows[::-1]) for f in (0, 1)]
    for m in range(1, len(rows)):
        for f, h in itertools.product((0, 1), repeat=2):
            out.append(_run(rows[m:], f) + _run(rows[:m][::-1], h))  # out on m.., back on m-1..0
            out.append(_run(rows[:m], f) + _run(rows[m:][::-1], h))  # out on ..m-1, back from the end
    return out


@pytest.mark.parametrize("wind", [False, True])
def test_block_is_the_best_pattern(wind):
    """Line.block equals the least flight over every (folded) serpentine, and its codes fly that long."""
    g = _graph(3, 7, 2, wind)
    A = Arcs(g)
    order = [int(r) for r in np.random.default_rng(1).permutation(7)]  # any order along the area
    for k in range(2):
        line = Line(A.of(k), A.row[A.cls[k]], order)
        for i in range(7):
            for j in range(i + 1, 8):
                cost, pat = line.block(i, j, fold=7)
                best = min(A.flight(k, p) for p in _patterns(order[i:j]))
                assert cost == pytest.approx(best, abs=1e-9)
                codes = line.codes(i, j, pat)
                assert sorted(o >> 1 for o in codes) == sorted(order[i:j])
                assert A.flight(k, codes) == pytest.approx(cost, abs=1e-9)


@pytest.mark.parametrize("seed,wind", [(0, False), (1, True), (2, False)])
def test_pair_split_matches_enumeration(seed, wind):
    """Two UAVs, 8 rows: pair_split reaches the best key over every cut, UAV order and pattern pair."""
    g = _graph(seed, 8, 2, wind)
    A = Arcs(g)
    rows = list(range(8))

    def side(k, part):
        return min((A.flight(k, p) + A.delay[k], p) for p in _patterns(part)) if part else (0.0, [])

    best = None
    for c in range(9):
        for lo, hi in ((0, 1), (1, 0)):
            (ta, pa), (tb, pb) = side(lo, rows[:c]), side(hi, rows[c:])
            key = (max(ta, tb), ta + tb)
            if best is None or key < best[0]:
                best = (key, {lo: pa, hi: pb})
    start = [_run(rows[:3], 0), _run(rows[3:], 1)]  # a poor start: three rows and five
    s = Routes(A, start, [0, 0])
    new, blocks = pair_split(s, 0, 1, list(range(8)), window=8, fold=8)
    assert blocks > 0 and new is not None
    s.replace(new)
    assert sorted(o >> 1 for r in s.r for o in r) == rows
    assert s.makespan == pytest.approx(best[0][0], abs=1e-9)
    assert max(A.flight(k, s.r[k]) + A.delay[k] for k in range(2) if s.r[k]) == pytest.approx(s.makespan, abs=1e-9)
    s2 = Routes(A, [best[1][0], best[1][1]], [0, 0])  # from the optimum nothing is left to gain
    assert pair_split(s2, 0, 1, list(range(8)), window=8, fold=8)[0] is None


def test_neighbour_pairs_follow_the_area():
    """Routes are paired in the order of their rows along the area; routes with heads are left out."""
    A = Arcs(_graph(0, 9, 4, False))
    s = Routes(A, [_run([6, 7, 8], 0), _run([0, 1], 0), _run([2, 3], 0), _run([4, 5], 0)], [0, 0, 0, 0])
    assert neighbour_pairs(s, list(range(9))) == [(1, 2), (2, 3), (3, 0)]
    s = Routes(A, s.routes(), [0, 0, 1, 0])
    assert neighbour_pairs(s, list(range(9))) == [(1, 3), (3, 0)]


def test_strip_50_reaches_the_folded_plan():
    """On strip-50r-6u-s0 fast finds the folded plan that OR-Tools' guided local search ends at."""
    from cppmodel.area.reader import parse_instance
    from cppmodel.methods.fast import solve_fast

    spec = importlib.util.spec_from_file_location("large_instances", ROOT / "benchmarks" / "large_instances.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("large_instances", mod)  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    (strip,) = [s for s in mod.suite(50) if s.name == "strip-50r-6u-s0"]
    inst = parse_instance(tomllib.loads(mod.toml_text(mod.instance_dict(strip))))
    plan = solve_fast(graph_of(inst))
    assert plan.makespan_min <= 27.87730  # OR-Tools, 10 s of GLS: 27.877291; the serpentine cut: 27.899733
