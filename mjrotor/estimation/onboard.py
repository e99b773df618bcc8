"""A controller flown on an estimate: the policy the engine calls with the truth, which the
controller never sees.

At each control tick, :class:`EstimatedPolicy` hands the estimator the sensor samples stamped
since the last tick (:meth:`mjrotor.sensors.SensorSuite.take`), builds a
:class:`~mjrotor.physics.state.VehicleState` of the estimate (the rotor speeds are the truth: the
ESCs report them) and calls the controller with it. It logs the estimate at every tick for the
trajectory and the recording; ``truth`` passes the true state through (the same loop, no sensors).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..model.airframe import Airframe
from ..physics.commands import Policy
from ..physics.state import VehicleState
from ..sensors.suite import Sample, SensorSuite
from ..util.errors import InputError
from .complementary import ComplementaryFilter
from .ekf import ErrorStateEkf, Estimate

ESTIMATORS = ("truth", "ekf", "complementary")


class Estimator(Protocol):
    name: str

    def process(self, samples: list[Sample]) -> None: ...

    def estimate(self) -> Estimate: ...


def make_estimator(name: str, airframe: Airframe, initial: VehicleState) -> Estimator:
    """An estimator by name, started at the initial pose (``truth`` has none: None is refused)."""
    start = (airframe, initial.position, initial.quaternion, initial.velocity, initial.time)
    if name == "ekf":
        return ErrorStateEkf(*start)
    if name == "complementary":
        return ComplementaryFilter(*start)
    raise InputError(f"unknown estimator {name!r}; expected one of {', '.join(ESTIMATORS)}")


class EstimatedPolicy:
    """``controller`` flown on ``estimator``'s estimate from ``suite``'s samples."""

    def __init__(self, controller: Policy, suite: SensorSuite, estimator: Estimator) -> None:
        self.controller, self.suite, self.estimator = controller, suite, estimator
        self.period = controller.period
        self._rows: list[np.ndarray] = []  # time, p(3), v(3), q(4), w(3) per tick

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        self.estimator.process(self.suite.take(t))
        e = self.estimator.estimate()
        self._rows.append(np.concatenate([[t], e.position, e.velocity, e.quaternion, e.omega_body]))
        seen = VehicleState(e.position, e.quaternion, e.velocity, e.omega_body, state.rotor_omega2, t)
        return self.controller(t, seen)

    def streams(self) -> dict[str, np.ndarray]:
        """The estimate at each control tick: ``estimate.time``, ``.position``, ``.velocity``, ``.quaternion``,
        ``.omega_body``."""
        rows = np.array(self._rows).reshape(-1, 14)
        return {
            "estimate.time": rows[:, 0], "estimate.position": rows[:, 1:4], "estimate.velocity": rows[:, 4:7],
            "estimate.quaternion": rows[:, 7:11], "estimate.omega_body": rows[:, 11:14],
        }
