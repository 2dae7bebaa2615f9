"""``--method exact``: the proven optimum of eqs 3-9 by dynamic programming over row sets.

Why this is eqs 3-9 and not an approximation of them: with eq 4 (every row end entered
once), eq 5 (flow conservation per UAV) and eq 7 (the two ends of a row joined by one
arc), a UAV that enters a row end must leave through its partner, so every feasible X of
the model is a set of closed routes from node 1, each a sequence of whole rows flown in
one direction. Eq 6 removes the cycles that avoid node 1. A solution is therefore fully
described by (a) which rows each UAV flies, (b) their order and direction; its cost is
eq 3's ``T_k`` and its objective ``max_k T_k``. The two stages below enumerate exactly
this space, with dominance only, so the value they return is the optimum of the model.

1. Held-Karp over oriented rows: for every row set S and every last oriented row, the
   shortest flight from the launch point covering S; closing the route back to node 1
   gives ``tour_k(S)``, the best flight of UAV k over S (one table per distinct speed
   matrix ``C/V^k``). A flight-time limit makes ``tour_k(S)`` infinite where exceeded.
2. Min-max partition over UAVs in launch order: ``g_k(S) = min over T ⊆ S of
   max(g_{k-1}(S minus T), tour_k(T) + d_k)``, with ``d_k = t_s ceil(k/O)`` when T is not
   empty and 0 otherwise (eq 3), ``g_0(empty) = 0``. ``g_M(all rows)`` is the optimum.

Targets first (``priority-exact``) changes stage 1 only: a UAV owning target rows flies
them first, in priority order and from their entry ends, then the rest of its set.

Cost: stage 1 is O(2^R R^2), stage 2 O(M 3^R); 12 rows and 4 UAVs take well under a
second with numpy, and ``max_rows`` (default 14) guards memory.
"""

from __future__ import annotations

import time
import numpy as np

from cppmodel.graph import Graph
from cppmodel.plan import Plan, make_plan, no_plan
from cppmodel.targets import PriorityRows

INF = np.inf


class HeldKarp:
    """Stage 1 for one time matrix: best open paths over oriented rows from a start node."""

    def __init__(self, t: np.ndarray, n_rows: int, start: int = 0) -> None:
        R = n_rows
        o = np.arange(2 * R)
        r = o // 2
        self.entry = np.where(o % 2 == 0, 2 * r + 1, 2 * r + 2)
        self.exit = np.where(o % 2 == 0, 2 * r + 2, 2 * r + 1)
        self.rowtime = t[self.entry, self.exit]
        self.trans = t[self.exit][:, self.entry] + self.rowtime[None, :]
        self.ret = t[self.exit, 0]
        self.t, self.R, self.start = t, R, start
        f = np.full((1 << R, 2 * R), INF)
        for rr in range(R):
            for d in (0, 1):
                oo = 2 * rr + d
                f[1 << rr, oo] = t[start, self.entry[oo]] + self.rowtime[oo]
        masks = np.arange(1 << R)
        pop = np.array([bin(m).count("1") for m in range(1 << R)]) if R else np.zeros(1, int)
        for s in range(2, R + 1):
            layer = masks[pop == s]
            for rr in range(R):
                sel = layer[(layer >> rr) & 1 == 1]
                prev = sel ^ (1 << rr)
                cand = f[prev][:, :, None] + self.trans[None, :, 2 * rr:2 * rr + 2]
                f[sel, 2 * rr:2 * rr + 2] = cand.min(axis=1)
        self.f = f
        closed = f + self.ret[None, :]
        self.tour = closed.min(axis=1) if R else np.zeros(1)
        self.tour[0] = 0.0 if start == 0 else t[start, 0]

    def sequence(self, mask: int) -> list[tuple[int, bool]]:
        """The oriented rows of the best closed route over ``mask`` (backtracking)."""
        if mask == 0:
            return []
        f = self.f
        o = int(np.argmin(f[mask] + self.ret))
        seq = [o]
        while True:
            prev = mask ^ (1 << (o // 2))
            if prev == 0:
                break
            cand = f[prev] + self.trans[:, o]
            o_prev = int(np.argmin(cand))
            seq.append(o_prev)
            mask, o = prev, o_prev
        return [(oo // 2, bool(oo % 2)) for oo in reversed(seq)]


def _speed_classes(graph: Graph) -> list[int]:
    """For each UAV, the index of the first UAV with the same time matrix."""
    cls = []
    for k in range(graph.uavs):
        for j in range(k):
            if np.array_equal(graph.times[j], graph.times[k]):
                cls.append(cls[j])
                break
        else:
            cls.append(k)
    return cls


class _Tours:
    """``tour_k(S)`` for every UAV k and row set S, and the sequence behind each."""

    def __init__(self, graph: Graph, prio: PriorityRows | None) -> None:
        self.graph, self.prio = graph, prio
        R = graph.n_rows
        self.cls = _speed_classes(graph)
        self.hk: dict[tuple[int, int], HeldKarp] = {}
        self.tour: dict[int, np.ndarray] = {}
        for c in sorted(set(self.cls)):
            t = np.asarray(graph.times[c])
            base = self._hk(c, 0)
            if prio is None or not prio.rows:
                self.tour[c] = base.tour.copy()
                continue
            tour = np.full(1 << R, INF)
            tmask = sum(1 << r for r in prio.rows)
            free = np.array([m for m in range(1 << R) if m & tmask == 0])
            for sub in range(1 << len(prio.rows)):
                chosen = [i for i in range(len(prio.rows)) if sub >> i & 1]
                if prio.max_per_uav is not None and sum(prio.counts[i] for i in chosen) > prio.max_per_uav:
                    continue
                pmask = sum(1 << prio.rows[i] for i in chosen)
                if not chosen:
                    tour[free] = base.tour[free]
                    continue
                pre, node = self._prefix(t, chosen)
                hk = self._hk(c, node)
                tour[free | pmask] = pre + hk.tour[free]
            self.tour[c] = tour

    def _hk(self, c: int, start: int) -> HeldKarp:
        if (c, start) not in self.hk:
            self.hk[c, start] = HeldKarp(np.asarray(self.graph.times[c]), self.graph.n_rows, start)
        return self.hk[c, start]

    def _prefix(self, t: np.ndarray, chosen: list[int]) -> tuple[float, int]:
        """Flight from the launch point through the chosen target rows, and where it ends."""
        nodes = self.graph.node_path([(self.prio.rows[i], self.prio.reversed[i]) for i in chosen])
        return float(sum(t[i, j] for i, j in zip(nodes, nodes[1:]))), nodes[-1]

    def sequence(self, k: int, mask: int) -> list[tuple[int, bool]]:
        """UAV k's (0-based) best sequence over ``mask``, target rows first."""
        c = self.cls[k]
        prio = self.prio
        if prio is None or not prio.rows:
            return self._hk(c, 0).sequence(mask)
        chosen = [i for i, r in enumerate(prio.rows) if mask >> r & 1]
        head = [(prio.rows[i], prio.reversed[i]) for i in chosen]
        rest = mask & ~sum(1 << prio.rows[i] for i in chosen)
        start = self._prefix(np.asarray(self.graph.times[c]), chosen)[1] if chosen else 0
        return head + self._hk(c, start).sequence(rest)


def _submask_pairs(R: int) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (S, T) with T a subset of S, as two arrays (3^R of them)."""
    S = np.zeros(1, dtype=np.int64)
    T = np.zeros(1, dtype=np.int64)
    for b in range(R):
        bit = 1 << b
        S = np.concatenate([S, S | bit, S | bit])
        T = np.concatenate([T, T, T | bit])
    return S, T


def solve_exact(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
                max_rows: int = 14, method: str | None = None) -> Plan:
    """The proven optimum of eqs 3-9 (plus targets first when ``prio`` is given)."""
    t0 = time.perf_counter()
    method = method or ("priority-exact" if prio else "exact")
    R, M = graph.n_rows, graph.uavs
    if R > max_rows:
        return no_plan(instance=instance, method=method, status="no_solution",
                       message=f"{R} rows exceed the exact method's max_rows = {max_rows} "
                               f"(its memory grows as 3^R); raise [exact] max_rows in the config or use --method gd/aco/milp.",
                       solve_seconds=time.perf_counter() - t0)
    tours = _Tours(graph, prio)
    full = (1 << R) - 1
    lim = graph.max_flight_time_min
    cost = []
    for k in range(M):
        tour = tours.tour[tours.cls[k]]
        c = tour + graph.delay(k + 1)
        if lim is not None:
            c = np.where(tour > lim + 1e-9, INF, c)
        c[0] = 0.0
        cost.append(c)
    S, T = _submask_pairs(R)
    g_prev = np.full(1 << R, INF)
    g_prev[0] = 0.0
    gs = [g_prev]
    for k in range(M):
        vals = np.maximum(g_prev[S ^ T], cost[k][T])
        g = np.full(1 << R, INF)
        np.minimum.at(g, S, vals)
        gs.append(g)
        g_prev = g
    best = float(gs[M][full])
    if not np.isfinite(best):
        return no_plan(instance=instance, method=method, status="infeasible",
                       message=_why_infeasible(graph, tours, cost, prio),
                       solve_seconds=time.perf_counter() - t0)
    # reconstruct the partition, last UAV first
    masks = [0] * M
    rest = full
    for k in range(M, 0, -1):
        target = gs[k][rest]
        sub = rest
        while True:
            if max(gs[k - 1][rest ^ sub], cost[k - 1][sub]) <= target + 1e-12:
                masks[k - 1] = sub
                break
            if sub == 0:
                raise AssertionError("partition reconstruction failed")
            sub = (sub - 1) & rest
        rest ^= masks[k - 1]
    masks = _used_first(graph, tours.cls, masks)
    seqs = [tours.sequence(k, masks[k]) for k in range(M)]
    return make_plan(graph, seqs, instance=instance, method=method, status="optimal",
                     bound_min=best, solve_seconds=time.perf_counter() - t0, solver="dp",
                     stats={"states": int(len(S)) * M + (1 << R) * 2 * R})


def _used_first(graph: Graph, cls: list[int], masks: list[int]) -> list[int]:
    """Among interchangeable UAVs (same delay, same speeds), give the rows to the first ones.

    They cost the same, so the optimum is unchanged; plans then never show UAV 3 idle
    while UAV 4, launched in the same batch, flies.
    """
    out = list(masks)
    groups: dict[tuple[float, int], list[int]] = {}
    for k in range(graph.uavs):
        groups.setdefault((graph.delay(k + 1), cls[k]), []).append(k)
    for ks in groups.values():
        used = [out[k] for k in ks if out[k]] + [0] * sum(1 for k in ks if not out[k])
        for k, m in zip(ks, used):
            out[k] = m
    return out


def _why_infeasible(graph: Graph, tours: _Tours, cost: list[np.ndarray], prio) -> str:
    lim = graph.max_flight_time_min
    if lim is not None:
        single = [min(tours.tour[c][1 << r] for c in set(tours.cls)) for r in range(graph.n_rows)]
        worst = int(np.argmax(single))
        if single[worst] > lim + 1e-9:
            return (f"row {worst} alone needs {single[worst]:.2f} min of flight (out and back), more than "
                    f"max_flight_time_min = {lim:g}; no plan can keep the endurance limit.")
        return (f"the rows cannot be split among {graph.uavs} UAVs so that each flies at most "
                f"max_flight_time_min = {lim:g} min; add UAVs or raise the limit.")
    if prio is not None and prio.max_per_uav is not None:
        return (f"{sum(prio.counts)} targets cannot be shared among {graph.uavs} UAVs with at most "
                f"{prio.max_per_uav} targets each; add UAVs or cluster the targets.")
    return "no feasible plan exists."
