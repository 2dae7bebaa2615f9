"""Campaigns on Dask: a LocalCluster run, resume, a killed worker, a timeout, a killed client, a real cluster."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import cloudpickle
import pandas as pd
import pytest

from conftest import ctrl_c_reaches_it
from cppmodel.app.campaign import ConvexFamily, expand_grid, report
from cppmodel.app.campaign import COLUMNS, Task, library, run_campaign, run_task
from cppmodel.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
NUMBERS = ["key", "status", "makespan_min", "bound_min", "gap", "rows"]
cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers need not import this file

GRID = f"""
methods = ["exact", "uniform", "gd"]
baseline = "exact"
seeds = [0, 1]
[params.gd]
restarts = 40
[[fleets]]
uavs = 2
operators = 1
[[fleets]]
uavs = 3
operators = 2
[[islands]]
name = "square"
instance = "{DATA / 'tiny_square.toml'}"
[[islands]]
name = "three rows"
instance = "{DATA / 'tiny_rows3.toml'}"
[[islands]]
name = "six rows"
instance = "{DATA / 'tiny_rows6_3uav.toml'}"
[[families]]
name = "convex"
sizes = [5]
"""


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> Path:
    """The small grid: 3 tiny instances and a generated one, 2 fleets, exact, uniform and gd x 2 seeds."""
    p = tmp_path_factory.mktemp("grid") / "grid.toml"
    p.write_text(GRID, encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def campaign(grid, tmp_path_factory) -> tuple[Path, pd.DataFrame, list[Task]]:
    """One uninterrupted run of the grid on a LocalCluster of 2 workers."""
    out = tmp_path_factory.mktemp("campaign")
    tasks = expand_grid(grid, out)
    return out, run_campaign(tasks, out, workers=2, quiet=True), tasks


def test_local_cluster_run(campaign):
    """One row and one task file per task, every plan kept, the numbers of a direct pipeline run."""
    out, frame, tasks = campaign
    assert len(tasks) == 32 and len(frame) == 32 and list(frame.columns) == COLUMNS
    assert set(frame.status) == {"optimal", "feasible"}
    assert len(list((out / "tasks").glob("*.json"))) == 32 and len(list((out / "plans").glob("*.json"))) == 32
    assert not list(out.rglob(".*.tmp")), "a temporary file was left behind"
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv")[NUMBERS], frame[NUMBERS], check_dtype=False)
    lib = library()
    for t, row in zip(tasks, frame.itertuples()):
        cfg = lib.parse_config(t.config, "test", lib.registry.SECTIONS)
        plan = lib.run(lib.load_instance(t.path).with_fleet(t.uavs, t.operators), t.method, cfg,
                       seed=t.seed or 0).plan
        assert (row.makespan_min, row.status, row.gap) == (plan.makespan_min, plan.status, plan.gap)
    assert frame.peak_mb.gt(0).all() and frame.host.notna().all() and frame.wall_seconds.gt(0).all()


def test_resume_runs_nothing(campaign, capfd):
    """A rerun on the same folder runs no task (no cluster even starts) and writes the same CSV."""
    out, frame, tasks = campaign
    before = {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*.json")}
    csv = (out / "results.csv").read_bytes()
    again = run_campaign(tasks, out, workers=2, runner=_must_not_run)
    assert "32 tasks, 32 done already, 0 to run" in capfd.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in (out / "tasks").glob("*.json")} == before
    assert (out / "results.csv").read_bytes() == csv
    pd.testing.assert_frame_equal(again, frame)


def _must_not_run(task, data, timeout_s):
    raise AssertionError("a finished task ran again")


def _runner(task: Task, data: bytes, timeout_s):
    """Test runner: the task whose config is named 'die' SIGKILLs its worker, as an OOM kill would."""
    if task.config_name == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    return run_task(task, data, timeout_s)


@pytest.fixture(scope="module")
def faulty(tmp_path_factory) -> tuple[Path, list[Task], pd.DataFrame]:
    """A campaign with a task that kills its worker and one that outlives the 2 s time limit."""
    rows3, rows6 = str(DATA / "tiny_rows3.toml"), str(DATA / "tiny_rows6_3uav.toml")
    tasks = [Task(rows3, "exact", 2, 1, name="ok"), Task(rows3, "uniform", 2, 1, config_name="die", name="dies"),
             Task(rows6, "gd", 3, 2, 0, {"gd": {"restarts": 10**7, "time_limit_s": 600.0}}, name="slow"),
             Task(rows6, "exact", 3, 2, name="ok")]
    out = tmp_path_factory.mktemp("faulty")
    return out, tasks, run_campaign(tasks, out, workers=2, quiet=True, timeout_s=2.0, runner=_runner)


def test_killed_worker_becomes_a_row(faulty):
    """The task that kills its worker (twice: allowed-failures 1) is a 'killed' row; the others finish."""
    frame = faulty[2]
    by = dict(zip(frame.instance + frame.method, frame.itertuples()))
    assert by["diesuniform"].status == "killed" and "worker died" in by["diesuniform"].message
    assert by["okexact"].status == "optimal" and len(frame) == 4


def test_timeout_becomes_a_row(faulty):
    """The task past its time limit is killed in its worker: a 'timeout' row, no plan."""
    slow = faulty[2][faulty[2].instance == "slow"].iloc[0]
    assert slow.status == "timeout" and pd.isna(slow.makespan_min) and 2.0 <= slow.wall_seconds < 10


def test_retry_runs_only_that_status(faulty, capfd):
    """--retry killed reruns the killed task alone (now with the plain runner, it succeeds)."""
    out, tasks, before = faulty
    after = run_campaign(tasks, out, workers=1, timeout_s=2.0, retry=("killed",))
    assert "4 tasks, 3 done already, 1 to run" in capfd.readouterr().err
    assert after.status.tolist() == ["optimal", "feasible", "timeout", "optimal"]
    keep = before.status != "killed"
    pd.testing.assert_frame_equal(after[keep], before[keep])


def _dies(task, data):
    os.kill(os.getpid(), signal.SIGKILL)


def _raises(task, data):
    raise ValueError("no\nway")


def test_run_task_child_failures():
    """In a worker, a dying solve is 'killed' (the worker lives on) and a raising one 'error'."""
    path = DATA / "tiny_rows3.toml"
    t = Task(str(path), "exact", 2, 1)
    dead = run_task(t, path.read_bytes(), None, solve=_dies)
    assert dead["status"] == "killed" and "SIGKILL" in dead["message"] and dead["plan"] is None
    err = run_task(t, path.read_bytes(), None, solve=_raises)
    assert err["status"] == "error" and err["message"] == "ValueError: no way" and "Traceback" in err["traceback"]


def test_sigkill_of_the_client_then_resume(grid, campaign, tmp_path):
    """Client killed with SIGKILL mid-run, rerun: every task exactly once, the uninterrupted numbers."""
    out = tmp_path / "killed"
    proc = _campaign_under_way(grid, out, 4, subprocess.DEVNULL)
    try:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        _end_session(proc.pid)
    written = {p.name: p.read_bytes() for p in (out / "tasks").glob("*.json")}
    assert 4 <= len(written) < 32, f"the kill came with {len(written)} of 32 tasks written"
    frame = run_campaign(expand_grid(grid, out), out, workers=1, quiet=True)
    assert all((out / "tasks" / name).read_bytes() == b for name, b in written.items()), "a written task ran again"
    assert frame.key.is_unique and len(list((out / "tasks").glob("*.json"))) == 32
    pd.testing.assert_frame_equal(frame[NUMBERS], campaign[1][NUMBERS])


def test_ctrl_c_of_a_campaign_is_one_line(grid, tmp_path):
    """Ctrl-C in a terminal reaches every process of the job, the cluster's workers too: exit 130
    with one line after the progress, no worker's traceback, no warning of the cancelled tasks."""
    out = tmp_path / "interrupted"
    proc = _campaign_under_way(grid, out, 2, subprocess.PIPE)
    try:
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal does: the whole process group
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        _end_session(proc.pid)
    assert proc.returncode == 130, stderr
    assert stderr.splitlines()[-1] == "cppmodel: interrupted (Ctrl-C).", stderr
    assert "Traceback" not in stderr and "CancelledError" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert stdout == ""


def _campaign_under_way(grid, out, done: int, stdout) -> subprocess.Popen:
    """`cppmodel bench GRID --out OUT` in a session of its own, once ``done`` tasks are written."""
    cmd = [sys.executable, "-m", "cppmodel.app.cli", "bench", str(grid), "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=stdout, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=ctrl_c_reaches_it)
    deadline = time.monotonic() + 60
    while len(list((out / "tasks").glob("*.json"))) < done and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    if proc.poll() is not None:
        _end_session(proc.pid)
        raise AssertionError(f"the campaign ended before {done} tasks were written: {proc.stderr.read()}")
    return proc


def _end_session(pid: int, wait_s: float = 15.0) -> None:
    """Wait for the processes of a session we started to go; end what is left of it."""
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    try:
        os.killpg(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def dask_cluster():
    """A real 'dask scheduler' and 'dask worker' (2 processes) on 127.0.0.1; skipped if they do not start."""
    dask = shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    addr = f"tcp://127.0.0.1:{_free_port()}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False",
           "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1", "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", addr.rsplit(":", 1)[1],
                               "--no-dashboard"], env=env, cwd=ROOT, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    procs.append(subprocess.Popen([dask, "worker", addr, "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
                                  env=env, cwd=ROOT, start_new_session=True,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    try:
        from dask.distributed import Client

        try:
            with Client(addr, timeout=20) as c:
                c.wait_for_workers(2, timeout=30)
        except (OSError, TimeoutError) as exc:
            pytest.skip(f"dask scheduler/worker did not start: {exc}")
        yield addr
    finally:
        for p in procs:
            _end_session(p.pid, 0.0)
            p.wait()


def test_real_dask_cluster(grid, campaign, dask_cluster, tmp_path):
    """On 'dask scheduler' + 'dask worker' (two processes): the same rows as on a LocalCluster."""
    frame = run_campaign(expand_grid(grid, tmp_path), tmp_path, scheduler=dask_cluster, quiet=True)
    pd.testing.assert_frame_equal(frame[NUMBERS], campaign[1][NUMBERS])


def test_report(campaign, tmp_path):
    """'bench report': summary tables and a figure, also from a lone results.csv."""
    out, frame, _ = campaign
    names = [p.name for p in report(out)]
    assert names == ["summary.csv", "summary.md", "quality_vs_time.png"]
    s = pd.read_csv(out / "summary.csv")
    assert s.tasks.sum() == 32 and set(s.method) == {"exact", "uniform", "gd"} and set(s.rows) == {3, 4, 5, 6}
    assert s[s.method == "exact"].above_best.eq(0).all()
    assert not s.duplicated(["config", "method", "rows", "uavs", "operators"]).any()  # fleets apart, not averaged
    assert len(set(zip(s.uavs, s.operators))) > 1
    shutil.copy(out / "results.csv", tmp_path / "results.csv")
    assert len(report(tmp_path)) == 3


def test_families_are_deterministic_and_sized(tmp_path):
    """A generated instance has exactly `size` rows, and the same bytes every time."""
    fam = ConvexFamily(vertices=7, targets=2)
    lib = library()
    for size in (1, 4, 9):
        text = fam.instance("f", size, 3)
        assert text == ConvexFamily(vertices=7, targets=2).instance("f", size, 3)
        (tmp_path / "f.toml").write_text(text, encoding="utf-8")
        inst = lib.load_instance(tmp_path / "f.toml")
        assert len(lib.run(inst, "exact").sweep.rows) == size and len(inst.targets) == 2


def test_reproduce_grid_expands_to_its_runs():
    """instances/reproduce.toml: the 136 runs of reproduce, deterministic methods without a seed."""
    tasks = expand_grid(ROOT / "instances" / "reproduce.toml")
    assert len(tasks) == 136 and len({(t.name, t.uavs, t.operators, t.method, t.seed) for t in tasks}) == 136
    assert all((t.seed is None) != (t.method.split("-")[0] in ("aco", "gd")) for t in tasks)


@pytest.mark.parametrize("extra, key", [
    ('colour = "red"', "colour"),
    ("configs = 3", "configs"),
    ("[params.uniform]\nx = 1", "params.uniform"),
    ("[params.gd]\nrestartz = 1", "params.gd.restartz"),
    ('[[families]]\nname = "f"\nsizes = [0]', "families[0].sizes"),
    ('[[families]]\nname = "f"\nsizes = [3]\nvertices = 2', "families[0].vertices"),
    ('[[families]]\nname = "f"\nsizes = [3]\ngenerator = "star"', "families[0].generator"),
    ('[[families]]\nname = "f"\nsizes = [30000]', "families[0].sizes"),  # over [limits] max_rows: error rows
    ("seeds = []", "seeds"),  # "the grid gives no task", naming no key
    ("[[fleets]]\nuavs = 100000", "fleets[0]"),  # every task an error row naming --uavs
    ('[sweep]\nuavs = [2]\nmethods = ["uniform"]', "methods"),  # exact ran nowhere, silently
    (f'[[islands]]\nname = "b"\ninstance = "{DATA / "tiny_rows3.toml"}"', "islands[1]"),  # "b" vanished
])
def test_bad_grid(tmp_path, extra, key):
    """A bad grid key fails before any work, in one sentence naming the file and the key."""
    p = tmp_path / "g.toml"
    p.write_text(f'methods = ["exact"]\n{extra}\n[[islands]]\nname = "a"\ninstance = "{DATA / "tiny_rows3.toml"}"\n'
                 if not extra.startswith("[") else
                 f'methods = ["exact"]\n[[islands]]\nname = "a"\ninstance = "{DATA / "tiny_rows3.toml"}"\n{extra}\n')
    with pytest.raises(InputError) as exc:
        expand_grid(p, tmp_path)
    assert str(p) in str(exc.value) and f"'{key}" in str(exc.value)


@pytest.mark.parametrize("content", [b"a,b\n1,2\n", b"\xff\xfe\x00bad"])
def test_report_on_a_file_that_is_no_results_csv(tmp_path, content):
    """bench report on a results.csv of other columns (KeyError before) or not text: exit 2, one sentence."""
    (tmp_path / "results.csv").write_bytes(content)
    with pytest.raises(InputError, match="not a campaign's results.csv"):
        report(tmp_path)


@pytest.mark.parametrize("key, value", [("aspect", 1e300), ("vertices", 10 ** 9), ("footprint_m", 1e-300)])
def test_family_parameters_that_would_hang_or_overflow_are_refused(key, value):
    """aspect = 1e300 divided by zero, a billion vertices hung: refused by name before any instance."""
    with pytest.raises(ValueError, match=key):
        ConvexFamily(**{key: value})


def test_a_bad_family_writes_no_instance(tmp_path):
    """Two families of one name: refused before the first family's instances are written."""
    from cppmodel.app.campaign.grid import _families
    from cppmodel.tables import Table

    g = Table({"families": [{"name": "cv", "sizes": [3]}, {"name": "cv", "sizes": [3]}]}, "g.toml")
    with pytest.raises(InputError, match="distinct name"):
        _families(g, tmp_path, 20_000)
    assert not (tmp_path / "instances").exists()


def test_the_example_grid_expands(tmp_path):
    """instances/bench_example.toml, the README's example of every grid key, is a valid grid: each
    island and generated instance with each fleet and method, stochastic ones per seed."""
    tasks = expand_grid(ROOT / "instances" / "bench_example.toml", tmp_path)
    instances = {t.name for t in tasks}
    assert len(instances) == 1 + 2 * 2 and {t.method for t in tasks} == {"exact", "fast", "aco"}
    assert len(tasks) == len(instances) * 2 * (1 + 2 + 2)  # fleets x (exact + 2 seeds of fast and aco)
    assert all(t.config["aco"]["ants"] == 8 for t in tasks if t.method == "aco")
    assert len(list((tmp_path / "instances").glob("*.toml"))) == 4


def test_a_task_key_follows_the_files_it_names(tmp_path):
    """The key hashes the area file an instance names and the model file a config names (an edit of
    either was served the old result), and a config's name (two configs of one content were one
    column of results); a model path in a config file is relative to that file."""
    from cppmodel.app.campaign import task_key
    from cppmodel.app.campaign.grid import _configs
    from cppmodel.tables import Table

    geo = ROOT / "instances" / "geo"
    shutil.copy(geo / "sand_cay_geojson.toml", tmp_path / "cay.toml")
    shutil.copy(geo / "sand_cay.geojson", tmp_path / "sand_cay.geojson")
    (tmp_path / "m").mkdir()
    shutil.copy(ROOT / "models" / "coverage_rows.py", tmp_path / "m" / "rows.py")
    for name in ("a", "b"):
        (tmp_path / "m" / f"{name}.toml").write_text('[milp]\nmodel = "rows.py"\n', encoding="utf-8")
    g = Table({"configs": ["m/a.toml", "m/b.toml"]}, str(tmp_path / "grid.toml"))
    (a, da), (b, db) = _configs(tmp_path / "grid.toml", g, None)
    assert da == db and Path(da["milp"]["model"]) == tmp_path / "m" / "rows.py"
    data = (tmp_path / "cay.toml").read_bytes()
    key = lambda cfg, name: task_key(Task(str(tmp_path / "cay.toml"), "milp", 2, 1, None, cfg, name), data)  # noqa: E731
    before = key(da, a)
    assert key(db, b) != before and key(da, a) == before
    (tmp_path / "x").mkdir()
    spelt = Task(str(tmp_path / "x" / ".." / "cay.toml"), "milp", 2, 1, None, da, a)
    assert task_key(spelt, data) == before  # however the grid spells the path
    area = tmp_path / "sand_cay.geojson"
    area.write_text(area.read_text(encoding="utf-8").replace("114.4", "114.5"), encoding="utf-8")
    after_area = key(da, a)
    assert after_area != before
    (tmp_path / "m" / "rows.py").write_text((tmp_path / "m" / "rows.py").read_text() + "\n# edited\n")
    assert key(da, a) != after_area


def test_a_model_path_in_a_config_file_is_relative_to_it(tmp_path, monkeypatch):
    """solve --config: [milp] model = "x.py" is found beside the config file, from any folder."""
    from cppmodel.methods.registry import load_config

    (tmp_path / "m").mkdir()
    shutil.copy(ROOT / "models" / "coverage_rows.py", tmp_path / "m" / "rows.py")
    (tmp_path / "m" / "c.toml").write_text('[milp]\nmodel = "rows.py"\n', encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    cfg = load_config(Path("m") / "c.toml")
    assert Path(cfg.sections["milp"]["model"]).resolve() == (tmp_path / "m" / "rows.py").resolve()


def test_bench_out_that_cannot_be_a_folder_is_one_sentence(grid, tmp_path, capsys):
    """bench --out naming a file, or a folder under a file: exit 2, one sentence, before any task (a
    FileExistsError traceback and exit 1 before)."""
    from cppmodel.app.cli import main

    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (afile, afile / "sub"):
        assert main(["bench", str(grid), "--out", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert "--out" in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_a_cut_short_task_file_is_one_sentence(campaign, tmp_path):
    """A task file cut short, one without its row, or a manifest cut short: bench report and a resumed
    run say which file in one sentence (a JSONDecodeError or KeyError traceback before)."""
    from cppmodel.app.campaign.folder import done as _done

    out, _, tasks = campaign
    copy = tmp_path / "c"
    shutil.copytree(out, copy)
    first = sorted((copy / "tasks").glob("*.json"))[0]
    for text in (first.read_text()[:40], '{"key": "x"}'):
        first.write_text(text)
        with pytest.raises(InputError, match="not a finished task's file"):
            report(copy)
        with pytest.raises(InputError, match=first.name):
            _done(first, ("error",))
    shutil.copy(out / "tasks" / first.name, first)
    (copy / "campaign.json").write_text('{"keys": [1')
    with pytest.raises(InputError, match="not a campaign's manifest"):
        report(copy)


def test_a_grid_without_baseline_runs_only_its_methods(tmp_path):
    """A campaign grid without baseline runs the methods it names (gd alone ran priority too); with
    baseline, that method runs on every fleet as in reproduce."""
    p = tmp_path / "g.toml"
    body = f'seeds = [0, 1]\n[[fleets]]\nuavs = 2\noperators = 1\n[[islands]]\nname = "a"\ninstance = "{DATA / "tiny_rows3.toml"}"\n'
    p.write_text('methods = ["gd"]\n' + body)
    assert {t.method for t in expand_grid(p, tmp_path)} == {"gd"} and len(expand_grid(p, tmp_path)) == 2
    p.write_text('methods = ["gd"]\nbaseline = "exact"\n' + body)
    assert sorted(t.method for t in expand_grid(p, tmp_path)) == ["exact", "gd", "gd"]


def test_a_grid_that_gives_no_task_says_so(tmp_path):
    """No [[fleets]]: the grid expanded to no task and the campaign ran nothing, silently."""
    p = tmp_path / "g.toml"
    p.write_text(f'methods = ["gd"]\n[[islands]]\nname = "a"\ninstance = "{DATA / "tiny_rows3.toml"}"\n')
    with pytest.raises(InputError, match="gives no task"):
        expand_grid(p, tmp_path)


def test_report_on_a_results_csv_cut_short(campaign, tmp_path):
    """A lone results.csv whose last row is cut short (half a line): one sentence naming the row, not a
    summary with a task of no result (exit 0 before)."""
    out, _, _ = campaign
    text = (out / "results.csv").read_text()
    lines = text.splitlines()
    (tmp_path / "results.csv").write_text("\n".join(lines[:-1] + [lines[-1][:30]]) + "\n")
    with pytest.raises(InputError, match=f"row {len(lines)} has no key"):
        report(tmp_path)


def test_a_task_carries_the_files_it_names(tmp_path):
    """A worker that shares no folder with the client: the area file and the model file travel with
    the task (their bytes, read as it is sent) and the task solves with them after the client's
    copies are gone, to the same plan."""
    from cppmodel.app.campaign.engine import _shipped
    from cppmodel.app.campaign.worker import solve_task

    geo = ROOT / "instances" / "geo"
    shutil.copy(geo / "sand_cay_geojson.toml", tmp_path / "cay.toml")
    shutil.copy(geo / "sand_cay.geojson", tmp_path / "sand_cay.geojson")
    shutil.copy(ROOT / "models" / "coverage_rows.py", tmp_path / "rows.py")
    data = (tmp_path / "cay.toml").read_bytes()
    task = Task(str(tmp_path / "cay.toml"), "milp", 2, 1, None, {"milp": {"model": str(tmp_path / "rows.py")}})
    here, _ = solve_task(task, data)
    sent = _shipped(task, data)
    assert sorted(Path(n).name for n, _ in sent.files) == ["rows.py", "sand_cay.geojson"]
    (tmp_path / "sand_cay.geojson").unlink()
    (tmp_path / "rows.py").unlink()
    there, plan = solve_task(sent, data)
    assert there["status"] == here["status"] == "optimal" and there["makespan_min"] == here["makespan_min"]
    with pytest.raises(InputError, match="names no file"):
        solve_task(task, data)  # without the bytes, the worker would need the client's folder


def test_a_shapefile_travels_with_its_sidecars_whatever_their_case(tmp_path):
    """UPPER.SHP shipped alone (its .SHX and .DBF looked up in lower case): the worker could not open it."""
    from cppmodel.app.campaign.task import named_paths

    for ext in (".SHP", ".SHX", ".DBF", ".prj"):
        (tmp_path / f"UPPER{ext}").write_bytes(b"x")
    (tmp_path / "UPPERX.DBF").write_bytes(b"x")
    data = b'[area]\nfile = "UPPER.SHP"\n'
    got = sorted(p.name for p in named_paths(Task(str(tmp_path / "i.toml"), "fast", 2, 1), data))
    assert got == ["UPPER.DBF", "UPPER.SHP", "UPPER.SHX", "UPPER.prj"]


def test_a_scheduler_that_does_not_answer_leaves_no_manifest(grid, tmp_path, monkeypatch):
    """--scheduler where none answers: one sentence, and no campaign.json left behind (the client's
    10 s wait is cut short here: the connection fails at once)."""
    import dask.distributed

    def refused(*a, **kw):
        raise OSError("connection refused")

    monkeypatch.setattr(dask.distributed, "Client", refused)
    out = tmp_path / "c"
    with pytest.raises(InputError, match="no Dask scheduler answers"):
        run_campaign(expand_grid(grid, out), out, scheduler="tcp://127.0.0.1:9", quiet=True)
    assert not (out / "campaign.json").exists()
