"""The solve configuration: the MILP solver, the targets-first rule, and each method's table.

A config is a TOML file; every key is optional (defaults below and in
``configs/default.toml``)::

    [solver]                 # the MILP solver for --method milp and priority
    name = "highs"           # HiGHS through highspy; or any solver Pyomo knows: cbc, glpk, gurobi, ...
    time_limit_s = 60.0
    mip_gap = 1e-6           # relative gap at which the solver may stop
    threads = 1
    [solver.options]         # passed to the solver as they are (HiGHS: names checked)
    presolve = "on"

    [priority]
    target_rule = "footprint" # or "paper"; overrides the instance's options.target_rule
    max_targets_per_uav = 3

    [limits]
    max_rows = 20000         # refuse, in milliseconds, an area that would give more rows
    max_dense_mb = 2048      # refuse a method whose R x R matrices would need more
    flyable_sets = 60000     # battery swaps: the row sets one battery flies that are listed (else the
                             # flyable-set bound and the set partition give way); more: tighter, slower

    [exact] / [milp] / [aco] / [gd] / ...   # one table per method: `cppmodel methods`

This module reads the solver and the targets-first settings and keeps every other
table as it is; the method registry (:mod:`cppmodel.methods.registry`) hands each table
to its method, which builds its typed parameters from it. It imports no method.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from cppmodel.area.model import TARGET_RULES
from cppmodel.tables import Table, read_toml


@dataclass(frozen=True)
class SolverConfig:
    """A MILP solver and its options."""

    name: str = "highs"
    time_limit_s: float = 60.0
    mip_gap: float = 1e-6
    threads: int = 1
    options: dict = field(default_factory=dict)
    tee: bool = False


@dataclass(frozen=True)
class Limits:
    """The ``[limits]`` table: absurd sizes are refused in milliseconds, before any allocation."""

    max_rows: int = 20_000
    max_dense_mb: int = 2048
    flyable_sets: int = 60_000  # cppmodel.bounds.flysets.MAX_SETS

    def __post_init__(self) -> None:
        for name in ("max_rows", "max_dense_mb", "flyable_sets"):
            if getattr(self, name) < 1:
                raise ValueError(name, "must be at least 1")


@dataclass(frozen=True)
class Config:
    """Everything a solve may be configured with.

    ``sections`` holds each method's table as read (``{"aco": {"ants": 16}}``);
    :func:`cppmodel.methods.registry.params_for` turns one into typed parameters.
    """

    solver: SolverConfig = field(default_factory=SolverConfig)
    target_rule: str | None = None
    max_targets_per_uav: int | None = 3
    sections: dict = field(default_factory=dict)
    path: str = "<defaults>"
    limits: Limits = field(default_factory=Limits)

    def section(self, name: str) -> Table:
        """The table of one method, for messages naming this file."""
        return Table(self.sections.get(name, {}), self.path, f"{name}.", "config key")

    def with_solver_name(self, name: str | None) -> "Config":
        """This config with the ``--solver`` flag applied."""
        from dataclasses import replace

        return self if name is None else replace(self, solver=replace(self.solver, name=name))


def parse_config(data: dict, path: str = "<config>", sections: tuple[str, ...] = ()) -> Config:
    """Validate the dict form of a config file; ``sections`` are the methods' table names."""
    t = Table(data, path, label="config key").only({"solver", "priority", "limits", *sections})
    for key in data:
        if not isinstance(data[key], dict):
            raise t.fail(key, f"must be a table [{key}]")
    s = t.sub("solver") or Table({}, path, "solver.", "config key")
    s.only(("name", "time_limit_s", "mip_gap", "threads", "options", "tee"))
    name = s.string("name", "highs", what='a solver name such as "highs"')
    opts = s.get("options", {})
    if not isinstance(opts, dict):
        raise s.fail("options", "must be a table of solver options")
    for k, v in opts.items():
        if not isinstance(v, (bool, int, float, str)) or (isinstance(v, float) and not math.isfinite(v)):
            raise s.fail(f"options.{k}", f"must be a number, a string or true/false, got {v!r}")
    gap = s.number("mip_gap", lo=0.0, hi=1.0, hi_open=True, required=False, default=1e-6)
    solver = SolverConfig(name=name,
                          time_limit_s=s.number("time_limit_s", lo=0.0, lo_open=True, required=False, default=60.0),
                          mip_gap=gap, threads=s.integer("threads", required=False, default=1, hi=1024),
                          options=dict(opts), tee=s.boolean("tee"))
    pr = t.sub("priority") or Table({}, path, "priority.", "config key")
    pr.only(("target_rule", "max_targets_per_uav"))
    rule = pr.string("target_rule", None, choices=TARGET_RULES)
    mtu = pr.integer("max_targets_per_uav", required=False, default=3)
    limits = (t.sub("limits") or Table({}, path, "limits.", "config key")).dataclass(Limits)
    rest = {k: dict(v) for k, v in data.items() if k not in ("solver", "priority", "limits")}
    return Config(solver, rule, mtu, rest, path, limits)


def read_config(path: str | Path | None, sections: tuple[str, ...] = ()) -> Config:
    """Read a config file (``None``: the defaults); method tables are checked by the registry."""
    if path is None:
        return Config()
    return parse_config(with_model_paths(read_toml(path, "config"), Path(path).parent), str(path), sections)


def with_model_paths(data: dict, folder: Path) -> dict:
    """A config's dict with each relative model file (``model = "....py"`` in a method's table) made
    relative to ``folder``, the config file's, as an instance's ``[area] file`` is to its file."""
    def fixed(table):
        m = table.get("model") if isinstance(table, dict) else None
        if isinstance(m, str) and m.endswith(".py") and not Path(m).is_absolute():
            return {**table, "model": os.path.normpath(os.path.abspath(folder / m))}
        return table
    return {k: fixed(v) for k, v in data.items()}
