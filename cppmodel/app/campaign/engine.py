"""Benchmark campaigns on Dask: tasks in, one file per finished task, ``results.csv`` out.

A :class:`Task` is one solve; its key is the sha256 of what decides its result (the
instance file's bytes, method, config, fleet, seed, cppmodel's version and code). A campaign
folder DIR holds ``campaign.json`` (its keys, in order), ``plans/<key>.json`` and
``tasks/<key>.json`` (a finished task's plan, then its row: the file that marks it
done), each written whole as the task ends, and ``results.csv``, assembled from the
rows (:mod:`.folder`). A killed client or worker loses only the tasks in flight, and a
rerun on DIR runs only what is missing. Tasks run on a ``LocalCluster`` of
single-threaded worker processes or on a running scheduler; on its worker, each runs in
a child forked from a preloaded forkserver, which is killed at the time limit and
reports its peak memory. A task that raises, times out, dies or kills its worker (dask's
``KilledWorker``) becomes a row with status ``error``, ``timeout`` or ``killed``.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterator

import pandas as pd

from cppmodel.app.campaign.folder import assemble, done, one_client, save_task, write_manifest
from cppmodel.app.campaign.task import FAILED, Task, contents, named_paths, task_key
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
    with one_client(out):
        return _campaign(tasks, out, workers, scheduler, quiet, timeout_s, retry, runner)


def check_flags(workers: int | None, timeout_s: float | None, retry: tuple[str, ...]) -> None:
    """``--workers``, ``--timeout`` and ``--retry`` checked, in one sentence each (before any work)."""
    if timeout_s is not None and not 0 < timeout_s < float("inf"):
        raise InputError(f"--timeout must be a positive number of seconds, got {timeout_s}.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers must be a positive integer, got {workers!r}.")
    if not set(retry) <= set(FAILED):
        raise InputError(f"--retry takes statuses from {', '.join(FAILED)}, got {', '.join(retry)}.")


def _campaign(tasks: list[Task], out: Path, workers: int | None, scheduler: str | None, quiet: bool,
              timeout_s: float | None, retry: tuple[str, ...], runner: Callable[..., dict]) -> pd.DataFrame:
    blobs = {p: _read(p) for p in dict.fromkeys(t.path for t in tasks)}
    keyed = {}
    for t in tasks:
        keyed.setdefault(task_key(t, blobs[t.path]), t)
    todo = [(k, t) for k, t in keyed.items() if not done(out / "tasks" / f"{k}.json", retry)]
    manifest = lambda: write_manifest(out, list(keyed))  # noqa: E731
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
        Worker.close()", distributed's worker_state_machine); nor is a heartbeat that finds
        the scheduler gone as the client stops the cluster (Ctrl-C, SIGTERM) an error with
        a traceback: the client's own scheduler goes only when the client does."""

        def setup(self, worker) -> None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)
            logging.getLogger("distributed.worker").addFilter(_no_heartbeat_failure)

    return OwnWorker()


def _no_heartbeat_failure(record: logging.LogRecord) -> bool:
    return "Failed to communicate with scheduler during heartbeat" not in record.getMessage()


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
        save_task(out, k, t, res, timeout_s)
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
