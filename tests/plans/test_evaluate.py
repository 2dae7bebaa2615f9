"""Tests for checking plans: cppmodel.plans.evaluate on the paper's printed routes, and cppmodel.plans.checker."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from conftest import DATA, INSTANCES, PRINTED, cli, cli_json, eq3_time, rows_instance, with_uav
from cppmodel.plans.checker import check_plan, plan_problems
from cppmodel.errors import InputError, PlanError
from cppmodel.plans.evaluate import evaluate
from cppmodel.plans.planfile import read_plan
from cppmodel.methods.exact import solve_exact
from cppmodel.pipeline import graph_of as build_graph
from cppmodel.area.reader import load_instance
from cppmodel.plans.plan import make_plan

PLANS = PRINTED / "plans"
PRINTED_PLANS = [
    ("jinghong_1op_2uav_priority", "jinghong", 15.2419),
    ("jinghong_2op_3uav_priority", "jinghong", 13.1539),
    ("hongxiu_1op_2uav_priority", "hongxiu", 16.6627),
    ("hongxiu_2op_3uav_priority", "hongxiu", 10.9830),
    ("hongxiu_1op_2uav_no_priority", "hongxiu", 14.6627),
]


# ---------------------------------------------------------------- the paper's printed routes

@pytest.mark.parametrize("plan, island, printed", PRINTED_PLANS, ids=[p[0] for p in PRINTED_PLANS])
def test_printed_routes_give_the_printed_times(plan, island, printed):
    """Appendix B's routes on its own rows give the times of section 3 (1e-3 min) and are valid."""
    data = read_plan(PLANS / f"{plan}.json")
    assert data["printed_time_min"] == pytest.approx(printed)
    rep = evaluate(load_instance(PRINTED / f"{island}_printed.toml"), data, operators=data["operators"])
    assert rep["valid"], rep["problems"]
    assert rep["makespan_min"] == pytest.approx(printed, abs=1e-3)
    # the launch point is implied by the tables: the report says so for every UAV
    assert len(rep["notes"]) == 2 * len(data["uavs"])


@pytest.mark.parametrize("plan, island, printed", PRINTED_PLANS, ids=[p[0] for p in PRINTED_PLANS])
def test_printed_routes_fit_the_regenerated_rows(plan, island, printed):
    """Appendix B's routes match the rows regenerated from the reconstructed polygons (5 m)."""
    data = read_plan(PLANS / f"{plan}.json")
    rep = evaluate(load_instance(INSTANCES / f"{island}.toml"), data, operators=data["operators"], tolerance_m=5.0)
    assert rep["valid"], rep["problems"]
    assert rep["makespan_min"] == pytest.approx(printed, abs=1e-3)


@pytest.mark.parametrize("plan, island, printed", PRINTED_PLANS, ids=[p[0] for p in PRINTED_PLANS])
def test_printed_times_recomputed_independently(plan, island, printed):
    """Eq 3 written out in the test (launch (0, 0), 750 m/min, 2 min per operator turn) gives the printed times."""
    data = json.loads((PLANS / f"{plan}.json").read_text())
    times = [eq3_time(u["route"], (0.0, 0.0), k, data["operators"]) for k, u in enumerate(data["uavs"], 1)]
    assert max(times) == pytest.approx(printed, abs=1e-3)


def test_evaluate_finds_a_missing_and_a_repeated_row():
    """A printed plan with one UAV's route doubled is invalid: rows flown twice and rows not flown."""
    data = read_plan(PLANS / "jinghong_1op_2uav_priority.json")
    bad = {"uavs": [data["uavs"][0], data["uavs"][0]]}
    rep = evaluate(load_instance(PRINTED / "jinghong_printed.toml"), bad, operators=1)
    assert not rep["valid"]
    assert any("flown 2 times" in p for p in rep["problems"])
    assert any("flown 0 times" in p for p in rep["problems"])


def test_evaluate_finds_a_leg_that_is_no_row():
    """A pair of turning points that is not a row, and an odd point count, are reported."""
    data = read_plan(PLANS / "hongxiu_1op_2uav_priority.json")
    route = [list(p) for p in data["uavs"][0]["route"]]
    route[1] = [route[1][0] + 50.0123456, route[1][1]]
    rep = evaluate(load_instance(PRINTED / "hongxiu_printed.toml"), {"uavs": [{"route": route}] + data["uavs"][1:]})
    assert not rep["valid"] and any("which is no row" in p for p in rep["problems"])
    moved = f"[{route[1][0]:.2f}, {route[1][1]:.2f}]"  # in the instance's coordinates, to the centimetre
    assert any(moved in p for p in rep["problems"]) and not any(str(route[1][0]) in p for p in rep["problems"])
    odd = {"uavs": [{"route": route[:-1]}] + data["uavs"][1:]}
    rep = evaluate(load_instance(PRINTED / "hongxiu_printed.toml"), odd)
    assert any("odd number" in p for p in rep["problems"])


def test_evaluate_words_a_lon_lat_plan_s_points_in_lon_lat():
    """On a lon/lat instance a leg that is no row is named in lon/lat (it was in the planning frame's
    metres, which the operator never sees)."""
    cay = INSTANCES / "geo" / "sand_cay_lonlat.toml"
    d, proc = cli_json("solve", cay, "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    route = [list(p) for p in d["uavs"][0]["route"]]
    route[1] = [route[1][0] + 0.001, route[1][1]]  # about 110 m east
    rep = evaluate(load_instance(cay), {"uavs": [{"route": route}] + d["uavs"][1:]})
    assert any(f"[{route[1][0]:.7f}, {route[1][1]:.7f}]" in p for p in rep["problems"]), rep["problems"]


def test_evaluate_flags_an_endurance_breach():
    """A printed route longer than the fleet's endurance is reported."""
    from dataclasses import replace as dc_replace

    inst = load_instance(PRINTED / "jinghong_printed.toml")
    inst = dc_replace(inst, fleet=dc_replace(inst.fleet, max_flight_time_min=5.0))
    rep = evaluate(inst, read_plan(PLANS / "jinghong_1op_2uav_priority.json"), operators=1)
    assert not rep["valid"] and any("max_flight_time_min" in p for p in rep["problems"])


@pytest.mark.parametrize("text, phrase", [
    ("{not json", "not valid JSON"),
    ('{"uavs": []}', "uavs"),
    ('{"uavs": [{"route": [[0, "x"]]}]}', "uavs[0].route"),
    ('[1, 2]', "uavs"),
])
def test_read_plan_rejects_bad_files(tmp_path, text, phrase):
    """Broken plan files raise one InputError naming the problem."""
    p = tmp_path / "plan.json"
    p.write_text(text)
    with pytest.raises(InputError, match=phrase.replace("[", r"\[").replace("]", r"\]")):
        read_plan(p)
    with pytest.raises(InputError, match="no such plan file"):
        read_plan(tmp_path / "missing.json")


def test_evaluate_cli_exit_status():
    """`cppmodel evaluate` exits 0 on a valid printed plan (with the printed time), 1 on an invalid one."""
    d, proc = cli_json("evaluate", PRINTED / "jinghong_printed.toml", PLANS / "jinghong_2op_3uav_priority.json",
                       "--operators", "2")
    assert proc.returncode == 0 and d["valid"]
    assert d["makespan_min"] == pytest.approx(13.1539, abs=1e-3)
    proc = cli("evaluate", PRINTED / "hongxiu_printed.toml", PLANS / "jinghong_2op_3uav_priority.json")
    assert proc.returncode == 1 and "NOT VALID" in proc.stdout


# ---------------------------------------------------------------- the checker

@pytest.fixture
def tiny():
    """A 3-row, 2-UAV, 1-operator graph and its exact (valid) plan."""
    inst = load_instance(DATA / "tiny_rows3.toml")
    g = build_graph(inst, inst.rows)
    return g, solve_exact(g)


def test_checker_accepts_the_exact_plan(tiny):
    """The control: the exact plan has no problems, and check_plan returns it."""
    g, plan = tiny
    assert plan_problems(plan, g) == []
    assert check_plan(plan, g) is plan


def test_checker_row_flown_twice(tiny):
    """A row flown by two UAVs is reported."""
    g, _ = tiny
    plan = make_plan(g, [[(0, False), (1, False)], [(1, True), (2, False)]], instance="t", method="t")
    assert "row 1 is flown 2 times" in plan_problems(plan, g)


def test_checker_row_missing(tiny):
    """A row nobody flies is reported."""
    g, _ = tiny
    plan = make_plan(g, [[(0, False)], [(2, False)]], instance="t", method="t")
    assert "row 1 is flown 0 times" in plan_problems(plan, g)


def test_checker_wrong_delay(tiny):
    """A launch delay other than t_s ceil(k/O) is reported, even when the time agrees with it."""
    g, plan = tiny
    u = next(u for u in plan.uavs if u.uav == 2 and u.used)
    bad = with_uav(plan, 2, launch_delay_min=2.0, time_min=u.flight_min + 2.0)
    problems = plan_problems(bad, g)
    assert any("UAV 2's launch delay" in p for p in problems)


def test_checker_wrong_time(tiny):
    """A UAV time that its route and delay do not give is reported."""
    g, plan = tiny
    bad = with_uav(plan, 1, time_min=plan.uavs[0].time_min + 0.5)
    assert any("UAV 1's time" in p for p in plan_problems(bad, g))


def test_checker_wrong_flight_time(tiny):
    """A flight time that the route's length does not give is reported."""
    g, plan = tiny
    bad = with_uav(plan, 1, flight_min=plan.uavs[0].flight_min * 0.9)
    assert any("UAV 1's flight time" in p for p in plan_problems(bad, g))


def test_checker_route_not_closed(tiny):
    """A route that does not return to the launch point is reported."""
    g, plan = tiny
    bad = with_uav(plan, 1, route=plan.uavs[0].route[:-1])
    assert any("does not start and end at the launch point" in p for p in plan_problems(bad, g))


def test_checker_flight_limit_breach(tiny):
    """A plan that breaks the endurance limit is reported."""
    g, plan = tiny
    limited = replace(g, max_flight_time_min=1.0)
    assert any("over max_flight_time_min" in p for p in plan_problems(plan, limited))


def test_checker_wrong_makespan_and_bound(tiny):
    """A makespan that is not the largest UAV time, and a bound above the makespan, are reported."""
    g, plan = tiny
    assert any("makespan" in p for p in plan_problems(plan.with_(makespan_min=plan.makespan_min - 1), g))
    assert any("bound" in p for p in plan_problems(plan.with_(bound_min=plan.makespan_min + 1), g))


def test_checker_leg_that_is_no_row(tiny):
    """Two turning points of different rows flown as one leg are reported."""
    g, plan = tiny
    u = next(u for u in plan.uavs if len(u.rows) >= 2)
    route = list(u.route)
    route[2], route[3] = route[3], route[2]
    bad = with_uav(plan, u.uav, route=tuple(route))
    assert any("which is no row" in p for p in plan_problems(bad, g))


def test_checker_rows_not_matching_route(tiny):
    """A UAV's row list that does not match its route is reported."""
    g, plan = tiny
    u = next(u for u in plan.uavs if u.used)
    bad = with_uav(plan, u.uav, reversed=tuple(not v for v in u.reversed))
    assert any("do not match its route" in p for p in plan_problems(bad, g))


def test_checker_sortie_of_no_whole_rows(tiny):
    """A sortie with an odd number of turning points, or none (a landing right after take-off),
    is reported: it cannot consist of whole rows."""
    g, plan = tiny
    u = next(u for u in plan.uavs if len(u.rows) >= 2)
    route = list(u.route)
    odd = with_uav(plan, u.uav, route=tuple(route[:-2] + route[-1:]))
    assert any("an odd number of turning points" in p for p in plan_problems(odd, g))
    empty = with_uav(plan, u.uav, route=tuple(route[:1] + route[:1] + route[1:]))
    assert any("a sortie with no turning points" in p for p in plan_problems(empty, g))


def test_checker_raises_plan_error(tiny):
    """check_plan raises PlanError listing the problems of a broken plan."""
    g, _ = tiny
    plan = make_plan(g, [[(0, False)], [(2, False)]], instance="t", method="t")
    with pytest.raises(PlanError, match="row 1 is flown 0 times"):
        check_plan(plan, g)


def test_checker_with_more_uavs_than_the_fleet():
    """A plan with more UAVs than the graph's fleet is reported."""
    inst = rows_instance([((100, 0), (900, 0)), ((100, 150), (900, 150))], uavs=2)
    g2 = build_graph(inst, inst.rows)
    g1 = build_graph(rows_instance([((100, 0), (900, 0)), ((100, 150), (900, 150))], uavs=1), inst.rows)
    plan = make_plan(g2, [[(0, False)], [(1, False)]], instance="t", method="t")
    assert any("the plan has 2 UAVs, the fleet 1" in p for p in plan_problems(plan, g1))


def test_solve_then_evaluate_round_trip_keeps_operators(tmp_path):
    """A plan solved with --operators 1 evaluates to the same times: evaluate reads the plan's operators."""
    import json as _json
    import subprocess
    import sys

    from conftest import ROOT

    inst = ROOT / "instances" / "hongxiu.toml"
    for ops in (1, 2):
        r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "solve", str(inst), "--operators", str(ops), "--json"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        plan = _json.loads(r.stdout)
        path = tmp_path / f"p{ops}.json"
        path.write_text(r.stdout)
        e = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "evaluate", str(inst), str(path), "--json"],
                           capture_output=True, text=True, timeout=120)
        assert e.returncode == 0, e.stdout + e.stderr
        rep = _json.loads(e.stdout)
        assert rep["operators"] == ops and rep["valid"]
        assert rep["makespan_min"] == pytest.approx(plan["makespan_min"], abs=1e-5)


def test_evaluate_reports_targets_and_what_the_plan_misstates(tmp_path):
    """A solved plan with targets: evaluate gives each target's row, UAV and detection time as solve
    did; an edited makespan, UAV time or row list is a note; a plan of another instance is one
    sentence, exit 2."""
    inst = INSTANCES / "hongxiu.toml"
    d, proc = cli_json("solve", inst, "--method", "priority-exact")
    assert proc.returncode == 0, proc.stderr
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d), encoding="utf-8")
    rep, proc = cli_json("evaluate", inst, plan)
    assert rep["valid"] and rep["notes"] == [], rep["notes"]
    assert [(t["name"], t["row"], t["uav"]) for t in rep["targets"]] == [
        (t["name"], t["row"], t["uav"]) for t in d["targets"]]
    assert [t["detection_time_min"] for t in rep["targets"]] == pytest.approx(
        [t["detection_time_min"] for t in d["targets"]], abs=1e-5)
    edited = json.loads(json.dumps(d))
    edited["makespan_min"] += 1.0
    edited["uavs"][0]["time_min"] += 1.0
    edited["uavs"][0]["rows"] = edited["uavs"][0]["rows"][::-1]
    plan.write_text(json.dumps(edited), encoding="utf-8")
    rep, _ = cli_json("evaluate", inst, plan)
    assert rep["valid"] and len(rep["notes"]) == 3
    assert "states a makespan" in rep["notes"][0] and "UAV 1's time" in rep["notes"][1]
    assert "UAV 1's rows" in rep["notes"][2]
    other = json.loads(json.dumps(d)) | {"instance": "Jinghong Island"}
    plan.write_text(json.dumps(other), encoding="utf-8")
    from conftest import assert_one_line_error

    assert_one_line_error(cli("evaluate", inst, plan), "the plan is of instance 'Jinghong Island'")



def test_evaluate_checks_a_cut_sweep_against_the_plan_s_own_rows(tmp_path):
    """solve --time-limit that cuts the sweep's search short writes a plan on other rows than a whole
    search; evaluate checks it against its own row_segments (it called it NOT VALID), and says so.
    Evaluated with other operators than the plan's, its times are not called misstated."""
    inst = DATA / "bay_cells.toml"
    out = tmp_path / "out"
    proc = cli("solve", inst, "--method", "serpentine", "--time-limit", "0.0001", "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    plan = out / "bay_cells_serpentine.json"
    d = json.loads(plan.read_text(encoding="utf-8"))
    assert d["sweep"]["cut_short"] is True
    whole, _ = cli_json("rows", inst)
    assert len(whole["rows"]) != len(d["row_segments"])  # so the instance's own rows would not fit
    rep, proc = cli_json("evaluate", inst, plan)
    assert proc.returncode == 0 and rep["valid"], rep["problems"]
    assert len(rep["notes"]) == 1 and "cut short" in rep["notes"][0]
    rep, _ = cli_json("evaluate", inst, plan, "--operators", "2")
    assert rep["valid"] and len(rep["notes"]) == 1  # other delays: no "states a makespan" note
    assert rep["uavs"][1]["time_min"] < d["uavs"][1]["time_min"]  # UAV 2 launches sooner
