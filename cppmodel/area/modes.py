"""The sweep direction, chosen by eq 2's rule or by what the flight costs (``options.sweep``).

Modes
-----
``calipers``
    Eq 2's rule, the paper's: rows along the minimum-width direction (rotating
    calipers, exact), numbered line by line. Fewest *sweep lines*; on a non-convex area
    a line that crosses a bay or a hole splits into several rows.
``degrees``
    The same rule over whole degrees, as the paper's authors appear to have searched.
``rows``
    Fewest rows (segments flown whole), ties by the shortest total row length:
    Fields2Cover's minimum-swath objective, over every whole degree *and* every edge
    direction of the area and its minimum-width direction (so never worse than a
    1-degree search).
``length``
    Least total row length plus the jumps of one serpentine through the rows in their
    order (:func:`cppmodel.area.order.transitions_m`): the flight of one UAV without
    its launch legs.
``cells``
    A boustrophedon cellular decomposition (:mod:`cppmodel.area.cells`): each cell swept
    in its own direction, adjacent cells merged where one sweep of both flies no
    longer; the decomposition with the shortest flight.
``auto`` (default)
    ``calipers`` for a convex area without holes (the paper's rule; its figures stay
    as they are). Otherwise the shortest flight among the sweeps that give up nothing
    against ``rows``: no more rows, and rows at most :data:`AUTO_MARGIN` longer in
    total (``rows`` itself, ``length`` limited so, ``cells``). Flight is what eq 3
    charges; rows are turns and the exact methods' work grows exponentially with
    them; row length is the imaging flown. ``calipers`` is kept where it qualifies and
    flies within :data:`AUTO_MARGIN` of the best, so eq 2's rows change only for a
    real saving. For the shortest flight whatever the rows, ask for ``length`` or
    ``cells``.

Every mode but ``calipers``/``degrees`` numbers the rows chain by chain and cell by cell
(:mod:`cppmodel.area.order`), so that adjacent indices stay neighbours on the ground.
"""

from __future__ import annotations

from dataclasses import replace

import shapely
from shapely.geometry import Polygon

from cppmodel.area.cells import cells_sweep, past
from cppmodel.area.frame import Sweep
from cppmodel.area.model import SWEEP_METHODS
from cppmodel.area.sweeps import (AUTO_MARGIN, best_length, best_rows, flight_m, is_convex, min_width_sweep,
                                  single_sweep)


def plan_sweep(poly: Polygon, footprint_m: float, overlap: float, mode: str, extend: bool,
               deadline: float | None = None) -> Sweep:
    """The rows of ``poly`` by ``mode`` (one of :data:`cppmodel.area.model.SWEEP_METHODS`).

    Results are cached by the polygon and the arguments (every command asks more than once).
    ``deadline`` (a ``time.perf_counter()`` reading) stops the search of ``auto`` and
    ``cells`` among cell decompositions at the first check past it, with the best sweep
    found (``cut_short``; such a sweep is not cached, a whole one is).
    """
    if mode not in SWEEP_METHODS:
        raise ValueError(f"sweep mode must be one of {', '.join(SWEEP_METHODS)}, got {mode!r}")
    key = (shapely.to_wkb(poly), float(footprint_m), float(overlap), mode, bool(extend))
    if key in _CACHE:
        return _CACHE[key]
    sweep = _sweep(*key, deadline)
    if not sweep.cut_short:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))  # the oldest
        _CACHE[key] = sweep
    return sweep


_CACHE: dict[tuple, Sweep] = {}  # whole sweeps by polygon and arguments
_CACHE_SIZE = 128


def _sweep(wkb: bytes, footprint_m: float, overlap: float, mode: str, extend: bool, deadline: float | None) -> Sweep:
    poly = shapely.from_wkb(wkb)
    if mode in ("calipers", "degrees"):
        return min_width_sweep(poly, footprint_m, overlap, mode, extend)
    if mode == "auto":
        return auto_sweep(poly, footprint_m, overlap, extend, deadline)
    if mode == "cells":
        return cells_sweep(poly, footprint_m, overlap, extend, deadline)
    lines = best_rows(poly, footprint_m, overlap) if mode == "rows" else best_length(poly, footprint_m, overlap)
    return single_sweep(poly, lines, footprint_m, extend, mode)


def auto_sweep(poly: Polygon, footprint_m: float, overlap: float, extend: bool, deadline: float | None = None
               ) -> Sweep:
    """``auto``: eq 2's rule on convex areas, else the shortest flight that gives up no rows (the
    decompositions tried, and ``length``, up to ``deadline``)."""
    paper = min_width_sweep(poly, footprint_m, overlap, "calipers", extend)
    if is_convex(poly):
        return replace(paper, requested="auto")
    fewest = single_sweep(poly, best_rows(poly, footprint_m, overlap), footprint_m, extend, "rows")
    cap_rows, cap_len = len(fewest.rows), _row_length(fewest) * (1.0 + AUTO_MARGIN)
    if past(deadline):  # no time for a decomposition: the fewest rows' sweep (or eq 2's) it is
        cands, cut = [fewest], True
    else:
        cells = cells_sweep(poly, footprint_m, overlap, extend, deadline)
        cands, cut = [fewest, cells], cells.cut_short or past(deadline)
    lines = None if cut else best_length(poly, footprint_m, overlap, cap_rows, cap_len)
    if lines is not None:
        cands.append(single_sweep(poly, lines, footprint_m, extend, "length"))
    ok = [c for c in cands if len(c.rows) <= cap_rows and _row_length(c) <= cap_len]
    best = min(ok, key=lambda c: (round(flight_m(c.rows), 6), len(c.rows)))
    if (len(paper.rows) <= cap_rows and _row_length(paper) <= cap_len
            and flight_m(paper.rows) <= flight_m(best.rows) * (1.0 + AUTO_MARGIN)):
        best = paper
    return replace(best, requested="auto", cut_short=cut)


def _row_length(s: Sweep) -> float:
    return sum(r.length for r in s.rows)
