"""Seeded methods: the seed and the iteration budget fix the plan, not the machine's speed."""

from __future__ import annotations

import pytest

from conftest import INSTANCES
from cppmodel.area.reader import load_instance
from cppmodel.budget import Budget
from cppmodel.config import Config
from cppmodel.pipeline import run

HONGXIU = INSTANCES / "hongxiu.toml"


@pytest.mark.parametrize("method", ["aco", "gd", "aco-priority", "gd-priority"])
def test_same_seed_same_plan_whatever_the_wall_limit(method):
    """Two runs with the same seed and iterations give the same routes, with a tight or a loose wall limit."""
    inst = load_instance(HONGXIU).with_fleet(3, 2)
    cfg = Config(sections={"aco": {"ants": 8}})
    a = run(inst, method, cfg, seed=7, budget=Budget(wall_s=600.0, iterations=15)).plan
    b = run(inst, method, cfg, seed=7, budget=Budget(wall_s=60.0, iterations=15)).plan
    assert a.sequences() == b.sequences() and a.makespan_min == b.makespan_min
    assert not a.stats["wall_limit_hit"] and a.message == ""


def test_a_wall_limit_that_bites_is_reported():
    """When the safety net stops the search, the plan says the seed no longer fixes it."""
    inst = load_instance(HONGXIU).with_fleet(3, 2)
    p = run(inst, "aco", Config(), seed=1, budget=Budget(wall_s=0.01, iterations=100_000)).plan
    assert p.stats["wall_limit_hit"] and "the seed alone no longer fixes this plan" in p.message


def test_progress_lines_on_long_runs():
    """A long seeded run sends progress lines; none when no callback is given."""
    lines = []
    inst = load_instance(HONGXIU).with_fleet(3, 2)
    run(inst, "aco", Config(), seed=1, budget=Budget(wall_s=2.5, iterations=100_000), progress=lines.append)
    assert lines and all(line.startswith("aco: iteration") for line in lines)
