"""Routes out of, and warm starts into, the arc model as printed (``models/coverage.py``).

The paper's nodes: 1 is the launch point, row r's ends are 2r+2 (start) and 2r+3 (end);
``X[i, j, k] = 1`` when UAV k flies the arc i -> j. The row-level models have their own
glue in :mod:`cppmodel.modeling.rowmodel`.
"""

from __future__ import annotations

from cppmodel.graph import Graph


class NotWholeRows(ValueError):
    """The model's X does not describe routes of whole rows from node 1 (an edited model)."""


def routes_from_x(inst, graph: Graph) -> list[list[tuple[int, bool]]]:
    """Follow X[i, j, k] from node 1 for every UAV; row-end pairs become oriented rows."""
    import pyomo.environ as pyo

    n, seqs = graph.n_nodes, []
    for k in range(1, graph.uavs + 1):
        succ = {}
        for i in range(1, n + 1):
            for j in range(1, n + 1):
                if i != j and (pyo.value(inst.X[i, j, k], exception=False) or 0) > 0.5:
                    succ.setdefault(i, []).append(j)
        path, node = [], 1
        while succ.get(node):
            node = succ[node].pop(0)
            if node == 1:
                break
            path.append(node)
            if len(path) > n:
                break
        seq = []
        for a, b in zip(path[0::2], path[1::2]):
            # paper nodes: row r has ends 2r+2 (start) and 2r+3 (end)
            if a == b or (a - 2) // 2 != (b - 2) // 2:
                raise NotWholeRows(f"UAV {k} flies node {a} -> node {b}, which is no row")
            seq.append(((a - 2) // 2, a > b))
        if len(path) % 2:
            raise NotWholeRows(f"UAV {k}'s route ends half-way along a row (node {path[-1]})")
        seqs.append(seq)
    return seqs


def warm_start(inst, graph: Graph, seqs) -> None:
    """Set X, u, m, T_k and T to the values of a known plan (a MIP start)."""
    for v in inst.X.values():
        v.set_value(0)
    order, times = 1, []
    for k, seq in enumerate(seqs, start=1):
        node = 1
        for r, rev in seq:
            a, b = (2 * r + 3, 2 * r + 2) if rev else (2 * r + 2, 2 * r + 3)
            inst.X[node, a, k].set_value(1)
            inst.X[a, b, k].set_value(1)
            inst.u[a].set_value(order)
            inst.u[b].set_value(order + 1)
            order += 2
            node = b
        if seq:
            inst.X[node, 1, k].set_value(1)
        times.append(graph.flight(k - 1, seq) + (graph.delay(k) if seq else 0.0))
        inst.T_k[k].set_value(times[-1])
    inst.m.set_value(sum(1 for s in seqs if s))
    inst.T.set_value(max(times, default=0.0))
