"""Multi-sortie endurance: an area one battery cannot fly, planned in sorties that pass the checker."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import pytest

from conftest import cli, cli_json, graph_of, route_length, rows_instance, with_uav
from cppmodel.pipeline import run
from cppmodel.plans.checker import plan_problems
from cppmodel.plans.plan import make_plan
from cppmodel.routing.sorties import cut_sorties

ROWS = [((100.0, 100.0 + 150 * i), (1600.0, 100.0 + 150 * i)) for i in range(6)]


def sortie_instance(tmp_path, max_flight=7.0, swap=3.0, uavs=1):
    """Six 1.5 km rows: about 14 min of flight for one UAV, so a 7 min battery needs sorties."""
    lines = ["name = \"battery test\"", "launch = [0.0, 0.0]", "[fleet]", f"uavs = {uavs}", "speed_m_per_s = 12.5",
             "setup_time_min = 2.0", f"max_flight_time_min = {max_flight}", f"battery_swap_min = {swap}"]
    for a, b in ROWS:
        lines += ["[[rows]]", f"start = [{a[0]}, {a[1]}]", f"end = [{b[0]}, {b[1]}]"]
    path = tmp_path / "battery.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_sortie_plan_passes_the_checker_and_times_add_up(tmp_path):
    """Each sortie keeps the limit; the UAV's time is delay + flights + swaps; evaluate agrees."""
    path = sortie_instance(tmp_path)
    d, proc = cli_json("solve", path, "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    u = d["uavs"][0]
    assert len(u["sorties"]) >= 2 and max(u["sorties"]) <= 7.0 + 1e-6
    swaps = 3.0 * (len(u["sorties"]) - 1)
    assert u["time_min"] == pytest.approx(u["launch_delay_min"] + sum(u["sorties"]) + swaps, abs=1e-5)
    assert d["status"] == "optimal" and d["bound_min"] == pytest.approx(d["makespan_min"])  # the DP plans sorties
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d))
    rep, proc = cli_json("evaluate", path, plan)
    assert rep["valid"], rep["problems"]
    assert rep["makespan_min"] == pytest.approx(d["makespan_min"], abs=1e-5)


@pytest.mark.parametrize("method", ["serpentine", "gd", "uniform"])
def test_every_method_flies_in_sorties(tmp_path, method):
    """Any method's plan is cut into sorties that keep the limit (the pipeline checks it)."""
    from cppmodel.area.reader import load_instance

    plan = run(load_instance(sortie_instance(tmp_path, uavs=2)), method).plan
    assert plan.has_routes and any(len(u.sorties) >= 2 for u in plan.uavs)
    for u in plan.uavs:
        if not u.route:
            continue
        # the route cut at its returns to the launch point, each piece timed from its coordinates
        pieces, cur = [], [u.route[0]]
        for p in u.route[1:]:
            cur.append(p)
            if p == (0.0, 0.0):
                pieces.append(cur)
                cur = [p]
        flights = [route_length(piece, (0.0, 0.0)) / 750.0 for piece in pieces]
        assert all(f <= 7.0 + 1e-6 for f in flights)
        assert list(u.sorties or (u.flight_min,)) == pytest.approx(flights, abs=1e-6)
        assert u.time_min == pytest.approx(u.launch_delay_min + sum(flights) + 3.0 * (len(flights) - 1), abs=1e-6)


@pytest.fixture
def sortie_plan(tmp_path):
    """The 6-row, 2-UAV instance's graph and its exact plan in sorties (valid: the control)."""
    from cppmodel.area.reader import load_instance

    r = run(load_instance(sortie_instance(tmp_path, uavs=2)), "exact")
    assert len(r.plan.uavs[0].sorties) >= 2 and plan_problems(r.plan, r.graph) == []
    return r.graph, r.plan


def test_checker_sortie_over_the_limit(sortie_plan):
    """One sortie longer than max_flight_time_min is reported by its number, though the whole plan is sorties."""
    g, plan = sortie_plan
    u = plan.uavs[0]
    i = max(range(len(u.sorties)), key=lambda j: u.sorties[j])
    tight = replace(g, max_flight_time_min=u.sorties[i] - 0.1)
    assert any(f"UAV 1 sortie {i + 1} flies" in p and "over max_flight_time_min" in p
               for p in plan_problems(plan, tight))


def test_checker_sortie_times_not_the_routes(sortie_plan):
    """Reported sortie flights that the route's coordinates do not give are reported."""
    g, plan = sortie_plan
    u = plan.uavs[0]
    bad = with_uav(plan, 1, sorties=(u.sorties[0] + 0.5,) + tuple(u.sorties[1:]))
    assert any("UAV 1's sorties" in p and "are not its route's" in p for p in plan_problems(bad, g))


def test_checker_landing_without_battery_swaps(sortie_plan):
    """A route that lands between rows is refused when the fleet has no battery_swap_min."""
    g, plan = sortie_plan
    assert any("has no battery_swap_min" in p for p in plan_problems(plan, replace(g, battery_swap_min=None)))


def test_checker_uavs_out_of_order(sortie_plan):
    """UAVs listed out of their numbers' order are reported (each number's delay depends on it)."""
    g, plan = sortie_plan
    a, b = plan.uavs[0], plan.uavs[1]
    swapped = plan.with_(uavs=(replace(a, uav=2), replace(b, uav=1)) + tuple(plan.uavs[2:]))
    assert any("UAV number 2 is listed in place 1" in p for p in plan_problems(swapped, g))


def test_checker_unused_uav_with_a_time(sortie_plan):
    """A UAV without a route that still reports a time is reported."""
    g, _ = sortie_plan
    g = replace(g, max_flight_time_min=None)  # one UAV flies every row in one go, the other stays
    plan = make_plan(g, [[(r, r % 2 == 1) for r in range(6)], []], instance="t", method="t")
    assert plan_problems(plan, g) == []
    assert any("UAV 2 has no route but rows or a time" in p
               for p in plan_problems(with_uav(plan, 2, time_min=1.0), g))


def test_export_writes_one_mission_per_sortie(tmp_path):
    """QGroundControl gets one .plan per sortie, each take-off to return-to-launch."""
    path = sortie_instance(tmp_path)
    d, _ = cli_json("solve", path, "--method", "exact")
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d))
    proc = cli("export", plan, "--format", "qgc", "--out", tmp_path / "m", "--origin", "114.5,10.4",
               "--altitude", "80")
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.name for p in (tmp_path / "m").glob("*.plan"))
    assert len(files) == len(d["uavs"][0]["sorties"]) and all("_sortie" in f for f in files)


@pytest.mark.parametrize("method", ["auto", "exact", "fast", "serpentine", "gd", "priority-exact"])
def test_a_row_no_battery_can_fly_is_named(tmp_path, method):
    """A row longer than one sortie: exit 1, status infeasible, the row named, whatever the method."""
    path = sortie_instance(tmp_path, max_flight=4.4)
    if method == "priority-exact":
        path.write_text(path.read_text() + '[[targets]]\nname = "t"\nposition = [800.0, 100.0]\npriority = 1\n')
    d, proc = cli_json("solve", path, "--method", method)
    assert proc.returncode == 1 and d["status"] == "infeasible"
    # row r alone: launch -> start -> end -> launch, |start| + 1500 + |end| metres at 750 m/min: 4.33 min for
    # row 0 (flyable), 4.52 ... 5.56 min for rows 1 ... 5
    assert "row 5 alone needs 5.56 min" in d["message"] and "5 rows are too far: 1, 2, 3, 4, 5" in d["message"]
    assert "no sortie can fly it" in d["message"]


def test_a_row_one_battery_cannot_fly_without_swaps_is_named(tmp_path):
    """The same without battery_swap_min: infeasible, the row named, no mention of sorties."""
    path = sortie_instance(tmp_path, max_flight=4.4)
    path.write_text(path.read_text().replace("battery_swap_min = 3.0\n", ""))
    d, proc = cli_json("solve", path, "--method", "fast")
    assert proc.returncode == 1 and d["status"] == "infeasible"
    assert "alone needs" in d["message"] and "sortie" not in d["message"]


def _best_cut_by_brute_force(g, seq, lim, swap):
    """Least flights + swaps over every way of cutting ``seq`` into sorties that keep ``lim``."""
    best = float("inf")
    for mask in itertools.product((0, 1), repeat=len(seq) - 1):
        parts, cur = [], [seq[0]]
        for bit, x in zip(mask, seq[1:]):
            if bit:
                parts.append(cur)
                cur = []
            cur.append(x)
        parts.append(cur)
        if all(g.flight(0, p) <= lim + 1e-9 for p in parts):
            best = min(best, sum(g.flight(0, p) for p in parts) + swap * (len(parts) - 1))
    return best


@pytest.mark.parametrize("seed", range(40))
def test_cut_sorties_is_optimal_for_its_order(seed):
    """On random rows, limits and swap times: the cut keeps the limit in every sortie and its
    flights + swaps equal the best of every way of cutting the sequence (brute force)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    rows = [((float(x), float(y)), (float(x + ln), float(y)))
            for x, y, ln in zip(rng.uniform(50, 1500, n), rng.uniform(50, 1500, n), rng.uniform(100, 1200, n))]
    g = graph_of(rows_instance(rows, uavs=1))
    seq = [(int(r), bool(v)) for r, v in zip(rng.permutation(n), rng.integers(0, 2, n))]
    lim = float(rng.uniform(0.3, 0.8)) * g.flight(0, seq)
    lim = max(lim, max(g.flight(0, [x]) for x in seq))  # every row flyable alone
    swap = float(rng.uniform(0.0, 5.0))
    g = replace(g, max_flight_time_min=lim, battery_swap_min=swap)
    cut = cut_sorties(g, 0, seq)
    assert [x for part in cut for x in part] == seq
    assert all(g.flight(0, part) <= lim + 1e-9 for part in cut)
    cost = sum(g.flight(0, part) for part in cut) + swap * (len(cut) - 1)
    assert cost == pytest.approx(_best_cut_by_brute_force(g, seq, lim, swap), rel=1e-12)


def test_flight_budget_is_the_best_sortie_count():
    """flight_budget(room) = max over sortie counts n of min(n limit, room - (n - 1) swap), and grows with room."""
    import numpy as np

    from cppmodel.routing.sorties import flight_budget, sortie_flights

    g = replace(graph_of(rows_instance(ROWS, uavs=1, max_flight=7.0)), battery_swap_min=3.0)
    rooms = np.linspace(0.0, 80.0, 801)
    want = [max(min(n * 7.0, r - 3.0 * (n - 1)) for n in range(1, 30)) for r in rooms]
    got = flight_budget(g, rooms)
    assert got == pytest.approx(want, abs=1e-12) and (np.diff(got) >= -1e-12).all()
    assert flight_budget(replace(g, battery_swap_min=None), rooms) == pytest.approx(np.minimum(rooms, 7.0))
    flights = sortie_flights(g, rooms)  # full batteries one after another: the bounds' sorties
    assert flights.sum(axis=1) == pytest.approx(want, abs=1e-9) and flights.max() <= 7.0
    assert (np.diff(flights, axis=1) <= 1e-12).all() and (np.diff(flights, axis=0) >= -1e-12).all()


def _time_in_sorties(g, k, cut):
    """UAV k's (0-based) time flying the sorties ``cut``: its delay, every flight and the swaps between."""
    return g.delay(k + 1) + sum(g.flight(k, s) for s in cut) + g.battery_swap_min * (len(cut) - 1)


def _sortie_optimum(g, prio=None):
    """The optimum with sorties by brute force: every assignment of rows to UAVs, every order and
    direction of each UAV's rows, each cut into sorties optimally (cut_sorties, itself brute-forced).
    With ``prio`` (targets first): each UAV's target rows come first, in priority order, entered
    from their fixed ends, at most ``max_per_uav`` targets each."""
    import math

    from cppmodel.routing.sorties import cut_sorties

    R, M = g.n_rows, g.uavs
    rank = {r: i for i, r in enumerate(prio.rows)} if prio is not None else {}
    best_of = {}

    def targets_first(perm, dirs):
        mine = [i for i, r in enumerate(perm) if r in rank]
        return (mine == list(range(len(mine))) and [rank[perm[i]] for i in mine] == sorted(rank[perm[i]] for i in mine)
                and all(dirs[i] == prio.reversed[rank[perm[i]]] for i in mine))

    def time_of(k, rows):
        if not rows:
            return 0.0
        key = (k, rows)
        if key not in best_of:
            best = math.inf
            if prio is not None and prio.max_per_uav is not None and \
                    sum(prio.counts[rank[r]] for r in rows if r in rank) > prio.max_per_uav:
                best_of[key] = best
                return best
            for perm in itertools.permutations(rows):
                for dirs in itertools.product((False, True), repeat=len(perm)):
                    if rank and not targets_first(perm, dirs):
                        continue
                    cut = cut_sorties(g, k, list(zip(perm, dirs)))
                    if cut is not None:
                        best = min(best, _time_in_sorties(g, k, cut))
            best_of[key] = best
        return best_of[key]

    return min(max(time_of(k, tuple(r for r in range(R) if a[r] == k)) for k in range(M))
               for a in itertools.product(range(M), repeat=R))


@pytest.mark.parametrize("seed", range(24))
def test_bounds_with_sorties_below_the_sortie_optimum(seed):
    """With a flight limit and battery swaps, each bound (counting sorties and swaps) stays at or
    below the brute-force optimum with sorties, and never below the one-battery bound."""
    import numpy as np

    from cppmodel.bounds import lower_bound, out_and_back, reach, workload

    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(3, 6)), int(rng.integers(1, 3))
    rows = [((100.0 + float(x), 150.0 * i + 100.0), (100.0 + float(x) + float(ln), 150.0 * i + 100.0))
            for i, (x, ln) in enumerate(zip(rng.uniform(0, 300, n), rng.uniform(400, 1500, n)))]
    g0 = graph_of(rows_instance(rows, uavs=m, operators=1))
    alone = max(g0.flight(0, [(r, False)]) for r in range(n))
    lim = float(rng.uniform(1.0, 2.0)) * alone
    g = replace(g0, max_flight_time_min=lim, battery_swap_min=float(rng.uniform(1.0, 8.0)))
    best = _sortie_optimum(g)
    for bound in (out_and_back, workload, reach):
        assert bound(g) <= best * (1 + 1e-9), bound.__name__
    assert lower_bound(g)[0] >= lower_bound(replace(g, max_flight_time_min=None))[0] - 1e-9


def test_every_sortie_pays_its_way_out_and_home():
    """Rows 3 km off the launch point, a battery that flies about two of them per sortie: every
    sortie flies out and home, so the bounds count those legs once per sortie (by hand: n sorties
    of at most the limit fly the rows L and n legs of at least 2 y_min, n >= L / (v limit - 2 y_min)),
    and stay below the sortie optimum of the brute force."""
    import math

    from cppmodel.bounds import lower_bound, reach, workload

    rows = [((0.0, 3000.0 + 150 * i), (1500.0, 3000.0 + 150 * i)) for i in range(5)]
    g = replace(graph_of(rows_instance(rows, uavs=1, max_flight=12.0)), battery_swap_min=3.0)
    v, lim, swap = float(g.airspeed[0]), 12.0, 3.0
    length, climb = 5 * 1500.0, 2 * 3000.0
    n = math.ceil(length / (v * lim - climb))
    by_hand = g.delay(1) + (length + n * climb) / v + (n - 1) * swap
    assert n == 3 and reach(g) >= by_hand - 1e-9 and workload(g) >= by_hand - 1e-9
    assert lower_bound(g)[0] <= _sortie_optimum(g) * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(24))
def test_exact_plans_sorties_at_the_brute_force_optimum(seed):
    """With a flight limit and battery swaps (no targets) the DP's sortie tables give the brute-force
    optimum with sorties, whatever its chunking and pruning; its plan flies that many sorties."""
    import numpy as np

    from cppmodel.methods.exact import solve_exact

    rng = np.random.default_rng(500 + seed)
    n, m = int(rng.integers(3, 6)), int(rng.integers(1, 3))
    rows = [((100.0 + float(x), 150.0 * i + 100.0), (100.0 + float(x) + float(ln), 150.0 * i + 100.0))
            for i, (x, ln) in enumerate(zip(rng.uniform(0, 300, n), rng.uniform(400, 1500, n)))]
    g0 = graph_of(rows_instance(rows, uavs=m, operators=1))
    alone = max(g0.flight(0, [(r, False)]) for r in range(n))
    g = replace(g0, max_flight_time_min=float(rng.uniform(1.0, 2.0)) * alone,
                battery_swap_min=float(rng.uniform(0.0, 8.0)))
    best = _sortie_optimum(g)
    for kw in ({}, {"low_bits": 1, "prune": False}):
        plan = solve_exact(g, **kw)
        assert plan.status == "optimal" and plan.makespan_min == pytest.approx(best, rel=1e-9)
        assert plan_problems(plan, g) == [] and plan.stats["planned_sorties"]


@pytest.mark.parametrize("seed", range(16))
def test_priority_exact_plans_sorties_at_the_brute_force_optimum(seed):
    """With targets, battery swaps and a cap per UAV, priority-exact's sortie tables (target rows
    opening the first sortie, or the first few) give the brute-force optimum with targets first."""
    import numpy as np

    from cppmodel.methods.exact import solve_exact
    from cppmodel.plans.targets import PriorityRows, targets_first_ok

    rng = np.random.default_rng(900 + seed)
    n, m = int(rng.integers(3, 6)), int(rng.integers(1, 3))
    rows = [((100.0 + float(x), 150.0 * i + 100.0), (100.0 + float(x) + float(ln), 150.0 * i + 100.0))
            for i, (x, ln) in enumerate(zip(rng.uniform(0, 300, n), rng.uniform(400, 1500, n)))]
    g0 = graph_of(rows_instance(rows, uavs=m, operators=1))
    alone = max(g0.flight(0, [(r, v)]) for r in range(n) for v in (False, True))
    g = replace(g0, max_flight_time_min=float(rng.uniform(1.0, 2.0)) * alone,
                battery_swap_min=float(rng.uniform(0.0, 8.0)))
    t = int(rng.integers(1, 4))
    chosen = [int(r) for r in rng.choice(n, t, replace=False)]
    prio = PriorityRows(tuple(chosen), tuple(bool(v) for v in rng.integers(0, 2, t)),
                        tuple(int(c) for c in rng.integers(1, 3, t)), int(rng.integers(2, 5)) if seed % 2 else None)
    best = _sortie_optimum(g, prio)
    plan = solve_exact(g, prio=prio)
    if not np.isfinite(best):
        assert not plan.has_routes
        return
    assert plan.status == "optimal" and plan.makespan_min == pytest.approx(best, rel=1e-9)
    assert plan_problems(plan, g) == [] and not targets_first_ok(plan, prio)


@pytest.mark.parametrize("seed", range(16))
def test_split_in_sorties_is_the_best_contiguous_split(seed):
    """For a fixed order of rows, split_in_sorties's makespan is the least over every way of giving
    consecutive blocks to the UAVs in launch order, each block's time counted with its best sorties;
    on odd seeds some UAVs first fly target rows of their own (heads), which stay theirs and first."""
    import math

    import numpy as np

    from cppmodel.routing.sorties import split_in_sorties

    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(3, 8)), int(rng.integers(2, 4))
    rows = [((100.0 + float(x), 150.0 * i + 100.0), (100.0 + float(x) + float(ln), 150.0 * i + 100.0))
            for i, (x, ln) in enumerate(zip(rng.uniform(0, 300, n), rng.uniform(400, 1500, n)))]
    g0 = graph_of(rows_instance(rows, uavs=m, operators=int(rng.integers(1, 3))))
    alone = max(g0.flight(0, [(r, False)]) for r in range(n))
    g = replace(g0, max_flight_time_min=float(rng.uniform(1.0, 2.5)) * alone,
                battery_swap_min=float(rng.uniform(0.5, 6.0)))
    seq = [(int(r), bool(v)) for r, v in zip(rng.permutation(n), rng.integers(0, 2, n))]
    heads = [[] for _ in range(m)]
    if seed % 2:  # the first rows of seq become heads of random UAVs
        for x in seq[:2]:
            heads[int(rng.integers(0, m))].append(x)
        seq = seq[2:]
    n = len(seq)

    def block_time(k, block):
        return _time_in_sorties(g, k, cut_sorties(g, k, block)) if block else 0.0

    best = math.inf
    for cuts in itertools.combinations_with_replacement(range(n + 1), m - 1):
        bounds = (0, *cuts, n)
        best = min(best, max(block_time(k, heads[k] + seq[bounds[k]:bounds[k + 1]]) for k in range(m)))
    found = split_in_sorties(g, seq, heads)
    assert found is not None and [b[:len(h)] for b, h in zip(found[1], heads)] == heads
    assert [x for b, h in zip(found[1], heads) for x in b[len(h):]] == seq
    assert max(block_time(k, b) for k, b in enumerate(found[1])) == pytest.approx(best, rel=1e-6)
    assert found[0] == pytest.approx(best, rel=1e-6)


def test_sorties_without_targets_are_cut_again_with_the_swaps():
    """exact's one-battery optimum cut into sorties is cut again between the UAVs with the swaps
    counted where that is shorter (several minutes on these), passes the checker, and is never
    shorter than the optimum with sorties (exact plans those itself)."""
    import numpy as np

    from conftest import parallel_rows
    from cppmodel.methods.exact import solve_exact
    from cppmodel.sortieplan import in_sorties

    shorter = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        inst = rows_instance(parallel_rows(rng, int(rng.integers(8, 12))), uavs=int(rng.integers(2, 4)),
                             operators=1, max_flight=float(rng.uniform(6, 12)))
        inst = replace(inst, fleet=replace(inst.fleet, battery_swap_min=float(rng.uniform(2, 8))))
        g = graph_of(inst)
        optimum = run(inst, "exact").plan
        if not optimum.has_routes:  # a row no battery can fly
            continue
        plan = in_sorties(solve_exact(replace(g, max_flight_time_min=None)), g)
        assert plan_problems(plan, g) == [] and plan.makespan_min >= optimum.makespan_min - 1e-9
        before = plan.stats.get("sortie_resplit_from_min")
        if before is not None:
            assert plan.makespan_min < before - 1e-9 and plan.bound_min <= plan.makespan_min
            shorter += 1
    assert shorter >= 2


def test_targets_first_sorties_are_cut_again_keeping_each_owners_targets_first():
    """With targets, priority-exact's one-battery optimum in sorties is cut again with the swaps counted
    where that is shorter, each owner still flying its target rows first, and is never shorter than
    priority-exact's optimum with sorties (which the pipeline now plans)."""
    import numpy as np

    from conftest import parallel_rows
    from cppmodel.methods.exact import solve_exact
    from cppmodel.sortieplan import in_sorties
    from cppmodel.plans.targets import priority_rows, targets_first_ok

    shorter = 0
    for seed in range(8):
        rng = np.random.default_rng(seed)
        rows = parallel_rows(rng, int(rng.integers(8, 12)))
        targets = [{"name": f"t{i}", "position": [(rows[r][0][0] + rows[r][1][0]) / 2, rows[r][0][1]],
                    "priority": i + 1} for i, r in enumerate(rng.choice(len(rows), 2, replace=False))]
        inst = rows_instance(rows, uavs=int(rng.integers(2, 4)), operators=1, max_flight=float(rng.uniform(6, 12)),
                             targets=targets)
        inst = replace(inst, fleet=replace(inst.fleet, battery_swap_min=float(rng.uniform(2, 8))))
        optimum = run(inst, "priority-exact")
        if not optimum.plan.has_routes:  # a row no battery can fly
            continue
        prio = priority_rows(inst, optimum.sweep.rows, optimum.rule, 3)
        assert not targets_first_ok(optimum.plan, prio) and optimum.plan.status == "optimal"
        g = optimum.graph
        plan = in_sorties(solve_exact(replace(g, max_flight_time_min=None), prio=prio), g, prio)
        assert plan_problems(plan, g) == [] and not targets_first_ok(plan, prio)
        assert plan.makespan_min >= optimum.plan.makespan_min - 1e-9
        before = plan.stats.get("sortie_resplit_from_min")
        shorter += before is not None and plan.makespan_min < before - 1e-9
    assert shorter >= 1


def test_sorties_are_shown_in_the_map_and_the_geojson(tmp_path):
    """The HTML map's table has a sorties column and the GeoJSON routes carry each UAV's sortie flights."""
    d, proc = cli_json("solve", sortie_instance(tmp_path), "--method", "exact", "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    (page,) = (tmp_path / "out").glob("*.html")
    flights = ", ".join(f"{f:.2f}" for f in d["uavs"][0]["sorties"])
    assert "sorties (flight min each)" in page.read_text() and flights in page.read_text()
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(d))
    assert cli("export", plan, "--format", "geojson", "--out", tmp_path / "m", "--origin", "114.5,10.4",
               "--altitude", "80").returncode == 0
    (gj,) = (tmp_path / "m").glob("*.geojson")
    routes = [f for f in json.loads(gj.read_text())["features"] if f["properties"].get("kind") == "route"]
    assert routes[0]["properties"]["sorties"] == d["uavs"][0]["sorties"]


def _battery_instance(seed, targets=()):
    """8-16 ragged parallel rows, 2-3 UAVs, a battery that flies a third to a half of a UAV's share
    (but every row out and back)."""
    import numpy as np

    from conftest import parallel_rows
    from cppmodel.routing.sorties import worst_row

    rng = np.random.default_rng(seed)
    inst = rows_instance(parallel_rows(rng, int(rng.integers(8, 17))), uavs=int(rng.integers(2, 4)),
                         operators=int(rng.integers(1, 3)), targets=targets)
    share = run(inst, "serpentine").plan.makespan_min
    lim = max(1.15 * worst_row(graph_of(inst))[1], share * float(rng.uniform(0.33, 0.5)))
    return replace(inst, fleet=replace(inst.fleet, max_flight_time_min=lim, battery_swap_min=float(rng.uniform(1, 5))))


@pytest.mark.parametrize("seed", range(6))
def test_a_plan_for_the_fleet_of_sorties_lands_no_later_than_it_says(seed):
    """Sortie i of UAV k becomes a UAV launched at d_k + i (limit + swap); each UAV flying its
    sorties' rows in turn, cut optimally, keeps the limit and lands no later than the fleet's
    plan says its last sortie does."""
    from cppmodel.methods.fast import FastParams, solve_fast
    from cppmodel.routing.sorties import join_sorties, sortie_fleet

    inst = _battery_instance(seed)
    g = graph_of(inst)
    lim, swap = g.max_flight_time_min, g.battery_swap_min
    horizon = 2 * run(inst, "serpentine").plan.makespan_min
    fleet, owners = sortie_fleet(g, horizon)
    delays = [fleet.delay(j + 1) for j in range(fleet.uavs)]
    assert delays == sorted(delays) and fleet.battery_swap_min is None and fleet.max_flight_time_min == lim
    for j, (k, i) in enumerate(owners):
        assert delays[j] == pytest.approx(g.delay(k + 1) + i * (lim + swap)) and delays[j] < horizon
        assert fleet.airspeed[j] == g.airspeed[k]
    plan = solve_fast(fleet, params=FastParams(iterations=30, swaps=1))
    assert plan.has_routes and all(u.flight_min <= lim + 1e-9 for u in plan.uavs)
    real = join_sorties(owners, plan.sequences(), g.uavs)
    assert sorted(r for seq in real for r, _ in seq) == list(range(g.n_rows))
    for k, seq in enumerate(real):
        said = [u.time_min for j, u in enumerate(plan.uavs) if owners[j][0] == k and u.rows]
        if said:
            assert _time_in_sorties(g, k, cut_sorties(g, k, seq)) <= max(said) + 1e-9


def test_fast_plans_the_fleet_of_sorties_where_that_is_shorter(monkeypatch):
    """fast also plans the fleet of sorties and keeps that plan where it is shorter than its
    one-battery plan cut into sorties (several of these); never longer, always checked."""
    import cppmodel.pipeline as pipeline

    shorter = 0
    for seed in range(8):
        inst = _battery_instance(seed)
        r = run(inst, "fast")
        assert plan_problems(r.plan, r.graph) == []
        with monkeypatch.context() as mp:
            mp.setattr(pipeline, "SORTIE_FLEET_METHODS", ())
            alone = run(inst, "fast").plan
        assert r.plan.makespan_min <= alone.makespan_min + 1e-9
        if r.plan.stats.get("sortie_fleet_from_min") is not None:
            assert r.plan.stats["sortie_fleet_from_min"] == pytest.approx(alone.makespan_min)
            assert "each sortie planned as a UAV of its own" in r.plan.message
            shorter += r.plan.makespan_min < alone.makespan_min - 1e-9
    assert shorter >= 2


def test_targets_first_with_the_fleet_of_sorties(monkeypatch):
    """With targets the fleet plans the other rows and each owner flies its targets first, as in the
    one-battery plan: never longer, targets first (the pipeline checks), shorter on some."""
    import cppmodel.pipeline as pipeline
    from cppmodel.plans.targets import targets_first_ok

    shorter = 0
    for seed in range(6):
        inst = _battery_instance(seed)
        rows = inst.rows
        picks = [rows[i] for i in (0, len(rows) // 2)]
        inst = _battery_instance(seed, targets=[{"name": f"t{n}", "position": [(w.start[0] + w.end[0]) / 2,
                                                                            w.start[1]], "priority": n + 1}
                                                for n, w in enumerate(picks)])
        r = run(inst, "fast")
        assert not targets_first_ok(r.plan, pipeline.priority_rows(inst, r.sweep.rows, r.rule, 3))
        with monkeypatch.context() as mp:
            mp.setattr(pipeline, "SORTIE_FLEET_METHODS", ())
            alone = run(inst, "fast").plan
        assert r.plan.makespan_min <= alone.makespan_min + 1e-9
        shorter += r.plan.makespan_min < alone.makespan_min - 1e-9
    assert shorter >= 3


def test_fleet_planned_targets_first_flies_the_owning_sorties_first(monkeypatch):
    """The second candidate alone (fast plans the fleet of sorties targets first, each UAV flying its
    sorties that own targets first): every plan passes the checker and targets first (the pipeline
    raises otherwise), and it is the one kept on some of these."""
    import cppmodel.sortieplan as sortieplan

    kept = 0
    for seed in range(6):
        rows = _battery_instance(seed).rows
        picks = [rows[i] for i in (0, len(rows) // 2, len(rows) - 1)]
        inst = _battery_instance(seed, targets=[{"name": f"t{n}", "position": [(w.start[0] + w.end[0]) / 2,
                                                                            w.start[1]], "priority": n + 1}
                                                for n, w in enumerate(picks)])
        with monkeypatch.context() as mp:
            mp.setattr(sortieplan, "_heads_alone", lambda *a: (None, 0.0))
            r = run(inst, "fast")
        assert plan_problems(r.plan, r.graph) == []
        kept += r.plan.stats.get("sortie_fleet_from_min") is not None
    assert kept >= 2


def test_owned_first_puts_every_target_row_first_in_priority_order():
    """A UAV's sorties end to end: the sorties owning targets first (by their best priority), all its
    target rows opening the first in priority order, the rest in their sorties' order; None over the cap."""
    from cppmodel.plans.targets import PriorityRows
    from cppmodel.sortieplan import _owned_first

    prio = PriorityRows(rows=(7, 5, 9), reversed=(True, False, False), counts=(1, 2, 1), max_per_uav=3)
    sorties = [[(3, False)], [(5, False), (1, True)], [(7, True), (2, False)]]
    assert _owned_first(prio, sorties) == [(7, True), (5, False), (2, False), (1, True), (3, False)]
    assert _owned_first(prio, [[(3, False)], [(2, True)]]) == [(3, False), (2, True)]
    assert _owned_first(prio, [[(7, True)], [(5, False), (9, False)]]) is None  # 4 targets over a cap of 3


@pytest.mark.parametrize("seed", [1, 5, 6, 7, 8, 11])  # 2-3 UAVs, 4 rows or more
def test_a_uavs_second_owning_sortie_goes_whole_to_a_uav_that_owns_none(seed):
    """UAV 1 holds targets in two sorties: the one of lower priority goes whole to another UAV that owns
    none (for nothing or for one of its sorties, the least later time of the two, by brute force); no
    row is lost, each UAV then owns targets in one sortie at most."""
    from cppmodel.plans.targets import PriorityRows
    from cppmodel.sortieplan import _one_owner_sortie_each

    g = _tight_battery(seed)
    R = g.n_rows
    prio = PriorityRows(rows=(0, 1), reversed=(False, False), counts=(1, 1), max_per_uav=None)
    per = [[[(0, False)], [(1, False)]] + [[(r, False)] for r in range(2, R, 2)],
           [[(r, False)] for r in range(3, R, 2)]] + [[] for _ in range(g.uavs - 2)]

    def time(k, sorties):
        return g.delay(k + 1) + sum(g.flight(k, q) for q in sorties) + g.battery_swap_min * (len(sorties) - 1) \
            if sorties else 0.0

    out = _one_owner_sortie_each(g, prio, per)
    assert sorted(x for mine in out for q in mine for x in q) == [(r, False) for r in range(R)]
    assert all(sum(any(r in (0, 1) for r, _ in q) for q in mine) <= 1 for mine in out)
    best = min(max(time(0, [q for q in per[0] if q != [(1, False)]] + ([b] if b else [])),
                   time(j, [q for q in per[j] if q != b] + [[(1, False)]]))
               for j in range(1, g.uavs) for b in [None] + per[j])
    moved = [j for j in range(1, g.uavs) if [(1, False)] in out[j]]
    assert len(moved) == 1 and max(time(0, out[0]), time(moved[0], out[moved[0]])) == pytest.approx(best, rel=1e-12)


MIXED_ROWS = [((80.936, 75.0), (849.168, 75.0)), ((4.958, 225.0), (1775.924, 225.0)),
              ((273.827, 375.0), (1527.963, 375.0)), ((218.849, 525.0), (1452.350, 525.0)),
              ((280.522, 675.0), (1779.024, 675.0))]


@pytest.mark.parametrize("method", ["fast", "serpentine", "gd"])
def test_a_row_only_the_faster_uav_can_fly_is_handed_to_it(method):
    """Speeds 15 and 9 m/s and a battery only the fast UAV flies the longest rows with: a method
    planning one battery may give the slow UAV such a row; the row goes to the fast UAV (found by a
    helper's fuzzing: it was no_solution, 'row 4 alone needs 4.59 min ... more than 4.75')."""
    inst = rows_instance(MIXED_ROWS, uavs=2, operators=2, speed=[15.0, 9.0], max_flight=4.751976589676252)
    inst = replace(inst, fleet=replace(inst.fleet, battery_swap_min=2.0))
    r = run(inst, method)
    assert r.plan.status == "feasible" and plan_problems(r.plan, r.graph) == []
    assert r.plan.makespan_min >= _sortie_optimum(r.graph) - 1e-9


def test_hand_over_flips_or_hands_rows_and_keeps_targets_first():
    """A row its UAV cannot fly alone is handed to a UAV that can (the one done first); a target row
    keeps its entry end, goes among its new owner's targets by priority, and only to a UAV with room
    under max_per_uav. A row's out and back takes as long either way round, even in wind."""
    from cppmodel.plans.targets import PriorityRows
    from cppmodel.routing.sorties import NoTaker, hand_over

    g = graph_of(rows_instance(MIXED_ROWS, uavs=3, operators=3, speed=[15.0, 9.0, 15.0], max_flight=4.751976589676252))
    g = replace(g, battery_swap_min=2.0)
    slow_cannot = [r for r in range(5) if min(g.flight(1, [(r, v)]) for v in (False, True)) > 4.751976589676252]
    slow_can = [r for r in range(5) if max(g.flight(1, [(r, v)]) for v in (False, True)) <= 4.751976589676252]
    assert slow_cannot and slow_can
    windy = replace(g, wind=(250.0, 150.0))
    for q in range(5):
        assert windy.flight(1, [(q, False)]) == pytest.approx(windy.flight(1, [(q, True)]), rel=1e-12)
    r = slow_cannot[0]
    seqs, moved = hand_over(g, [[(0, False)], [(r, False), (slow_can[0], False)], []])
    assert moved == [r] and seqs[1] == [(slow_can[0], False)] and [q for q, _ in seqs[2]] == [r]
    prio = PriorityRows((0, r), (False, True), (1, 1), 1)
    seqs, moved = hand_over(g, [[(0, False)], [(r, True)], []], prio)
    assert moved == [r] and seqs[0] == [(0, False)] and seqs[2] == [(r, True)]  # UAV 1 has no room left
    with pytest.raises(NoTaker) as stuck:
        hand_over(g, [[(0, False)], [(r, True)], [(3, False)]], PriorityRows((0, 3, r), (False, False, True), (1, 1, 1), 1))
    assert stuck.value.row == r
    from cppmodel.plans.plan import make_plan
    from cppmodel.sortieplan import in_sorties

    for method, advised in (("fast", "--method priority-exact plans"), ("priority", "--method fast or priority-exact")):
        plan = make_plan(replace(g, max_flight_time_min=None), [[(0, False)], [(r, True)], [(3, False)]],
                         instance="t", method=method, solver=method)
        out = in_sorties(plan, g, PriorityRows((0, 3, r), (False, False, True), (1, 1, 1), 1))
        assert out.status == "no_solution" and f"target row {r}," in out.message and advised in out.message


def test_infeasible_targets_are_named_not_the_battery():
    """With battery swaps the flight limit is no reason for infeasibility: a row holding more
    targets than a UAV may own is (it was reported as rows that 'cannot be split ... max_flight_time_min')."""
    from cppmodel.methods.exact import solve_exact
    from cppmodel.plans.targets import PriorityRows

    g = replace(graph_of(rows_instance(ROWS, uavs=2, max_flight=7.0)), battery_swap_min=3.0)
    plan = solve_exact(g, prio=PriorityRows((0, 3), (False, False), (2, 1), 1))
    assert plan.status == "infeasible" and "one row holds 2" in plan.message
    assert "max_flight_time_min" not in plan.message


def test_the_summary_lists_each_uavs_sorties_and_swaps(tmp_path):
    """The text summary gives each UAV's sortie flights and its swaps, singular for one."""
    import re

    proc = cli("solve", sortie_instance(tmp_path), "--method", "exact")
    assert proc.returncode == 0, proc.stderr
    found = re.search(r"(\d+) sorties of [\d., ]+ min, (\d+) battery swap(s?)\b", proc.stdout)
    assert found, proc.stdout
    n, swaps, plural = int(found[1]), int(found[2]), found[3]
    assert swaps == n - 1 and (plural == "s") == (swaps > 1)


def _tight_battery(seed):
    """3-7 rows on parallel lines, 1-3 UAVs (up to 30 % faster along the launch order on one seed in
    three), a battery of 1-1.6 farthest rows of UAV 1, 0-8 min swaps."""
    import numpy as np

    rng = np.random.default_rng(900 + seed)
    n, m = int(rng.integers(3, 8)), int(rng.integers(1, 4))
    rows = [((100.0 + float(x), 150.0 * i + 100.0), (100.0 + float(x) + float(ln), 150.0 * i + 100.0))
            for i, (x, ln) in enumerate(zip(rng.uniform(0, 300, n), rng.uniform(400, 1500, n)))]
    g0 = graph_of(rows_instance(rows, uavs=m, operators=int(rng.integers(1, 3))))
    alone = max(g0.flight(0, [(r, False)]) for r in range(n))
    if seed % 3 == 1:
        g0 = replace(g0, airspeed=g0.airspeed[0] * np.linspace(1.0, 1.3, m))
    return replace(g0, max_flight_time_min=float(rng.uniform(1.0, 1.6)) * alone,
                   battery_swap_min=float(rng.uniform(0.0, 8.0)))


@pytest.mark.parametrize("seed", range(16))
def test_set_partition_finds_the_sortie_optimum(seed):
    """From the worst plan (UAV 1 flies every row in a sortie of its own), the set partition solved
    to the end gives exact's optimum with sorties (mixed airspeeds too), passes the checker, and
    says what it replaced."""
    from cppmodel.methods.exact import solve_exact
    from cppmodel.sortiesets import set_partition

    g = _tight_battery(seed)
    worst = make_plan(g, [], sorties=[[[(r, False)] for r in range(g.n_rows)]], instance="t", method="fast")
    best = solve_exact(g).makespan_min
    out = set_partition(worst, g, nodes=10**6)
    assert out.makespan_min == pytest.approx(best, rel=1e-9) and plan_problems(out, g) == []
    if best < worst.makespan_min - 1e-9:
        assert out.stats["sortie_sets_from_min"] == worst.makespan_min and "set partition" in out.message
    assert set_partition(out, g, nodes=10**6) is out  # nothing shorter: the plan is kept


def test_best_sequence_is_the_least_closed_flight():
    """best_sequence against every order and direction of a few rows (rows not parallel, in wind)."""
    import numpy as np

    from conftest import random_rows
    from cppmodel.graph import Graph
    from cppmodel.sortiesets import best_sequence

    rng = np.random.default_rng(5)
    g0 = graph_of(rows_instance(random_rows(rng, 5), uavs=1, launch=(300.0, -200.0)))
    g = Graph(g0.points, g0.airspeed, g0.setup_time_min, g0.operators, None, (120.0, -60.0))
    rows = [0, 2, 3, 4]
    seq = best_sequence(g, 0, rows)
    brute = min(g.flight(0, list(zip(p, d))) for p in itertools.permutations(rows)
                for d in itertools.product((False, True), repeat=len(rows)))
    assert sorted(r for r, _ in seq) == rows and g.flight(0, seq) == pytest.approx(brute, rel=1e-12)


@pytest.mark.parametrize("seed", range(16))
def test_set_partition_with_targets_first(seed):
    """With targets (1-3 target rows, fixed entries, a cap per UAV on odd seeds) the set partition
    solved to the end, from the worst plan (UAV 1 flies its targets first, every row in a sortie of its
    own), gives a plan the checker passes, targets first, never shorter than priority-exact's optimum
    with sorties, and equal to it wherever that optimum's owners each fly their targets in one sortie
    (the plans the partition holds)."""
    import numpy as np

    from cppmodel.methods.exact import solve_exact
    from cppmodel.plans.targets import PriorityRows, targets_first_ok
    from cppmodel.sortiesets import _sortie_rows, set_partition

    g = _tight_battery(seed)
    rng = np.random.default_rng(40 + seed)
    t = int(rng.integers(1, min(3, g.n_rows) + 1))
    chosen = [int(r) for r in rng.choice(g.n_rows, t, replace=False)]
    counts = tuple(int(c) for c in rng.integers(1, 3, t))
    prio = PriorityRows(tuple(chosen), tuple(bool(v) for v in rng.integers(0, 2, t)), counts,
                        int(rng.integers(sum(counts), sum(counts) + 2)) if seed % 2 else None)
    first = [[(r, v)] for r, v in zip(prio.rows, prio.reversed)]
    worst = make_plan(g, [], sorties=[first + [[(r, False)] for r in range(g.n_rows) if r not in chosen]],
                      instance="t", method="fast")
    best = solve_exact(g, prio=prio)
    if not best.has_routes:  # a target row no battery flies from its fixed end
        return
    out = set_partition(worst, g, prio, nodes=10**6)
    assert plan_problems(out, g) == [] and not targets_first_ok(out, prio)
    assert out.makespan_min >= best.makespan_min * (1 - 1e-9)
    held = all(sum(any(r in chosen for r in rows) for rows in _sortie_rows(g, u)) <= 1 for u in best.uavs)
    if held:
        assert out.makespan_min == pytest.approx(best.makespan_min, rel=1e-9)


def test_set_partition_over_the_sets_of_least_reduced_cost(monkeypatch):
    """Above MAX_BINARIES only the sets of least reduced cost in the bound's LP are offered: the
    plan still passes the checker, is never longer than the one given, and on most of these
    instances is shorter than every row flown alone."""
    import cppmodel.sortiesets as ss
    from cppmodel.bounds.flysets import flyable_sets

    restricted = shorter = 0
    for seed in range(16):
        g = _tight_battery(seed)
        worst = make_plan(g, [], sorties=[[[(r, False)] for r in range(g.n_rows)]], instance="t", method="fast")
        cap = g.uavs * 2 * g.n_rows
        monkeypatch.setattr(ss, "MAX_BINARIES", cap)
        out = ss.set_partition(worst, g, nodes=10**6)
        assert plan_problems(out, g) == [] and out.makespan_min <= worst.makespan_min + 1e-9
        if len(flyable_sets(g)[0]) * g.uavs > cap:
            restricted += 1
            shorter += out.makespan_min < worst.makespan_min - 1e-9
    assert restricted >= 6 and shorter >= restricted - 2


def test_set_partition_within_the_time_limit():
    """With a time limit too short for HiGHS the set partition returns the plan it was given, or a
    plan the checker passes whose message says that the limit stopped HiGHS."""
    from cppmodel.sortiesets import set_partition

    g = _tight_battery(6)
    worst = make_plan(g, [], sorties=[[[(r, False)] for r in range(g.n_rows)]], instance="t", method="fast")
    out = set_partition(worst, g, nodes=10**6, wall_s=1e-6)
    assert out is worst or ("time limit" in out.message and plan_problems(out, g) == [])
    assert set_partition(worst, g, nodes=10**6, wall_s=30.0).makespan_min < worst.makespan_min
