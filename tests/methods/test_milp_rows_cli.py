"""The row models through the command line: milp, milp-priority and dat, against the exact DP."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from conftest import DATA, INSTANCES, assert_one_line_error, cli, cli_json

HONGXIU = INSTANCES / "printed" / "hongxiu_printed.toml"


@pytest.mark.parametrize("model", ["coverage_rows", str(INSTANCES.parent / "models" / "coverage_rows.py")])
def test_milp_with_the_row_model_proves_the_dp_optimum(model):
    """--method milp --model coverage_rows (by name or file): optimal, equal to exact."""
    d, proc = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "milp", "--model", model)
    ex, _ = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "exact")
    assert proc.returncode == 0 and d["status"] == "optimal"
    assert d["makespan_min"] == pytest.approx(ex["makespan_min"], abs=1e-5)


def test_milp_priority_proves_the_targets_first_optimum():
    """--method milp-priority (models/priority_rows.py) equals priority-exact."""
    d, proc = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "milp-priority")
    ex, _ = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "priority-exact")
    assert proc.returncode == 0 and d["status"] == "optimal"
    assert d["makespan_min"] == pytest.approx(ex["makespan_min"], abs=1e-5)


def test_warm_start_and_cutoff_from_the_config(tmp_path):
    """[milp] warm_start and cutoff: the same proven optimum."""
    cfg = tmp_path / "c.toml"
    cfg.write_text('[milp]\nmodel = "coverage_rows"\nwarm_start = true\ncutoff = true\n')
    d, proc = cli_json("solve", DATA / "tiny_rows6_3uav.toml", "--method", "milp", "--config", cfg)
    ex, _ = cli_json("solve", DATA / "tiny_rows6_3uav.toml", "--method", "exact")
    assert proc.returncode == 0 and d["status"] == "optimal"
    assert d["makespan_min"] == pytest.approx(ex["makespan_min"], abs=1e-5)


@pytest.mark.skipif(shutil.which("pyomo") is None, reason="the pyomo command is not on PATH")
def test_dat_for_the_row_model_runs_under_pyomo_solve(tmp_path):
    """cppmodel dat --model rows writes a .dat that `pyomo solve models/coverage_rows.py` proves."""
    dat = tmp_path / "hx.dat"
    assert cli("dat", HONGXIU, "--model", "rows", "--uavs", "2", "-o", dat).returncode == 0
    r = subprocess.run(["pyomo", "solve", str(INSTANCES.parent / "models" / "coverage_rows.py"), str(dat),
                        "--solver=highs"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "optimal" in (tmp_path / "results.yml").read_text()


def test_wind_with_the_row_model_is_one_sentence_and_exit_2(tmp_path):
    """A wind makes times direction-dependent: the row model refuses, naming the instance's file and key
    (it had named the instance's name) and --model coverage."""
    windy = tmp_path / "windy.toml"
    windy.write_text((DATA / "tiny_rows3.toml").read_text().replace('name = "tiny three rows"', 'name = "windy rows"')
                     + "\n[wind]\nspeed_m_per_s = 4.0\nfrom_deg = 270.0\n")
    proc = cli("solve", windy, "--method", "milp", "--model", "coverage_rows")
    assert_one_line_error(proc, f"{windy}: key 'wind'")
    assert "--model coverage " in proc.stderr and "same both ways" in proc.stderr
    assert cli("solve", windy, "--method", "milp", "--model", "coverage").returncode == 0


def test_a_model_file_of_your_own_says_sym_batch_is_off(tmp_path):
    """--model my_rows.py (a copy of coverage_rows.py): sym_batch deactivated, said on stderr and in the plan."""
    mine = tmp_path / "my_rows.py"
    mine.write_text((INSTANCES.parent / "models" / "coverage_rows.py").read_text())
    d, proc = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "milp", "--model", mine)
    assert proc.returncode == 0 and d["status"] == "optimal"
    assert "sym_batch deactivated" in proc.stderr and "sym_batch deactivated" in d["message"]
    assert d["stats"]["sym_batch"] == "deactivated"
    shipped, proc = cli_json("solve", HONGXIU, "--uavs", "3", "--operators", "2", "--method", "milp",
                             "--model", "coverage_rows")
    assert shipped["stats"]["sym_batch"] == "active" and "sym_batch" not in proc.stderr
    assert shipped["makespan_min"] == pytest.approx(d["makespan_min"], abs=1e-5)
