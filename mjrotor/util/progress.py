"""Progress of long calls: a tqdm bar on stderr, or a callback.

Every call that can take more than a few seconds reports progress as ``progress(done, total)``
(steps, simulated seconds, runs). :func:`progress_bar` gives such a callback that draws a tqdm bar
on stderr, made at its first report (so nothing is drawn when a call fails on bad input first).
:class:`PolicyProgress` reports the simulated time of a closed-loop flight through its policy,
for engines whose ``run`` takes no ``progress`` argument::

    with progress_bar("fleet", unit="s") as report:
        traj = fleet.run(PolicyProgress(ctrl, 10.0, report), 10.0, initial)
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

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


class PolicyProgress:
    """A closed-loop policy (``policy(t, state)`` every ``policy.period`` s) that reports the
    simulated time flown, ``progress(t - start, duration)``, each time it is called; every other
    attribute is the wrapped policy's. Works for single and batched policies alike."""

    def __init__(self, policy: Any, duration: float, progress: Progress, start: float = 0.0) -> None:
        self.policy = policy
        self.period = policy.period
        self.duration = float(duration)
        self.progress = progress
        self.start = float(start)

    def __call__(self, t: float, state: Any) -> Any:
        self.progress(min(float(t) - self.start + self.period, self.duration), self.duration)
        return self.policy(t, state)

    def __getattr__(self, name: str) -> Any:
        if name == "policy":  # not set yet (copy, pickle): no recursion
            raise AttributeError(name)
        return getattr(self.policy, name)
