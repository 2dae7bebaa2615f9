"""No mission from a bad plan: `export` and `solve --export` refuse edited, empty or failing plans."""

from __future__ import annotations

import copy
import json

import pytest

from conftest import INSTANCES, cli, cli_json
from cppmodel.errors import PlanRejected
from cppmodel.app.export import export_plan
from cppmodel.plans.planfile import plan_checksum, verify_plan, with_checksum

CAY = INSTANCES / "geo" / "sand_cay_lonlat.toml"


@pytest.fixture(scope="module")
def cay_plan() -> dict:
    """A plan `cppmodel solve --json` wrote for the lon/lat cay."""
    d, proc = cli_json("solve", CAY, "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    return d


def test_a_solved_plan_passes_and_exports(cay_plan, tmp_path):
    """What solve writes verifies and becomes a mission."""
    assert verify_plan(cay_plan) == []
    assert export_plan(cay_plan, "kml", tmp_path)


def _tampered(plan: dict, how: str) -> dict:
    d = copy.deepcopy(plan)
    u = next(x for x in d["uavs"] if x["route"])
    if how == "row missing":
        u["route"] = u["route"][:1] + u["route"][3:]
        u["rows"], u["reversed"] = u["rows"][1:], u["reversed"][1:]
    elif how == "row twice":
        u["route"] = u["route"][:3] + u["route"][1:3] + u["route"][3:]
        u["rows"], u["reversed"] = u["rows"][:1] + u["rows"], u["reversed"][:1] + u["reversed"]
    elif how == "waypoint moved 500 m":
        u["route"][1] = [u["route"][1][0] + 0.0046, u["route"][1][1]]  # ~500 m east at 10 deg N
    elif how == "status infeasible":
        d["status"] = "infeasible"
    elif how == "point far away":
        u["route"][1] = [1e15, 1e15]
    elif how == "no checksum":
        d.pop("plan_sha256")
    return d


@pytest.mark.parametrize("how", ["row missing", "row twice", "waypoint moved 500 m", "status infeasible",
                                 "point far away", "no checksum"])
def test_tampered_plans_are_refused(cay_plan, tmp_path, how):
    """Each kind of bad plan is refused, with the reason, and no file is written."""
    bad = _tampered(cay_plan, how)
    assert verify_plan(bad)
    with pytest.raises(PlanRejected, match="cannot become a mission"):
        export_plan(bad, "qgc", tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("how", ["row missing", "row twice", "waypoint moved 500 m"])
def test_a_recomputed_checksum_does_not_fool_the_checker(cay_plan, how):
    """Even with its checksum recomputed, an inconsistent plan fails the independent checker."""
    bad = with_checksum(_tampered(cay_plan, how))
    assert bad["plan_sha256"] == plan_checksum(bad)
    assert verify_plan(bad)


def test_cli_export_exits_1_and_writes_nothing(cay_plan, tmp_path):
    """`cppmodel export` of an edited plan: exit 1, one sentence, no file."""
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(_tampered(cay_plan, "waypoint moved 500 m")))
    out = tmp_path / "out"
    proc = cli("export", path, "--format", "qgc", "--out", out)
    assert proc.returncode == 1, proc.stderr
    assert "changed after cppmodel wrote it" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() or list(out.iterdir()) == []


def test_cli_export_of_a_solved_plan_works(cay_plan, tmp_path):
    """The plan solve wrote exports in every format."""
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(cay_plan))
    for fmt in ("qgc", "wpl", "kml", "geojson"):
        proc = cli("export", path, "--format", fmt, "--out", tmp_path / "out")
        assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("key, value", [("operators", 0), ("operators", True), ("max_flight_time_min", "x"),
                                        ("setup_time_min", -1.0), ("launch", [float("nan"), 0.0]),
                                        ("battery_swap_min", float("inf")), ("route point", [1e308, 1e308])])
def test_hand_edited_fleet_values_with_a_new_checksum_are_refused(cay_plan, tmp_path, key, value):
    """Re-hashed plans with values no fleet has (0 operators divided by zero, a 1e308 point overflowed):
    refused with the reason, like any plan that must not be flown, and nothing written."""
    bad = copy.deepcopy(cay_plan)
    if key == "route point":
        next(u for u in bad["uavs"] if u["route"])["route"][1] = value
    else:
        bad[key] = value
    bad = with_checksum({k: v for k, v in bad.items() if k != "plan_sha256"})
    assert verify_plan(bad)
    with pytest.raises(PlanRejected, match="cannot become a mission"):
        export_plan(bad, "qgc", tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_solve_export_flags_and_outputs_as_one_set(tmp_path):
    """solve: --origin/--altitude without --export are refused (they would be ignored); --export names
    the mission files it wrote; a folder in the way of one output writes none of them, in one sentence."""
    from conftest import assert_one_line_error

    assert_one_line_error(cli("solve", CAY, "--altitude", "90"), "--altitude is for the mission files of --export")
    assert_one_line_error(cli("solve", CAY, "--origin", "1,2"), "--origin is for the mission files of --export")
    out = tmp_path / "out"
    proc = cli("solve", CAY, "--out", out, "--export", "wpl", "--quiet")
    assert proc.returncode == 0, proc.stderr
    written = sorted(p.name for p in out.glob("*.waypoints"))
    assert written and proc.stderr.count("wrote ") == 1 and all(name in proc.stderr for name in written)
    blocked = tmp_path / "blocked"
    (blocked / f"{CAY.stem}_auto.html").mkdir(parents=True)
    assert_one_line_error(cli("solve", CAY, "--out", blocked, "--export", "qgc", "--quiet"), "in the way")
    assert [p.name for p in blocked.iterdir()] == [f"{CAY.stem}_auto.html"]
    assert_one_line_error(cli("export", out / f"{CAY.stem}_auto.json", "--format", "kml", "--out", ""), "--out")


def test_an_edited_instance_is_seen_from_any_folder(tmp_path):
    """The plan names its instance file absolutely, so export sees an edit made after solving from
    whatever folder it runs in (it used to check the name as typed, relative to the folder)."""
    inst = tmp_path / "cay.toml"
    inst.write_text(CAY.read_text(encoding="utf-8"), encoding="utf-8")
    d, proc = cli_json("solve", "cay.toml", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert d["instance_file"] == str(inst)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d), encoding="utf-8")
    inst.write_text(inst.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    proc = cli("export", plan, "--format", "kml", "--out", tmp_path / "m", cwd=CAY.parent)
    assert proc.returncode == 1 and "changed after the plan was made" in proc.stderr


def test_missions_in_a_wind_fly_the_planned_times(tmp_path):
    """With a wind every leg is preceded by MAV_CMD_DO_CHANGE_SPEED (ground speed) at the speed the plan's
    airspeed makes good on that course: flying each leg's geodesic length at it gives each sortie's
    planned minutes (pyproj's geodesic, not cppmodel's frame); without a wind one such item, before the
    first leg, sets the planned speed itself (without it the vehicle flew its own default speed)."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    text = CAY.read_text(encoding="utf-8")
    windy = tmp_path / "windy.toml"
    windy.write_text(text + '\n[wind]\nspeed_m_per_s = 5.0\nfrom_deg = 300.0\n'
                     if "[wind]" not in text else text, encoding="utf-8")
    for inst, wind in ((windy, True), (CAY, False)):
        out = tmp_path / ("w" if wind else "calm")
        d, proc = cli_json("solve", inst, "--out", out, "--export", "wpl")
        assert proc.returncode == 0, proc.stderr
        for u in d["uavs"]:
            minutes = u["sorties"] or [u["flight_min"]]
            files = sorted(out.glob(f"*_uav{u['uav']}*.waypoints"))
            assert len(files) == len(minutes)
            for path, planned in zip(files, minutes):
                rows = [line.split("\t") for line in path.read_text().splitlines()[1:]]
                home = (float(rows[0][9]), float(rows[0][8]))
                speeds = [r for r in rows if r[3] == "178"]
                assert len(speeds) > 1 if wind else [r[5] for r in speeds] == [f"{u['speed_m_per_s']:.3f}"]
                assert rows[2][3] == "178" and all(r[4] == "1" for r in speeds)  # speed type: ground speed
                pos, g, seconds = home, None, 0.0
                for r in rows[2:]:
                    if r[3] == "178":
                        g = float(r[5])
                        continue
                    nxt = home if r[3] == "20" else (float(r[9]), float(r[8]))
                    seconds += geod.inv(*pos, *nxt)[2] / g
                    pos = nxt
                assert seconds / 60 == pytest.approx(planned, rel=2e-4)


def test_solve_keeps_its_outputs_when_the_export_is_refused(tmp_path, monkeypatch, capsys):
    """A plan the mission check refuses (exit 1, no mission) still leaves solve's plan JSON, table and map,
    which say why; nothing of the missions is written."""
    import cppmodel.app.export as export
    from cppmodel.app.cli import main

    monkeypatch.setattr(export, "verify_plan", lambda plan: ["a refusal for this test"])
    out = tmp_path / "out"
    assert main(["solve", str(CAY), "--out", str(out), "--export", "qgc", "--quiet"]) == 1
    assert "a refusal for this test" in capsys.readouterr().err
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(f"{CAY.stem}_auto{x}" for x in (".html", ".json", "_turning_points.csv"))


def test_a_metric_plan_remembers_the_origin_its_missions_were_put_at(tmp_path):
    """solve --export --origin on a metric instance records the origin in the plan (origin_lonlat), so a
    later export of that plan in another format needs no --origin and lands on the same points."""
    from conftest import INSTANCES

    out = tmp_path / "out"
    d, proc = cli_json("solve", INSTANCES / "hongxiu.toml", "--out", out, "--export", "wpl", "--origin", "114.48,10.37")
    assert proc.returncode == 0, proc.stderr
    assert d["origin_lonlat"] == [114.48, 10.37] and verify_plan(d) == []
    plan = next(out.glob("*_auto.json"))
    assert json.loads(plan.read_text())["origin_lonlat"] == [114.48, 10.37]
    again = tmp_path / "again"
    proc = cli("export", plan, "--format", "wpl", "--out", again)
    assert proc.returncode == 0, proc.stderr
    first = {p.name: p.read_text() for p in out.glob("*.waypoints")}
    assert first and {p.name: p.read_text() for p in again.glob("*.waypoints")} == first
    plain, _ = cli_json("solve", INSTANCES / "hongxiu.toml")
    assert "origin_lonlat" not in plain


def test_a_plan_without_routes_is_refused_by_its_status(tmp_path):
    """A plan solve wrote without routes (no_solution: exact above its row limit) is refused by export
    and evaluate for what it is, exit 1, as the README's exit table says; before, its empty route
    list was taken for a malformed file (exit 2), and evaluate raised a traceback."""
    jing = INSTANCES / "jinghong.toml"
    cfg = tmp_path / "small.toml"
    cfg.write_text("[exact]\nmax_rows = 4\n")
    d, proc = cli_json("solve", jing, "--method", "exact", "--config", cfg)
    assert proc.returncode == 1 and d["status"] == "no_solution" and d["uavs"] == []
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(d))
    out = tmp_path / "out"
    proc = cli("export", path, "--format", "qgc", "--out", out, "--origin", "114,10")
    assert proc.returncode == 1 and "cannot become a mission: its status is 'no_solution'" in proc.stderr
    assert "Traceback" not in proc.stderr and (not out.exists() or list(out.iterdir()) == [])
    proc = cli("evaluate", jing, path)
    assert proc.returncode == 1 and "NOT VALID" in proc.stdout and "no routes to evaluate" in proc.stdout
    assert "Traceback" not in proc.stderr


def test_an_origin_that_contradicts_the_plans_is_refused(tmp_path):
    """A metric plan that solve --export placed keeps its origin_lonlat: an --origin 2.2 km away was
    taken silently, and the folder held missions of two places; the same origin is accepted."""
    out = tmp_path / "out"
    d, proc = cli_json("solve", INSTANCES / "hongxiu.toml", "--out", out, "--export", "qgc", "--origin", "114.48,10.37")
    assert proc.returncode == 0, proc.stderr
    plan = next(out.glob("*_auto.json"))
    proc = cli("export", plan, "--format", "wpl", "--out", out, "--origin", "114.50,10.37")
    assert proc.returncode == 2 and "contradicts plan 'Hongxiu Island''s origin_lonlat 114.48,10.37" in proc.stderr
    assert not list(out.glob("*.waypoints"))
    assert cli("export", plan, "--format", "wpl", "--out", out, "--origin", "114.48,10.37").returncode == 0


def test_one_folder_holds_one_set_of_missions(tmp_path):
    """The same routes solved again are the same missions: their formats stay side by side (a new
    solve time had made them another plan, and its qgc files were deleted); the same plan at
    another altitude is another set, which removes the first's files in every format."""
    work = tmp_path / "w"
    work.mkdir()
    inst = work / "cay.toml"
    inst.write_text(CAY.read_text(encoding="utf-8"), encoding="utf-8")
    for fmt in ("qgc", "kml"):
        proc = cli("solve", inst, "--method", "exact", "--export", fmt, cwd=work)
        assert proc.returncode == 0, proc.stderr
    assert {p.suffix for p in work.glob("cay_exact*")} == {".plan", ".kml"}
    d, proc = cli_json("solve", inst, "--method", "exact", "--out", work)
    plan = work / "cay_exact.json"
    proc = cli("export", plan, "--format", "wpl", "--out", work, "--altitude", "150")
    assert proc.returncode == 0, proc.stderr
    assert {p.suffix for p in work.glob("cay_exact*") if p.suffix != ".json"} == {".waypoints", ".html", ".csv"}
    assert "removed" in proc.stderr


def test_missions_are_named_as_their_plan_json(tmp_path):
    """Two instances of one name (init names both after the area file: with and without wind) give
    missions named as their plan JSONs, side by side (the second had replaced the first's missions,
    beside the first's plan JSON)."""
    text = CAY.read_text(encoding="utf-8")
    calm, windy = tmp_path / "reef.toml", tmp_path / "reef_wind.toml"
    calm.write_text(text, encoding="utf-8")
    windy.write_text(text + '\n[wind]\nspeed_m_per_s = 4.0\nfrom_deg = 200.0\n', encoding="utf-8")
    out = tmp_path / "shared"
    for inst in (calm, windy):
        proc = cli("solve", inst, "--method", "exact", "--out", out, "--export", "qgc")
        assert proc.returncode == 0, proc.stderr
    for stem in ("reef_exact", "reef_wind_exact"):
        assert (out / f"{stem}.json").is_file() and list(out.glob(f"{stem}_uav*.plan"))
        speeds = {json.loads(p.read_text())["mission"]["items"][1]["params"][1] for p in out.glob(f"{stem}_uav*.plan")}
        assert (len(speeds) > 1) == (stem == "reef_wind_exact")  # calm: one speed (the planned one) per file


def test_an_edited_area_file_is_seen(tmp_path):
    """The plan records its [area] file's sha256: an area file edited after solve is refused like an
    edited instance (its missions were written for the old area)."""
    geo = INSTANCES / "geo"
    for name in ("sand_cay_geojson.toml", "sand_cay.geojson"):
        (tmp_path / name).write_text((geo / name).read_text(encoding="utf-8"), encoding="utf-8")
    d, proc = cli_json("solve", tmp_path / "sand_cay_geojson.toml", "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    assert d["area_file"] == str((tmp_path / "sand_cay.geojson").resolve()) and verify_plan(d) == []
    area = tmp_path / "sand_cay.geojson"
    area.write_text(area.read_text(encoding="utf-8").replace("114.4", "114.5", 1), encoding="utf-8")
    assert verify_plan(d) == [f"its area file {area.resolve()} changed after the plan was made (the rows came "
                              "from it); solve again"]


def test_a_shapefiles_new_prj_is_an_edited_area(tmp_path):
    """A Shapefile is read with its sidecars: a new .prj moves the area (another CRS), so the plan's
    area_file_sha256 covers them and export refuses the plan afterwards (only the .shp was hashed)."""
    from shapely.geometry import Polygon

    from cppmodel.app.report import plan_dict
    from cppmodel.area.reader import parse_instance
    from cppmodel.pipeline import run

    from area.test_vector import BASE, HOLE, SHELL, ogr
    shp = ogr(tmp_path / "cay.shp", "ESRI Shapefile", [Polygon(SHELL, [HOLE])], ["Cay"])
    inst = parse_instance(dict(BASE, area={"file": "cay.shp"}), str(tmp_path / "cay.toml"))
    d = plan_dict(run(inst, "exact"))
    assert d["area_file"] == str(shp.resolve()) and d["area_file_sha256"]
    (tmp_path / "cay.prj").write_text((tmp_path / "cay.prj").read_text() + " ", encoding="utf-8")
    assert verify_plan(d) and "its area file" in verify_plan(d)[0]
