"""Rotor command sources: open-loop held commands and closed-loop policies.

Commands are squared rotor speeds Omega = w^2 (rad^2/s^2), one column per rotor. A source
changes its output once per control period and holds it in between (zero-order hold).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..util.errors import InputError
from .state import VehicleState


@dataclass(frozen=True)
class HeldCommands:
    """Open loop: row k of ``omega2`` (K, N) is applied over [k period, (k + 1) period)."""

    omega2: np.ndarray
    period: float

    def per_step(self, n_steps: int, dt: float, start: int = 0) -> np.ndarray:
        """The command of each physics step ``start`` .. ``n_steps - 1``, (n_steps - start, N); the last
        row holds past the end (a chunk of a run costs its own length, not the run's)."""
        starts = np.arange(start, n_steps) * dt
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
    """Closed loop: called once per control period with the reported state; returns Omega (N,)
    for one vehicle's state, (B, N) for a batch's."""

    period: float

    def __call__(self, t: float, state: VehicleState) -> np.ndarray: ...


class GroupedPolicy:
    """One batched policy from several: policy g drives the vehicles ``groups[g]`` (index arrays).

    For a batch of different airframes, each flown by its own controller (gains derived from its
    own mass and inertia). The loop runs over the groups, not the vehicles; vehicles that share an
    airframe share one call; a group of one vehicle gets its policy's one-vehicle (fast) path."""

    def __init__(self, policies: Sequence[Policy], groups: Sequence[Sequence[int]], n_vehicles: int,
                 n_rotors: int) -> None:
        periods = {float(p.period) for p in policies}
        if len(periods) != 1:
            raise InputError(f"grouped policies must share a control period, got {sorted(periods)}")
        self.period = periods.pop()
        self.policies = list(policies)
        self.groups = [np.asarray(g, dtype=int) for g in groups]
        self.shape = (n_vehicles, n_rotors)

    def compiled_loop(self, engine: Any) -> Any:
        """The groups flown inside ``engine``'s compiled stepping, when every policy offers its part
        (``pilot``, :mod:`mjrotor.control.loop`); None otherwise (then each is called from Python)."""
        pilots = []
        for policy, idx in zip(self.policies, self.groups, strict=True):
            make = getattr(policy, "pilot", None)
            pilot = None if make is None else make(engine, [int(i) for i in idx], len(idx) == 1)
            if pilot is None:
                return None
            pilots.append(pilot)
        return pilots[0].loop(engine, pilots) if pilots else None

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        out = np.empty(self.shape)
        for policy, idx in zip(self.policies, self.groups, strict=True):
            if len(idx) == 1:
                i = int(idx[0])
                out[i] = policy(t, state[i])
            else:
                out[idx] = policy(t, state[idx])
        return out
