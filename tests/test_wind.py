"""Wind: each leg flown at the ground speed of a UAV holding its course (crab angle), checked by hand."""

from __future__ import annotations

import itertools
import math

import pytest

from conftest import make_instance
from cppmodel.pipeline import run
from cppmodel.plans.checker import leg_minutes
from cppmodel.errors import InputError

AIR = 12.5  # m/s


def ground_speed_by_bisection(course, wind, air=AIR) -> float:
    """The g > 0 with |g u - w| = air for the unit course u, found by bisection (not by formula)."""
    n = math.hypot(*course)
    ux, uy = course[0] / n, course[1] / n
    lo, hi = 0.0, air + math.hypot(*wind)
    for _ in range(200):
        g = 0.5 * (lo + hi)
        if math.hypot(g * ux - wind[0], g * uy - wind[1]) > air:  # |g u - w| grows with g past the root
            hi = g
        else:
            lo = g
    return 0.5 * (lo + hi)


def wind_instance(speed, from_deg, rows, uavs=1):
    return make_instance({"launch": [0.0, 0.0], "wind": {"speed_m_per_s": speed, "from_deg": from_deg},
                          "fleet": {"uavs": uavs, "speed_m_per_s": AIR, "setup_time_min": 2.0},
                          "rows": [{"start": list(a), "end": list(b)} for a, b in rows]})


def test_downwind_upwind_and_crosswind_by_hand():
    """A west wind of 5 m/s: east at 17.5 m/s, west at 7.5 m/s, north at sqrt(12.5^2 - 5^2)."""
    w = (5.0, 0.0)  # from 270 deg (west): the air moves east
    v = AIR * 60
    assert leg_minutes((0, 0), (1000, 0), v, (300.0, 0.0)) == pytest.approx(1000 / 17.5 / 60)
    assert leg_minutes((1000, 0), (0, 0), v, (300.0, 0.0)) == pytest.approx(1000 / 7.5 / 60)
    assert leg_minutes((0, 0), (0, 1000), v, (300.0, 0.0)) == pytest.approx(1000 / math.sqrt(12.5**2 - 25) / 60)
    for course in [(3, 4), (-1, 2), (5, -7)]:
        g = ground_speed_by_bisection(course, w)
        assert leg_minutes((0, 0), course, v, (300.0, 0.0)) == pytest.approx(math.hypot(*course) / g / 60, rel=1e-9)


def test_every_uav_time_recomputes_from_ground_speeds():
    """A solved plan in wind: each UAV's time = delay + sum of legs at ground speed (by bisection)."""
    inst = wind_instance(5.0, 270.0, [((100, 300), (1100, 300)), ((100, 500), (1100, 500)), ((100, 700), (1100, 700))],
                         uavs=2)
    w = inst.wind_vector_m_per_s
    assert w == pytest.approx((5.0, 0.0), abs=1e-12)
    plan = run(inst, "exact").plan
    for u in plan.uavs:
        if not u.route:
            continue
        legs = sum(math.dist(p, q) / ground_speed_by_bisection((q[0] - p[0], q[1] - p[1]), w) / 60
                   for p, q in zip(u.route, u.route[1:]))
        assert u.time_min == pytest.approx(u.launch_delay_min + legs, rel=1e-9)


def test_exact_chooses_the_row_directions_the_wind_favours():
    """With one UAV and two rows, exact's optimum equals brute force over orders and directions in wind."""
    rows = [((100, 300), (1100, 300)), ((100, 500), (1100, 500))]
    inst = wind_instance(6.0, 90.0, rows)  # from the east: westbound legs are fast
    w = inst.wind_vector_m_per_s

    def t(p, q):
        return math.dist(p, q) / ground_speed_by_bisection((q[0] - p[0], q[1] - p[1]), w) / 60

    best = math.inf
    for order in itertools.permutations(range(2)):
        for dirs in itertools.product((False, True), repeat=2):
            pts = [(0, 0)]
            for r, rev in zip(order, dirs):
                a, b = rows[r]
                pts += [b, a] if rev else [a, b]
            pts.append((0, 0))
            best = min(best, sum(t(p, q) for p, q in zip(pts, pts[1:])))
    plan = run(inst, "exact").plan
    assert plan.makespan_min == pytest.approx(best + 2.0, rel=1e-9)
    calm = run(wind_instance(0.0, 90.0, rows), "exact").plan
    assert plan.makespan_min != pytest.approx(calm.makespan_min)


def test_wind_at_airspeed_is_an_error():
    """A wind as fast as the UAVs: they could not hold a course into it."""
    with pytest.raises(InputError, match="at or above the airspeed"):
        wind_instance(12.5, 0.0, [((100, 300), (1100, 300))])
