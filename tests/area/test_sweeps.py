"""Tests for the sweep modes (cppmodel.area.sweeps, cells, order): concave areas and holes.

Acceptance: on concave areas (L, U, chevron, bay) the default sweep gives no more rows
than a Fields2Cover-style minimum-swath brute force (benchmarks/f2c_bruteforce.py, an
independent shapely reimplementation of Fields2Cover's ``BruteForce`` + ``NSwath``) and
a total row length within +0.5 % of it; convex areas and the paper's islands keep the
rows of eq 2's rule.
"""

from __future__ import annotations

import importlib.util
from dataclasses import replace
import itertools
import math
import random

import pytest
from hypothesis import HealthCheck, given, settings
from shapely.geometry import LineString, Point, Polygon

from conftest import INSTANCES, ROOT, convex_polygons, make_instance
from cppmodel.area.cells import decompose, reflex_vertices
from cppmodel.area.geometry import area_polygon, covered_fraction, generate_rows
from cppmodel.area.lines import sweep_lines
from cppmodel.area.model import SWEEP_METHODS, Row, distinct_points
from cppmodel.area.order import chains, order_blocks
from cppmodel.area.reader import load_instance
from cppmodel.area.modes import plan_sweep
from cppmodel.area.sweeps import flight_m, min_width_sweep
from cppmodel.errors import InputError


def _f2c():
    spec = importlib.util.spec_from_file_location("f2c_bruteforce", ROOT / "benchmarks" / "f2c_bruteforce.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


F2C = _f2c()
L, C = 100.0, 0.2  # rows at most 80 m apart
CONCAVE = {
    "L": [(0, 0), (800, 0), (800, 250), (250, 250), (250, 700), (0, 700)],
    "U": [(0, 0), (900, 0), (900, 600), (650, 600), (650, 200), (250, 200), (250, 600), (0, 600)],
    "chevron": [(0, 0), (500, 300), (1000, 0), (1000, 250), (500, 550), (0, 250)],
    # the issue's figure: 700 x 600 m with a bay cut into one side
    "bay": [(0, 0), (700, 0), (700, 600), (400, 600), (400, 200), (300, 200), (300, 600), (0, 600)],
}
LAKE = Polygon([(0, 0), (1000, 0), (1000, 600), (0, 600)], [[(350, 200), (650, 200), (650, 400), (350, 400)]])
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def row_length(rows) -> float:
    return sum(r.length for r in rows)


def instance(coords, holes=(), **options):
    data = {"launch": [0.0, 0.0], "area": {"polygon": [list(p) for p in coords],
                                           "holes": [[list(p) for p in h] for h in holes]},
            "sensor": {"footprint_m": L, "overlap": C}, "fleet": {"uavs": 2, "speed_m_per_s": 12.5}}
    if options:
        data["options"] = options
    return make_instance(data)


# ---------------------------------------------------------------- acceptance

@pytest.mark.parametrize("name", sorted(CONCAVE))
def test_auto_beats_the_fields2cover_brute_force(name):
    """Concave areas: the default sweep has no more rows than F2C's minimum-swath search, length within +0.5 %."""
    s = generate_rows(instance(CONCAVE[name]))
    assert s.requested == "auto"
    peer = F2C.min_swaths(Polygon(CONCAVE[name]), L, C)
    assert len(s.rows) <= peer["swaths"]
    assert row_length(s.rows) <= peer["length_m"] * 1.005


def test_the_issues_bay():
    """700 x 600 m with a bay: eq 2's direction splits 8 lines into 13 rows; auto sweeps across: 9 rows, shorter."""
    paper = generate_rows(instance(CONCAVE["bay"], sweep="calipers"))
    auto = generate_rows(instance(CONCAVE["bay"]))
    assert (paper.n_rows, len(paper.rows)) == (8, 13) and paper.sweep_angle_deg == pytest.approx(0.0)
    assert len(auto.rows) == 9 and auto.sweep_angle_deg == pytest.approx(90.0)
    assert row_length(auto.rows) < row_length(paper.rows) and flight_m(auto.rows) < 0.7 * flight_m(paper.rows)


@pytest.mark.parametrize("island", ["jinghong", "hongxiu", "dunqian_shazhou", "middle_reef"])
def test_the_islands_keep_their_rows(island):
    """The paper's islands: the rows of eq 2's rule, as before (convex ones by auto, the others by their file)."""
    inst = load_instance(INSTANCES / f"{island}.toml")
    paper = min_width_sweep(area_polygon(inst), inst.sensor.footprint_m, inst.sensor.overlap, "calipers", False)
    assert generate_rows(inst).rows == paper.rows


@PROPERTY
@given(coords=convex_polygons())
def test_auto_is_eq2_on_convex_areas(coords):
    """A convex area without holes: auto is exactly the calipers sweep."""
    a, b = (generate_rows(instance(coords, sweep=m)) for m in ("auto", "calipers"))
    assert a.rows == b.rows and a.mode == "calipers" and a.requested == "auto"


# ---------------------------------------------------------------- every mode, every shape

SHAPES = [Polygon(c) for c in CONCAVE.values()] + [LAKE]


@pytest.mark.parametrize("mode", SWEEP_METHODS)
@pytest.mark.parametrize("k", range(len(SHAPES)))
def test_rows_lie_in_the_area_and_end_on_its_boundary(mode, k):
    """Every mode: each row inside the area, both ends on its boundary (shell or hole; or a cell's cut), and
    every row end its own point (two cells' rows met on the chevron's axis, which solve then refused)."""
    poly = SHAPES[k]
    s = plan_sweep(poly, L, C, mode, False)
    distinct_points((-1e6, -1e6), s.rows, "rows")
    rings = [poly.exterior, *poly.interiors]
    for r in s.rows:
        assert poly.buffer(1e-6).contains(LineString([r.start, r.end]))
        if not s.cells:  # a decomposition's rows may also end on the cut between two cells
            for p in (r.start, r.end):
                assert min(g.distance(Point(p)) for g in rings) < 1e-6


@pytest.mark.parametrize("mode", SWEEP_METHODS)
@pytest.mark.parametrize("k", range(len(SHAPES)))
def test_extended_rows_cover_the_area(mode, k):
    """Every mode with extend_rows: the footprint strips cover the whole area, bays and holes included,
    and no two rows share an end (a row stretched across a hole is flown once, not once per segment)."""
    s = plan_sweep(SHAPES[k], L, C, mode, True)
    assert covered_fraction(SHAPES[k], s.rows, L) >= 1 - 1e-9
    distinct_points((-1e6, -1e6), s.rows, "extended rows")


def test_a_row_stretched_across_a_thin_hole_is_one_row():
    """A hole thinner than a band cuts one line in two; stretching both segments over the band around
    the hole made them the same row twice, which solve then refused as bad input (found by a walkthrough).
    Now they are one row across the hole, the area is covered and the instance solves."""
    inst = instance([(0, 0), (2000, 0), (2000, 1000), (0, 1000)], holes=[[(500, 470), (1500, 470), (1500, 560),
                                                                          (500, 560)]],
                    sweep="calipers", extend_rows=True)
    s = generate_rows(replace(inst, sensor=replace(inst.sensor, footprint_m=100.0, overlap=0.2)))
    assert len(s.rows) == s.n_rows == 13  # one row per line, the cut one included
    assert covered_fraction(area_polygon(inst), s.rows, 100.0) >= 1 - 1e-9
    distinct_points(inst.launch, s.rows, "extended rows")
    plain = generate_rows(replace(inst, extend_rows=False, sensor=replace(inst.sensor, footprint_m=100.0,
                                                                               overlap=0.2)))
    assert len(plain.rows) == 14  # without extend_rows the cut line is two rows


def test_modes_choose_what_they_say():
    """rows: no single direction has fewer rows; length: none has a shorter flight (same candidates)."""
    poly = Polygon(CONCAVE["U"])
    rows, length = (plan_sweep(poly, L, C, m, False) for m in ("rows", "length"))
    for deg in range(0, 180, 5):
        other = sweep_lines(poly, deg, L, C)
        assert len(rows.rows) <= other.n_segments
        from cppmodel.area.sweeps import ordered

        assert flight_m(length.rows) <= flight_m(ordered(poly, other)) + 1e-6


def test_cells_are_contiguous_and_parallel():
    """A cells sweep: its cells partition the rows into contiguous runs, each run at its cell's angle."""
    s = plan_sweep(Polygon(CONCAVE["chevron"]), L, C, "cells", False)
    assert s.mode == "cells" and len(s.cells) == 2
    assert [c.first_row for c in s.cells] == [0, s.cells[0].n_segments]
    assert sum(c.n_segments for c in s.cells) == len(s.rows)
    for c in s.cells:
        for r in s.rows[c.first_row:c.first_row + c.n_segments]:
            ang = math.degrees(math.atan2(r.end[1] - r.start[1], r.end[0] - r.start[0])) % 180
            assert min(abs(ang - c.sweep_angle_deg), 180 - abs(ang - c.sweep_angle_deg)) < 1e-6


def test_bad_sweep_mode_lists_the_modes():
    """options.sweep outside the modes: one sentence naming the key and every mode."""
    with pytest.raises(InputError, match="key 'options.sweep' must be one of auto, calipers, degrees, rows, length, cells"):
        instance(CONCAVE["L"], sweep="spiral")


# ---------------------------------------------------------------- the order of rows

def test_rows_around_a_hole_are_flown_chain_by_chain():
    """The lake: rows numbered by chains (below, beside, above the hole) make a serpentine of short jumps."""
    paper = plan_sweep(LAKE, L, C, "calipers", False)
    auto = plan_sweep(LAKE, L, C, "auto", False)
    assert sorted(map(lambda r: (r.start, r.end), auto.rows)) == sorted(map(lambda r: (r.start, r.end), paper.rows))
    jumps = [min(math.dist(p, q) for p in (a.start, a.end) for q in (b.start, b.end))
             for a, b in zip(auto.rows, auto.rows[1:])]
    assert sum(j > 2 * paper.spacing_m for j in jumps) <= 3  # at most one jump between consecutive chains
    assert flight_m(auto.rows) < flight_m(paper.rows)


def test_chains_of_the_bay():
    """Horizontal lines across the bay: one chain below it, one on each side of it."""
    poly = Polygon(CONCAVE["bay"])
    lines = sweep_lines(poly, 0.0, L, C)
    ch = chains(poly, lines)
    assert sorted(len(c) for c in ch) == [3, 5, 5] and sum(len(c) for c in ch) == lines.n_segments == 13


@pytest.mark.parametrize("seed", range(6))
def test_order_blocks_is_the_shortest(seed):
    """Held-Karp over blocks and directions equals brute force over every order and direction."""
    rng = random.Random(seed)
    blocks = [[Row((rng.uniform(0, 1000), rng.uniform(0, 1000)), (rng.uniform(0, 1000), rng.uniform(0, 1000)))
               for _ in range(rng.randint(1, 3))] for _ in range(5)]

    def cost(order):
        rows = [r for i, rev in order for r in (blocks[i][::-1] if rev else blocks[i])]
        total = 0.0
        for i in range(len(order) - 1):
            a = blocks[order[i][0]]
            b = blocks[order[i + 1][0]]
            last = a[0] if order[i][1] else a[-1]
            first = b[-1] if order[i + 1][1] else b[0]
            total += min(math.dist(p, q) for p in (last.start, last.end) for q in (first.start, first.end))
        return total, rows

    best = min(cost(list(zip(p, d)))[0] for p in itertools.permutations(range(5))
               for d in itertools.product((False, True), repeat=5))
    assert cost(order_blocks(blocks))[0] == pytest.approx(best, abs=1e-9)


# ---------------------------------------------------------------- the decomposition

def test_l_shape_decomposes_into_two_rectangles():
    """The L cut at its reflex corner: two rectangles that tile it and touch along the cut."""
    poly = Polygon(CONCAVE["L"])
    assert reflex_vertices(poly) == [(250.0, 250.0)]
    cells, adj = decompose(poly, 0.0)
    assert sorted(round(c.area) for c in cells) == [112500, 200000] and adj == {(0, 1)}
    assert sum(c.area for c in cells) == pytest.approx(poly.area)


def test_hole_vertices_are_reflex():
    """Every corner of a square hole is a reflex vertex of the area; the shell's are not."""
    assert sorted(reflex_vertices(LAKE)) == [(350.0, 200.0), (350.0, 400.0), (650.0, 200.0), (650.0, 400.0)]
    cells, _ = decompose(LAKE, 0.0)
    assert len(cells) == 4 and sum(c.area for c in cells) == pytest.approx(LAKE.area)


def test_the_peer_counts_swaths_like_fields2cover():
    """The F2C-style peer: the bay's fewest swaths are 9 vertical ones; a square's count is eq 2's."""
    bay = F2C.min_swaths(Polygon(CONCAVE["bay"]), L, C)
    assert (bay["angle_deg"], bay["swaths"]) == (90.0, 9)
    assert F2C.min_swaths(Polygon([(0, 0), (800, 0), (800, 800), (0, 800)]), L, C)["swaths"] == 10


def _star(rng: random.Random, hole: bool) -> Polygon:
    """A random star-shaped (often concave) polygon of 5-30 vertices, maybe with a hole."""
    k = rng.randint(5, 30)
    angles = sorted(rng.uniform(0, 2 * math.pi) for _ in range(k))
    poly = Polygon([(r * math.cos(a), r * math.sin(a)) for a, r in ((a, rng.uniform(300, 2000)) for a in angles)])
    inner = Point(rng.uniform(-100, 100), rng.uniform(-100, 100)).buffer(rng.uniform(50, 250), 3)
    if hole and poly.is_valid and poly.contains(inner):
        poly = Polygon(poly.exterior.coords, [inner.exterior.coords])
    return poly


@pytest.mark.parametrize("seed", range(6))
def test_vectorised_angle_scores_equal_clipping_each_angle(seed, monkeypatch):
    """score_angles scores every angle's lines at once; each angle's rows, row length and (where
    every line is one row) serpentine flight equal GEOS's clipping of that angle alone
    (sweep_lines + flight_m), on random concave areas with holes, a rectangle and an L whose
    notch corners lie on lines 150 m apart (those angles go to GEOS: checked)."""
    import numpy as np

    from cppmodel.area import scoring as sweeps
    from cppmodel.area.lines import line_rows
    from cppmodel.area.sweeps import candidate_angles

    to_geos = []
    one = sweeps._score_one
    monkeypatch.setattr(sweeps, "_score_one", lambda *a, **k: to_geos.append(a[0]) or one(*a, **k))
    rng = random.Random(seed)
    ell = Polygon([(0, 0), (1000, 0), (1000, 375), (600, 375), (600, 675), (1000, 675), (1000, 1050), (0, 1050)])
    cases = [(_star(rng, hole=rng.random() < 0.5), rng.choice([(120.0, 0.2), (187.5, 0.2), (300.0, 0.0)]))
             for _ in range(6)]
    cases += [(Polygon([(0, 0), (1000, 0), (1000, 600), (0, 600)]), (120.0, 0.2)), (ell, (187.5, 0.2))]
    checked = 0
    for poly, (fp, ov) in ((p, c) for p, c in cases if p.is_valid):
        angles = candidate_angles(poly)
        pick = sorted(set(rng.sample(range(len(angles)), 12)) | {0, angles.index(90.0)})
        got = sweeps.score_angles(poly, angles, fp, ov)
        for i in pick:
            lines = sweep_lines(poly, angles[i], fp, ov)
            rows = line_rows(poly, lines, False)
            assert got[i, 0] == len(rows) and got[i, 2] == lines.n_lines
            assert got[i, 1] == pytest.approx(sum(r.length for r in rows), rel=1e-9, abs=1e-6)
            if all(len(lines.ends[j]) == 1 for j in range(lines.n_lines)) and rows:
                assert got[i, 4] == pytest.approx(flight_m(rows), rel=1e-9, abs=1e-6)
            else:
                assert np.isnan(got[i, 4])
            checked += 1
    assert checked >= 60 and ell in to_geos


@pytest.mark.parametrize("seed", range(4))
def test_scanline_lines_equal_geos_lines(seed):
    """scan_lines (which best_length scores split-line angles with) gives sweep_lines' lines:
    the same offsets, segments and spans, ends to rounding, holes included; an angle whose lines
    meet a vertex (the L's notch at 0 degrees) is GEOS's own."""
    from cppmodel.area.scoring import scan_lines
    from cppmodel.area.sweeps import candidate_angles

    rng = random.Random(seed)
    ell = Polygon([(0, 0), (1000, 0), (1000, 375), (600, 375), (600, 675), (1000, 675), (1000, 1050), (0, 1050)])
    assert scan_lines(ell, 0.0, 187.5, 0.2) == sweep_lines(ell, 0.0, 187.5, 0.2)
    checked = 0
    for _ in range(8):
        poly = _star(rng, hole=rng.random() < 0.5)
        if not poly.is_valid:
            continue
        for a in rng.sample(candidate_angles(poly), 6):
            got, want = scan_lines(poly, a, 120.0, 0.2), sweep_lines(poly, a, 120.0, 0.2)
            assert (got.offsets, got.h_m, got.spacing_m) == (want.offsets, want.h_m, want.spacing_m)
            assert [len(s) for s in got.spans] == [len(s) for s in want.spans]
            flat = [c for line in got.ends for seg in line for p in seg for c in p]
            assert flat == pytest.approx([c for line in want.ends for seg in line for p in seg for c in p], abs=1e-6)
            checked += 1
    assert checked >= 30


def test_choosing_a_concave_areas_rows_is_announced(monkeypatch):
    """choose_rows (solve's and rows' row choice) tells its progress callback when a concave
    area's cell decompositions are tried and the choice lasts (the 2 s timer fires at once
    here), and returns the rows generate_rows gives; a convex area is not announced."""
    from cppmodel import pipeline

    class AtOnce:  # a Timer that fires when started
        def __init__(self, _delay, fn, args):
            self.fn, self.args, self.daemon = fn, args, False

        def start(self):
            self.fn(*self.args)

        def cancel(self):
            pass

    monkeypatch.setattr(pipeline.threading, "Timer", AtOnce)
    said = []
    bay = make_instance(area={"polygon": [list(p) for p in CONCAVE["bay"]]})
    sweep, seconds = pipeline.choose_rows(bay, said.append, "; --time-limit starts after it")
    assert sweep.rows == generate_rows(bay).rows and seconds >= 0
    assert len(said) == 1 and "cell decompositions are tried" in said[0] and said[0].endswith("starts after it)")
    pipeline.choose_rows(make_instance(), said.append)
    assert len(said) == 1


def test_a_deadline_cuts_the_search_among_decompositions_short():
    """A deadline already past: auto and cells stop before any decomposition and keep a sweep they
    computed whole (auto: fewest rows; cells: the single best-length sweep), marked cut_short and not
    cached; without a deadline the whole search runs and gives what it gives on a copy never cut; and
    once a whole sweep is cached, a deadline gets it at once."""
    import time

    poly = Polygon([(x * 1.013, y * 0.987) for x, y in CONCAVE["bay"]])  # no other test sweeps it
    for mode, fallback in (("auto", "rows"), ("cells", "cells")):
        cut = plan_sweep(poly, L, C, mode, False, deadline=time.perf_counter())
        assert cut.cut_short and cut.choice()["cut_short"] is True and not cut.cells
        assert cut.mode == fallback and covered_fraction(poly, cut.rows, L) > 0.9
        whole = plan_sweep(poly, L, C, mode, False)
        assert not whole.cut_short and "cut_short" not in whole.choice()
        assert whole == plan_sweep(Polygon(poly.exterior.coords[::-1]), L, C, mode, False)  # never cut
        assert plan_sweep(poly, L, C, mode, False, deadline=time.perf_counter()) == whole  # cached
    assert plan_sweep(poly, L, C, "cells", False).cells  # the bay decomposes when given the time


def test_time_limit_covers_the_row_choice():
    """solve --time-limit on a concave area: the row choice gets at most half of the limit (then the best
    sweep so far) and the plan says so; a sweep left whole says nothing."""
    from cppmodel import pipeline

    inst = instance([(x * 0.991, y * 1.017) for x, y in CONCAVE["bay"]], sweep="auto")  # never swept before
    run = pipeline.run(inst, "serpentine", time_limit_s=1e-6)
    assert run.sweep.cut_short and "stopped the search for the sweep" in run.plan.message
    assert run.plan.has_routes
    run = pipeline.run(inst, "serpentine", time_limit_s=1e-6)  # the row choice, cut, was not kept
    assert run.sweep.cut_short
    whole = pipeline.run(inst, "serpentine")
    assert not whole.sweep.cut_short and "sweep" not in whole.plan.message
