"""Multi-sortie endurance: one UAV's rows cut into sorties that each keep the flight limit.

With ``[fleet] battery_swap_min`` a UAV may land between rows, take ``battery_swap_min`` on
the ground and fly on; its time is its launch delay + every sortie's flight + the swaps.
Given the order and directions of a UAV's rows, :func:`cut_sorties` chooses where to land
so that each sortie (launch -> rows -> launch) keeps ``max_flight_time_min`` and the sum
of flights and swaps is least: a shortest path over cut points,
``f(j) = min_i f(i) + swap + flight(i..j-1)`` with ``flight(i, j) = a(i) + b(j)`` separable
(:mod:`cppmodel.routing.linear`), O(L^2) vectorised per UAV.

Why the relaxed plan's makespan stays a lower bound: a sortie's return to the launch point
and the next take-off replace one transit leg by two, and in a uniform wind the straight
leg is the fastest way between two points (the triangle inequality holds for flight
times), so a UAV's time with sorties is at least its time flying the same rows in one go.
"""

from __future__ import annotations

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.codes import encode
from cppmodel.routing.linear import piece_terms

Seq = list[tuple[int, bool]]


def cut_sorties(graph: Graph, k: int, seq: Seq) -> list[Seq] | None:
    """UAV k's (0-based) rows ``seq`` as sorties of least flight + swaps; None if a row alone is too long."""
    lim, swap = graph.max_flight_time_min, graph.battery_swap_min or 0.0
    if not seq or lim is None:
        return [list(seq)] if seq else []
    a, b = (t[0] for t in piece_terms(_alone(graph, k), np.asarray(encode(seq))))  # flights only
    L = len(seq)
    f = np.full(L + 1, np.inf)
    f[0] = 0.0
    arg = np.zeros(L + 1, dtype=int)
    for j in range(1, L + 1):
        flight = a[:j] + b[j]
        cand = np.where(flight <= lim + 1e-9, f[:j] + flight + swap, np.inf)
        i = int(np.argmin(cand))
        f[j], arg[j] = cand[i], i
    if not np.isfinite(f[L]):
        return None
    cuts, j = [], L
    while j > 0:
        cuts.append((int(arg[j]), j))
        j = int(arg[j])
    return [list(seq[i:j]) for i, j in reversed(cuts)]


def split_in_sorties(graph: Graph, seq: Seq, heads: list[Seq] | None = None) -> tuple[float, list[Seq]] | None:
    """The rows ``seq`` (all UAVs' routes end to end, in launch order) cut again into one block per
    UAV, each UAV's time counted with its sorties and swaps: (makespan, each UAV's rows); None if none fits.

    A method plans as if one battery flew everything, so its cut between UAVs ignores the
    swaps; here UAV k flying ``heads[k]`` (its target rows, first; none by default) and
    then the block ``seq[i:j]`` costs ``d_k + g_k(j)``, ``g_k`` the sortie DP of
    :func:`cut_sorties` over those rows (flights from :func:`piece_terms`, separable in
    their ends). For a makespan Z each UAV in turn takes rows while its time stays within
    Z (adding a row never shortens the best sorties: the triangle inequality); bisection
    on Z. About L^2 / M numbers per step, vectorised per row.
    """
    from dataclasses import replace

    lim, swap = graph.max_flight_time_min, graph.battery_swap_min or 0.0
    L, M = len(seq), graph.uavs
    heads = heads or [[] for _ in range(M)]
    if not L or lim is None:
        return None
    free = replace(graph, max_flight_time_min=None)
    a, b = piece_terms(free, np.asarray(encode(seq)))
    a0 = a - np.array([graph.delay(k + 1) for k in range(M)])[:, None]  # flight from cut i to j: a0[i] + b[j]
    memo: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    def terms(k: int, i: int) -> tuple[np.ndarray, np.ndarray]:
        """UAV k's a0 and b over its heads and then seq[i:] (cut points from 0)."""
        if not heads[k]:
            return a0[k, i:], b[k, i:]
        if (k, i) not in memo:
            ak, bk = piece_terms(_alone(free, k), np.asarray(encode(list(heads[k]) + list(seq[i:]))))
            memo[k, i] = ak[0], bk[0]
        return memo[k, i]

    def cut(Z: float) -> list[int] | None:
        """How many rows of seq each UAV takes at makespan Z, or None."""
        i, taken = 0, []
        for k in range(M):
            h, (A, B) = len(heads[k]), terms(k, i)
            g, j = np.full(len(B), np.inf), 1
            g[0] = -swap  # the first sortie needs no swap before it
            while j < len(B):
                fits = A[:j] + B[j] <= lim + 1e-9
                if not fits.any():
                    break
                best = float((g[:j][fits] + swap + A[:j][fits]).min()) + B[j]
                if graph.delay(k + 1) + best > Z:
                    break
                g[j], j = best, j + 1
            if j - 1 < h:
                return None  # its target rows alone take longer than Z
            taken.append(max(0, j - 1 - h))
            i += taken[-1]
        return taken if i >= L else None

    hi = float(max(graph.delay(k + 1) for k in range(M)) + (np.abs(a0).max() + b[:, 1:].max() + swap) * (L + 1)
               + sum(graph.flight(k, hd) + swap * len(hd) for k, hd in enumerate(heads))) + 1.0
    if cut(hi) is None:
        return None
    lo = 0.0
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if cut(mid) is not None else (mid, hi)
    taken, i, out = cut(hi), 0, []
    for k, n in enumerate(taken):
        out.append(list(heads[k]) + list(seq[i:i + n]))
        i += n
    return hi, out


def flight_budget(graph: Graph, room):
    """The most flight (minutes, in one go) a UAV can fly when ``room`` minutes follow its launch delay.

    Without a flight limit, ``room``; with one and no battery swaps, ``min(room, limit)``.
    With swaps ``s``: flying rows in n sorties takes at least their flight F in one go (the
    straight leg between two rows is never slower than landing between them), each sortie
    at most ``limit``, and n - 1 swaps, so ``F <= min(n limit, room - s (n - 1))``; the best
    n is the floor of ``(room + s) / (limit + s)`` or one more. Nondecreasing in ``room``,
    as the bisections of :mod:`cppmodel.bounds` need. Elementwise on arrays.
    """
    room = np.asarray(room, dtype=float)
    lim, swap = graph.max_flight_time_min, graph.battery_swap_min
    if lim is None:
        return room
    if swap is None:
        return np.minimum(room, lim)
    n = np.maximum(1.0, np.floor((room + swap) / (lim + swap)))
    return np.maximum(np.minimum(n * lim, room - swap * (n - 1)), np.minimum((n + 1) * lim, room - swap * n))


def sortie_flights(graph: Graph, room) -> np.ndarray:
    """The sorties' flights (minutes) that dominate every way a UAV can fly when ``room``
    minutes follow its launch delay: ``(M, n)`` for ``M`` rooms, zeros where no sortie fits.

    Full batteries, one after another: sortie i (0-based) flies
    ``clip(room - i (limit + swap), 0, limit)``. Why every schedule is below it: n sorties of
    flights ``f_1 >= ... >= f_n`` keep ``f_i <= limit`` and ``sum f <= room - (n - 1) swap``;
    moving flight from a shorter sortie to a longer one (up to the limit) turns them into
    full sorties and one partial, and the i-th of those is at most
    ``min(limit, room - (n - 1) swap - (i - 1) limit) <= clip(room - (i - 1)(limit + swap), 0, limit)``
    since ``n >= i``. Each sortie is a closed flight from the launch point, so every
    per-route bound (:mod:`cppmodel.bounds.reach`) applies to each sortie. Without swaps,
    one sortie of ``min(room, limit)``; without a limit, ``room``. Their sum over the
    sorties is :func:`flight_budget`.
    """
    room = np.atleast_1d(np.asarray(room, dtype=float))
    lim, swap = graph.max_flight_time_min, graph.battery_swap_min
    if lim is None:
        return np.maximum(room, 0.0)[:, None]
    if swap is None:
        return np.clip(room, 0.0, lim)[:, None]
    n = int(max(1.0, np.floor((float(room.max()) + swap) / (lim + swap)) + 1))
    return np.clip(room[:, None] - np.arange(n)[None, :] * (lim + swap), 0.0, lim)


class NoTaker(Exception):
    """A row its UAV cannot fly in one sortie, and no UAV that can has room for it (``row``: 0-based)."""

    def __init__(self, row: int) -> None:
        super().__init__(row)
        self.row = row


def hand_over(graph: Graph, seqs: list[Seq], prio=None) -> tuple[list[Seq], list[int]]:
    """Each UAV's rows with the rows it alone cannot fly in one sortie flipped or handed to one that can.

    A plan made without the flight limit may give a slow UAV a row that only a faster one
    flies out and back within the limit (mixed airspeeds); no cut into sorties then keeps
    it. Such a row is appended to a UAV that can fly it and is done first (delay +
    one-battery flight); a target row keeps its entry end and goes into its new owner's
    targets in priority order, within ``max_per_uav``. (Flying it the other way never
    helps: in a uniform wind a closed flight takes as long either way round, its time being
    an even function of each leg plus a term linear in the legs, which add up to zero.)
    Returns the sequences and the rows handed over; raises :class:`NoTaker` when some row has
    no taker (a target row whose able UAVs' target loads are full).
    """
    lim = graph.max_flight_time_min
    rank = {r: i for i, r in enumerate(prio.rows)} if prio is not None else {}
    out, moved = [list(q) for q in seqs], []

    def fits(k: int, r: int, v: bool) -> bool:
        return graph.flight(k, [(r, v)]) <= lim + 1e-9

    def load(k: int) -> int:
        return sum(prio.counts[rank[r]] for r, _ in out[k] if r in rank)

    for k in range(len(out)):
        for at, (r, v) in reversed(list(enumerate(out[k]))):
            if fits(k, r, v):
                continue
            ways = [(j, w) for j in range(graph.uavs) for w in ((v,) if r in rank else (v, not v)) if fits(j, r, w)]
            if r in rank and prio.max_per_uav is not None:
                ways = [(j, w) for j, w in ways if load(j) + prio.counts[rank[r]] <= prio.max_per_uav]
            if not ways:
                raise NoTaker(r)
            j, w = min(ways, key=lambda jw: (graph.delay(jw[0] + 1) + graph.flight(jw[0], out[jw[0]]), jw[0]))
            del out[k][at]
            if r in rank:  # among j's target rows, by priority
                head = next((i for i, (q, _) in enumerate(out[j]) if q not in rank or rank[q] > rank[r]), len(out[j]))
                out[j].insert(head, (r, w))
            else:
                out[j].append((r, w))
            moved.append(r)
    return out, moved


def sortie_fleet(graph: Graph, horizon: float, ready=None) -> tuple[Graph, list[tuple[int, int]]]:
    """Every UAV's sorties as UAVs of their own, for a search that plans one battery per UAV.

    Sortie i (0-based) of UAV k becomes a UAV of k's airspeed launched at
    ``r_k + i (limit + swap)``, the latest it can take off when every earlier sortie flies
    at most the limit; ``r_k`` is ``ready[k]``, by default its launch delay ``d_k`` (later
    when UAV k flies something else first); sorties that would take off at or after
    ``horizon`` are left out.
    The fleet keeps the flight limit and has no swaps, so a plan for it keeps the limit per
    sortie, and UAV k flying its sorties' rows in turn (:func:`join_sorties`) lands no later
    than the fleet's plan says: an empty or shorter sortie only brings the next one forward,
    and :func:`cut_sorties` then cuts those rows at least as well. Returns the fleet (UAVs in
    launch order) and, per fleet UAV, its (UAV, sortie).
    """
    from dataclasses import replace

    lim, swap = graph.max_flight_time_min, graph.battery_swap_min or 0.0
    ready = [graph.delay(k + 1) for k in range(graph.uavs)] if ready is None else list(ready)
    fleet = sorted((ready[k] + i * (lim + swap), k, i) for k in range(graph.uavs)
                   for i in range(max(1, int(np.ceil((horizon - ready[k]) / (lim + swap))))))
    return (replace(graph, airspeed=graph.airspeed[[k for _, k, _ in fleet]], battery_swap_min=None,
                    delays=tuple(d for d, _, _ in fleet)),
            [(k, i) for _, k, i in fleet])


def join_sorties(owners: list[tuple[int, int]], sequences: list[Seq], uavs: int) -> list[Seq]:
    """Each UAV's rows: its sorties' sequences of a :func:`sortie_fleet` plan, in sortie order."""
    return [[x for seq in mine for x in seq] for mine in fleet_sorties(owners, sequences, uavs)]


def fleet_sorties(owners: list[tuple[int, int]], sequences: list[Seq], uavs: int) -> list[list[Seq]]:
    """Each UAV's sorties' sequences of a :func:`sortie_fleet` plan, in sortie order."""
    out: list[list[Seq]] = [[] for _ in range(uavs)]
    for j in sorted(range(len(sequences)), key=lambda j: owners[j]):
        out[owners[j][0]].append(list(sequences[j]))
    return out


def _alone(graph: Graph, k: int) -> Graph:
    """A one-UAV graph of UAV k (its airspeed, no delay) for the separable piece terms."""
    from dataclasses import replace

    return replace(graph, airspeed=graph.airspeed[k:k + 1], setup_time_min=0.0, operators=1)


def worst_row(graph: Graph) -> tuple[int, float]:
    """The row whose best out-and-back flight (any UAV, either way) is longest, and that flight."""
    best = []
    for r in range(graph.n_rows):
        best.append(min(graph.flight(k, [(r, v)]) for k in range(graph.uavs) for v in (False, True)))
    r = int(np.argmax(best))
    return r, float(best[r])
