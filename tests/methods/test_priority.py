"""Tests for targets first (section 2.3): search rows, the targets-first check, the islands' plans."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import INSTANCES, PRINTED, SPEED_M_PER_MIN, eq3_delay, make_instance, rows_instance
from cppmodel.plans.checker import plan_problems
from cppmodel.config import Config
from cppmodel.errors import InputError
from cppmodel.plans.targets import PriorityRows
from cppmodel.area.geometry import generate_rows
from cppmodel.pipeline import graph_of as build_graph
from cppmodel.area.reader import load_instance
from cppmodel.pipeline import run
from cppmodel.plans.plan import make_plan
from cppmodel.plans.targets import priority_rows, search_row, target_reports, targets_first_ok

ISLANDS = [INSTANCES / "jinghong.toml", INSTANCES / "hongxiu.toml",
           PRINTED / "jinghong_printed.toml", PRINTED / "hongxiu_printed.toml"]
FLEETS = [(2, 1), (3, 2)]


@pytest.fixture(scope="module")
def island_runs():
    """priority, priority-exact and exact on every island and fleet (solved once per module)."""
    out = {}
    for path in ISLANDS:
        inst = load_instance(path)
        for m, o in FLEETS:
            for method in ("priority", "priority-exact", "exact"):
                out[path.stem, m, o, method] = run(inst.with_fleet(m, o), method, Config())
    return out


# ---------------------------------------------------------------- search rows

def test_jinghong_target_is_searched_on_row_h_from_its_left_end():
    """Jinghong's launcher: both rules give row H (the last row) entered at H-left."""
    inst = load_instance(INSTANCES / "jinghong.toml")
    rows = generate_rows(inst).rows
    for rule in ("paper", "footprint"):
        assert search_row(inst.targets[0], rows, rule) == (7, False)


def test_hongxiu_command_post_rules_differ():
    """Hongxiu's command post: the paper's nearest-turning-point rule picks row e, the footprint rule row b."""
    inst = load_instance(INSTANCES / "hongxiu.toml")
    rows = generate_rows(inst).rows
    post = next(t for t in inst.targets if t.name == "Command post")
    r_paper, _ = search_row(post, rows, "paper")
    r_fp, _ = search_row(post, rows, "footprint")
    assert (r_paper, r_fp) == (4, 1)
    # the paper's rule: the turning point nearest the target is on its row
    nearest = min(((math.dist(post.position, p), r) for r, row in enumerate(rows) for p in (row.start, row.end)))
    assert nearest[1] == r_paper


def test_paper_rule_enters_at_the_nearest_turning_point():
    """The paper's rule flies the search row from the turning point nearest the target."""
    rows = rows_instance([((0, 0), (1000, 0)), ((0, 200), (1000, 200))]).rows
    t = make_instance(targets=[{"name": "t", "position": [900.0, 180.0], "priority": 1}]).targets[0]
    assert search_row(t, rows, "paper") == (1, True)
    assert search_row(t, rows, "footprint") == (1, True)


def test_priority_rows_merge_targets_on_one_row():
    """Two targets on one row give that row once, with a count of two, in priority order."""
    targets = [{"name": "a", "position": [200.0, 170.0], "priority": 2},
               {"name": "b", "position": [1000.0, 180.0], "priority": 1},
               {"name": "c", "position": [600.0, 640.0], "priority": 3}]
    inst = make_instance(targets=targets)
    rows = generate_rows(inst).rows
    prio = priority_rows(inst, rows, "footprint", 3)
    low = next(i for i, r in enumerate(rows) if abs(r.start[1] - 175.0) < 1e-6)
    high = next(i for i, r in enumerate(rows) if abs(r.start[1] - 625.0) < 1e-6)
    assert prio.rows == (low, high) and prio.counts == (2, 1)
    assert prio.reversed[0] is True  # b, priority 1, lies nearer the end (x = 1100) of its row
    assert priority_rows(make_instance(), rows, "paper") is None


# ---------------------------------------------------------------- the targets-first check

def _graph():
    inst = rows_instance([((0, 100 * i), (1000, 100 * i)) for i in range(1, 5)], uavs=2)
    return build_graph(inst, inst.rows)


@pytest.mark.parametrize("seqs, problem", [
    ([[(1, False), (0, False)], [(2, False), (3, False)]], "does not fly its target rows first"),
    ([[(2, False), (0, False), (1, False), (3, False)]], "out of priority order"),
    ([[(0, True), (2, False)], [(1, False), (3, False)]], "from the wrong end"),
])
def test_targets_first_check_finds_each_violation(seqs, problem):
    """A target row flown late, out of priority order, or from the wrong end is reported."""
    g = _graph()
    prio = PriorityRows((0, 2), (False, False), (1, 1), 3)
    plan = make_plan(g, seqs, instance="t", method="t")
    assert any(problem in p for p in targets_first_ok(plan, prio))


def test_targets_first_check_accepts_a_good_plan():
    """Target rows first, in priority order, from their entry ends: no problem."""
    g = _graph()
    prio = PriorityRows((0, 2), (False, True), (1, 1), 3)
    plan = make_plan(g, [[(0, False), (2, True), (1, False)], [(3, False)]], instance="t", method="t")
    assert targets_first_ok(plan, prio) == []


# ---------------------------------------------------------------- the islands

@pytest.mark.parametrize("path", ISLANDS, ids=lambda p: p.stem)
@pytest.mark.parametrize("m, o", FLEETS)
@pytest.mark.parametrize("method", ["priority", "priority-exact"])
def test_island_plans_fly_targets_first(island_runs, path, m, o, method):
    """On both islands and both fleets every targets-first plan is valid and flies target rows first."""
    r = island_runs[path.stem, m, o, method]
    prio = priority_rows(r.inst, r.sweep.rows, r.rule, 3)
    assert r.plan.has_routes
    assert plan_problems(r.plan, r.graph) == []
    assert targets_first_ok(r.plan, prio) == []
    # independent of targets_first_ok: each UAV's first rows are its target rows, by priority
    order = {row: i for i, row in enumerate(prio.rows)}
    for u in r.plan.uavs:
        mine = [row for row in u.rows if row in order]
        assert list(u.rows[:len(mine)]) == sorted(mine, key=order.get)


@pytest.mark.parametrize("path", ISLANDS, ids=lambda p: p.stem)
@pytest.mark.parametrize("m, o", FLEETS)
def test_priority_is_bounded_by_priority_exact_and_exact(island_runs, path, m, o):
    """exact <= priority-exact <= priority on every island and fleet (optimum, constrained optimum, heuristic)."""
    exact = island_runs[path.stem, m, o, "exact"].plan
    pex = island_runs[path.stem, m, o, "priority-exact"].plan
    pri = island_runs[path.stem, m, o, "priority"].plan
    assert exact.status == pex.status == "optimal"
    assert exact.makespan_min <= pex.makespan_min + 1e-9 <= pri.makespan_min + 2e-9


@pytest.mark.parametrize("m, o, printed", [(2, 1, 15.2419), (3, 2, 13.1539)])
def test_jinghong_priority_reaches_the_printed_times(island_runs, m, o, printed):
    """Jinghong 'priority': within 0.01 min of the printed time, the owner flying row H first from H-left."""
    r = island_runs["jinghong", m, o, "priority"]
    assert r.plan.makespan_min <= printed + 0.01
    owner = [u for u in r.plan.uavs if 7 in u.rows]
    assert len(owner) == 1
    assert (owner[0].rows[0], owner[0].reversed[0]) == (7, False)
    report = r.plan.targets[0]
    assert (report.row, report.uav) == (7, owner[0].uav)


@pytest.mark.parametrize("m, o, printed", [(2, 1, 15.2419), (3, 2, 13.1539)])
def test_jinghong_printed_rows_priority(island_runs, m, o, printed):
    """On Appendix B's own rows 'priority' reproduces the printed Jinghong times (to the 4 printed decimals)."""
    r = island_runs["jinghong_printed", m, o, "priority"]
    assert r.plan.makespan_min == pytest.approx(printed, abs=1e-4)


def test_hongxiu_priority_exact_reaches_the_printed_3_uav_time(island_runs):
    """Hongxiu, 3 UAVs / 2 operators: the targets-first optimum is no slower than the printed 10.9830."""
    assert island_runs["hongxiu", 3, 2, "priority-exact"].plan.makespan_min <= 10.9830 + 1e-4


def test_detection_times_recomputed_from_the_route():
    """A target's detection time is delay + flight along the route to its projection on the search row."""
    inst = load_instance(INSTANCES / "hongxiu.toml").with_fleet(3, 2)
    r = run(inst, "priority-exact", Config())
    assert len(r.plan.targets) == 3
    for t in r.plan.targets:
        u = r.plan.uavs[t.uav - 1]
        pts = list(u.route)
        i = next(i for i in range(1, len(pts) - 1, 2)
                 if {tuple(pts[i]), tuple(pts[i + 1])} == {r.sweep.rows[t.row].start, r.sweep.rows[t.row].end})
        a, b = np.asarray(pts[i]), np.asarray(pts[i + 1])
        s = float(np.clip(np.dot(np.asarray(t.position) - a, b - a) / np.dot(b - a, b - a), 0, 1))
        dist = sum(math.dist(p, q) for p, q in zip(pts[:i], pts[1:i + 1])) + s * math.dist(a, b)
        expect = eq3_delay(u.uav, 2) + dist / SPEED_M_PER_MIN
        assert t.detection_time_min == pytest.approx(expect, abs=1e-9)
        assert tuple(pts[i]) == t.entry


def test_target_reports_for_a_plan_without_priority():
    """Any method's plan reports each target's row and UAV (detection times too)."""
    inst = load_instance(INSTANCES / "hongxiu.toml")
    r = run(inst, "exact", Config())
    rows = r.sweep.rows
    reps = target_reports(inst, rows, r.graph, r.plan, r.rule)
    assert [t.priority for t in reps] == [1, 2, 3]
    for t in reps:
        assert t.row in r.plan.uavs[t.uav - 1].rows and t.detection_time_min > 0


def test_priority_methods_need_targets():
    """--method priority on an instance without targets is an InputError, not a crash."""
    inst = make_instance()
    for method in ("priority", "priority-exact"):
        with pytest.raises(InputError, match="targets"):
            run(inst, method, Config())


def test_too_many_targets_for_the_fleet_is_infeasible():
    """Four targets on four rows, one UAV allowed three: both targets-first methods say infeasible, and why."""
    targets = [{"name": f"t{i}", "position": [600.0, 175.0 + 150.0 * i], "priority": i + 1} for i in range(4)]
    inst = make_instance(targets=targets).with_fleet(1, 1)
    for method in ("priority", "priority-exact"):
        plan = run(inst, method, Config()).plan
        assert plan.status == "infeasible", method
        assert "targets" in plan.message


def test_decomposition_max_rows_is_bounded():
    """[decomposition] max_rows = 1000 built a Held-Karp table of 2^25 sets and ran past any limit."""
    from cppmodel.methods.priority import DecompositionParams

    with pytest.raises(ValueError, match="max_rows"):
        DecompositionParams(max_rows=1000)
    with pytest.raises(ValueError, match="max_rows"):
        DecompositionParams(max_rows=-5)


def test_unshareable_agrees_with_every_owner_assignment():
    """Whether the target rows' counts pack into the UAVs within the cap: the search of
    plans.targets.unshareable against listing every owner assignment, on 400 random cases."""
    from cppmodel.plans.targets import unshareable
    from cppmodel.routing.heads import feasible_owners

    rng = np.random.default_rng(5)
    said = 0
    for _ in range(400):
        v, uavs, cap = int(rng.integers(1, 6)), int(rng.integers(1, 5)), int(rng.integers(1, 5))
        prio = PriorityRows(tuple(range(v)), (False,) * v, tuple(int(c) for c in rng.integers(1, 4, v)), cap)
        none = len(feasible_owners(prio, uavs)) == 0
        why = unshareable(prio, uavs)
        assert (why is not None) == none, (prio, uavs)
        said += why is not None
        if why is not None and max(prio.counts) > cap:
            assert "raise the cap (more UAVs cannot help)" in why
    assert 50 < said < 350
    assert unshareable(PriorityRows((0,), (False,), (9,), None), 1) is None


def test_owners_able_to_fly_their_rows_agree_with_every_assignment():
    """With battery swaps and mixed speeds a target row can be owned only by a UAV that flies it in
    one sortie: plans.targets._owned against listing every assignment of rows to able UAVs."""
    import itertools

    from cppmodel.plans.targets import _owned

    rng = np.random.default_rng(11)
    said = 0
    for _ in range(400):
        v, uavs, cap = int(rng.integers(1, 6)), int(rng.integers(2, 5)), int(rng.integers(1, 4))
        counts = [int(c) for c in rng.integers(1, 3, v)]
        speed = [float(x) for x in rng.choice([9.0, 15.0], uavs)]
        able = [[k for k in range(uavs) if speed[k] == 15.0 or rng.random() < 0.4] or [0] for _ in range(v)]
        brute = any(all(sum(c for c, o in zip(counts, own) if o == k) <= cap for k in range(uavs))
                    for own in itertools.product(*able))
        assert _owned(counts, able, cap, speed) is brute, (counts, able, cap, speed)
        said += not brute
    assert 30 < said < 370


def test_targets_only_fast_uavs_can_own_are_infeasible_before_any_work():
    """Speeds 9 and 15 m/s, a battery only the fast UAVs fly three target rows with, one target a UAV:
    every targets-first method says infeasible with the same sentence (fast and priority had said
    no_solution after their work, priority-exact infeasible with a vaguer one)."""
    from dataclasses import replace

    from conftest import graph_of, parallel_rows
    from cppmodel.pipeline import run

    rng = np.random.default_rng(16)
    n = int(rng.integers(6, 12))
    rows = parallel_rows(rng, n)
    uavs = int(rng.integers(2, 4))
    speeds = [float(x) for x in rng.choice([9.0, 15.0], uavs)]
    k = int(rng.integers(2, 5))
    targets = tuple({"name": f"t{i}", "position": [(rows[r][0][0] + rows[r][1][0]) / 2, rows[r][0][1]],
                     "priority": i + 1} for i, r in enumerate(rng.choice(n, k, replace=False)))
    inst = rows_instance(rows, uavs=uavs, operators=1, targets=targets, speed=speeds)
    g = graph_of(inst)
    lim = 1.02 * max(min(g.flight(j, [(r, False)]) for j in range(uavs)) for r in range(n))
    inst = replace(inst, fleet=replace(inst.fleet, max_flight_time_min=lim, battery_swap_min=2.0))
    said = {m: run(inst, m, Config(max_targets_per_uav=1)).plan for m in ("priority-exact", "fast", "priority")}
    assert {p.status for p in said.values()} == {"infeasible"} and len({p.message for p in said.values()}) == 1
    assert "can be owned only by UAVs 2, 3, fast enough" in said["fast"].message


def test_unshareable_is_quick_and_right_where_a_plain_search_explodes():
    """Cases the review found: 25 rows of 3 targets for 8 UAVs of at most 10 (the sum fits, no packing
    does: a plain search took 78 s), 1,200 target rows (a recursion per row raised RecursionError),
    and 300 random packings of 8-20 rows checked against a memoised search over sorted loads."""
    import functools

    from cppmodel.plans.targets import unshareable

    def prio(counts, cap):
        return PriorityRows(tuple(range(len(counts))), (False,) * len(counts), tuple(counts), cap)

    assert "cannot share" in unshareable(prio([3] * 25, 10), 8)
    assert unshareable(prio([3] * 24, 10), 8) is None
    assert unshareable(prio([1] * 1200, 3), 400) is None and "cannot share" in unshareable(prio([1] * 1200, 3), 399)
    assert unshareable(prio([9] * 6000, 20), 2820) is None  # undecided within its states: the methods answer
    assert "cannot share" in unshareable(prio([10] * 20000, 10000), 19)  # (a state per UAV had taken 1.1 GB)

    def packs(counts, cap, uavs):
        @functools.lru_cache(None)
        def f(i, loads):
            if i == len(counts):
                return True
            for load in set(loads):
                if load + counts[i] <= cap:
                    nxt = list(loads)
                    nxt[nxt.index(load)] += counts[i]
                    if f(i + 1, tuple(sorted(nxt))):
                        return True
            return False
        return f(0, (0,) * uavs)

    rng = np.random.default_rng(11)
    for _ in range(300):
        cap, uavs, n = int(rng.integers(3, 12)), int(rng.integers(2, 7)), int(rng.integers(8, 20))
        counts = sorted((int(c) for c in rng.integers(1, cap + 1, n)), reverse=True)
        assert (unshareable(prio(counts, cap), uavs) is None) == packs(tuple(counts), cap, uavs), (counts, cap, uavs)


def test_targets_that_no_fleet_can_share_get_one_answer_from_every_method(tmp_path):
    """Three target rows of one target each, two UAVs, at most one target per UAV: every method that
    flies targets first says infeasible with the same sentence, before any work (the decomposition had
    said infeasible and the heuristics no_solution, with advice that could not help)."""
    cfg = tmp_path / "one.toml"
    cfg.write_text("[priority]\nmax_targets_per_uav = 1\n")
    from cppmodel.pipeline import load_config

    inst = load_instance(INSTANCES / "hongxiu.toml").with_fleet(2, 1)
    got = {m: run(inst, m, load_config(cfg)).plan for m in
           ("priority", "priority-exact", "fast", "auto", "aco-priority", "gd-priority", "milp-priority")}
    assert {p.status for p in got.values()} == {"infeasible"}
    assert len({p.message for p in got.values()}) == 1
    assert "3 targets (1, 1, 1 a row)" in got["fast"].message and "add UAVs or raise the cap" in got["fast"].message


def test_too_many_owner_assignments_is_no_plan_of_that_method_not_bad_input():
    """gd and aco list every owner assignment: above their limit they find no plan (exit 1, the limit
    and the methods that plan it named), where they had refused the instance as bad input (exit 2)."""
    from conftest import cli

    from cppmodel.routing.heads import OWNER_LIMIT

    inst = load_instance(INSTANCES / "hongxiu.toml")
    v = len(priority_rows(inst, generate_rows(inst).rows, inst.target_rule, 3).rows)
    uavs = next(m for m in range(2, 60) if m ** v > OWNER_LIMIT)
    for method in ("gd-priority", "aco-priority"):
        plan = run(inst.with_fleet(uavs, 2), method).plan
        assert plan.status == "no_solution" and f"more than the {OWNER_LIMIT:,} it lists" in plan.message
    proc = cli("solve", INSTANCES / "hongxiu.toml", "--method", "gd-priority", "--uavs", str(uavs))
    assert proc.returncode == 1 and "owner assignments" in proc.stdout and "Traceback" not in proc.stderr
