"""`cppmodel reproduce` on a reduced grid: the files, their columns and eq 12."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]


DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """Run reproduce once on a two-island, two-fleet grid with every method family."""
    out = tmp_path_factory.mktemp("rep") / "out"
    r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "reproduce", "--grid",
                        str(DATA / "reproduce_small_grid.toml"), "--out", str(out),
                        "--config", str(DATA / "reproduce_small_config.toml")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize("name", ["tsz", "ce", "paper_vs_ours", "uav_times", "targets", "rows"])
def test_same_numbers_as_before_the_registry(results, name):
    """Every number reproduce writes equals the reference for the same grid (timings aside).

    tsz, ce, paper_vs_ours and rows are cppmodel 0.1.0's (tests/data/README.md says why the
    per-UAV tables were written again)."""
    before = pd.read_csv(DATA / "reproduce_reference" / f"{name}.csv")
    now = pd.read_csv(results / f"{name}.csv")
    timing = [c for c in before.columns if c.endswith("seconds")]
    # per-UAV and target figures come from the plan files, whose times are rounded to 1e-6 min
    pd.testing.assert_frame_equal(now.drop(columns=timing), before.drop(columns=timing),
                                  check_exact=False, rtol=1e-9, atol=1e-6)


def test_files_written(results):
    """Every table and the figures exist."""
    for name in ["rows.csv", "tsz.csv", "ce.csv", "paper_vs_ours.csv", "turning_points.csv", "uav_times.csv", "targets.csv",
                 "fig12_ce.png", "map_jinghong_priority_2op_3uav.png", "fig11_jinghong.png"]:
        assert (results / name).is_file() and (results / name).stat().st_size > 0, name
    assert not list(results.glob(".*.tmp")), "a temporary file was left behind"


def test_tsz_columns_and_rows(results):
    """tsz.csv has the promised columns and one row per island, fleet and method."""
    t = pd.read_csv(results / "tsz.csv")
    for c in ["island", "uavs", "operators", "method", "makespan_min", "status", "gap", "solve_seconds", "seed"]:
        assert c in t.columns
    assert len(t) == 2 * 2 * 6
    assert set(t.status) <= {"optimal", "feasible"}
    assert (t[t.method == "gd"].seed == 3).all()
    ex = t[t.method == "priority-exact"].set_index(["island", "uavs"]).makespan_min
    pr = t[t.method == "priority"].set_index(["island", "uavs"]).makespan_min
    assert (pr >= ex - 1e-9).all(), "the decomposition beat the targets-first optimum"


def test_ce_is_eq12(results):
    """ce.csv follows eq 12 with T_0 from priority, recomputed from tsz.csv."""
    t = pd.read_csv(results / "tsz.csv")
    ce = pd.read_csv(results / "ce.csv")
    for c in ["island", "uavs", "operators", "method", "t0_min", "tx_min", "ce"]:
        assert c in ce.columns
    assert "priority" not in set(ce.method)
    for _, r in ce.iterrows():
        sel = t[(t.island == r.island) & (t.uavs == r.uavs) & (t.operators == r.operators)]
        t0 = sel[sel.method == "priority"].makespan_min.iloc[0]
        tx = sel[sel.method == r.method].makespan_min.iloc[0]
        assert r.t0_min == pytest.approx(t0) and r.tx_min == pytest.approx(tx)
        assert r.ce == pytest.approx((tx - t0) / t0)


def test_paper_vs_ours(results):
    """The printed time sits next to the evaluation of its printed routes and ours."""
    p = pd.read_csv(results / "paper_vs_ours.csv")
    assert list(p.columns[:5]) == ["island", "experiment", "printed_min", "printed_routes_evaluated_min", "ours_min"]
    assert len(p) >= 1
    for row in p.itertuples():
        assert row.printed_routes_evaluated_min == pytest.approx(row.printed_min, abs=1e-3), row
        assert row.ours_min <= row.printed_min + 0.01, row


def test_turning_points_cover_every_row(results):
    """turning_points.csv lists both ends of every row once per run."""
    tp = pd.read_csv(results / "turning_points.csv")
    t = pd.read_csv(results / "tsz.csv")
    for (isl, u, o, m), g in tp.groupby(["island", "uavs", "operators", "method"]):
        n_rows = t[(t.island == isl) & (t.uavs == u) & (t.method == m)].rows.iloc[0]
        assert len(g) == 2 * n_rows
        assert sorted(g.row.unique()) == list(range(n_rows))


def test_bad_grid_exits_2(tmp_path):
    """A grid with an unknown method is one sentence and exit status 2."""
    grid = tmp_path / "g.toml"
    grid.write_text('methods = ["nope"]\n[[islands]]\nname = "x"\ninstance = "x.toml"\n')
    r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "reproduce", "--grid", str(grid), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "methods" in r.stderr


def test_a_complete_run_writes_its_manifest_last(results):
    """manifest.json lists every table and figure; its absence marks an unfinished run."""
    import json

    m = json.loads((results / "manifest.json").read_text())
    assert m["complete"] and m["runs"] == len(pd.read_csv(results / "tsz.csv"))
    assert all((results / f).is_file() for f in m["files"])


def test_a_killed_reproduce_resumes(tmp_path):
    """Killed half-way, reproduce leaves no manifest; run again it reuses the finished runs and
    finishes with every run once."""
    import signal
    import time

    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cppmodel.app.cli", "reproduce", "--grid", str(DATA / "reproduce_small_grid.toml"),
           "--config", str(DATA / "reproduce_small_config.toml"), "--out", str(out), "--quiet", "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "tasks").glob("*.json")) if (out / "tasks").is_dir() else []) < 5:
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (out / "manifest.json").exists()
    finished = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (out / "tasks").glob("*.json")}
    done = len(finished)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    # the finished runs are reused, not run again: their files are untouched
    assert {n: ((out / "tasks" / n).read_bytes(), (out / "tasks" / n).stat().st_mtime_ns) for n in finished} == finished
    assert (out / "manifest.json").is_file()
    tsz = pd.read_csv(out / "tsz.csv")
    ref = pd.read_csv(DATA / "reproduce_reference" / "tsz.csv")
    assert len(tsz) == len(ref) and len(list((out / "tasks").glob("*.json"))) == len(ref) >= done
    pd.testing.assert_series_equal(tsz.makespan_min, ref.makespan_min, rtol=1e-9)


@pytest.mark.parametrize("island, key", [
    ('instance = 5', "islands[0].instance"),
    ('instance = "nope.toml"', "islands[0].instance"),
    ('instance = "i.toml"\nprinted_instance = 5', "islands[0].printed_instance"),
    ('instance = "i.toml"\n[[islands.printed]]\nexperiment = "e"\nuavs = 2\nprinted_min = 1.0\nroutes = "nope.json"',
     "islands[0].printed[0].routes"),
])
def test_grid_files_are_checked_before_any_work(tmp_path, island, key):
    """A grid naming a file by a number (TypeError before) or a file that is not there: one sentence
    naming the key, exit 2, and nothing written."""
    (tmp_path / "i.toml").write_text((DATA / "tiny_rows3.toml").read_text())
    grid = tmp_path / "g.toml"
    grid.write_text(f'methods = ["serpentine"]\nbaseline = "serpentine"\n[[fleets]]\nuavs = 2\n[[islands]]\n'
                    f'name = "x"\n{island}\n')
    r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "reproduce", "--grid", str(grid), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and f"key '{key}'" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_a_printed_experiment_needing_targets_is_checked_first(tmp_path):
    """A printed entry (method priority by default) on an instance without targets: exit 2 before any
    run, nothing written (it stopped the run after the other tasks had written)."""
    (tmp_path / "i.toml").write_text((DATA / "tiny_rows3.toml").read_text())
    grid = tmp_path / "g.toml"
    grid.write_text('methods = ["serpentine"]\nbaseline = "serpentine"\n[[fleets]]\nuavs = 2\n[[islands]]\n'
                    'name = "x"\ninstance = "i.toml"\n[[islands.printed]]\nexperiment = "e"\nuavs = 2\n'
                    'printed_min = 1.0\n')
    r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "reproduce", "--grid", str(grid), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "has no [[targets]]" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()
