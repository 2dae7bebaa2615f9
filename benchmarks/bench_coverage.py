"""Benchmark: eqs 3-9 as written (--method milp, HiGHS) vs the exact DP (--method exact).

For each size (rows R, UAVs M, operators O) it builds a seeded instance (the first R rows
of a seeded random strip-shaped area, launch point off one corner), solves it both ways
and writes one CSV row per solve: method, solve seconds, status, makespan, bound, gap,
nodes. Timings on two shared cores vary up to ~3x between runs: compare within a run.

    python benchmarks/bench_coverage.py --out benchmarks/results/coverage.csv --time-limit 60
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import time
from pathlib import Path

import pandas as pd

from cppmodel.config import SolverConfig
from cppmodel.methods.exact import solve_exact
from cppmodel.area.geometry import generate_rows
from cppmodel.pipeline import graph_of as build_graph
from cppmodel.area.reader import parse_instance
from cppmodel.app.io import write_csv
from cppmodel.methods.milp import solve_milp

SIZES = [(4, 2, 1), (6, 2, 1), (6, 3, 2), (6, 4, 2), (8, 2, 1), (8, 3, 2), (8, 4, 2), (12, 4, 2)]


def instance(rows: int, uavs: int, operators: int, seed: int):
    """A seeded quadrilateral about 1.5-2.5 km long, wide enough for ``rows`` rows of 150 m."""
    rng = random.Random(seed * 1000 + rows)
    length, width = rng.uniform(1500, 2500), rows * 150.0
    skew = rng.uniform(-300, 300)
    poly = [[400, 200], [400 + length, 200 + rng.uniform(-50, 50)],
            [400 + length + skew, 200 + width], [400 + skew * 0.5, 200 + width]]
    data = {"launch": [0.0, 0.0], "area": {"polygon": poly},
            "sensor": {"footprint_m": 150.0 / 0.8 * 0.999, "overlap": 0.2},
            "fleet": {"uavs": uavs, "operators": operators, "setup_time_min": 2.0, "speed_m_per_s": 12.5}}
    inst = parse_instance(data, f"bench-{rows}-{seed}")
    rws = generate_rows(inst).rows[:rows]
    return build_graph(inst, rws)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/coverage.csv")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per MILP solve")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--max-rows", type=int, default=12, help="skip sizes with more rows")
    ap.add_argument("--milp-max-rows", type=int, default=8, help="no MILP above this many rows")
    args = ap.parse_args(argv)
    cfg = SolverConfig(time_limit_s=args.time_limit)
    out = []
    for seed in range(args.seeds):
        for R, M, O in SIZES:
            if R > args.max_rows:
                continue
            g = instance(R, M, O, seed)
            t = time.perf_counter()
            ex = solve_exact(g)
            ex_wall = time.perf_counter() - t
            out.append({"rows": g.n_rows, "uavs": M, "operators": O, "seed": seed, "method": "exact (DP)",
                        "solve_seconds": ex.solve_seconds, "wall_seconds": ex_wall, "status": ex.status,
                        "makespan_min": ex.makespan_min, "bound_min": ex.bound_min, "gap": ex.gap, "nodes": None})
            print(f"R={R} M={M} O={O} exact {ex.makespan_min:.4f} in {ex.solve_seconds:.3f} s", file=sys.stderr)
            if R > args.milp_max_rows:
                continue
            t = time.perf_counter()
            mp = solve_milp(g, cfg)
            wall = time.perf_counter() - t
            out.append({"rows": g.n_rows, "uavs": M, "operators": O, "seed": seed, "method": "milp (eqs 3-9 as written)",
                        "solve_seconds": mp.solve_seconds, "wall_seconds": wall, "status": mp.status,
                        "makespan_min": mp.makespan_min, "bound_min": mp.bound_min, "gap": mp.gap,
                        "nodes": mp.stats.get("nodes")})
            print(f"R={R} M={M} O={O} milp  {mp.status} {mp.makespan_min} bound {mp.bound_min} gap {mp.gap} "
                  f"in {mp.solve_seconds:.1f} s", file=sys.stderr)
            if mp.status == "optimal" and not math.isclose(mp.makespan_min, ex.makespan_min, rel_tol=1e-6):
                print("MISMATCH between milp and exact optima", file=sys.stderr)
                return 1
    df = pd.DataFrame(out)
    write_csv(Path(args.out), df)
    print(df.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
