"""Rotor command sources: open-loop held commands and closed-loop policies.

Commands are squared rotor speeds Omega = w^2 (rad^2/s^2), one column per rotor. A source
changes its output once per control period and holds it in between (zero-order hold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..util.errors import InputError
from .state import VehicleState


@dataclass(frozen=True)
class HeldCommands:
    """Open loop: row k of ``omega2`` (K, N) is applied over [k period, (k + 1) period)."""

    omega2: np.ndarray
    period: float

    def per_step(self, n_steps: int, dt: float) -> np.ndarray:
        """The command of each physics step, (n_steps, N); the last row holds past the end."""
        starts = np.arange(n_steps) * dt
        rows = np.minimum(np.floor(starts / self.period + 1e-9).astype(int), len(self.omega2) - 1)
        return np.asarray(self.omega2, dtype=float)[rows]

    @classmethod
    def constant(cls, omega2: np.ndarray, duration: float) -> HeldCommands:
        return cls(np.asarray(omega2, dtype=float).reshape(1, -1), period=max(duration, 1e-12))

    @classmethod
    def segments(cls, pieces: list[tuple[float, np.ndarray]], period: float) -> HeldCommands:
        """Piecewise-constant commands from (duration, omega2) pieces, sampled every ``period``."""
        rows = []
        for duration, omega2 in pieces:
            if not duration >= 0:
                raise InputError(f"a command segment lasts {duration} s; expected a duration >= 0")
            n = int(round(duration / period))
            rows.append(np.repeat(np.asarray(omega2, dtype=float).reshape(1, -1), n, axis=0))
        return cls(np.concatenate(rows, axis=0), period)


class Policy(Protocol):
    """Closed loop: called once per control period with the reported state; returns Omega (N,)."""

    period: float

    def __call__(self, t: float, state: VehicleState) -> np.ndarray: ...
