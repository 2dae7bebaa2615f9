"""``cppmodel reproduce``: the paper's experiments on the four islands, as CSV and figures.

The grid (islands, fleets, methods, seeds) is data: ``instances/reproduce.toml`` by
default, or any file given with ``--grid``. Output (default ``results/``):

- ``tsz.csv``: one row per run (island, uavs, operators, method, makespan_min, status,
  gap, solve_seconds, seed, bound_min, ...);
- ``ce.csv``: eq 12, ``CE = (T_x - T_0) / T_0`` with ``T_0`` the grid's baseline
  (``priority``), per island, fleet and comparison method;
- ``paper_vs_ours.csv``: each time the paper prints, the evaluation of its printed routes
  where they are printed, and ours for the same setting;
- ``rows.csv`` (section 2.1 per island: angle, h_min, N_l, d_l, each row's ends),
  ``turning_points.csv``, ``uav_times.csv``, ``targets.csv`` (detection times);
- ``summary.md``: the tables above as Markdown (the README's);
- figures: ``map_*.png`` (Figs. 5-10), ``fig11_*.png`` (per-UAV times), ``fig12_ce.png``.
Every file is written whole or not at all.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pandas as pd

from cppmodel.app.grid import default_grid, load_grid
from cppmodel.app.io import write_csv, write_figure, write_text
from cppmodel.area.reader import load_instance
from cppmodel.methods.registry import NAMES, get
from cppmodel.pipeline import load_config, run

def reproduce(out: str = "results", config: str | None = None, seed: int | None = None,
              grid: str | None = None, quiet: bool = False) -> int:
    """Run the grid and write every table and figure; print a summary table."""
    cfg = load_config(config)
    g = load_grid(grid or default_grid())
    seeds = [seed] if seed is not None else g["seeds"]
    out = Path(out)
    t_start = time.perf_counter()
    jobs = _jobs(g, seeds)
    results, records = {}, {"tsz": [], "uav": [], "targets": [], "tps": []}
    for n, (isl, inst0, u, o, m, s) in enumerate(jobs, start=1):
        r = run(inst0.with_fleet(u, o), m, cfg, seed=s or 0)
        results[isl["name"], u, o, m, s] = r
        _record(records, isl, r, u, o, m, s)
        if not quiet:
            p = r.plan
            mk = "-" if p.makespan_min is None else f"{p.makespan_min:.4f}"
            print(f"[{n}/{len(jobs)}] {isl['name']}, {u} UAVs/{o} op: {m:<15} {p.status:<9} {mk:>9} min "
                  f"({p.solve_seconds:.2f} s)", file=sys.stderr)
    tsz_df = pd.DataFrame(records["tsz"])
    ce_df = _ce_table(g["baseline"], results)
    pvo = _paper_vs_ours(g, results, cfg)
    uav_df, tgt_df = pd.DataFrame(records["uav"]), pd.DataFrame(records["targets"])
    tps = records["tps"]
    write_csv(out / "rows.csv", _rows_table(g))
    write_csv(out / "tsz.csv", tsz_df)
    write_csv(out / "ce.csv", ce_df)
    write_csv(out / "paper_vs_ours.csv", pvo)
    write_csv(out / "turning_points.csv", pd.concat(tps, ignore_index=True) if tps else pd.DataFrame())
    write_csv(out / "uav_times.csv", uav_df)
    write_csv(out / "targets.csv", tgt_df)
    _figures(out, g, results, uav_df, ce_df)
    write_text(out / "summary.md", _markdown(g, tsz_df, ce_df, pvo, tgt_df))
    if not quiet:
        _print_summary(tsz_df, ce_df, pvo, time.perf_counter() - t_start, out)
    return 0


def _jobs(g: dict, seeds: list[int]) -> list[tuple]:
    """(island, instance, uavs, operators, method, seed) of every run of the grid."""
    jobs = []
    for isl in g["islands"]:
        inst0 = load_instance(isl["instance"])
        for (u, o), methods in g["fleets"].items():
            for m in methods:
                if get(m).needs_targets and not inst0.targets:
                    continue
                for s in (seeds if get(m).stochastic else [None]):
                    jobs.append((isl, inst0, u, o, m, s))
    return jobs


def _record(records: dict, isl: dict, r, u: int, o: int, m: str, s) -> None:
    """One run's rows of tsz.csv, uav_times.csv, targets.csv and turning_points.csv."""
    from cppmodel.app.report import turning_points

    p = r.plan
    key = {"island": isl["name"], "uavs": u, "operators": o, "method": m}
    records["tsz"].append({**key, "makespan_min": p.makespan_min, "status": p.status, "gap": p.gap,
                           "solve_seconds": round(p.solve_seconds, 4), "seed": s, "bound_min": p.bound_min,
                           "rows": r.graph.n_rows, "synthetic": r.inst.synthetic, "instance": isl["instance_key"]})
    for uv in p.uavs:
        records["uav"].append({**key, "seed": s, "uav": uv.uav, "launch_delay_min": uv.launch_delay_min,
                               "flight_min": uv.flight_min, "time_min": uv.time_min,
                               "rows": " ".join(map(str, uv.rows))})
    for t in p.targets:
        records["targets"].append({**key, "seed": s, "target": t.name, "priority": t.priority, "row": t.row,
                                   "uav": t.uav, "detection_time_min": t.detection_time_min,
                                   "offset_m": t.offset_m, "in_footprint": t.in_footprint})
    if p.has_routes:
        records["tps"].append(turning_points(r, island=isl["name"], uavs=u, operators=o, method=m, seed=s))


def _ce_table(base: str, results: dict) -> pd.DataFrame:
    """Eq 12, ``CE = (T_x - T_0) / T_0``, against the baseline's run of the same island and fleet."""
    rows = []
    for (name, u, o, m, s), r in results.items():
        b = results.get((name, u, o, base, None))
        if m == base or b is None or not b.plan.has_routes or not r.plan.has_routes:
            continue
        t0, tx = b.plan.makespan_min, r.plan.makespan_min
        rows.append({"island": name, "uavs": u, "operators": o, "method": m, "t0_min": t0, "tx_min": tx,
                     "ce": (tx - t0) / t0, "seed": s})
    return pd.DataFrame(rows, columns=["island", "uavs", "operators", "method", "t0_min", "tx_min", "ce", "seed"])


def _rows_table(g) -> pd.DataFrame:
    """Section 2.1 per island: sweep angle, h_min, N_l, d_l and every row's turning points."""
    from cppmodel.area.geometry import generate_rows

    out = []
    for isl in g["islands"]:
        inst = load_instance(isl["instance"])
        s = generate_rows(inst)
        for i, r in enumerate(s.rows):
            (sx, sy), (ex, ey) = inst.to_output([r.start, r.end])
            out.append({"island": isl["name"], "row": i, "start_x": sx, "start_y": sy, "end_x": ex, "end_y": ey,
                        "length_m": r.length, "sweep_angle_deg": s.sweep_angle_deg, "h_min_m": s.h_min_m,
                        "n_rows": s.n_rows, "spacing_m": s.spacing_m, "footprint_m": s.footprint_m})
    return pd.DataFrame(out)


def _paper_vs_ours(g, results, cfg) -> pd.DataFrame:
    from cppmodel.plans.evaluate import evaluate
    from cppmodel.plans.planfile import read_plan

    rows = []
    for isl in g["islands"]:
        for pr in isl["printed"]:
            u, o, m = pr["uavs"], pr["operators"], pr.get("method", "priority")
            evaluated = None
            if pr.get("routes") and isl["printed_instance"] is not None:
                pinst = load_instance(isl["printed_instance"]).with_fleet(u, o)
                rep = evaluate(pinst, read_plan(isl["base"] / pr["routes"]), operators=o)
                evaluated = rep["makespan_min"]
            r = results.get((isl["name"], u, o, m, None))
            ours = r.plan.makespan_min if r is not None else run(load_instance(isl["instance"]).with_fleet(u, o), m, cfg).plan.makespan_min
            on_printed = None
            if isl["printed_instance"] is not None:
                on_printed = run(load_instance(isl["printed_instance"]).with_fleet(u, o), m, cfg).plan.makespan_min
            ex = results.get((isl["name"], u, o, "priority-exact" if m == "priority" else "coverage", None))
            rows.append({"island": isl["name"], "experiment": pr["experiment"], "printed_min": pr["printed_min"],
                         "printed_routes_evaluated_min": evaluated, "ours_min": ours, "method": m, "uavs": u,
                         "operators": o, "ours_on_printed_rows_min": on_printed,
                         "proven_optimum_min": ex.plan.makespan_min if ex is not None else None})
    return pd.DataFrame(rows, columns=["island", "experiment", "printed_min", "printed_routes_evaluated_min",
                                       "ours_min", "method", "uavs", "operators", "ours_on_printed_rows_min",
                                       "proven_optimum_min"])


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s.split(" (")[0].lower()).strip("_")


def _figures(out: Path, g, results, uav_df: pd.DataFrame, ce_df: pd.DataFrame) -> None:
    import matplotlib.pyplot as plt

    from cppmodel.app.plotting import plot_ce, plot_plan, plot_uav_times

    wanted = [(u, o, "priority") for u, o in g["paper_fleets"]] + [(3, 2, "uniform"), (2, 1, "coverage")]
    for isl in g["islands"]:
        for u, o, m in wanted:
            r = results.get((isl["name"], u, o, m, None))
            if r is None or not r.plan.has_routes:
                continue
            fig, ax = plt.subplots(figsize=(7, 5))
            plot_plan(r, ax, f"{isl['name']}: {m}, {o} operator(s), {u} UAVs, {r.plan.makespan_min:.3f} min")
            write_figure(out / f"map_{_slug(isl['name'])}_{m}_{o}op_{u}uav.png", fig)
            plt.close(fig)
        if not uav_df.empty:
            fleets = set(g["paper_fleets"])
            d = uav_df[[(a, b) in fleets for a, b in zip(uav_df.uavs, uav_df.operators)]]
            d = d[d.method.isin(["priority", "priority-exact", "uniform", "coverage"])]
            if not d[d.island == isl["name"]].empty:
                fig, ax = plt.subplots(figsize=(9, 4))
                plot_uav_times(d, isl["name"], ax)
                write_figure(out / f"fig11_{_slug(isl['name'])}.png", fig)
                plt.close(fig)
    if not ce_df.empty:
        fig = plot_ce(ce_df, methods=tuple(m for m in NAMES if get(m).stochastic))
        write_figure(out / "fig12_ce.png", fig)
        plt.close(fig)


def _md_table(header: list[str], rows: list[list]) -> str:
    fmt = [" | ".join(header), " | ".join("---" for _ in header)]
    for r in rows:
        fmt.append(" | ".join("" if v is None or (isinstance(v, float) and v != v) else
                              (f"{v:.4f}" if isinstance(v, float) else str(v)) for v in r))
    return "\n".join(f"| {line} |" for line in fmt)


def _markdown(g, tsz: pd.DataFrame, ce: pd.DataFrame, pvo: pd.DataFrame, tgt: pd.DataFrame) -> str:
    """The README's tables: per island and paper fleet, the methods, the printed time, detection times."""
    med = tsz.groupby(["island", "uavs", "operators", "method"])["makespan_min"].median()
    printed = {(r.island, r.uavs, r.operators, r.method): r.printed_min for r in pvo.itertuples()}
    methods = list(dict.fromkeys(m for ms in g["fleets"].values() for m in ms if m in set(tsz.method)))
    rows = []
    for isl in g["islands"]:
        for u, o in g["paper_fleets"]:
            cells = [med.get((isl["name"], u, o, m)) for m in methods]
            pr = printed.get((isl["name"], u, o, "priority"))
            det = ""
            if not tgt.empty:
                d = tgt[(tgt.island == isl["name"]) & (tgt.uavs == u) & (tgt.operators == o) & (tgt.method == "priority")]
                det = "; ".join(f"{t.priority}: {t.detection_time_min:.2f}{'' if t.in_footprint is not False else '*'}"
                                for t in d.itertuples())
            rows.append([isl["name"], f"{o}/{u}", *cells, pr, det])
    out = ["T_sz, makespan (min), O operators / M UAVs; printed = the paper's priority time; "
           "detection = each target's detection time (min) under priority, * = nominal: the search row "
           "passes outside the footprint (the paper's target rule)\n",
           _md_table(["island", "O/M", *methods, "printed", "detection (priority)"], rows)]
    if not ce.empty:
        cm = ce.groupby(["island", "uavs", "operators", "method"])["ce"].median()
        comp = [m for m in methods if m != g["baseline"]]
        rows = []
        for isl in g["islands"]:
            for (u, o) in g["fleets"]:
                vals = [cm.get((isl["name"], u, o, m)) for m in comp]
                if any(v is not None for v in vals):
                    rows.append([isl["name"], f"{o}/{u}", *("" if v is None else f"{100 * v:+.1f} %" for v in vals)])
        out += ["\n\nCE (eq 12) = (T_x - T_0) / T_0, T_0 = " + g["baseline"] + "\n", _md_table(["island", "O/M", *comp], rows)]
    if not pvo.empty:
        out += ["\n\nPaper vs ours (min)\n", _md_table(
            ["island", "experiment", "printed", "printed routes, evaluated", "ours", "ours on the printed rows"],
            [[r.island, r.experiment, r.printed_min, r.printed_routes_evaluated_min, r.ours_min,
              r.ours_on_printed_rows_min] for r in pvo.itertuples()])]
    return "".join(out) + "\n"


def _print_summary(tsz: pd.DataFrame, ce: pd.DataFrame, pvo: pd.DataFrame, secs: float, out: Path) -> None:
    t = tsz.groupby(["island", "uavs", "operators", "method"], sort=False)["makespan_min"].median().unstack("method")
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 4):
        print("T_sz (makespan, min; median over seeds):")
        print(t.to_string())
        if not pvo.empty:
            print("\nPaper vs ours (min):")
            print(pvo[["island", "experiment", "printed_min", "printed_routes_evaluated_min", "ours_min"]].to_string(index=False))
    print(f"\n{len(tsz)} runs in {secs:.1f} s; tables and figures in {out}/")
