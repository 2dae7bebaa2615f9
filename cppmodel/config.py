"""The solve configuration: which solver, its options, and each method's parameters.

A config is a TOML file; every key is optional (the defaults are below and in
``configs/default.toml``)::

    [solver]                 # the MILP solver for --method milp and priority
    name = "highs"           # HiGHS through highspy; or any solver Pyomo knows: cbc, glpk, gurobi, ...
    time_limit_s = 60.0
    mip_gap = 1e-6           # relative gap at which the solver may stop
    threads = 1
    [solver.options]         # passed to the solver as they are
    presolve = "on"

    [milp]
    warm_start = false       # start the as-written model from the exact plan (HiGHS only)
    [exact]
    max_rows = 14            # the DP's memory grows as 3^R
    [priority]
    target_rule = "footprint" # or "paper"; overrides the instance's options.target_rule
    max_targets_per_uav = 3
    [aco]                    # see cppmodel/aco.py
    [gd]                     # see cppmodel/gd.py
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from cppmodel.errors import InputError
from cppmodel.instance import TARGET_RULES, read_toml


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
class Config:
    """Everything a solve may be configured with."""

    solver: SolverConfig = field(default_factory=SolverConfig)
    milp_warm_start: bool = False
    exact_max_rows: int = 14
    target_rule: str | None = None
    max_targets_per_uav: int | None = 3
    aco: dict = field(default_factory=dict)
    gd: dict = field(default_factory=dict)
    path: str = "<defaults>"

    def with_solver(self, name: str | None = None, time_limit_s: float | None = None) -> "Config":
        """This config with the ``--solver`` / ``--time-limit`` flags applied."""
        from dataclasses import replace

        s = self.solver
        if name is not None:
            s = replace(s, name=name)
        aco, gd = self.aco, self.gd
        if time_limit_s is not None:
            if not time_limit_s > 0 or time_limit_s == float("inf"):
                raise InputError(f"--time-limit must be a positive number of seconds, got {time_limit_s}.")
            s = replace(s, time_limit_s=float(time_limit_s))
            aco = {**aco, "time_limit_s": float(time_limit_s)}  # the flag limits every method
            gd = {**gd, "time_limit_s": float(time_limit_s)}
        return replace(self, solver=s, aco=aco, gd=gd)


def _check_keys(path: str, table: dict, prefix: str, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            raise InputError(f"{path}: config key '{prefix}{key}' is not known; allowed: {', '.join(sorted(allowed))}.")


def _num(path, table, key, prefix, default, *, integer=False, lo=0.0, strict=True):
    if key not in table:
        return default
    v = table[key]
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or (v <= lo if strict else v < lo):
        kind = "an integer" if integer else "a number"
        raise InputError(f"{path}: config key '{prefix}{key}' must be {kind} {'>' if strict else '>='} {lo:g}, got {v!r}.")
    return v


def parse_config(data: dict, path: str = "<config>") -> Config:
    """Validate the dict form of a config file."""
    _check_keys(path, data, "", {"solver", "milp", "exact", "priority", "aco", "gd"})
    for key in data:
        if not isinstance(data[key], dict):
            raise InputError(f"{path}: config key '{key}' must be a table [{key}].")
    s = data.get("solver", {})
    _check_keys(path, s, "solver.", {"name", "time_limit_s", "mip_gap", "threads", "options", "tee"})
    name = s.get("name", "highs")
    if not isinstance(name, str) or not name:
        raise InputError(f"{path}: config key 'solver.name' must be a solver name such as \"highs\".")
    opts = s.get("options", {})
    if not isinstance(opts, dict):
        raise InputError(f"{path}: config key 'solver.options' must be a table of solver options.")
    solver = SolverConfig(
        name=name,
        time_limit_s=float(_num(path, s, "time_limit_s", "solver.", 60.0)),
        mip_gap=_gap(path, s),
        threads=int(_num(path, s, "threads", "solver.", 1, integer=True)),
        options=dict(opts),
        tee=bool(s.get("tee", False)),
    )
    milp = data.get("milp", {})
    _check_keys(path, milp, "milp.", {"warm_start"})
    warm = milp.get("warm_start", False)
    if not isinstance(warm, bool):
        raise InputError(f"{path}: config key 'milp.warm_start' must be true or false.")
    ex = data.get("exact", {})
    _check_keys(path, ex, "exact.", {"max_rows"})
    max_rows = int(_num(path, ex, "max_rows", "exact.", 14, integer=True))
    pr = data.get("priority", {})
    _check_keys(path, pr, "priority.", {"target_rule", "max_targets_per_uav"})
    rule = pr.get("target_rule")
    if rule is not None and rule not in TARGET_RULES:
        raise InputError(f"{path}: config key 'priority.target_rule' must be one of {', '.join(TARGET_RULES)}, got {rule!r}.")
    mtu = int(_num(path, pr, "max_targets_per_uav", "priority.", 3, integer=True))
    aco, gd = dict(data.get("aco", {})), dict(data.get("gd", {}))
    _check_method_params(path, aco, gd)
    return Config(solver, warm, max_rows, rule, mtu, aco, gd, path)


def _gap(path: str, s: dict) -> float:
    v = _num(path, s, "mip_gap", "solver.", 1e-6, strict=False)
    if v >= 1:
        raise InputError(f"{path}: config key 'solver.mip_gap' is a relative gap in [0, 1), got {v!r}.")
    return float(v)


def _check_method_params(path: str, aco: dict, gd: dict) -> None:
    """Check [aco] and [gd] now, so a typo fails whatever method runs."""
    from cppmodel.aco import AcoParams
    from cppmodel.gd import GdParams

    try:
        AcoParams.from_dict(aco)
        GdParams.from_dict(gd)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def load_config(path: str | Path | None) -> Config:
    """Load a config file; ``None`` gives the defaults."""
    if path is None:
        return Config()
    return parse_config(read_toml(path, "config"), str(path))
