"""``--method gd``: the paper's "GD" baseline (ref 16), read as Greedy construction + Descent.

The paper names "GD" and cites it but never defines it. This reading follows the
classic two-phase scheme for multi-vehicle routing: a greedy nearest-neighbour
construction, then descent (local search) until no move improves (G. Laporte and
F. Semet, "Classical heuristics for the capacitated VRP", in P. Toth and D. Vigo (eds),
*The Vehicle Routing Problem*, SIAM, 2002: nearest-neighbour construction and
improvement by local search).

* Construction: UAVs 1..m (launch order, every m in 1..M tried) start at the launch
  point; repeatedly the UAV whose current time (launch delay + flight so far + the way
  back, i.e. its eq 3 time if it stopped now) is smallest takes the unflown oriented row
  whose entry end is nearest to where it stands. Restart 0 is deterministic; later
  restarts draw among the ``candidates`` nearest rows (seeded), GRASP-like.
* Descent: first improvement in a seeded random scan order over the moves *relocate* a
  row (to any UAV, position and direction), *swap* two rows (each direction kept or
  flipped), *2-opt* inside a route (a segment reversed, its rows flipped) and *flip* a
  row's direction. A move improves when it lowers eq 3's ``max_k T_k``, or keeps it and
  lowers the sum of the ``T_k``; with a flight limit the total excess over it comes first.
* Targets first: target rows are handed out first (priority order, to the UAV with the
  smallest current time that keeps ``max_per_uav``) and stay at the head of their UAV's
  route in priority order with their fixed direction; the other moves never touch
  heads; a *target* move carries a target row to another UAV's head, a *tswap* move
  exchanges two UAVs' target rows (``max_per_uav`` kept). Restarts after the first also
  draw the targets' owners at random among the assignments that keep ``max_per_uav``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cppmodel.plans.targets import PriorityRows
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan, make_plan, no_plan
from cppmodel.budget import Budget, Clock
from cppmodel.methods.base import Method, Problem, param
from cppmodel.routing.codes import TOL, Key, RouteTimer, better, decode
from cppmodel.routing.heads import TooManyOwners, feasible_owners
from cppmodel.routing.split import limit_message, wall_note

Routes = list[list[int]]


@dataclass(frozen=True)
class GdParams:
    """GD settings (the ``[gd]`` config table); ``--iterations`` overrides ``restarts``."""

    restarts: int = param(20, "constructions + descents; the first is deterministic")
    max_iterations: int = param(10_000, "improving moves allowed per descent")
    time_limit_s: float = param(20.0, "wall-clock safety net in seconds (reported when it stops the search)")
    candidates: int = param(3, "restarts after the first pick among this many nearest rows")

    def __post_init__(self) -> None:
        for name in ("restarts", "max_iterations", "candidates"):
            if getattr(self, name) < 1:
                raise ValueError(name, "must be at least 1")
        if self.time_limit_s <= 0:
            raise ValueError("time_limit_s", "must be positive")


class _Search:
    """Greedy construction and descent for one graph, one seed."""

    def __init__(self, graph: Graph, prio: PriorityRows | None, rng: np.random.Generator) -> None:
        self.timer, self.M, self.rng = RouteTimer(graph), graph.uavs, rng
        rows = prio.rows if prio is not None else ()
        self.targets = [2 * r + int(prio.reversed[i]) for i, r in enumerate(rows)]
        self.rank = {o: i for i, o in enumerate(self.targets)}
        self.count = {o: prio.counts[i] for i, o in enumerate(self.targets)}
        self.cap = prio.max_per_uav if prio is not None else None
        self.free = [r for r in range(graph.n_rows) if r not in set(rows)]
        self.owners = feasible_owners(prio, self.M)
        self.evaluations = self.moves = 0

    # -------------------------------------------------------------- construction
    def greedy(self, m: int, cand: int) -> tuple[Routes, list[int]] | None:
        """Nearest-row greedy over UAVs 0..m-1 (None when the targets do not fit)."""
        t, delay = self.timer.t, self.timer.delay
        routes: Routes = [[] for _ in range(self.M)]
        pos, fl = [0] * self.M, [0.0] * self.M

        def score(k: int) -> tuple[float, int]:
            return delay[k] + fl[k] + t[k][pos[k]][0], k

        def take(k: int, o: int) -> None:
            fl[k] += t[k][pos[k]][o + 1] + t[k][o + 1][(o ^ 1) + 1]
            pos[k] = (o ^ 1) + 1
            routes[k].append(o)

        ok = self.owners[self.owners.max(axis=1, initial=0) < m]
        if len(ok) == 0:
            return None
        if cand > 1:  # restarts draw the targets' owners among the feasible ones
            ok = ok[int(self.rng.integers(len(ok)))][None]
        for i, o in enumerate(self.targets):
            k = min({int(u) for u in ok[:, i]}, key=score)
            ok = ok[ok[:, i] == k]
            take(k, o)
        nhead = [len(r) for r in routes]
        left = set(self.free)
        while left:
            k = min(range(m), key=score)
            near = sorted(min((t[k][pos[k]][o + 1], o) for o in (2 * r, 2 * r + 1)) for r in left)
            pick = int(self.rng.integers(min(cand, len(near)))) if cand > 1 else 0
            o = near[pick][1]
            take(k, o)
            left.discard(o // 2)
        return routes, nhead

    def construct(self, cand: int) -> tuple[Routes, list[int]] | None:
        """The best greedy start over the fleet sizes 1..M."""
        best = None
        for m in range(1, self.M + 1):
            g = self.greedy(m, cand)
            if g is None:
                continue
            k = RouteTimer.key([self.timer.cost(u, r) for u, r in enumerate(g[0])])
            if best is None or better(k, best[0]):
                best = (k, g)
        return None if best is None else best[1]

    # -------------------------------------------------------------- descent
    def neighbours(self, routes: Routes, nhead: list[int]) -> list[tuple]:
        """Every move of the current solution (heads are left in place)."""
        M, mv = self.M, []
        fp = [(k, p) for k in range(M) for p in range(nhead[k], len(routes[k]))]
        for k in range(M):
            n, h = len(routes[k]), nhead[k]
            mv += [("flip", k, p) for p in range(h, n)]
            mv += [("2opt", k, i, j) for i in range(h, n) for j in range(i + 1, n)]
        for k1, p1 in fp:
            for k2 in range(M):
                top = len(routes[k2]) - (k1 == k2)
                mv += [("move", k1, p1, k2, p2, f) for p2 in range(nhead[k2], top + 1)
                       for f in (0, 1) if not (k1 == k2 and p2 == p1)]
        mv += [("swap", a[0], a[1], b[0], b[1], f1, f2) for i, a in enumerate(fp)
               for b in fp[i + 1:] for f1 in (0, 1) for f2 in (0, 1)]
        load = [sum(self.count[o] for o in r[:h]) for r, h in zip(routes, nhead)]
        fits = (lambda k, c: True) if self.cap is None else (lambda k, c: load[k] + c <= self.cap)
        heads = [(k, i, self.count[routes[k][i]]) for k in range(M) for i in range(nhead[k])]
        mv += [("target", k1, i, k2) for k1, i, c in heads for k2 in range(M)
               if k2 != k1 and fits(k2, c)]
        mv += [("tswap", k1, i, k2, j) for a, (k1, i, c1) in enumerate(heads)
               for k2, j, c2 in heads[a + 1:] if k2 != k1 and fits(k1, c2 - c1) and fits(k2, c1 - c2)]
        return mv

    def _into_head(self, route: list[int], h: int, o: int) -> None:
        """Insert target row ``o`` into a head of length ``h``, in priority order."""
        route.insert(sum(1 for q in route[:h] if self.rank[q] < self.rank[o]), o)

    def apply(self, routes: Routes, nhead: list[int], m: tuple) -> dict[int, tuple[list[int], int]]:
        """The routes (and head lengths) a move changes, without touching the input."""
        kind, k = m[0], m[1]
        r = routes[k][:]
        if kind == "flip":
            r[m[2]] ^= 1
        elif kind == "2opt":
            i, j = m[2], m[3]
            r[i:j + 1] = [o ^ 1 for o in reversed(r[i:j + 1])]
        elif kind == "move":
            o = r.pop(m[2]) ^ m[5]
            if m[3] == k:
                r.insert(m[4], o)
                return {k: (r, nhead[k])}
            r2 = routes[m[3]][:]
            r2.insert(m[4], o)
            return {k: (r, nhead[k]), m[3]: (r2, nhead[m[3]])}
        elif kind == "swap":
            k2, p1, p2 = m[3], m[2], m[4]
            a, b = routes[k][p1] ^ m[5], routes[k2][p2] ^ m[6]
            r2 = r if k2 == k else routes[k2][:]
            r[p1], r2[p2] = b, a
            return {k: (r, nhead[k]), k2: (r2, nhead[k2])}
        elif kind == "target":  # carry a head row to another UAV's head
            o, k2 = r.pop(m[2]), m[3]
            r2 = routes[k2][:]
            self._into_head(r2, nhead[k2], o)
            return {k: (r, nhead[k] - 1), k2: (r2, nhead[k2] + 1)}
        else:  # tswap: two UAVs exchange a target row each
            k2 = m[3]
            r2 = routes[k2][:]
            a, b = r.pop(m[2]), r2.pop(m[4])
            self._into_head(r, nhead[k] - 1, b)
            self._into_head(r2, nhead[k2] - 1, a)
            return {k: (r, nhead[k]), k2: (r2, nhead[k2])}
        return {k: (r, nhead[k])}

    def descend(self, routes: Routes, nhead: list[int], max_moves: int,
                clock: Clock) -> tuple[Routes, list[int], Key]:
        """First-improvement descent in a seeded random scan order, to a local optimum."""
        costs = [self.timer.cost(k, r) for k, r in enumerate(routes)]
        key, done = RouteTimer.key(costs), 0
        while done < max_moves and not clock.expired():
            moves = self.neighbours(routes, nhead)
            for idx in self.rng.permutation(len(moves)):
                change = self.apply(routes, nhead, moves[idx])
                new = list(costs)
                for k, (r, _) in change.items():
                    new[k] = self.timer.cost(k, r)
                self.evaluations += 1
                nk = RouteTimer.key(new)
                if better(nk, key):
                    for k, (r, h) in change.items():
                        routes[k], nhead[k] = r, h
                    costs, key, done = new, nk, done + 1
                    break
            else:
                break
        self.moves += done
        return routes, nhead, key


def solve_gd(graph: Graph, *, instance: str = "", prio: PriorityRows | None = None,
             params: GdParams = GdParams(), seed: int = 0, clock: Clock | None = None) -> Plan:
    """A min-max coverage plan by greedy construction + descent with seeded restarts.

    Parameters
    ----------
    graph : Graph
        The turning-point graph (fleet, delays, optional flight limit).
    instance : str
        Instance name recorded in the plan.
    prio : PriorityRows, optional
        Target rows in priority order: each UAV flies the ones it owns first, in that
        order and direction, with at most ``prio.max_per_uav`` targets per UAV.
    params : GdParams
        Settings; see the class.
    seed : int
        Seed of the only random generator used: the same seed gives the same plan
        (unless the wall-clock safety net cuts the run short, which the plan says).
    clock : Clock, optional
        The budget's clock (default: ``params.time_limit_s`` from now).

    Returns
    -------
    Plan
        ``status="feasible"``, ``solver="gd"``, ``bound_min=None``, stats
        ``iterations``, ``evaluations``, ``seed``; or a ``no_solution`` plan with a
        one-sentence message when the flight limit or the target cap cannot be kept.
    """
    t0 = time.perf_counter()
    clock = clock or Budget(params.time_limit_s).start()
    try:
        search = _Search(graph, prio, np.random.default_rng(seed))
    except TooManyOwners as many:
        return no_plan(instance=instance, method="gd", status="no_solution", message=many.sentence("gd"),
                       solve_seconds=time.perf_counter() - t0, solver="gd", stats={"seed": seed})
    best, restarts = None, 0
    for restart in range(clock.iterations(params.restarts)):
        if restart and clock.expired():
            break
        start = search.construct(1 if restart == 0 else params.candidates)
        if start is None:
            break
        restarts += 1
        found = search.descend(*start, params.max_iterations, clock)
        clock.report(lambda: f"gd: restart {restart + 1}, {search.moves} moves, {clock.elapsed:.0f} s")
        if best is None or better(found[2], best[2]):
            best = found
    stats = {"iterations": search.moves, "evaluations": search.evaluations,
             "restarts": restarts, "seed": seed, "wall_limit_hit": clock.hit}
    if best is None or best[2][0] > TOL:
        msg = (limit_message(graph, "gd") if best is not None else
               f"gd: {sum(prio.counts)} targets cannot be shared among {graph.uavs} UAVs with at "
               f"most {prio.max_per_uav} targets each; add UAVs or cluster the targets.")
        return no_plan(instance=instance, method="gd", status="no_solution", message=msg,
                       solve_seconds=time.perf_counter() - t0, solver="gd", stats=stats)
    return make_plan(graph, [decode(r) for r in best[0]], instance=instance, method="gd",
                     status="feasible", solve_seconds=time.perf_counter() - t0, solver="gd",
                     stats=stats, message=wall_note(clock, f"{restarts} restarts"))


def _solve(problem: Problem, params: GdParams, budget: Budget, seed: int) -> Plan:
    return solve_gd(problem.graph, instance=problem.name, prio=problem.prio, params=params, seed=seed,
                    clock=budget.start(problem.progress))


GD = Method("gd", "heuristic", "the paper's GD baseline, read as greedy construction + descent (seeded restarts)",
            _solve, GdParams, "gd", stochastic=True, dense=True)
GD_PRIORITY = Method("gd-priority", "heuristic", "gd with targets first", _solve, GdParams, "gd",
                     targets="need", stochastic=True, dense=True)
