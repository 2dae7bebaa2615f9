"""The method registry: one list of methods, each with its metadata and typed parameters."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from dataclasses import fields
from pathlib import Path

import pytest

from cppmodel.config import Config
from cppmodel.errors import InputError
from cppmodel.methods import registry
from cppmodel.methods.base import KINDS

ROOT = Path(__file__).resolve().parents[2]


def test_every_method_is_described_completely():
    """Each method has a known kind, a summary, and every parameter a default and a doc."""
    for m in registry.METHODS.values():
        d = m.describe()
        assert d["kind"] in KINDS and d["summary"]
        for p in d["params"]:
            assert p["doc"], (m.name, p["name"])


def test_methods_json_lists_the_registry():
    """`cppmodel methods --json` gives name, kind and params of every registered method."""
    r = subprocess.run([sys.executable, "-m", "cppmodel.app.cli", "methods", "--json"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert [m["name"] for m in got] == list(registry.NAMES)
    assert all({"name", "kind", "params", "needs_targets"} <= set(m) for m in got)
    assert "serpentine" in registry.NAMES


def test_default_config_holds_every_parameter_with_its_default():
    """configs/default.toml spells out every method table and parameter at its default."""
    data = tomllib.loads((ROOT / "configs" / "default.toml").read_text(encoding="utf-8"))
    for m in registry.METHODS.values():
        if not m.section:
            continue
        table = data.get(m.section)
        assert table is not None, m.section
        for f in fields(m.params):
            assert f.name in table, (m.section, f.name)
            assert table[f.name] == f.default, (m.section, f.name)
    from cppmodel.config import Limits

    assert data["limits"] == {f.name: f.default for f in fields(Limits)}  # and the [limits] table
    registry.load_config(ROOT / "configs" / "default.toml")  # and it loads


def test_readme_lists_every_method():
    """The README's method table names every registered method."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Methods", 1)[1].split("\n## ", 1)[0]
    listed = set(re.findall(r"^\| `([a-z-]+)` \|", section, flags=re.M))
    assert listed == set(registry.NAMES)


def test_unknown_method_lists_the_known_ones():
    """An unknown method name is one sentence naming every method."""
    with pytest.raises(InputError, match="serpentine"):
        registry.get("simplex")


def test_params_come_from_the_section_and_overrides():
    """A method's parameters come from its config table; an override wins where the method has it."""
    cfg = Config(sections={"milp": {"warm_start": True}})
    p = registry.params_for(registry.get("milp"), cfg, model="coverage_rows")
    assert p.warm_start is True and p.model == "coverage_rows"
    from cppmodel.methods.exact import ExactParams

    assert registry.params_for(registry.get("exact"), cfg, model="x") == ExactParams()


def test_budget_walk_from_the_flag():
    """--time-limit becomes the budget of any method; without it, the method's limit or the solver's."""
    cfg = Config()
    gd, milp, exact = (registry.get(n) for n in ("gd", "milp", "exact"))
    assert registry.budget_for(gd, registry.params_for(gd, cfg), cfg, 3.0).wall_s == 3.0
    assert registry.budget_for(gd, registry.params_for(gd, cfg), cfg).wall_s == 20.0
    assert registry.budget_for(milp, registry.params_for(milp, cfg), cfg).wall_s == 60.0
    assert registry.budget_for(exact, registry.params_for(exact, cfg), cfg).wall_s is None


def test_a_typo_in_any_method_table_fails_at_load(tmp_path):
    """A config typo fails when the config is loaded, whatever method runs."""
    p = tmp_path / "c.toml"
    p.write_text("[gd]\nrestartz = 3\n")
    with pytest.raises(InputError, match=r"config key 'gd\.restartz' is not known"):
        registry.load_config(p)
    p.write_text("[bogus]\nx = 1\n")
    with pytest.raises(InputError, match=r"config key 'bogus' is not known"):
        registry.load_config(p)
