"""One colour per UAV, the same in every output: figures, the HTML map, KML and GeoJSON."""

PALETTE = ("#d62728", "#2ca02c", "#1f77b4", "#ff7f0e", "#9467bd",
           "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")


def uav_colour(uav: int) -> str:
    """The ``#rrggbb`` colour of UAV number ``uav`` (1-based, as in plans)."""
    return PALETTE[(uav - 1) % len(PALETTE)]
