"""``cppmodel bench``: a grid file expanded into campaign tasks, and a campaign's report.

A grid has the format of ``instances/reproduce.toml`` (methods, seeds, baseline, fleets,
sweep, islands: :func:`cppmodel.app.grid.load_grid`) and three optional keys more, with
paths relative to the grid file::

    configs = ["../configs/highs.toml", "../configs/cbc.toml"]  # every task under each
    [params.gd]                       # one method's own parameters (its config table)
    restarts = 5
    [[families]]                      # generated instances, written to DIR/instances/
    name = "convex"                   # instance names: convex-r06-s1 (6 rows, seed 1)
    generator = "convex"              # random convex polygons (:class:`ConvexFamily`)
    sizes = [4, 6, 8]                 # rows (N_l) of each instance
    seeds = [0, 1, 2]                 # one instance per size and seed
    vertices = 8                      # ... and any other field of ConvexFamily

Every island and generated instance runs with every fleet and method of the grid, each
stochastic method once per seed, under every config (default: cppmodel's defaults);
methods that need targets run only where there are some, as in ``reproduce``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from cppmodel.app.campaign.families import GENERATORS, toml_doc
from cppmodel.app.campaign.task import Task, library
from cppmodel.errors import InputError


GRID_KEYS = ("methods", "seeds", "baseline", "fleets", "sweep", "islands")


BENCH_KEYS = ("configs", "params", "families")


def expand_grid(path: str | Path, out_dir: str | Path | None = None, *, config: str | Path | None = None,
                seeds: list[int] | None = None) -> list[Task]:
    """The tasks of a grid file, in the order of their results.

    Parameters
    ----------
    path : path
        The grid (see the module docstring).
    out_dir : path, optional
        The campaign folder: ``[[families]]`` write their instances to ``out_dir/instances/``.
    config, seeds : path, list of int, optional
        One config file for every task, and the seeds of the stochastic methods,
        instead of the grid's ``configs`` and ``seeds``.
    """
    lib = library()
    path = Path(path)
    data = lib.read_toml(path, "grid")
    g = lib.Table(data, str(path)).only(GRID_KEYS + BENCH_KEYS)
    configs, params = _configs(path, g, config), _params(g)
    most = max(lib.parse_config(d, name, lib.registry.SECTIONS).limits.max_rows for name, d in configs)
    grid = _load_grid(path, data, _families(g, out_dir, most))
    tasks = []
    for isl in grid["islands"]:
        inst = _instance(path, isl)
        has_targets = bool(inst.targets)
        for (u, o), methods in grid["fleets"].items():
            try:
                inst.with_fleet(u, o)
            except InputError as exc:
                raise InputError(f"{path}: the fleet of {u} UAVs and {o} operators (fleets or sweep) does not fit "
                                 f"island {isl['name']!r}: {exc}") from None
            for m in (lib.registry.get(m) for m in methods):
                if m.needs_targets and not has_targets:
                    continue
                for s in ((grid["seeds"] if seeds is None else seeds) if m.stochastic else [None]):
                    tasks += [Task(str(isl["instance"]), m.name, u, o, s, _merge(d, params.get(m.name, {})), name,
                                   isl["name"], str(isl["instance_key"]), isl.get("family", ""))
                              for name, d in configs]
    if not tasks:
        raise InputError(f"{path}: the grid gives no task: it needs [[fleets]] (or a sweep) and a method that "
                         "fits its instances (those that need targets run only where there are some).")
    files = {f.stem: f for f in _config_files(path, g, config)}
    for name, d in configs:  # a named solver is checked before any work
        if any(t.config_name == name and lib.registry.get(t.method).uses_solver for t in tasks):
            cfg = lib.parse_config(d, name, lib.registry.SECTIONS)
            lib.check_solver(cfg.solver, f"solver.name in {files.get(name, name)}")
    return tasks


def _instance(path: Path, isl: dict):
    """An island's instance, read; a generated one it refuses is blamed on its family in the grid."""
    try:
        return library().load_instance(isl["instance"])
    except InputError as exc:
        if not isl.get("family"):
            raise
        raise InputError(f"{path}: family {isl['family']!r} generates {isl['name']}, which cannot be planned "
                         f"(try smaller sizes, or another footprint_m): {exc}") from None


def _configs(path: Path, g, config: str | Path | None) -> list[tuple[str, dict]]:
    """(name, dict) of each config file, checked now so that a typo fails before any work."""
    lib = library()
    files = _config_files(path, g, config)
    if len({f.stem for f in files}) < len(files):
        raise g.fail("configs", "must name files of distinct names (a name is the results' config column)")
    out = [(f.stem, lib.with_model_paths(lib.read_toml(f, "config"), f.parent)) for f in files] or [("default", {})]
    for (_, d), f in zip(out, files):
        cfg = lib.parse_config(d, str(f), lib.registry.SECTIONS)
        for m in lib.registry.METHODS.values():
            lib.registry.params_for(m, cfg)
    return out


def _config_files(path: Path, g, config: str | Path | None) -> list[Path]:
    """The config files: ``--config``, else the grid's ``configs`` (relative to the grid file)."""
    files = [Path(config)] if config is not None else g.get("configs", [])
    if not isinstance(files, list) or not all(isinstance(f, (str, Path)) for f in files):
        raise g.fail("configs", "must be a list of config file names")
    return [f if isinstance(f, Path) else path.parent / f for f in files]


def _params(g) -> dict[str, dict]:
    """``[params.METHOD]``: that method's config table, as ``{method: {section: table}}``."""
    lib = library()
    p = g.sub("params")
    out = {}
    for m in (p.data if p is not None else {}):
        meth = lib.registry.METHODS.get(m)
        if meth is None or meth.section is None:
            raise p.fail(m, f"is not a method with parameters; allowed: "
                            f"{', '.join(k for k, v in lib.registry.METHODS.items() if v.section)}")
        p.sub(m).dataclass(meth.params)  # checks the keys and their types
        out[m] = {meth.section: dict(p.data[m])}
    return out


def _merge(a: dict, b: dict) -> dict:
    """Config ``b`` over config ``a``, table by table."""
    return {**a, **{k: {**a[k], **v} if isinstance(a.get(k), dict) else v for k, v in b.items()}}


def _families(g, out_dir: str | Path | None, max_rows: int) -> list[dict]:
    """Write every ``[[families]]`` instance into ``out_dir/instances/``; return them as islands.
    ``max_rows``: the most rows a task may have under the grid's configs (``[limits] max_rows``)."""
    lib = library()
    islands, names, todo = [], set(), []
    for f in g.tables("families", " with name, generator, sizes and seeds"):
        name = f.string("name", "")
        if name in names or not name.replace("-", "").replace("_", "").isalnum():
            raise f.fail("name", "must be a distinct name of letters, digits, '-' and '_'")
        names.add(name)
        gen = GENERATORS[f.string("generator", "convex", choices=GENERATORS)]
        sizes, seeds = f.get("sizes"), f.get("seeds", [0])
        for key, v, lo in (("sizes", sizes, 1), ("seeds", seeds, 0)):
            if not isinstance(v, list) or not v or any(isinstance(x, bool) or not isinstance(x, int) or x < lo for x in v):
                raise f.fail(key, f"must be a non-empty list of integers >= {lo}")
        if max(sizes) > max_rows:
            raise f.fail("sizes", f"must be at most {max_rows:,} rows ([limits] max_rows of the configs), "
                                  f"got {max(sizes):,}")
        fam = lib.Table({k: v for k, v in f.data.items() if k not in ("name", "generator", "sizes", "seeds")},
                        f.path, f.prefix).dataclass(gen)
        if out_dir is None:
            raise f.fail("name", "generates instances, which need a campaign folder (--out DIR)")
        todo.append((name, fam, sizes, seeds))
    for name, fam, sizes, seeds in todo:  # every family checked first: a bad one writes nothing
        for size in sizes:
            for seed in seeds:
                stem = f"{name}-r{size:02d}-s{seed}"
                p = lib.write_text(Path(out_dir) / "instances" / f"{stem}.toml", fam.instance(stem, size, seed))
                islands.append({"name": stem, "instance": str(p.resolve()), "family": name,
                                "label": f"instances/{stem}.toml"})
    return islands


def _load_grid(path: Path, data: dict, families: list[dict]) -> dict:
    """``load_grid`` of the grid's own keys (a temporary copy), the generated instances as islands."""
    lib = library()
    if set(data) <= set(GRID_KEYS):
        return lib.load_grid(path, None)  # a campaign runs the methods it names: no default baseline
    own = data.get("islands", [])
    islands = own if not isinstance(own, list) else [  # not a list: load_grid says what it must be
        {**t, "instance": str(path.resolve().parent / t["instance"])}
        if isinstance(t, dict) and isinstance(t.get("instance"), str) else t for t in own
    ] + [{"name": f["name"], "instance": f["instance"]} for f in families]
    sub = {**{k: v for k, v in data.items() if k in GRID_KEYS}, "islands": islands}
    with tempfile.TemporaryDirectory(prefix="cppmodel-grid-") as tmp:
        p = Path(tmp) / path.name
        p.write_text(toml_doc(sub), encoding="utf-8")
        try:
            grid = lib.load_grid(p, None)
        except InputError as exc:  # its message names the grid the user wrote
            raise InputError(str(exc).replace(str(p), str(path))) from None
    for isl, t in zip(grid["islands"], own):
        isl.update(instance_key=t["instance"], base=path.parent)
    for isl, f in zip(grid["islands"][len(own):], families):
        isl.update(instance_key=f["label"], family=f["family"])
    return grid
