"""The improvement engine of ``fast``: descent, re-splits, balancing, ruin and recreate, swaps.

:class:`Search` holds one :class:`~cppmodel.search.routes.Routes` and improves it in
counted steps, so that a seed fixes the result:

* a full descent (:mod:`cppmodel.search.descent`) and a re-split
  (:mod:`cppmodel.search.resplit`), then balancing of the critical route against
  every gap (:mod:`cppmodel.search.balance`, small areas only);
* steps until ``steps`` are made or ``evaluations`` units of work are spent (move
  evaluations, and a quarter per row whose prefix sums are rebuilt: a measure that
  is the same on any machine): mostly a ruin-and-recreate
  step (:mod:`cppmodel.search.lns`); one in ``swap_every`` instead, alternately, gives
  two UAVs of different delay or speed each other's routes and repairs both, or
  exchanges two such UAVs in the order along the area and re-splits (the cut then moves
  work along the chain between them); with targets one in four hands a target row to
  another UAV's head; all kept by the same record-to-record rule, the best remembered;
* every ``resplit_every`` steps the best plan is taken up again and re-split.
* at the end (and, above ``balance_rows`` rows, at the start too) neighbouring routes
  are re-split in pairs with folded serpentines (:mod:`cppmodel.search.window`);
  this never makes the best plan worse;
* last, a *rival* start (the exact folded cut over all UAV orders of
  :mod:`cppmodel.search.foldcut`), when its makespan is within ``slack`` of the best, is
  descended and re-split (pairs too) and kept if it does better: a deep local optimum
  that the ruins rarely reach from the block start, and that they rarely leave, so it
  competes at the end instead of replacing the start.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.arcs import Arcs, row_neighbours
from cppmodel.routing.codes import TOL, better
from cppmodel.search import owners as own
from cppmodel.search.balance import balance
from cppmodel.search.descent import Descent
from cppmodel.search.lns import Lns
from cppmodel.search.resplit import resplit
from cppmodel.search.routes import Routes
from cppmodel.search.window import neighbour_pairs, pair_split


class Search:
    """Improves one start; ``params`` has the fields of :class:`cppmodel.methods.fast.FastParams`."""

    def __init__(self, graph: Graph, prio, routes, nhead, order, params, seed: int, clock, ranks=None,
                 rival=None) -> None:
        self.rival = rival  # another start without heads, (routes, UAV order, makespan): see run()
        self.rivals = 0
        self.graph, self.prio, self.p, self.clock = graph, prio, params, clock
        self.ranks = [list(range(graph.n_rows))] if ranks is None else [list(r) for r in ranks]
        self.rng = np.random.default_rng(seed)
        self.s = Routes(Arcs(graph), routes, nhead)
        self.order = list(order)
        self.d = Descent(self.s, row_neighbours(graph, params.neighbours), params.segment)
        self.lns = Lns(self.s, self.d, self.rng, size=min(params.ruin, graph.n_rows), scatter=params.scatter)
        self.best = (self.s.key, self.s.routes(), list(self.s.nhead))
        self.resplits = self.owner_moves = self.swaps = self.pair_moves = 0
        self.extra = 0  # evaluations made outside the descent (balancing)

    def work(self) -> int:
        """Work done so far, in move evaluations (a row's prefix sums rebuilt counts a quarter)."""
        return self.d.evaluations + self.extra + self.s.rebuilt // 4

    def remember(self) -> None:
        if better(self.s.key, self.best[0]):
            self.best = (self.s.key, self.s.routes(), list(self.s.nhead))

    def resplit(self, pairs: bool = False) -> None:
        """Cut the joined routes again and balance the critical route; descend after each change.

        With ``pairs``, neighbouring routes are then re-split in pairs (:meth:`pairs`).
        """
        cut, order = resplit(self.graph, self.s, self.order, self.p.swaps)
        if np.isfinite(cut.makespan) and cut.makespan < self.s.makespan - TOL and self.s.excess <= TOL:
            self.s.load(cut.routes, self.s.nhead)
            self.order = order
            self.resplits += 1
            self.d.run(10 ** 9, self.clock)
        moved, tried = balance(self.s, max_rows=self.p.balance_rows)
        self.extra += tried
        if moved:
            self.d.run(10 ** 9, self.clock)
        if pairs:
            self.pairs()
        self.remember()

    def pairs(self, rounds: int = 3) -> None:
        """Re-split neighbouring pairs of routes (:mod:`cppmodel.search.window`) in up to ``rounds``
        passes over the row orders in ``self.ranks``; a pair that failed is tried again only once
        one of its routes has changed. They stop at the wall limit (on 1,000 rows a pass takes
        a few tenths of a second)."""
        if not self.p.window:
            return
        failed = set()
        for _ in range(rounds):
            found = False
            for n, rank in enumerate(self.ranks):
                for a, b in neighbour_pairs(self.s, rank):
                    if self.clock.expired():
                        return
                    tag = (n, tuple(self.s.r[a]), tuple(self.s.r[b]))
                    if tag in failed:
                        continue
                    new, blocks = pair_split(self.s, a, b, rank, self.p.window, self.p.fold)
                    self.extra += blocks * (4 * self.p.fold + 2)  # arcs of one block, about
                    if new is None:
                        failed.add(tag)
                        continue
                    self.s.replace(new)
                    self.pair_moves += 1
                    found = True
                    self.d.run(10 ** 9, self.clock, rows=[o >> 1 for k in new for o in self.s.r[k]])
            if not found:
                break

    def _keep(self, old, slack: float) -> bool:
        """Record-to-record travel: keep a change that improves, or stays within slack of the best."""
        new = self.s.key
        near = slack > 0 and new[0] <= old[0] + 1e-9 and new[1] <= (1 + slack) * self.best[0][1]
        if better(new, old) or near:
            self.s.commit()
            return True
        self.s.rollback()
        return False

    def owner_step(self, slack: float) -> None:
        """Hand one target row to another UAV's head, then repair around it."""
        s, prio = self.s, self.prio
        i, b = int(self.rng.integers(len(prio.rows))), int(self.rng.integers(self.graph.uavs))
        old = s.key
        s.checkpoint()
        if not own.move_target(s, prio, i, b):
            s.commit()
            return
        r = prio.rows[i]
        self.d.run(10_000, self.clock, rows=[r] + self.d.nb[r])
        self.owner_moves += self._keep(old, slack)

    def swap_step(self, slack: float) -> None:
        """Exchange two UAVs of different delay or speed in the order along the area, re-split, descend.

        The pieces of the joined routes then go to other UAVs, and the cut moves work
        along the whole chain between them; kept by the record-to-record rule.
        """
        s, A = self.s, self.s.A
        if self.graph.uavs < 2:
            return
        x, y = (int(v) for v in self.rng.choice(self.graph.uavs, 2, replace=False))
        a, b = self.order[x], self.order[y]
        if (A.delay[a], A.cls[a]) == (A.delay[b], A.cls[b]) or s.nhead[a] or s.nhead[b] or s.excess > TOL:
            return
        perm = self.order[:]
        perm[x], perm[y] = b, a
        cut, order = resplit(self.graph, s, self.order, 0, perm)
        if not np.isfinite(cut.makespan):
            return
        old, before = s.key, self.order
        s.checkpoint()
        s.replace({k: list(r) for k, r in enumerate(cut.routes)})
        self.order = order
        near = set(s.touched)  # rows next to the new cut points, and their neighbours
        self.d.run(10 ** 9, self.clock, rows=sorted(near.union(*(self.d.nb[r] for r in near))))
        if self._keep(old, slack):
            self.swaps += 1
        else:
            self.order = before

    def route_step(self, slack: float) -> None:
        """Give two UAVs of different delay or speed each other's routes (heads too), then repair both."""
        s, A = self.s, self.s.A
        if self.graph.uavs < 2:
            return
        a, b = (int(x) for x in self.rng.choice(self.graph.uavs, 2, replace=False))
        if (A.delay[a], A.cls[a]) == (A.delay[b], A.cls[b]) or not (s.r[a] or s.r[b]):
            return
        old = s.key
        s.checkpoint()
        ra, rb, ha, hb = s.r[a], s.r[b], s.nhead[a], s.nhead[b]
        s.replace({a: rb, b: ra}, heads={a: hb, b: ha})
        self.d.run(10_000, self.clock, rows=[o >> 1 for o in ra + rb])
        self.swaps += self._keep(old, slack)

    def challenge(self) -> None:
        """Polish the rival start (descent, re-split, pair re-splits); the better plan stays the best."""
        routes, order, _ = self.rival
        before, kept = self.best[0], self.order
        self.s.load(routes, [0] * self.graph.uavs)
        self.order = list(order)
        self.d.run(10 ** 9, self.clock)
        self.remember()
        self.resplit(pairs=True)
        self.rivals += self.best[0] is not before
        if self.best[0] is before:
            self.order = kept

    def run(self, steps: int, evaluations: int) -> int:
        """The first descent and re-split, then up to ``steps`` steps within ``evaluations``, then the
        rival's polish (:meth:`challenge`); the steps made."""
        self.d.run(10 ** 9, self.clock)
        self.remember()
        self.resplit(pairs=self.graph.n_rows > self.p.balance_rows)  # few steps follow
        start, done = self.work(), 0
        while done < steps and self.work() - start < evaluations and not self.clock.expired():
            done += 1
            slack = self.p.slack * max(0.0, 1 - (self.work() - start) / evaluations)
            if self.prio is not None and self.rng.random() < 0.25:
                self.owner_step(slack)
            elif done % self.p.swap_every == 0:  # alternately: two routes change UAVs, two UAVs change places
                (self.route_step if (done // self.p.swap_every) % 2 else self.swap_step)(slack)
            else:
                self.lns.step(self.clock, slack, self.best[0][1])
            self.remember()
            if done % self.p.resplit_every == 0:
                self.s.load(self.best[1], self.best[2])
                self.resplit()
        self.s.load(self.best[1], self.best[2])
        self.resplit(pairs=True)
        if self.rival is not None and self.rival[2] < (1 + self.p.slack) * self.best[0][1]:
            self.challenge()
        self.s.load(self.best[1], self.best[2])
        return done
