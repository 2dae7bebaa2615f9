"""Whole-or-nothing file output: write to a temporary file beside the target, then rename.

:func:`write_files` does so for a set of files (``solve``'s outputs, an export's missions):
every file is written beside its target first, and only when all are whole are they renamed
into place, so a failure (a full disk, a folder where a file should go) leaves the old set.
A write that fails is one sentence (:class:`~cppmodel.errors.InputError`), never a traceback.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any

from cppmodel.errors import InputError


def _umask_mode() -> int:
    """The mode an ordinary new file gets (mkstemp's are private, 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask & (stat.S_IRWXU | stat.S_IRWXG | stat.S_IRWXO)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (a reader sees the old file or the new one)."""
    return write_bytes(path, text.encode("utf-8"))


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return write_files([(path, data)])[0]


def write_files(files: list[tuple[str | os.PathLike[str], bytes]]) -> list[Path]:
    """Write every ``(path, data)`` whole, or none of them: each to a temporary file beside its
    target, then, once all are written, each renamed into place. Returns the paths."""
    paths = [Path(p) for p, _ in files]
    for p in paths:
        check_name(p)
        if p.is_dir():
            raise InputError(f"{p}: a folder of that name is in the way of this output file; move it "
                             "away or write elsewhere.")
    temps: list[str] = []
    try:
        for p, (_, data) in zip(paths, files):
            try:
                p.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(prefix=f".{p.name[:40]}.", suffix=".tmp", dir=p.parent)
                temps.append(tmp)
                with os.fdopen(fd, "wb") as fh:
                    fh.write(data)
                os.chmod(tmp, _umask_mode())
            except OSError as exc:
                kept = f"none of the {len(paths)} files of this output was changed" if len(paths) > 1 else \
                    "nothing was written"
                raise InputError(f"{p}: cannot write this file ({exc.strerror or exc}); {kept}.") from None
        for p, tmp in zip(paths, temps):
            try:
                os.replace(tmp, p)
            except OSError as exc:
                done = paths[:paths.index(p)]
                raise InputError(f"{p}: cannot put this file in place ({exc.strerror or exc}); "
                                 + (f"the {len(done)} before it in this output were replaced." if done else
                                    "nothing was changed.")) from None
    finally:
        for tmp in temps:
            Path(tmp).unlink(missing_ok=True)
    return paths


NAME_MAX = 255  # bytes in one file name, on every common file system


def check_name(path: str | os.PathLike[str]) -> Path:
    """``path`` if its file name fits the file system, else one sentence (before anything is written)."""
    path = Path(path)
    n = len(path.name.encode("utf-8"))
    if n > NAME_MAX:
        raise InputError(f"{path.name[:40]}...: this output file name has {n} bytes, more than the "
                         f"{NAME_MAX} a file system allows; give the instance a shorter name or file name.")
    return path


def json_bytes(obj: Any) -> bytes:
    """``obj`` as indented JSON, as every JSON output is written."""
    return (json.dumps(obj, indent=2) + "\n").encode("utf-8")


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return write_bytes(path, json_bytes(obj))


def csv_bytes(frame: Any) -> bytes:
    """A pandas DataFrame as CSV (no index), as every table is written."""
    return frame.to_csv(index=False).encode("utf-8")


def write_csv(path: str | os.PathLike[str], frame: Any) -> Path:
    """Write a pandas DataFrame as CSV (no index), atomically."""
    return write_bytes(path, csv_bytes(frame))


def figure_bytes(fig: Any, dpi: int = 120) -> bytes:
    """A matplotlib figure as PNG bytes."""
    import io as _io

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def write_figure(path: str | os.PathLike[str], fig: Any, dpi: int = 120) -> Path:
    """Save a matplotlib figure as PNG, atomically."""
    return write_bytes(path, figure_bytes(fig, dpi))


def _writable_ancestor(p: Path) -> Path:
    """The nearest existing folder at or above ``p``."""
    anc = p
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    return anc


def _probe(folder: Path, flag: str, path) -> None:
    """Fail unless a file can be created in ``folder`` (permissions, read-only file systems)."""
    if not folder.is_dir():
        raise InputError(f"{flag} {path}: {folder} is a file, not a folder; give another path.")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InputError(f"{flag} {path}: cannot write in {folder} ({exc.strerror or exc}); "
                         "give a folder you can write to.") from None


def check_output_dir(path, flag: str) -> Path:
    """An output folder that exists or can be made, and can be written: checked before any work."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{flag} {path}: a file of that name exists; give a folder.")
    _probe(_writable_ancestor(p), flag, path)
    return p


def check_output_file(path, flag: str) -> Path:
    """An output file whose folder can be written (not itself a folder): checked before any work."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{flag} {path}: is a folder; give a file name.")
    _probe(_writable_ancestor(p.parent if str(p.parent) else Path(".")), flag, path)
    return p
