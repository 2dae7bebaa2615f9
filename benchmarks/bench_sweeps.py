"""Benchmark: sweeps of convex and concave areas -- eq 2's rule, ``auto``, and a Fields2Cover peer.

For each area it writes one CSV row: rows, total row length and flight (row length plus
the jumps of one serpentine through the rows in their order) of ``calipers`` (eq 2's
minimum-width rule, the behaviour before ``auto``), of ``auto`` (the new default) and of
``cells`` (the boustrophedon decomposition alone), and the angle, swaths and swath
length of a Fields2Cover-style minimum-swath brute force (``f2c_bruteforce.py``: 1-degree
steps, fewest swaths, ties by length, the same eq 2 spacing). Footprint 100 m, overlap
0.2 (rows at most 80 m apart) unless the area is one of the instances.

    python benchmarks/bench_sweeps.py --out benchmarks/results/sweeps.csv
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd
import shapely.affinity
from shapely.geometry import Polygon

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from f2c_bruteforce import min_swaths  # noqa: E402

from cppmodel.area.geometry import area_polygon  # noqa: E402
from cppmodel.area.reader import load_instance  # noqa: E402
from cppmodel.area.modes import plan_sweep  # noqa: E402
from cppmodel.area.sweeps import flight_m  # noqa: E402

INSTANCES = HERE.parent / "instances"
FOOTPRINT, OVERLAP = 100.0, 0.2

RECT = [(0, 0), (1000, 0), (1000, 600), (0, 600)]
SHAPES = {
    # convex: eq 2's rule stays
    "square": ("convex", [(0, 0), (900, 0), (900, 900), (0, 900)], []),
    "triangle": ("convex", [(0, 0), (1200, 100), (400, 800)], []),
    "hexagon": ("convex", [(200, 0), (800, 0), (1000, 400), (800, 800), (200, 800), (0, 400)], []),
    # concave
    "L": ("concave", [(0, 0), (800, 0), (800, 250), (250, 250), (250, 700), (0, 700)], []),
    "U": ("concave", [(0, 0), (900, 0), (900, 600), (650, 600), (650, 200), (250, 200), (250, 600), (0, 600)], []),
    "chevron": ("concave", [(0, 0), (500, 300), (1000, 0), (1000, 250), (500, 550), (0, 250)], []),
    "bay": ("concave", [(0, 0), (700, 0), (700, 600), (400, 600), (400, 200), (300, 200), (300, 600), (0, 600)], []),
    "T": ("concave", [(0, 500), (325, 500), (325, 0), (575, 0), (575, 500), (900, 500), (900, 750), (0, 750)], []),
    "plus": ("concave", [(300, 0), (600, 0), (600, 300), (900, 300), (900, 600), (600, 600), (600, 900),
                         (300, 900), (300, 600), (0, 600), (0, 300), (300, 300)], []),
    "comb E": ("concave", [(0, 0), (800, 0), (800, 200), (250, 200), (250, 300), (800, 300), (800, 500),
                           (250, 500), (250, 600), (800, 600), (800, 800), (0, 800)], []),
    "wide bay": ("concave", [(0, 0), (1400, 0), (1400, 700), (900, 700), (900, 300), (500, 300), (500, 700),
                             (0, 700)], []),
    "lake": ("holes", RECT, [[(350, 200), (650, 200), (650, 400), (350, 400)]]),
}
ROTATED = {"L": 30.0, "bay": 20.0, "chevron": 65.0}


def areas() -> list[tuple[str, str, Polygon, float, float]]:
    """(name, kind, polygon, footprint, overlap) of every benchmark area."""
    out = []
    for name, (kind, shell, holes) in SHAPES.items():
        out.append((name, kind, Polygon(shell, holes), FOOTPRINT, OVERLAP))
    for name, deg in ROTATED.items():
        poly = shapely.affinity.rotate(out[[a[0] for a in out].index(name)][2], deg, origin=(0, 0))
        out.append((f"{name} rotated {deg:g} deg", "concave", poly, FOOTPRINT, OVERLAP))
    for isl, kind in (("jinghong", "convex"), ("hongxiu", "convex"), ("dunqian_shazhou", "concave"),
                      ("middle_reef", "holes")):
        inst = load_instance(INSTANCES / f"{isl}.toml")
        out.append((isl, kind, area_polygon(inst), inst.sensor.footprint_m, inst.sensor.overlap))
    return out


def measure(name: str, kind: str, poly: Polygon, footprint: float, overlap: float) -> dict:
    """One CSV row: calipers, auto and cells against the Fields2Cover-style brute force."""
    row = {"area": name, "kind": kind}
    for mode in ("calipers", "auto", "cells"):
        t = time.perf_counter()
        s = plan_sweep(poly, footprint, overlap, mode, False)
        row.update({f"{mode}_rows": len(s.rows), f"{mode}_length_m": round(sum(r.length for r in s.rows), 1),
                    f"{mode}_flight_m": round(flight_m(s.rows), 1), f"{mode}_angle_deg": round(s.sweep_angle_deg, 2),
                    f"{mode}_seconds": round(time.perf_counter() - t, 3)})
        if mode == "auto":
            row["auto_mode"] = s.mode
    f2c = min_swaths(poly, footprint, overlap)
    row.update({"f2c_angle_deg": f2c["angle_deg"], "f2c_rows": f2c["swaths"], "f2c_length_m": round(f2c["length_m"], 1)})
    row["auto_vs_f2c_length_pct"] = round(100.0 * (row["auto_length_m"] / row["f2c_length_m"] - 1.0), 3)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "results" / "sweeps.csv"))
    args = ap.parse_args(argv)
    df = pd.DataFrame([measure(*a) for a in areas()])
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out, index=False)
    cols = ["area", "calipers_rows", "calipers_length_m", "auto_mode", "auto_rows", "auto_length_m",
            "f2c_rows", "f2c_length_m", "calipers_flight_m", "auto_flight_m"]
    print(df[cols].to_string(index=False))
    bad = df[(df.kind != "convex") & ((df.auto_rows > df.f2c_rows) | (df.auto_vs_f2c_length_pct > 0.5))]
    if len(bad):
        print(f"auto loses to the Fields2Cover-style brute force on: {', '.join(bad.area)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
