"""Tests for ``cppmodel init`` (cppmodel.app.init): an instance TOML written for an area file."""

from __future__ import annotations

import argparse
import json
import math
import re
import tomllib

import pytest

from conftest import INSTANCES
from cppmodel.app.init import add_init_parser, write_instance_toml
from cppmodel.area.geometry import generate_rows
from cppmodel.area.reader import load_instance
from cppmodel.errors import InputError

GEO = INSTANCES / "geo"
LAUNCH = (114.4755, 10.3680)


def parser() -> argparse.ArgumentParser:
    """A parser with only the init command, as the CLI will have it."""
    p = argparse.ArgumentParser(prog="cppmodel")
    add_init_parser(p.add_subparsers(dest="command", required=True))
    return p


def init(*argv: str) -> int:
    args = parser().parse_args(["init", *map(str, argv)])
    return args.func(args)


@pytest.mark.parametrize("area", ["sand_cay.geojson", "sand_cay.kml"])
def test_written_instance_plans_the_area(tmp_path, area):
    """The TOML written for the cay's GeoJSON/KML loads and gives the rows of the instance typed by hand."""
    out = tmp_path / "sub" / "cay.toml"
    text = write_instance_toml(GEO / area, LAUNCH, instance_path=out)
    out.parent.mkdir()
    out.write_text(text)
    inst = load_instance(out)
    assert inst.crs == "EPSG:4326" and inst.launch == pytest.approx((inst.projector.to_local([LAUNCH])[0]))
    typed = generate_rows(load_instance(GEO / "sand_cay_lonlat.toml")).rows
    rows = generate_rows(inst).rows
    assert len(rows) == len(typed)
    assert all(math.dist(r.start, s.start) < 1e-6 and math.dist(r.end, s.end) < 1e-6 for r, s in zip(rows, typed))
    file = tomllib.loads(text)["area"]["file"]
    assert not file.startswith("/") and (out.parent / file).resolve() == (GEO / area).resolve()


def test_keys_are_documented_inline(tmp_path):
    """Every sensor and fleet key carries a comment saying what it is, with its unit."""
    text = write_instance_toml(GEO / "sand_cay.geojson", LAUNCH, instance_path=tmp_path / "x.toml")
    for key, words in {"footprint_m": "(m)", "overlap": "c in [0, 1)", "altitude_m": "(m)", "uavs": "M:",
                       "operators": "O:", "setup_time_min": "t_s:", "speed_m_per_s": "(m/s)"}.items():
        line = next(ln for ln in text.splitlines() if ln.startswith(f"{key} = "))
        assert "#" in line and words in line.split("#", 1)[1], line
    assert "# max_flight_time_min" in text and "# [wind]" in text and "# [[targets]]" in text
    assert 'sweep = "auto"' in text


def test_targets_on_a_real_area_use_the_footprint_rule(tmp_path):
    """init writes target_rule = "footprint", so a target's detection is where its row's strip images it
    (the paper's rule, the reader's default for its islands, can pick a row that passes far away)."""
    out = tmp_path / "x.toml"
    text = write_instance_toml(GEO / "sand_cay.geojson", LAUNCH, instance_path=out)
    out.write_text(text)
    assert tomllib.loads(text)["options"]["target_rule"] == "footprint"
    assert load_instance(out).target_rule == "footprint"


def test_eq1_camera_instead_of_a_footprint(tmp_path):
    """With a sensor width and focal length the file gives eq 1's inputs; the footprint follows."""
    text = write_instance_toml(GEO / "sand_cay.geojson", LAUNCH, instance_path=tmp_path / "x.toml",
                               sensor={"sensor_width_mm": 13.2, "focal_length_mm": 8.8, "altitude_m": 100.0})
    sensor = tomllib.loads(text)["sensor"]
    assert "footprint_m" not in sensor and sensor["sensor_width_mm"] == 13.2
    (tmp_path / "x.toml").write_text(text)
    assert load_instance(tmp_path / "x.toml").sensor.footprint_m == pytest.approx(150.0)


def test_command_writes_refuses_to_overwrite_and_forces(tmp_path, capsys):
    """`cppmodel init AREA --launch LON,LAT -o FILE`: writes it, prints its path; refuses to overwrite without --force."""
    out = tmp_path / "cay.toml"
    assert init(GEO / "sand_cay.geojson", "--launch", "114.4755,10.368", "-o", out, "--uavs", "3",
                "--operators", "2", "--speed", "15") == 0
    assert capsys.readouterr().out.strip() == str(out)
    inst = load_instance(out)
    assert (inst.fleet.uavs, inst.fleet.operators, inst.fleet.speed_m_per_s) == (3, 2, 15.0)
    with pytest.raises(InputError, match="exists; give another name or --force"):
        init(GEO / "sand_cay.geojson", "--launch", "114.4755,10.368", "-o", out)
    assert init(GEO / "sand_cay.geojson", "--launch", "114.4755,10.368", "-o", out, "--force", "--uavs", "1") == 0
    assert load_instance(out).fleet.uavs == 1


def test_ambiguous_area_file_fails_before_writing(tmp_path):
    """Two polygons and no --feature: the error lists them and nothing is written; --feature chooses."""
    feats = json.loads((GEO / "sand_cay.geojson").read_text())
    poly = feats["features"][0]
    other = json.loads(json.dumps(poly))
    other["properties"]["name"] = "Other cay"
    other["geometry"]["coordinates"] = [[[x, y - 0.01] for x, y in other["geometry"]["coordinates"][0]]]
    feats["features"].append(other)
    area = tmp_path / "two.geojson"
    area.write_text(json.dumps(feats))
    with pytest.raises(InputError, match=r"two.geojson: layer 'sand_cay' has 2 polygon features, feature 0 'Sand cay'"
                       r".*choose one with --feature") as exc:  # init's flag, not the instance's key area.feature
        init(area, "--launch", "114.4755,10.368")
    assert "area.feature" not in str(exc.value)
    assert not (tmp_path / "two.toml").exists()
    assert init(area, "--launch", "114.4755,10.358", "--feature", "Other cay") == 0
    text = (tmp_path / "two.toml").read_text()
    assert 'feature = "Other cay"' in text and load_instance(tmp_path / "two.toml").polygon


@pytest.mark.parametrize("launch", ["114.4", "a,b", "200,10", "114,-95"])
def test_bad_launch_is_one_sentence(tmp_path, launch):
    """--launch must be LON,LAT on the globe."""
    with pytest.raises(InputError, match="--launch must be LON,LAT"):
        init(GEO / "sand_cay.geojson", "--launch", launch, "-o", tmp_path / "x.toml")
    assert not (tmp_path / "x.toml").exists()


@pytest.mark.parametrize("flags, phrase", [
    (["--uavs", "0"], "--uavs must be an integer from 1 to 10,000, got 0"),
    (["--speed", "0"], "--speed must be a number from 0.01"),
    (["--overlap", "1"], "--overlap must be a number in [0, 1)"),
    (["--altitude", "-5"], "--altitude must be a number above 0"),
    (["--footprint", "0"], "--footprint must be a number above 0 and at most 1,000,000, got 0"),  # was 'from 0 to 1e+06'
    (["--speed", "2000"], "--speed must be a number from 0.01 to 1,000, got 2000"),
    (["--footprint", "100", "--sensor-width", "13.2", "--focal-length", "8.8", "--altitude", "100"],
     "--footprint 100 contradicts eq 1"),
])
def test_flags_are_checked_by_name(tmp_path, flags, phrase):
    """A bad flag is named (the message named the file init would have written), and nothing is written;
    a --footprint against the camera's eq 1 is refused (it was dropped)."""
    out = tmp_path / "x.toml"
    with pytest.raises(InputError, match=re.escape(phrase)):
        init(GEO / "sand_cay.geojson", "--launch", "114.4755,10.368", "-o", out, *flags)
    assert not out.exists()


def test_a_footprint_that_agrees_with_eq1_is_kept(tmp_path):
    """--footprint 150 with the camera that gives 150 m by eq 1: accepted."""
    args = ["--footprint", "150", "--sensor-width", "13.2", "--focal-length", "8.8", "--altitude", "100"]
    out = tmp_path / "x.toml"
    assert init(GEO / "sand_cay.geojson", "--launch", "114.4755,10.368", "-o", out, *args) == 0
    assert load_instance(out).sensor.footprint_m == pytest.approx(150.0)


def test_a_far_launch_names_the_flag_not_a_key_of_a_file_never_written(tmp_path):
    """--launch 2,300 km off (a sign slip): the sentence names --launch, and no instance file is written."""
    area = tmp_path / "cay.geojson"
    area.write_text((GEO / "sand_cay.geojson").read_text())
    with pytest.raises(InputError, match=r"^--launch is 2,293 km from the area") as exc:
        init(area, "--launch", "114.4755,-10.368")
    assert "key 'launch'" not in str(exc.value) and not (tmp_path / "cay.toml").exists()
