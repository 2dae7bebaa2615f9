"""Multi-sortie endurance: an area one battery cannot fly, planned in sorties that pass the checker."""

from __future__ import annotations

import itertools
import json

import pytest

from conftest import cli, cli_json, graph_of, rows_instance
from cppmodel.pipeline import run
from cppmodel.routing.sorties import cut_sorties

ROWS = [((100.0, 100.0 + 150 * i), (1600.0, 100.0 + 150 * i)) for i in range(6)]


def sortie_instance(tmp_path, max_flight=7.0, swap=3.0, uavs=1):
    """Six 1.5 km rows: about 14 min of flight for one UAV, so a 7 min battery needs sorties."""
    lines = ["name = \"battery test\"", "launch = [0.0, 0.0]", "[fleet]", f"uavs = {uavs}", "speed_m_per_s = 12.5",
             "setup_time_min = 2.0", f"max_flight_time_min = {max_flight}", f"battery_swap_min = {swap}"]
    for a, b in ROWS:
        lines += ["[[rows]]", f"start = [{a[0]}, {a[1]}]", f"end = [{b[0]}, {b[1]}]"]
    path = tmp_path / "battery.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_sortie_plan_passes_the_checker_and_times_add_up(tmp_path):
    """Each sortie keeps the limit; the UAV's time is delay + flights + swaps; evaluate agrees."""
    path = sortie_instance(tmp_path)
    d, proc = cli_json("solve", path, "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    u = d["uavs"][0]
    assert len(u["sorties"]) >= 2 and max(u["sorties"]) <= 7.0 + 1e-6
    swaps = 3.0 * (len(u["sorties"]) - 1)
    assert u["time_min"] == pytest.approx(u["launch_delay_min"] + sum(u["sorties"]) + swaps, abs=1e-5)
    assert d["status"] == "feasible" and d["bound_min"] <= d["makespan_min"]
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d))
    rep, proc = cli_json("evaluate", path, plan)
    assert rep["valid"], rep["problems"]
    assert rep["makespan_min"] == pytest.approx(d["makespan_min"], abs=1e-5)


@pytest.mark.parametrize("method", ["serpentine", "gd", "uniform"])
def test_every_method_flies_in_sorties(tmp_path, method):
    """Any method's plan is cut into sorties that keep the limit (the pipeline checks it)."""
    from cppmodel.area.reader import load_instance

    plan = run(load_instance(sortie_instance(tmp_path, uavs=2)), method).plan
    assert plan.has_routes
    assert all(f <= 7.0 + 1e-6 for u in plan.uavs for f in (u.sorties or (u.flight_min,)))


def test_export_writes_one_mission_per_sortie(tmp_path):
    """QGroundControl gets one .plan per sortie, each take-off to return-to-launch."""
    path = sortie_instance(tmp_path)
    d, _ = cli_json("solve", path, "--method", "exact")
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d))
    proc = cli("export", plan, "--format", "qgc", "--out", tmp_path / "m", "--origin", "114.5,10.4",
               "--altitude", "80")
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.name for p in (tmp_path / "m").glob("*.plan"))
    assert len(files) == len(d["uavs"][0]["sorties"]) and all("_sortie" in f for f in files)


@pytest.mark.parametrize("method", ["auto", "exact", "fast", "serpentine", "gd", "priority-exact"])
def test_a_row_no_battery_can_fly_is_named(tmp_path, method):
    """A row longer than one sortie: exit 1, status infeasible, the row named, whatever the method."""
    path = sortie_instance(tmp_path, max_flight=4.4)
    if method == "priority-exact":
        path.write_text(path.read_text() + '[[targets]]\nname = "t"\nposition = [800.0, 100.0]\npriority = 1\n')
    d, proc = cli_json("solve", path, "--method", method)
    assert proc.returncode == 1 and d["status"] == "infeasible"
    # row r alone: launch -> start -> end -> launch, |start| + 1500 + |end| metres at 750 m/min: 4.33 min for
    # row 0 (flyable), 4.52 ... 5.56 min for rows 1 ... 5
    assert "row 5 alone needs 5.56 min" in d["message"] and "5 rows are too far: 1, 2, 3, 4, 5" in d["message"]
    assert "no sortie can fly it" in d["message"]


def test_a_row_one_battery_cannot_fly_without_swaps_is_named(tmp_path):
    """The same without battery_swap_min: infeasible, the row named, no mention of sorties."""
    path = sortie_instance(tmp_path, max_flight=4.4)
    path.write_text(path.read_text().replace("battery_swap_min = 3.0\n", ""))
    d, proc = cli_json("solve", path, "--method", "fast")
    assert proc.returncode == 1 and d["status"] == "infeasible"
    assert "alone needs" in d["message"] and "sortie" not in d["message"]


def test_cut_sorties_is_optimal_for_its_order():
    """The cut minimises flights + swaps over every way of cutting the sequence (brute force)."""
    inst = rows_instance(ROWS, uavs=1, max_flight=7.0)
    g = graph_of(inst)
    from dataclasses import replace

    g = replace(g, battery_swap_min=3.0)
    seq = [(r, r % 2 == 1) for r in range(6)]
    cut = cut_sorties(g, 0, seq)
    cost = sum(g.flight(0, s) for s in cut) + 3.0 * (len(cut) - 1)
    best = float("inf")
    for mask in itertools.product((0, 1), repeat=5):
        parts, cur = [], [seq[0]]
        for bit, x in zip(mask, seq[1:]):
            if bit:
                parts.append(cur)
                cur = []
            cur.append(x)
        parts.append(cur)
        if all(g.flight(0, p) <= 7.0 + 1e-9 for p in parts):
            best = min(best, sum(g.flight(0, p) for p in parts) + 3.0 * (len(parts) - 1))
    assert cost == pytest.approx(best)
