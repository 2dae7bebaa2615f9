"""Tables and figures from a campaign's results.csv, whatever machine produced it.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from cppmodel.app.campaign.folder import assemble
from cppmodel.app.campaign.task import FAILED, library
from cppmodel.errors import InputError


def report(out_dir: str | Path) -> list[Path]:
    """Write ``summary.csv``, ``summary.md`` (:func:`summarize`) and ``quality_vs_time.png``.

    From ``out_dir/results.csv``, assembled again first where the task files are.
    """
    lib = library()
    out = Path(out_dir)
    if (out / "tasks").is_dir():
        frame = assemble(out)
    elif (out / "results.csv").is_file():
        frame = _read_results(out / "results.csv")
    else:
        raise InputError(f"{out}: no results.csv to report on; run 'cppmodel bench GRID.toml --out {out}' first.")
    frame = _quality(frame)
    table = summarize(frame)
    paths = [lib.write_csv(out / "summary.csv", table), lib.write_text(out / "summary.md", _markdown(table))]
    fig = _figure(frame)
    return paths + ([lib.write_figure(out / "quality_vs_time.png", fig)] if fig is not None else [])


def _read_results(path: Path) -> pd.DataFrame:
    """A campaign's results.csv, or one sentence on why it is none (not CSV, not text, columns missing)."""
    from cppmodel.app.campaign.task import COLUMNS, REQUIRED_COLUMNS

    try:
        frame = pd.read_csv(path)
    except (UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{path}: not a campaign's results.csv ({type(exc).__name__}).") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: not a campaign's results.csv: the columns {', '.join(missing)} are missing.")
    frame = frame.assign(**{c: pd.NA for c in COLUMNS if c not in frame.columns})  # an older campaign's
    cut = frame.index[frame[["key", "status", "instance", "method"]].isna().any(axis=1)]
    if len(cut):  # a row cut short (a copy interrupted) would be reported as a task of no result
        raise InputError(f"{path}: not a whole campaign's results.csv: row {int(cut[0]) + 2} has no key, status, "
                         "instance or method (cut short?); assemble it again from the campaign folder.")
    return frame


GROUPS = ["config", "method", "family", "rows", "uavs", "operators"]


UNITS = ("Per config, method, family (blank: an instance file of the grid), rows and fleet. `tasks` = `solved` "
         "(a plan) + `no_plan` (infeasible, no_solution) + `failed` (error, timeout, killed). Over the solved "
         "tasks: `makespan_min` is the median makespan in minutes (`_mean_min`, `_best_min`, `_worst_min`: its "
         "mean, least and largest), `gap` the median of (makespan - bound) / makespan and `above_best` of the "
         "makespan's excess over the best one of its instance and fleet in the campaign, both fractions "
         "(0.05 = 5 %; `_mean`, `_max` as named). Over all tasks, the failed ones too (a timeout's time "
         "counts): `wall_seconds` and `solve_seconds` medians in seconds (`wall_max_seconds` the "
         "largest), `peak_mb` the largest peak memory in MB.")


def summarize(frame: pd.DataFrame) -> pd.DataFrame:
    """Per config, method, family, size (rows) and fleet: tasks by outcome, and the results' medians,
    means and extremes over the solved tasks (:data:`UNITS` says each column's meaning and unit).

    ``above_best`` is a makespan's excess over the best one of its instance and fleet in
    the campaign (0.05: 5 % longer); ``gap`` is the plan's own, against its proven bound.
    """
    f = _quality(frame)
    return f.assign(family=f.family.fillna("")).groupby(GROUPS, dropna=False).agg(
        tasks=("key", "size"), solved=("solved", "sum"), no_plan=("no_plan", "sum"), failed=("failed", "sum"),
        makespan_min=("makespan_min", "median"), makespan_mean_min=("makespan_min", "mean"),
        makespan_best_min=("makespan_min", "min"), makespan_worst_min=("makespan_min", "max"),
        gap=("gap", "median"), gap_mean=("gap", "mean"), gap_max=("gap", "max"),
        above_best=("above_best", "median"), above_best_mean=("above_best", "mean"),
        above_best_max=("above_best", "max"), wall_seconds=("wall_seconds", "median"),
        wall_max_seconds=("wall_seconds", "max"), solve_seconds=("solve_seconds", "median"),
        peak_mb=("peak_mb", "max")).reset_index()


def _quality(frame: pd.DataFrame) -> pd.DataFrame:
    if "above_best" in frame:
        return frame
    best = frame.groupby(["instance_file", "uavs", "operators"]).makespan_min.transform("min")
    solved = frame.status.isin(("optimal", "feasible"))
    return frame.assign(rows=frame.groupby("instance_file").rows.transform("max"),  # known for failed tasks too
                        above_best=(frame.makespan_min / best - 1).round(9), failed=frame.status.isin(FAILED),
                        solved=solved, no_plan=~solved & ~frame.status.isin(FAILED))


def _markdown(t: pd.DataFrame) -> str:
    def cell(v) -> str:
        return "" if pd.isna(v) else f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = [" | ".join(t.columns), " | ".join("---" for _ in t.columns)]
    lines += [" | ".join(cell(v) for v in r) for r in t.itertuples(index=False)]
    return UNITS + "\n\n" + "".join(f"| {line} |\n" for line in lines)


def _figure(frame: pd.DataFrame):
    """One panel per size: makespan above the best known against wall time, a series per method."""
    from matplotlib.figure import Figure

    ok = frame[frame.makespan_min.notna() & frame.wall_seconds.notna() & frame.rows.notna()]
    if ok.empty:
        return None
    sizes = sorted(ok.rows.unique())
    fig = Figure(figsize=(4.6 * min(3, len(sizes)), 3.4 * math.ceil(len(sizes) / 3)), layout="constrained")
    axes = fig.subplots(math.ceil(len(sizes) / 3), min(3, len(sizes)), squeeze=False).ravel()
    series = sorted(set(zip(ok.method, ok.config)))
    for ax, size in zip(axes, sizes):
        d = ok[ok.rows == size]
        for i, (m, c) in enumerate(series):
            s = d[(d.method == m) & (d.config == c)]
            ax.scatter(s.wall_seconds, 100 * s.above_best, s=16, alpha=0.7, color=f"C{i % 10}",
                       marker="os^D"[i // 10 % 4], label=m if ok.config.nunique() == 1 else f"{m} ({c})")
        ax.set(xscale="log", title=f"{int(size)} rows", xlabel="wall time per task (s)",
               ylabel="makespan above the best known (%)")
        ax.xaxis.set_minor_formatter("")
    for ax in axes[len(sizes):]:
        ax.set_visible(False)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper")
    return fig
