"""Benchmark: battery swaps -- the one-battery plan cut into sorties against the fleet of sorties.

Instances are the suite's areas (``large_instances.py``) with a battery of 1.3 or 2 times
the longest row's out-and-back flight and a 3 min swap. ``auto`` runs twice in-process:
once as before (the method plans one battery per UAV, then each UAV's rows are cut into
sorties and cut again between UAVs), once with ``fast`` also planning a fleet in which
every sortie is a UAV of its own (``cppmodel.routing.sorties.sortie_fleet``), the
better kept. One CSV row per instance and variant: makespan, proven bound, gap, sorties,
wall seconds.

    python benchmarks/bench_sorties.py --out benchmarks/results/sorties.csv
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from large_instances import Spec, instance_dict, toml_text  # noqa: E402

from cppmodel import pipeline  # noqa: E402
from cppmodel.app.io import write_csv  # noqa: E402
from cppmodel.area.geometry import generate_rows  # noqa: E402
from cppmodel.area.reader import load_instance  # noqa: E402
from cppmodel.routing.sorties import worst_row  # noqa: E402

SPECS = [Spec("convex", 20, 3), Spec("convex", 50, 4), Spec("convex", 50, 4, launch="mid"), Spec("convex", 100, 6),
         Spec("convex", 100, 6, wind=True, speeds=True), Spec("holes", 100, 10), Spec("concave", 100, 6),
         Spec("strip", 100, 6), Spec("convex", 300, 10), Spec("strip", 300, 8), Spec("convex", 50, 4, targets=3),
         Spec("convex", 100, 6, targets=5), Spec("convex", 300, 10, targets=5)]
BATTERIES = (1.3, 2.0)  # times the longest row's out and back
SWAP_MIN = 3.0


def battery_instances(work: Path) -> list[Path]:
    """The suite's areas with a battery and swaps, written as TOML into ``work``."""
    out = []
    for spec in SPECS:
        data = instance_dict(spec)
        probe = work / f"{spec.name}.toml"
        probe.write_text(toml_text(data))
        inst = load_instance(probe)
        need = worst_row(pipeline.graph_of(inst, generate_rows(inst).rows))[1]
        for times in BATTERIES:
            data["fleet"]["max_flight_time_min"] = round(need * times, 1)
            data["fleet"]["battery_swap_min"] = SWAP_MIN
            path = work / f"{spec.name}-b{times:g}.toml"
            path.write_text(toml_text(data))
            out.append(path)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "results" / "sorties.csv"))
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_sorties_") as tmp:
        for path in battery_instances(Path(tmp)):
            inst = load_instance(path)
            for variant, methods in (("one battery, cut", ()), ("fleet of sorties", pipeline.SORTIE_FLEET_METHODS)):
                saved, pipeline.SORTIE_FLEET_METHODS = pipeline.SORTIE_FLEET_METHODS, methods
                try:
                    t0 = time.perf_counter()
                    plan = pipeline.run(inst, "auto").plan
                    wall = time.perf_counter() - t0
                finally:
                    pipeline.SORTIE_FLEET_METHODS = saved
                rows.append({"instance": path.stem, "uavs": inst.fleet.uavs,
                             "battery_min": inst.fleet.max_flight_time_min, "variant": variant,
                             "makespan_min": plan.makespan_min, "bound_min": plan.bound_min, "gap": plan.gap,
                             "sorties": sum(max(1, len(u.sorties)) for u in plan.uavs if u.rows),
                             "wall_s": round(wall, 3)})
                print(rows[-1], flush=True)
    frame = pd.DataFrame(rows)
    write_csv(Path(args.out), frame)
    wide = frame.pivot(index="instance", columns="variant", values="makespan_min")
    cut = frame[frame.variant == "one battery, cut"].set_index("instance")
    need = cut.index[cut.sorties > cut.uavs]  # some UAV lands between rows
    change = 100 * (wide["fleet of sorties"] / wide["one battery, cut"] - 1)[need]
    print(f"{len(need)} of {len(cut)} instances fly in sorties; there the fleet of sorties against one battery, "
          f"cut: median {change.median():+.2f} %, best {change.min():+.2f} %, worst {change.max():+.2f} %")
    for variant, part in frame[frame.instance.isin(need)].groupby("variant"):
        print(f"  {variant}: gap median {100 * part.gap.median():.1f} %, worst {100 * part.gap.max():.1f} %, "
              f"wall median {part.wall_s.median():.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
