"""Eqs 10-11's parts of one region: the cost of a UAV flying a block of adjacent rows, targets first.

A region is a block of adjacent rows. Without targets it is flown by its optimal route
(Held-Karp) or, beyond its size, the better boustrophedon; with targets, the UAV flies
its target rows first in priority order, then G_q (rows before the last search row) and
G_v+1 (rows after it), each boustrophedon outward, joined in the cheaper of the two ways
(eq 11's min). :mod:`cppmodel.methods.priority` explains the reading of the paper.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph
from cppmodel.plans.targets import PriorityRows
from cppmodel.routing.heldkarp import HeldKarp

Seq = list[tuple[int, bool]]


def _sweep(graph: Graph, t: np.ndarray, rows: list[int], node: int) -> tuple[float, Seq, int, float]:
    """Boustrophedon over ``rows`` in the given order from ``node``.

    Returns (internal time n_A -> n_B, sequence, final node, the transit into n_A).
    """
    seq: Seq = []
    internal = first = 0.0
    for i, r in enumerate(rows):
        a, b = graph.row_nodes(r)
        rev = t[node, b] < t[node, a]          # enter at the side where the UAV is
        if rev:
            a, b = b, a
        if i == 0:
            first = t[node, a]
        else:
            internal += t[node, a]
        internal += t[a, b]
        seq.append((r, bool(rev)))
        node = b
    return internal, seq, node, first


def region_parts(graph: Graph, k: int, block: range, prio: PriorityRows | None,
                 hk: HeldKarp | None, t=None) -> dict | None:
    """Eqs 10-11's parts for UAV k (0-based) flying ``block``; None if not allowed.

    ``t[i, j]`` gives UAV k's arc times (default: the dense matrix; large areas pass
    :class:`cppmodel.routing.sweeps.LazyTimes`).
    """
    t = np.asarray(graph.times[k]) if t is None else t
    own = [i for i, r in enumerate(prio.rows) if r in block] if prio else []
    if not own:
        mask = sum(1 << r for r in block)
        if hk is not None:
            seq = hk.sequence(mask)
            tour = float(hk.tour[mask])
        else:  # too many rows for Held-Karp: the better boustrophedon of the two ends
            cands = [_sweep(graph, t, list(rr), 0) for rr in (list(block), list(block)[::-1])]
            best = min(cands, key=lambda c: c[0] + c[3] + t[c[2], 0])
            seq, tour = best[1], best[0] + best[3] + t[best[2], 0]
        parts = {"chain": 0.0, "ways": {1: (tour, 0.0, 0.0, seq), 2: (tour, 0.0, 0.0, seq)}}
        return parts
    if prio.max_per_uav is not None and sum(prio.counts[i] for i in own) > prio.max_per_uav:
        return None
    chain, node, head = 0.0, 0, []
    for i in own:
        a, b = graph.row_nodes(prio.rows[i])
        if prio.reversed[i]:
            a, b = b, a
        chain += t[node, a] + t[a, b]
        node = b
        head.append((prio.rows[i], prio.reversed[i]))
    last = prio.rows[own[-1]]
    taken = {prio.rows[i] for i in own}
    g_q = [r for r in range(last - 1, block.start - 1, -1) if r not in taken]      # outward, before
    g_v1 = [r for r in range(last + 1, block.stop) if r not in taken]             # outward, after
    ways = {}
    for w, (first, second) in {1: (g_q, g_v1), 2: (g_v1, g_q)}.items():
        t1, s1, n1, l1 = _sweep(graph, t, first, node)
        t2, s2, n2, l2 = _sweep(graph, t, second, n1)
        link = l1 + l2 + t[n2, 0]
        tq, tv = (t1, t2) if w == 1 else (t2, t1)
        ways[w] = (tq, tv, link, head + s1 + s2)
    return {"chain": chain, "ways": ways}
