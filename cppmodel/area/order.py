"""Row order across an area: boustrophedon chains, blocks in a short order, the serpentine.

Several methods (uniform blocks, serpentine splits, the targets-first sub-regions) take
rows with adjacent indices to be neighbours on the ground. Where a line crosses a bay or
a hole it splits, and numbering line by line would put rows on opposite sides of the bay
next to each other. Here rows are grouped instead into *chains*, a boustrophedon cellular
decomposition at the resolution of the rows (Choset's cells, found from the rows
themselves): segment ``a`` of line ``j`` and segment ``b`` of line ``j + 1`` are linked
when the part of the area between the two lines connects them and neither has another
neighbour there. Chains (and, one level up, cells) are then put in the order, and each
in the direction, that makes the jumps between them shortest.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon

from cppmodel.area.frame import direction
from cppmodel.area.lines import Lines
from cppmodel.area.model import Row

Key = tuple[int, int]
EXACT_BLOCKS = 8  # Held-Karp over at most this many blocks, greedy beyond


def _band_neighbours(local: Polygon, lines: Lines, bands: list[int]) -> dict[int, list[tuple[list, list]]]:
    """For each piece of the area between lines ``j`` and ``j + 1`` (``j`` in ``bands``): the
    segments of either line it joins (the piece holds the point just inside the band at the
    segment's middle)."""
    if not bands:
        return {}
    minx, _, maxx, _ = local.bounds
    o0 = np.asarray([lines.offsets[j] for j in bands])
    o1 = np.asarray([lines.offsets[j + 1] for j in bands])
    cut = shapely.intersection(shapely.box(minx - 1.0, o0, maxx + 1.0, o1), local)
    out = {}
    for j, band, lo, hi in zip(bands, cut, o0, o1):
        eps = (hi - lo) * 1e-6
        xb = np.asarray([(ta + tb) / 2 for ta, tb in lines.spans[j]])
        xa = np.asarray([(ta + tb) / 2 for ta, tb in lines.spans[j + 1]])
        found = []
        for piece in shapely.get_parts(band):
            if piece.geom_type != "Polygon" or piece.area <= 0:
                continue
            shapely.prepare(piece)
            below = np.flatnonzero(shapely.contains_xy(piece, xb, np.full(len(xb), lo + eps))) if len(xb) else []
            above = np.flatnonzero(shapely.contains_xy(piece, xa, np.full(len(xa), hi - eps))) if len(xa) else []
            found.append(([int(k) for k in below], [int(k) for k in above]))
        out[j] = found
    return out


def chains(poly: Polygon, lines: Lines) -> list[list[Key]]:
    """The rows' boustrophedon chains: runs of segments on consecutive lines, one per line.

    Returns lists of ``(line, segment)`` keys, each chain across the area in line order,
    the chains in the order of their first segment (line by line, along ``u``).
    """
    u, n = direction(lines.angle_deg)
    local = shapely.affinity.affine_transform(poly, [u[0], u[1], n[0], n[1], 0.0, 0.0])
    up: dict[Key, set[Key]] = {key: set() for key in lines.keys()}
    down: dict[Key, set[Key]] = {key: set() for key in lines.keys()}
    split = []
    for j in range(lines.n_lines - 1):
        if len(lines.spans[j]) == 1 and len(lines.spans[j + 1]) == 1:
            # one segment on each line: the area between them joins them (a path from one to
            # the other that left the band would cross a line twice, so split it)
            up[(j, 0)].add((j + 1, 0))
            down[(j + 1, 0)].add((j, 0))
        else:
            split.append(j)
    for j, found in _band_neighbours(local, lines, split).items():
        for below, above in found:
            for a in below:
                for b in above:
                    up[(j, a)].add((j + 1, b))
                    down[(j + 1, b)].add((j, a))

    def link(key: Key) -> Key | None:
        if len(up[key]) == 1:
            nxt = next(iter(up[key]))
            if down[nxt] == {key}:
                return nxt
        return None

    linked = {link(k) for k in lines.keys()} - {None}
    out = []
    for key in lines.keys():
        if key in linked:
            continue
        chain = [key]
        while (nxt := link(chain[-1])) is not None:
            chain.append(nxt)
        out.append(chain)
    return out


def _ends(block: list[Row], rev: bool) -> tuple[Row, Row]:
    return (block[-1], block[0]) if rev else (block[0], block[-1])


def _gap(last: Row, first: Row) -> float:
    """The shortest jump from either end of ``last`` to either end of ``first``."""
    return min(math.dist(p, q) for p in (last.start, last.end) for q in (first.start, first.end))


def order_blocks(blocks: list[list[Row]]) -> list[tuple[int, bool]]:
    """The order of ``blocks`` (each flown in its own order or reversed) with the shortest jumps.

    Exact (Held-Karp over blocks and directions) up to :data:`EXACT_BLOCKS` blocks,
    nearest neighbour from the first block beyond. Ties keep the given order.

    Returns
    -------
    list of (block index, reversed)
    """
    b = len(blocks)
    if b <= 1:
        return [(i, False) for i in range(b)]
    cost = np.zeros((b, 2, b, 2))
    for i in range(b):
        for oi in (0, 1):
            last = _ends(blocks[i], bool(oi))[1]
            for k in range(b):
                for ok in (0, 1):
                    cost[i, oi, k, ok] = _gap(last, _ends(blocks[k], bool(ok))[0])
    return _held_karp(cost) if b <= EXACT_BLOCKS else _greedy(cost)


def _held_karp(cost: np.ndarray) -> list[tuple[int, bool]]:
    b = cost.shape[0]
    best: dict[tuple[int, int, int], tuple[float, tuple]] = {}
    for i in range(b):
        for o in (0, 1):
            best[(1 << i, i, o)] = (0.0, ((i, bool(o)),))
    for mask in range(1, 1 << b):
        for i in range(b):
            for o in (0, 1):
                cur = best.get((mask, i, o))
                if cur is None:
                    continue
                for k in range(b):
                    if mask >> k & 1:
                        continue
                    for ok in (0, 1):
                        key = (mask | 1 << k, k, ok)
                        val = cur[0] + cost[i, o, k, ok]
                        if key not in best or val < best[key][0] - 1e-9:
                            best[key] = (val, cur[1] + ((k, bool(ok)),))
    full = (1 << b) - 1
    return list(min((best[(full, i, o)] for i in range(b) for o in (0, 1)), key=lambda v: v[0])[1])


def _greedy(cost: np.ndarray) -> list[tuple[int, bool]]:
    b = cost.shape[0]
    seq, left = [(0, False)], set(range(1, b))
    while left:
        i, o = seq[-1]
        k, ok = min(((k, ok) for k in sorted(left) for ok in (0, 1)), key=lambda x: cost[i, int(o), x[0], x[1]])
        seq.append((k, bool(ok)))
        left.discard(k)
    return seq


def flatten(blocks: list[list[Row]], order: list[tuple[int, bool]]) -> list[Row]:
    """The rows of ``blocks`` in ``order``, reversed blocks back to front."""
    return [r for i, rev in order for r in (blocks[i][::-1] if rev else blocks[i])]


TIE_M = 1e-9  # ends this close to equidistant are a tie: entered at the start, whatever the rounding


def transitions_m(rows: list[Row] | tuple[Row, ...]) -> float:
    """Jumps of one serpentine through ``rows`` in their order, each entered at its nearer end.

    The better of the two directions of the first row; the launch legs are not counted.
    """
    return chain_m([r.start for r in rows], [r.end for r in rows])


def chain_m(starts, ends) -> float:
    """:func:`transitions_m` of the rows ``starts[i] -> ends[i]`` (point sequences, no Row objects)."""
    if len(starts) < 2:
        return 0.0
    best = math.inf
    for pos in (ends[0], starts[0]):
        total = 0.0
        for a, b in zip(starts[1:], ends[1:]):
            ds, de = math.dist(pos, a), math.dist(pos, b)
            total += min(ds, de)
            pos = b if ds <= de + TIE_M else a
        best = min(best, total)
    return best
