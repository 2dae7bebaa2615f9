"""Targets first for the large-area search: who owns each target row, and moving ownership.

A target row is flown first by its owner (priority order, fixed entry end: see
:mod:`cppmodel.routing.heads`). Good owners are the UAVs that cover the target's part of
the area anyway: :func:`natural_owners` reads them off a plan made without targets, then
repairs ``max_per_uav`` by handing a UAV's extra targets to the UAV with room whose rows
lie nearest. :func:`move_target` carries one target row from one UAV's head to
another's (the local search's ownership move). The owner assignments are few enough to
try all of them only when there are at most ``limit`` (:func:`owner_starts`).
"""

from __future__ import annotations

import itertools
from typing import Sequence

import numpy as np

from cppmodel.graph import Graph
from cppmodel.plans.targets import PriorityRows
from cppmodel.routing.heads import heads_of
from cppmodel.search.routes import Routes


def _fits(prio: PriorityRows, owner: Sequence[int], uavs: int) -> bool:
    if prio.max_per_uav is None:
        return True
    load = np.zeros(uavs, dtype=int)
    for i, k in enumerate(owner):
        load[k] += prio.counts[i]
    return bool((load <= prio.max_per_uav).all())


def natural_owners(graph: Graph, prio: PriorityRows, routes: Sequence[Sequence[int]]) -> list[int] | None:
    """Each target row's owner: the UAV flying it in ``routes``, repaired to keep ``max_per_uav``.

    Returns None when the targets cannot be shared at all (more targets than the fleet's cap).
    """
    M, cap = graph.uavs, prio.max_per_uav
    if cap is not None and sum(prio.counts) > cap * M or any(c > (cap or c) for c in prio.counts):
        return None
    where = {o >> 1: k for k, r in enumerate(routes) for o in r}
    owner = [where[r] for r in prio.rows]
    if cap is None:
        return owner
    centre = [graph.points[[o + 1 for o in r]].mean(axis=0) if r else graph.points[0] for r in routes]
    load = [0] * M
    for i in sorted(range(len(owner)), key=lambda i: (-prio.counts[i], i)):  # big ones first
        k = owner[i]
        if load[k] + prio.counts[i] > cap:
            p = graph.points[2 * prio.rows[i] + 1]
            room = [u for u in range(M) if load[u] + prio.counts[i] <= cap]
            if not room:
                return _any_owners(prio, M)
            k = min(room, key=lambda u: (float(np.hypot(*(centre[u] - p))), u))
            owner[i] = k
        load[k] += prio.counts[i]
    return owner


def _any_owners(prio: PriorityRows, uavs: int) -> list[int] | None:
    """Some owner assignment within the cap when the repair found none (None: there is none)."""
    from cppmodel.routing.heads import TooManyOwners, feasible_owners

    try:
        found = feasible_owners(prio, uavs)
    except TooManyOwners:
        return None  # too many to enumerate, and first fit failed
    return [int(k) for k in found[0]] if len(found) else None


def owner_starts(prio: PriorityRows, uavs: int, natural: list[int], limit: int = 24) -> list[list[int]]:
    """Owner assignments to start from: all of them when few, else the natural one."""
    v = len(prio.rows)
    if uavs ** v <= limit:
        every = [list(c) for c in itertools.product(range(uavs), repeat=v) if _fits(prio, c, uavs)]
        return [natural] + [c for c in every if c != natural]
    return [natural]


def heads(prio: PriorityRows | None, owner: Sequence[int] | None, uavs: int) -> list[list[int]]:
    """Each UAV's head codes for an owner assignment (no heads without targets)."""
    if prio is None or owner is None:
        return [[] for _ in range(uavs)]
    return heads_of(prio, owner, uavs)


def move_target(s: Routes, prio: PriorityRows, i: int, b: int) -> bool:
    """Carry target row ``i`` (priority index) to UAV b's head; False when b has no room or owns it."""
    o = 2 * prio.rows[i] + int(prio.reversed[i])
    a = s.own[o >> 1]
    if a == b:
        return False
    rank = {2 * r + int(v): n for n, (r, v) in enumerate(zip(prio.rows, prio.reversed))}
    if prio.max_per_uav is not None:
        load = sum(prio.counts[rank[q]] for q in s.r[b][:s.nhead[b]])
        if load + prio.counts[i] > prio.max_per_uav:
            return False
    ra, rb = s.r[a][:], s.r[b][:]
    ra.remove(o)
    at = sum(1 for q in rb[:s.nhead[b]] if rank[q] < i)
    rb.insert(at, o)
    s.replace({a: ra, b: rb}, heads={a: s.nhead[a] - 1, b: s.nhead[b] + 1})
    return True
