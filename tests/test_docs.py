"""The documentation's Python imports resolve (a renamed module broke docs/export.md's example)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
IMPORT = re.compile(r"^\s*from (cppmodel[\w.]*) import ([\w, ]+)$", re.MULTILINE)


def _imports():
    for path in DOCS:
        for module, names in IMPORT.findall(path.read_text(encoding="utf-8")):
            for name in names.split(","):
                yield pytest.param(module, name.strip(), id=f"{path.name}:{module}.{name.strip()}")


@pytest.mark.parametrize("module, name", list(_imports()))
def test_documented_imports_resolve(module, name):
    """Every ``from cppmodel... import name`` line in the README and docs/ imports."""
    assert hasattr(importlib.import_module(module), name)


def test_the_docs_have_imports_to_check():
    """The pattern still finds the examples (else the test above checks nothing)."""
    assert len(list(_imports())) >= 3
