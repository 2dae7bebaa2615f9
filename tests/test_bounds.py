"""Lower bounds of :mod:`cppmodel.bounds`: never above the exact optimum, and what the pipeline reports."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from conftest import graph_of, parallel_rows, random_rows, rows_instance
from cppmodel.bounds import lower_bound, out_and_back, reach, workload
from cppmodel.graph import Graph
from cppmodel.methods.exact import solve_exact
from cppmodel.plans.targets import PriorityRows

BOUNDS = {"out-and-back": out_and_back, "workload": workload, "reach": reach}


def instance(seed: int) -> Graph:
    """Seeded: 2-8 rows (parallel or not), 1-4 UAVs, 1-2 operators, mixed speeds, wind, launch anywhere."""
    rng = np.random.default_rng(seed)
    n, uavs, ops = int(rng.integers(2, 9)), int(rng.integers(1, 5)), int(rng.integers(1, 3))
    rows = parallel_rows(rng, n) if seed % 3 else random_rows(rng, n)
    g = graph_of(rows_instance(rows, uavs=uavs, operators=ops, launch=tuple(rng.uniform(-800, 2000, 2)),
                               setup=float(rng.choice([0.0, 2.0, 5.0]))))
    v = g.airspeed * (rng.uniform(0.7, 1.4, uavs) if seed % 4 == 1 else 1.0)
    wind = tuple(float(w) for w in rng.uniform(-0.35, 0.35, 2) * float(v.min())) if seed % 2 else (0.0, 0.0)
    return Graph(g.points, v, g.setup_time_min, g.operators, None, wind)


@pytest.mark.parametrize("seed", range(0, 120, 10))
def test_every_bound_below_the_optimum(seed):
    """Each bound stays at or below exact's optimum on ten seeded instances."""
    for s in range(seed, seed + 10):
        g = instance(s)
        best = solve_exact(g).makespan_min
        for name, bound in BOUNDS.items():
            assert bound(g) <= best * (1 + 1e-9), f"{name} above the optimum on instance {s}"


def _limited(g0: Graph):
    """g0 with a flight limit that binds (raises the optimum) and can still be kept, and the optimum; else None."""
    free = solve_exact(g0)
    longest = max(u.flight_min for u in free.uavs)
    for factor in (0.99, 0.97, 0.95, 0.9):
        g = dataclasses.replace(g0, max_flight_time_min=factor * longest)
        best = solve_exact(g)
        if best.has_routes and best.makespan_min > free.makespan_min + 1e-6:
            return g, best.makespan_min
    return None


@pytest.mark.parametrize("seed", range(0, 60, 20))
def test_bounds_below_the_optimum_with_a_flight_limit(seed):
    """A binding flight limit raises the optimum; each bound, which may use the limit, stays below it."""
    checked = 0
    for s in range(seed, seed + 20):
        found = _limited(instance(s))
        if found is None:
            continue
        g, best = found
        checked += 1
        for name, bound in BOUNDS.items():
            assert bound(g) <= best * (1 + 1e-9), f"{name} above the optimum on instance {s} with a flight limit"
    assert checked >= 5  # the test is about bounds under a limit, not about instances without one


def _targets(g: Graph, rng) -> PriorityRows:
    """Three target rows of 2, 1 and 2 targets, at most three per UAV: two owners at least."""
    rows = tuple(int(r) for r in rng.choice(g.n_rows, size=3, replace=False))
    return PriorityRows(rows, tuple(bool(v) for v in rng.integers(0, 2, 3)), (2, 1, 2), 3)


@pytest.mark.parametrize("seed", range(0, 60, 20))
def test_bounds_below_the_targets_first_optimum(seed):
    """With targets first (fixed entries, at most max_per_uav targets each, so several owners) each
    bound stays below priority-exact's optimum."""
    checked = 0
    for s in range(seed, seed + 20):
        g = instance(s)
        if g.n_rows < 3 or g.uavs < 2:
            continue
        prio = _targets(g, np.random.default_rng(s))
        best = solve_exact(g, prio=prio)
        assert best.has_routes
        checked += 1
        for name, bound in BOUNDS.items():
            assert bound(g, prio) <= best.makespan_min * (1 + 1e-9), f"{name} above the optimum on instance {s}"
    assert checked >= 8


@pytest.mark.parametrize("seed", range(6))
def test_targets_that_need_two_owners_raise_the_workload_bound(seed):
    """Long launch delays make one UAV the workload bound's best count; targets that need two
    owners raise it to two UAVs' share, still below priority-exact's optimum."""
    rng = np.random.default_rng(seed)
    g = graph_of(rows_instance(parallel_rows(rng, 5), uavs=3, operators=1, setup=float(rng.uniform(15, 40))))
    prio = _targets(g, rng)
    best = solve_exact(g, prio=prio).makespan_min
    assert workload(g) < workload(g, prio) <= best * (1 + 1e-9)


def test_reach_needs_parallel_rows():
    """The reach bound says nothing (0) when rows are not parallel, and is positive when they are."""
    rng = np.random.default_rng(0)
    assert reach(graph_of(rows_instance(random_rows(rng, 6)))) == 0.0
    assert reach(graph_of(rows_instance(parallel_rows(rng, 6)))) > 0.0


def test_lower_bound_names_its_argument():
    """lower_bound returns the largest bound and its name."""
    g = graph_of(rows_instance(parallel_rows(np.random.default_rng(1), 30), uavs=4, operators=2,
                               launch=(-300.0, -300.0)))
    value, name = lower_bound(g)
    assert name in BOUNDS and value == pytest.approx(max(b(g) for b in BOUNDS.values()))


def test_reach_is_tight_on_a_long_area():
    """On 300 parallel rows the reach bound is within 5 % of a fast plan (it models what dominates)."""
    from cppmodel.methods.fast import FastParams, solve_fast

    rng = np.random.default_rng(2)
    rows = [((float(rng.uniform(0, 300)), 75.0 + 150 * i), (float(rng.uniform(2000, 2600)), 75.0 + 150 * i))
            for i in range(300)]
    g = graph_of(rows_instance(rows, uavs=10, operators=2, launch=(-300.0, -300.0)))
    plan = solve_fast(g, params=FastParams(iterations=20))
    assert reach(g) <= plan.makespan_min
    assert reach(g) >= 0.95 * plan.makespan_min


@pytest.mark.parametrize("seed", range(0, 60, 6))
def test_reach_in_wind_below_the_optimum(seed):
    """Parallel rows in winds up to half the airspeed, from any side, mixed speeds: reach <= exact."""
    for s in range(seed, seed + 6):
        rng = np.random.default_rng(1000 + s)
        n, uavs = int(rng.integers(2, 8)), int(rng.integers(1, 4))
        g = graph_of(rows_instance(parallel_rows(rng, n), uavs=uavs, operators=int(rng.integers(1, 3)),
                                   launch=tuple(rng.uniform(-1500, 3000, 2)), setup=float(rng.choice([0.0, 2.0]))))
        v = g.airspeed * rng.uniform(0.7, 1.4, uavs)
        ang, w = rng.uniform(0, 2 * np.pi), rng.uniform(0.05, 0.5) * float(v.min())
        g = Graph(g.points, v, g.setup_time_min, g.operators, None, (w * np.cos(ang), w * np.sin(ang)))
        assert reach(g) <= solve_exact(g).makespan_min * (1 + 1e-9), f"instance {s}"


def test_reach_in_wind_is_tight_on_a_long_area():
    """With a 3 m/s wind across 200 parallel rows the reach bound is within 6 % of a fast plan."""
    from cppmodel.methods.fast import FastParams, solve_fast

    rng = np.random.default_rng(3)
    rows = [((float(rng.uniform(0, 300)), 75.0 + 150 * i), (float(rng.uniform(2000, 2600)), 75.0 + 150 * i))
            for i in range(200)]
    g = graph_of(rows_instance(rows, uavs=10, operators=2, launch=(-300.0, -300.0)))
    w = 3.0 * 60.0 / np.sqrt(2.0)  # m/min, from the south-west
    g = Graph(g.points, g.airspeed, g.setup_time_min, g.operators, None, (w, w))
    plan = solve_fast(g, params=FastParams(iterations=20))
    assert reach(g) <= plan.makespan_min
    assert reach(g) >= 0.94 * plan.makespan_min


def test_reach_sees_rows_far_along_the_rows():
    """A comb 4.4 km wide and 0.75 km tall: the far teeth cost their out-and-back, which reach mixes in."""
    teeth = [(0, 633), (1140, 1808), (2279, 2811), (3419, 4085)]
    rows = [((0.0, 75.0), (4366.0, 75.0))]
    for y, n in ((225.0, 4), (375.0, 4), (525.0, 3), (675.0, 2)):
        rows += [((float(a), y), (float(b), y)) for a, b in (teeth[:n - 1] + [teeth[3]] if n < 4 else teeth)]
    g = graph_of(rows_instance(rows, uavs=3, operators=2, launch=(-300.0, -300.0)))
    best = solve_exact(g).makespan_min
    assert reach(g) <= best * (1 + 1e-9)
    assert reach(g) >= 0.85 * best  # 0.65 from the reach across alone


def test_pipeline_reports_the_bound_beyond_the_dp():
    """Above the DP's size the pipeline attaches lower_bound's value, its name and the gap."""
    from cppmodel.config import Config
    from cppmodel.pipeline import run

    rng = np.random.default_rng(4)
    inst = rows_instance(parallel_rows(rng, 24), uavs=3, operators=2, launch=(-300.0, -300.0))
    res = run(inst, "fast", Config(sections={"fast": {"iterations": 20}}))
    p = res.plan
    value, name = lower_bound(res.graph)
    assert p.stats["bound_from"] == name and p.bound_min == pytest.approx(value)
    assert 0.0 <= p.gap < 1.0 and p.bound_min <= p.makespan_min


def test_workload_is_exact_on_a_square_loop():
    """One UAV, four rows along a square's sides with 10 m gaps at the corners, launch off a corner:
    the optimal loop leaves every row by its least exit, so the workload bound equals the optimum
    (a bound inflated by any margin would exceed it)."""
    rows = [((10.0, 0.0), (990.0, 0.0)), ((1000.0, 10.0), (1000.0, 990.0)),
            ((990.0, 1000.0), (10.0, 1000.0)), ((0.0, 990.0), (0.0, 10.0))]
    g = graph_of(rows_instance(rows, uavs=1, operators=1, launch=(-5.0, -5.0)))
    best = solve_exact(g).makespan_min
    assert workload(g) == pytest.approx(best, rel=1e-12)
    assert max(b(g) for b in BOUNDS.values()) <= best * (1 + 1e-12)


# ------------------------------------------------------------ the flyable-set bound (battery swaps)

def _battery(seed: int) -> Graph:
    """instance(seed) with a battery of 1-2.5 times its farthest row's out and back, and 0-8 min swaps."""
    from cppmodel.routing.split import row_out_and_back

    g = instance(seed)
    rng = np.random.default_rng(10_000 + seed)
    alone = float(np.minimum(*row_out_and_back(g)).min(axis=0).max())
    return dataclasses.replace(g, max_flight_time_min=alone * float(rng.uniform(1.0, 2.5)),
                               battery_swap_min=float(rng.uniform(0.0, 8.0)))


@pytest.mark.parametrize("seed", range(0, 200, 25))
def test_flyable_bound_below_the_sortie_optimum(seed):
    """On 25 seeded instances each (mixed speeds, wind, rows parallel or not, batteries of 1-2.5
    farthest rows): the flyable-set bound stays at or below exact's optimum with sorties, and on
    some of them it is above every cheap bound (it is the bound that counts whole rows per battery)."""
    from cppmodel.bounds.flyable import flyable_bound

    checked = above = 0
    for s in range(seed, seed + 25):
        g = _battery(s)
        best = solve_exact(g)
        if not best.has_routes:
            continue
        checked += 1
        b = flyable_bound(g)
        assert b <= best.makespan_min * (1 + 1e-9), f"above the sortie optimum on instance {s}"
        above += b > max(bound(g) for bound in BOUNDS.values()) + 1e-9
    assert checked >= 20 and above >= 5


@pytest.mark.parametrize("seed", range(6))
def test_flyable_sets_are_every_set_one_battery_flies(seed):
    """The listing against brute force: every row set whose best closed flight (every order and
    direction, timed from coordinates) keeps the battery, and only those, with that flight."""
    from conftest import best_flight
    from cppmodel.bounds.flysets import flyable_sets

    rng = np.random.default_rng(70 + seed)
    rows = parallel_rows(rng, 6) if seed % 2 else random_rows(rng, 6)
    launch = tuple(float(x) for x in rng.uniform(-500, 1500, 2))
    g0 = graph_of(rows_instance(rows, uavs=2, launch=launch))
    wind = (float(rng.uniform(-150, 150)), float(rng.uniform(-150, 150))) if seed % 3 else (0.0, 0.0)
    v = float(g0.airspeed[0])
    speeds = np.array([v, 0.8 * v])  # the listing flies the faster UAV
    flights = {S: best_flight(rows, S, launch, v, wind=wind if any(wind) else None)
               for n in range(1, 7) for S in itertools.combinations(range(6), n)}
    lim = float(np.quantile([f for S, f in flights.items() if len(S) == 2], 0.6))
    lim = max(lim, max(flights[(r,)] for r in range(6)))
    g = dataclasses.replace(Graph(g0.points, speeds, g0.setup_time_min, g0.operators, lim, wind),
                            battery_swap_min=3.0)
    sets, got = flyable_sets(g)
    want = {S: f for S, f in flights.items() if f <= lim * (1 + 1e-9)}
    assert sorted(sets) == sorted(want) and len(want) > 6
    assert dict(zip(sets, got.tolist())) == pytest.approx(want, rel=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_flyable_sets_same_in_small_batches_and_without_the_table(seed, monkeypatch):
    """The listing grows Held-Karp from the listed subsets: cut into batches of a few sets, and with
    arc times computed on demand instead of looked up, it lists the same sets with the same
    flights (14 rows, a battery of 1.5-2.5 farthest rows, wind on some seeds)."""
    from cppmodel.bounds import flysets as fs
    from cppmodel.routing.split import row_out_and_back

    rng = np.random.default_rng(seed)
    rows = parallel_rows(rng, 14) if seed % 2 else random_rows(rng, 14)
    g0 = graph_of(rows_instance(rows, uavs=2, launch=(-300.0, -300.0)))
    wind = (120.0, -60.0) if seed else (0.0, 0.0)
    g0 = Graph(g0.points, g0.airspeed, g0.setup_time_min, g0.operators, None, wind)
    alone = float(np.minimum(*row_out_and_back(g0)).min(axis=0).max())
    g = dataclasses.replace(g0, max_flight_time_min=alone * float(rng.uniform(1.5, 2.5)), battery_swap_min=2.0)
    sets, flights = fs._listed(g, fs.MAX_SETS, fs.MAX_WORK, fs.MAX_CANDIDATES)
    assert max(map(len, sets)) >= 3
    monkeypatch.setattr(fs, "_BATCH_ELEMENTS", 64)
    monkeypatch.setattr(fs, "_TABLE_NODES", 0)
    sets2, flights2 = fs._listed(g, fs.MAX_SETS, fs.MAX_WORK, fs.MAX_CANDIDATES)
    assert sets2 == sets and np.allclose(flights2, flights, rtol=1e-12, atol=0)


def _full_lp(sets, flights, R, N):
    """W(N) with every set in one HiGHS model (None: any count); inf where HiGHS finds it infeasible."""
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    n = len(sets)
    h.addVars(n, np.zeros(n), np.full(n, highspy.kHighsInf))
    h.changeColsCost(n, np.arange(n, dtype=np.int32), np.asarray(flights, dtype=float))
    for r in range(R):
        at = np.array([i for i, s in enumerate(sets) if r in s], dtype=np.int32)
        h.addRow(1.0, 1.0, len(at), at, np.ones(len(at)))
    lo, hi = (0.0, float(n)) if N is None else (float(N), float(N))
    h.addRow(lo, hi, n, np.arange(n, dtype=np.int32), np.ones(n))
    h.run()
    if h.getModelStatus() == highspy.HighsModelStatus.kInfeasible:
        return math.inf
    return h.getInfo().objective_function_value


@pytest.mark.parametrize("seed", range(6))
def test_cover_lp_priced_over_the_list_equals_the_whole_lp(seed, monkeypatch):
    """CoverLP offers HiGHS the sets a few at a time (the most negative reduced costs, priced over
    the whole list): W(N) equals the LP over every set at once for every N, and where no N sets
    cover the rows it is at least the longest flight (the artificial slack's cost); the reduced
    costs it leaves are those of the whole LP's duals (none negative)."""
    from cppmodel.bounds.flyable import CoverLP

    rng = np.random.default_rng(500 + seed)
    R = int(rng.integers(5, 10))
    sets = sorted({tuple(sorted(rng.choice(R, int(rng.integers(2, 5)), replace=False).tolist()))
                   for _ in range(60)} | {(r,) for r in range(R)})
    flights = np.array([len(s) * 2.0 + rng.uniform(0, 3) for s in sets])
    monkeypatch.setattr(CoverLP, "BATCH", 3)  # many rounds of pricing
    lp = CoverLP(sets, flights, R)
    assert lp.least_flight() == pytest.approx(_full_lp(sets, flights, R, None), rel=1e-6)
    assert (lp.reduced_costs() >= -1e-7).all() and 0 < lp.offered.sum() < len(sets)
    for N in range(1, R + 2):
        want, got = _full_lp(sets, flights, R, N), lp.least_flight(N)
        if math.isfinite(want):
            assert got == pytest.approx(want, rel=1e-6)
        else:
            assert got >= flights.max()


def _prio(g: Graph, rng) -> PriorityRows:
    """1-3 target rows of 1-2 targets, fixed entries, a cap per UAV on half the draws."""
    t = int(rng.integers(1, min(3, g.n_rows) + 1))
    rows = tuple(int(r) for r in rng.choice(g.n_rows, t, replace=False))
    return PriorityRows(rows, tuple(bool(v) for v in rng.integers(0, 2, t)), tuple(int(c) for c in rng.integers(1, 3, t)),
                        int(rng.integers(2, 5)) if rng.integers(0, 2) else None)


@pytest.mark.parametrize("seed", range(0, 200, 25))
def test_flyable_bound_with_targets_below_the_targets_first_optimum(seed):
    """With targets first each set holding target rows is charged the flight that flies them first:
    the bound stays at or below priority-exact's optimum with sorties on 25 seeded instances each,
    and is above the bound without targets on some."""
    from cppmodel.bounds.flyable import flyable_bound

    checked = above = 0
    for s in range(seed, seed + 25):
        g = _battery(s)
        prio = _prio(g, np.random.default_rng(77 + s))
        best = solve_exact(g, prio=prio)
        if not best.has_routes:
            continue
        checked += 1
        b = flyable_bound(g, prio)
        assert b <= best.makespan_min * (1 + 1e-9), f"above the targets-first optimum on instance {s}"
        above += b > flyable_bound(g) + 1e-9
    assert checked >= 20 and above >= 5


@pytest.mark.parametrize("seed", range(4))
def test_targets_first_flight_against_every_order(seed):
    """targets_first against brute force: every order and direction of a set that flies its target
    rows first, in priority order, from their fixed ends (rows not parallel, in wind on odd seeds);
    a set over the cap per UAV (first two seeds) is inf, a set without targets keeps its flight."""
    from cppmodel.bounds.flysets import closed_flights, targets_first

    rng = np.random.default_rng(300 + seed)
    g0 = graph_of(rows_instance(random_rows(rng, 5), uavs=1, launch=(300.0, -200.0)))
    wind = (120.0, -60.0) if seed % 2 else (0.0, 0.0)
    g = Graph(g0.points, g0.airspeed, g0.setup_time_min, g0.operators, None, wind)
    prio = PriorityRows((3, 0), (True, False), (1, 2), 2 if seed < 2 else None)
    sets = [S for n in range(1, 5) for S in itertools.combinations(range(5), n)]
    free = np.concatenate([closed_flights(g, 0, np.asarray([S], dtype=np.int64)) for S in sets])
    got = targets_first(g, 0, sets, free, prio)
    for S, f, want_free in zip(sets, got, free):
        mine = [r for r in prio.rows if r in S]
        if not mine:
            assert f == want_free
            continue
        if len(mine) == 2 and prio.max_per_uav == 2:  # three targets over a cap of two
            assert f == math.inf
            continue
        fixed = [(r, prio.reversed[prio.rows.index(r)]) for r in mine]
        rest = [r for r in S if r not in mine]
        brute = min(g.flight(0, fixed + list(zip(p, d))) for p in itertools.permutations(rest)
                    for d in itertools.product((False, True), repeat=len(rest)))
        assert f == pytest.approx(brute, rel=1e-12) and f >= want_free - 1e-12


def test_flyable_bound_counts_one_row_per_battery_by_hand(monkeypatch):
    """Four rows 3 km off, a battery that flies any one of them but no two: every sortie flies
    one row, so one UAV needs delay + every row's out and back + 3 swaps, which the bound finds
    exactly (the exact DP agrees); the cheap bounds, which divide rows among batteries, stay
    below it. Above the listing's cap the bound gives way to them."""
    import cppmodel.bounds.flyable as fl
    import cppmodel.bounds.flysets as fs

    rows = [((0.0, 3000.0 + 150 * i), (1500.0, 3000.0 + 150 * i)) for i in range(4)]
    g = dataclasses.replace(graph_of(rows_instance(rows, uavs=1, max_flight=12.0)), battery_swap_min=3.0)
    v = float(g.airspeed[0])
    alone = [(3000 + 150 * i + 1500 + math.hypot(1500, 3000 + 150 * i)) / v for i in range(4)]
    assert max(alone) < 12.0 < (3000 + 1500 + 150 + 1500 + 3150) / v  # one row fits, the closest two do not
    by_hand = g.delay(1) + sum(alone) + 3 * 3.0
    assert fl.flyable_bound(g) == pytest.approx(by_hand, rel=1e-6)
    assert solve_exact(g).makespan_min == pytest.approx(by_hand, rel=1e-9)
    assert lower_bound(g) == (pytest.approx(by_hand, rel=1e-6), "flyable sets")
    assert max(bound(g) for bound in BOUNDS.values()) < by_hand - 1.0
    assert fs.flyable_sets(g, max_sets=2) is None and lower_bound(g, None, 2)[1] != "flyable sets"
    assert fl.flyable_bound(g, None, 1_000_000) == pytest.approx(by_hand, rel=1e-6)  # a larger cap: the same sets
    monkeypatch.setattr(fs, "MAX_SETS", 2)
    assert fs.flyable_sets(g) is None and fl.flyable_bound(g) == 0.0
    assert lower_bound(g)[1] != "flyable sets"


def test_the_listing_cap_is_a_config_key(tmp_path):
    """[limits] flyable_sets reaches the pipeline's bound (a cap of 2 sets: the flyable-set bound gives
    way); 0 is refused in one sentence naming the key."""
    from cppmodel.errors import InputError
    from cppmodel.methods.registry import load_config
    from cppmodel.pipeline import run

    rows = [((0.0, 3000.0 + 150 * i), (1500.0, 3000.0 + 150 * i)) for i in range(18)]  # beyond the DP
    inst = rows_instance(rows, uavs=3, max_flight=18.0)
    inst = dataclasses.replace(inst, fleet=dataclasses.replace(inst.fleet, battery_swap_min=3.0))
    assert run(inst, "fast").plan.stats["bound_from"].startswith("flyable sets")
    (tmp_path / "c.toml").write_text("[limits]\nflyable_sets = 2\n")
    assert not run(inst, "fast", load_config(tmp_path / "c.toml")).plan.stats["bound_from"].startswith("flyable")
    (tmp_path / "bad.toml").write_text("[limits]\nflyable_sets = 0\n")
    with pytest.raises(InputError, match="flyable_sets"):
        load_config(tmp_path / "bad.toml")


def test_the_targets_first_flights_have_a_work_cap_of_their_own(monkeypatch):
    """The targets-first flights are Held-Karp from scratch (2^q a set): over TARGETS_WORK the listing
    with targets gives way (51 s outside --time-limit on 17 rows when only the listing was capped),
    while the listing without targets stands."""
    from cppmodel.bounds import flysets as fs
    from cppmodel.bounds.flyable import flyable_bound

    g = next(g for g in (_battery(s) for s in range(40)) if fs.flyable_sets(g) is not None
             and max(map(len, fs.flyable_sets(g)[0])) >= 3)
    prio = PriorityRows((0,), (False,), (1,), None)
    assert fs.flyable_sets(g, prio) is not None
    fs._LAST[:] = [None, None, None, {}, None]
    monkeypatch.setattr(fs, "TARGETS_WORK", 1.0)
    assert fs.flyable_sets(g, prio) is None and fs.flyable_sets(g) is not None
    assert flyable_bound(g, prio) == 0.0
    fs._LAST[:] = [None, None, None, {}, None]


def test_a_deadline_stops_the_listing_and_a_later_call_with_time_lists_again():
    """Past its deadline the listing gives way (None) and stopped_by_time says so, and so does the
    flyable-set bound (0: the cheap bounds stand); a call with no more time reuses the stop, one without
    a deadline lists the same sets as ever; with targets, a deadline passed before their flights stops too."""
    import time

    from cppmodel.bounds import flysets as fs
    from cppmodel.bounds.flyable import flyable_bound

    g = next(g for g in (_battery(s) for s in range(40)) if fs.flyable_sets(g) is not None
             and max(map(len, fs.flyable_sets(g)[0])) >= 3)
    sets, flights = fs.flyable_sets(g)
    fs._LAST[:] = [None, None, None, {}, None]
    gone = time.perf_counter() - 1.0
    assert fs.flyable_sets(g, deadline=gone) is None and fs.stopped_by_time(g)
    assert flyable_bound(g, None, None, gone - 1.0) == 0.0 and fs.stopped_by_time(g)
    assert lower_bound(g, None, None, gone)[1] != "flyable sets"
    again = fs.flyable_sets(g)
    assert again[0] == sets and np.array_equal(again[1], flights) and not fs.stopped_by_time(g)
    assert fs.flyable_sets(g, deadline=time.perf_counter() + 60.0)[0] == sets
    prio = PriorityRows((0,), (False,), (1,), None)
    assert fs.flyable_sets(g, prio, deadline=gone) is None and fs.stopped_by_time(g)
    assert fs.flyable_sets(g, prio) is not None and not fs.stopped_by_time(g)
    fs._LAST[:] = [None, None, None, {}, None]


def test_a_deadline_that_passes_partway_stops_the_listing_between_batches(monkeypatch):
    """The clock passes the deadline after the listing has priced some sizes: it stops there (None,
    stopped_by_time), and a call with no deadline lists the same sets as a listing never stopped."""
    from cppmodel.bounds import flysets as fs

    g = next(g for g in (_battery(s) for s in range(40)) if fs.flyable_sets(g) is not None
             and max(map(len, fs.flyable_sets(g)[0])) >= 3)
    whole = fs.flyable_sets(g)
    fs._LAST[:] = [None, None, None, {}, None]
    calls, grown = [0], []
    real_grown = fs._grown

    def clock():
        calls[0] += 1
        return 0.0 if calls[0] <= 2 else 10.0  # two sizes priced, then past the deadline

    monkeypatch.setattr(fs.time, "perf_counter", clock)
    monkeypatch.setattr(fs, "_grown", lambda *a: grown.append(a[1].shape[1]) or real_grown(*a))
    assert fs.flyable_sets(g, deadline=5.0) is None and fs.stopped_by_time(g)
    assert sorted(set(grown))[:2] == [1, 2] and len(set(grown)) == 3  # sizes 1 and 2 priced, size 3 begun
    monkeypatch.undo()
    again = fs.flyable_sets(g)
    assert again[0] == whole[0] and np.array_equal(again[1], whole[1]) and not fs.stopped_by_time(g)
    fs._LAST[:] = [None, None, None, {}, None]
