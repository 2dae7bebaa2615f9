"""Benchmark: large areas, 20 to 10,000 rows -- auto and fast against serpentine, gd, aco and OR-Tools.

Every suite instance (:mod:`large_instances`: convex, concave, with holes, strips; with
and without targets, wind, mixed speeds, a flight limit) is written as a TOML file and
solved by whole CLI calls, ``cppmodel solve FILE --method M --json``, one at a time: the
wall time and the peak memory (``ru_maxrss`` of that child, from ``os.wait4``) are the
whole call's, imports included. gd and aco run only up to ``--gd-max-rows`` (their
memory grows as R^2). OR-Tools (the ``[bench]`` extra; skipped when absent) runs as a
child too (:mod:`ortools_peer`: GLS for ``--ortools-s`` seconds from the boustrophedon
split), on instances without targets up to ``--ortools-max-rows``. A call of ``solve``
on a 3-row instance measures the CLI's own overhead.

Writes one CSV row per (instance, method) to ``--out`` (atomically), and next to it a
figure of quality against wall time per size (``.png``) and the per-size table with
the acceptance checks of issue 10 (``.md``, also printed; ``--from-csv`` redoes them
from a CSV). Timings on two shared cores vary up to ~3x.

    python benchmarks/bench_large.py --out benchmarks/results/large.csv
    python benchmarks/bench_large.py --methods auto,fast --update --out benchmarks/results/large.csv

(the second reruns two methods and keeps the CSV's other rows). Issue 10's checks are
made of ``auto`` (the default of ``solve``) when the CSV has it, else of ``fast``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from large_instances import Spec, instance_dict, suite, toml_text  # noqa: E402

ROOT = HERE.parent


def child(cmd: list[str], timeout: float) -> tuple[str, float, float, int]:
    """Run ``cmd``; (stdout, wall seconds, peak resident MB of the child, exit status)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as out:
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.DEVNULL, cwd=ROOT)
        killer = threading.Timer(timeout, p.kill)
        killer.start()
        try:
            _, status, usage = os.wait4(p.pid, 0)
        finally:
            killer.cancel()
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode()
    if wall > timeout:
        text = ""
    return text, wall, usage.ru_maxrss / 1024.0, p.returncode


def solve_cmd(path: Path, method: str) -> list[str]:
    return [sys.executable, "-m", "cppmodel.app.cli", "solve", str(path), "--method", method, "--json"]


def run_method(spec: Spec, path: Path, method: str, timeout: float) -> dict:
    """One whole CLI call and what it reports."""
    if method == "ortools":
        cmd = [sys.executable, str(HERE / "ortools_peer.py"), str(path), "--time-limit", str(ARGS.ortools_s)]
    else:
        cmd = solve_cmd(path, method)
    text, wall, mb, rc = child(cmd, timeout)
    try:
        d = json.loads(text) if text.strip() else {}
    except json.JSONDecodeError:
        d = {}
    return {"instance": spec.name, "family": spec.family, "size": spec.rows, "uavs": spec.uavs,
            "targets": spec.targets, "wind": spec.wind, "method": method, "exit": rc,
            "status": d.get("status", "feasible" if d.get("makespan_min") else "failed"),
            "makespan_min": d.get("makespan_min"), "bound_min": d.get("bound_min"),
            "bound_from": (d.get("stats") or {}).get("bound_from"), "wall_s": round(wall, 3),
            "peak_mb": round(mb, 1), "solve_s": d.get("solve_seconds")}


def methods_for(spec: Spec, rows: int) -> list[str]:
    """The methods run on one instance (by its nominal size), those of ``--methods`` only when given."""
    out = ["auto", "fast"] + ([] if spec.targets else ["serpentine"])  # serpentine ignores targets
    if rows <= ARGS.gd_max_rows:
        out += ["gd-priority", "aco-priority"] if spec.targets else ["gd", "aco"]
    if not spec.targets and rows <= ARGS.ortools_max_rows and HAVE_ORTOOLS:
        out.append("ortools")
    return [m for m in out if not ARGS.methods or m in ARGS.methods.split(",")]


def overhead(work: Path) -> dict:
    """The CLI's own cost: ``solve`` on a 3-row instance (imports, rows, checker, JSON)."""
    path = ROOT / "tests" / "data" / "tiny_rows3.toml"
    walls = [child(solve_cmd(path, "serpentine"), 60)[1] for _ in range(3)]
    return {"instance": "tiny_rows3 (CLI overhead)", "family": "-", "size": 3, "uavs": 0, "targets": 0,
            "wind": False, "method": "serpentine", "exit": 0, "status": "feasible", "makespan_min": None,
            "bound_min": None, "bound_from": None, "wall_s": round(sorted(walls)[1], 3), "peak_mb": None,
            "solve_s": None}


def finish(df: pd.DataFrame) -> pd.DataFrame:
    """Ratio to the best makespan of each instance, and gap to fast's proven bound."""
    ok = df["makespan_min"].notna() & (df["size"] > 3)
    best = df[ok].groupby("instance")["makespan_min"].min()
    bound = df[ok].groupby("instance")["bound_min"].max()
    df["ratio_to_best"] = df["makespan_min"] / df["instance"].map(best)
    df["gap_to_bound"] = 1.0 - df["instance"].map(bound) / df["makespan_min"]
    return df


def table(df: pd.DataFrame) -> str:
    """Per size and method: median ratio to best, wall time, peak memory, gap to the bound (markdown)."""
    d = df[df["size"] > 3]
    g = d.groupby(["size", "method"]).agg(n=("instance", "size"), ratio=("ratio_to_best", "median"),
                                          worst=("ratio_to_best", "max"), wall_s=("wall_s", "median"),
                                          peak_mb=("peak_mb", "max"), gap=("gap_to_bound", "median"))
    lines = ["| rows | method | n | ratio to best (median / worst) | wall s | peak MB | gap to bound |",
             "|---|---|---|---|---|---|---|"]
    for (size, m), r in g.iterrows():
        lines.append(f"| {size} | {m} | {int(r.n)} | {r.ratio:.4f} / {r.worst:.4f} | {r.wall_s:.2f} | "
                     f"{r.peak_mb:.0f} | {100 * r.gap:.2f} % |")
    return "\n".join(lines)


def acceptance(df: pd.DataFrame) -> list[str]:
    """Issue 10's checks on this run, one line each."""
    out = []
    ours = "auto" if (df.method == "auto").any() else "fast"  # the issue asks it of auto, the default
    for name, d in df[df["size"].between(20, 1000) & (df["uavs"] <= 10)].groupby("instance"):
        f, o = d[d.method == ours], d[d.method == "ortools"]
        if f.empty or o.empty or o.makespan_min.isna().all():
            continue
        f, o = f.iloc[0], o.iloc[0]
        good = f.makespan_min <= o.makespan_min * (1 + 1e-7) + 1e-6 and f.wall_s <= o.wall_s / 5  # JSON keeps 6 decimals
        out.append(f"{'PASS' if good else 'FAIL'} {name}: {ours} {f.makespan_min:.3f} in {f.wall_s:.2f} s, "
                   f"OR-Tools {o.makespan_min:.3f} in {o.wall_s:.2f} s")
    for size, uavs, wall, mb in ((1000, 10, 2.0, 600), (10_000, 20, 60.0, 2048)):
        for _, r in df[(df["size"] == size) & (df["uavs"] == uavs) & (df.method == ours)].iterrows():
            good = r.wall_s < wall and r.peak_mb < mb
            out.append(f"{'PASS' if good else 'FAIL'} {r.instance}: {r.wall_s:.2f} s (< {wall:g}), "
                       f"{r.peak_mb:.0f} MB (< {mb})")
    for _, r in df[(df["size"] >= 100) & (df.method == ours) & df.makespan_min.notna()].iterrows():
        good = r.gap_to_bound <= GAP_ASKED
        out.append(f"{'PASS' if good else 'FAIL'} {r.instance}: gap to the proven bound {100 * r.gap_to_bound:.2f} % "
                   f"(<= {100 * GAP_ASKED:g} %)")
    return out


def plot(df: pd.DataFrame, path: Path) -> None:
    """Quality (ratio to best) against wall time, one panel per size, one marker per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cppmodel.app.io import write_figure

    sizes = sorted(s for s in df["size"].unique() if s > 3)
    cols = min(3, len(sizes))
    rows = (len(sizes) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    methods = sorted(df.method.unique())
    style = {m: (mk, plt.cm.tab10(i)) for i, (m, mk) in enumerate(zip(methods, "os^vDPX*h"))}
    for ax, size in zip(axes.flat, sizes):
        d = df[(df["size"] == size) & df.makespan_min.notna()]
        for m, dm in d.groupby("method"):
            ax.scatter(dm.wall_s, dm.ratio_to_best, marker=style[m][0], color=style[m][1], label=m, alpha=0.8)
        ax.set_xscale("log")
        ax.set_title(f"{size} rows")
        ax.set_xlabel("wall s (whole CLI call)")
        ax.set_ylabel("makespan / best")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(sizes):]:
        ax.axis("off")
    handles = [plt.Line2D([], [], linestyle="", marker=style[m][0], color=style[m][1], label=m) for m in methods]
    fig.legend(handles=handles, loc="lower right", fontsize=8, ncol=2)
    fig.tight_layout()
    write_figure(path, fig)


def main(argv=None) -> int:
    global ARGS, HAVE_ORTOOLS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "results" / "large.csv"))
    ap.add_argument("--max-rows", type=int, default=10_000)
    ap.add_argument("--gd-max-rows", type=int, default=100, help="gd and aco up to this size")
    ap.add_argument("--ortools-max-rows", type=int, default=1000)
    ap.add_argument("--ortools-s", type=float, default=10.0)
    ap.add_argument("--only", help="comma-separated instance names")
    ap.add_argument("--keep", help="folder to keep the generated instance files in")
    ap.add_argument("--from-csv", help="only redo the table, checks and figure from this CSV")
    ap.add_argument("--methods", help="comma-separated: run only these (auto, fast, serpentine, gd, aco, ortools, ...)")
    ap.add_argument("--update", action="store_true",
                    help="keep --out's other rows: the (instance, method) pairs run now replace theirs")
    ARGS = ap.parse_args(argv)
    try:
        import ortools  # noqa: F401
        HAVE_ORTOOLS = True
    except ImportError:
        HAVE_ORTOOLS = False
    from cppmodel.app.io import write_csv, write_text

    if ARGS.from_csv:
        report(pd.read_csv(ARGS.from_csv), Path(ARGS.out))
        return 0
    work = Path(ARGS.keep or tempfile.mkdtemp(prefix="bench_large_"))
    work.mkdir(parents=True, exist_ok=True)
    specs = [s for s in suite(ARGS.max_rows) if not ARGS.only or s.name in ARGS.only.split(",")]
    rows = [overhead(work)]
    print(f"CLI overhead (solve, 3 rows): {rows[0]['wall_s']:.2f} s", flush=True)
    for spec in specs:
        path = work / f"{spec.name}.toml"
        data = instance_dict(spec)
        write_text(path, toml_text(data))
        for m in methods_for(spec, spec.rows):
            r = run_method(spec, path, m, timeout=600)
            rows.append(r)
            print(f"{spec.name:32s} {m:13s} {r['status']:11s} {r['makespan_min'] or float('nan'):11.4f} "
                  f"{r['wall_s']:7.2f} s {r['peak_mb']:7.0f} MB", flush=True)
    df = pd.DataFrame(rows)
    if ARGS.update and Path(ARGS.out).exists():
        old = pd.read_csv(ARGS.out)
        ran = set(zip(df.instance, df.method))
        old = old[[(i, m) not in ran for i, m in zip(old.instance, old.method)]]
        df = pd.concat([old[[c for c in df.columns if c in old.columns]], df], ignore_index=True)
        df = df.sort_values(["size", "instance", "method"], kind="stable", ignore_index=True)
    df = finish(df)
    write_csv(Path(ARGS.out), df)
    report(df, Path(ARGS.out))
    return 0


def report(df: pd.DataFrame, out: Path) -> None:
    """The figure (PNG) and the table with the checks (markdown) next to the CSV; the table printed."""
    from cppmodel.app.io import write_text

    plot(df, out.with_suffix(".png"))
    over = df[df["size"] <= 3]["wall_s"]
    text = "\n\n".join([f"CLI overhead (`solve` on 3 rows): {over.iloc[0]:.2f} s" if len(over) else "",
                         table(df), "\n".join(f"- {line}" for line in acceptance(df))])
    write_text(out.with_suffix(".md"), text + "\n")
    print(text)


GAP_ASKED = 0.05  # issue 10: the gap to bound_min asked from 100 rows up
ARGS = argparse.Namespace()
HAVE_ORTOOLS = False

if __name__ == "__main__":
    sys.exit(main())
