"""Re-split: the routes of a local search joined into one row order and cut again optimally.

Moves that change one or two routes cannot shift work along a chain of UAVs (the
critical UAV gives a row to its neighbour, who gives one to the next, ...); the optimal
cut of a giant sequence does exactly that, for every cut point at once, and reassigns
the pieces to the UAVs by a descent over their order
(:func:`cppmodel.search.blocks.best_blocks`). The routes are joined in a given UAV
order, each flown forwards or backwards so that the hops between consecutive routes are
shortest (a two-state dynamic programme over the routes); the cut may fly a piece
either way. Cutting at the old route ends gives the old plan back, so a re-split never
makes a plan worse.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from cppmodel.graph import Graph
from cppmodel.search.blocks import BlockSplit, Pattern, best_blocks
from cppmodel.search.routes import Routes


def _oriented(s: Routes, order: Sequence[int]) -> list[list[int]]:
    """Each route's free codes (after its head), forwards or backwards, hops between them shortest."""
    parts = [s.r[k][s.nhead[k]:] for k in order]
    parts = [p for p in parts if p]
    if not parts:
        return []
    t = s.A.of(0)
    flip = [[o ^ 1 for o in reversed(p)] for p in parts]
    ways = [(p, f) for p, f in zip(parts, flip)]
    cost, back = [0.0, 0.0], []
    for n in range(1, len(ways)):
        new, arg = [0.0, 0.0], [0, 0]
        for w in (0, 1):
            entry = ways[n][w][0] + 1
            c = [cost[v] + t((ways[n - 1][v][-1] ^ 1) + 1, entry) for v in (0, 1)]
            arg[w] = int(c[1] < c[0])
            new[w] = c[arg[w]]
        cost = new
        back.append(arg)
    w = int(cost[1] < cost[0])
    pick = [w]
    for arg in reversed(back):
        w = arg[w]
        pick.append(w)
    pick.reverse()
    return [ways[n][w] for n, w in enumerate(pick)]


def resplit(graph: Graph, s: Routes, order: Sequence[int], swaps: int = 3,
            perm: Sequence[int] | None = None) -> tuple[BlockSplit, list[int]]:
    """The best cut of the routes joined in UAV ``order`` (heads stay with their UAVs).

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    s : Routes
        The current routes.
    order : sequence of int
        Every UAV once: the order the routes are joined in, and the first UAV order tried.
    swaps : int
        Rounds of descent over the UAV order.
    perm : sequence of int, optional
        The UAV order of the cut's pieces (default: ``order``), e.g. ``order`` with two
        UAVs exchanged: the pieces then go to other UAVs than the ones that flew them.

    Returns
    -------
    (BlockSplit, list of int)
        The routes (heads included) and the UAV order of the cut.
    """
    giant = [o for p in _oriented(s, order) for o in p]
    heads = [s.r[k][:s.nhead[k]] for k in range(graph.uavs)]
    codes = np.asarray(giant, dtype=np.int64)
    flags = (codes & 1).astype(bool)
    patterns = [Pattern(flags, False), Pattern(~flags, True)]
    return best_blocks(graph, codes >> 1, patterns, [list(order if perm is None else perm)], heads, swaps)
