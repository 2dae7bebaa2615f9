"""Stage 1 of the exact DP with battery swaps: every row set's best sorties, targets first.

``sortie_table`` turns the one-sortie tours of :mod:`cppmodel.routing.tours` (inf above
the flight limit) into each row set's least flights plus swaps over any number of
sorties, by (min, +) subset convolutions (:func:`cppmodel.routing.partition.convolve`);
``sorties_of`` reads the sorties behind a value. Used by :mod:`cppmodel.methods.exact`.
"""

from __future__ import annotations

import itertools

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.partition import convolve, submasks
from cppmodel.routing.tours import Tours

INF = np.inf


def one_sortie(graph: Graph, tours: Tours, c: int) -> np.ndarray:
    """Class c's tours, inf above the flight limit."""
    lim = graph.max_flight_time_min
    return tours.tour[c] if lim is None else np.where(tours.tour[c] > lim + 1e-9, INF, tours.tour[c])


def sortie_table(graph: Graph, tours: Tours, one: np.ndarray) -> np.ndarray:
    """Every row set's best sorties: flights plus ``swap`` per landing, targets first.

    Over the rows without targets (indexed like ``tours.full``): ``s(F) = min(t(F), min over
    A ⊂ F of t(A) + swap + s(F minus A))``, t the one-sortie flight (inf above the limit), a
    (min, +) subset convolution repeated until no set gets cheaper (once per sortie the best
    plans need, O(3^F) each). A set that also holds target rows Q (in priority order) is
    flown targets first: either its first sortie flies all of Q (first) and some rows A of F,
    then sorties over the rest of F (one more convolution per Q), or its first sortie flies
    only the first few targets of Q and the rest follows, targets first again (Q by size).
    More targets than ``max_per_uav`` cost inf, as in the tours.
    """
    swap, prio, full = graph.battery_swap_min, tours.prio, tours.full
    t = one[full].copy()
    t[0] = INF  # a sortie flies at least one row
    free = t.copy()
    while True:
        more = np.minimum(free, convolve(free + swap, t, op=np.add))
        if not (more < free).any():
            break
        free = more
    after = free + swap  # what sorties after a first one add
    after[0] = 0.0
    table = np.full(len(one), INF)
    table[full] = free
    table[0] = 0.0
    if prio is None:
        return table
    by_targets = {(): free}
    T = len(prio.rows)
    for size in range(1, T + 1):
        for q in itertools.combinations(range(T), size):
            qmask = sum(1 << prio.rows[i] for i in q)
            if prio.max_per_uav is not None and sum(prio.counts[i] for i in q) > prio.max_per_uav:
                by_targets[q] = np.full(len(full), INF)
                continue
            best = convolve(one[qmask | full], after, op=np.add)  # all of Q in the first sortie
            for j in range(1, size):  # only q[:j] in the first sortie
                best = np.minimum(best, one[sum(1 << prio.rows[i] for i in q[:j])] + swap + by_targets[q[j:]])
            by_targets[q] = best
            table[qmask | full] = best
    return table


def sorties_of(graph: Graph, tours: Tours, flights: dict, k: int, mask: int) -> list[int]:
    """The row sets of UAV k's sorties behind ``flights[class][mask]``, in flying order (one set without swaps).

    A first sortie may hold the set's first few target rows (in priority order) and then,
    only if it holds all of them, other rows (:func:`sortie_table`).
    """
    if not mask or not graph.multi_sortie:
        return [mask] if mask else []
    c, swap = tours.cls[k], graph.battery_swap_min
    one, s = one_sortie(graph, tours, c), flights[c]
    order = list(tours.prio.rows) if tours.prio is not None else []
    out = []
    while mask:
        if one[mask] <= s[mask] * (1 + 1e-9) + 1e-12:
            return out + [mask]
        mine = [r for r in order if mask >> r & 1]
        heads = [sum(1 << r for r in mine[:j]) for j in range(1, len(mine))]
        T = submasks(mask ^ sum(1 << r for r in mine))[:-1] | sum(1 << r for r in mine)  # all targets + some rows
        T = np.concatenate([np.asarray(heads, dtype=np.int64), T[T != 0]])
        vals = one[T] + swap + s[mask ^ T]
        a = int(T[int(np.argmin(vals))])
        out.append(a)
        mask ^= a
    return out
