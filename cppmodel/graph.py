"""The turning-point graph G = (V, E) of sections 2.1-2.2, as plain numbers.

Node numbering follows the paper, shifted to 0-based arrays: node 0 (the paper's node 1)
is the launch point, nodes ``2r+1`` and ``2r+2`` (the paper's ``2r+2``, ``2r+3``) are the
start and end of row ``r``, so ``N = 2R + 1``.

Times are computed on demand from coordinates, so a graph of 10,000 rows holds O(R)
numbers, never an R x R matrix: :meth:`Graph.arc_time` gives the flight minutes of any
arcs for one UAV. A UAV holds its course at its airspeed; with a wind (eq 3's per-arc,
per-UAV speeds ``V_ij^k``) its ground speed along a course ``u`` is
``g = w.u + sqrt(v^2 - |w|^2 + (w.u)^2)``, the crab-angle solution of ``|g u - w| = v``.
The dense ``C``, ``times`` and ``speeds`` matrices exist for the small graphs that the
exact DP and the Pyomo models take.

This object, not shapely geometry, is what every model and algorithm receives; it knows
how to become Pyomo's data dict (:meth:`Graph.to_pyomo_data`) and a ``.dat`` file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np

Point = tuple[float, float]


def ground_speed(dx: np.ndarray, dy: np.ndarray, airspeed: float, wind: Point) -> np.ndarray:
    """Ground speed along the course (dx, dy) of a UAV at ``airspeed`` in ``wind`` (same units).

    ``wind`` is the vector the air moves along. Zero-length courses get the airspeed.
    """
    wx, wy = wind
    if wx == 0.0 and wy == 0.0:
        return np.full(np.shape(dx), float(airspeed))
    d = np.hypot(dx, dy)
    safe = np.where(d > 0, d, 1.0)
    along = (wx * dx + wy * dy) / safe
    return along + np.sqrt(airspeed ** 2 - (wx * wx + wy * wy) + along ** 2)


@dataclass(frozen=True, eq=False)
class Graph:
    """Nodes, airspeeds, wind and the fleet's launch rule (eq 3)."""

    points: np.ndarray            # (N, 2) node coordinates, planning frame (metres)
    airspeed: np.ndarray          # (M,) metres per minute
    setup_time_min: float         # t_s
    operators: int                # O
    max_flight_time_min: float | None = None
    wind: Point = (0.0, 0.0)      # metres per minute, the direction the air moves
    battery_swap_min: float | None = None  # ground time between sorties (None: one sortie each)
    delays: tuple[float, ...] | None = None  # per-UAV launch delays instead of eq 3's (sorties as UAVs)

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", np.asarray(self.points, dtype=float))
        object.__setattr__(self, "airspeed", np.asarray(self.airspeed, dtype=float).reshape(-1))
        for a in (self.points, self.airspeed):
            a.setflags(write=False)
        if self.points.shape[0] % 2 != 1:
            raise ValueError("a turning-point graph has 2R + 1 nodes")
        if np.any(self.airspeed <= 0) or not np.all(np.isfinite(self.airspeed)):
            raise ValueError("speeds must be positive and finite")
        if math.hypot(*self.wind) >= float(self.airspeed.min()):
            raise ValueError("the wind must be slower than every UAV's airspeed")
        if self.delays is not None and len(self.delays) != self.uavs:
            raise ValueError("one launch delay per UAV")

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_rows(self) -> int:
        return (self.n_nodes - 1) // 2

    @property
    def uavs(self) -> int:
        return int(self.airspeed.shape[0])

    @property
    def launch(self) -> Point:
        return (float(self.points[0, 0]), float(self.points[0, 1]))

    @property
    def multi_sortie(self) -> bool:
        """Whether a UAV may fly several sorties: a flight limit and battery swaps."""
        return self.max_flight_time_min is not None and self.battery_swap_min is not None

    @property
    def has_wind(self) -> bool:
        return self.wind != (0.0, 0.0)

    # ------------------------------------------------------------------ times on demand
    def arc_time(self, k: int, i, j) -> np.ndarray:
        """Flight minutes of UAV k (0-based) on arcs i -> j (node indices, any shape)."""
        p, q = self.points[np.asarray(i)], self.points[np.asarray(j)]
        dx, dy = q[..., 0] - p[..., 0], q[..., 1] - p[..., 1]
        return np.hypot(dx, dy) / ground_speed(dx, dy, float(self.airspeed[k]), self.wind)

    def speed_class(self, k: int) -> int:
        """The first UAV with UAV k's airspeed (0-based): UAVs of one class have equal times."""
        return int(np.flatnonzero(self.airspeed == self.airspeed[k])[0])

    @cached_property
    def C(self) -> np.ndarray:
        """Euclidean distance matrix (metres); dense, for small graphs."""
        d = self.points[:, None, :] - self.points[None, :, :]
        c = np.hypot(d[..., 0], d[..., 1])
        c.setflags(write=False)
        return c

    @cached_property
    def times(self) -> np.ndarray:
        """(M, N, N) flight minutes of every arc for every UAV; dense, for small graphs."""
        n = np.arange(self.n_nodes)
        t = np.stack([self.arc_time(k, n[:, None], n[None, :]) for k in range(self.uavs)])
        t.setflags(write=False)
        return t

    @cached_property
    def speeds(self) -> np.ndarray:
        """(M, N, N) eq 3's V_ij^k in metres per minute (ground speeds); dense."""
        n = np.arange(self.n_nodes)
        d = self.points[n][None, :, :] - self.points[n][:, None, :]
        v = np.stack([ground_speed(d[..., 0], d[..., 1], float(a), self.wind) for a in self.airspeed])
        v.setflags(write=False)
        return v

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
            return 0.0 if start == 0 or not close else float(self.arc_time(k, start, 0))
        nodes = np.asarray(self.node_path(seq, start) + ([0] if close else []))
        return float(self.arc_time(k, nodes[:-1], nodes[1:]).sum())

    def delay(self, k: int) -> float:
        """Eq 3's launch delay of a *used* UAV k (1-based): ``t_s * ceil(k / O)``, or ``delays[k - 1]``."""
        if self.delays is not None:
            return self.delays[k - 1]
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


def build_graph(launch: Point, rows: Sequence, *, speeds_m_per_s: Sequence[float],
                setup_time_min: float, operators: int, max_flight_time_min: float | None = None,
                wind_m_per_s: Point = (0.0, 0.0), battery_swap_min: float | None = None) -> Graph:
    """The graph of a launch point and rows (``(start, end)`` pairs or objects with both).

    Speeds are per UAV in metres per second (one number per UAV, launch order); the
    graph keeps metres per minute, the paper's unit of time being the minute.
    """
    pts = [tuple(launch)]
    for row in rows:
        a, b = (row.start, row.end) if hasattr(row, "start") else row
        pts += [tuple(a), tuple(b)]
    v = np.asarray(speeds_m_per_s, dtype=float) * 60.0  # m/s -> m/min
    wind = (float(wind_m_per_s[0]) * 60.0, float(wind_m_per_s[1]) * 60.0)
    return Graph(np.asarray(pts, dtype=float), v, float(setup_time_min), int(operators),
                 max_flight_time_min, wind, battery_swap_min)
