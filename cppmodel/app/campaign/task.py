"""Campaign tasks: what one run is, and the content key that names its result.
"""

from __future__ import annotations

import functools
import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from types import SimpleNamespace


FAILED = ("error", "timeout", "killed")


REQUIRED_COLUMNS = ["instance", "method", "uavs", "operators", "seed", "config", "status", "makespan_min",
                    "bound_min", "gap", "solve_seconds", "wall_seconds", "peak_mb", "host", "rows", "family",
                    "instance_file", "synthetic", "key", "message"]  # every results.csv has these


COLUMNS = REQUIRED_COLUMNS + ["targets_first", "params", "timeout_s", "cppmodel_version", "code_sha256", "finished"]
"""results.csv's columns: the first 20 since campaigns began (``bench report`` reads a file of
those alone), then what a published table must say of each run: ``targets_first`` (whether
the run solved eqs 10-11, the targets first, or eqs 3-9: ``fast`` and ``auto`` do either, as
the instance has targets or not), ``params`` (the method's own config table as JSON, the
grid's ``[params.METHOD]`` included), ``timeout_s``, and the code that solved it: the package
version and :func:`code_sha256` (first 16 hex digits), as the worker that ran it found them."""


@functools.cache
def code_sha256() -> str:
    """The sha256 of cppmodel's own code: every ``.py`` file of the package and of its models
    (``cppmodel.models``, the top-level ``models/`` of a checkout), each by its path in them.

    Part of every task's key: the version stays 0.1.0 from commit to commit of a checkout,
    and a result of other code must not be served as this code's.
    """
    import importlib.util

    def where(pkg: str) -> list[Path]:
        spec = importlib.util.find_spec(pkg)
        return [Path(b).resolve() for b in (spec.submodule_search_locations or [])] if spec is not None else []

    models = where("cppmodel.models")  # inside the package in a wheel, beside it in a checkout: hashed once
    h = hashlib.sha256()
    for pkg, bases in (("cppmodel", where("cppmodel")), ("cppmodel.models", models)):
        for base in bases:
            for f in sorted(base.rglob("*.py")):
                rel = f.relative_to(base)
                if (pkg == "cppmodel" and any(f.resolve().is_relative_to(m) for m in models)) or \
                        any(part.startswith(".") for part in rel.parts) or not f.is_file():
                    continue  # the models' own entry; an editor's lock or backup file; a dangling link
                h.update(f"{pkg}/{rel.as_posix()}\0".encode("utf-8") + f.read_bytes() + b"\0")
    return h.hexdigest()


@functools.cache
def library() -> SimpleNamespace:
    """Every import of the rest of cppmodel that campaigns use, in one place."""
    from cppmodel.app.grid import load_grid
    from cppmodel.app.io import write_csv, write_figure, write_json, write_text
    from cppmodel.app.report import plan_dict
    from cppmodel.area.reader import load_instance, parse_instance
    from cppmodel.config import parse_config, with_model_paths
    from cppmodel.methods import registry
    from cppmodel.pipeline import run
    from cppmodel.modeling.solvers import check_solver
    from cppmodel.tables import Table, read_toml

    return SimpleNamespace(load_grid=load_grid, write_csv=write_csv, write_figure=write_figure, write_json=write_json,
                           write_text=write_text, plan_dict=plan_dict, load_instance=load_instance,
                           parse_instance=parse_instance, parse_config=parse_config, registry=registry, run=run,
                           check_solver=check_solver, Table=Table, read_toml=read_toml,
                           with_model_paths=with_model_paths)


@dataclass(frozen=True)
class Task:
    """One solve of a campaign.

    Attributes
    ----------
    path : str
        The instance file; the client reads it and its bytes travel with the task.
    method, uavs, operators, seed : str, int, int, int or None
        The method, the fleet, and the seed (None for a deterministic method).
    config : dict
        The solve config, in the dict form of a config file.
    config_name, name, label, family : str
        For the results: the config's name, the instance's name, its file as the grid
        names it, and its generated family ("" for none).
    files : tuple of (str, bytes)
        The files the instance and config name (:func:`named_paths`), read by the client as
        the task is sent: a worker needs no shared folder, and solves what the key hashed.
    """

    path: str
    method: str
    uavs: int
    operators: int
    seed: int | None = None
    config: dict = field(default_factory=dict, hash=False)
    config_name: str = "default"
    name: str = ""
    label: str = ""
    family: str = ""
    files: tuple = field(default=(), hash=False, repr=False)  # (path, bytes) of each named file, as shipped


def task_key(task: Task, data: bytes) -> str:
    """The sha256 of what decides a task's result; ``data`` is its instance file's bytes.

    Besides the instance's bytes, the method, the config (and its name: two configs of the
    same contents are two columns of results), the fleet, the seed, the version and the code
    (:func:`code_sha256`), it hashes the files they name (:func:`named_files`): an edited area
    or model file is a new task. Where the files lie is not hashed, only their names and
    contents: a campaign folder moved with its instances resumes.
    """
    config = {k: {**t, "model": Path(t["model"]).name} if _model_file(t) else t for k, t in task.config.items()}
    spec = {"instance_sha256": hashlib.sha256(data).hexdigest(), "method": task.method, "config": config,
            "config_name": task.config_name, "uavs": task.uavs, "operators": task.operators, "seed": task.seed,
            "cppmodel": version("cppmodel"), "code": code_sha256(), "files": named_files(task, data)}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode("utf-8")).hexdigest()


def _model_file(t) -> bool:
    return isinstance(t, dict) and isinstance(t.get("model"), str) and t["model"].endswith(".py")


def named_files(task: Task, data: bytes) -> list[list[str]]:
    """[name, sha256] of each file a task reads besides its instance (:func:`named_paths`, in their
    order; "missing" for one that is not there)."""
    out = []
    for p in named_paths(task, data):
        got = contents(p)
        out.append([p.name, "missing" if got is None else got[1]])
    return out


def contents(p: Path) -> tuple[bytes, str] | None:
    """A named file's bytes and sha256 (None if it is no file), read once however many tasks name it
    (until it changes: its size and time of change are part of the cache's key)."""
    try:
        st = p.stat()
    except OSError:
        return None
    return _contents(str(p.resolve()), st.st_mtime_ns, st.st_size) if p.is_file() else None


@functools.lru_cache(maxsize=64)
def _contents(path: str, mtime_ns: int, size: int) -> tuple[bytes, str]:
    data = Path(path).read_bytes()
    return data, hashlib.sha256(data).hexdigest()


def named_paths(task: Task, data: bytes) -> list[Path]:
    """The files a task reads besides its instance: the instance's ``[area] file`` (relative to the
    instance file; a Shapefile with its sidecars) and the model files its config names (``model =
    "....py"`` in any table; a config file's own are made absolute when it is read)."""
    names = []
    area_file = _area_file(data)
    if area_file is not None:
        f = Path(task.path).parent / area_file
        from cppmodel.area.vector import area_files

        names += area_files(f)
    names += [Path(t["model"]) for t in task.config.values() if _model_file(t)]
    return names


@functools.lru_cache(maxsize=256)
def _area_file(data: bytes) -> str | None:
    """An instance file's ``[area] file`` (parsed once per instance, not once per task)."""
    try:
        area = tomllib.loads(data.decode("utf-8")).get("area", {})
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None  # the task reports the bad instance itself
    return area["file"] if isinstance(area, dict) and isinstance(area.get("file"), str) else None
