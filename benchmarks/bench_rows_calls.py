"""Acceptance timing of issue 12: whole calls of the row model, each a fresh Python process.

Every paper configuration (Jinghong's and Hongxiu's printed rows with 2-5 UAVs and 1-2
operators), seeded 9-row strips with 3-5 UAVs, and 12 rows with 4 UAVs and 1 operator,
solved by ``benchmarks/rows_call.py`` (load, build, solve with HiGHS on one thread, read
routes, check) cold and, with ``--warm fast``, started from ``fast``'s plan. With
``--priority`` also the paper configurations targets first (``models/priority_rows.py``
against ``priority-exact``). The wall time of the process is what a user waits for. One
CSV row per call, written atomically.

    python benchmarks/bench_rows_calls.py --out benchmarks/results/rows_calls.csv
    python benchmarks/bench_rows_calls.py --strip-seeds 1 --warm none      # short
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from cppmodel.app.io import write_csv
from cppmodel.methods.exact import solve_exact
from rows_call import the_graph

HERE = Path(__file__).resolve().parent
PRINTED = HERE.parent / "instances" / "printed"


def calls(args) -> list[tuple[str, list[str]]]:
    """(label, rows_call.py arguments) for every configuration."""
    out = []
    for name in ("jinghong", "hongxiu"):
        for m in (2, 3, 4, 5):
            for o in (1, 2):
                a = [str(PRINTED / f"{name}_printed.toml"), "--uavs", str(m), "--operators", str(o)]
                out.append((name, a))
                if args.priority:
                    out.append((name + "-tf", a + ["--priority"]))
    for seed in range(args.strip_seeds):
        for m in (3, 4, 5):
            for o in (1, 2):
                out.append(("strip9", ["--strip", "9", "--seed", str(seed), "--uavs", str(m), "--operators", str(o)]))
        out.append(("strip12", ["--strip", "12", "--seed", str(seed), "--uavs", "4", "--operators", "1"]))
    return out


def dp_optimum(argv: list[str]) -> float:
    """The exact DP's optimum of the same configuration."""
    ns = argparse.Namespace(instance=None, strip=0, seed=0, uavs=0, operators=0)
    it = iter(a for a in argv if a != "--priority")
    for a in it:
        if a.startswith("--"):
            setattr(ns, a[2:], int(next(it)))
        else:
            ns.instance = a
    g, prio = the_graph(ns, with_targets=True)
    return solve_exact(g, prio=prio if "--priority" in argv else None).makespan_min


def main(argv=None) -> int:
    """Run every call; 1 if any does not prove the DP's optimum."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/rows_calls.csv")
    ap.add_argument("--strip-seeds", type=int, default=5)
    ap.add_argument("--warm", default="none,fast", help="comma-separated: none, fast, exact")
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--priority", action="store_true", help="also the paper configurations targets first")
    args = ap.parse_args(argv)
    out = []
    for label, a in calls(args):
        best = dp_optimum(a)
        for warm in args.warm.split(","):
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, str(HERE / "rows_call.py"), *a, "--warm", warm,
                                   "--time-limit", str(args.time_limit)], capture_output=True, text=True, cwd=HERE)
            wall = time.perf_counter() - t
            res = json.loads(proc.stdout) if proc.stdout.strip() else {"status": "error", "makespan_min": None}
            same = res["status"] == "optimal" and abs(res["makespan_min"] - best) <= 1e-6 * max(1.0, best)
            row = {"instance": label, "args": " ".join(Path(x).name if x.endswith(".toml") else x for x in a),
                   "warm": warm, "status": res["status"], "makespan_min": res.get("makespan_min"), "dp_min": best,
                   "equals_dp": same, "wall_seconds": wall, "solve_seconds": res.get("solve_seconds"),
                   "nodes": res.get("nodes")}
            out.append(row)
            print(f"{label:8s} {row['args']:45s} warm={warm:5s} {res['status']:9s} {wall:6.2f} s "
                  f"{'= DP' if same else 'NOT the DP ' + str(best)}", file=sys.stderr, flush=True)
        write_csv(Path(args.out), pd.DataFrame(out))
    df = pd.DataFrame(out)
    print(df.groupby(["instance", "warm"])["wall_seconds"].describe()[["count", "50%", "max"]].to_string())
    return 0 if df["equals_dp"].all() else 1


if __name__ == "__main__":
    sys.exit(main())
