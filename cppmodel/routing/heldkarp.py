"""Held-Karp over oriented rows: the shortest closed route of one UAV over every row set.

For every row set S and every last oriented row, the shortest flight from a start node
covering S; closing the route back to the launch point gives ``tour[S]``. Memory and
time grow as 2^R R^2: this is for the paper's sizes (``exact`` guards it).
"""

from __future__ import annotations

import numpy as np

INF = np.inf


class HeldKarp:
    """Stage 1 for one time matrix: best open paths over oriented rows from a start node."""

    def __init__(self, t: np.ndarray, n_rows: int, start: int = 0) -> None:
        R = n_rows
        o = np.arange(2 * R)
        r = o // 2
        self.entry = np.where(o % 2 == 0, 2 * r + 1, 2 * r + 2)
        self.exit = np.where(o % 2 == 0, 2 * r + 2, 2 * r + 1)
        self.rowtime = t[self.entry, self.exit]
        self.trans = t[self.exit][:, self.entry] + self.rowtime[None, :]
        self.ret = t[self.exit, 0]
        self.t, self.R, self.start = t, R, start
        f = np.full((1 << R, 2 * R), INF)
        for rr in range(R):
            for d in (0, 1):
                oo = 2 * rr + d
                f[1 << rr, oo] = t[start, self.entry[oo]] + self.rowtime[oo]
        masks = np.arange(1 << R)
        pop = np.array([bin(m).count("1") for m in range(1 << R)]) if R else np.zeros(1, int)
        for s in range(2, R + 1):
            layer = masks[pop == s]
            for rr in range(R):
                sel = layer[(layer >> rr) & 1 == 1]
                prev = sel ^ (1 << rr)
                cand = f[prev][:, :, None] + self.trans[None, :, 2 * rr:2 * rr + 2]
                f[sel, 2 * rr:2 * rr + 2] = cand.min(axis=1)
        self.f = f
        closed = f + self.ret[None, :]
        self.tour = closed.min(axis=1) if R else np.zeros(1)
        self.tour[0] = 0.0 if start == 0 else t[start, 0]

    def sequence(self, mask: int) -> list[tuple[int, bool]]:
        """The oriented rows of the best closed route over ``mask`` (backtracking)."""
        if mask == 0:
            return []
        f = self.f
        o = int(np.argmin(f[mask] + self.ret))
        seq = [o]
        while True:
            prev = mask ^ (1 << (o // 2))
            if prev == 0:
                break
            cand = f[prev] + self.trans[:, o]
            o_prev = int(np.argmin(cand))
            seq.append(o_prev)
            mask, o = prev, o_prev
        return [(oo // 2, bool(oo % 2)) for oo in reversed(seq)]
