"""The only list of method names: every ``--method``, its metadata and its parameters.

Adding a method is one module in this folder that defines a
:class:`~cppmodel.methods.base.Method`, and one line in :data:`METHODS` below
(``docs/adding-a-method.md``). The CLI, ``reproduce``, ``cppmodel methods`` and the
config checks all read this list.
"""

from __future__ import annotations

from pathlib import Path

from cppmodel.budget import Budget
from cppmodel.config import Config, read_config
from cppmodel.errors import InputError
from cppmodel.methods import aco, auto, exact, fast, gd, milp, priority, serpentine, uniform
from cppmodel.methods.base import Method

METHODS: dict[str, Method] = {m.name: m for m in (
    auto.METHOD,
    exact.EXACT,
    exact.COVERAGE,
    exact.PRIORITY_EXACT,
    milp.METHOD,
    milp.PRIORITY,
    priority.METHOD,
    uniform.METHOD,
    serpentine.METHOD,
    fast.METHOD,
    aco.ACO,
    aco.ACO_PRIORITY,
    gd.GD,
    gd.GD_PRIORITY,
)}
NAMES = tuple(METHODS)
SECTIONS = tuple(sorted({m.section for m in METHODS.values() if m.section}))


def get(name: str) -> Method:
    """The method called ``name``; an unknown name lists the known ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise InputError(f"method must be one of {', '.join(NAMES)}, got {name!r}.") from None


def params_for(method: Method, cfg: Config, **overrides):
    """The method's typed parameters from its config table, then ``overrides`` where it has them."""
    from dataclasses import fields, replace

    p = cfg.section(method.section).dataclass(method.params) if method.section else method.params()
    known = {f.name for f in fields(p)}
    given = {k: v for k, v in overrides.items() if v is not None and k in known}
    return replace(p, **given) if given else p


def budget_for(method: Method, params, cfg: Config, time_limit_s: float | None = None,
               iterations: int | None = None) -> Budget:
    """The one budget of a run: ``--time-limit``, else the method's limit, else the solver's."""
    wall = time_limit_s
    if wall is None:
        wall = getattr(params, "time_limit_s", None)
    if wall is None and method.uses_solver:
        wall = cfg.solver.time_limit_s
    return Budget(wall, iterations)


def load_config(path: str | Path | None) -> Config:
    """Read a config file and check every method table in it (a typo fails whatever runs)."""
    from cppmodel.modeling.solvers import check_options

    cfg = read_config(path, SECTIONS)
    for m in METHODS.values():
        params_for(m, cfg)
    check_options(cfg.solver, cfg.path)
    return cfg


def describe() -> list[dict]:
    """Every method with its kind, targets, flags and parameters (``cppmodel methods --json``)."""
    return [m.describe() for m in METHODS.values()]
