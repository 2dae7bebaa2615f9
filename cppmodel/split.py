"""Shared evaluation for the heuristic baselines (``--method aco`` and ``--method gd``).

Oriented rows are coded as integers ``o = 2 r + rev``: row ``r`` flown start -> end
(``rev = 0``) or end -> start (``rev = 1``). With the graph's numbering (row ``r``'s
ends are nodes ``2r+1`` and ``2r+2``) the entry node of ``o`` is ``o + 1`` and its exit
node ``(o ^ 1) + 1``.

The *split* is Prins's route-first, cluster-second evaluation (C. Prins, "A simple and
effective evolutionary algorithm for the vehicle routing problem", Computers & OR 31,
2004), adapted to eq 3's min-max objective: a *giant sequence* of oriented rows is cut
into at most M consecutive pieces, the first to UAV 1, the next to UAV 2, and so on in
launch order (a UAV may get an empty piece and stay unused). Piece ``i..j-1`` flown by
UAV k costs its closed flight plus ``d_k = t_s ceil(k/O)``; a piece whose flight exceeds
``max_flight_time_min`` is infeasible. The best split is an exact dynamic programme over
cut points, O(M R^2), vectorised over many giants at once.

*Heads* are the targets-first prefixes: UAV k's target rows, flown first and in
priority order, before its piece. A UAV with a head is used even when its piece is empty.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields
from typing import Any, Sequence

import numpy as np

from cppmodel.errors import InputError
from cppmodel.graph import Graph

INF = np.inf
TOL = 1e-9
Key = tuple[float, float, float]  # (flight-limit excess, makespan, sum of times)


def encode(seq: Sequence[tuple[int, bool]]) -> list[int]:
    """``(row, reversed)`` pairs -> oriented-row codes."""
    return [2 * int(r) + int(bool(v)) for r, v in seq]


def decode(codes: Sequence[int]) -> list[tuple[int, bool]]:
    """Oriented-row codes -> ``(row, reversed)`` pairs."""
    return [(int(o) // 2, bool(int(o) % 2)) for o in codes]


def route_flight(graph: Graph, k: int, seq: Sequence[tuple[int, bool]]) -> float:
    """Closed-route flight minutes of one UAV, launch point to launch point.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    k : int
        UAV index, 0-based (``graph.times[k]``).
    seq : sequence of (int, bool)
        ``(row, reversed)`` pairs in flown order.

    Returns
    -------
    float
        Flight minutes without the launch delay; 0 for an empty sequence.
    """
    return graph.flight(k, seq)


def makespan(graph: Graph, seqs: Sequence[Sequence[tuple[int, bool]]]) -> float:
    """Eq 3's ``max_k T_k``, ``T_k`` = flight + ``d_k`` for a used UAV, 0 for an unused one.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    seqs : sequence of sequences of (int, bool)
        One sequence per UAV in launch order.

    Returns
    -------
    float
        The largest UAV time in minutes (0 when no UAV flies).
    """
    return max((route_flight(graph, k, s) + graph.delay(k + 1)
                for k, s in enumerate(seqs) if s), default=0.0)


class RouteTimer:
    """Fast pure-Python flight times of coded routes, for local search."""

    def __init__(self, graph: Graph) -> None:
        self.t = [graph.times[k].tolist() for k in range(graph.uavs)]
        self.delay = [graph.delay(k + 1) for k in range(graph.uavs)]
        self.limit = graph.max_flight_time_min

    def flight(self, k: int, codes: Sequence[int]) -> float:
        """Closed-route flight of UAV ``k`` (0-based) over ``codes``."""
        if not codes:
            return 0.0
        t, node, total = self.t[k], 0, 0.0
        for o in codes:
            e, x = o + 1, (o ^ 1) + 1
            total += t[node][e] + t[e][x]
            node = x
        return total + t[node][0]

    def cost(self, k: int, codes: Sequence[int]) -> tuple[float, float]:
        """(T_k, flight over the limit) of UAV ``k`` flying ``codes`` (0, 0 when unused)."""
        if not codes:
            return 0.0, 0.0
        f = self.flight(k, codes)
        return f + self.delay[k], (max(0.0, f - self.limit) if self.limit is not None else 0.0)

    @staticmethod
    def key(costs: Sequence[tuple[float, float]]) -> Key:
        """(total excess over the flight limit, makespan, sum of times) of a plan."""
        return (sum(e for _, e in costs), max(t for t, _ in costs), sum(t for t, _ in costs))


def better(new: Key, old: Key) -> bool:
    """Whether ``new`` improves on ``old`` lexicographically (excess, makespan, sum).

    No criterion may drift up (ties need ``<=``), so a descent that only takes
    improving moves cannot cycle.
    """
    if new[0] < old[0] - TOL:
        return True
    if new[0] > old[0]:
        return False
    if new[1] < old[1] - TOL:
        return True
    return new[1] <= old[1] and new[2] < old[2] - TOL


# ------------------------------------------------------------------ targets first
def feasible_owners(prio: Any, uavs: int, limit: int = 100_000) -> np.ndarray:
    """Every owner assignment of the target rows (F, v) that keeps ``max_per_uav``."""
    v = len(prio.rows) if prio is not None else 0
    if uavs ** v > limit:
        raise InputError(f"{v} target rows over {uavs} UAVs give more than {limit} owner "
                         "assignments; cluster the targets.")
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


# ------------------------------------------------------------------ the split
def piece_costs(graph: Graph, giants: np.ndarray, hflight: np.ndarray, hend: np.ndarray,
                hused: np.ndarray) -> np.ndarray:
    """Eq 3 time of every UAV flying its head and every piece of every giant.

    Parameters
    ----------
    graph : Graph
        The turning-point graph (times, delays, flight limit).
    giants : ndarray of int, shape (A, L)
        Oriented-row codes of A giant sequences.
    hflight, hend, hused : ndarray, shape (A, M)
        Open head flight from the launch point, the node it ends at (0 without a head),
        and whether the UAV has a head (see :func:`head_arrays`).

    Returns
    -------
    ndarray, shape (M, A, L + 1, L + 1)
        ``c[k, a, i, j]`` = ``T_k`` of UAV k (0-based) flying its head then rows
        ``i..j-1`` of giant ``a`` and back. ``c[k, a, i, i]`` is the head alone (0 without
        a head: the UAV is unused); ``i > j`` and flights over the limit are ``inf``.
    """
    A, L = giants.shape
    M, lim = graph.uavs, graph.max_flight_time_min
    e, x = giants + 1, (giants ^ 1) + 1
    upper = np.triu(np.ones((L, L), dtype=bool))
    ar = np.arange(L + 1)
    out = np.full((M, A, L + 1, L + 1), INF)
    for k in range(M):
        t, d = graph.times[k], graph.delay(k + 1)
        trans = np.zeros((A, L))
        trans[:, :-1] = t[x[:, :-1], e[:, 1:]]
        cum = np.zeros((A, L + 1))
        cum[:, 1:] = np.cumsum(t[e, x] + trans, axis=1)
        start = hflight[:, k, None] + t[hend[:, k, None], e]
        close = cum[:, 1:] - trans + t[x, 0]
        fl = (start - cum[:, :L])[:, :, None] + close[:, None, :]
        ok = upper[None] if lim is None else upper[None] & (fl <= lim + TOL)
        out[k, :, :L, 1:] = np.where(ok, fl + d, INF)
        alone = hflight[:, k] + t[hend[:, k], 0]
        empty = np.where(hused[:, k], alone + d, 0.0)
        if lim is not None:
            empty = np.where(alone <= lim + TOL, empty, INF)
        out[k][:, ar, ar] = empty[:, None]
    return out


def split_makespans(costs: np.ndarray) -> np.ndarray:
    """The optimal min-max split of every giant: ``f_k(j) = min_i max(f_{k-1}(i), c_k(i, j))``.

    Parameters
    ----------
    costs : ndarray, shape (M, A, L + 1, L + 1)
        From :func:`piece_costs`.

    Returns
    -------
    ndarray, shape (A,)
        The least makespan of each giant (``inf`` when no split keeps the flight limit).
    """
    M, A, n, _ = costs.shape
    f = np.full((A, n), INF)
    f[:, 0] = 0.0
    for k in range(M):
        f = np.maximum(f[:, :, None], costs[k]).min(axis=1)
    return f[:, n - 1]


@dataclass(frozen=True)
class Split:
    """The best split of one giant: makespan, sum of UAV times, per-UAV code lists."""

    makespan: float
    total: float
    routes: tuple[tuple[int, ...], ...]


def best_split(graph: Graph, giant: Sequence[int],
               heads: Sequence[Sequence[int]] | None = None) -> Split:
    """The min-max split of one giant, ties broken by the least sum of UAV times.

    Parameters
    ----------
    graph : Graph
        The turning-point graph.
    giant : sequence of int
        Oriented-row codes, every row not in a head exactly once.
    heads : sequence of sequences of int, optional
        Per UAV, the target-row codes it flies first.

    Returns
    -------
    Split
        Makespan, sum of times and per-UAV routes (head + piece); makespan ``inf`` and
        no routes when no split keeps the flight limit.
    """
    M = graph.uavs
    heads = heads or [[] for _ in range(M)]
    g = np.asarray(giant, dtype=int).reshape(1, -1)
    hf, he, hu = (a[None] for a in head_arrays(graph, heads))
    c = piece_costs(graph, g, hf, he, hu)[:, 0]
    z = float(split_makespans(c[:, None])[0])
    if not np.isfinite(z):
        return Split(INF, INF, ())
    n = c.shape[1]
    c = np.where(c <= z + TOL * max(1.0, z), c, INF)
    h = np.full(n, INF)
    h[0] = 0.0
    arg = np.zeros((M, n), dtype=int)
    for k in range(M):
        s = h[:, None] + c[k]
        arg[k], h = s.argmin(axis=0), s.min(axis=0)
    cuts, j = [], n - 1
    for k in range(M - 1, -1, -1):
        i = int(arg[k, j])
        cuts.append((i, j))
        j = i
    cuts.reverse()
    routes = tuple(tuple(heads[k]) + tuple(int(o) for o in giant[i:j])
                   for k, (i, j) in enumerate(cuts))
    return Split(z, float(h[n - 1]), routes)


# ------------------------------------------------------------------ params and messages
def params_from_dict(cls: type, section: str, d: dict) -> Any:
    """A frozen params dataclass from a config table; unknown keys raise InputError."""
    allowed = [f.name for f in fields(cls)]
    if not isinstance(d, dict):
        raise InputError(f"config key '{section}' must be a table of {', '.join(allowed)}.")
    for key in d:
        if key not in allowed:
            raise InputError(f"config key '{section}.{key}' is not known; allowed: {', '.join(allowed)}.")
    kw = {}
    for f in fields(cls):
        if f.name not in d:
            continue
        v, default = d[f.name], f.default
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (
                isinstance(default, int) and not isinstance(v, int)):
            kind = "an integer" if isinstance(default, int) else "a number"
            raise InputError(f"config key '{section}.{f.name}' must be {kind}, got {v!r}.")
        kw[f.name] = type(default)(v)
    try:
        return cls(**kw)
    except ValueError as exc:
        name, what = exc.args
        value = kw.get(name, getattr(cls, name))
        raise InputError(f"config key '{section}.{name}' {what}, got {value!r}.") from None


def limit_message(graph: Graph, method: str) -> str:
    """Why a heuristic found no plan within the flight-time limit, as one sentence."""
    lim = graph.max_flight_time_min
    worst = max(min(route_flight(graph, k, [(r, False)]) for k in range(graph.uavs))
                for r in range(graph.n_rows))
    if lim is not None and worst > lim + TOL:
        return (f"{method}: a row alone needs {worst:.2f} min of flight (out and back), more than "
                f"max_flight_time_min = {lim:g}; no plan can keep the endurance limit.")
    return (f"{method} found no way to share the rows among {graph.uavs} UAVs with each flying "
            f"at most max_flight_time_min = {lim:g} min; add UAVs, raise the limit or try --method exact.")
