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
- figures: ``map_*.png`` (Figs. 5-10), ``fig11_*.png`` (per-UAV times), ``fig12_ce.png``;
- ``manifest.json``, written last: the run is complete (a folder without it is not).
Every file is written whole or not at all.

The runs are a campaign (:mod:`cppmodel.app.campaign`): they go to Dask workers
(``--workers N``, or a running scheduler), each finished run is kept in ``tasks/`` and
``plans/`` under its content key, and a rerun on the same folder -- after a crash, a
kill, or with more methods -- runs only what is missing. The tables are a view of the
campaign's results; the map figures re-run their few deterministic plans locally.
"""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from cppmodel.app.campaign import expand_grid, read_plan, run_campaign
from cppmodel.app.grid import default_grid, load_grid
from cppmodel.app.io import write_csv, write_figure, write_json, write_text
from cppmodel.area.reader import load_instance
from cppmodel.methods.registry import NAMES, get
from cppmodel.pipeline import load_config, run

MANIFEST = "manifest.json"  # written last: its absence marks an unfinished or killed reproduce
Key = tuple  # (island, uavs, operators, method, seed)


def reproduce(out: str = "results", config: str | None = None, seed: int | None = None,
              grid: str | None = None, quiet: bool = False, workers: int | None = None,
              scheduler: str | None = None, timeout_s: float | None = None) -> int:
    """Run the grid as a campaign (resumable: finished runs are kept) and write every table and figure."""
    cfg = load_config(config)
    grid_path = Path(grid) if grid else default_grid()
    g = load_grid(grid_path)
    out = Path(out)
    (out / MANIFEST).unlink(missing_ok=True)  # from here until the end, the folder is incomplete
    t_start = time.perf_counter()
    tasks = expand_grid(grid_path, out, config=config, seeds=None if seed is None else [seed])
    frame = run_campaign(tasks, out, workers=workers, scheduler=scheduler, quiet=quiet, timeout_s=timeout_s)
    records, makespans = _records(g, tasks, frame, out)
    tsz_df = pd.DataFrame(records["tsz"])
    ce_df = _ce_table(g["baseline"], makespans)
    pvo = _paper_vs_ours(g, makespans, cfg)
    uav_df, tgt_df = pd.DataFrame(records["uav"]), pd.DataFrame(records["targets"])
    tps = records["tps"]
    files = {"rows.csv": _rows_table(g), "tsz.csv": tsz_df, "ce.csv": ce_df, "paper_vs_ours.csv": pvo,
             "turning_points.csv": pd.concat(tps, ignore_index=True) if tps else pd.DataFrame(),
             "uav_times.csv": uav_df, "targets.csv": tgt_df}
    for name, df in files.items():
        write_csv(out / name, df)
    figures = _figures(out, g, cfg, uav_df, ce_df)
    write_text(out / "summary.md", _markdown(g, tsz_df, ce_df, pvo, tgt_df))
    write_json(out / MANIFEST, {"complete": True, "runs": len(tsz_df), "grid": str(grid_path),
                                "files": sorted([*files, "summary.md", *figures])})
    if not quiet:
        _print_summary(tsz_df, ce_df, pvo, time.perf_counter() - t_start, out)
    return 0


def _records(g: dict, tasks: list, frame: pd.DataFrame, out: Path) -> tuple[dict, dict[Key, float | None]]:
    """tsz, uav_times, targets and turning_points rows from the campaign's results and plans."""
    from cppmodel.app.report import turning_points

    by_key = {row.key: row for row in frame.itertuples()}
    keys = [k for k in frame.key]  # one per task, in the grid's order
    records, makespans = {"tsz": [], "uav": [], "targets": [], "tps": []}, {}
    for task, key in zip(tasks, keys):
        row = by_key[key]
        s = task.seed
        mk = None if pd.isna(row.makespan_min) else float(row.makespan_min)
        k = {"island": task.name, "uavs": task.uavs, "operators": task.operators, "method": task.method}
        makespans[task.name, task.uavs, task.operators, task.method, s] = mk
        records["tsz"].append({**k, "makespan_min": mk, "status": row.status, "gap": _num(row.gap),
                               "solve_seconds": round(float(row.solve_seconds), 4) if not pd.isna(row.solve_seconds)
                               else None, "seed": s, "bound_min": _num(row.bound_min), "rows": _int(row.rows),
                               "synthetic": bool(row.synthetic), "instance": task.label})
        d = read_plan(out, key)
        if d is None:
            continue
        for u in d["uavs"]:
            records["uav"].append({**k, "seed": s, "uav": u["uav"], "launch_delay_min": u["launch_delay_min"],
                                   "flight_min": u["flight_min"], "time_min": u["time_min"],
                                   "rows": " ".join(map(str, u["rows"]))})
        for t in d["targets"]:
            records["targets"].append({**k, "seed": s, "target": t["name"], "priority": t["priority"],
                                       "row": t["row"], "uav": t["uav"], "detection_time_min": t["detection_time_min"],
                                       "offset_m": t["offset_m"], "in_footprint": t["in_footprint"]})
        if row.status in ("optimal", "feasible"):
            records["tps"].append(turning_points(d, island=task.name, uavs=task.uavs, operators=task.operators,
                                                 method=task.method, seed=s))
    return records, makespans


def _num(v) -> float | None:
    return None if v is None or pd.isna(v) else float(v)


def _int(v) -> int | None:
    return None if v is None or pd.isna(v) else int(v)


def _ce_table(base: str, makespans: dict[Key, float | None]) -> pd.DataFrame:
    """Eq 12, ``CE = (T_x - T_0) / T_0``, against the baseline's run of the same island and fleet."""
    rows = []
    for (name, u, o, m, s), tx in makespans.items():
        t0 = makespans.get((name, u, o, base, None))
        if m == base or t0 is None or tx is None:
            continue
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


def _paper_vs_ours(g, makespans: dict[Key, float | None], cfg) -> pd.DataFrame:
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
            ours = makespans.get((isl["name"], u, o, m, None))
            if (isl["name"], u, o, m, None) not in makespans:
                ours = run(load_instance(isl["instance"]).with_fleet(u, o), m, cfg).plan.makespan_min
            on_printed = None
            if isl["printed_instance"] is not None:
                on_printed = run(load_instance(isl["printed_instance"]).with_fleet(u, o), m, cfg).plan.makespan_min
            ex = makespans.get((isl["name"], u, o, "priority-exact" if m == "priority" else "coverage", None))
            rows.append({"island": isl["name"], "experiment": pr["experiment"], "printed_min": pr["printed_min"],
                         "printed_routes_evaluated_min": evaluated, "ours_min": ours, "method": m, "uavs": u,
                         "operators": o, "ours_on_printed_rows_min": on_printed,
                         "proven_optimum_min": ex})
    return pd.DataFrame(rows, columns=["island", "experiment", "printed_min", "printed_routes_evaluated_min",
                                       "ours_min", "method", "uavs", "operators", "ours_on_printed_rows_min",
                                       "proven_optimum_min"])


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s.split(" (")[0].lower()).strip("_")


def _figures(out: Path, g, cfg, uav_df: pd.DataFrame, ce_df: pd.DataFrame) -> list[str]:
    """Figs. 5-12; the maps re-run their few deterministic plans here (milliseconds each)."""
    import matplotlib.pyplot as plt

    from cppmodel.app.plotting import plot_ce, plot_plan, plot_uav_times

    wanted = [(u, o, "priority") for u, o in g["paper_fleets"]] + [(3, 2, "uniform"), (2, 1, "coverage")]
    names = []
    for isl in g["islands"]:
        inst = load_instance(isl["instance"])
        for u, o, m in wanted:
            if m not in g["fleets"].get((u, o), []) or (get(m).needs_targets and not inst.targets):
                continue
            r = run(inst.with_fleet(u, o), m, cfg)
            if not r.plan.has_routes:
                continue
            fig, ax = plt.subplots(figsize=(7, 5))
            plot_plan(r, ax, f"{isl['name']}: {m}, {o} operator(s), {u} UAVs, {r.plan.makespan_min:.3f} min")
            names.append(f"map_{_slug(isl['name'])}_{m}_{o}op_{u}uav.png")
            write_figure(out / names[-1], fig)
            plt.close(fig)
        if not uav_df.empty:
            fleets = set(g["paper_fleets"])
            d = uav_df[[(a, b) in fleets for a, b in zip(uav_df.uavs, uav_df.operators)]]
            d = d[d.method.isin(["priority", "priority-exact", "uniform", "coverage"])]
            if not d[d.island == isl["name"]].empty:
                fig, ax = plt.subplots(figsize=(9, 4))
                plot_uav_times(d, isl["name"], ax)
                names.append(f"fig11_{_slug(isl['name'])}.png")
                write_figure(out / names[-1], fig)
                plt.close(fig)
    if not ce_df.empty:
        fig = plot_ce(ce_df, methods=tuple(m for m in NAMES if get(m).stochastic))
        names.append("fig12_ce.png")
        write_figure(out / names[-1], fig)
        plt.close(fig)
    return names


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
