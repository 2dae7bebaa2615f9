"""The turning-point graph G = (V, E) of sections 2.1-2.2, as plain numbers.

Node numbering follows the paper, shifted to 0-based arrays: node 0 (the paper's node 1)
is the launch point, nodes ``2r+1`` and ``2r+2`` (the paper's ``2r+2``, ``2r+3``) are the
start and end of row ``r``, so ``N = 2R + 1``. ``C`` is the Euclidean distance matrix
(metres), ``V[k]`` the speed of UAV k on every arc (metres per minute), so the flight
time of arc (i, j) for UAV k is ``C[i, j] / V[k, i, j]`` minutes.

This object, not shapely geometry, is what every model and algorithm receives; it knows
how to become Pyomo's data dict (:meth:`Graph.to_pyomo_data`) and a ``.dat`` file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from cppmodel.instance import Instance, Row


@dataclass(frozen=True, eq=False)
class Graph:
    """Nodes, distances and speeds, plus the fleet's launch rule (eq 3)."""

    points: np.ndarray            # (N, 2) node coordinates, planning frame (metres)
    speeds: np.ndarray            # (M, N, N) V_ij^k in metres per minute
    setup_time_min: float         # t_s
    operators: int                # O
    max_flight_time_min: float | None = None

    def __post_init__(self) -> None:
        for a in (self.points, self.speeds):
            a.setflags(write=False)
        if self.points.shape[0] % 2 != 1:
            raise ValueError("a turning-point graph has 2R + 1 nodes")
        if np.any(self.speeds <= 0) or not np.all(np.isfinite(self.speeds)):
            raise ValueError("speeds must be positive and finite")

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_rows(self) -> int:
        return (self.n_nodes - 1) // 2

    @property
    def uavs(self) -> int:
        return int(self.speeds.shape[0])

    @property
    def launch(self) -> tuple[float, float]:
        return (float(self.points[0, 0]), float(self.points[0, 1]))

    # ------------------------------------------------------------------ data
    @cached_property
    def C(self) -> np.ndarray:
        """Euclidean distance matrix (metres)."""
        d = self.points[:, None, :] - self.points[None, :, :]
        c = np.hypot(d[..., 0], d[..., 1])
        c.setflags(write=False)
        return c

    @cached_property
    def times(self) -> np.ndarray:
        """(M, N, N) flight time in minutes of each arc for each UAV: C / V."""
        t = self.C[None, :, :] / self.speeds
        t.setflags(write=False)
        return t

    @staticmethod
    def row_nodes(r: int) -> tuple[int, int]:
        """The (start, end) node indices of row ``r``."""
        return 2 * r + 1, 2 * r + 2

    def node_path(self, seq, start: int = 0) -> list[int]:
        """Nodes from ``start`` through each ``(row, reversed)`` of ``seq``: entry, exit, ..."""
        nodes = [start]
        for r, rev in seq:
            a, b = self.row_nodes(r)
            nodes += [b, a] if rev else [a, b]
        return nodes

    def flight(self, k: int, seq, start: int = 0, close: bool = True) -> float:
        """Flight minutes of UAV k (0-based) from ``start`` over ``seq`` (and back to the launch)."""
        if not seq:
            return 0.0 if start == 0 or not close else float(self.times[k][start, 0])
        nodes = self.node_path(seq, start) + ([0] if close else [])
        t = self.times[k]
        return float(sum(t[i, j] for i, j in zip(nodes, nodes[1:])))

    def delay(self, k: int) -> float:
        """Eq 3's launch delay of a *used* UAV k (1-based): ``t_s * ceil(k / O)``."""
        return self.setup_time_min * math.ceil(k / self.operators)

    # ------------------------------------------------------------------ Pyomo
    def to_pyomo_data(self) -> dict:
        """Pyomo's plain-dict data for ``models/coverage.py`` (1-based nodes and UAVs)."""
        n, m = self.n_nodes, self.uavs
        data = {
            "N": {None: n},
            "M": {None: m},
            "O": {None: self.operators},
            "t_s": {None: self.setup_time_min},
            "C": {(i + 1, j + 1): float(self.C[i, j]) for i in range(n) for j in range(n)},
            "V": {(i + 1, j + 1, k + 1): float(self.speeds[k, i, j])
                  for k in range(m) for i in range(n) for j in range(n)},
        }
        if self.max_flight_time_min is not None:
            data["T_flight"] = {None: float(self.max_flight_time_min)}
        return {None: data}

    def to_dat(self) -> str:
        """The same data as a Pyomo ``.dat`` file, for ``pyomo solve models/coverage.py``."""
        from cppmodel.datfile import dat_text

        return dat_text(self.to_pyomo_data(),
                        "cppmodel turning-point graph: node 1 = launch point, (2r+2, 2r+3) = row r's ends")


def build_graph(inst: Instance, rows: tuple[Row, ...] | list[Row]) -> Graph:
    """The graph of an instance's launch point and rows, with its fleet's speeds."""
    pts = [inst.launch]
    for row in rows:
        pts += [row.start, row.end]
    points = np.asarray(pts, dtype=float)
    n = points.shape[0]
    v = np.asarray(inst.fleet.speeds_m_per_s, dtype=float) * 60.0  # m/s -> m/min
    speeds = np.broadcast_to(v[:, None, None], (len(v), n, n)).copy()
    return Graph(points, speeds, inst.fleet.setup_time_min, inst.fleet.operators,
                 inst.fleet.max_flight_time_min)
