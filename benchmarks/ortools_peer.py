"""OR-Tools routing as a peer for eqs 3-9 (the ``[bench]`` extra): one instance, one JSON line out.

The model, as the project notes describe it: every row is two nodes, one per direction
of flight, in a mandatory disjunction (exactly one is flown); the arc u -> v costs the
transit from u's exit to v's entry plus flying v; a vehicle's first arc also carries its
launch delay ``d_k`` (eq 3), so an unused vehicle costs nothing. A time dimension with a
global span cost (coefficient 100) is the makespan; arc costs (the flights) break ties;
``max_flight_time_min`` caps each vehicle's end time at ``d_k`` + the limit. The search
starts from the boustrophedon split (``--method serpentine``) and runs guided local search
for ``--time-limit`` seconds. Times are integers in 1e-4 min. The plan is rebuilt with
cppmodel's own clock and passed through its checker before it is reported.

    python benchmarks/ortools_peer.py instance.toml --time-limit 10
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

SCALE = 10_000


def _matrix(graph, k: int, delay: float) -> list[list[int]]:
    """Integer arc costs of UAV k over nodes 0 (launch) and 1 + o (oriented row o)."""
    n_or = 2 * graph.n_rows
    codes = np.arange(n_or)
    entry, exit_ = codes + 1, (codes ^ 1) + 1
    fly = graph.arc_time(k, entry, exit_)
    out_node = np.concatenate([[0], exit_])       # where a vehicle stands after node u
    m = np.zeros((n_or + 1, n_or + 1))
    for u0 in range(0, n_or + 1, 512):
        u = np.arange(u0, min(u0 + 512, n_or + 1))
        m[u, 1:] = graph.arc_time(k, out_node[u][:, None], entry[None, :]) + fly[None, :]
        m[u, 0] = graph.arc_time(k, out_node[u], np.zeros(len(u), dtype=int))
    m[0, 1:] += delay
    m[0, 0] = 0.0
    return np.rint(m * SCALE).astype(np.int64).tolist()


def solve(graph, start_routes, time_limit: float) -> list[list[int]]:
    """Routes (oriented-row codes per UAV) after GLS from ``start_routes``."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    M, n_or = graph.uavs, 2 * graph.n_rows
    man = pywrapcp.RoutingIndexManager(n_or + 1, M, 0)
    rt = pywrapcp.RoutingModel(man)
    cls: dict[float, int] = {}
    evals = []
    for k in range(M):
        key = (float(graph.airspeed[k]), graph.delay(k + 1))
        if key not in cls:
            cls[key] = rt.RegisterTransitMatrix(_matrix(graph, k, graph.delay(k + 1)))
        evals.append(cls[key])
        rt.SetArcCostEvaluatorOfVehicle(evals[-1], k)
    cap = 10 ** 15 if graph.max_flight_time_min is None else None
    caps = [cap or int((graph.delay(k + 1) + graph.max_flight_time_min) * SCALE) for k in range(M)]
    rt.AddDimensionWithVehicleTransitAndCapacity(evals, 0, caps, True, "time")
    rt.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(100)
    for r in range(graph.n_rows):
        rt.AddDisjunction([man.NodeToIndex(1 + 2 * r), man.NodeToIndex(2 + 2 * r)])
    p = pywrapcp.DefaultRoutingSearchParameters()
    p.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    p.time_limit.FromMilliseconds(int(time_limit * 1000))
    init = rt.ReadAssignmentFromRoutes([[1 + o for o in r] for r in start_routes], True)
    sol = rt.SolveFromAssignmentWithParameters(init, p) if init is not None else rt.SolveWithParameters(p)
    if sol is None:
        return []
    out = []
    for k in range(M):
        i, seq = rt.Start(k), []
        while not rt.IsEnd(i):
            node = man.IndexToNode(i)
            if node:
                seq.append(node - 1)
            i = sol.Value(rt.NextVar(i))
        out.append(seq)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instance")
    ap.add_argument("--time-limit", type=float, default=10.0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    from cppmodel.area.geometry import generate_rows
    from cppmodel.area.reader import load_instance
    from cppmodel.methods.serpentine import solve_serpentine
    from cppmodel.pipeline import graph_of
    from cppmodel.plans.checker import plan_problems
    from cppmodel.plans.plan import make_plan
    from cppmodel.routing.codes import decode, encode

    inst = load_instance(args.instance)
    graph = graph_of(inst, generate_rows(inst).rows)
    start = solve_serpentine(graph)
    routes = solve(graph, [encode(s) for s in start.sequences()], args.time_limit)
    plan = make_plan(graph, [decode(r) for r in routes], instance=inst.name, method="ortools") if routes else None
    bad = plan_problems(plan, graph) if plan else ["no solution"]
    print(json.dumps({"makespan_min": plan.makespan_min if plan and not bad else None,
                      "start_min": start.makespan_min, "problems": bad,
                      "solve_seconds": time.perf_counter() - t0}))
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
