"""Important targets (section 2.3): each target's search row, entry end and detection time.

Two rules choose a target's search row (instance ``options.target_rule`` or config
``priority.target_rule``):

``paper`` (the default)
    the paper's rule: the turning point nearest the target, ``n = argmin dis(n_i, O)``,
    and its row, entered at that turning point.
``footprint``
    the row whose footprint strip contains the target (the row nearest to it), entered
    at the end nearest the target. Flying that row is what actually images the target.

Why ``paper`` is the default: it is the method we reproduce, and its printed plans follow
it (Hongxiu, 2 operators/3 UAVs: rows b and c flown first from their left ends; our
decomposition then finds the printed 10.983 min). Why ``footprint`` exists: the paper's
rule can choose a row that never sees the target. On Hongxiu the command post
(1500, 600) is nearest to e-left (394 m away), yet row e's strip passes far from it; the
footprint rule gives row b, whose strip contains it. On Jinghong both rules give row H
from H-left. Detection times are only meaningful under ``footprint``.

The detection time of a target is when the UAV flying its search row passes the point
of that row nearest the target: launch delay plus flight up to that point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cppmodel.graph import Graph
from cppmodel.area.model import Instance, Row, Target
from cppmodel.plans.checker import leg_minutes
from cppmodel.plans.plan import Plan, TargetReport


@dataclass(frozen=True)
class PriorityRows:
    """Target rows in priority order, each with its entry orientation and target count.

    ``reversed[i]`` is True when row ``rows[i]`` is entered at its end; ``counts[i]`` is how
    many targets it holds (at most ``max_per_uav`` targets per UAV; None: no limit).
    """

    rows: tuple[int, ...]
    reversed: tuple[bool, ...]
    counts: tuple[int, ...]
    max_per_uav: int | None = 3


def _seg_dist(p, a, b) -> tuple[float, float]:
    """Distance from p to segment ab, and the fraction along ab of the nearest point."""
    p, a, b = map(np.asarray, (p, a, b))
    ab = b - a
    s = float(np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab))), s


SHARE_NODES = 50_000  # states the exact packing search visits at most (beyond: unknown, the methods answer)


def unshareable(prio: PriorityRows | None, uavs: int) -> str | None:
    """The sentence saying why no plan can fly the targets first within ``max_per_uav``, or None.

    A target row goes whole to one owner, so the rows' target counts must pack into ``uavs``
    owners of at most ``max_per_uav`` each: bin packing. That is the instance's property, the
    same for every method, so it is said before any method runs. First fit by decreasing
    count proves a packing; Martello and Toth's bound L2 proves there is none; between the
    two an exact search (:func:`_packs`) decides within ``SHARE_NODES`` states, else the
    question is left to the methods (None), so this never delays a run.
    """
    cap = None if prio is None else prio.max_per_uav
    if cap is None or not prio.rows:
        return None
    counts = sorted(prio.counts, reverse=True)
    if counts[0] > cap:
        row = prio.rows[prio.counts.index(counts[0])]
        return (f"row {row} holds {counts[0]} targets, more than priority.max_targets_per_uav = {cap}, and a target "
                "row is flown whole by one UAV: raise the cap (more UAVs cannot help).")
    if _first_fit(counts, cap) <= uavs or (_l2(counts, cap) <= uavs and _packs(counts, cap, uavs) is not False):
        return None
    shown = ", ".join(map(str, counts[:12])) + (", ..." if len(counts) > 12 else "")
    return (f"the {len(counts)} target rows hold {sum(counts)} targets ({shown} a row), which "
            f"{uavs} UAVs of at most priority.max_targets_per_uav = {cap} each cannot share (a target row is flown "
            "whole by one UAV): add UAVs or raise the cap.")


def unowned(prio: PriorityRows | None, graph: Graph) -> str | None:
    """The sentence saying why no owners can fly the target rows, or None: with battery swaps and
    mixed airspeeds, a target row can be owned only by a UAV that flies it out and back in one
    sortie, and those UAVs may lack the room for its targets under ``max_per_uav`` (the
    methods had answered ``no_solution`` or ``infeasible`` after their work). Decided by
    :func:`_owned` within ``SHARE_NODES`` states, else left to the methods (None)."""
    cap = None if prio is None else prio.max_per_uav
    if cap is None or not prio.rows or not graph.multi_sortie or len(set(graph.airspeed.tolist())) < 2:
        return None
    lim = graph.max_flight_time_min
    able = [[k for k in range(graph.uavs) if min(graph.flight(k, [(r, v)]) for v in (False, True)) <= lim + 1e-9]
            for r in prio.rows]
    if any(not a for a in able) or all(len(a) == graph.uavs for a in able):
        return None  # a row no UAV flies: unflyable_row says so; every UAV able: unshareable decides
    if _owned(list(prio.counts), able, cap, graph.airspeed.tolist()) is not False:
        return None
    narrow = [r for r, a in zip(prio.rows, able) if len(a) < graph.uavs]
    fast = sorted({k + 1 for r, a in zip(prio.rows, able) if r in narrow for k in a})
    return (f"target row{'s' * (len(narrow) > 1)} {', '.join(map(str, narrow))} can be owned only by UAV"
            f"{'s' * (len(fast) > 1)} {', '.join(map(str, fast))}, fast enough to fly "
            f"{'each' if len(narrow) > 1 else 'it'} out and back within max_flight_time_min = {lim:g}, and the "
            f"targets cannot be shared with at most priority.max_targets_per_uav = {cap} each (a target row is "
            "flown whole by its owner): raise the battery or the cap, or add fast UAVs.")


def _owned(counts: list[int], able: list[list[int]], cap: int, speed: list[float]) -> bool | None:
    """Whether each target row can go to one of its ``able`` UAVs within ``cap`` targets each: a
    depth-first search (a loop: a thousand rows are a thousand levels), rows with the fewest able
    UAVs first, UAVs of one speed and load one choice; None past ``SHARE_NODES`` states."""
    order = sorted(range(len(counts)), key=lambda i: (len(able[i]), -counts[i]))
    loads = [0] * len(speed)

    def options(i: int) -> list[int]:
        seen, out = set(), []
        for k in able[i]:
            if loads[k] + counts[i] <= cap and (speed[k], loads[k]) not in seen:
                seen.add((speed[k], loads[k]))
                out.append(k)
        return out

    stack, placed, nodes = [options(order[0])], [], 0
    while stack:
        if not stack[-1]:  # no UAV left for this row: undo the row before it
            stack.pop()
            if placed:
                k, i = placed.pop()
                loads[k] -= counts[i]
            continue
        nodes += 1
        if nodes > SHARE_NODES:
            return None
        k, i = stack[-1].pop(), order[len(placed)]
        loads[k] += counts[i]
        placed.append((k, i))
        if len(placed) == len(order):
            return True
        stack.append(options(order[len(placed)]))
    return False


def _first_fit(counts: list[int], cap: int) -> int:
    """Owners that first fit needs for ``counts`` (decreasing) within ``cap``: at least the fewest."""
    loads: list[int] = []
    for c in counts:
        k = next((k for k, x in enumerate(loads) if x + c <= cap), None)
        if k is None:
            loads.append(c)
        else:
            loads[k] += c
    return len(loads)


def _l2(counts: list[int], cap: int) -> int:
    """Martello and Toth's lower bound L2 on the owners ``counts`` need (each at most ``cap``); its
    value changes only where alpha is 0 or a count of at most cap / 2, so only those are tried."""
    best = math.ceil(sum(counts) / cap)
    for a in {0} | {c for c in counts if c <= cap / 2}:
        j1 = [c for c in counts if c > cap - a]
        j2 = [c for c in counts if cap - a >= c > cap / 2]
        j3 = [c for c in counts if cap / 2 >= c >= a]
        room = len(j2) * cap - sum(j2)
        best = max(best, len(j1) + len(j2) + max(0, math.ceil((sum(j3) - room) / cap)))
    return best


def _packs(counts: list[int], cap: int, uavs: int) -> bool | None:
    """Whether ``counts`` (decreasing) pack into ``uavs`` owners of at most ``cap``: a depth-first
    search whose state is how many owners carry each load 0..cap (owners of equal load are one
    choice, and a state is cap + 1 numbers however many UAVs there are), failed states
    remembered; None past ``SHARE_NODES`` states. A loop, not recursion: a thousand target
    rows are a thousand levels."""
    failed: set[tuple[int, tuple[int, ...]]] = set()
    start = (uavs,) + (0,) * cap
    stack = [(0, start, 0)]  # (row, owners per load, the least load still to try)
    visited = 0
    while stack:
        i, per, low = stack.pop()
        if i == len(counts):
            return True
        if low == 0:
            if (i, per) in failed:
                continue
            visited += 1
            if visited > SHARE_NODES:
                return None
        c = counts[i]
        load = next((x for x in range(low, cap - c + 1) if per[x]), None)
        if load is None:
            failed.add((i, per))
            continue
        stack.append((i, per, load + 1))  # the next load for this row, after this one's subtree
        nxt = list(per)
        nxt[load] -= 1
        nxt[load + c] += 1
        stack.append((i + 1, tuple(nxt), 0))
    return False


def search_row(target: Target, rows: tuple[Row, ...], rule: str) -> tuple[int, bool]:
    """The target's search row and whether it is entered at its ``end`` (flown reversed)."""
    if rule == "paper":
        best = min(((math.dist(target.position, p), r, e) for r, row in enumerate(rows)
                    for e, p in enumerate((row.start, row.end))))
        return best[1], bool(best[2])
    r = min(range(len(rows)), key=lambda i: (_seg_dist(target.position, rows[i].start, rows[i].end)[0], i))
    row = rows[r]
    return r, math.dist(target.position, row.end) < math.dist(target.position, row.start)


def priority_rows(inst: Instance, rows: tuple[Row, ...], rule: str,
                  max_per_uav: int | None = 3) -> PriorityRows | None:
    """The target rows in priority order (a row holding several targets appears once)."""
    if not inst.targets:
        return None
    out_rows, rev, counts = [], [], []
    for t in sorted(inst.targets, key=lambda t: t.priority):
        r, e = search_row(t, rows, rule)
        if r in out_rows:
            counts[out_rows.index(r)] += 1
            continue
        out_rows.append(r)
        rev.append(e)
        counts.append(1)
    return PriorityRows(tuple(out_rows), tuple(rev), tuple(counts), max_per_uav)


def target_reports(inst: Instance, rows: tuple[Row, ...], graph: Graph, plan: Plan,
                   rule: str, footprint_m: float | None = None) -> tuple[TargetReport, ...]:
    """Each target's search row, entry, UAV and detection time in ``plan`` (any method).

    ``offset_m`` is the target's distance from its search row and ``in_footprint`` whether
    that is within half the footprint (None without a sensor): under the ``paper`` rule a
    search row need not see its target, and then the detection time is only nominal.
    """
    out = []
    for t in sorted(inst.targets, key=lambda t: t.priority):
        r, e = search_row(t, rows, rule)
        entry = rows[r].end if e else rows[r].start
        offset, _ = _seg_dist(t.position, rows[r].start, rows[r].end)
        seen = None if footprint_m is None else offset <= footprint_m / 2 + 1e-9
        uav, when = None, None
        for u in plan.uavs:
            if r not in u.rows:
                continue
            uav = u.uav
            when = _detection(graph, u, r, t.position)
            break
        out.append(TargetReport(t.name, t.priority, t.position, r, entry, uav, when, offset, seen))
    return tuple(out)


def _detection(graph: Graph, u, r: int, position) -> float:
    """When UAV ``u`` passes the point of row ``r`` nearest ``position``: walked along its route.

    The route's own coordinates are walked leg by leg (ground speeds on demand, landings
    for a battery swap counted), so sorties and wind are included and no dense matrix is built.
    """
    a, b = graph.row_nodes(r)
    ends = {tuple(graph.points[a]), tuple(graph.points[b])}
    v, launch = float(graph.airspeed[u.uav - 1]), graph.launch
    clock = u.launch_delay_min
    pts = list(u.route)
    for j, (p, q) in enumerate(zip(pts, pts[1:])):
        leg = leg_minutes(p, q, v, graph.wind)
        if {tuple(p), tuple(q)} == ends:
            _, s = _seg_dist(position, p, q)
            return float(clock + s * leg)
        clock += leg
        if 0 < j + 1 < len(pts) - 1 and math.dist(q, launch) <= 1e-6:
            clock += graph.battery_swap_min or 0.0  # landed between sorties
    raise ValueError(f"row {r} is not on UAV {u.uav}'s route")


def targets_first_ok(plan: Plan, prio: PriorityRows | None) -> list[str]:
    """Problems with the targets-first rule: each UAV's target rows first, in priority order."""
    if prio is None:
        return []
    problems = []
    order = {r: i for i, r in enumerate(prio.rows)}
    for u in plan.uavs:
        mine = [(i, r, v) for i, (r, v) in enumerate(zip(u.rows, u.reversed)) if r in order]
        if [i for i, _, _ in mine] != list(range(len(mine))):
            problems.append(f"UAV {u.uav} does not fly its target rows first")
        if [order[r] for _, r, _ in mine] != sorted(order[r] for _, r, _ in mine):
            problems.append(f"UAV {u.uav} flies its target rows out of priority order")
        for _, r, v in mine:
            if v != prio.reversed[order[r]]:
                problems.append(f"UAV {u.uav} enters target row {r} from the wrong end")
    return problems
