"""Stage 1 of the exact DP: every UAV's best closed route over every row set, targets first when asked.

``Tours(graph, prio).tour[c][S]`` is the shortest flight of speed class c over row set
S (Held-Karp, :mod:`cppmodel.routing.heldkarp`); with targets, a UAV owning target rows
flies them first, in priority order from their entry ends, then the rest of S, and a
set holding more targets than a UAV may own costs infinity. After the target prefix only
the other rows remain, so each Held-Karp table (one per node where a prefix can end, and
the launch point) runs over the rows without targets: 2^(R - T) sets, not 2^R.
:meth:`Tours.sequence` gives the route behind a value.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph
from cppmodel.plans.targets import PriorityRows
from cppmodel.routing.heldkarp import HeldKarp

INF = np.inf


def speed_classes(graph: Graph) -> list[int]:
    """For each UAV, the index of the first UAV with the same times (the same airspeed): O(M log M)."""
    _, first, inverse = np.unique(graph.airspeed, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].tolist()


class Tours:
    """``tour_k(S)`` for every UAV k and row set S, and the sequence behind each."""

    def __init__(self, graph: Graph, prio: PriorityRows | None) -> None:
        self.graph = graph
        self.prio = prio if prio is not None and prio.rows else None
        R = graph.n_rows
        self.cls = speed_classes(graph)
        taken = set(self.prio.rows) if self.prio else set()
        self.free = [r for r in range(R) if r not in taken]
        F = len(self.free)
        bits = np.array([1 << r for r in self.free], dtype=np.int64)
        self.full = ((np.arange(1 << F)[:, None] >> np.arange(F)[None, :]) & 1) @ bits if F else np.zeros(1, np.int64)
        self.hk: dict[tuple[int, int], HeldKarp] = {}
        self.tour: dict[int, np.ndarray] = {}
        for c in sorted(set(self.cls)):
            self.tour[c] = self._tours(c)

    def _tours(self, c: int) -> np.ndarray:
        """Class c's tour over every row set (inf where it holds too many targets)."""
        prio, R = self.prio, self.graph.n_rows
        base = self._hk(c, 0)
        if prio is None:
            return base.tour.copy()
        tour = np.full(1 << R, INF)
        t = np.asarray(self.graph.times[c])
        for sub in range(1 << len(prio.rows)):
            chosen = [i for i in range(len(prio.rows)) if sub >> i & 1]
            if prio.max_per_uav is not None and sum(prio.counts[i] for i in chosen) > prio.max_per_uav:
                continue
            if not chosen:
                tour[self.full] = base.tour
                continue
            pre, node = self._prefix(t, chosen)
            tour[self.full | sum(1 << prio.rows[i] for i in chosen)] = pre + self._hk(c, node).tour
        return tour

    def _hk(self, c: int, start: int) -> HeldKarp:
        """Held-Karp of class c over the rows without targets, from node ``start``."""
        if (c, start) not in self.hk:
            nodes = [0] + [n for r in self.free for n in self.graph.row_nodes(r)] + ([start] if start else [])
            t = np.asarray(self.graph.times[c])[np.ix_(nodes, nodes)]
            self.hk[c, start] = HeldKarp(t, len(self.free), len(nodes) - 1 if start else 0)
        return self.hk[c, start]

    def _prefix(self, t: np.ndarray, chosen: list[int]) -> tuple[float, int]:
        """Flight from the launch point through the chosen target rows, and where it ends."""
        nodes = self.graph.node_path([(self.prio.rows[i], self.prio.reversed[i]) for i in chosen])
        return float(sum(t[i, j] for i, j in zip(nodes, nodes[1:]))), nodes[-1]

    def sequence(self, k: int, mask: int) -> list[tuple[int, bool]]:
        """UAV k's (0-based) best sequence over ``mask``, target rows first."""
        c, prio = self.cls[k], self.prio
        chosen = [i for i, r in enumerate(prio.rows) if mask >> r & 1] if prio else []
        head = [(prio.rows[i], prio.reversed[i]) for i in chosen]
        start = self._prefix(np.asarray(self.graph.times[c]), chosen)[1] if chosen else 0
        rest = sum(1 << i for i, r in enumerate(self.free) if mask >> r & 1)
        return head + [(self.free[i], rev) for i, rev in self._hk(c, start).sequence(rest)]
