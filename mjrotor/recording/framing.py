"""Where a time-series plot puts its y range and its legend, computed from the data it shows.

The viewer labels a y axis at powers of ten only, and only where labels are at least ~20 pixels
apart: a range of 157 rad/s gets one label ("1100"), 0.7 rad seven. :func:`labelled_range` widens
a range, about its middle, until at least :data:`MIN_LABELS` labels fall in it (two where three
would zoom out more than twice).

The viewer draws a plot's legend over the data in one corner. :func:`plot_layout` gives each plot
a y range with a margin and the corner its legend covers no data in (the legend is sized as a
fraction of the plot, as the viewer draws it in a pane of the default layout at 1600 x 1000).
A plot with data in every corner, or with more series than :data:`MAX_LEGEND_ENTRIES` (a legend
that would cover most of a pane), gets no legend: its view name says which colour is which
(:attr:`.series.Plot.key`), and hovering a line names it. Plots in tabs, whose names share one
strip and must stay short, make room instead: their range grows at the top, above the data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_LEGEND_ENTRIES = 3
LEGEND_WIDTH = 0.27  # fraction of the plot's width a legend of short names takes
LEGEND_ROW = 0.12  # fraction of the plot's height per legend entry
LEGEND_PAD = 0.06
MARGIN = 0.06  # of the data's span, above and below
CORNERS = ("RightTop", "LeftTop", "RightBottom", "LeftBottom")  # preferred first
MAX_POINTS = 4000  # the data are thinned to this many samples to find an empty corner
MIN_LABELS, MAX_LABELS = 3, 8  # labelled intervals a y axis needs, and the most a pane fits


@dataclass(frozen=True)
class PlotLayout:
    y_range: tuple[float, float]
    legend: str | None  # a Rerun Corner2D name, or None: no legend


def legend_box(corner: str, n_entries: int) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of a legend in the unit square of the plot (y up)."""
    w, h = LEGEND_WIDTH, min(1.0, LEGEND_ROW * n_entries + LEGEND_PAD)
    x0, x1 = (1.0 - w, 1.0) if corner.startswith("Right") else (0.0, w)
    y0, y1 = (1.0 - h, 1.0) if corner.endswith("Top") else (0.0, h)
    return x0, x1, y0, y1


def data_range(values: np.ndarray, min_span: float) -> tuple[float, float]:
    """The data's [lo, hi] with a margin, at least ``min_span`` wide (centred on the data)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return -0.5 * min_span, 0.5 * min_span
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo < min_span:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
    pad = MARGIN * (hi - lo)
    return lo - pad, hi + pad


def labelled_range(lo: float, hi: float) -> tuple[float, float]:
    """[lo, hi] widened about its middle so that it spans at least :data:`MIN_LABELS` steps of the
    power of ten the viewer labels it with (the smallest giving at most :data:`MAX_LABELS`), or
    two steps where three would zoom out more than twice (two steps hold two labels)."""
    span = hi - lo
    if not (math.isfinite(span) and span > 0):
        return lo, hi
    step = 10.0 ** math.ceil(math.log10(span / MAX_LABELS))
    if span >= MIN_LABELS * step:
        return lo, hi
    wanted = MIN_LABELS * step if MIN_LABELS * step <= 2.0 * span else 2.0 * step  # zoom out at most 2x
    if span >= wanted:
        return lo, hi
    mid = 0.5 * (lo + hi)
    return mid - 0.5 * wanted, mid + 0.5 * wanted


def points_in(box: tuple[float, float, float, float], x: np.ndarray, y: np.ndarray) -> int:
    x0, x1, y0, y1 = box
    return int(np.count_nonzero((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)))


def plot_layout(
    time: np.ndarray,
    values: np.ndarray,
    n_entries: int,
    *,
    min_span: float = 1e-9,
    y_range: tuple[float, float] | None = None,
    make_room: bool = False,
) -> PlotLayout:
    """The y range (``y_range`` if given, else the data's with a margin) and legend corner of a plot
    of ``values`` (T,) or (T, k) against ``time`` (T,), with ``n_entries`` entries in its legend.

    When every corner has data: no legend, or with ``make_room`` (plots in tabs, whose names must
    stay short) the top of the range is raised until the data stay below a legend at the top."""
    v = np.asarray(values, dtype=float).reshape(len(time), -1)
    lo, hi = y_range if y_range is not None else data_range(v, min_span)
    if n_entries > MAX_LEGEND_ENTRIES or len(time) == 0:
        return PlotLayout((lo, hi) if y_range is not None else labelled_range(lo, hi), None)
    step = max(1, len(time) // MAX_POINTS)
    t = np.asarray(time, dtype=float)[::step]
    span_t = max(float(t[-1] - t[0]), 1e-12)
    x = np.repeat(((t - t[0]) / span_t)[:, None], v.shape[1], axis=1).ravel()
    y = ((v[::step] - lo) / (hi - lo)).ravel()
    counts = {c: points_in(legend_box(c, n_entries), x, y) for c in CORNERS}
    best = min(CORNERS, key=lambda c: counts[c])  # the first of the emptiest, in preference order
    fixed = y_range is not None
    if counts[best] == 0:
        return PlotLayout((lo, hi) if fixed else labelled_range(lo, hi), best)
    if not make_room or fixed:
        # no legend (squeezing the data to make room would cost more than it gives); the view's
        # name carries the colour key
        return PlotLayout((lo, hi) if fixed else labelled_range(lo, hi), None)
    # raise the top so that the data stay below the legend (widening the range about its middle
    # afterwards keeps them below it: the legend is under half the height)
    top = min(("RightTop", "LeftTop"), key=lambda c: counts[c])
    x0, x1, y0, y1 = legend_box(top, n_entries)
    data_top = float(np.nanmax(v)) if np.isfinite(v).any() else hi
    new_hi = lo + (data_top - lo) / (1.0 - (y1 - y0)) + MARGIN * (hi - lo)
    return PlotLayout(labelled_range(lo, max(hi, new_hi)), top)
