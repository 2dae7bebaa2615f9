"""The decomposition of ``--method priority`` without a MILP: every region priced at once, cut points by DP.

Same model as ``models/priority.py`` -- regions are blocks of adjacent rows, one per
UAV, priced by eqs 10-11 (:func:`cppmodel.routing.regions.region_parts`), min-max with
eq 3's delays -- solved exactly by :class:`cppmodel.routing.blockdp.BlockDP`:

1. the region table of every speed class: ``region_parts`` itself up to
   ``max_rows`` rows (Held-Karp tours for regions without targets, as the model's data),
   beyond it :func:`cppmodel.routing.sweeps.block_table` (the same numbers, vectorised);
2. an incumbent: the rows cut into blocks given to the first UAVs in launch order (or
   its reverse), by a DP over cut points; it bounds which UAVs can fly at all;
3. the UAVs that can matter, grouped by (delay, speeds), then the exact optimum;
4. regions go to the earliest UAVs of each group, then to any earlier idle UAV that
   flies them no later, so no row waits on a late launch while an earlier UAV idles.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.tours import speed_classes
from cppmodel.plans.targets import PriorityRows
from cppmodel.routing.blockdp import BlockDP, Decomposition, Group
from cppmodel.routing.heldkarp import HeldKarp
from cppmodel.routing.regions import region_parts
from cppmodel.routing.sweeps import block_table

INF = np.inf
MAX_STATES = 1 << 14
INCUMBENT_UAVS = 12


def region_time(parts: dict | None) -> float:
    """A region's eqs 10-11 flight by its cheaper way (inf when the UAV may not own it)."""
    if parts is None:
        return INF
    return min(((parts["chain"] + w[0]) + w[1]) + w[2] for w in parts["ways"].values())


def class_tables(graph: Graph, prio: PriorityRows | None, max_rows: int, classes: set[int]) -> dict[int, np.ndarray]:
    """``table[c][p, j]``: flight of speed class c over rows p..p+j (inf beyond the flight limit)."""

    R, lim = graph.n_rows, graph.max_flight_time_min
    out = {}
    for c in sorted(classes):
        if R <= max_rows:
            hk = HeldKarp(np.asarray(graph.times[c]), R)
            t = np.full((R, R), INF)
            for p in range(R):
                for j in range(R - p):
                    t[p, j] = region_time(region_parts(graph, c, range(p, p + j + 1), prio, hk))
        else:
            t = block_table(graph, c, prio)
        if lim is not None:
            t[t > lim + 1e-9] = INF
        out[c] = t
    return out


def _by_ends(table: np.ndarray) -> np.ndarray:
    """``C[p, e]`` = time of rows p..e-1 (inf unless e > p)."""
    R = table.shape[0]
    p, e = np.arange(R + 1)[:, None], np.arange(R + 1)[None, :]
    j = np.clip(e - p - 1, 0, R - 1)
    C = np.where((e > p) & (p < R), table[np.minimum(p, R - 1), j], INF)
    return C


def launch_order_value(graph: Graph, tables: dict[int, np.ndarray], uavs: list[int]) -> float:
    """Best cut of the rows into blocks flown by ``uavs`` in that order across the area (a feasible value)."""
    R = graph.n_rows
    by_ends = {c: _by_ends(t) for c, t in tables.items()}
    cls = speed_classes(graph)
    h = np.full(R + 1, INF)
    h[0] = 0.0
    for k in uavs:
        C = by_ends[cls[k]] + graph.delay(k + 1)
        h = np.minimum(h, np.min(np.maximum(h[:, None], C), axis=0))
    return float(h[R])


def incumbent(graph: Graph, tables: dict[int, np.ndarray]) -> float:
    """A feasible decomposition's value: the first UAVs, in launch order or its reverse, across the area."""
    first = list(range(min(graph.uavs, graph.n_rows, INCUMBENT_UAVS)))
    return min(launch_order_value(graph, tables, first), launch_order_value(graph, tables, first[::-1]))


def fleet_groups(graph: Graph, tables: dict[int, np.ndarray], z: float,
                 max_states: int = MAX_STATES) -> tuple[list[Group], bool]:
    """The UAVs that can fly a region within ``z``, grouped; and whether some had to be left out."""
    R = graph.n_rows
    cheapest = {c: float(t.min()) for c, t in tables.items()}
    cls = speed_classes(graph)
    groups: dict[tuple[float, int], list[int]] = {}
    for k in range(graph.uavs):
        c, d = cls[k], graph.delay(k + 1)
        g = groups.setdefault((d, c), [])
        if cheapest[c] + d <= z and len(g) < R:
            g.append(k)
    out = [Group(d, c, tuple(ks)) for (d, c), ks in sorted(groups.items(), key=lambda x: (x[0][0], x[1][:1]))
           if ks]
    restricted = False
    while int(np.prod([len(g.uavs) + 1 for g in out])) > max_states:
        last = out[-1]
        out[-1] = Group(last.delay, last.cls, last.uavs[:-1])
        if not out[-1].uavs:
            out.pop()
        restricted = True
    return out, restricted


def decompose(graph: Graph, prio: PriorityRows | None, max_rows: int = 14,
              tables: dict[int, np.ndarray] | None = None, max_states: int = MAX_STATES) -> Decomposition:
    """The optimal decomposition (value inf and no regions when none exists)."""
    tables = tables or class_tables(graph, prio, max_rows, set(speed_classes(graph)))
    z = incumbent(graph, tables)
    if not np.isfinite(z):          # no launch-order cut: any UAV may be needed
        z = max(float(t[np.isfinite(t)].max(initial=0.0)) for t in tables.values()) + graph.delay(graph.uavs)
    groups, restricted = fleet_groups(graph, tables, z, max_states)
    if not groups:
        return Decomposition(INF, (), restricted)
    dp = BlockDP(tables, groups)
    best = dp.solve(z)
    if not np.isfinite(best):
        return Decomposition(INF, (), restricted)
    taken = {g: 0 for g in range(len(groups))}
    blocks = []
    for p, e, g in dp.blocks(best):
        blocks.append((p, e, groups[g].uavs[taken[g]]))
        taken[g] += 1
    return Decomposition(best, tuple(no_idle_before(graph, tables, blocks)), restricted)


def no_idle_before(graph: Graph, tables: dict[int, np.ndarray], blocks: list[tuple[int, int, int]]
                   ) -> list[tuple[int, int, int]]:
    """Move each region to the earliest idle UAV that flies it no later than its owner does."""
    cls = speed_classes(graph)

    def when(k: int, p: int, e: int) -> float:
        return float(tables[cls[k]][p, e - p - 1]) + graph.delay(k + 1)

    out = sorted(blocks, key=lambda b: b[2])
    moved = True
    while moved:
        moved = False
        used = {k for _, _, k in out}
        for n, (p, e, k) in enumerate(out):
            i = next((i for i in range(k) if i not in used and when(i, p, e) <= when(k, p, e)), None)
            if i is not None:
                out[n] = (p, e, i)
                moved = True
                break
    return sorted(out, key=lambda b: b[2])
