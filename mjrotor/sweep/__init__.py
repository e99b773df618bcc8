"""Headless batch sweeps: grids of runs, parallel on one machine or distributed on Ray, resumable.

    mjrotor sweep scripts/sweeps/paper.yaml --jobs 2 --out sweeps_out/paper     # or python -m mjrotor.sweep

One module per job:

* :mod:`.spec` - the sweep file: validation (file:line: field: message) and expansion to runs;
* :mod:`.paths` - airframe field paths (``rotors[*].tilt_deg``): parse, check, set;
* :mod:`.points` - a run's resolved inputs and its stable ``run_id``;
* :mod:`.grouping` - which points fly together (mujoco.rollout, mjrotor.physics.batch) and flying them;
* :mod:`.worker` - one task's points in a worker: analyses, flight, metrics, cross-check, .rrd;
* :mod:`.plan` - cutting the runs to do into tasks;
* :mod:`.local`, :mod:`.ray_executor` - the executors;
* :mod:`.results` - crash-safe parts, the compacted Parquet table and its CSV;
* :mod:`.tables`, :mod:`.report`, :mod:`.plot` - what a person reads at the end;
* :mod:`.driver` - :func:`run_sweep`, tying it together; :mod:`mjrotor.cli.sweep` - the command line.

Names are imported lazily (PEP 562): a worker process imports only what it runs.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "RunPoint": "points",
    "SweepError": "spec",
    "SweepReport": "report",
    "SweepSpec": "spec",
    "expand": "spec",
    "load_sweep": "spec",
    "parse_sweep": "spec",
    "run_sweep": "driver",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mjrotor.sweep' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
