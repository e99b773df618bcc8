"""The sweep's summary chart (PNG, matplotlib's Agg backend: no display needed).

Up to four panels, each a grouped bar chart per airframe x design series (propeller, battery,
varying fields), drawn when its column is in the table: hover autonomy (the paper's Tables
2-3), thrust-to-weight, the simulated max-thrust climb (Fig. 7) and the roll/yaw agility.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa

from ..util.atomic import atomic_path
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
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.5 * ncols, 3.9 * nrows + 0.8), squeeze=False)
    series = _all_series(p for _, p, _ in panels)
    colors = {s: plt.get_cmap("tab10" if len(series) <= 10 else "tab20")(i % 20) for i, s in enumerate(series)}
    for ax, (panel_title, p, ylabel) in zip(axes.flat, panels, strict=False):
        _bars(ax, p, colors)
        ax.set_title(panel_title)
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: {len(rows)} runs")
    if 1 < len(series) <= MAX_SERIES_IN_LEGEND:
        handles = [plt.Rectangle((0, 0), 1, 1, color=colors[s]) for s in series]
        fig.legend(handles, series, loc="lower center", ncols=min(len(series), 6), fontsize="small", frameon=False)
        fig.tight_layout(rect=(0, 0.04 + 0.03 * ((len(series) - 1) // 6), 1, 1))
    else:
        fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def _all_series(pivots) -> list[str]:
    out: list[str] = []
    for p in pivots:
        out.extend(s for s in p.series if s not in out)
    return out


def _bars(ax, p: Pivot, colors: dict) -> None:
    """Grouped bars per airframe, only the series it has (a coaxial pair beside its layouts)."""
    present = {a: [s for s in p.series if p.values.get(a, {}).get(s) is not None] for a in p.airframes}
    width = 0.8 / max([1] + [len(v) for v in present.values()])
    for i, a in enumerate(p.airframes):
        names = present[a]
        for j, s in enumerate(names):
            x = i - 0.5 * width * len(names) + width * (j + 0.5)
            ax.bar(x, p.values[a][s], width, color=colors[s])
    ax.set_xticks(range(len(p.airframes)), p.airframes)
    ax.grid(axis="y", alpha=0.3)
