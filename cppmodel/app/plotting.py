"""Figures like the paper's: coverage maps (Figs. 5-10) and bar charts (Figs. 11-12).

Maps are drawn in the instance's planning frame with y pointing up (the paper's figures
use image axes, y down, so they appear mirrored top to bottom against ours).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from cppmodel.app.colours import PALETTE, uav_colour  # noqa: E402
from cppmodel.plans.checker import sorties_of  # noqa: E402
from cppmodel.pipeline import Run  # noqa: E402



def plot_plan(run: Run, ax=None, title: str | None = None):
    """Area, rows, each UAV's route in its own colour (return legs dotted), targets, launch."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5))
    inst, plan = run.inst, run.plan
    if inst.polygon is not None:
        ring = list(inst.polygon) + [inst.polygon[0]]
        ax.fill(*zip(*ring), color="#e8f1f8", zorder=0)
        ax.plot(*zip(*ring), color="#4a6f8a", lw=1, zorder=1)
        for h in inst.holes:
            hr = list(h) + [h[0]]
            ax.fill(*zip(*hr), color="white", zorder=1)
            ax.plot(*zip(*hr), color="#4a6f8a", lw=0.8, zorder=1)
    for r in run.sweep.rows:
        ax.plot([r.start[0], r.end[0]], [r.start[1], r.end[1]], color="#bbbbbb", lw=3, zorder=2,
                solid_capstyle="butt")
    for u in plan.uavs:
        if not u.route:
            continue
        c = uav_colour(u.uav)
        pts = u.route
        for i, s in enumerate(sorties_of(list(pts), inst.launch, 1e-6)):  # to and from each sortie dotted
            ax.plot(*zip(*s[1:-1]), color=c, lw=1.6, zorder=3,
                    label=f"UAV {u.uav}: {u.time_min:.2f} min (delay {u.launch_delay_min:g})" if i == 0 else None)
            for leg in ((s[0], s[1]), (s[-2], s[-1])):
                ax.plot(*zip(*leg), color=c, lw=1.0, ls=":", zorder=3)
            ax.scatter(*zip(*s[1:-1]), color=c, s=10, zorder=4)
    for t in inst.targets:
        ax.scatter([t.position[0]], [t.position[1]], marker="s", s=60, facecolor="none",
                   edgecolor="red", lw=1.5, zorder=5)
        ax.annotate(f"{t.priority}", t.position, textcoords="offset points", xytext=(5, 5),
                    color="red", fontsize=8)
    ax.scatter([inst.launch[0]], [inst.launch[1]], marker="*", s=160, color="gold",
               edgecolor="black", zorder=6, label="launch point")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{inst.name}: {plan.method}, makespan {plan.makespan_min:.3f} min")
    # beside the map, never over it: a legend inside hides rows and routes
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)
    return ax


def plot_uav_times(tsz_uav: pd.DataFrame, island: str, ax=None):
    """Fig. 11: per-UAV times of each method and fleet on one island."""
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4))
    d = tsz_uav[tsz_uav.island == island]
    d = d.assign(setting=d.method + "\n" + d.operators.astype(str) + " op/" + d.uavs.astype(str) + " UAV")
    piv = d.pivot_table(index="setting", columns="uav", values="time_min", aggfunc="first")
    piv.plot.bar(ax=ax, color=list(PALETTE[: piv.shape[1]]), rot=0, width=0.8)
    ax.set_ylabel("UAV time T_k (min)")
    ax.set_xlabel("")
    ax.set_title(f"{island}: per-UAV times (Fig. 11)")
    ax.tick_params(axis="x", labelsize=6)
    ax.legend(title="UAV", fontsize=7)
    return ax


def plot_ce(ce: pd.DataFrame, methods=("aco", "gd"), axes=None):
    """Fig. 12: coverage efficiency CE (eq 12) of the decomposition vs the comparison methods.

    One panel per island; bars per fleet (O operators / M UAVs) and method. Returns the figure.
    """
    d = ce[ce.method.isin(methods)]
    islands = list(dict.fromkeys(d.island)) or ["(no CE rows)"]
    if axes is None:
        fig, axes = plt.subplots(1, len(islands), figsize=(3.2 * len(islands) + 1, 3.8), sharey=True, squeeze=False)
        axes = axes[0]
    fig = axes[0].figure
    for ax, isl in zip(axes, islands):
        di = d[d.island == isl]
        if di.empty:
            ax.set_title(isl)
            continue
        di = di.assign(fleet=di.operators.astype(str) + "/" + di.uavs.astype(str))
        order = sorted(set(zip(di.uavs, di.operators)))
        piv = di.pivot_table(index="fleet", columns="method", values="ce", aggfunc="median")
        piv = piv.reindex([f"{o}/{u}" for u, o in order])[[m for m in methods if m in set(di.method)]]
        (100 * piv).plot.bar(ax=ax, rot=0, width=0.8, legend=False,
                             color=list(PALETTE[2:2 + piv.shape[1]]))
        ax.axhline(0, color="black", lw=0.8)
        ax.set_title(isl, fontsize=9)
        ax.set_xlabel("operators / UAVs")
    axes[0].set_ylabel("CE (%)   > 0: the decomposition is faster")
    handles, labels = next(((h, lab) for h, lab in (a.get_legend_handles_labels() for a in axes) if h), ([], []))
    fig.suptitle("Coverage efficiency CE = (T_x - T_0) / T_0 of the decomposition (Fig. 12)", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))
    # one legend for every panel, centred just below them
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    return fig
