"""Tests for the cppmodel command: exit statuses, messages, JSON output and files, via subprocess."""

from __future__ import annotations

import csv
import json
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import (DATA, assert_one_line_error, INSTANCES, PRINTED, SPEED_M_PER_MIN, cli, cli_json, eq3_delay,
                      route_length)

BAD_INSTANCES = sorted(p.name for p in DATA.glob("bad_*.toml") if "config" not in p.name) + ["no_such_file.toml"]

ROWS_KEYS = {"sweep_angle_deg", "h_min_m", "n_rows", "spacing_m", "footprint_m", "rows"}
SOLVE_KEYS = {"instance", "method", "status", "makespan_min", "bound_min", "gap", "solve_seconds", "uavs", "targets"}
UAV_KEYS = {"uav", "launch_delay_min", "time_min", "route", "rows"}
TARGET_KEYS = {"name", "priority", "row", "entry", "uav", "detection_time_min"}

# (instance, UAVs, operators, method): every plan the tests below read from the CLI's JSON
RUNS = [(INSTANCES / f"{isl}.toml", m, o, method)
        for isl in ("jinghong", "hongxiu") for m, o in ((2, 1), (3, 2)) for method in ("priority", "priority-exact")]
RUNS += [(PRINTED / f"{isl}_printed.toml", m, o, "exact")
         for isl in ("jinghong", "hongxiu") for m, o in ((2, 1), (3, 2))]


@pytest.fixture(scope="module")
def plans():
    """The CLI's JSON for every run in RUNS (two at a time)."""
    def one(spec):
        path, m, o, method = spec
        d, proc = cli_json("solve", path, "--uavs", m, "--operators", o, "--method", method)
        assert proc.returncode == 0, proc.stderr
        return d

    with ThreadPoolExecutor(max_workers=2) as pool:
        out = list(pool.map(one, RUNS))
    return {(p.stem, m, o, method): d for (p, m, o, method), d in zip(RUNS, out)}


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize("command", ["rows", "solve"])
@pytest.mark.parametrize("name", BAD_INSTANCES)
def test_bad_instance_exits_2_with_one_line(command, name):
    """Every class of bad instance: exit 2, one line on stderr naming the file, no traceback."""
    assert_one_line_error(cli(command, DATA / name), name)


def test_bad_config_unknown_key():
    """A config with an unknown key: exit 2, one line naming the config file and the key."""
    proc = cli("solve", DATA / "tiny_rows3.toml", "--config", DATA / "bad_config_unknown_key.toml")
    assert_one_line_error(proc, "bad_config_unknown_key.toml")
    assert "solver.time_limt_s" in proc.stderr


@pytest.mark.parametrize("method", ["milp", "priority"])
def test_solver_not_installed_from_config(method):
    """solver.name = 'no_such_solver': exit 2 with a clear message, for the methods that use a solver."""
    inst = "tiny_square.toml"
    proc = cli("solve", DATA / inst, "--method", method, "--config", DATA / "bad_config_no_such_solver.toml")
    assert_one_line_error(proc, "no_such_solver")
    assert "not available" in proc.stderr and "bad_config_no_such_solver.toml" in proc.stderr  # the file named


def test_solver_not_installed_from_flag():
    """--solver no_such_solver: exit 2, one line saying the solver is not available."""
    proc = cli("solve", DATA / "tiny_rows3.toml", "--method", "milp", "--solver", "no_such_solver")
    assert_one_line_error(proc, "no_such_solver")


def test_solver_checked_before_the_instance_or_a_model(monkeypatch, capsys):
    """The solver is checked before the instance is read or any model is built (in-process)."""
    import cppmodel.methods.milp
    import cppmodel.pipeline
    from cppmodel.app.cli import main

    def boom(*a, **k):
        raise AssertionError("work started before the solver was checked")

    monkeypatch.setattr(cppmodel.pipeline, "run", boom)
    monkeypatch.setattr(cppmodel.methods.milp, "load_model", boom)
    code = main(["solve", str(DATA / "no_such_file.toml"), "--method", "milp", "--solver", "no_such_solver"])
    assert code == 2
    assert "no_such_solver" in capsys.readouterr().err


@pytest.mark.parametrize("args, phrase", [
    (["solve", DATA / "tiny_rows3.toml", "--method", "magic"], "--method"),
    (["solve", DATA / "tiny_rows3.toml", "--uavs", "0"], "--uavs"),
    (["solve", DATA / "tiny_rows3.toml", "--uavs", "two"], "--uavs"),
    (["solve", DATA / "tiny_rows3.toml", "--method", "milp", "--time-limit", "0"], "--time-limit"),
    (["rows"], "instance"),
])
def test_bad_flags_exit_2_with_one_line(args, phrase):
    """Bad flags: exit 2, one line naming the flag, no traceback."""
    assert_one_line_error(cli(*args), phrase)


# ---------------------------------------------------------------- cppmodel rows

@pytest.mark.parametrize("island, n", [("jinghong", 8), ("hongxiu", 5), ("middle_reef", 9), ("dunqian_shazhou", 5)])
def test_rows_json(island, n):
    """`rows --json` prints exactly one JSON object with the documented keys, the angle in [0, 180)."""
    d, proc = cli_json("rows", INSTANCES / f"{island}.toml")
    assert proc.returncode == 0 and proc.stderr == ""
    assert ROWS_KEYS <= set(d) and set(d) - ROWS_KEYS <= {"n_segments", "sweep", "sweep_requested", "cells",
                                                          "covered_fraction"}
    assert 0.9 < d["covered_fraction"] <= 1.0  # the strips' share of the area (row ends leave slivers)
    assert d["n_segments"] == len(d["rows"])
    assert 0.0 <= d["sweep_angle_deg"] < 180.0
    assert len(d["rows"]) == n
    assert all(set(r) == {"start", "end"} and len(r["start"]) == len(r["end"]) == 2 for r in d["rows"])
    assert d["spacing_m"] == pytest.approx(d["h_min_m"] / d["n_rows"])


def test_rows_text():
    """`rows` without --json prints the sweep summary and one line per row."""
    proc = cli("rows", INSTANCES / "jinghong.toml")
    assert proc.returncode == 0
    assert "sweep angle 7.0000 deg" in proc.stdout and "N_l 8" in proc.stdout
    assert len([ln for ln in proc.stdout.splitlines() if ln.strip()[:1].isdigit()]) == 8
    quiet = cli("rows", INSTANCES / "jinghong.toml", "--quiet")
    assert quiet.returncode == 0 and quiet.stdout == proc.stdout and quiet.stderr == ""


# ---------------------------------------------------------------- cppmodel solve

def test_solve_json_keys_with_targets(plans):
    """`solve --json`: the documented plan keys, per-UAV keys, and per-target keys when there are targets."""
    d = plans["hongxiu", 3, 2, "priority"]
    assert SOLVE_KEYS <= set(d)
    assert d["method"] == "priority" and d["instance"] == "Hongxiu Island"
    assert len(d["uavs"]) == 3 and all(UAV_KEYS <= set(u) for u in d["uavs"])
    assert len(d["targets"]) == 3 and all(TARGET_KEYS <= set(t) for t in d["targets"])
    assert [t["priority"] for t in d["targets"]] == [1, 2, 3]


def test_solve_json_without_targets():
    """An instance without targets gives an empty target list; status, bound and gap are numbers."""
    d, proc = cli_json("solve", DATA / "tiny_rows3.toml")
    assert proc.returncode == 0
    assert SOLVE_KEYS <= set(d) and d["targets"] == []
    assert d["status"] == "optimal" and d["gap"] == 0 and d["bound_min"] == pytest.approx(d["makespan_min"])


def test_solve_out_writes_plan_json_and_turning_points(tmp_path):
    """--out DIR writes the plan JSON and a turning-point CSV; the default method is auto, which says what ran."""
    d, proc = cli_json("solve", DATA / "tiny_square.toml", "--out", tmp_path)
    assert proc.returncode == 0
    assert d["method"] == "auto" and d["stats"]["ran"] == "priority-exact" and d["status"] == "optimal"  # it has targets
    plan = json.loads((tmp_path / "tiny_square_auto.json").read_text())
    assert plan["makespan_min"] == d["makespan_min"] and plan["uavs"] == d["uavs"]
    assert (tmp_path / "tiny_square_auto.html").is_file()
    with open(tmp_path / "tiny_square_auto_turning_points.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    for u in d["uavs"]:
        pts = [(float(r["x"]), float(r["y"])) for r in table if int(r["uav"]) == u["uav"]]
        flat = [c for p in pts for c in p]
        assert flat == pytest.approx([c for p in u["route"][1:-1] for c in p])
        assert [int(r["row"]) for r in table if int(r["uav"]) == u["uav"]] == [r for r in u["rows"] for _ in (0, 1)]


@pytest.mark.parametrize("island, m, o, printed", [
    ("jinghong_printed", 2, 1, 15.2419), ("jinghong_printed", 3, 2, 13.1539),
    ("hongxiu_printed", 2, 1, 14.6627), ("hongxiu_printed", 3, 2, 10.9830),
])
def test_exact_proves_optima_no_worse_than_printed(plans, island, m, o, printed):
    """--method exact on Appendix B's rows proves optima (gap 0) no slower than the printed plans."""
    d = plans[island, m, o, "exact"]
    assert d["status"] == "optimal" and d["gap"] == 0
    assert d["bound_min"] == pytest.approx(d["makespan_min"], abs=1e-6)
    assert d["makespan_min"] <= printed + 5e-5  # the paper prints four decimals


def test_exact_beats_the_printed_hongxiu_priority_plan(plans):
    """Exact ignores priority: on Hongxiu with 2 UAVs it is faster than the printed 16.6627 priority plan."""
    assert plans["hongxiu_printed", 2, 1, "exact"]["makespan_min"] < 16.6627


@pytest.mark.parametrize("m, o, printed", [(2, 1, 15.2419), (3, 2, 13.1539)])
def test_priority_on_jinghong(plans, m, o, printed):
    """--method priority on Jinghong: within 0.01 min of the printed time, row H flown first from H-left."""
    d = plans["jinghong", m, o, "priority"]
    assert d["makespan_min"] <= printed + 0.01
    t = d["targets"][0]
    owner = d["uavs"][t["uav"] - 1]
    assert owner["rows"][0] == t["row"] == 7
    assert owner["route"][1] == pytest.approx(t["entry"])


@pytest.mark.parametrize("key", [k for k in [(p.stem, m, o, meth) for p, m, o, meth in RUNS]],
                         ids=lambda k: "-".join(map(str, k)))
def test_times_recomputed_from_route_coordinates(plans, key):
    """Each UAV's time from its route's coordinates at 12.5 m/s plus eq 3's delay; the makespan is the largest."""
    d = plans[key]
    o = key[2]
    assert d["launch"] == [0.0, 0.0]
    for k, u in enumerate(d["uavs"], start=1):
        assert u["uav"] == k
        if not u["route"]:
            assert u["time_min"] == 0 and u["launch_delay_min"] == 0
            continue
        assert u["route"][0] == u["route"][-1] == [0.0, 0.0]
        assert u["launch_delay_min"] == pytest.approx(eq3_delay(k, o))
        expect = route_length(u["route"], (0.0, 0.0)) / SPEED_M_PER_MIN + eq3_delay(k, o)
        assert u["time_min"] == pytest.approx(expect, abs=1e-5)
    assert d["makespan_min"] == pytest.approx(max(u["time_min"] for u in d["uavs"]), abs=1e-6)
    # every row segment flown exactly once, whole
    segs = [tuple(map(tuple, (s["start"], s["end"]))) for s in d["row_segments"]]
    flown = []
    for u in d["uavs"]:
        inner = u["route"][1:-1]
        for a, b in zip(inner[0::2], inner[1::2]):
            pair = (tuple(a), tuple(b))
            flown.append(segs.index(pair) if pair in segs else segs.index(pair[::-1]))
    assert sorted(flown) == list(range(len(segs)))


@pytest.mark.parametrize("key", [k for k in [(p.stem, m, o, meth) for p, m, o, meth in RUNS] if k[3] != "exact"],
                         ids=lambda k: "-".join(map(str, k)))
def test_targets_first_in_cli_json(plans, key):
    """Every priority and priority-exact plan: each UAV flies its target rows first, by priority, from the entry end."""
    d = plans[key]
    by_row: dict[int, dict] = {}
    for t in d["targets"]:
        by_row.setdefault(t["row"], t)  # the highest priority target on a row sets its entry
    for u in d["uavs"]:
        mine = [r for r in u["rows"] if r in by_row]
        assert u["rows"][:len(mine)] == sorted(mine, key=lambda r: by_row[r]["priority"])
        for i, r in enumerate(mine):
            assert u["route"][1 + 2 * i] == pytest.approx(by_row[r]["entry"])
            assert by_row[r]["uav"] == u["uav"]


def test_detection_time_recomputed_from_the_cli_json(plans):
    """Detection time = delay + distance along the route to the target's projection on its row / speed."""
    d = plans["jinghong", 2, 1, "priority"]
    t = d["targets"][0]
    u = d["uavs"][t["uav"] - 1]
    pts = [np.asarray(p, float) for p in u["route"]]
    i = 1 + 2 * u["rows"].index(t["row"])
    a, b, p = pts[i], pts[i + 1], np.asarray(t["position"], float)
    s = float(np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
    along = sum(math.dist(x, y) for x, y in zip(pts[:i], pts[1:i + 1])) + s * math.dist(a, b)
    expect = u["launch_delay_min"] + along / SPEED_M_PER_MIN
    assert t["detection_time_min"] == pytest.approx(expect, abs=1e-5)
    # H is flown first: launch -> H-left -> the launcher, placed 60 m along the printed row H
    # (regenerated H-left lies within 3.5 m of the printed one)
    assert along == pytest.approx(math.dist((0, 0), pts[1]) + 60.0, abs=3.5)


@pytest.mark.parametrize("method", ["exact", "milp"])
@pytest.mark.parametrize("as_json", [False, True])
def test_endurance_too_short_exits_1_with_the_reason(method, as_json):
    """An endurance no UAV can keep: exit status 1, status infeasible, and the reason printed."""
    args = ["solve", DATA / "tiny_endurance.toml", "--method", method]
    if as_json:
        d, proc = cli_json(*args)
        assert d["status"] == "infeasible" and d["makespan_min"] is None
        assert "max_flight_time_min" in d["message"]
    else:
        proc = cli(*args)
        assert "infeasible" in proc.stdout and "max_flight_time_min" in proc.stdout
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------- cppmodel dat

def test_dat_to_stdout_and_file(tmp_path):
    """`dat` prints the .dat file, or writes it with -o; --uavs changes M."""
    proc = cli("dat", DATA / "tiny_rows3.toml", "--uavs", "3")
    assert proc.returncode == 0
    assert "param N := 7 ;" in proc.stdout and "param M := 3 ;" in proc.stdout
    out = tmp_path / "x.dat"
    assert cli("dat", DATA / "tiny_rows3.toml", "-o", out).returncode == 0
    assert "param M := 2 ;" in out.read_text()


def test_solve_draws_the_plan_with_figure(tmp_path):
    """--figure writes the plan's picture as a PNG beside the JSON; without --out it is refused in one line."""
    proc = cli("solve", INSTANCES / "hongxiu.toml", "--out", tmp_path, "--figure")
    assert proc.returncode == 0, proc.stderr
    png = tmp_path / "hongxiu_auto.png"
    head = png.read_bytes()[:24]
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and width > 400 and height > 200
    assert_one_line_error(cli("solve", INSTANCES / "hongxiu.toml", "--figure"), "--out")


def test_turning_points_of_a_lonlat_plan_keep_their_precision(tmp_path):
    """A lon/lat plan's turning_points.csv holds the route's points to 1e-9 degrees (about 0.1 mm):
    6 decimals, as for metres, would move them by up to 5 cm."""
    import pandas as pd

    d, proc = cli_json("solve", INSTANCES / "geo" / "sand_cay_lonlat.toml", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    (csv,) = tmp_path.glob("*_turning_points.csv")
    tp = pd.read_csv(csv)
    route = [p for u in d["uavs"] for p in u["route"][1:-1] if p != d["launch"]]
    assert len(tp) == len(route)
    assert max(max(abs(x - p[0]), abs(y - p[1])) for x, y, p in zip(tp.x, tp.y, route)) <= 6e-10


def test_json_stdout_is_the_json_alone_whatever_the_solver_prints(tmp_path):
    """solve --json with [solver] tee = true (HiGHS's log), and with a model file that makes Pyomo warn
    as it is built: stdout is one JSON object, the log and the warning go to stderr."""
    from conftest import ROOT, cli_json

    (tmp_path / "tee.toml").write_text("[solver]\ntee = true\n")
    d, proc = cli_json("solve", DATA / "tiny_rows3.toml", "--method", "milp", "--config", tmp_path / "tee.toml",
                       "--quiet")
    assert d["status"] == "optimal" and "HiGHS" in proc.stderr
    model = tmp_path / "twice.py"
    model.write_text((ROOT / "models" / "coverage.py").read_text()
                     + "\nmodel.eq9_fleet_size = pyo.Constraint(rule=eq9_fleet_size_rule)\n")
    d, proc = cli_json("solve", DATA / "tiny_rows3.toml", "--method", "milp", "--model", model, "--quiet")
    assert d["status"] in ("optimal", "feasible") and "Implicitly replacing" in proc.stderr


def test_seed_or_iterations_for_a_method_that_is_not_seeded_is_said():
    """--seed and --iterations change nothing for exact: stderr says so (they were ignored silently);
    for fast, which they steer, nothing is said, and the plan is exact's either way."""
    plain = cli("solve", INSTANCES / "hongxiu.toml", "--method", "exact", "--json")
    seeded = cli("solve", INSTANCES / "hongxiu.toml", "--method", "exact", "--seed", "3", "--iterations", "5", "--json")
    assert seeded.returncode == 0 and "--seed and --iterations: method exact is not seeded" in seeded.stderr
    assert json.loads(seeded.stdout)["makespan_min"] == json.loads(plain.stdout)["makespan_min"]
    fast = cli("solve", INSTANCES / "hongxiu.toml", "--method", "fast", "--seed", "3")
    assert fast.returncode == 0 and "not seeded" not in fast.stderr and "for nothing" not in fast.stderr
    milp = cli("solve", INSTANCES / "hongxiu.toml", "--method", "milp", "--seed", "3", "--iterations", "5")
    assert milp.returncode == 0 and "--iterations: method milp is not seeded" in milp.stderr  # it takes none
    assert "--seed: method milp used it for nothing (its warm start: none" in milp.stderr  # 5 rows: no fast start
