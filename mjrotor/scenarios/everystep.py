"""Metrics over every physics step of a flight that keeps only every k-th sample.

A long flight keeps a sample every ``record_every`` steps (:func:`mjrotor.scenarios.flight.plan`);
the metrics that reduce over samples (a maximum, an RMS) would then miss what happened between
kept samples. A scenario that declares its reductions (``Scenario.every_step``) has them computed
here, exactly, from every step the engine flies (an engine observer: only running maxima and sums
are kept), and its metric function evaluated on the kept samples supplies the rest (final values,
predictions: the last sample is always kept). A scenario without the declaration keeps every step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..physics.engine import Chunk
from ..types.trajectory import Trajectory
from ..util.rotations import quat_to_euler


@dataclass
class Samples:
    """One vehicle's states at some steps: time (k,), position (k, 3), quaternion (k, 4), velocity (k, 3)."""

    time: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    velocity: np.ndarray

    @property
    def euler(self) -> np.ndarray:
        return quat_to_euler(self.quaternion)


# a reduction: ("max" or "rms", the per-sample value (k,) of some samples)
Reduction = tuple[str, Callable[[Samples], np.ndarray]]


class EveryStepMetrics:
    """An engine observer that reduces per-sample values over every step of a run (vehicle 0).

    ``result(traj)`` is ``metrics(traj)`` (the scenario's function on the kept samples) with the
    declared reductions replaced by their values over every step and the first sample."""

    def __init__(self, reductions: dict[str, Reduction], metrics: Callable[[Trajectory], dict]) -> None:
        self.reductions = reductions
        self.metrics = metrics
        self.max = dict.fromkeys(reductions, -np.inf)
        self.sq = dict.fromkeys(reductions, 0.0)
        self.n = 0

    def _add(self, s: Samples) -> None:
        for key, (kind, value) in self.reductions.items():
            v = np.asarray(value(s), dtype=float)
            if kind == "max":
                self.max[key] = max(self.max[key], float(v.max()))
            else:
                self.sq[key] += float(np.sum(v**2))
        self.n += int(s.time.shape[0])

    def on_chunk(self, chunk: Chunk) -> None:
        L, st = chunk.layout, chunk.states[0]
        self._add(Samples(st[:, L.time], st[:, L.position], st[:, L.quaternion], st[:, L.velocity]))

    def result(self, traj: Trajectory) -> dict:
        first = Samples(traj.time[:1], traj.position[:1], traj.quaternion[:1], traj.velocity[:1])
        self._add(first)
        out = self.metrics(traj)
        for key, (kind, _) in self.reductions.items():
            out[key] = self.max[key] if kind == "max" else float(np.sqrt(self.sq[key] / self.n))
        return out
