"""Progress of long calls: a tqdm bar on stderr, or a callback.

Every call that can take more than a few seconds reports progress as ``progress(done, total)``
(steps, simulated seconds, runs). :func:`progress_bar` gives such a callback that draws a tqdm bar
on stderr, made at its first report (so nothing is drawn when a call fails on bad input first)::

    with progress_bar("fleet") as report:
        traj = mjrotor.BatchSimulator(af, 1024).run(ctrl, 10.0, initial, progress=report)
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

Progress = Callable[[float, float], None]  # progress(done, total)
PLAIN_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} [{elapsed}<{remaining}]"


@contextlib.contextmanager
def progress_bar(desc: str, *, unit: str = "step", unit_scale: bool = False) -> Iterator[Progress]:
    """A ``progress(done, total)`` callback drawing a tqdm bar on stderr; the bar is closed (and
    erased) when the block ends."""
    from tqdm import tqdm

    bars: list[tqdm] = []

    def report(done: float, total: float) -> None:
        if not bars:
            fmt = None if unit_scale else PLAIN_FORMAT
            bars.append(tqdm(total=total, desc=desc, unit=unit, unit_scale=unit_scale, file=sys.stderr, leave=False,
                             bar_format=fmt))
        bar = bars[0]
        bar.update(min(done, total) - bar.n)

    try:
        yield report
    finally:
        for bar in bars:
            bar.close()

