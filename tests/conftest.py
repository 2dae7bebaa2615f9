"""Shared helpers for cppmodel's tests: paths, tiny instance builders, an independent eq 3 clock.

Everything that *checks* cppmodel here is written from the paper, not from cppmodel's
code: :func:`eq3_time` times a route from its coordinates (launch -> turning points ->
launch, at speed v, plus ``t_s * ceil(k / O)`` for a used UAV), and
:func:`brute_force_makespan` enumerates every assignment of rows to UAVs and every order
and direction of each UAV's rows. Test modules import these with ``from conftest import``.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from hypothesis import assume, settings

# Property tests are derandomised: every run (CI included) draws the same examples, so a
# failure reproduces and a green run is not luck. Set HYPOTHESIS_PROFILE=explore to roam.
settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
from hypothesis import strategies as st

from cppmodel.area.reader import parse_instance

TESTS = Path(__file__).resolve().parent
DATA = TESTS / "data"
ROOT = TESTS.parent
INSTANCES = ROOT / "instances"
PRINTED = INSTANCES / "printed"
# the paper's printed numbers, a copy of the project's shared/paper/appendix_b.json kept in
# the repo so that the tests run on any clone
APPENDIX_B = ROOT / "tests" / "data" / "appendix_b.json"

SPEED_M_PER_MIN = 12.5 * 60.0  # the paper's UAVs: 12.5 m/s
SETUP_MIN = 2.0                # and 2 min of setup per UAV


# ---------------------------------------------------------------- instances

def instance_dict(**top) -> dict:
    """A valid instance as the dict TOML gives: a 1000 m x 600 m square, 4 rows, 2 UAVs."""
    data = {
        "name": "test square",
        "launch": [0.0, 0.0],
        "area": {"polygon": [[100.0, 100.0], [1100.0, 100.0], [1100.0, 700.0], [100.0, 700.0]]},
        "sensor": {"footprint_m": 200.0, "overlap": 0.2},
        "fleet": {"uavs": 2, "operators": 1, "setup_time_min": SETUP_MIN, "speed_m_per_s": 12.5},
    }
    data.update(top)
    return data


def make_instance(data: dict | None = None, path: str = "<test>", **top):
    """Validate ``data`` (default: :func:`instance_dict` with ``top`` merged) into an Instance."""
    return parse_instance(data if data is not None else instance_dict(**top), path)


def rows_instance(rows, *, uavs=2, operators=1, setup=SETUP_MIN, speed=12.5, launch=(0.0, 0.0),
                  max_flight=None, targets=()):
    """An instance from hand-given rows ``[(start, end), ...]``."""
    fleet = {"uavs": uavs, "operators": operators, "setup_time_min": setup, "speed_m_per_s": speed}
    if max_flight is not None:
        fleet["max_flight_time_min"] = max_flight
    data = {
        "name": "test rows",
        "launch": list(launch),
        "fleet": fleet,
        "rows": [{"start": list(map(float, a)), "end": list(map(float, b))} for a, b in rows],
    }
    if targets:
        data["targets"] = [dict(t) for t in targets]
    return parse_instance(data, "<test rows>")


# ---------------------------------------------------------------- the paper's clock (eq 3)

def route_length(points, launch) -> float:
    """Length of launch -> points -> launch (points may already start/end at the launch)."""
    pts = [tuple(p) for p in points]
    if not pts:
        return 0.0
    if math.dist(pts[0], launch) > 1e-9:
        pts.insert(0, tuple(launch))
    if math.dist(pts[-1], launch) > 1e-9:
        pts.append(tuple(launch))
    return sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))


def eq3_delay(k: int, operators: int, setup: float = SETUP_MIN, used: bool = True) -> float:
    """Eq 3's launch delay of UAV k (1-based): ``t_s * ceil(k / O)`` if it flies, else 0."""
    return setup * math.ceil(k / operators) if used else 0.0


def eq3_time(points, launch, k: int, operators: int, *, speed_m_per_min: float = SPEED_M_PER_MIN,
             setup: float = SETUP_MIN) -> float:
    """Eq 3: UAV k's time over its turning points, closed at the launch point."""
    if not points:
        return 0.0
    return route_length(points, launch) / speed_m_per_min + eq3_delay(k, operators, setup)


# ---------------------------------------------------------------- brute force over eqs 3-9

def _oriented(rows, r, rev):
    a, b = rows[r]
    return (b, a) if rev else (a, b)


def wind_leg_minutes(p, q, speed, wind) -> float:
    """Minutes from p to q holding the course at airspeed ``speed`` (m/min) in ``wind`` (m/min):
    the ground speed g > 0 with |g u - w| = speed found by bisection, not by formula."""
    d = math.dist(p, q)
    if d == 0.0:
        return 0.0
    ux, uy = (q[0] - p[0]) / d, (q[1] - p[1]) / d
    lo, hi = 0.0, speed + math.hypot(*wind)
    for _ in range(100):
        g = 0.5 * (lo + hi)
        if math.hypot(g * ux - wind[0], g * uy - wind[1]) > speed:
            hi = g
        else:
            lo = g
    return d / (0.5 * (lo + hi))


def best_flight(rows, subset, launch, speed, head=(), wind=None):
    """Shortest closed flight over ``subset`` by trying every order and direction.

    ``head`` is a fixed prefix of ``(row, reversed)`` flown first (targets first); the
    other rows of ``subset`` follow in every order and direction. With ``wind`` (m/min)
    each leg is timed by :func:`wind_leg_minutes` (remembered per leg).
    """
    rest = [r for r in subset if r not in {h[0] for h in head}]
    legs: dict = {}

    def minutes(pts) -> float:
        if wind is None:
            return route_length(pts, launch) / speed
        path = [tuple(launch)] + [tuple(p) for p in pts] + [tuple(launch)]
        total = 0.0
        for a, b in zip(path, path[1:]):
            if (a, b) not in legs:
                legs[a, b] = wind_leg_minutes(a, b, speed, wind)
            total += legs[a, b]
        return total

    best = math.inf
    for perm in itertools.permutations(rest):
        for dirs in itertools.product((False, True), repeat=len(perm)):
            pts = []
            for r, rev in list(head) + list(zip(perm, dirs)):
                pts += list(_oriented(rows, r, rev))
            best = min(best, minutes(pts))
    return best


def brute_force_makespan(rows, uavs, operators, launch=(0.0, 0.0), speed=SPEED_M_PER_MIN,
                         setup=SETUP_MIN, max_flight=None, prio=None, wind=None):
    """The optimum of eqs 3-9 by enumerating every row -> UAV assignment, order and direction.

    ``speed`` is m/min, one number or one per UAV. ``prio`` (rows, reversed, counts,
    max_per_uav): every UAV flies the target rows it owns first, in priority order,
    entered as given, and owns at most ``max_per_uav`` targets. ``wind`` (m/min): legs at
    the ground speed of a UAV holding its course. Returns ``inf`` when no assignment is feasible.
    """
    R = len(rows)
    speeds = list(speed) if isinstance(speed, (list, tuple)) else [speed] * uavs
    flights: dict[tuple, float] = {}

    def flight(subset, v):
        key = (frozenset(subset), v)
        if key not in flights:
            head = ()
            if prio is not None:
                p_rows, p_rev, p_counts, cap = prio
                owned = [i for i, r in enumerate(p_rows) if r in key[0]]
                if cap is not None and sum(p_counts[i] for i in owned) > cap:
                    flights[key] = math.inf
                    return math.inf
                head = tuple((p_rows[i], p_rev[i]) for i in owned)
            f = best_flight(rows, sorted(subset), launch, v, head, wind)
            if max_flight is not None and f > max_flight + 1e-9:
                f = math.inf
            flights[key] = f
        return flights[key]

    best = math.inf
    for assign in itertools.product(range(uavs), repeat=R):
        worst = 0.0
        for k in range(uavs):
            mine = [r for r in range(R) if assign[r] == k]
            if mine:
                worst = max(worst, flight(mine, speeds[k]) + eq3_delay(k + 1, operators, setup))
        best = min(best, worst)
    return best


# ---------------------------------------------------------------- random geometry

@st.composite
def convex_polygons(draw, min_points=3, max_points=10, span=2000.0):
    """Convex hulls of random points (counter-clockwise), with a real area and width."""
    from shapely.geometry import MultiPoint

    n = draw(st.integers(min_points, max_points))
    coord = st.floats(-span / 2, span / 2, allow_nan=False, allow_infinity=False)
    pts = draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n, unique=True))
    hull = MultiPoint(pts).convex_hull
    assume(hull.geom_type == "Polygon" and hull.area > 0.02 * span * span)
    coords = [tuple(map(float, c)) for c in np.asarray(hull.exterior.coords)[:-1]]
    width = min_width_brute(coords)
    assume(width > 0.05 * span)
    return coords


def min_width_brute(coords) -> float:
    """Minimum width of a convex polygon: the largest vertex distance from each edge's line, minimised."""
    pts = np.asarray(coords, float)
    best = math.inf
    for p, q in zip(pts, np.roll(pts, -1, axis=0)):
        e = q - p
        ln = math.hypot(*e)
        if ln < 1e-12:
            continue
        d = np.abs((pts - p) @ np.array([-e[1], e[0]]) / ln)
        best = min(best, float(d.max()))
    return best


def parallel_rows(rng: np.random.Generator, n: int, *, min_len: float = 400.0, gap: float = 100.0,
                  margin: tuple[float, float] = (100.0, 200.0)) -> list:
    """``n`` rows on lines 150 m apart with ragged ends; a quarter of the lines cut in two.

    A line runs from x0 ~ U(0, 400) for U(min_len, 2500) m; a cut line loses ``gap`` metres
    at a point at least ``margin`` from its ends.
    """
    rows, line = [], 0
    while len(rows) < n:
        y = 75.0 + 150.0 * line
        x0 = float(rng.uniform(0, 400))
        x1 = x0 + float(rng.uniform(min_len, 2500))
        if rng.random() < 0.25 and len(rows) + 2 <= n:
            m = float(rng.uniform(x0 + margin[0], x1 - margin[1]))
            rows += [((x0, y), (m, y)), ((m + gap, y), (x1, y))]
        else:
            rows.append(((x0, y), (x1, y)))
        line += 1
    return rows


def random_rows(rng: np.random.Generator, n_rows: int):
    """``n_rows`` random segments (not necessarily parallel) in a 2 km box."""
    rows = []
    while len(rows) < n_rows:
        a = rng.uniform(-1000, 2000, 2)
        b = rng.uniform(-1000, 2000, 2)
        if math.dist(a, b) > 50:
            rows.append((tuple(map(float, a)), tuple(map(float, b))))
    return rows


# ---------------------------------------------------------------- the command line

def cppmodel_cmd() -> list[str]:
    """The installed ``cppmodel`` script, or the module run by this interpreter."""
    exe = shutil.which("cppmodel")
    return [exe] if exe else [sys.executable, "-m", "cppmodel.app.cli"]


def cli(*args, cwd=None, timeout=120) -> subprocess.CompletedProcess:
    """Run ``cppmodel ARGS`` in a subprocess and capture its text output."""
    return subprocess.run(cppmodel_cmd() + [str(a) for a in args], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=timeout)


def ctrl_c_reaches_it() -> None:
    """A subprocess's ``preexec_fn``: Ctrl-C (SIGINT) back to Python's default. A shell runs a
    background job with SIGINT ignored, and a child inherits that, so a suite started with ``&``
    or ``nohup`` would see no KeyboardInterrupt in the tests that send one."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def assert_one_line_error(proc, name):
    """Exit status 2, stdout empty, exactly one line on stderr naming ``name``, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert name in lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.stdout == ""


def _not_json(token: str):
    raise AssertionError(f"stdout holds {token}, which is not JSON (RFC 8259)")


def cli_json(*args, **kw) -> tuple[dict, subprocess.CompletedProcess]:
    """Run ``cppmodel ARGS --json``; stdout must be exactly one strict JSON object (no NaN/Infinity)."""
    proc = cli(*args, "--json", **kw)
    obj, end = json.JSONDecoder(parse_constant=_not_json).raw_decode(proc.stdout.lstrip())
    assert proc.stdout.lstrip()[end:].strip() == "", "stdout holds more than one JSON object"
    assert isinstance(obj, dict)
    return obj, proc


def appendix_b() -> dict:
    """The paper's printed numbers (tests/data/appendix_b.json)."""
    return json.loads(APPENDIX_B.read_text(encoding="utf-8"))


def with_uav(plan, k, **changes):
    """``plan`` with UAV k's (1-based) entry changed: the checker's tests break one field at a time."""
    from dataclasses import replace

    uavs = list(plan.uavs)
    uavs[k - 1] = replace(uavs[k - 1], **changes)
    return plan.with_(uavs=tuple(uavs))


def graph_of(inst):
    """The graph of an instance's rows."""
    from cppmodel.area.geometry import generate_rows
    from cppmodel.pipeline import graph_of as build_graph

    return build_graph(inst, generate_rows(inst).rows)
