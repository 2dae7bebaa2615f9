"""One reader for every TOML (and JSON) table cppmodel takes: instances, configs, grids, plans.

Each check raises :class:`~cppmodel.errors.InputError` with one sentence that names the
file, the key and what is allowed -- ``"grid.toml: key 'fleets[0].uavs' must be an
integer >= 1, got 0."`` -- so that every command can exit with status 2 and no
traceback. A :class:`Table` is a dict seen from a file at a key prefix; ``sub`` descends.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any, Iterable

from cppmodel.errors import InputError

Point = tuple[float, float]
_NO = object()


def require_file(path: str | Path, what: str, expected: str) -> Path:
    """``path`` if it is a file; else one sentence: a folder, or ``no such <what> file``."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{path}: is a folder; {expected} is expected.")
    if not p.is_file():
        raise InputError(f"{path}: no such {what} file.")
    return p


def read_toml(path: str | Path, what: str = "instance") -> dict:
    """Read a TOML file or raise one clear :class:`InputError`."""
    p = require_file(path, what, f"a TOML {what} file")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file; a TOML {what} file is expected.") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc}).") from None


def toml_value(v, text=None) -> str:
    """A value as one line of TOML (booleans ``true``/``false``, arrays, inline tables); strings
    through ``text`` (default: TOML's double quotes)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return text(v) if text is not None else json.dumps(v, ensure_ascii=False)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x, text)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x, text) for x in v) + "]"
    return repr(v)


def toml_key(k: str) -> str:
    """A key as TOML writes it: bare where it may be, else quoted."""
    return k if k and all(c.isalnum() or c in "-_" for c in k) else json.dumps(k, ensure_ascii=False)


def _shown(v) -> str:
    """A value as the file wrote it (:func:`toml_value`), a string as Python quotes it."""
    return toml_value(v, repr)


class Table:
    """Typed, checked access to one table of a file.

    Parameters
    ----------
    data : dict
        The table.
    path : str
        The file, for messages.
    prefix : str
        The table's key path (``"fleet."``, ``"islands[0]."``), for messages.
    label : str
        What a key is called in messages (``"key"``, ``"config key"``).
    """

    def __init__(self, data: Any, path: str, prefix: str = "", label: str = "key") -> None:
        self.path, self.prefix, self.label = str(path), prefix, label
        if not isinstance(data, dict):
            where = prefix.rstrip(".") or "the file"
            raise InputError(f"{self.path}: {label} '{where}' must be a table.")
        self.data = data

    # ------------------------------------------------------------------ structure
    def fail(self, key: str, what: str) -> InputError:
        """The error for ``key`` of this table: ``"<file>: key '<prefix><key>' <what>."``."""
        return InputError(f"{self.path}: {self.label} '{self.prefix}{key}' {what}.")

    def only(self, allowed: Iterable[str]) -> "Table":
        """Refuse keys outside ``allowed`` (a typo names itself and what is allowed)."""
        allowed = sorted(allowed)
        for key in self.data:
            if key not in allowed:
                raise self.fail(key, f"is not known; allowed: {', '.join(allowed)}")
        return self

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def sub(self, key: str, *, required: bool = False, hint: str = "") -> "Table | None":
        """The table under ``key`` (None when absent and not required)."""
        if key not in self.data:
            if required:
                raise self.fail(key, f"is missing{hint or f' (a table [{self.prefix}{key}] is required)'}")
            return None
        return Table(self.data[key], self.path, f"{self.prefix}{key}.", self.label)

    def tables(self, key: str, what: str) -> list["Table"]:
        """An array of tables ``[[key]]`` (empty when absent)."""
        v = self.data.get(key, [])
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            raise self.fail(key, f"must be an array of tables [[{key}]]{what}")
        return [Table(x, self.path, f"{self.prefix}{key}[{i}].", self.label) for i, x in enumerate(v)]

    # ------------------------------------------------------------------ values
    def _value(self, key: str, required: bool, default: Any) -> Any:
        if key in self.data:
            return self.data[key]
        if required:
            raise self.fail(key, "is missing")
        return _NO if default is _NO else default

    def number(self, key: str, *, lo: float | None = None, hi: float | None = None,
               lo_open: bool = False, hi_open: bool = False, required: bool = True,
               default: float | None = None) -> float | None:
        """A finite number within the given bounds."""
        v = self._value(key, required, _NO)
        if v is _NO:
            return default
        return self.check_number(v, key, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open)

    def check_number(self, v: Any, key: str, *, lo: float | None = None, hi: float | None = None,
                     lo_open: bool = False, hi_open: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.fail(key, f"must be a number, got {_shown(v)}")
        v = float(v)
        if not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise self.fail(key, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and (v >= hi if hi_open else v > hi):
            raise self.fail(key, f"must be {'<' if hi_open else '<='} {hi:g}, got {v:g}")
        return v

    def integer(self, key: str, *, lo: int | None = 1, hi: int | None = None, required: bool = True,
                default: int | None = None) -> int | None:
        """An integer, at least ``lo`` (and at most ``hi``)."""
        v = self._value(key, required, _NO)
        if v is _NO:
            return default
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(key, f"must be an integer, got {_shown(v)}")
        if lo is not None and v < lo:
            raise self.fail(key, f"must be an integer >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(key, f"must be an integer <= {hi:,}, got {v:,}")
        return v

    def boolean(self, key: str, default: bool = False) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(key, "must be true or false")
        return v

    def string(self, key: str, default: str | None = None, *, choices: Iterable[str] | None = None,
               what: str = "a non-empty string") -> str | None:
        v = self.data.get(key, default)
        if v is None:
            return None
        choices = list(choices) if choices is not None else None
        if choices is not None and v not in choices:
            raise self.fail(key, f"must be one of {', '.join(choices)}, got {_shown(v)}")
        if not isinstance(v, str) or not v.strip():
            raise self.fail(key, f"must be {what}")
        return v

    def point(self, v: Any, key: str) -> Point:
        """``[x, y]`` of two finite numbers."""
        if (not isinstance(v, list) or len(v) != 2
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in v)):
            raise self.fail(key, f"must be a point [x, y] of two numbers, got {_shown(v)}")
        x, y = float(v[0]), float(v[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise self.fail(key, f"must have finite coordinates, got {_shown(v)}")
        return (x, y)

    def ring(self, v: Any, key: str) -> tuple[Point, ...]:
        """A ring of at least three points (a closing repeat of the first is dropped)."""
        if not isinstance(v, list) or len(v) < 3:
            raise self.fail(key, "must be a list of at least three points [[x, y], ...]")
        pts = [self.point(p, f"{key}[{i}]") for i, p in enumerate(v)]
        if len(pts) > 3 and pts[0] == pts[-1]:
            pts = pts[:-1]
        return tuple(pts)

    # ------------------------------------------------------------------ dataclasses
    def dataclass(self, cls: type) -> Any:
        """A frozen dataclass from this table: one key per field, typed by its default.

        Integer fields take integers, float fields numbers, bool fields true/false, str
        fields strings; the class's ``__post_init__`` may raise ``ValueError(field, what)``,
        which becomes this table's message for that key.
        """
        fs = {f.name: f for f in fields(cls)}
        self.only(fs)
        kw = {}
        for name, f in fs.items():
            if name in self.data and "choices" in f.metadata:
                kw[name] = self._chosen(name, self.data[name], f.metadata["choices"])
            elif name in self.data:
                kw[name] = self._typed(name, self.data[name], f.default)
        try:
            return cls(**kw)
        except ValueError as exc:
            if len(exc.args) != 2:
                raise
            name, what = exc.args
            value = kw.get(name, fs[name].default)
            raise self.fail(name, f"{what}, got {_shown(value)}") from None

    def _chosen(self, name: str, v: Any, choices: tuple) -> Any:
        """``v`` if it is one of ``choices`` (true is not 1: types must match too)."""
        if any(type(v) is type(c) and v == c for c in choices):
            return v
        allowed = [str(c).lower() if isinstance(c, bool) else repr(c).replace("'", '"') for c in choices]
        raise self.fail(name, f"must be {', '.join(allowed[:-1])} or {allowed[-1]}, got {_shown(v)}")

    def _typed(self, name: str, v: Any, default: Any) -> Any:
        if default is MISSING or default is None:
            return v
        if isinstance(default, bool):
            if not isinstance(v, bool):
                raise self.fail(name, "must be true or false")
            return v
        if isinstance(default, str):
            if not isinstance(v, str):
                raise self.fail(name, f"must be a string, got {_shown(v)}")
            return v
        integer = isinstance(default, int)
        if isinstance(v, bool) or not isinstance(v, int if integer else (int, float)):
            raise self.fail(name, f"must be {'an integer' if integer else 'a number'}, got {_shown(v)}")
        if not integer and not math.isfinite(v):
            raise self.fail(name, f"must be a finite number, got {_shown(v)}")
        return type(default)(v)
