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


def test_what_is_left_of_a_budget(monkeypatch):
    """Budget.left: the wall seconds not yet spent (iterations kept), None once spent, the budget
    itself without a wall limit."""
    import cppmodel.budget as budget

    monkeypatch.setattr(budget.time, "perf_counter", lambda: 100.0)
    assert Budget(10.0, 7).left(96.5) == Budget(6.5, 7)
    assert Budget(10.0).left(90.0) is None and Budget(10.0).left(80.0) is None
    free = Budget(None, 5)
    assert free.left(0.0) is free


def test_sortie_stages_share_the_time_limit(monkeypatch):
    """With battery swaps, fast's fleet of sorties and the set partition get what is left of the one
    --time-limit: none left, the cut plan is returned (checked) and its message says what was skipped;
    some left, the stage runs within it."""
    import cppmodel.pipeline as pipeline
    import cppmodel.sortieplan as sortieplan
    from cppmodel.plans.checker import plan_problems
    from plans.test_sorties import _battery_instance

    inst = _battery_instance(3)
    monkeypatch.setattr(Budget, "left", lambda self, since, keep=0.0: None)
    r = run(inst, "fast", time_limit_s=5.0)
    assert plan_problems(r.plan, r.graph) == [] and "sortie_fleet_min" not in r.plan.stats
    assert "the time limit of 5 s left no time to plan each sortie as a UAV of its own" in r.plan.message
    monkeypatch.undo()
    seen = []
    real = sortieplan.sortie_fleet
    monkeypatch.setattr(pipeline, "sortie_fleet", lambda *a: seen.append(a[5]) or real(*a))
    run(inst, "fast", time_limit_s=30.0)
    assert len(seen) == 1 and 0 < seen[0].wall_s < 30.0


def test_the_fleet_of_sorties_leaves_time_for_its_cut(monkeypatch):
    """The fleet of sorties' plan is cut into sorties after its search, as the method's was: its search
    has what is left of the limit less the time that cut took, and none when the cut would not fit."""
    import cppmodel.pipeline as pipeline
    import cppmodel.sortieplan as sortieplan
    from plans.test_sorties import _battery_instance

    inst = _battery_instance(3)
    seen, cuts = [], []
    real_fleet, real_stages = sortieplan.sortie_fleet, pipeline._sortie_stages
    monkeypatch.setattr(pipeline, "sortie_fleet", lambda *a: seen.append(a[5]) or real_fleet(*a))
    monkeypatch.setattr(pipeline, "_sortie_stages", lambda *a: cuts.append(a[-1]) or real_stages(*a[:-1], 7.5))
    run(inst, "fast", time_limit_s=30.0)
    assert len(cuts) == 1 and cuts[0] > 0 and len(seen) == 1 and 0 < seen[0].wall_s < 30.0 - 7.5
    seen.clear()
    parts = []
    real_partition = pipeline.set_partition
    monkeypatch.setattr(pipeline, "set_partition", lambda *a, **k: parts.append(k["wall_s"]) or real_partition(*a, **k))
    monkeypatch.setattr(pipeline, "_sortie_stages", lambda *a: real_stages(*a[:-1], 1e6))
    r = run(inst, "fast", time_limit_s=30.0)
    assert seen == [] and "left no time to plan each sortie as a UAV of its own" in r.plan.message
    assert "the time limit of 30 s" in r.plan.message and len(parts) == 1 and parts[0] > 20  # the set partition, which cuts nothing after it, still runs
    assert "row sets" not in r.plan.message.split("left no time")[1]


def test_the_flyable_set_listing_keeps_to_the_time_limit():
    """With battery swaps the listing of the row sets one battery flies (the flyable-set bound, the set
    partition) stops at the run's time limit: the plan passes the checker, its bound is still below it,
    and its message and stats say what stopped; without a limit the same instance lists them."""
    from cppmodel.plans.checker import plan_problems
    from plans.test_sorties import _battery_instance

    inst = _battery_instance(3)
    r = run(inst, "fast", time_limit_s=0.001)
    assert plan_problems(r.plan, r.graph) == [] and r.plan.stats["flyable_sets_stopped"] is True
    assert r.plan.bound_min <= r.plan.makespan_min
    assert "the time limit of 0.001 s stopped the listing of the row sets one battery flies" in r.plan.message
    free = run(inst, "fast")
    assert "flyable_sets_stopped" not in free.plan.stats and "stopped the listing" not in free.plan.message


def test_a_method_that_spends_its_whole_limit_still_gets_the_flyable_set_bound(monkeypatch):
    """The listing's deadline is the user's --time-limit, at least a tenth of it after the method: a
    method that spends all of its share (gd, aco at their limit) still gets the flyable-set bound where
    the listing takes milliseconds (it had been skipped, and the plan blamed the limit)."""
    import dataclasses
    import time as _time

    import cppmodel.pipeline as pipeline
    from conftest import rows_instance

    inst = rows_instance([((0.0, 40.0 * i), (1000.0, 40.0 * i)) for i in range(30)], uavs=4, operators=1,
                         setup=2.0, launch=(0.0, -100.0), max_flight=6.0)  # above the DP: the listing's bound
    inst = dataclasses.replace(inst, fleet=dataclasses.replace(inst.fleet, battery_swap_min=3.0))
    free = run(inst, "gd").plan
    assert free.stats["bound_from"] == "flyable sets with sorties"
    real = pipeline.registry.get

    def slow(name):
        m = real(name)
        if name != "gd":
            return m

        def solve(problem, params, budget, seed):
            plan = m.solve(problem, params, budget, seed)
            _time.sleep(budget.wall_s)  # the whole limit spent
            return plan
        return dataclasses.replace(m, solve=solve)

    monkeypatch.setattr(pipeline.registry, "get", slow)
    spent = run(inst, "gd", time_limit_s=0.5).plan
    assert "flyable_sets_stopped" not in spent.stats and spent.bound_min == pytest.approx(free.bound_min)
    assert spent.stats["bound_from"] == free.stats["bound_from"]


def test_the_second_fleet_candidate_shares_the_limit_too(monkeypatch):
    """With targets, the fleet planned targets first runs on what the first candidate left; when that
    is nothing it is skipped and the plan says so."""
    from cppmodel.plans.checker import plan_problems
    from plans.test_sorties import _battery_instance

    rows = _battery_instance(3).rows
    inst = _battery_instance(3, targets=[{"name": "t", "position": [(rows[0].start[0] + rows[0].end[0]) / 2,
                                                                      rows[0].start[1]], "priority": 1}])
    calls = []
    real = Budget.left
    monkeypatch.setattr(Budget, "left", lambda self, since, keep=0.0: None if calls.append(1) or len(calls) == 2
                        else real(self, since))
    r = run(inst, "fast", time_limit_s=30.0)
    assert plan_problems(r.plan, r.graph) == [] and len(calls) >= 2
    assert "the time limit left no time to plan the fleet of sorties targets first" in r.plan.message
