"""The sweep's summary chart (PNG, matplotlib's Agg backend: no display needed).

Up to four panels, each a grouped bar chart per airframe x design series (propeller, battery,
varying fields), drawn when its column is in the table: hover autonomy (the paper's Tables
2-3), thrust-to-weight, the simulated max-thrust climb (Fig. 7) and the roll/yaw agility.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa

from ..fileio import atomic_path
from .tables import Pivot, pivot, rows_of

# (title, column, scenario or None, y label)
PANELS = (
    ("Hover autonomy (Tables 2-3)", "analysis.autonomy_min", None, "min"),
    ("Thrust-to-weight", "analysis.thrust_to_weight", None, "T/W"),
    ("Max-thrust climb: height after the run (Fig. 7)", "metric.climb_height_m", "climb_max", "m"),
    ("Agility: max roll acceleration", "analysis.max_roll_acceleration_rad_s2", None, "rad/s²"),
)
MAX_SERIES_IN_LEGEND = 12


def plot_results(table: pa.Table, path: str | Path, title: str = "sweep") -> Path | None:
    """Write the chart to ``path`` (atomically); None when no panel has data."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    rows = rows_of(table)
    panels = [(t, p, y) for t, c, s, y in PANELS if (p := pivot(rows, c, s)) is not None]
    if not panels:
        return None
    ncols = 2 if len(panels) > 1 else 1
    nrows = (len(panels) + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.5 * ncols, 4.2 * nrows), squeeze=False)
    for ax, (panel_title, p, ylabel) in zip(axes.flat, panels, strict=False):
        _bars(ax, p)
        ax.set_title(panel_title)
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: {len(rows)} runs")
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def _bars(ax, p: Pivot) -> None:
    import numpy as np

    n = max(1, len(p.series))
    width = 0.8 / n
    x = np.arange(len(p.airframes))
    for j, s in enumerate(p.series):
        values = [p.values.get(a, {}).get(s) for a in p.airframes]
        heights = [np.nan if v is None else v for v in values]
        ax.bar(x - 0.4 + width * (j + 0.5), heights, width, label=s)
    ax.set_xticks(x, p.airframes)
    ax.grid(axis="y", alpha=0.3)
    if 1 < len(p.series) <= MAX_SERIES_IN_LEGEND:
        ax.legend(fontsize="small", ncols=2)
