"""The flyable-set bound for battery swaps: every row set one battery can fly, and a set-partitioning LP.

Where a battery flies only a few rows, the cheap bounds of :mod:`cppmodel.bounds` let
rows be divided among sorties, so they miss what a tight battery costs most: a sortie
holds whole rows (two of 2.2 min where 2.4 would fit), and each sortie flies its own way
out and home. Here every row set S that one battery can fly is listed with its least
closed flight ``f(S)`` (Held-Karp over its rows, both directions, launch point to launch
point), which is exactly what the brute force would charge.

*Listing* (:mod:`cppmodel.bounds.flysets`): every flyable set with its least flight, for the
fastest UAV, whose flight is below every UAV's.

*The bound.* A plan with N sorties covers each row once with N flyable sets, so its
flights add up to at least ``W(N) = min sum f(S) x_S`` over ``x >= 0`` with each row
covered once and ``sum x_S = N`` (an LP, solved by HiGHS for each N that can matter).
At makespan T, UAV k has ``T - d_k`` after its delay for flights and swaps: flying
``n_k >= 1`` sorties of at most the battery's ``B`` each, it flies at most
``cap_k(n_k) = min(n_k B, T - d_k - s (n_k - 1))`` (0 when unused). ``cap_k`` gains less
with every further sortie, so the most that N sorties shared among the fleet can fly is
the sum of the N largest gains over all UAVs (greedy). T is proven only if that reaches
W(N) for some N; the bound is the least such T (bisection), N taken from the fewest sets
that can cover the rows up to where even the least flight of any N plus N swaps no longer
fits (which grows with N). With targets, a set holding target rows is charged the flight
that flies them first (:func:`~cppmodel.bounds.flysets.targets_first`), which every
targets-first sortie over it
takes at least.

The listing is capped (``MAX_SETS`` sets, ``MAX_WORK`` Held-Karp operations, both scaled
by ``[limits] flyable_sets``): with a battery that flies many rows the sets explode and the
bound gives way (returns 0) to the cheap ones, which can then be far below (17.8 % on one
benchmark area that 278,478 sets bring to 3.9 %, in 10.6 s: the README).
"""

from __future__ import annotations

import math

import numpy as np

from cppmodel.bounds.bisection import least
from cppmodel.bounds.flysets import flyable_sets
from cppmodel.graph import Graph


class CoverLP:
    """The LP ``W(N) = min sum f(S) x_S``: every row covered once by the flyable sets, ``sum x_S = N``.

    Solved by pricing the listed sets (column generation over a list, so exact): HiGHS holds
    the single rows and the sets it was offered, and after each solve every listed set's
    reduced cost is computed from the duals in numpy; the ``BATCH`` most negative join, until
    none outside HiGHS's model is below ``-TOL_RC`` (those inside it HiGHS has priced itself). The count row has an artificial slack at a large cost both ways,
    so each restricted LP is feasible; with it the LP is a relaxation of W(N) (any cover with N
    sets is feasible at the same cost and slack 0), so its optimum is a valid bound, and where
    no N sets cover the rows it is large (the slack's cost).
    """

    BATCH = 2_000  # sets joining HiGHS's model per round
    TOL_RC = 1e-9

    def __init__(self, sets: list[tuple[int, ...]], flights: np.ndarray, R: int) -> None:
        import highspy
        from pyomo.common.tee import capture_output

        self.hs, self.R, self.n = highspy, R, len(sets)
        self.size = np.fromiter((len(s) for s in sets), dtype=np.int64, count=self.n)
        self.flat = np.fromiter((r for s in sets for r in s), dtype=np.int64, count=int(self.size.sum()))
        self.starts = np.concatenate([[0], np.cumsum(self.size)[:-1]]).astype(np.int64)
        self.f = np.asarray(flights, dtype=float)
        with capture_output(capture_fd=True):  # HiGHS prints its banner on stdout when made
            h = self.h = highspy.Highs()
            h.setOptionValue("output_flag", False)
        none = np.zeros(0, dtype=np.int32)
        h.addRows(R, np.ones(R), np.ones(R), 0, none, none, np.zeros(0))
        h.addRow(0.0, float(self.n), 0, none, np.zeros(0))  # the count of sorties
        big = 1e3 * (float(self.f.max(initial=0.0)) + 1.0)
        for sign in (1.0, -1.0):  # the count row's artificial slack (columns 0 and 1)
            h.addCol(big, 0.0, highspy.kHighsInf, 1, np.array([R], dtype=np.int32), np.array([sign]))
        self.offered = np.zeros(self.n, dtype=bool)
        self._offer(np.flatnonzero(self.size == 1))
        self.rc = np.zeros(self.n)

    def _offer(self, idx: np.ndarray) -> None:
        """Join the sets ``idx`` (not yet offered) to HiGHS's model."""
        idx = idx[~self.offered[idx]]
        if not len(idx):
            return
        self.offered[idx] = True
        take = np.concatenate([np.arange(self.starts[i], self.starts[i] + self.size[i]) for i in idx])
        ind = np.insert(self.flat[take], np.cumsum(self.size[idx]), self.R)  # each set's rows, then the count row
        starts = np.concatenate([[0], np.cumsum(self.size[idx] + 1)[:-1]]).astype(np.int32)
        self.h.addCols(len(idx), self.f[idx], np.zeros(len(idx)), np.full(len(idx), self.hs.kHighsInf),
                       len(ind), starts, ind.astype(np.int32), np.ones(len(ind)))

    def least_flight(self, N: int | None = None) -> float:
        """W(N), or the least over every N (None); at least the slack's cost (1,000 longest flights)
        where no N sets cover the rows; 0 when HiGHS cannot tell (no claim). The optimum is lowered
        by 1e-7 of itself, HiGHS's feasibility tolerance."""
        lo, hi = (0.0, float(self.n)) if N is None else (float(N), float(N))
        self.h.changeRowBounds(self.R, lo, hi)
        while True:
            self.h.run()
            if self.h.getModelStatus() != self.hs.HighsModelStatus.kOptimal:
                return 0.0
            duals = np.asarray(self.h.getSolution().row_dual, dtype=float)
            self.rc = self.f - np.add.reduceat(duals[:self.R][self.flat], self.starts) - duals[self.R]
            below = np.flatnonzero((self.rc < -self.TOL_RC) & ~self.offered)  # offered: HiGHS has priced it
            if not len(below):
                break
            self._offer(below[np.argsort(self.rc[below], kind="stable")[:self.BATCH]])
        return float(self.h.getInfo().objective_function_value) * (1 - 1e-7)

    def reduced_costs(self) -> np.ndarray:
        """Each listed set's reduced cost at the last optimum solved (how far it is from paying its way)."""
        return self.rc


def flyable_bound(graph: Graph, prio=None, max_sets: int | None = None, deadline: float | None = None) -> float:
    """The flyable-set bound (module docstring); 0 without battery swaps, above the listing's caps
    (``max_sets``: :func:`~cppmodel.bounds.flysets.flyable_sets`) or where ``deadline`` stops the
    listing (the LPs that follow are not stopped: 0.6 s over 278,478 sets).

    With targets (``prio``) a set holding target rows is charged its targets-first flight
    (:func:`~cppmodel.bounds.flysets.targets_first`), and dropped where that is over the battery.
    """
    if not graph.multi_sortie or graph.n_rows == 0:
        return 0.0
    listed = flyable_sets(graph, prio, max_sets, deadline)
    if listed is None:
        return 0.0
    sets, flights = listed
    flights = np.minimum(flights, graph.max_flight_time_min)  # within the tolerance above the limit: lower is safe
    R, swap = graph.n_rows, float(graph.battery_swap_min)
    if len({r for s in sets for r in s}) < R:
        return 0.0  # a row no battery flies: unflyable_row says so
    d = np.array([graph.delay(k + 1) for k in range(graph.uavs)])
    start = float(d.max()) + 1.0

    def by_swaps(need: float) -> float:  # least T with sum_k max(0, T - d_k + s) >= need (N sorties: need = W + s N)
        return least(lambda T: float(np.maximum(0.0, T - d + swap).sum()) >= need * (1 - 1e-12), 0.0, start + need)

    lim = float(graph.max_flight_time_min)

    def by_counts(N: int, need: float) -> float:  # least T at which N sorties shared among the UAVs fly need
        n = np.arange(1, N + 1, dtype=float)[None, :]

        def covers(T: float) -> bool:
            cap = np.minimum(n * lim, (T - d)[:, None] - swap * (n - 1))  # (M, N): UAV k flying n_k = 1..N
            gain = np.diff(cap, axis=1, prepend=0.0).ravel()  # nonincreasing along each UAV
            return float(np.sort(gain)[::-1][:N].sum()) >= need * (1 - 1e-12)
        return least(covers, 0.0, start + need)

    lp = CoverLP(sets, flights, R)
    floor_w = lp.least_flight()
    best = math.inf
    for N in range(math.ceil(R / max(len(s) for s in sets)), R + 1):
        if by_swaps(floor_w + swap * N) >= best:
            break  # (b) with the least flight of any N grows with N: no larger N does better
        w = lp.least_flight(N)
        if math.isfinite(w):
            best = min(best, by_counts(N, w))
    return best if math.isfinite(best) else 0.0
