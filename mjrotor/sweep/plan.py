"""Cut the runs still to do into tasks: batch groups in chunks, single points a few at a time.

A task is the unit an executor hands to a worker and the unit a result part is written for,
so a killed sweep loses at most the tasks in flight. Points that share a batch key
(:func:`mjrotor.sweep.grouping.backend_for`) go into chunks of at most ``batch_size``; chunks
are made small enough that every worker gets work. Which points share a chunk never changes a
result (see :mod:`.grouping`), so the plan may depend on ``jobs`` freely.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .points import RunPoint
from .worker import Task

DEFAULT_BATCH_SIZE = 32
MAX_SINGLE_CHUNK = 8
TASKS_PER_WORKER = 4  # for single points: enough tasks to keep every worker busy to the end


def plan_tasks(
    points: Sequence[RunPoint],
    *,
    jobs: int = 1,
    batch: bool = True,
    batch_size: int = DEFAULT_BATCH_SIZE,
    record: str = "none",
    fingerprint: str | None = None,
) -> list[Task]:
    """Tasks covering every point once, in grid order of their first point."""
    jobs = max(1, jobs)
    groups: dict[tuple, list[RunPoint]] = {}
    singles: list[RunPoint] = []
    for p in points:
        if batch and p.backend != "single" and p.batch_key is not None:
            groups.setdefault((p.backend, p.batch_key), []).append(p)
        else:
            singles.append(p)
    tasks: list[Task] = []
    for (backend, _), members in groups.items():
        size = max(1, min(batch_size, math.ceil(len(members) / jobs)))
        for i in range(0, len(members), size):
            tasks.append(Task(tuple(members[i : i + size]), backend, record, 1, fingerprint))
    if singles:
        size = max(1, min(MAX_SINGLE_CHUNK, math.ceil(len(singles) / (TASKS_PER_WORKER * jobs))))
        for i in range(0, len(singles), size):
            tasks.append(Task(tuple(singles[i : i + size]), "single", record, 1, fingerprint))
    tasks.sort(key=lambda t: t.points[0].index)
    return tasks
