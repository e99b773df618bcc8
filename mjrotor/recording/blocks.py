"""Sending temporal data in blocks of rows with ``send_columns`` (never per-step ``log``)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import rerun as rr

from .entities import TIMELINE

BLOCK_ROWS = 4096  # rows per send_columns call: chunks of a size the viewer handles well


def row_blocks(n_rows: int, size: int | None = None) -> Iterator[slice]:
    """Consecutive slices covering ``range(n_rows)``, each at most ``size`` (default BLOCK_ROWS) long."""
    size = BLOCK_ROWS if size is None else size
    if size < 1:
        raise ValueError(f"block size must be >= 1, got {size}")
    for start in range(0, n_rows, size):
        yield slice(start, min(start + size, n_rows))


def send_scalars(rec: rr.RecordingStream, entity: str, time: np.ndarray, values: np.ndarray) -> None:
    """Log ``values`` (T,) or (T, k) as float64 Scalars on the ``sim_time`` timeline, in blocks."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    if len(values) != len(time):
        raise ValueError(f"{entity}: {len(values)} rows of values for {len(time)} times")
    for rows in row_blocks(len(time)):
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=time[rows])],
            columns=rr.Scalars.columns(scalars=values[rows]),
        )
