"""The campaign folder on disk: the task files, the manifest, ``results.csv``, the lock.

DIR holds ``campaign.json`` (the package's version and code, and the tasks' keys in order),
``plans/<key>.json`` and ``tasks/<key>.json`` (a finished task's plan, then its row: the
file that marks it done), each written whole, and ``results.csv``, assembled from the
rows. :mod:`.engine` runs the tasks and calls these; ``bench report`` reads them.
"""

from __future__ import annotations

import json
import os
import time
from contextlib import contextmanager
from dataclasses import asdict
from importlib.metadata import version
from pathlib import Path
from typing import Any, Callable, Iterator

import pandas as pd

from cppmodel.app.campaign.task import COLUMNS, Task, code_sha256, library
from cppmodel.errors import InputError


def write_manifest(out: Path, keys: list[str]) -> None:
    """``campaign.json``: the version and code that run the campaign, and its tasks' keys in order."""
    library().write_json(out / "campaign.json", {"cppmodel": version("cppmodel"), "code_sha256": code_sha256(),
                                                 "keys": keys})


@contextmanager
def one_client(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` while the campaign runs: a second client on the same folder is refused in one
    sentence (both would run every task). The lock is the kernel's (``flock``, on a local file
    system): a client killed, even by SIGKILL, leaves none behind. The lock held is checked to be
    the file at ``out/.lock`` (a folder deleted and made again under a running client is another
    lock), and the folder this call made is removed only while that still holds. Without
    ``fcntl`` (Windows) nothing is locked."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    lock = out / ".lock"
    with open(lock, "a+", encoding="utf-8") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            who = f.read().strip()
            raise InputError(f"{out}: another client runs this campaign now{f' (process {who})' if who else ''}; "
                             "wait for it to end, or stop it, then run this command again (it resumes).") from None
        if not _same_file(f, lock):
            raise InputError(f"{out}: the campaign folder was removed or replaced as this client started; run "
                             "the command again.")
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        try:
            yield
        finally:
            try:
                if created and _same_file(f, lock) and [q.name for q in out.iterdir()] == [".lock"]:
                    lock.unlink()  # nothing ran: no folder left behind
                    out.rmdir()
            except OSError:
                pass  # the folder changed under us: leave it as it is
            fcntl.flock(f, fcntl.LOCK_UN)


def _same_file(f, path: Path) -> bool:
    """Whether the open file ``f`` is the one at ``path`` now."""
    try:
        a, b = os.fstat(f.fileno()), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def done(task_file: Path, retry: tuple[str, ...]) -> bool:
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


def save_task(out: Path, key: str, task: Task, res: dict, timeout_s: float | None = None) -> None:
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
    frame = pd.DataFrame(rows, columns=COLUMNS)  # a row of an older campaign lacks the newer columns: blank
    frame = frame.astype({c: "Int64" for c in ("uavs", "operators", "seed", "rows")})  # integers, blanks kept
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
