"""Targets-first heads: each UAV's target rows, flown first in priority order.

A UAV with a head is used even when the rest of its route is empty.
"""

from __future__ import annotations

import itertools
from typing import Any, Sequence

import numpy as np

from cppmodel.graph import Graph


OWNER_LIMIT = 100_000  # owner assignments a method that enumerates them (aco, gd) lists at most


class TooManyOwners(Exception):
    """More owner assignments than :func:`feasible_owners` lists; ``sentence`` says so for ``method``."""

    def __init__(self, rows: int, uavs: int, limit: int) -> None:
        super().__init__(rows, uavs, limit)
        self.rows, self.uavs, self.limit = rows, uavs, limit

    def sentence(self, method: str) -> str:
        return (f"{method}: {self.rows} target rows over {self.uavs} UAVs give {self.uavs ** self.rows:,} owner "
                f"assignments, more than the {self.limit:,} it lists; --method fast or priority plans them.")


def feasible_owners(prio: Any, uavs: int, limit: int = OWNER_LIMIT) -> np.ndarray:
    """Every owner assignment of the target rows (F, v) that keeps ``max_per_uav``; raises
    :class:`TooManyOwners` above ``limit`` assignments (before listing them)."""
    v = len(prio.rows) if prio is not None else 0
    if uavs ** v > limit:
        raise TooManyOwners(v, uavs, limit)
    if v == 0:
        return np.zeros((1, 0), dtype=int)
    combos = np.array(list(itertools.product(range(uavs), repeat=v)), dtype=int)
    if prio.max_per_uav is not None:
        counts = np.asarray(prio.counts)
        load = np.stack([(counts * (combos == k)).sum(axis=1) for k in range(uavs)], axis=1)
        combos = combos[(load <= prio.max_per_uav).all(axis=1)]
    return combos


def heads_of(prio: Any, owner: Sequence[int], uavs: int) -> list[list[int]]:
    """Each UAV's head: the codes of the target rows it owns, in priority order."""
    heads: list[list[int]] = [[] for _ in range(uavs)]
    if prio is not None:
        for i, k in enumerate(owner):
            heads[int(k)].append(2 * prio.rows[i] + int(prio.reversed[i]))
    return heads


def head_arrays(graph: Graph, heads: Sequence[Sequence[int]]) -> tuple[np.ndarray, ...]:
    """Per UAV: head flight from the launch point (open), end node, and whether used."""
    m = graph.uavs
    flight, end, used = np.zeros(m), np.zeros(m, dtype=int), np.zeros(m, dtype=bool)
    for k, h in enumerate(heads):
        node, t = 0, graph.times[k]
        for o in h:
            flight[k] += t[node, o + 1] + t[o + 1, (o ^ 1) + 1]
            node = (o ^ 1) + 1
        end[k], used[k] = node, bool(h)
    return flight, end, used
