"""Min-max partition of a row set over UAVs: ``g_k(S) = min_{T ⊆ S} max(g_{k-1}(S \\ T), c_k(T))``.

Stage 2 of the exact DP (:mod:`cppmodel.methods.exact`). Over all row sets S and their
subsets T there are 3^R pairs (S, T); holding them as index arrays, as the first version
did, took 48 bytes x 3^R (2 GB at 16 rows). Here the masks are split into ``h`` high
bits and ``l = R - h`` low bits, S = (S_h, S_l) and T = (T_h, T_l) with T_h ⊆ S_h and
T_l ⊆ S_l. The 3^l low pairs are built once, sorted by S_l; for each of the 3^h high
pairs the two operands are contiguous blocks of 2^l values, gathered by the low
indices, and ``np.minimum.reduceat`` folds them per S_l. Memory is O(M 2^R + 3^l);
the arithmetic is the same max and min of the same numbers, so the values are identical
to the unchunked ones (:func:`convolve_dense` keeps the old way, for tests).

Pruning by an incumbent ``z`` (the value of any feasible partition, in the same
arithmetic): every entry above ``z`` is set to infinity, and a high pair is skipped when
the smallest value of either block already exceeds ``z``. This is exact for the optimum
and for every entry on its chain: if ``g_k(S) <= z`` its optimal pair has both operands
``<= z``, so it is never pruned, and pruned pairs only ever *raise* a minimum (to
entries that are themselves above ``z``). Entries above ``z`` become infinity, which no
optimal chain uses.

Only the full set is needed from the last UAV, so the last layer is a single O(2^R)
minimum; with M UAVs the DP does M - 2 full layers.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

INF = np.inf
DEFAULT_LOW_BITS = 10   # 3^10 = 59,049 low pairs: ~2 MB of indices and temporaries


def submask_pairs(n_bits: int) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (S, T) with T a subset of S over ``n_bits`` bits, as two arrays (3^n)."""
    S = np.zeros(1, dtype=np.int64)
    T = np.zeros(1, dtype=np.int64)
    for b in range(n_bits):
        bit = 1 << b
        S = np.concatenate([S, S | bit, S | bit])
        T = np.concatenate([T, T, T | bit])
    return S, T


@lru_cache(maxsize=8)
def _low_pairs(l: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The low pairs sorted by S_l: (S_l ^ T_l, T_l, start of each S_l's group)."""
    S, T = submask_pairs(l)
    order = np.argsort(S, kind="stable")
    S, T = S[order], T[order]
    starts = np.searchsorted(S, np.arange(1 << l))   # every S_l has at least T_l = 0
    idx = np.intp if (1 << l) > np.iinfo(np.int32).max else np.int32
    return (S ^ T).astype(idx), T.astype(idx), starts


def submasks(mask: int) -> np.ndarray:
    """Every subset of ``mask`` (2^popcount values), as an int64 array."""
    out = np.zeros(1, dtype=np.int64)
    b = 0
    m = mask
    while m:
        if m & 1:
            out = np.concatenate([out, out | (1 << b)])
        m >>= 1
        b += 1
    return out


def convolve(a: np.ndarray, b: np.ndarray, z: float = INF, low_bits: int = DEFAULT_LOW_BITS,
             op=np.maximum) -> np.ndarray:
    """``g(S) = min_{T ⊆ S} max(a(S \\ T), b(T))`` for every S, entries above ``z`` infinite.

    ``a`` and ``b`` have 2^R entries (R = log2 of their length); ``low_bits`` caps the
    chunk (tests force tiny ones). Entries of ``a`` or ``b`` above ``z`` may be infinity.
    ``op=np.add`` gives ``min_T a(S \\ T) + b(T)`` instead (entries nonnegative), the
    sorties of one UAV.
    """
    n = len(a)
    R = n.bit_length() - 1
    l = max(0, min(low_bits, R))
    H, L = 1 << (R - l), 1 << l
    Al, Tl, starts = _low_pairs(l)
    A, B = a.reshape(H, L), b.reshape(H, L)
    amin, bmin = A.min(axis=1), B.min(axis=1)
    g = np.full((H, L), INF)
    for Sh in range(H):
        acc = g[Sh]
        for Th in submasks(Sh).tolist():
            Ah = Sh ^ Th
            if amin[Ah] > z or bmin[Th] > z:
                continue
            vals = op(A[Ah].take(Al), B[Th].take(Tl))
            np.minimum(acc, np.minimum.reduceat(vals, starts), out=acc)
    g = g.reshape(n)
    g[g > z] = INF
    return g


def convolve_dense(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The same as :func:`convolve` over all 3^R pairs at once (48 bytes a pair; tests only)."""
    R = len(a).bit_length() - 1
    S, T = submask_pairs(R)
    g = np.full(len(a), INF)
    np.minimum.at(g, S, np.maximum(a[S ^ T], b[T]))
    return g


def best_split(a: np.ndarray, b: np.ndarray, full: int) -> tuple[float, int]:
    """``min_{T ⊆ full} max(a(full \\ T), b(T))`` and the T that attains it (the last layer)."""
    T = submasks(full)
    vals = np.maximum(a[full ^ T], b[T])
    i = int(np.argmin(vals))
    return float(vals[i]), int(T[i])


def partition(costs: list[np.ndarray], z: float = INF, low_bits: int = DEFAULT_LOW_BITS
              ) -> tuple[float, list[int]]:
    """The min-max partition of all rows over UAVs with costs ``costs[k][T]`` (``c_k(empty) = 0``).

    Returns the optimum and each UAV's row set (0 for unused). ``z`` is an incumbent's
    value in the same arithmetic (or infinity); the optimum is exact when it is at most
    ``z``; an optimum above ``z`` (only when ``z`` was no feasible value) comes out infinite.
    """
    if not costs:
        raise ValueError("a partition needs at least one UAV")
    full = len(costs[0]) - 1
    cs = [np.where(c > z, INF, c) for c in costs]
    gs = [cs[0]]
    for c in cs[1:-1]:
        gs.append(convolve(gs[-1], c, z, low_bits))
    if len(cs) == 1:
        best = float(cs[0][full])
        return best, ([full] if np.isfinite(best) else [0])
    best, _ = best_split(gs[-1], cs[-1], full)
    if not np.isfinite(best):
        return INF, [0] * len(costs)
    return best, _reconstruct(gs, cs, full)


def _reconstruct(gs: list[np.ndarray], cs: list[np.ndarray], full: int) -> list[int]:
    """Each UAV's row set of an optimal partition, from the layers (last UAV first)."""
    M = len(cs)
    masks, rest = [0] * M, full
    for k in range(M - 1, 0, -1):
        _, T = best_split(gs[k - 1], cs[k], rest)
        masks[k] = T
        rest ^= T
    masks[0] = rest
    return masks
