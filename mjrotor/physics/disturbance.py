"""Disturbance vector d of eq. (9): an external force (E-frame) and torque (B-frame) over time.

Profiles: ``constant``; ``pulse`` (on between start and start + duration); ``gust`` (a
1 - cos gust, 0 -> peak -> 0 over ``duration``); or any function of time returning the 6-vector
[Fx Fy Fz (E-frame, N), Tx Ty Tz (B-frame, N m)]. Both the MuJoCo simulator and the analytic
model hold d over each physics step at its value at the step's start (zero-order hold).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

PROFILES = ("constant", "pulse", "gust")


@dataclass(frozen=True)
class Disturbance:
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N, E-frame
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N m, B-frame
    profile: str = "constant"
    start: float = 0.0  # s
    duration: float = float("inf")  # s
    function: Callable[[float], np.ndarray] | None = None  # overrides the above when given

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ValueError(f"unknown disturbance profile {self.profile!r}; expected one of {', '.join(PROFILES)}")
        object.__setattr__(self, "force", np.asarray(self.force, dtype=float).reshape(3))
        object.__setattr__(self, "torque", np.asarray(self.torque, dtype=float).reshape(3))

    @property
    def is_zero(self) -> bool:
        return self.function is None and not (np.any(self.force) or np.any(self.torque))

    def envelope(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if self.profile == "constant":
            return np.ones_like(t)
        inside = (t >= self.start) & (t < self.start + self.duration)
        if self.profile == "pulse":
            return inside.astype(float)
        phase = (t - self.start) / self.duration
        return np.where(inside, 0.5 * (1.0 - np.cos(2.0 * np.pi * phase)), 0.0)

    def sample(self, times: np.ndarray) -> np.ndarray:
        """d at each time, (T, 6)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if self.function is not None:
            return np.array([np.asarray(self.function(float(t)), dtype=float).reshape(6) for t in times])
        return self.envelope(times)[:, None] * np.r_[self.force, self.torque][None, :]


NO_DISTURBANCE = Disturbance()
