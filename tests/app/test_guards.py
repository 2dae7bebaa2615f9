"""Guard rails before expensive work: output paths, export needs, contradictory inputs, absurd sizes."""

from __future__ import annotations

import pytest

from conftest import DATA, assert_one_line_error, cli, instance_dict
from cppmodel.area.reader import parse_instance
from cppmodel.errors import InputError

TINY = DATA / "tiny_rows3.toml"
UNWRITABLE = "/proc/cppmodel-no-such-dir/out"  # /proc takes no new files, even for root


@pytest.mark.parametrize("args, phrase", [
    (["solve", TINY, "--out", TINY], "a file of that name exists"),
    (["solve", TINY, "--out", UNWRITABLE], "cannot write"),
    (["dat", TINY, "-o", DATA], "is a folder"),
    (["dat", TINY, "-o", UNWRITABLE + ".dat"], "cannot write"),
    (["reproduce", "--out", TINY], "a file of that name exists"),
])
def test_bad_output_paths_exit_2_before_work(args, phrase):
    """A file as output folder, a folder as output file, an unwritable place: exit 2, one line."""
    assert_one_line_error(cli(*args), phrase)


def test_export_of_a_metric_plan_is_checked_before_solving(tmp_path):
    """solve --export on a metric area without altitude: exit 2 naming --altitude, and no plan files."""
    proc = cli("solve", TINY, "--export", "qgc", "--origin", "114.5,10.4", "--out", tmp_path / "o")
    assert_one_line_error(proc, "--altitude")
    assert not (tmp_path / "o").exists()
    proc = cli("solve", TINY, "--export", "qgc", "--out", tmp_path / "o")
    assert_one_line_error(proc, "--origin")


def test_solve_export_with_altitude(tmp_path):
    """With --altitude and --origin a metric plan exports, named as `cppmodel export` names it."""
    proc = cli("solve", TINY, "--export", "kml", "--origin", "114.5,10.4", "--altitude", "90", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in tmp_path.glob("*.kml")] == ["tiny_rows3_auto.kml"]  # docs/export.md: as the plan JSON


def test_rows_with_an_area_is_an_error():
    """[[rows]] beside [area]: which one counts would be a guess, so it is an error."""
    d = instance_dict(rows=[{"start": [0, 0], "end": [100, 0]}])
    with pytest.raises(InputError, match="rows' and \\[area\\] are both given"):
        parse_instance(d, "x.toml")


def test_footprint_contradicting_eq1_is_an_error():
    """footprint_m and sensor width / focal length / altitude that disagree: an error naming both."""
    d = instance_dict(sensor={"footprint_m": 200.0, "sensor_width_mm": 13.2, "focal_length_mm": 8.8,
                              "altitude_m": 160.0})
    with pytest.raises(InputError, match="contradicts eq 1"):
        parse_instance(d, "x.toml")
    d["sensor"]["footprint_m"] = 240.0  # what eq 1 gives: fine
    assert parse_instance(d, "x.toml").sensor.footprint_m == pytest.approx(240.0)


@pytest.mark.parametrize("sensor", [{"footprint_m": 0.001, "overlap": 0.2}, {"footprint_m": 50.0, "overlap": 0.999999}])
def test_absurd_row_counts_are_refused_at_once(tmp_path, sensor):
    """A footprint or overlap that would give millions of rows: exit 2 at once, naming the keys."""
    import json

    d = instance_dict(sensor=sensor)
    path = tmp_path / "absurd.toml"
    path.write_text("\n".join([f"launch = {json.dumps(d['launch'])}", "[area]",
                               f"polygon = {json.dumps(d['area']['polygon'])}", "[sensor]",
                               *(f"{k} = {v}" for k, v in sensor.items()), "[fleet]",
                               "uavs = 2", "speed_m_per_s = 12.5"]))
    for command in ("rows", "solve"):
        assert_one_line_error(cli(command, path, timeout=20), "max_rows")


def test_huge_area_is_refused_at_once(tmp_path):
    """An area 1e12 m wide: refused in one sentence, not computed for minutes."""
    path = tmp_path / "wide.toml"
    path.write_text("launch = [0, 0]\n[area]\npolygon = [[0, 0], [1e12, 0], [1e12, 1e12], [0, 1e12]]\n"
                    "[sensor]\nfootprint_m = 100\n[fleet]\nuavs = 2\nspeed_m_per_s = 12.5\n")
    assert_one_line_error(cli("solve", path, "--method", "serpentine", timeout=20), "max_rows")


def test_dense_methods_refuse_large_graphs():
    """gd on 3,000 rows would hold gigabytes of matrices: refused with the estimate, before allocating."""
    from cppmodel.area.limits import check_dense

    with pytest.raises(InputError, match="max_dense_mb"):
        check_dense(3000, 10, "gd", 2048)
    check_dense(100, 10, "gd", 2048)  # 100 rows: a few MB


def test_swap_without_endurance_is_an_error():
    """battery_swap_min means sorties, which need max_flight_time_min."""
    d = instance_dict()
    d["fleet"]["battery_swap_min"] = 5.0
    with pytest.raises(InputError, match="battery_swap_min' needs max_flight_time_min"):
        parse_instance(d, "x.toml")


def _rows_file(tmp_path, launch, rows):
    lines = ['name = "touching"', f"launch = {list(launch)}", "[fleet]", "uavs = 2", "speed_m_per_s = 12.5"]
    for a, b in rows:
        lines += ["[[rows]]", f"start = {list(a)}", f"end = {list(b)}"]
    path = tmp_path / "touching.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("launch, rows, phrase", [
    ((0.0, 0.0), [((0.0, 0.0), (100.0, 0.0)), ((0.0, 150.0), (100.0, 150.0))], "the launch point lies on an end of row 0"),
    ((0.0, -50.0), [((0.0, 0.0), (100.0, 0.0)), ((100.0, 0.0), (100.0, 150.0))], "rows 0 and 1 share the end"),
    ((0.0, -50.0), [((10.0, 10.0), (100.0, 10.0)), ((10.0, 10.0), (100.0, 10.0))], "rows 0 and 1 share the end"),
])
def test_coinciding_turning_points_are_refused(tmp_path, launch, rows, phrase):
    """A launch point on a row end (a landing or the row?), rows sharing an end or given twice:
    one sentence, exit 2, for every command that reads routes; 1 cm apart, the plan is valid."""
    path = _rows_file(tmp_path, launch, rows)
    for method in ("auto", "fast", "serpentine"):
        assert_one_line_error(cli("solve", path, "--method", method), phrase)
    # every point 1 cm (or more) off every other: the launch 1 cm aside, row i shifted by (i, i) cm
    moved = _rows_file(tmp_path, (launch[0] - 0.01, launch[1]),
                       [((a[0] + 0.01 * i, a[1] + 0.01 * i), (b[0] + 0.01 * i, b[1] + 0.01 * i))
                        for i, (a, b) in enumerate(rows)])
    proc = cli("solve", moved)
    assert proc.returncode == 0, proc.stderr


def test_a_launch_point_on_the_area_edge_at_a_row_end(tmp_path):
    """The launch on the boundary where a row ends (the helper's case): refused in one sentence."""
    d = instance_dict(launch=[100.0, 160.0], area={"polygon": [[100, 100], [1100, 100], [1100, 700], [100, 700]]},
                      sensor={"footprint_m": 150.0, "overlap": 0.2})
    from cppmodel.area.geometry import generate_rows
    inst = parse_instance(d, "edge.toml")
    rows = generate_rows(inst).rows
    assert any(min(abs(r.start[0] - 100.0) + abs(r.start[1] - 160.0), abs(r.end[0] - 100.0) + abs(r.end[1] - 160.0))
               < 1e-9 for r in rows), "the sweep should end a row at the launch point"
    with pytest.raises(InputError, match="the launch point lies on an end of row"):
        inst.graph(rows)


def test_output_names_too_long_for_the_file_system(tmp_path):
    """A 235-character instance file name gives mission names (named as the plan JSON) over 255 bytes:
    exit 2 before solving, nothing written (the JSON was written and the export failed with OSError
    before); a 215-character file stem still fits (the temporary name no longer repeats the whole name)."""
    inst = tmp_path / ("i" * 230 + ".toml")
    inst.write_text(TINY.read_text())
    out = tmp_path / "o"
    proc = cli("solve", inst, "--out", out, "--export", "kml", "--origin", "114.5,10.4", "--altitude", "90")
    assert_one_line_error(proc, "more than the 255 a file system allows")
    assert not out.exists() or not any(out.iterdir())
    stem = tmp_path / ("b" * 215 + ".toml")
    stem.write_text(TINY.read_text())
    assert cli("solve", stem, "--method", "serpentine", "--out", out).returncode == 0
    assert len(list(out.glob("b*"))) == 3


def test_negative_coordinates_after_point_flags(tmp_path):
    """West and south are negative: `--origin -70.6,-33.4` (argparse took it for a flag) works as
    `--origin=-70.6,-33.4` does."""
    from cppmodel.app.cli import _glue_points

    assert _glue_points(["solve", "x", "--origin", "-70.6,-33.4", "--uavs", "3"]) == \
        ["solve", "x", "--origin=-70.6,-33.4", "--uavs", "3"]
    assert _glue_points(["init", "a.geojson", "--launch", "-60,-40"]) == ["init", "a.geojson", "--launch=-60,-40"]
    proc = cli("solve", TINY, "--export", "kml", "--origin", "-70.6,-33.4", "--altitude", "90", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("args, phrase", [
    (["solve", DATA], "is a folder; a TOML instance file is expected"),
    (["solve", TINY, "--config", DATA], "is a folder; a TOML config file is expected"),
    (["evaluate", TINY, DATA], "is a folder; a plan JSON file is expected"),
])
def test_a_folder_given_as_a_file_is_said_to_be_one(args, phrase):
    """A folder where a file belongs was reported as 'no such file': it exists, so say what it is."""
    assert_one_line_error(cli(*args), phrase)


@pytest.mark.parametrize("args, phrase", [
    (["solve", TINY, "--method", "fast", "--model", "coverage"], "--model is a Pyomo model file for the MILP"),
    (["solve", TINY, "--out", ""], "--out needs a folder name"),
])
def test_flags_that_would_be_ignored_are_refused(args, phrase):
    """--model with a method that takes no model file, --out '': they were silently ignored."""
    assert_one_line_error(cli(*args), phrase)


def test_a_plan_that_fails_the_checker_exits_3_and_writes_nothing(monkeypatch, tmp_path, capsys):
    """A method of our own returning a broken plan (a row nobody flies): exit 3, one sentence
    naming the checker's finding, no traceback, and no plan file written."""
    import dataclasses

    from cppmodel.app.cli import main
    from cppmodel.methods import registry
    from cppmodel.plans.plan import make_plan

    def broken(problem, params, budget, seed):
        return make_plan(problem.graph, [[(0, False)], [(2, False)]], instance=problem.name, method="serpentine")

    monkeypatch.setitem(registry.METHODS, "serpentine",
                        dataclasses.replace(registry.METHODS["serpentine"], solve=broken))
    out = tmp_path / "plan.json"
    assert main(["solve", str(TINY), "--method", "serpentine", "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error, a plan failed the checker" in err
    assert "row 1 is flown 0 times" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
