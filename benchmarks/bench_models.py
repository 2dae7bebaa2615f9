"""Benchmark: eqs 3-9 as printed (models/coverage.py) vs the row model (models/coverage_rows.py)
vs the exact DP, per size (rows R, UAVs M, operators O) and solver.

Instances are bench_coverage's seeded strips (``--sizes``) and, with ``--paper``, the
printed rows of Jinghong and Hongxiu with 2-5 UAVs and 1-2 operators. Every MILP gets the
same time limit and one thread; the row model runs cold and, with ``--warm``, started from
``fast``'s plan (which also sets its cutoff T_upper). Solvers that are not installed are
skipped with a note. One CSV row per solve, written atomically; ``seconds`` is the
median over ``--repeats`` (only solves proven within ``--repeat-below`` seconds are
repeated). Two shared cores vary up to ~3x between runs: compare within a run.

    python benchmarks/bench_models.py --time-limit 120 --paper --warm --repeats 3
    python benchmarks/bench_models.py --sizes 4x2x1,8x3x2 --time-limit 20 --solvers highs   # short
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import pandas as pd

from bench_coverage import instance as strip_graph
from rows_call import solve_rows
from cppmodel.app.io import write_csv
from cppmodel.area.geometry import generate_rows
from cppmodel.area.reader import load_instance
from cppmodel.config import SolverConfig
from cppmodel.errors import SolverUnavailable
from cppmodel.methods.exact import solve_exact
from cppmodel.methods.milp import solve_milp
from cppmodel.modeling.solvers import check_solver
from cppmodel.pipeline import graph_of

ROOT = Path(__file__).resolve().parents[1]
SIZES = "4x2x1,4x3x2,6x2x1,6x3x2,6x4x2,8x2x1,8x3x2,8x4x2,9x3x1,9x4x2,9x5x2,10x4x2,12x4x1,12x4x2,14x4x2,14x5x2"


def cases(args):
    """(label, rows, uavs, operators, seed, graph) for every instance asked for."""
    out = []
    for spec in args.sizes.split(",") if args.sizes else []:
        R, M, O = (int(v) for v in spec.split("x"))
        for seed in range(args.seeds):
            out.append(("strip", R, M, O, seed, strip_graph(R, M, O, seed)))
    if args.paper:
        for name in ("jinghong", "hongxiu"):
            base = load_instance(ROOT / "instances" / "printed" / f"{name}_printed.toml")
            for M in (2, 3, 4, 5):
                for O in (1, 2):
                    inst = base.with_fleet(M, O)
                    g = graph_of(inst, generate_rows(inst).rows)
                    out.append((name, g.n_rows, M, O, 0, g))
    return out


def timed(fn, repeats: int, below: float):
    """Run ``fn`` up to ``repeats`` times (once unless proven in under ``below`` s); last result, all seconds."""
    secs, res = [], None
    for _ in range(max(1, repeats)):
        t = time.perf_counter()
        res = fn()
        secs.append(time.perf_counter() - t)
        if secs[-1] >= below or res["status"] != "optimal":
            break
    return res, secs


def run_printed(graph, solver):
    """models/coverage.py through --method milp's path."""
    p = solve_milp(graph, solver, model="coverage")
    return {"status": p.status, "makespan_min": p.makespan_min, "bound_min": p.bound_min, "gap": p.gap,
            "nodes": p.stats.get("nodes")}


def run_dp(graph):
    """The exact DP."""
    p = solve_exact(graph)
    return {"status": p.status, "makespan_min": p.makespan_min, "bound_min": p.bound_min, "gap": p.gap, "nodes": None}


def solvers_here(names: str) -> list[str]:
    """The asked solvers that are installed (the others are reported and skipped)."""
    ok = []
    for name in names.split(","):
        try:
            check_solver(SolverConfig(name=name))
            ok.append(name)
        except SolverUnavailable:
            print(f"solver {name} is not installed here: skipped", file=sys.stderr)
    return ok


def jobs(label: str, R: int, args, solvers: list[str]):
    """(model, solver) pairs to run on an instance of R rows."""
    out = [("dp", "dp")]
    for s in solvers:
        if s != "highs" and (R > args.other_max_rows or (label != "strip" and not args.other_on_paper)):
            continue
        if R <= args.printed_max_rows:
            out.append(("printed", s))
        out.append(("rows", s))
        if args.warm and s == "highs":
            out.append(("rows+fast", s))
    return out


def one(model: str, solver: str, graph, args):
    """One (possibly repeated) solve: its result and seconds."""
    cfg = SolverConfig(name=solver, time_limit_s=args.time_limit) if solver != "dp" else None
    if model == "dp":
        return timed(lambda: run_dp(graph), args.repeats, args.repeat_below)
    if model == "printed":
        return timed(lambda: run_printed(graph, cfg), args.repeats, args.repeat_below)
    warm = "fast" if model == "rows+fast" else "none"
    return timed(lambda: solve_rows(graph, cfg, warm), args.repeats, args.repeat_below)


def markdown(df: pd.DataFrame) -> str:
    """The CSV as a README table: one line per instance, 'status seconds' per model and solver."""
    cell = df.assign(cell=[f"{'opt' if st == 'optimal' else st} {sec:.1f}" + ("" if st != "feasible" or g != g else
                           f" (gap {100 * g:.0f}%)") for st, sec, g in zip(df.status, df.seconds, df.gap)],
                     col=df.model + "/" + df.solver)
    wide = cell.pivot_table(index=["instance", "rows", "uavs", "operators", "seed"], columns="col", values="cell",
                            aggfunc="first", sort=False).fillna("-").reset_index()
    cols = list(wide.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in wide.itertuples(index=False)]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Run the benchmark; 1 if a proven MILP optimum differs from the DP's."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/models.csv")
    ap.add_argument("--sizes", default=SIZES, help="comma-separated RxMxO; '' for none")
    ap.add_argument("--paper", action="store_true",
                    help="add Jinghong and Hongxiu's printed rows, 2-5 UAVs, 1-2 operators")
    ap.add_argument("--time-limit", type=float, default=120.0, help="seconds per MILP solve")
    ap.add_argument("--solvers", default="highs,glpk,cbc")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=1, help="solves per case; seconds is their median")
    ap.add_argument("--repeat-below", type=float, default=30.0, help="repeat only solves proven faster than this")
    ap.add_argument("--printed-max-rows", type=int, default=8, help="no printed model above this many rows")
    ap.add_argument("--other-max-rows", type=int, default=8, help="no glpk/cbc above this many rows")
    ap.add_argument("--other-on-paper", action="store_true", help="run glpk/cbc on the paper instances too")
    ap.add_argument("--warm", action="store_true", help="also run the row model warm-started from fast")
    ap.add_argument("--table", metavar="CSV", help="print a results CSV as a markdown table, and stop")
    args = ap.parse_args(argv)
    if args.table:
        print(markdown(pd.read_csv(args.table)))
        return 0
    solvers, out = solvers_here(args.solvers), []
    for label, R, M, O, seed, g in cases(args):
        dp = None
        for model, solver in jobs(label, R, args, solvers):
            res, secs = one(model, solver, g, args)
            dp = res["makespan_min"] if model == "dp" else dp
            same = res["status"] == "optimal" and dp is not None and abs(res["makespan_min"] - dp) <= 1e-6 * max(1, dp)
            out.append({"instance": label, "rows": R, "uavs": M, "operators": O, "seed": seed, "model": model,
                        "solver": solver, "status": res["status"], "makespan_min": res["makespan_min"],
                        "bound_min": res["bound_min"], "gap": res["gap"], "nodes": res.get("nodes"),
                        "seconds": statistics.median(secs), "runs": len(secs), "equals_dp": same})
            print(f"{label} R={R} M={M} O={O} s={seed} {model:9s} {solver:5s} {res['status']:11s} "
                  f"{statistics.median(secs):7.2f} s  {res['makespan_min']}", file=sys.stderr, flush=True)
            if res["status"] == "optimal" and dp is not None and not same:
                print(f"MISMATCH: {model}/{solver} proves {res['makespan_min']}, the DP {dp}", file=sys.stderr)
                return 1
        write_csv(Path(args.out), pd.DataFrame(out))  # after every case: a long run keeps what it has
    print(pd.DataFrame(out).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
