"""The experiment grid of ``cppmodel reproduce`` (``instances/reproduce.toml``), read and checked.

A grid names islands (instance files, with the paper's printed experiments), fleets, a
sweep over fleet sizes, methods, seeds and the baseline of eq 12. Paths are relative to
the grid file.
"""

from __future__ import annotations

from pathlib import Path

from cppmodel.area.model import MAX_UAVS
from cppmodel.errors import InputError
from cppmodel.methods import registry
from cppmodel.methods.registry import NAMES
from cppmodel.tables import Table, read_toml

DEFAULT_GRID = "instances/reproduce.toml"


def default_grid() -> Path:
    """``instances/reproduce.toml`` here, or beside the package in a checkout."""
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):
        p = base / DEFAULT_GRID
        if p.is_file():
            return p
    raise InputError(f"no experiment grid found ({DEFAULT_GRID}): run reproduce from a cppmodel checkout, "
                     f"where the grid and the instances live, or give one with --grid FILE.")


def _methods(t: Table, key: str, default: list[str]) -> list[str]:
    value = t.get(key, default)
    unknown = [m for m in value if m not in NAMES] if isinstance(value, list) else []
    if not isinstance(value, list) or not value or unknown:
        got = f"{unknown[0]!r} is none" if unknown else f"got {value!r}"
        raise t.fail(key, f"must be a list of methods from {', '.join(NAMES)} ({got})")
    return list(value)


def _fleet(t: Table, key: str, uavs, operators) -> tuple[int, int]:
    ok = all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= MAX_UAVS for v in (uavs, operators))
    if not ok:
        raise t.fail(key, f"needs uavs and operators as integers from 1 to {MAX_UAVS:,}")
    return uavs, operators


def _runs(g: Table, methods: list[str]) -> list[tuple[int, int, list[str]]]:
    """(uavs, operators, methods) of the fleet list, then of the sweep."""
    runs = []
    for i, f in enumerate(g.tables("fleets", "")):
        f.only(("uavs", "operators"))
        runs.append((*_fleet(g, f"fleets[{i}]", f.get("uavs"), f.get("operators", 1)), methods))
    sw = g.sub("sweep")
    if sw is not None:
        sw.only(("uavs", "operators", "methods"))
        sm = _methods(sw, "methods", methods)
        us = sw.get("uavs", [])
        if not isinstance(us, list):
            raise sw.fail("uavs", "must be a list of UAV counts")
        runs += [(*_fleet(g, "sweep", u, sw.get("operators", 1)), sm) for u in us]
    return runs


def _island(path: Path, i: int, t: Table) -> dict:
    t.only(("name", "instance", "printed_instance", "printed"))
    if "instance" not in t or "name" not in t:
        raise InputError(f"{path}: key 'islands[{i}]' needs name and instance.")
    printed = []
    for j, pr in enumerate(t.tables("printed", "")):
        key = f"islands[{i}].printed[{j}]"
        pr.only(("experiment", "uavs", "operators", "method", "printed_min", "routes"))
        if "experiment" not in pr or isinstance(pr.get("printed_min"), bool) \
                or not isinstance(pr.get("printed_min"), (int, float)):
            raise InputError(f"{path}: key '{key}' needs experiment (a name) and printed_min (minutes).")
        if pr.get("method", "priority") not in NAMES:
            raise pr.fail("method", f"must be a method from {', '.join(NAMES)}")
        u, o = _fleet(t, f"printed[{j}]", pr.get("uavs"), pr.get("operators", 1))
        if "routes" in pr:
            _file(path, pr, "routes")
        printed.append({**pr.data, "uavs": u, "operators": o})
    if not isinstance(t.get("name"), str):
        raise t.fail("name", f"must be a string, got {t.get('name')!r}")
    inst = _file(path, t, "instance")
    pi = _file(path, t, "printed_instance") if "printed_instance" in t else None
    needy = [pr["experiment"] for pr in printed if registry.get(pr.get("method", "priority")).needs_targets]
    if needy:  # checked now, not after the other runs have written their files
        from cppmodel.area.reader import load_instance

        for key, f in (("instance", inst), ("printed_instance", pi)):
            if f is not None and not load_instance(f).targets:
                raise t.fail(key, f"has no [[targets]], which the printed experiment {needy[0]!r} needs "
                                  "(its method, priority by default, searches targets first)")
    return {"name": t.get("name"), "instance": inst, "instance_key": t.get("instance"),
            "printed_instance": pi, "printed": printed, "base": path.parent}


def _file(path: Path, t: Table, key: str) -> Path:
    """The file that key names, relative to the grid file; checked before any work starts."""
    v = t.get(key)
    if not isinstance(v, str) or not v:
        raise t.fail(key, f"must be a file name (a string), got {v!r}")
    f = path.parent / v
    if not f.is_file():
        raise t.fail(key, f"names {v!r}: no such file ({f})")
    return f


def load_grid(path: str | Path, default_baseline: str | None = "priority") -> dict:
    """Validate an experiment grid file.

    Returns a dict: ``fleets`` ({(uavs, operators): methods}, one run per fleet and
    method, the baseline first), ``seeds``, ``baseline``, ``islands`` and
    ``paper_fleets`` (the fleet list, without the sweep). A grid without ``baseline`` takes
    ``default_baseline`` (eq 12's T_0 of ``reproduce``); None adds no method of its own.
    """
    path = Path(path)
    g = Table(read_toml(path, "grid"), str(path)).only(("methods", "seeds", "baseline", "fleets", "sweep", "islands"))
    methods = _methods(g, "methods", ["priority", "coverage"])
    seeds = g.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                           for s in seeds):
        raise g.fail("seeds", "must be a non-empty list of non-negative integers")
    baseline = g.get("baseline", default_baseline)
    if baseline is not None and baseline not in NAMES:
        raise g.fail("baseline", f"must be a method from {', '.join(NAMES)}")
    runs = _runs(g, methods)
    sweep = g.sub("sweep")
    if "methods" in g and not g.tables("fleets", "") and sweep is not None and "methods" in sweep:
        raise g.fail("methods", "applies to [[fleets]], and the grid has none: [sweep] runs its own methods; "
                                "move these into sweep.methods, or add [[fleets]]")
    islands = g.get("islands")
    if not isinstance(islands, list) or not islands:
        raise g.fail("islands", "must list at least one [[islands]] table")
    isl = [_island(path, i, t) for i, t in enumerate(g.tables("islands", ""))]
    seen: dict[Path, int] = {}
    for i, one in enumerate(isl):
        j = seen.setdefault(Path(one["instance"]).resolve(), i)
        if j != i:  # the same runs twice over, which a campaign runs once: one name would vanish
            raise g.fail(f"islands[{i}]", f"names the instance file of islands[{j}] ({isl[j]['name']!r}) again; "
                                          "list each file once")
    merged: dict[tuple[int, int], list[str]] = {}
    for u, o, ms in runs:
        cur = merged.setdefault((u, o), [])
        cur += [m for m in ms if m not in cur]
    for ms in merged.values():
        if baseline is not None and baseline not in ms:
            ms.insert(0, baseline)
    n_fleets = len(g.tables("fleets", ""))
    return {"fleets": merged, "seeds": seeds, "baseline": baseline, "islands": isl,
            "paper_fleets": [(u, o) for u, o, _ in runs[:n_fleets]]}
