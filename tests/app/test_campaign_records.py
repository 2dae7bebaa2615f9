"""What a campaign records and refuses: the code that solved each task in its key and its row, a
moved folder resumed, the summary's counts by outcome and family, the fleet a grid gives checked,
a bad grid leaving no folder, one client per folder, the exit status of failed tasks, SIGTERM."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from cppmodel.app.campaign import COLUMNS, Task, expand_grid, summarize, task_key
from cppmodel.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


def test_the_key_follows_the_code_and_the_row_names_it(tmp_path, monkeypatch):
    """The package version stays 0.1.0 from commit to commit: the code's own hash is in the key (a
    result of other code was served as this code's), and each row names version and code."""
    import cppmodel.app.campaign.task as task
    from cppmodel.app.campaign.worker import run_task

    data = (DATA / "tiny_rows3.toml").read_bytes()
    t = Task(str(DATA / "tiny_rows3.toml"), "exact", 2, 1)
    before = task_key(t, data)
    code = task.code_sha256()
    assert len(code) == 64 and int(code, 16) >= 0
    monkeypatch.setattr(task, "code_sha256", lambda: "0" * 64)
    assert task_key(t, data) != before
    monkeypatch.undo()
    row = run_task(t, data)
    assert row["status"] == "optimal" and row["code_sha256"] == code[:16] and row["cppmodel_version"]
    assert row["targets_first"] is False  # no targets


def test_the_row_says_whether_the_targets_went_first():
    """fast and auto solve eqs 10-11 where the instance has targets, eqs 3-9 where not; exact never:
    the method's name alone does not tell a table's reader which problem a row solved."""
    from cppmodel.app.campaign.worker import run_task

    hongxiu = ROOT / "instances" / "hongxiu.toml"
    data = hongxiu.read_bytes()
    got = {m: run_task(Task(str(hongxiu), m, 3, 2, 0 if m == "fast" else None), data)["targets_first"]
           for m in ("fast", "exact", "priority-exact")}
    assert got == {"fast": True, "exact": False, "priority-exact": True}


def test_a_campaign_moved_with_its_files_keeps_its_keys(tmp_path):
    """An area file and a model file are hashed by name and contents, not by where they lie: a
    campaign folder moved with its instances resumed by running its tasks again."""
    geo = ROOT / "instances" / "geo"
    keys = []
    for where in ("P1", "P2"):
        d = tmp_path / where
        (d / "m").mkdir(parents=True)
        shutil.copy(geo / "sand_cay_geojson.toml", d / "cay.toml")
        shutil.copy(geo / "sand_cay.geojson", d / "sand_cay.geojson")
        shutil.copy(ROOT / "models" / "coverage_rows.py", d / "m" / "rows.py")
        t = Task(str(d / "cay.toml"), "milp", 2, 1, None, {"milp": {"model": str(d / "m" / "rows.py")}}, "a")
        keys.append(task_key(t, (d / "cay.toml").read_bytes()))
    assert keys[0] == keys[1]


def _rows(**cols) -> pd.DataFrame:
    n = len(next(iter(cols.values())))
    base = {c: [None] * n for c in COLUMNS}
    return pd.DataFrame({**base, **cols})


def test_the_summary_counts_outcomes_and_keeps_families_apart():
    """tasks = solved + no_plan + failed (a no_solution had counted as neither, silently left out of
    the medians); two families of one size are two rows (they had been one); means and extremes."""
    f = _rows(config=["default"] * 6, method=["exact"] * 6, family=["round", "round", "round", "long", "long", ""],
              rows=[6] * 6, uavs=[2] * 6, operators=[1] * 6, key=list("abcdef"),
              instance_file=["r1", "r2", "r3", "l1", "l2", "i1"],
              status=["optimal", "no_solution", "error", "optimal", "optimal", "infeasible"],
              makespan_min=[10.0, None, None, 12.0, 14.0, None], gap=[0.0, None, None, 0.0, 0.1, None],
              wall_seconds=[1.0, 2.0, 3.0, 1.0, 3.0, 1.0], solve_seconds=[0.5] * 6, peak_mb=[50.0] * 6)
    s = summarize(f).set_index("family")
    assert list(s.index) == ["", "long", "round"]
    assert (s.tasks == s.solved + s.no_plan + s.failed).all()
    assert s.loc["round", ["tasks", "solved", "no_plan", "failed"]].tolist() == [3, 1, 1, 1]
    assert s.loc["", ["solved", "no_plan"]].tolist() == [0, 1]
    long = s.loc["long"]
    assert (long.makespan_min, long.makespan_mean_min, long.makespan_best_min, long.makespan_worst_min) == \
        (13.0, 13.0, 12.0, 14.0)
    assert long.gap_max == pytest.approx(0.1) and long.wall_max_seconds == 3.0


def test_a_fleet_an_island_cannot_fly_is_refused_by_the_grid(tmp_path):
    """A fleet size against an island that lists its UAVs' speeds: one sentence naming the grid and
    the island (every task had become an error row naming --uavs)."""
    inst = tmp_path / "speeds.toml"
    text = (DATA / "tiny_rows3.toml").read_text(encoding="utf-8")
    inst.write_text(text.replace("speed_m_per_s = 12.5", "speed_m_per_s = [12.5, 10.0]"), encoding="utf-8")
    g = tmp_path / "g.toml"
    g.write_text(f'methods = ["exact"]\n[[fleets]]\nuavs = 3\noperators = 1\n[[islands]]\nname = "mixed"\n'
                 f'instance = "{inst}"\n', encoding="utf-8")
    with pytest.raises(InputError) as exc:
        expand_grid(g, tmp_path)
    assert str(g) in str(exc.value) and "'mixed'" in str(exc.value) and "3 UAVs" in str(exc.value)


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cppmodel.app.cli", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def test_a_bad_grid_or_flag_leaves_no_folder(tmp_path):
    """A bad grid (after its families were written) or a bad flag: exit 2, and no campaign folder made."""
    g = tmp_path / "g.toml"
    g.write_text('methods = ["exact"]\nseeds = [0]\n[[fleets]]\nuavs = -2\n[[families]]\nname = "f"\nsizes = [4]\n',
                 encoding="utf-8")
    ok = tmp_path / "ok.toml"
    ok.write_text('methods = ["exact"]\n[[fleets]]\nuavs = 2\n[[families]]\nname = "f"\nsizes = [4]\n',
                  encoding="utf-8")
    for grid, flags in ((g, ()), (ok, ("--workers", "0"))):
        out = tmp_path / f"camp-{grid.stem}"
        proc = _cli("bench", str(grid), "--out", str(out), "--quiet", *flags)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert not out.exists()


def test_one_client_per_campaign_folder(tmp_path):
    """A second client on a folder that a running one holds: exit 2, one sentence (both had run every
    task); the lock is the kernel's, so a killed client leaves none."""
    pytest.importorskip("fcntl")
    from cppmodel.app.campaign.folder import one_client

    g = tmp_path / "g.toml"
    g.write_text(f'methods = ["exact"]\n[[fleets]]\nuavs = 2\n[[islands]]\nname = "a"\n'
                 f'instance = "{DATA / "tiny_rows3.toml"}"\n', encoding="utf-8")
    out = tmp_path / "camp"
    with one_client(out):
        proc = _cli("bench", str(g), "--out", str(out), "--quiet")
    assert proc.returncode == 2 and "another client runs this campaign now" in proc.stderr
    assert f"(process {os.getpid()})" in proc.stderr and not (out / "tasks").exists()
    proc = _cli("bench", str(g), "--out", str(out), "--quiet", "--workers", "1")
    assert proc.returncode == 0, proc.stderr


def test_failed_tasks_make_the_exit_status_1(tmp_path):
    """bench exits 1 when a task of the campaign failed (a timeout here), so that 'bench && publish'
    publishes no incomplete table; the tables are written all the same."""
    g = tmp_path / "g.toml"
    g.write_text(f'methods = ["gd"]\nseeds = [0]\n[params.gd]\nrestarts = 10000000\ntime_limit_s = 600.0\n'
                 f'[[fleets]]\nuavs = 3\noperators = 2\n[[islands]]\nname = "six"\n'
                 f'instance = "{DATA / "tiny_rows6_3uav.toml"}"\n', encoding="utf-8")
    out = tmp_path / "camp"
    proc = _cli("bench", str(g), "--out", str(out), "--workers", "1", "--timeout", "1", "--quiet")
    assert proc.returncode == 1, proc.stderr
    assert pd.read_csv(out / "results.csv").status.tolist() == ["timeout"] and (out / "summary.csv").is_file()


def test_sigterm_stops_a_campaign_in_one_line(tmp_path):
    """SIGTERM to the client (kill, a batch system): exit 143 and one line, as Ctrl-C gives 130 (it
    had died with the resource tracker's warnings of leaked semaphores); the campaign resumes."""
    from test_campaign import _campaign_under_way, _end_session

    g = tmp_path / "g.toml"
    g.write_text(f'methods = ["gd"]\nseeds = [0, 1, 2, 3, 4, 5]\n[params.gd]\nrestarts = 200\n[[fleets]]\nuavs = 3\n'
                 f'operators = 2\n[[islands]]\nname = "six"\ninstance = "{DATA / "tiny_rows6_3uav.toml"}"\n',
                 encoding="utf-8")
    out = tmp_path / "camp"
    proc = _campaign_under_way(g, out, 1, subprocess.PIPE)
    try:
        os.kill(proc.pid, signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        _end_session(proc.pid)
    if proc.returncode == 0:
        pytest.skip("the campaign ended before SIGTERM reached it")
    assert proc.returncode == 143, stderr
    assert stderr.splitlines()[-1] == "cppmodel: terminated (SIGTERM).", stderr
    assert "Traceback" not in stderr and "leaked" not in stderr, stderr
    again = _cli("bench", str(g), "--out", str(out), "--quiet", "--workers", "1")
    assert again.returncode == 0, again.stderr
    assert len(pd.read_csv(out / "results.csv")) == 6


def test_results_keep_integers_beside_a_failed_task(tmp_path):
    """A failed task has no rows or seed: the others' stay integers in results.csv (1000.0 and 3.0
    had been written once a campaign held a failure)."""
    from cppmodel.app.campaign.folder import assemble, save_task

    rows3 = str(DATA / "tiny_rows3.toml")
    save_task(tmp_path, "a", Task(rows3, "gd", 2, 1, 3), {"status": "feasible", "makespan_min": 5.0, "rows": 1000})
    save_task(tmp_path, "b", Task(rows3, "exact", 2, 1), {"status": "error", "message": "boom"})
    assemble(tmp_path)
    text = (tmp_path / "results.csv").read_text(encoding="utf-8")
    got = pd.read_csv(tmp_path / "results.csv")
    assert got.rows.tolist()[0] == 1000 and ",1000," in text and ",3," in text and "1000.0" not in text


def test_a_campaign_plan_names_the_area_file_the_client_sent(tmp_path):
    """A task's area file is solved from a copy in a folder of the worker's own, deleted after: the plan
    names the client's file with the sha256 of the bytes sent (it had named the deleted copy, with no
    sha256, so an edited area was never seen), and export refuses it once that file changes."""
    from cppmodel.app.campaign.engine import _shipped
    from cppmodel.app.campaign.worker import solve_task
    from cppmodel.plans.planfile import verify_plan

    geo = ROOT / "instances" / "geo"
    for name in ("sand_cay_geojson.toml", "sand_cay.geojson"):
        shutil.copy(geo / name, tmp_path / name)
    inst = tmp_path / "sand_cay_geojson.toml"
    data = inst.read_bytes()
    _, plan = solve_task(_shipped(Task(str(inst), "exact", 2, 1), data), data)
    area = tmp_path / "sand_cay.geojson"
    assert plan["area_file"] == str(area.resolve()) and plan["area_file_sha256"] and verify_plan(plan) == []
    area.write_text(area.read_text(encoding="utf-8").replace("114.4", "114.5", 1), encoding="utf-8")
    assert "its area file" in verify_plan(plan)[0]


def test_the_code_hash_is_the_same_in_a_wheel_and_ignores_editor_files(tmp_path, monkeypatch):
    """A wheel installs models/ as cppmodel/models (hashed twice before, so switching installs reran a
    campaign); an editor's lock file (a dangling '.#x.py' link) had raised FileNotFoundError."""
    import importlib.util

    import cppmodel.app.campaign.task as task

    here = task.code_sha256()
    wheel = tmp_path / "site" / "cppmodel"
    shutil.copytree(ROOT / "cppmodel", wheel, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "models", wheel / "models", ignore=shutil.ignore_patterns("__pycache__"))
    (wheel / ".#pipeline.py").symlink_to(tmp_path / "nowhere")
    real = importlib.util.find_spec

    def spec(name, *a):
        got = real(name, *a)
        if name in ("cppmodel", "cppmodel.models"):
            loc = wheel if name == "cppmodel" else wheel / "models"
            return type("Spec", (), {"submodule_search_locations": [str(loc)]})()
        return got

    monkeypatch.setattr(importlib.util, "find_spec", spec)
    task.code_sha256.cache_clear()
    try:
        assert task.code_sha256() == here
    finally:
        task.code_sha256.cache_clear()


def test_a_folder_removed_under_a_client_is_not_removed_again(tmp_path):
    """A folder deleted and made again under a running client is another lock: the first client's
    clean-up leaves the new folder (it had unlinked the second client's lock and removed its folder)."""
    pytest.importorskip("fcntl")
    from cppmodel.app.campaign.folder import one_client

    out = tmp_path / "camp"
    first, second = one_client(out), one_client(out)
    first.__enter__()
    shutil.rmtree(out)  # the user removes the folder under the first client
    second.__enter__()  # a second client makes it again, and holds its lock
    first.__exit__(None, None, None)
    assert (out / ".lock").exists()  # the second's folder and lock stay
    second.__exit__(None, None, None)
    assert not out.exists()  # the second made it and ran nothing: its own clean-up removes it
