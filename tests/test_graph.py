"""Tests for cppmodel.graph: the turning-point graph G = (V, E), its data dict and .dat file."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import SPEED_M_PER_MIN, make_instance, rows_instance, graph_of
from cppmodel.graph import Graph
from cppmodel.methods.milp import load_model

ROWS = [((100.0, 100.0), (900.0, 100.0)), ((100.0, 250.0), (900.0, 300.0)), ((50.0, 400.0), (950.0, 420.0))]


def test_node_numbering_follows_the_paper():
    """Node 0 is the launch point; row r's start and end are nodes 2r+1 and 2r+2; N = 2R + 1."""
    inst = rows_instance(ROWS, launch=(-50.0, 20.0))
    g = graph_of(inst)
    assert g.n_nodes == 2 * len(ROWS) + 1 and g.n_rows == len(ROWS)
    assert g.launch == (-50.0, 20.0)
    for r, (a, b) in enumerate(ROWS):
        i, j = Graph.row_nodes(r)
        assert (i, j) == (2 * r + 1, 2 * r + 2)
        assert tuple(g.points[i]) == a and tuple(g.points[j]) == b


def test_distances_and_times():
    """C is the Euclidean distance of every node pair; times are C / V with V in m/min."""
    g = graph_of(rows_instance(ROWS))
    for i in range(g.n_nodes):
        for j in range(g.n_nodes):
            assert g.C[i, j] == pytest.approx(math.dist(g.points[i], g.points[j]))
            assert g.times[1, i, j] == pytest.approx(g.C[i, j] / SPEED_M_PER_MIN)


def test_per_uav_speeds():
    """A speed list gives each UAV its own V^k."""
    inst = make_instance({"launch": [0, 0], "fleet": {"uavs": 2, "speed_m_per_s": [10.0, 20.0]},
                          "rows": [{"start": list(a), "end": list(b)} for a, b in ROWS]})
    g = graph_of(inst)
    assert np.all(g.speeds[0] == 600.0) and np.all(g.speeds[1] == 1200.0)
    assert g.times[0, 1, 2] == pytest.approx(2 * g.times[1, 1, 2])


@pytest.mark.parametrize("k, operators, setup, delay", [
    (1, 1, 2.0, 2.0), (2, 1, 2.0, 4.0), (3, 1, 2.0, 6.0),
    (1, 2, 2.0, 2.0), (2, 2, 2.0, 2.0), (3, 2, 2.0, 4.0), (4, 2, 2.0, 4.0), (5, 2, 1.5, 4.5),
])
def test_launch_delay_eq3(k, operators, setup, delay):
    """Eq 3's delay of a used UAV: t_s * ceil(k / O)."""
    g = graph_of(rows_instance(ROWS, uavs=5, operators=operators, setup=setup))
    assert g.delay(k) == pytest.approx(delay)


def test_graph_is_immutable_and_checked():
    """Arrays are read-only; an even node count or a non-positive speed is refused."""
    g = graph_of(rows_instance(ROWS))
    with pytest.raises(ValueError):
        g.points[0, 0] = 1.0
    with pytest.raises(ValueError):
        Graph(np.zeros((4, 2)), np.ones((1, 4, 4)), 2.0, 1)
    with pytest.raises(ValueError):
        Graph(np.zeros((3, 2)), np.zeros((1, 3, 3)), 2.0, 1)


def test_pyomo_data_is_one_based():
    """to_pyomo_data numbers nodes and UAVs from 1, as the paper does."""
    g = graph_of(rows_instance(ROWS, uavs=3, operators=2, max_flight=30.0))
    d = g.to_pyomo_data()[None]
    assert d["N"] == {None: 7} and d["M"] == {None: 3} and d["O"] == {None: 2}
    assert d["t_s"] == {None: 2.0} and d["T_flight"] == {None: 30.0}
    assert d["C"][1, 2] == pytest.approx(math.dist((0, 0), ROWS[0][0]))
    assert d["V"][3, 4, 3] == pytest.approx(SPEED_M_PER_MIN)
    assert len(d["C"]) == 49 and len(d["V"]) == 3 * 49


@pytest.mark.parametrize("speeds", [12.5, [10.0, 20.0]], ids=["uniform", "per-uav"])
def test_dat_file_loads_into_the_coverage_model(tmp_path, speeds):
    """The .dat file builds the same Pyomo instance as the data dict (every C and V equal)."""
    inst = make_instance({"launch": [0, 0],
                          "fleet": {"uavs": 2, "operators": 1, "setup_time_min": 2.0, "speed_m_per_s": speeds,
                                    "max_flight_time_min": 40.0},
                          "rows": [{"start": list(a), "end": list(b)} for a, b in ROWS]})
    g = graph_of(inst)
    dat = tmp_path / "g.dat"
    dat.write_text(g.to_dat())
    model = load_model("coverage")
    from_dat = model.create_instance(str(dat))
    from_dict = model.create_instance(g.to_pyomo_data())
    assert from_dat.N.value == from_dict.N.value == g.n_nodes
    assert from_dat.T_flight.value == pytest.approx(40.0)
    for i in range(1, g.n_nodes + 1):
        for j in range(1, g.n_nodes + 1):
            assert from_dat.C[i, j] == pytest.approx(from_dict.C[i, j])
            for k in (1, 2):
                assert from_dat.V[i, j, k] == pytest.approx(float(g.speeds[k - 1, i - 1, j - 1]))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), rows=st.integers(2, 400), k=st.integers(1, 10), long=st.booleans())
def test_grid_neighbours_are_the_brute_force_ones(seed, rows, k, long):
    """Row neighbours from the grid (above 1,000 rows) equal those of all pairs, ties by index: rows
    short or spanning the area (whose box of both ends the grid once searched, 19 s at 3,970 rows),
    on whole metres so that ties occur."""
    from cppmodel.routing.arcs import _brute, _grid

    rng = np.random.default_rng(seed)
    a = rng.integers(0, 60, size=(rows, 2)).astype(float) * 25.0
    b = a + (rng.integers(1, 60, size=(rows, 1)) * [1500.0, 0.0] if long else rng.integers(-3, 4, size=(rows, 2)) * 25.0)
    ends = np.stack([a, b], axis=1)
    k = min(k, rows - 1)
    assert _grid(ends, k) == _brute(ends, k)
