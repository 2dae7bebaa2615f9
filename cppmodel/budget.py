"""One time budget for every method: wall seconds and/or iterations, made once.

The CLI's ``--time-limit`` (or the method's configured limit) becomes a :class:`Budget`
before any work starts; the method that runs receives it, as PyVRP's solvers receive a
``MaxRuntime``/``MaxIterations``. Seeded methods count iterations, so a seed fixes the
result on any machine; their wall limit is a safety net, and a :class:`Clock` records
when it bites, so the plan can say so.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from cppmodel.errors import InputError


@dataclass(frozen=True)
class Budget:
    """How much a method may spend.

    Attributes
    ----------
    wall_s : float or None
        Wall-clock seconds (None: no limit).
    iterations : int or None
        Iterations of the method's main loop (None: the method's own setting).
    """

    wall_s: float | None = None
    iterations: int | None = None

    def __post_init__(self) -> None:
        if self.wall_s is not None and not (self.wall_s > 0 and math.isfinite(self.wall_s)):
            raise InputError(f"a time limit must be a positive number of seconds, got {self.wall_s}.")
        if self.iterations is not None and self.iterations < 1:
            raise InputError(f"iterations must be a positive integer, got {self.iterations}.")

    def start(self, progress=None) -> "Clock":
        """A clock running from now against this budget (``progress`` gets a line now and then)."""
        return Clock(self, progress)

    def left(self, since: float, keep: float = 0.0) -> "Budget | None":
        """What is left of this budget when it has been spent since ``since`` (a ``time.perf_counter()``
        reading), ``keep`` seconds more kept back for work that follows: the same iterations and the
        wall seconds not yet used; None when none are left, this budget itself without a wall
        limit. How a run's later stages share one limit."""
        if self.wall_s is None:
            return self
        rest = self.wall_s - (time.perf_counter() - since) - keep
        return Budget(rest, self.iterations) if rest > 0 else None


class Clock:
    """Elapsed time against a :class:`Budget`; remembers whether the wall limit stopped the work."""

    def __init__(self, budget: Budget, progress=None, every_s: float = 2.0) -> None:
        self.budget = budget
        self.t0 = time.perf_counter()
        self.hit = False
        self.progress, self.every_s = progress, every_s
        self._last = self.t0

    def report(self, line) -> None:
        """Pass ``line()`` to the progress callback, at most once every ``every_s`` seconds."""
        if self.progress is None:
            return
        now = time.perf_counter()
        if now - self._last >= self.every_s:
            self._last = now
            self.progress(line())

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def remaining(self) -> float | None:
        """Seconds left (None without a wall limit)."""
        if self.budget.wall_s is None:
            return None
        return max(0.0, self.budget.wall_s - self.elapsed)

    def expired(self) -> bool:
        """Whether the wall limit is reached (and, if so, remember it)."""
        if self.budget.wall_s is not None and self.elapsed >= self.budget.wall_s:
            self.hit = True
        return self.hit

    def iterations(self, default: int) -> int:
        """The budget's iteration count, else the method's ``default``."""
        return self.budget.iterations if self.budget.iterations is not None else default
