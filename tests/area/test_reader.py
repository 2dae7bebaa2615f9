"""Tests for cppmodel.area.reader: loading, validation and the messages bad input gets."""

from __future__ import annotations

import math
import re

import pytest

from conftest import DATA, INSTANCES, PRINTED, instance_dict, make_instance
from cppmodel.errors import InputError
from cppmodel.area.reader import load_instance, parse_instance

# each broken file in tests/data and the key (or phrase) its one-sentence message must name
BAD_FILES = {
    "bad_self_intersecting.toml": "area.polygon",
    "bad_degenerate_collinear.toml": "area.polygon",
    "bad_hole_outside.toml": "area.holes[0]",
    "bad_overlap_one.toml": "sensor.overlap",
    "bad_negative_speed.toml": "fleet.speed_m_per_s",
    "bad_zero_uavs.toml": "fleet.uavs",
    "bad_nan_number.toml": "fleet.setup_time_min",
    "bad_inf_speed.toml": "fleet.speed_m_per_s",
    "bad_inf_coordinate.toml": "area.polygon[1]",
    "bad_missing_fleet.toml": "fleet",
    "bad_missing_launch.toml": "launch",
    "bad_missing_speed.toml": "fleet.speed_m_per_s",
    "bad_uavs_string.toml": "fleet.uavs",
    "bad_launch_one_number.toml": "launch",
    "bad_target_outside.toml": "targets[0].position",
    "bad_repeated_priorities.toml": "targets.priority",
    "bad_zero_length_row.toml": "rows[1]",
    "bad_not_toml.toml": "not valid TOML",
}


SHIPPED = [INSTANCES / f"{n}.toml" for n in ("jinghong", "hongxiu", "dunqian_shazhou", "middle_reef")] + [
    PRINTED / f"{n}.toml" for n in ("jinghong_printed", "hongxiu_printed")]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_instances_load(path):
    """Every shipped instance loads, with a fleet, a launch point and either an area or rows."""
    inst = load_instance(path)
    assert inst.fleet.uavs >= 1 and inst.fleet.speed_m_per_s > 0
    assert (inst.polygon is not None and inst.sensor is not None) or inst.rows
    assert inst.path == str(path)


def test_jinghong_footprint_follows_eq1():
    """Jinghong's camera (13.2 mm sensor, 8.8 mm lens, 160 m) gives L = H a / b = 240 m."""
    inst = load_instance(INSTANCES / "jinghong.toml")
    assert inst.sensor.footprint_m == pytest.approx(160.0 * 13.2 / 8.8)
    assert inst.sensor.overlap == pytest.approx(0.2)


def test_targets_keep_file_order_and_are_searched_by_priority():
    """Targets keep the file's order (errors name the right [[targets]] entry); search follows priority."""
    from cppmodel.area.geometry import generate_rows
    from cppmodel.plans.targets import priority_rows, search_row

    targets = [{"name": "c", "position": [500, 300], "priority": 3},
               {"name": "a", "position": [600, 300], "priority": 1},
               {"name": "b", "position": [700, 300], "priority": 2}]
    inst = make_instance(targets=targets)
    assert [t.name for t in inst.targets] == ["c", "a", "b"]
    rows = generate_rows(inst).rows
    prio = priority_rows(inst, rows, "footprint")
    by_priority = sorted(inst.targets, key=lambda t: t.priority)
    first_rows = []
    for t in by_priority:
        r = search_row(t, rows, "footprint")[0]
        if r not in first_rows:
            first_rows.append(r)
    assert list(prio.rows) == first_rows


def test_target_error_names_the_file_entry(tmp_path):
    """A target outside the area is reported with its index in the file, not in priority order."""
    targets = [{"name": "in", "position": [500, 300], "priority": 2},
               {"name": "out", "position": [99999, 300], "priority": 1}]
    with pytest.raises(InputError, match=r"targets\[1\]\.position"):
        make_instance(targets=targets)


def test_closed_ring_is_accepted():
    """A polygon whose last point repeats the first is taken as the same ring."""
    poly = [[100.0, 100.0], [1100.0, 100.0], [1100.0, 700.0], [100.0, 700.0], [100.0, 100.0]]
    inst = make_instance(area={"polygon": poly})
    assert len(inst.polygon) == 4


def test_speed_list_per_uav():
    """A list of speeds gives one speed per UAV; a list of the wrong length is refused."""
    data = instance_dict()
    data["fleet"] = {"uavs": 2, "speed_m_per_s": [10.0, 15.0]}
    assert make_instance(data).fleet.speeds_m_per_s == (10.0, 15.0)
    data["fleet"] = {"uavs": 3, "speed_m_per_s": [10.0, 15.0]}
    with pytest.raises(InputError, match="fleet.speed_m_per_s"):
        make_instance(data)


def test_fleet_and_point_sentences_name_the_file_and_speak_the_files_language(tmp_path):
    """--uavs against a speed list names the file and the key; a TOML boolean is quoted as TOML's
    true (it read 'True'); one speed for two UAVs is 'speed' (it read '1 speeds'); in a lon/lat
    instance a target outside the area is quoted in degrees (it was in planning-frame metres) and
    a point with lat and lon swapped names its key (it named no file and no key)."""
    data = instance_dict()
    data["fleet"] = {"uavs": 2, "speed_m_per_s": [10.0, 15.0]}
    with pytest.raises(InputError, match=r"^.*: --uavs 3: key 'fleet.speed_m_per_s' lists 2 speeds, not all equal"):
        make_instance(data).with_fleet(3, None)
    data["fleet"] = {"uavs": 2, "speed_m_per_s": True}
    with pytest.raises(InputError, match="got true"):
        make_instance(data)
    data["fleet"] = {"uavs": 2, "speed_m_per_s": [10.0]}
    with pytest.raises(InputError, match="lists 1 speed for 2 UAVs"):
        make_instance(data)
    data["fleet"] = {"uavs": 2, "speed_m_per_s": [{"a": [True]}, "x"]}
    with pytest.raises(InputError, match=r"speed_m_per_s\[0\]' must be a number, got \{a = \[true\]\}"):
        make_instance(data)
    cay = (INSTANCES / "geo" / "sand_cay_lonlat.toml").read_text()
    for target, pattern in (("[114.5, 10.4]", r"key 'targets\[1\].position' \[114.5000000, 10.4000000\] must lie"),
                            ("[10.372, 114.48]", r"key 'targets\[1\].position' has the point \[10.372, 114.48\], which "
                                                 r"EPSG:4326 cannot place on the globe \(lon first")):
        path = tmp_path / "cay.toml"
        path.write_text(cay + f'\n[[targets]]\nname = "t"\nposition = {target}\npriority = 2\n')
        with pytest.raises(InputError, match=f"^{re.escape(str(path))}: {pattern}"):
            load_instance(path)


def test_with_fleet_overrides_size():
    """with_fleet changes M and O and keeps the speed; zero UAVs is refused."""
    inst = make_instance().with_fleet(3, 2)
    assert (inst.fleet.uavs, inst.fleet.operators) == (3, 2)
    assert inst.fleet.speeds_m_per_s == (12.5, 12.5, 12.5)
    with pytest.raises(InputError, match="number of UAVs"):
        make_instance().with_fleet(0, None)


@pytest.mark.parametrize("name, key", sorted(BAD_FILES.items()))
def test_bad_file_raises_input_error_naming_file_and_key(name, key):
    """Each broken file raises InputError with one sentence naming the file and the key."""
    path = DATA / name
    with pytest.raises(InputError) as err:
        load_instance(path)
    msg = str(err.value)
    assert str(path) in msg
    assert key in msg
    assert "\n" not in msg


def test_missing_file():
    """A path that does not exist raises InputError naming it."""
    with pytest.raises(InputError, match="no such instance file"):
        load_instance(DATA / "does_not_exist.toml")


def test_self_intersection_is_reported_as_such():
    """A bow-tie polygon is reported as self-intersecting, not as having no area."""
    with pytest.raises(InputError, match="(?i)self-intersection"):
        load_instance(DATA / "bad_self_intersecting.toml")


def test_collinear_polygon_is_reported_as_degenerate():
    """Collinear points are reported as an area-less polygon."""
    with pytest.raises(InputError, match="no area"):
        load_instance(DATA / "bad_degenerate_collinear.toml")


@pytest.mark.parametrize("fleet, key", [
    ({"uavs": 2, "speed_m_per_s": 0.0}, "fleet.speed_m_per_s"),
    ({"uavs": 2, "speed_m_per_s": math.nan}, "fleet.speed_m_per_s"),
    ({"uavs": 2, "speed_m_per_s": 12.5, "setup_time_min": -1.0}, "fleet.setup_time_min"),
    ({"uavs": 2, "speed_m_per_s": 12.5, "setup_time_min": math.inf}, "fleet.setup_time_min"),
    ({"uavs": 2, "speed_m_per_s": 12.5, "operators": 0}, "fleet.operators"),
    ({"uavs": 2.5, "speed_m_per_s": 12.5}, "fleet.uavs"),
    ({"uavs": True, "speed_m_per_s": 12.5}, "fleet.uavs"),
    ({"uavs": 2, "speed_m_per_s": "fast"}, "fleet.speed_m_per_s"),
    ({"uavs": 2, "speed_m_per_s": 12.5, "max_flight_time_min": 0.0}, "fleet.max_flight_time_min"),
    ({"uavs": 2, "speed_m_per_s": 12.5, "colour": "red"}, "fleet.colour"),
    ({"speed_m_per_s": 12.5}, "fleet.uavs"),
])
def test_bad_fleet_values(fleet, key):
    """Out-of-range, non-finite, mistyped, missing and unknown fleet keys are refused by name."""
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        make_instance(fleet=fleet)


@pytest.mark.parametrize("sensor, key", [
    ({"footprint_m": 200.0, "overlap": 1.0}, "sensor.overlap"),
    ({"footprint_m": 200.0, "overlap": -0.1}, "sensor.overlap"),
    ({"footprint_m": -5.0}, "sensor.footprint_m"),
    ({"footprint_m": math.inf}, "sensor.footprint_m"),
    ({"overlap": 0.2}, "sensor.footprint_m"),
    ({"sensor_width_mm": 13.2, "focal_length_mm": 8.8}, "sensor.altitude_m"),
])
def test_bad_sensor_values(sensor, key):
    """Bad camera values are refused by name (eq 1 and eq 2 need them)."""
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        make_instance(sensor=sensor)


@pytest.mark.parametrize("launch", [[1], [1, 2, 3], ["a", 0], [math.nan, 0.0], [0.0, -math.inf], "origin", [True, 0]])
def test_bad_launch_points(launch):
    """A launch point must be two finite numbers."""
    with pytest.raises(InputError, match="'launch'"):
        make_instance(launch=launch)


def test_unknown_top_level_key():
    """An unknown top-level key is refused with the list of allowed keys."""
    with pytest.raises(InputError, match="allowed"):
        make_instance(colour="blue")


def test_area_or_rows_needed():
    """Without [[rows]] both [area] and [sensor] are needed."""
    data = instance_dict()
    del data["sensor"]
    with pytest.raises(InputError, match="area"):
        parse_instance(data, "<x>")


def test_target_in_hole_is_refused():
    """A target inside a hole is outside the area."""
    area = {"polygon": [[0, 0], [1000, 0], [1000, 1000], [0, 1000]],
            "holes": [[[400, 400], [600, 400], [600, 600], [400, 600]]]}
    with pytest.raises(InputError, match=r"targets\[0\]\.position"):
        make_instance(area=area, targets=[{"name": "t", "position": [500, 500], "priority": 1}])


def test_overlapping_holes_are_refused():
    """Two holes that overlap make an invalid area."""
    area = {"polygon": [[0, 0], [1000, 0], [1000, 1000], [0, 1000]],
            "holes": [[[100, 100], [600, 100], [600, 600], [100, 600]],
                      [[400, 400], [900, 400], [900, 900], [400, 900]]]}
    with pytest.raises(InputError, match="area.holes"):
        make_instance(area=area)


@pytest.mark.parametrize("targets, key", [
    ([{"name": "t", "position": [500, 300]}], r"targets\[0\]\.priority"),
    ([{"name": "t", "position": [500, 300], "priority": 0}], r"targets\[0\]\.priority"),
    ([{"name": "t", "priority": 1}], r"targets\[0\]\.position"),
    ([{"name": "t", "position": [500, 300], "priority": "first"}], r"targets\[0\]\.priority"),
    ([{"name": "t", "position": [500, 300], "priority": 1}, {"name": "t", "position": [600, 300], "priority": 2}],
     r"targets\.name' must be distinct \(the plan reports each target by its name; .*\); \['t'\] repeated"),
])
def test_bad_targets(targets, key):
    """Targets need a position inside the area and a positive integer priority."""
    with pytest.raises(InputError, match=key):
        make_instance(targets=targets)


@pytest.mark.parametrize("options, key", [
    ({"sweep": "spiral"}, "options.sweep"),
    ({"extend_rows": "yes"}, "options.extend_rows"),
    ({"target_rule": "nearest"}, "options.target_rule"),
    ({"bogus": 1}, "options.bogus"),
])
def test_bad_options(options, key):
    """Unknown options and option values are refused by name."""
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        make_instance(options=options)


@pytest.mark.parametrize("patch, key", [
    ({"fleet": {"uavs": 2, "speed_m_per_s": 1e-300}}, "fleet.speed_m_per_s"),
    ({"fleet": {"uavs": 2, "speed_m_per_s": [12.5, 1e300]}}, "fleet.speed_m_per_s[1]"),
    ({"fleet": {"uavs": 9223372036854775807, "speed_m_per_s": 12.5}}, "fleet.uavs"),
    ({"fleet": {"uavs": 2, "operators": 10 ** 12, "speed_m_per_s": 12.5}}, "fleet.operators"),
    ({"sensor": {"sensor_width_mm": 1e300, "focal_length_mm": 1e-300, "altitude_m": 1e300}},
     "sensor.sensor_width_mm"),
    ({"sensor": {"footprint_m": 1e300}}, "sensor.footprint_m"),
])
def test_absurd_numbers_are_refused_by_name(patch, key):
    """Values that are typos (a speed of 1e-300 m/s, 9e18 UAVs, an infinite eq 1 footprint): one sentence
    naming the key, before the arithmetic over- or underflows (it raised ZeroDivisionError, MemoryError)."""
    with pytest.raises(InputError, match=re.escape(f"key '{key}'")):
        parse_instance(instance_dict(**patch), "x.toml")


@pytest.mark.parametrize("key, value, said", [("crs", "EPSG:99999", "key 'crs': crs 'EPSG:99999' is not"),
                                              ("local_crs", "EPSG:4326", "key 'local_crs': local_crs 'EPSG:4326' is not")])
def test_a_bad_crs_is_named_as_the_crs_not_the_polygon(tmp_path, key, value, said):
    """A crs pyproj does not know, or a local_crs not in metres: the key named is that one (the frame's
    sentence had put every error on area.polygon)."""
    text = (INSTANCES / "geo" / "sand_cay_lonlat.toml").read_text()
    line = f'{key} = "{value}"'
    text = "\n".join(line if ln.startswith(f"{key} =") else ln for ln in text.splitlines())
    if line not in text:
        text = line + "\n" + text
    path = tmp_path / "cay.toml"
    path.write_text(text + "\n")
    with pytest.raises(InputError, match=re.escape(said)):
        load_instance(path)
