"""Write a :class:`~mjrotor.types.telemetry.FlightLog` as a neutral flight-log CSV (:mod:`.columns`).

The file is written atomically (a temporary file renamed into place) in blocks of
:data:`BLOCK_ROWS` rows, with ``#`` comment lines first that state the frames and where the log
comes from. Numbers are written with 12 significant digits.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ..types.telemetry import FlightLog
from ..util.atomic import atomic_path
from .columns import GROUPS, header_for

BLOCK_ROWS = 20_000
NUMBER_FORMAT = "%.12g"
FRAMES = ("frames: world z up; body FLU (x forward, y left, z up); quaternion w x y z rotating body vectors into "
          "the world; SI units (m, s, rad, N, V); rotor speeds omega_i rad/s, commands u_i normalised 0..1")


def table_of(log: FlightLog) -> tuple[list[str], list[np.ndarray]]:
    """The header and the column blocks (each (T, k)) of ``log``."""
    series = log.present()
    names = header_for(series, log.n_rotors)
    blocks = [log.time[:, None]]
    for g in GROUPS:
        if g.series == "time" or g.series not in series:
            continue
        arr = np.asarray(getattr(log, g.series), dtype=float)
        blocks.append(arr[:, None] if arr.ndim == 1 else arr)
    return names, blocks


def write_csv_log(path: str | os.PathLike, log: FlightLog, comments: Sequence[str] = ()) -> None:
    """Write ``log`` to ``path`` (atomically)."""
    names, blocks = table_of(log)
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(f"# {FRAMES}\n")
            for c in comments:
                for line in str(c).splitlines():
                    fh.write(f"# {line}\n")
            fh.write(",".join(names) + "\n")
            for i in range(0, log.n_samples, BLOCK_ROWS):
                rows = np.concatenate([b[i : i + BLOCK_ROWS] for b in blocks], axis=1)
                np.savetxt(fh, rows, fmt=NUMBER_FORMAT, delimiter=",")
            fh.flush()
            os.fsync(fh.fileno())
