"""The primitives of section 2.1: footprint (eq 1), row count and spacing (eq 2), directions, widths.

And the value types a sweep produces (:class:`Sweep`, :class:`SweepCell`). Everything
in :mod:`cppmodel.area` that lays out rows builds on these; nothing here knows which
sweep mode chose them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from cppmodel.area.model import Row
from cppmodel.errors import InputError


def footprint_width(altitude_m: float, sensor_width_mm: float, focal_length_mm: float) -> float:
    """Eq 1: ``L = H * a / b`` (similar triangles), metres."""
    return altitude_m * sensor_width_mm / focal_length_mm


def row_count_and_spacing(h_min: float, footprint_m: float, overlap: float) -> tuple[int, float]:
    """Eq 2: ``N_l = ceil(h_min / (L (1 - c)))`` and ``d_l = h_min / N_l``."""
    n = max(1, math.ceil(h_min / (footprint_m * (1.0 - overlap)) - 1e-12))
    return n, h_min / n


def direction(angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """``u``, the rows' unit direction at ``angle_deg``, and ``n``, its right-hand normal."""
    a = math.radians(angle_deg)
    return np.array([math.cos(a), math.sin(a)]), np.array([math.sin(a), -math.cos(a)])


def width_at(points: np.ndarray, angle_deg: float) -> float:
    """The area's extent across rows that run at ``angle_deg``."""
    _, n = direction(angle_deg)
    p = points @ n
    return float(p.max() - p.min())


def min_width_direction(poly: Polygon, method: str = "calipers") -> tuple[float, float]:
    """The rows' direction (degrees in [0, 180)) and ``h_min``, the width across them.

    ``calipers``: exact; the minimum width of a polygon is attained with one convex-hull
    edge flush against a supporting line, so every hull edge is tried (rotating calipers).
    ``degrees``: whole degrees 0..179, as the paper's authors appear to have searched.
    """
    hull = np.asarray(poly.convex_hull.exterior.coords)[:-1]
    if method == "degrees":
        best = min(range(180), key=lambda d: (width_at(hull, d), d))
        return float(best), width_at(hull, best)
    if method != "calipers":
        raise InputError(f"sweep method must be 'calipers' or 'degrees', got {method!r}.")
    best_w, best_a = math.inf, 0.0
    for p, q in zip(hull, np.roll(hull, -1, axis=0)):
        e = q - p
        if np.hypot(*e) < 1e-12:
            continue
        ang = math.degrees(math.atan2(e[1], e[0])) % 180.0
        w = width_at(hull, ang)
        if w < best_w - 1e-9:
            best_w, best_a = w, ang
    if best_a >= 180.0 - 1e-12:
        best_a = 0.0
    return best_a, best_w


@dataclass(frozen=True)
class SweepCell:
    """One cell of a decomposed area: its own direction, eq 2 count and spacing, its rows.

    ``first_row`` and ``n_segments`` give the cell's rows in :attr:`Sweep.rows`
    (contiguous: ``rows[first_row:first_row + n_segments]``).
    """

    sweep_angle_deg: float
    h_min_m: float
    n_rows: int
    spacing_m: float
    first_row: int
    n_segments: int

    def to_dict(self) -> dict:
        return {"sweep_angle_deg": self.sweep_angle_deg, "h_min_m": self.h_min_m, "n_rows": self.n_rows,
                "spacing_m": self.spacing_m, "first_row": self.first_row, "n_segments": self.n_segments}


@dataclass(frozen=True)
class Sweep:
    """The outcome of section 2.1: direction, width, row count and spacing, the rows.

    ``mode`` is the sweep that produced the rows (``calipers``, ``degrees``, ``rows``,
    ``length``, ``cells``); ``requested`` the instance's ``options.sweep`` (``auto``
    resolves to one of the others). A ``cells`` sweep lists its cells; the top-level
    angle is then that of its largest cell, ``n_rows`` and ``h_min_m`` sum the cells'
    sweep lines and widths and ``spacing_m = h_min_m / n_rows`` is their mean spacing.
    ``cut_short``: a deadline stopped the search among the sweeps (the best found is kept).
    """

    sweep_angle_deg: float
    h_min_m: float
    n_rows: int                  # N_l of eq 2: sweep lines across the area
    spacing_m: float
    footprint_m: float | None
    rows: tuple[Row, ...]        # the segments flown whole (more than N_l where lines split)
    mode: str = "calipers"
    requested: str = "calipers"
    cells: tuple[SweepCell, ...] = ()
    cut_short: bool = False

    def to_dict(self) -> dict:
        d = {
            "sweep_angle_deg": self.sweep_angle_deg,
            "h_min_m": self.h_min_m,
            "n_rows": self.n_rows,
            "n_segments": len(self.rows),
            "spacing_m": self.spacing_m,
            "footprint_m": self.footprint_m,
        }
        return d

    def choice(self) -> dict:
        """Which sweep ran: ``sweep`` (the mode used), ``sweep_requested`` and the ``cells``."""
        return {"sweep": self.mode, "sweep_requested": self.requested,
                "cells": [c.to_dict() for c in self.cells], **({"cut_short": True} if self.cut_short else {})}
