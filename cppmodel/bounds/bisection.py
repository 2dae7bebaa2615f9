"""The bisection every bound of :mod:`cppmodel.bounds` ends with: the least makespan a test accepts."""

from __future__ import annotations

import math

WIDEN = 200  # doublings of the upper end before a test that never holds is given up


def least(covers, lo: float, hi: float) -> float:
    """The least T in [lo, ...) at which the nondecreasing test ``covers`` holds: ``hi`` doubled
    until it holds (inf if it still does not after ``WIDEN`` doublings), then bisection to a
    relative 1e-12 (the upper end is returned, so the test holds there)."""
    for _ in range(WIDEN):
        if covers(hi):
            break
        hi = 2.0 * hi
    else:
        return math.inf
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if covers(mid) else (mid, hi)
    return hi
