"""Running one task on a worker: in a child process, killed at its time limit, its outcome a row.
"""

from __future__ import annotations

import functools
import multiprocessing as mp
import os
import signal
import socket
import sys
import threading
import tempfile
import time
import tomllib
import traceback
from pathlib import Path
from typing import Callable

from cppmodel.app.campaign.task import Task, library
from cppmodel.errors import InputError


def solve_task(task: Task, data: bytes) -> tuple[dict, dict]:
    """Solve one task with the library; return its result fields and its plan dict.

    The files the task names are the bytes it carries (``task.files``), written to a folder of
    the worker's own for the solve: what the client hashed, whether or not a folder is shared.
    """
    lib = library()
    with tempfile.TemporaryDirectory(prefix="cppmodel-task-") as tmp:
        d, config = _with_files(task, tomllib.loads(data.decode("utf-8")), Path(tmp))
        inst = lib.parse_instance(d, task.path).with_fleet(task.uavs, task.operators)
        result = lib.run(inst, task.method, lib.parse_config(config, task.config_name, lib.registry.SECTIONS),
                         seed=task.seed or 0)
        plan = lib.plan_dict(result)  # while the files are there: the area file's sha256 is of the bytes shipped
        shipped = {str(Path(w).resolve()): name for name, w in _where(task, Path(tmp)).items()}
    if plan.get("area_file") in shipped:  # named as the client knows it, not as the deleted copy
        from cppmodel.plans.planfile import with_checksum

        plan = with_checksum({**plan, "area_file": str(Path(shipped[plan["area_file"]]).resolve())})
    p = result.plan
    return ({"status": p.status, "makespan_min": p.makespan_min, "bound_min": p.bound_min, "gap": p.gap,
             "solve_seconds": p.solve_seconds, "message": p.message, "rows": result.graph.n_rows,
             "synthetic": inst.synthetic,
             "targets_first": bool(inst.targets) and lib.registry.get(task.method).targets != "ignore"}, plan)


def _where(task: Task, folder: Path) -> dict[str, str]:
    """Where under ``folder`` each file the task carries is written: {its name on the client: here}
    (each folder's files together: a Shapefile's sidecars stay beside it)."""
    where: dict[str, str] = {}
    groups: dict[str, Path] = {}
    for name, _ in task.files:
        p = Path(name)
        sub = groups.setdefault(str(p.parent), folder / str(len(groups)))
        where[name] = str(sub / p.name)
    return where


def _with_files(task: Task, d: dict, folder: Path) -> tuple[dict, dict]:
    """The instance dict and the config with the files they name written under ``folder``
    (:func:`_where`) and named there."""
    where = _where(task, folder)
    for name, blob in task.files:
        Path(where[name]).parent.mkdir(exist_ok=True)
        Path(where[name]).write_bytes(blob)
    area = d.get("area")
    if isinstance(area, dict) and isinstance(area.get("file"), str):
        f = str(Path(task.path).parent / area["file"])
        if f in where:
            d = {**d, "area": {**area, "file": where[f]}}
    def model(t):
        m = t.get("model") if isinstance(t, dict) else None
        return {**t, "model": where[str(Path(m))]} if isinstance(m, str) and str(Path(m)) in where else t
    config = {k: model(t) for k, t in task.config.items()}
    return d, config


def run_task(task: Task, data: bytes, timeout_s: float | None = None,
             solve: Callable[[Task, bytes], tuple[dict, dict]] = solve_task) -> dict:
    """Run ``solve(task, data)`` in a child process of this worker; return what happened.

    The child is killed after ``timeout_s`` seconds (status ``timeout``); one that dies
    without an answer gives ``killed``, one that raises ``error``. The dict holds the
    row's result fields, ``plan`` (a dict or None) and ``traceback``.
    """
    ctx = _context()
    code = _code()  # and, the first time, the forkserver started: its start-up is no task's time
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
            out = failure_row("timeout", f"no result within the time limit of {timeout_s:g} s; the task was killed")
        else:
            fields, plan, tb = result_r.recv()
            out = {**fields, "plan": plan, "traceback": tb}
    except EOFError:
        child.join()
        out = failure_row("killed", f"the task's process died ({_exit_text(child.exitcode)}) without a result: "
                                 "out of memory, or killed")
    finally:
        child.join()
        result_r.close()
        alive_w.close()
    return {**out, "wall_seconds": time.perf_counter() - t0, "host": socket.gethostname(), **code}


@functools.cache
def _code() -> dict:
    """This worker's cppmodel: version and code (:func:`~cppmodel.app.campaign.task.code_sha256`), once;
    and its forkserver started, the library preloaded (about a second), before any task's clock."""
    from importlib.metadata import version

    from cppmodel.app.campaign.task import code_sha256

    first = _context().Process(target=_nothing, name="cppmodel-warm-up")
    first.start()
    first.join()
    return {"cppmodel_version": version("cppmodel"), "code_sha256": code_sha256()[:16]}


def _nothing() -> None:
    pass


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
        fields, plan, tb = {"status": "error", "message": one_line(exc)}, None, traceback.format_exc()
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


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if isinstance(exc, InputError) else f"{type(exc).__name__}: {text}"


def _exit_text(code: int | None) -> str:
    return signal.Signals(-code).name if code is not None and -code in signal.valid_signals() else f"exit status {code}"


def failure_row(status: str, message: str) -> dict:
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


def worker_problem() -> str | None:
    """Why this worker cannot run tasks (None: it can)."""
    return "it is a daemon process, which may not start a task's child" if mp.current_process().daemon else None
