"""Ctrl-C and solver-option typos: defined outcomes, never a silent wrong answer."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from conftest import DATA, ROOT, assert_one_line_error, cli, ctrl_c_reaches_it


def test_ctrl_c_stops_a_milp_within_two_seconds(tmp_path):
    """Ctrl-C during --method milp: exit 130 within 2 s, one line, and no plan file."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "cppmodel.app.cli", "solve", str(DATA / "tiny_rows6_3uav.toml"),
                             "--method", "milp", "--time-limit", "120", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=ctrl_c_reaches_it)
    time.sleep(4.0)  # well inside the solve: this instance takes HiGHS far longer to prove
    assert proc.poll() is None, "the solve ended before it could be interrupted"
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    assert time.perf_counter() - t0 < 2.0
    assert stderr.strip() == "cppmodel: interrupted (Ctrl-C)." and stdout == ""
    assert not out.exists()


def test_highs_option_typo_exits_2(tmp_path):
    """A misspelt HiGHS option, or a value HiGHS refuses: exit 2 naming the key, before any work."""
    cfg = tmp_path / "c.toml"
    cfg.write_text('[solver.options]\npresolvee = "on"\n')
    assert_one_line_error(cli("solve", DATA / "tiny_rows3.toml", "--config", cfg), "solver.options.presolvee")
    cfg.write_text('[solver.options]\npresolve = "maybe"\n')
    assert_one_line_error(cli("solve", DATA / "tiny_rows3.toml", "--config", cfg), "'maybe'")
    cfg.write_text('[solver.options]\npresolve = "off"\nmip_rel_gap = 0.0\n')
    assert cli("solve", DATA / "tiny_rows3.toml", "--config", cfg, "--method", "milp").returncode == 0
