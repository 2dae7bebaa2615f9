"""The split: a giant sequence of oriented rows cut optimally into launch-ordered pieces.

Prins's route-first, cluster-second evaluation (C. Prins, "A simple and effective
evolutionary algorithm for the vehicle routing problem", Computers & OR 31, 2004),
adapted to eq 3's min-max objective: a *giant sequence* of oriented rows
(:mod:`cppmodel.routing.codes`) is cut into at most M consecutive pieces, the first to
UAV 1, the next to UAV 2, and so on in launch order (a UAV may get an empty piece and
stay unused). Piece ``i..j-1`` flown by UAV k costs its closed flight plus
``d_k = t_s ceil(k/O)``; a piece whose flight exceeds ``max_flight_time_min`` is
infeasible. The best split is an exact dynamic programme over cut points, O(M R^2),
vectorised over many giants at once. Targets-first heads (:mod:`cppmodel.routing.heads`)
are flown before each UAV's piece.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cppmodel.graph import Graph
from cppmodel.routing.codes import TOL
from cppmodel.routing.heads import head_arrays

INF = np.inf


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


def row_out_and_back(graph: Graph) -> tuple[np.ndarray, np.ndarray]:
    """Per UAV and row (M, R): the closed flight launch -> start -> end -> launch, and the reverse.

    Computed once per airspeed class (UAVs of one airspeed have equal times).
    """
    R = graph.n_rows
    s, e, z = 2 * np.arange(R) + 1, 2 * np.arange(R) + 2, np.zeros(R, dtype=int)
    fwd, rev = np.empty((graph.uavs, R)), np.empty((graph.uavs, R))
    for k in range(graph.uavs):
        c = graph.speed_class(k)
        if c < k:
            fwd[k], rev[k] = fwd[c], rev[c]
            continue
        t = lambda i, j: graph.arc_time(k, i, j)  # noqa: E731
        fwd[k], rev[k] = t(z, s) + t(s, e) + t(e, z), t(z, e) + t(e, s) + t(s, z)
    return fwd, rev


def unflyable_row(graph: Graph) -> str | None:
    """The sentence naming the row that no UAV can fly alone within ``max_flight_time_min``, or None.

    Out from the launch point, along the row (either way), back: the least closed flight
    through a row. Above the limit, no plan exists, sorties or not (one sortie is what one
    battery flies).
    """
    lim = graph.max_flight_time_min
    if lim is None or graph.n_rows == 0:
        return None
    fwd, rev = row_out_and_back(graph)
    alone = np.minimum(fwd, rev).min(axis=0)
    over = np.flatnonzero(alone > lim * (1 + 1e-12) + 1e-9)
    if not len(over):
        return None
    r = int(over[np.argmax(alone[over])])
    more = f" ({len(over)} rows are too far: {', '.join(map(str, over[:8].tolist()))}{', ...' if len(over) > 8 else ''})"
    swaps = "; no sortie can fly it" if graph.battery_swap_min is not None else ""
    return (f"row {r} alone needs {alone[r]:.2f} min of flight (out and back), more than max_flight_time_min = "
            f"{lim:g}{more if len(over) > 1 else ''}{swaps}; no plan can keep the endurance limit.")


def limit_message(graph: Graph, method: str) -> str:
    """Why a heuristic found no plan within the flight-time limit, as one sentence."""
    why = unflyable_row(graph)
    if why:
        return f"{method}: {why}"
    return (f"{method} found no way to share the rows among {graph.uavs} UAVs with each flying "
            f"at most max_flight_time_min = {graph.max_flight_time_min:g} min; add UAVs, raise the limit or try "
            "the exact method.")


def wall_note(clock, done: str) -> str:
    """The plan's message when the wall-clock safety net stopped a seeded search, else ''."""
    if not clock.hit:
        return ""
    return (f"stopped by the wall-clock limit of {clock.budget.wall_s:g} s after {done}: the seed alone "
            "no longer fixes this plan (raise the limit or lower the iterations for a reproducible run)")
