"""Pyomo ``.dat`` files from Pyomo's plain-dict data, so model files run from Pyomo's CLI.

``pyomo solve models/coverage.py DATA.dat --solver=highs`` reads what :func:`dat_text`
writes: sets (``{None: [..]}``) as ``set S := ... ;``, scalars (``{None: v}``) as
``param p := v ;``, indexed parameters as one ``index... value`` line per entry.
"""

from __future__ import annotations

import math
import numbers


def _fmt(v) -> str:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return str(v)
    if isinstance(v, numbers.Integral):
        return str(int(v))
    v = float(v)
    return "Infinity" if v == math.inf else repr(v)


def dat_text(data: dict, header: str = "") -> str:
    """The ``.dat`` text of ``data`` in the form ``{None: {name: ...}}`` or ``{name: ...}``."""
    data = data.get(None, data)
    out = [f"# {line}" for line in header.splitlines()]
    for name, v in data.items():
        if None in v and isinstance(v[None], list):
            out.append(f"set {name} := {' '.join(_fmt(x) for x in v[None])} ;")
        elif None in v:
            out.append(f"param {name} := {_fmt(v[None])} ;")
        else:
            out.append(f"param {name} :=")
            for idx, val in v.items():
                idx = idx if isinstance(idx, tuple) else (idx,)
                out.append("  " + " ".join(_fmt(i) for i in idx) + f" {_fmt(val)}")
            out.append(";")
    return "\n".join(out) + "\n"
