"""What a method is: its metadata, its typed parameters, and the problem it receives.

A method is one module in :mod:`cppmodel.methods` that defines a :class:`Method`: a
name, a kind (``exact``, ``heuristic`` or ``milp``), how it treats targets, a ``Params``
dataclass built from its config table (:meth:`cppmodel.tables.Table.dataclass`), and
``solve(problem, params, budget, seed) -> Plan``. :mod:`cppmodel.methods.registry`
lists them; ``docs/adding-a-method.md`` walks through adding one.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Callable

from cppmodel.budget import Budget
from cppmodel.config import SolverConfig
from cppmodel.graph import Graph
from cppmodel.plans.plan import Plan
from cppmodel.plans.targets import PriorityRows

KINDS = ("exact", "heuristic", "milp")
TARGETS = ("ignore", "need", "use")


def param(default: Any, doc: str, choices: tuple | None = None) -> Any:
    """A parameter field with its one-line doc (shown by ``cppmodel methods``).

    ``choices``, when given, are the only values the config key takes (e.g. ``(True,
    False, "auto")``), whatever the default's type.
    """
    return field(default=default, metadata={"doc": doc, **({"choices": choices} if choices else {})})


@dataclass(frozen=True)
class NoParams:
    """A method without parameters."""


@dataclass(frozen=True)
class Problem:
    """What every method receives: numbers only, no geometry.

    Attributes
    ----------
    name : str
        The instance's name, recorded in the plan.
    graph : Graph
        Turning points, speeds, delays and the flight limit.
    prio : PriorityRows or None
        Target rows in priority order, for methods that fly targets first; None otherwise.
    solver : SolverConfig
        The MILP solver, for methods that use one.
    progress : callable or None
        Called with a short line of progress on long runs (None: quiet).
    params_of : callable or None
        ``params_of(name)``: another method's parameters from the same config, for
        methods that run others (``auto``, a warm start).
    sorties : Graph or None
        With a flight limit and battery swaps, the graph that keeps both, for a method
        that plans the sorties itself (``exact``, ``priority-exact``); ``graph`` then has no
        flight limit, and the pipeline cuts the other methods' plans into sorties.
    path : str
        The instance's file, for a method's sentence on bad input ("" when there is none).
    """

    name: str
    graph: Graph
    prio: PriorityRows | None = None
    solver: SolverConfig = field(default_factory=SolverConfig)
    progress: Callable[[str], None] | None = None
    params_of: Callable[[str], Any] | None = None
    sorties: Graph | None = None
    path: str = ""

    def say(self, line: str) -> None:
        if self.progress is not None:
            self.progress(line)


Solve = Callable[[Problem, Any, Budget, int], Plan]


@dataclass(frozen=True)
class Method:
    """A planning method and what the pipeline must know about it.

    Attributes
    ----------
    name : str
        The ``--method`` name.
    kind : str
        ``exact`` (proves its optimum), ``heuristic`` or ``milp`` (a Pyomo model).
    summary : str
        One line for ``cppmodel methods``.
    solve : callable
        ``solve(problem, params, budget, seed) -> Plan``.
    params : type
        Its parameter dataclass (fields made with :func:`param`).
    section : str or None
        The config table its parameters come from (shared by variants of one method).
    targets : str
        ``ignore`` the targets, ``need`` them (targets first, refused without), or
        ``use`` them when the instance has some.
    stochastic : bool
        Whether the seed changes the result.
    uses_solver : bool
        Whether it runs the configured MILP solver (checked before any work).
    dense : bool
        Whether it holds (M, N, N) matrices (refused above ``[limits] max_dense_mb``).
    """

    name: str
    kind: str
    summary: str
    solve: Solve
    params: type = NoParams
    section: str | None = None
    targets: str = "ignore"
    stochastic: bool = False
    uses_solver: bool = False
    dense: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS or self.targets not in TARGETS:
            raise ValueError(f"method {self.name}: kind in {KINDS}, targets in {TARGETS}")

    @property
    def needs_targets(self) -> bool:
        return self.targets == "need"

    def describe(self) -> dict:
        """Name, kind, targets, flags and every parameter with its default and doc."""
        return {"name": self.name, "kind": self.kind, "summary": self.summary,
                "needs_targets": self.needs_targets, "targets": self.targets,
                "stochastic": self.stochastic, "uses_solver": self.uses_solver,
                "section": self.section,
                "params": [{"name": f.name, "default": f.default, "doc": f.metadata.get("doc", "")}
                           for f in fields(self.params)]}
