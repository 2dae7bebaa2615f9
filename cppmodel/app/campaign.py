"""Benchmark campaigns on Dask: tasks in, one file per finished task, ``results.csv`` out.

A :class:`Task` is one solve; its key is the sha256 of what decides its result (the
instance file's bytes, method, config, fleet, seed and cppmodel version). A campaign
folder DIR holds ``campaign.json`` (its keys, in order), ``plans/<key>.json`` and
``tasks/<key>.json`` (a finished task's plan, then its row: the file that marks it
done), each written whole as the task ends, and ``results.csv``, assembled from the
rows (:func:`assemble`). A killed client or worker loses only the tasks in flight, and a
rerun on DIR runs only what is missing. Tasks run on a ``LocalCluster`` of
single-threaded worker processes or on a running scheduler; on its worker, each runs in
a child forked from a preloaded forkserver, which is killed at the time limit and
reports its peak memory. A task that raises, times out, dies or kills its worker (dask's
``KilledWorker``) becomes a row with status ``error``, ``timeout`` or ``killed``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import multiprocessing as mp
import os
import signal
import socket
import sys
import threading
import time
import tomllib
import traceback
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from importlib.metadata import version
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable, Iterator

import pandas as pd

from cppmodel.errors import InputError

FAILED = ("error", "timeout", "killed")
COLUMNS = ["instance", "method", "uavs", "operators", "seed", "config", "status", "makespan_min", "bound_min",
           "gap", "solve_seconds", "wall_seconds", "peak_mb", "host", "rows", "family", "instance_file",
           "synthetic", "key", "message"]
# A running cluster needs the same in its environment (DASK_DISTRIBUTED__...): a task that
# kills two workers is given up (KilledWorker); a worker holds one task at a time, so its
# death costs only that one; workers may start the child that runs each task.
CLUSTER_CONFIG = {"distributed.scheduler.allowed-failures": 1, "distributed.scheduler.worker-saturation": 1.0,
                  "distributed.worker.daemon": False}


@functools.cache
def library() -> SimpleNamespace:
    """Every import of the rest of cppmodel that campaigns use, in one place."""
    from cppmodel.app.grid import load_grid
    from cppmodel.app.io import write_csv, write_figure, write_json, write_text
    from cppmodel.app.report import plan_dict
    from cppmodel.area.reader import load_instance, parse_instance
    from cppmodel.config import parse_config
    from cppmodel.methods import registry
    from cppmodel.pipeline import run
    from cppmodel.solvers import check_solver
    from cppmodel.tables import Table, read_toml

    return SimpleNamespace(load_grid=load_grid, write_csv=write_csv, write_figure=write_figure, write_json=write_json,
                           write_text=write_text, plan_dict=plan_dict, load_instance=load_instance,
                           parse_instance=parse_instance, parse_config=parse_config, registry=registry, run=run,
                           check_solver=check_solver, Table=Table, read_toml=read_toml)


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


def task_key(task: Task, data: bytes) -> str:
    """The sha256 of what decides a task's result; ``data`` is its instance file's bytes."""
    spec = {"instance_sha256": hashlib.sha256(data).hexdigest(), "method": task.method, "config": task.config,
            "uavs": task.uavs, "operators": task.operators, "seed": task.seed, "cppmodel": version("cppmodel")}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode("utf-8")).hexdigest()


# ---------------------------------------------------------------- on a worker

def solve_task(task: Task, data: bytes) -> tuple[dict, dict]:
    """Solve one task with the library; return its result fields and its plan dict."""
    lib = library()
    inst = lib.parse_instance(tomllib.loads(data.decode("utf-8")), task.path).with_fleet(task.uavs, task.operators)
    result = lib.run(inst, task.method, lib.parse_config(task.config, task.config_name, lib.registry.SECTIONS),
                     seed=task.seed or 0)
    p = result.plan
    return ({"status": p.status, "makespan_min": p.makespan_min, "bound_min": p.bound_min, "gap": p.gap,
             "solve_seconds": p.solve_seconds, "message": p.message, "rows": result.graph.n_rows,
             "synthetic": inst.synthetic}, lib.plan_dict(result))


def run_task(task: Task, data: bytes, timeout_s: float | None = None,
             solve: Callable[[Task, bytes], tuple[dict, dict]] = solve_task) -> dict:
    """Run ``solve(task, data)`` in a child process of this worker; return what happened.

    The child is killed after ``timeout_s`` seconds (status ``timeout``); one that dies
    without an answer gives ``killed``, one that raises ``error``. The dict holds the
    row's result fields, ``plan`` (a dict or None) and ``traceback``.
    """
    ctx = _context()
    result_r, result_w = ctx.Pipe(duplex=False)
    alive_r, alive_w = ctx.Pipe(duplex=False)  # closes when this worker dies: the child then exits
    t0 = time.perf_counter()
    child = ctx.Process(target=_child, args=(solve, task, data, result_w, alive_r), name=f"cppmodel-{task.method}")
    child.start()
    result_w.close()
    alive_r.close()
    try:
        if not result_r.poll(timeout_s):
            _kill_group(child)
            out = _failure("timeout", f"no result within the time limit of {timeout_s:g} s; the task was killed")
        else:
            fields, plan, tb = result_r.recv()
            out = {**fields, "plan": plan, "traceback": tb}
    except EOFError:
        child.join()
        out = _failure("killed", f"the task's process died ({_exit_text(child.exitcode)}) without a result: "
                                 "out of memory, or killed")
    finally:
        child.join()
        result_r.close()
        alive_w.close()
    return {**out, "wall_seconds": time.perf_counter() - t0, "host": socket.gethostname()}


def _kill_group(child) -> None:
    """Kill a child and whatever it started (a solver executable): its process group."""
    try:
        os.killpg(child.pid, signal.SIGKILL)
    except (AttributeError, OSError):  # not on Unix, or the group is gone
        child.kill()


def _child(solve, task: Task, data: bytes, conn, alive) -> None:
    if hasattr(os, "setpgrp"):
        os.setpgrp()  # a group of its own, which a timeout or the worker's death ends whole
    threading.Thread(target=_exit_when_orphaned, args=(alive,), daemon=True).start()
    try:
        fields, plan = solve(task, data)
        tb = None
    except BaseException as exc:  # noqa: BLE001 - every failure of a task becomes its row
        fields, plan, tb = {"status": "error", "message": _one_line(exc)}, None, traceback.format_exc()
    conn.send(({**fields, "peak_mb": _peak_mb()}, plan, tb))
    conn.close()


def _peak_mb() -> float | None:
    """This process's peak resident memory in MB (the preloaded library included)."""
    try:
        import resource
    except ImportError:  # not on Unix
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux, bytes on macOS
    return round(peak / (2**20 if sys.platform == "darwin" else 1024), 1)


def _exit_when_orphaned(alive) -> None:
    try:
        alive.poll(None)  # returns when the worker's end closes
    finally:
        if hasattr(os, "killpg"):
            os.killpg(0, signal.SIGKILL)
        os._exit(70)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if isinstance(exc, InputError) else f"{type(exc).__name__}: {text}"


def _exit_text(code: int | None) -> str:
    return signal.Signals(-code).name if code is not None and -code in signal.valid_signals() else f"exit status {code}"


def _failure(status: str, message: str) -> dict:
    return {"status": status, "message": message, "plan": None, "traceback": None}


@functools.cache
def _context():
    """A forkserver with the library preloaded, so that a task's child starts in milliseconds."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    mods = {getattr(v, "__module__", None) or v.__name__ for v in vars(library()).values()}
    # a child runs its worker's main script again (multiprocessing's rule): `dask worker`'s is dask.__main__
    ctx.set_forkserver_preload(sorted(mods | {__name__, "pyomo.environ", "dask.__main__"}))
    return ctx


def _worker_problem() -> str | None:
    """Why this worker cannot run tasks (None: it can)."""
    return "it is a daemon process, which may not start a task's child" if mp.current_process().daemon else None


# ---------------------------------------------------------------- on the client

def run_campaign(tasks: list[Task], out_dir: str | os.PathLike[str], *, workers: int | None = None,
                 scheduler: str | None = None, quiet: bool = False, timeout_s: float | None = None,
                 retry: tuple[str, ...] = (), runner: Callable[..., dict] = run_task) -> pd.DataFrame:
    """Run the tasks not finished in ``out_dir`` yet; return the rows of its ``results.csv``.

    Parameters
    ----------
    tasks : list of Task
        The campaign, in the order of its results (a task given twice runs once).
    out_dir : path
        The campaign folder: created, or resumed.
    workers, scheduler : int or None, str or None
        Worker processes of a new LocalCluster (default: one per core), or instead the
        address of a running Dask scheduler (``tcp://host:8786``).
    quiet : bool
        No progress on stderr.
    timeout_s : float or None
        Wall seconds a task may take on its worker before it is killed.
    retry : tuple of str
        Run again the finished tasks of these statuses (of :data:`FAILED`).
    runner : callable
        ``runner(task, instance_bytes, timeout_s) -> dict``, on a worker (:func:`run_task`).
    """
    if timeout_s is not None and not 0 < timeout_s < float("inf"):
        raise InputError(f"--timeout must be a positive number of seconds, got {timeout_s}.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers must be a positive integer, got {workers!r}.")
    if not set(retry) <= set(FAILED):
        raise InputError(f"--retry takes statuses from {', '.join(FAILED)}, got {', '.join(retry)}.")
    out = Path(out_dir)
    blobs = {p: _read(p) for p in dict.fromkeys(t.path for t in tasks)}
    keyed = {}
    for t in tasks:
        keyed.setdefault(task_key(t, blobs[t.path]), t)
    todo = [(k, t) for k, t in keyed.items() if not _done(out / "tasks" / f"{k}.json", retry)]
    library().write_json(out / "campaign.json", {"cppmodel": version("cppmodel"), "keys": list(keyed)})
    say = (lambda line: None) if quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    say(f"campaign: {len(keyed)} tasks, {len(keyed) - len(todo)} done already, {len(todo)} to run")
    t0, lost = time.perf_counter(), 0
    if todo:
        with _client(workers, scheduler) as client:
            lost = _run(client, todo, blobs, out, timeout_s, runner, say, len(keyed))
    frame = assemble(out)
    failed = frame.status[frame.status.isin(FAILED)].value_counts().to_dict()
    note = (f"; {lost} lost by the cluster: run again to resume" if lost else "") + (
        f"; failed: {failed} (--retry STATUS runs them again)" if failed else "")
    say(f"{len(todo) - lost} tasks run in {time.perf_counter() - t0:.1f} s{note}; results in {out / 'results.csv'}")
    return frame


def _done(task_file: Path, retry: tuple[str, ...]) -> bool:
    if not task_file.is_file():
        return False
    return not retry or json.loads(task_file.read_text(encoding="utf-8"))["row"]["status"] not in retry


def _read(path: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the instance file ({exc.strerror}).") from None


@contextmanager
def _client(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    """A Dask client: of a new LocalCluster, or of the scheduler at ``scheduler``."""
    import dask
    from dask.distributed import Client, LocalCluster

    with dask.config.set(CLUSTER_CONFIG):
        if scheduler is None:
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                yield client
            return
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there ({exc}); "
                             "start one with 'dask scheduler'.") from None
        with client:  # tasks wait for workers to join; those already there must be able to run them
            for worker, why in client.run(_worker_problem).items():
                if why:
                    raise InputError(f"--scheduler {scheduler}: worker {worker} cannot run tasks: {why}; start "
                                     "workers with DASK_DISTRIBUTED__WORKER__DAEMON=False in their environment.")
            yield client


def _run(client: Any, todo: list[tuple[str, Task]], blobs: dict[str, bytes], out: Path, timeout_s: float | None,
         runner: Callable[..., dict], say: Callable[[str], None], total: int) -> int:
    """Submit every task, write each as it finishes; return how many the cluster lost."""
    from dask.distributed import as_completed

    futures = {client.submit(runner, t, blobs[t.path], timeout_s, key=f"cppmodel-{k}", pure=False): (k, t)
               for k, t in todo}
    n, lost = total - len(todo), 0
    for fut in as_completed(futures):
        (k, t), res = futures[fut], _outcome(fut)
        fut.release()
        if res is None:
            lost += 1
            continue
        _save(out, k, t, res)
        n, mk, wall = n + 1, res.get("makespan_min"), res.get("wall_seconds")
        why = f"  {res.get('message')}" if res["status"] in FAILED else ""
        say(f"[{n}/{total}] {t.name}, {t.uavs} UAVs/{t.operators} op: {t.method:<15} {res['status']:<9} "
            f"{'-' if mk is None else f'{mk:.4f}':>9} min ({'-' if wall is None else f'{wall:.2f}'} s){why}")
    return lost


def _outcome(fut: Any) -> dict | None:
    """A finished future's result dict, a failure's, or None if the cluster lost the task."""
    from dask.distributed import KilledWorker

    if fut.status in ("cancelled", "lost"):
        return None
    try:
        return fut.result()
    except KilledWorker:
        return _failure("killed", "the task's worker died running it, on each try (out of memory, or "
                                  "killed); dask gave up on it")
    except Exception as exc:  # noqa: BLE001 - e.g. a runner that raised
        return {**_failure("error", _one_line(exc)), "traceback": "".join(traceback.format_exception(exc))}


def _save(out: Path, key: str, task: Task, res: dict) -> None:
    """Write a finished task: its plan, then its row (the file that marks it done)."""
    lib = library()
    if res.get("plan") is not None:
        lib.write_json(out / "plans" / f"{key}.json", res["plan"])
    row = {**{c: res.get(c) for c in COLUMNS}, "instance": task.name or Path(task.path).stem,
           "method": task.method, "uavs": task.uavs, "operators": task.operators, "seed": task.seed,
           "config": task.config_name, "family": task.family, "instance_file": task.label or task.path, "key": key}
    row.update({c: round(row[c], 4) for c in ("solve_seconds", "wall_seconds") if row[c] is not None})
    lib.write_json(out / "tasks" / f"{key}.json", {"key": key, "row": row, "task": asdict(task),
                                                   "traceback": res.get("traceback"),
                                                   "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")})


def assemble(out_dir: str | os.PathLike[str]) -> pd.DataFrame:
    """(Re)build ``out_dir/results.csv`` from the campaign's task files; return its rows.

    The rows follow ``campaign.json``, finished tasks only; without it, every task file counts.
    """
    out = Path(out_dir)
    manifest, tasks = out / "campaign.json", out / "tasks"
    if not manifest.is_file() and not tasks.is_dir():
        raise InputError(f"{out}: not a campaign folder (it has neither campaign.json nor tasks/).")
    keys = (json.loads(manifest.read_text(encoding="utf-8"))["keys"] if manifest.is_file()
            else sorted(p.stem for p in tasks.glob("*.json")))
    rows = [json.loads((tasks / f"{k}.json").read_text(encoding="utf-8"))["row"]
            for k in keys if (tasks / f"{k}.json").is_file()]
    frame = pd.DataFrame(rows, columns=COLUMNS).astype({c: "Int64" for c in ("uavs", "operators", "seed", "rows")})
    library().write_csv(out / "results.csv", frame)
    return frame


def read_plan(out_dir: str | os.PathLike[str], key: str) -> dict | None:
    """The plan dict of a finished task (None if it has none: it failed, or has not run)."""
    p = Path(out_dir) / "plans" / f"{key}.json"
    return json.loads(p.read_text(encoding="utf-8")) if p.is_file() else None
