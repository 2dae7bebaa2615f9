"""Plans flown in sorties: a one-battery plan cut into sorties, and the fleet of sorties.

With ``[fleet] max_flight_time_min`` and ``battery_swap_min`` the methods that do not plan
sorties themselves plan one battery per UAV; :func:`in_sorties` cuts such a plan into
sorties (handing over rows a slow UAV cannot fly, cutting the UAVs' shares again with the
swaps counted, raising the bound), and :func:`sortie_fleet` has ``fast`` plan every
sortie as a UAV of its own and keeps that plan where it is shorter. Called by
:func:`cppmodel.pipeline.run`.
"""

from __future__ import annotations

import time
from dataclasses import replace

from cppmodel.budget import Budget
from cppmodel.config import Config
from cppmodel.errors import PlanError
from cppmodel.graph import Graph
from cppmodel.methods import registry
from cppmodel.methods.base import Problem
from cppmodel.plans.plan import Plan, no_plan, relative_gap


RESPLIT_MAX_ROWS = 3000  # the sortie-aware re-split is O(L^2 / M) per bisection step
SORTIE_FLEET_HORIZON = 1.15  # sorties that would take off after this times the plan's makespan are left out
SORTIE_FLEET_SWAPS = 1  # rounds of the UAV-order descent in fast's start (a fleet of sorties is a big fleet)


def sortie_fleet(plan: Plan, one_battery: Plan, problem: Problem, graph: Graph, cfg: Config, budget: Budget,
                  seed: int, counted: tuple[float, str] | None = None) -> Plan:
    """``plan`` (a one-battery plan cut into sorties), or ``fast``'s plan for a fleet in which every
    sortie is a UAV of its own (:func:`~cppmodel.routing.sorties.sortie_fleet`) where that is shorter;
    up to ``RESPLIT_MAX_ROWS`` rows (3,000 rows and 20 UAVs: about 30 s against 5 s).

    The method planned as if one battery flew everything; the fleet of sorties makes
    ``fast`` weigh the flights out and home and the swaps of each sortie. Its plan, each
    UAV flying its sorties' rows in turn, is cut into sorties again by :func:`in_sorties`.
    With targets there are two candidates, the shorter kept:

    * each owner of ``plan`` flies its target rows first, as it did there (``max_per_uav``
      kept): in a sortie of their own, after which its fleet sorties launch
      (:func:`in_sorties` may then join them);
    * ``fast`` plans the fleet targets first, each sortie that owns targets flying them
      first, and each UAV flies its sorties that own targets before the others: a UAV's
      time does not depend on the order of its sorties. Where two of a UAV's sorties own
      targets, one goes whole to a UAV that owns none (:func:`_one_owner_sortie_each`),
      or else all its target rows open its first sortie, in priority order
      (:func:`_owned_first`).

    ``stats.sortie_fleet_min``: the other candidate's makespan. ``counted``: as for
    :func:`in_sorties`.
    """
    if all(len(u.sorties) <= 1 for u in plan.uavs) or graph.n_rows > RESPLIT_MAX_ROWS:
        return plan
    fast = registry.get("fast")
    params = replace(registry.params_for(fast, cfg), swaps=SORTIE_FLEET_SWAPS)
    horizon = plan.makespan_min * SORTIE_FLEET_HORIZON
    started = time.perf_counter()
    tried = [_heads_alone(plan, problem, graph, fast, params, budget, seed, horizon)]
    rest = budget.left(started)  # the second candidate shares the limit with the first
    if problem.prio is not None and rest is not None:
        tried.append(_fleet_targets_first(problem, graph, fast, params, rest, seed, horizon))
    others = [(in_sorties(_as_plan(problem, plan, one_battery, seqs, found.solve_seconds), graph, problem.prio,
                          counted), found) for seqs, found in tried if seqs is not None]
    others = [(o, found) for o, found in others if o.has_routes]
    late = ("; the time limit left no time to plan the fleet of sorties targets first"
            if problem.prio is not None and rest is None else "")
    if not others:
        return plan.with_(stats={**plan.stats, "sortie_fleet_min": None}, message=plan.message + late)
    other, found = min(others, key=lambda o_found: o_found[0].makespan_min)
    if other.makespan_min >= plan.makespan_min - 1e-9:
        return plan.with_(stats={**plan.stats, "sortie_fleet_min": other.makespan_min}, message=plan.message + late)
    stopped = (" (the time limit stopped that search: the seed alone no longer fixes this plan)"
               if found.stats.get("wall_limit_hit") else "")
    return other.with_(stats={**other.stats, "sortie_fleet_min": other.makespan_min,
                              "sortie_fleet_from_min": plan.makespan_min},
                       message=f"{other.message}; each sortie planned as a UAV of its own "
                               f"({plan.makespan_min:.2f} min when one battery was planned){stopped}{late}")


def _as_plan(problem: Problem, plan: Plan, one_battery: Plan, seqs: list, seconds: float) -> Plan:
    """The UAVs' sequences as a one-battery plan, with what ``one_battery`` says of itself."""
    from cppmodel.plans.plan import make_plan

    return make_plan(problem.graph, seqs, instance=plan.instance, method=plan.method, status=one_battery.status,
                     bound_min=one_battery.bound_min, solve_seconds=one_battery.solve_seconds + seconds,
                     solver=one_battery.solver, message=one_battery.message, stats=one_battery.stats)


def _heads_alone(plan: Plan, problem: Problem, graph: Graph, fast, params, budget: Budget, seed: int,
                 horizon: float) -> tuple[list | None, Plan | None]:
    """Each UAV's sequence when ``plan``'s owners fly their target rows in a sortie of their own and
    ``fast`` plans the fleet of sorties for the other rows (None: no plan, or a head over one battery),
    and ``fast``'s plan for the fleet (None where it did not run)."""
    from cppmodel.routing.sorties import join_sorties, sortie_fleet

    heads = _target_heads(plan.sequences(), problem.prio)
    first = [graph.flight(k, hd) if hd else 0.0 for k, hd in enumerate(heads)]
    if max(first) > graph.max_flight_time_min + 1e-9:
        return None, None  # an owner's targets alone need more than one battery: its first sortie flies more
    ready = [graph.delay(k + 1) + (t + graph.battery_swap_min if t else 0.0) for k, t in enumerate(first)]
    fleet, owners = sortie_fleet(graph, horizon, ready)
    found = fast.solve(replace(problem, graph=fleet, prio=None), params, budget, seed)
    if not found.has_routes:
        return None, found
    rest = join_sorties(owners, found.sequences(), graph.uavs)
    targets = {r for hd in heads for r, _ in hd}
    return [hd + [x for x in seq if x[0] not in targets] for hd, seq in zip(heads, rest)], found


def _fleet_targets_first(problem: Problem, graph: Graph, fast, params, budget: Budget, seed: int,
                         horizon: float) -> tuple[list | None, Plan]:
    """Each UAV's sequence when ``fast`` plans the fleet of sorties targets first (None: no plan, or
    a UAV over ``max_per_uav``), and ``fast``'s plan for the fleet."""
    from cppmodel.routing.sorties import fleet_sorties, sortie_fleet

    fleet, owners = sortie_fleet(graph, horizon)
    found = fast.solve(replace(problem, graph=fleet), params, budget, seed)
    if not found.has_routes:
        return None, found
    per = _one_owner_sortie_each(graph, problem.prio, fleet_sorties(owners, found.sequences(), graph.uavs))
    seqs = [_owned_first(problem.prio, mine) for mine in per]
    return (None if any(s is None for s in seqs) else seqs), found


def _one_owner_sortie_each(graph: Graph, prio, per: list[list]) -> list[list]:
    """The UAVs' sorties (``per``) with at most one sortie owning targets per UAV where that can be had.

    A UAV flies its target rows before any other, so of its sorties only one can hold
    target rows among others. A UAV's further owning sorties (the lowest priorities first)
    go whole to a UAV that owns none and can fly them, in exchange for one of its sorties
    or for nothing, whichever leaves the two UAVs' later time least (a UAV's time is its
    delay, its flights and its swaps, whatever their order). What is left is merged by
    :func:`_owned_first`.
    """
    rank = {r: i for i, r in enumerate(prio.rows)}
    lim, swap = graph.max_flight_time_min, graph.battery_swap_min or 0.0
    per = [list(mine) for mine in per]

    def owns(seq) -> bool:
        return any(r in rank for r, _ in seq)

    def time(k: int, sorties: list) -> float:
        return graph.delay(k + 1) + sum(graph.flight(k, q) for q in sorties) + swap * (len(sorties) - 1) \
            if sorties else 0.0

    def flies(k: int, seq) -> bool:
        return seq is None or graph.flight(k, seq) <= lim + 1e-9

    for k in range(graph.uavs):
        while sum(map(owns, per[k])) > 1:
            extra = max((q for q in per[k] if owns(q)), key=lambda q: min(rank[r] for r, _ in q if r in rank))
            best = None
            for j in range(graph.uavs):
                if j == k or any(map(owns, per[j])) or not flies(j, extra):
                    continue
                for back in [None] + [q for q in per[j] if flies(k, q)]:
                    mine = [q for q in per[k] if q is not extra] + ([back] if back is not None else [])
                    theirs = [q for q in per[j] if q is not back] + [extra]
                    score = max(time(k, mine), time(j, theirs))
                    if best is None or score < best[0]:
                        best = (score, j, mine, theirs)
            if best is None:
                break
            per[k], per[best[1]] = best[2], best[3]
    return per


def _owned_first(prio, sorties: list) -> list | None:
    """One UAV's sorties end to end, those owning targets first, its target rows opening the first
    in priority order (each sortie of a targets-first plan flies its own first); None over ``max_per_uav``."""
    rank = {r: i for i, r in enumerate(prio.rows)}
    flat = [x for s in sorted(sorties, key=lambda s: min((rank[r] for r, _ in s if r in rank), default=len(rank)))
            for x in s]
    mine = sorted((x for x in flat if x[0] in rank), key=lambda x: rank[x[0]])
    if prio.max_per_uav is not None and sum(prio.counts[rank[r]] for r, _ in mine) > prio.max_per_uav:
        return None
    return mine + [x for x in flat if x[0] not in rank]


def _target_heads(seqs: list, prio) -> list:
    """Each UAV's target rows, which its sequence flies first (none without targets)."""
    targets = set(prio.rows) if prio is not None else set()
    return [seq[:next((i for i, (r, _) in enumerate(seq) if r not in targets), len(seq))] for seq in seqs]


def _resplit_in_sorties(graph: Graph, sorties: list, prio=None) -> list | None:
    """The UAVs' rows end to end cut again with their sorties and swaps counted
    (:func:`cppmodel.routing.sorties.split_in_sorties`), each block cut into sorties; None
    if no split fits. With targets each UAV keeps its target rows, first (its heads); the
    other rows move."""
    from cppmodel.routing.sorties import cut_sorties, split_in_sorties

    seqs = [[x for s in cut for x in s] for cut in sorties]
    heads = _target_heads(seqs, prio)
    found = split_in_sorties(graph, [x for seq, hd in zip(seqs, heads) for x in seq[len(hd):]], heads)
    if found is None:
        return None
    cuts = [cut_sorties(graph, k, block) for k, block in enumerate(found[1])]
    return None if any(c is None for c in cuts) else cuts


def sortie_counts(counts) -> str:
    """The part of a plan's message that names its sorties: UAVs flying more than one, and how many."""
    return f"{_COUNTS_HEAD}{', '.join(f'UAV {k + 1}: {c}' for k, c in enumerate(counts) if c > 1) or 'one each'})"


def with_sortie_counts(message: str, part: str) -> str:
    """``message`` whose part naming the sorties (:func:`sortie_counts`) is replaced by ``part``, put first."""
    return "; ".join([part] + [p for p in message.split("; ") if p and not p.startswith(_COUNTS_HEAD)])


_COUNTS_HEAD = "flown in sorties ("


def in_sorties(plan: Plan, graph: Graph, prio=None, counted: tuple[float, str] | None = None) -> Plan:
    """A plan made without the flight limit, each UAV's rows cut into sorties that keep it.

    The method planned as if one battery flew everything; landing between rows costs
    ``battery_swap_min`` per landing. A row its UAV alone cannot fly within the battery
    (a slow UAV, mixed airspeeds) first goes to one that can
    (:func:`cppmodel.routing.sorties.hand_over`, ``stats.handed_over_rows``). The plan's bound
    (the relaxed problem's) stays valid, and where sorties were needed it is raised to the
    cheap bounds that charge every sortie its legs out and home and the swaps
    (:func:`cppmodel.routing.sorties.sortie_flights`); such a plan is no longer proven
    optimal (``feasible``, gap from the better bound). The UAVs' shares are then cut again
    with the swaps counted, where that is shorter, each owner keeping its target rows first
    (``stats.sortie_resplit_from_min``: the makespan before). ``counted``: the bound on
    ``graph`` (:func:`cppmodel.bounds.lower_bound`) when the caller has it already.
    """
    from cppmodel.plans.plan import make_plan
    from cppmodel.routing.sorties import NoTaker, cut_sorties, hand_over

    try:
        seqs, moved = hand_over(graph, plan.sequences(), prio)
    except NoTaker as stuck:
        others = [m for m in ("fast", "priority-exact") if m not in (plan.method, plan.solver)]
        return no_plan(instance=plan.instance, method=plan.method, status="no_solution",
                       solve_seconds=plan.solve_seconds, solver=plan.solver, stats=plan.stats,
                       message=f"{plan.method}: target row {stuck.row}, which its owner in this method's plan cannot "
                               f"fly within max_flight_time_min = {graph.max_flight_time_min:g}, has no other UAV "
                               "that can and has room for its targets (max_targets_per_uav); --method "
                               f"{' or '.join(others)} plans the battery with the targets (priority-exact where "
                               "its DP fits)")
    stats, status = dict(plan.stats), plan.status
    if moved:
        stats["handed_over_rows"], status = moved, "feasible"
    sorties = [cut_sorties(graph, k, seq) for k, seq in enumerate(seqs)]
    if any(cut is None for cut in sorties):
        raise PlanError("a row handed over cannot be flown by its new UAV")  # hand_over checked each one
    n = [len(s) for s in sorties]
    if max(n, default=1) <= 1:
        return make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method,
                         status=status, bound_min=plan.bound_min, solve_seconds=plan.solve_seconds,
                         solver=plan.solver, message=plan.message, stats=stats)
    from cppmodel.bounds import lower_bound

    bound = plan.bound_min
    again = _resplit_in_sorties(graph, sorties, prio) if graph.n_rows <= RESPLIT_MAX_ROWS else None
    if again is not None:
        before = make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method).makespan_min
        after = make_plan(graph, [], sorties=again, instance=plan.instance, method=plan.method).makespan_min
        if after < before - 1e-9:
            sorties, stats["sortie_resplit_from_min"] = again, before
            n = [len(s) for s in sorties]
    counted, name = counted or lower_bound(graph, prio)
    if bound is None or counted > bound:
        bound, stats["bound_from"] = counted, f"{name} with sorties"
    handed_note = f"rows {', '.join(map(str, moved))} handed to UAVs fast enough to fly them alone, " if moved else ""
    note = (f"{sortie_counts(n)}, {handed_note}{graph.battery_swap_min:g} min on the ground per battery swap; the bound "
            + ("counts the sorties and swaps each UAV's flight needs" if stats.get("bound_from", "").endswith("sorties")
               else "is the one-battery problem's"))
    out = make_plan(graph, [], sorties=sorties, instance=plan.instance, method=plan.method, status="feasible",
                    bound_min=bound, solve_seconds=plan.solve_seconds, solver=plan.solver,
                    message="; ".join(x for x in (plan.message, note) if x), stats=stats)
    if out.makespan_min is not None and out.makespan_min < bound <= out.makespan_min * (1 + 1e-9):
        bound = out.makespan_min  # equal up to rounding
    return out.with_(bound_min=bound, gap=relative_gap(out.makespan_min, bound))
