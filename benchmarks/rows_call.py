"""One whole call of a row model, as the CLI will make it: load, build, solve, read, check.

The same call as ``cppmodel solve --method milp --model coverage_rows``, with the switches
``bench_rows_calls.py`` measures (warm starts, the priority model); it was the call whose wall
time the acceptance of issue 12 counted before the CLI took the row models (Python start and
imports included when it is run as a subprocess). It prints one JSON object: status,
makespan, bound, seconds.

    python benchmarks/rows_call.py instances/printed/jinghong_printed.toml --uavs 3 --operators 2
    python benchmarks/rows_call.py --strip 9 --seed 1 --uavs 4 --operators 2 --warm fast
    python benchmarks/rows_call.py instances/printed/hongxiu_printed.toml --uavs 3 --operators 2 --priority

``--priority`` solves ``models/priority_rows.py`` with the instance's targets (the paper's
rule, at most 3 per UAV) and warm-starts from ``priority-exact`` or ``fast`` with targets.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

T0 = time.perf_counter()

from cppmodel.area.geometry import generate_rows  # noqa: E402 - timed from the first line
from cppmodel.area.reader import load_instance  # noqa: E402
from cppmodel.config import SolverConfig  # noqa: E402
from cppmodel.methods.milp import load_model  # noqa: E402
from cppmodel.modeling import rowmodel  # noqa: E402
from cppmodel.modeling.solvers import solve  # noqa: E402
from cppmodel.pipeline import graph_of  # noqa: E402
from cppmodel.plans.checker import plan_problems  # noqa: E402
from cppmodel.plans.plan import make_plan  # noqa: E402


def the_graph(args, with_targets: bool = False):
    """The graph of an instance file, or of the benchmark's seeded strip, with the asked fleet.

    With ``with_targets``: the graph and the instance's target rows (or None).
    """
    if args.strip:
        from bench_coverage import instance

        g = instance(args.strip, args.uavs, args.operators, args.seed)
        return (g, None) if with_targets else g
    inst = load_instance(args.instance).with_fleet(args.uavs, args.operators)
    rows = generate_rows(inst).rows
    g = graph_of(inst, rows)
    if not with_targets:
        return g
    from cppmodel.plans.targets import priority_rows

    return g, priority_rows(inst, rows, inst.target_rule, 3)


def start_plan(graph, warm: str, prio=None):
    """The plan a warm start comes from (``fast`` or ``exact``), or None."""
    if warm == "fast":
        from cppmodel.methods.fast import solve_fast

        return solve_fast(graph, prio=prio)
    if warm == "exact":
        from cppmodel.methods.exact import solve_exact

        return solve_exact(graph, prio=prio)
    return None


def solve_rows(graph, solver: SolverConfig, warm: str = "none", prio=None) -> dict:
    """Build, (warm start,) solve and check the row model (targets first with ``prio``)."""
    t = time.perf_counter()
    if prio is None:
        inst = load_model("coverage_rows").create_instance(rowmodel.pyomo_data(graph))
    else:
        inst = load_model("priority_rows").create_instance(rowmodel.priority_data(graph, prio))
    build = time.perf_counter() - t
    plan0 = start_plan(graph, warm, prio)
    started = plan0 is not None and plan0.has_routes and rowmodel.warm_start(inst, graph, plan0.sequences())
    res = solve(inst, solver, warm_start=bool(started))
    out = {"status": res.status, "makespan_min": None, "bound_min": res.bound, "gap": res.gap,
           "solve_seconds": res.seconds, "build_seconds": build, "nodes": res.nodes, "warm": warm,
           "warm_ok": bool(started)}
    if res.status in ("optimal", "feasible"):
        plan = make_plan(graph, rowmodel.routes(inst, graph), instance="rows", method="milp", status=res.status,
                         bound_min=res.bound)
        problems = plan_problems(plan, graph)
        if prio is not None:
            from cppmodel.plans.targets import targets_first_ok

            problems += targets_first_ok(plan, prio)
        out.update(makespan_min=plan.makespan_min, problems=problems[:3])
    return out


def main(argv=None) -> int:
    """One call; 0 when it returns a plan that passes the checker."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instance", nargs="?", help="an instance file (or use --strip)")
    ap.add_argument("--strip", type=int, default=0, help="rows of bench_coverage's seeded strip instead")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--uavs", type=int, required=True)
    ap.add_argument("--operators", type=int, required=True)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--solver", default="highs")
    ap.add_argument("--warm", choices=("none", "fast", "exact"), default="none")
    ap.add_argument("--priority", action="store_true", help="targets first: models/priority_rows.py")
    args = ap.parse_args(argv)
    graph, prio = the_graph(args, with_targets=True)
    if args.priority and prio is None:
        ap.error("--priority needs an instance file with targets")
    out = solve_rows(graph, SolverConfig(name=args.solver, time_limit_s=args.time_limit), args.warm,
                     prio if args.priority else None)
    out["rows"] = graph.n_rows
    out["call_seconds"] = time.perf_counter() - T0
    print(json.dumps(out))
    return 0 if out["status"] in ("optimal", "feasible") and not out.get("problems") else 1


if __name__ == "__main__":
    sys.exit(main())
