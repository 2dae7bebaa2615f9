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

import json
import logging
import os
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import asdict, replace
from importlib.metadata import version
from pathlib import Path
from typing import Any, Callable, Iterator

import pandas as pd

from cppmodel.app.campaign.task import (COLUMNS, FAILED, Task, code_sha256, contents, library, named_paths,
                                        task_key)
from cppmodel.app.campaign.worker import failure_row, one_line, worker_problem, run_task
from cppmodel.errors import InputError


CLUSTER_CONFIG = {"distributed.scheduler.allowed-failures": 1, "distributed.scheduler.worker-saturation": 1.0,
                  "distributed.worker.daemon": False}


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
    check_flags(workers, timeout_s, retry)
    out = Path(out_dir)
    with _only_client(out):
        return _campaign(tasks, out, workers, scheduler, quiet, timeout_s, retry, runner)


def check_flags(workers: int | None, timeout_s: float | None, retry: tuple[str, ...]) -> None:
    """``--workers``, ``--timeout`` and ``--retry`` checked, in one sentence each (before any work)."""
    if timeout_s is not None and not 0 < timeout_s < float("inf"):
        raise InputError(f"--timeout must be a positive number of seconds, got {timeout_s}.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers must be a positive integer, got {workers!r}.")
    if not set(retry) <= set(FAILED):
        raise InputError(f"--retry takes statuses from {', '.join(FAILED)}, got {', '.join(retry)}.")


@contextmanager
def _only_client(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` while the campaign runs: a second client on the same folder is refused in one
    sentence (both would run every task). The lock is the kernel's (``flock``): a client killed,
    even by SIGKILL, leaves none behind. Without ``fcntl`` (Windows) nothing is locked."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "a+", encoding="utf-8") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            who = f.read().strip()
            raise InputError(f"{out}: another client runs this campaign now{f' (process {who})' if who else ''}; "
                             "wait for it to end, or stop it, then run this command again (it resumes).") from None
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        try:
            yield
        finally:
            if created and [q.name for q in out.iterdir()] == [".lock"]:  # nothing ran: no folder left behind
                (out / ".lock").unlink()
                out.rmdir()
            fcntl.flock(f, fcntl.LOCK_UN)


def _campaign(tasks: list[Task], out: Path, workers: int | None, scheduler: str | None, quiet: bool,
              timeout_s: float | None, retry: tuple[str, ...], runner: Callable[..., dict]) -> pd.DataFrame:
    blobs = {p: _read(p) for p in dict.fromkeys(t.path for t in tasks)}
    keyed = {}
    for t in tasks:
        keyed.setdefault(task_key(t, blobs[t.path]), t)
    todo = [(k, t) for k, t in keyed.items() if not _done(out / "tasks" / f"{k}.json", retry)]
    manifest = lambda: library().write_json(out / "campaign.json", {"cppmodel": version("cppmodel"),  # noqa: E731
                                                                    "code_sha256": code_sha256(),
                                                                    "keys": list(keyed)})
    say = (lambda line: None) if quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    say(f"campaign: {len(keyed)} tasks, {len(keyed) - len(todo)} done already, {len(todo)} to run")
    t0, lost = time.perf_counter(), 0
    if not todo:
        manifest()
    else:
        with _client(workers, scheduler) as client:  # a scheduler that does not answer leaves no folder behind
            manifest()
            lost = _run(client, todo, blobs, out, timeout_s, runner, say, len(keyed))
    frame = assemble(out)
    failed = frame.status[frame.status.isin(FAILED)].value_counts().to_dict()
    note = (f"; {lost} lost by the cluster: run again to resume" if lost else "") + (
        f"; failed: {failed} (--retry STATUS runs them again)" if failed else "")
    say(f"{len(todo) - lost} tasks run in {time.perf_counter() - t0:.1f} s{note}; results in {out / 'results.csv'}")
    frame.attrs["lost"] = lost  # the tasks the cluster lost (not in the frame): run again to resume
    return frame


def _done(task_file: Path, retry: tuple[str, ...]) -> bool:
    if not task_file.is_file():
        return False
    return not retry or _task_row(task_file)["status"] not in retry


def _task_row(task_file: Path) -> dict:
    """The row of a finished task's file; a file that is not one (cut short, edited) in one sentence."""
    row = _json_part(task_file, "row", lambda r: isinstance(r, dict) and "status" in r)
    if row is None:
        raise InputError(f"{task_file}: not a finished task's file (its JSON is cut short or has no row); delete "
                         "it and run the campaign again to redo that task.")
    return row


def _json_part(path: Path, key: str, ok: Callable[[Any], bool]) -> Any:
    """``key`` of a JSON file's object if ``ok`` takes it; None for a file cut short, edited or unreadable."""
    try:
        part = json.loads(path.read_text(encoding="utf-8"))[key]
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return None
    return part if ok(part) else None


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
            # no dashboard; the scheduler's HTTP routes (health, metrics) on a free local port, not on
            # 8787, which a second campaign (or the user's own cluster) would find taken, and warn
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                              scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster, \
                    Client(cluster) as client:
                client.register_plugin(_own_worker(), name="cppmodel-own-worker")
                yield client
            return
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there ({exc}); "
                             "start one with 'dask scheduler'.") from None
        with client:  # tasks wait for workers to join; those already there must be able to run them
            for worker, why in client.run(worker_problem).items():
                if why:
                    raise InputError(f"--scheduler {scheduler}: worker {worker} cannot run tasks: {why}; start "
                                     "workers with DASK_DISTRIBUTED__WORKER__DAEMON=False in their environment.")
            yield client


def _own_worker() -> Any:
    from distributed.diagnostics.plugin import WorkerPlugin

    class OwnWorker(WorkerPlugin):
        """On a worker of the campaign's own LocalCluster: Ctrl-C, which the terminal sends
        to every process of the job, is the client's to handle (it stops the cluster; the
        worker would print a traceback), and the cancellations of that stop are not
        warnings (the only warning of that logger: "should exclusively happen in
        Worker.close()", distributed's worker_state_machine)."""

        def setup(self, worker) -> None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)

    return OwnWorker()


def _run(client: Any, todo: list[tuple[str, Task]], blobs: dict[str, bytes], out: Path, timeout_s: float | None,
         runner: Callable[..., dict], say: Callable[[str], None], total: int) -> int:
    """Submit every task, write each as it finishes; return how many the cluster lost."""
    from dask.distributed import as_completed

    futures = {client.submit(runner, _shipped(t, blobs[t.path]), blobs[t.path], timeout_s, key=f"cppmodel-{k}",
                             pure=False): (k, t) for k, t in todo}
    n, lost = total - len(todo), 0
    for fut in as_completed(futures):
        (k, t), res = futures[fut], _outcome(fut)
        fut.release()
        if res is None:
            lost += 1
            continue
        _save(out, k, t, res, timeout_s)
        n, mk, wall = n + 1, res.get("makespan_min"), res.get("wall_seconds")
        why = f"  {res.get('message')}" if res["status"] in FAILED else ""
        say(f"[{n}/{total}] {t.name}, {t.uavs} UAVs/{t.operators} op: {t.method:<15} {res['status']:<9} "
            f"{'-' if mk is None else f'{mk:.4f}':>9} min ({'-' if wall is None else f'{wall:.2f}'} s){why}")
    return lost


def _shipped(task: Task, data: bytes) -> Task:
    """The task with the bytes of the files it names (:func:`~cppmodel.app.campaign.task.named_paths`),
    for a worker that shares no folder with the client; one not there is left to the task to report."""
    found = ((str(p), contents(p)) for p in named_paths(task, data))
    return replace(task, files=tuple((name, got[0]) for name, got in found if got is not None))


def _outcome(fut: Any) -> dict | None:
    """A finished future's result dict, a failure's, or None if the cluster lost the task."""
    from dask.distributed import KilledWorker

    if fut.status in ("cancelled", "lost"):
        return None
    try:
        return fut.result()
    except KilledWorker:
        return failure_row("killed", "the task's worker died running it, on each try (out of memory, or "
                                  "killed); dask gave up on it")
    except Exception as exc:  # noqa: BLE001 - e.g. a runner that raised
        return {**failure_row("error", one_line(exc)), "traceback": "".join(traceback.format_exception(exc))}


def _save(out: Path, key: str, task: Task, res: dict, timeout_s: float | None = None) -> None:
    """Write a finished task: its plan, then its row (the file that marks it done)."""
    lib = library()
    if res.get("plan") is not None:
        lib.write_json(out / "plans" / f"{key}.json", res["plan"])
    section = lib.registry.get(task.method).section
    own = task.config.get(section) if section else None
    finished = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    row = {**{c: res.get(c) for c in COLUMNS}, "instance": task.name or Path(task.path).stem,
           "method": task.method, "uavs": task.uavs, "operators": task.operators, "seed": task.seed,
           "config": task.config_name, "family": task.family, "instance_file": task.label or task.path, "key": key,
           "params": json.dumps(own, sort_keys=True) if own else "", "timeout_s": timeout_s, "finished": finished}
    row.update({c: round(row[c], 4) for c in ("solve_seconds", "wall_seconds") if row[c] is not None})
    lib.write_json(out / "tasks" / f"{key}.json", {"key": key, "row": row, "task": asdict(task),
                                                   "traceback": res.get("traceback"), "finished": finished})


def assemble(out_dir: str | os.PathLike[str]) -> pd.DataFrame:
    """(Re)build ``out_dir/results.csv`` from the campaign's task files; return its rows.

    The rows follow ``campaign.json``, finished tasks only; without it, every task file counts.
    """
    out = Path(out_dir)
    manifest, tasks = out / "campaign.json", out / "tasks"
    if not manifest.is_file() and not tasks.is_dir():
        raise InputError(f"{out}: not a campaign folder (it has neither campaign.json nor tasks/).")
    keys = _manifest_keys(manifest) if manifest.is_file() else sorted(p.stem for p in tasks.glob("*.json"))
    rows = [_task_row(tasks / f"{k}.json") for k in keys if (tasks / f"{k}.json").is_file()]
    frame = pd.DataFrame(rows, columns=COLUMNS)  # a row of an older campaign lacks the newer columns: blank.astype({c: "Int64" for c in ("uavs", "operators", "seed", "rows")})
    library().write_csv(out / "results.csv", frame)
    return frame


def _manifest_keys(manifest: Path) -> list[str]:
    """The task keys of ``campaign.json``, in order; a file that is not one in one sentence."""
    keys = _json_part(manifest, "keys", lambda k: isinstance(k, list) and all(isinstance(x, str) for x in k))
    if keys is None:
        raise InputError(f"{manifest}: not a campaign's manifest (its JSON is cut short or has no list of keys); "
                         "delete it and run the campaign again (finished tasks are kept).")
    return keys


def read_plan(out_dir: str | os.PathLike[str], key: str) -> dict | None:
    """The plan dict of a finished task (None if it has none: it failed, or has not run)."""
    p = Path(out_dir) / "plans" / f"{key}.json"
    return json.loads(p.read_text(encoding="utf-8")) if p.is_file() else None
