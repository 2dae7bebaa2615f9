"""Seeded methods: the seed and the iteration budget fix the plan, not the machine's speed."""

from __future__ import annotations

import pytest

from conftest import INSTANCES
from cppmodel.area.reader import load_instance
from cppmodel.budget import Budget
from cppmodel.config import Config
from cppmodel.pipeline import run

HONGXIU = INSTANCES / "hongxiu.toml"


class _SlowMachine:
    """Stands in for the ``time`` module of :mod:`cppmodel.budget`: every reading of the clock
    lies a further 0.05-0.5 s on (as on a machine many times slower, or a loaded one)."""

    def __init__(self, seed: int) -> None:
        import random

        self.rng, self.t = random.Random(seed), 0.0

    def perf_counter(self) -> float:
        self.t += self.rng.uniform(0.05, 0.5)
        return self.t


@pytest.mark.parametrize("method", ["aco", "gd", "aco-priority", "gd-priority", "fast"])
def test_same_seed_same_plan_whatever_the_machine_speed(method, monkeypatch):
    """The same seed and iterations give the same routes when the budget's clock runs at
    another, uneven pace: only the wall limit's safety net reads it (not hit here)."""
    import cppmodel.budget

    inst = load_instance(HONGXIU).with_fleet(3, 2)
    cfg = Config(sections={"aco": {"ants": 8}})
    a = run(inst, method, cfg, seed=7, budget=Budget(wall_s=1e6, iterations=15)).plan
    monkeypatch.setattr(cppmodel.budget, "time", _SlowMachine(7))
    b = run(inst, method, cfg, seed=7, budget=Budget(wall_s=1e6, iterations=15)).plan
    assert cppmodel.budget.time.t > 1.0  # the clock was read, and ran on
    assert a.sequences() == b.sequences() and a.makespan_min == b.makespan_min
    assert not a.stats["wall_limit_hit"] and not b.stats["wall_limit_hit"] and a.message == b.message == ""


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
