"""Timing helpers shared by the benchmark scripts: best-of timing, the machine's load, verdicts."""

from __future__ import annotations

import os
import time
from collections.abc import Callable


def best_of(repeat: int, fn: Callable[[], object]) -> float:
    """The shortest wall time (s) of ``repeat`` calls: the least disturbed by a noisy machine."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def load_average() -> str:
    """The machine's load: ``load average 1.52, 1.20, 0.98 (1, 5, 15 min) on 2 cores``.

    A ratio measured while other work runs is lower than on a quiet machine; printed beside
    every result so that a reader can tell a slow machine from a slow program.
    """
    cores = os.cpu_count() or 1
    try:
        one, five, fifteen = os.getloadavg()
    except OSError:  # not available on this platform
        return f"load average unknown on {cores} cores"
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} (1, 5, 15 min) on {cores} cores"


def verdict(ratio: float, target: float, *, at_most: bool = False) -> str:
    """``ratio 0.36x, target >= 0.30x: met`` (``at_most``: the target is an upper bound), or
    ``... below the target`` with the machine's load, in plain words."""
    met = ratio <= target if at_most else ratio >= target
    sign = "<=" if at_most else ">="
    text = f"ratio {ratio:.2f}x, target {sign} {target:.2f}x: "
    if met:
        return text + "met"
    return text + ("above" if at_most else "below") + f" the target ({load_average()})"
