"""A controller flown on an estimate: the policy the engine calls with the truth, which the
controller never sees.

At each control tick, :class:`EstimatedPolicy` hands the estimator the sensor samples stamped
since the last tick (:meth:`mjrotor.sensors.SensorSuite.take`), builds a
:class:`~mjrotor.types.state.VehicleState` of the estimate (the rotor speeds are the truth: the
ESCs report them) and calls the controller with it. It logs the estimate at every tick for the
trajectory and the recording; ``truth`` passes the true state through (the same loop, no sensors).
:func:`fly_on_estimate` sets one up aligned at the start (the estimator's position where the
vehicle's GPS puts it, the controller's positions relative to that home).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..model.airframe import Airframe
from ..sensors.suite import Sample, SensorSuite
from ..types.commands import Policy
from ..types.state import VehicleState
from ..util.errors import InputError
from .complementary import ComplementaryFilter
from .ekf import ErrorStateEkf, Estimate

ESTIMATORS = ("truth", "ekf", "complementary")
ALIGN_S = 2.0  # s of IMU readings at rest before the flight, for the gyro bias (0.002 deg/s of white noise left)


class Estimator(Protocol):
    name: str

    def process(self, samples: list[Sample]) -> None: ...

    def estimate(self) -> Estimate: ...


def make_estimator(name: str, airframe: Airframe, initial: VehicleState, offset=None) -> Estimator:
    """An estimator by name, started at the initial pose moved by ``offset`` (m; where its position
    sensor puts the vehicle, :meth:`~mjrotor.sensors.SensorSuite.start_offset`)."""
    position = np.asarray(initial.position, dtype=float) + (0.0 if offset is None else np.asarray(offset, dtype=float))
    start = (airframe, position, initial.quaternion, initial.velocity, initial.time)
    if name == "ekf":
        return ErrorStateEkf(*start)
    if name == "complementary":
        return ComplementaryFilter(*start)
    raise InputError(f"unknown estimator {name!r}; expected one of {', '.join(ESTIMATORS)}")


class EstimatedPolicy:
    """``controller`` flown on ``estimator``'s estimate from ``suite``'s samples, its position
    relative to ``home`` (m: where the estimate put the vehicle at the start, less where it was)."""

    def __init__(self, controller: Policy, suite: SensorSuite, estimator: Estimator, home=None) -> None:
        self.controller, self.suite, self.estimator = controller, suite, estimator
        suite.live = True  # the suite keeps its samples until the estimator takes them
        self.period = controller.period
        self.home = np.zeros(3) if home is None else np.asarray(home, dtype=float)
        self._rows: list[np.ndarray] = []  # time, p(3), v(3), q(4), w(3) per tick

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        self.estimator.process(self.suite.take(t))
        e = self.estimator.estimate()
        self._rows.append(np.concatenate([[t], e.position, e.velocity, e.quaternion, e.omega_body]))
        seen = VehicleState(e.position - self.home, e.quaternion, e.velocity, e.omega_body, state.rotor_omega2, t)
        return self.controller(t, seen)

    def streams(self) -> dict[str, np.ndarray]:
        """The estimate at each control tick: ``estimate.time``, ``.position``, ``.velocity``, ``.quaternion``,
        ``.omega_body``."""
        rows = np.array(self._rows).reshape(-1, 14)
        return {
            "estimate.time": rows[:, 0], "estimate.position": rows[:, 1:4], "estimate.velocity": rows[:, 4:7],
            "estimate.quaternion": rows[:, 7:11], "estimate.omega_body": rows[:, 11:14],
        }


def fly_on_estimate(controller: Policy, suite: SensorSuite, name: str, airframe: Airframe,
                    initial: VehicleState) -> EstimatedPolicy:
    """``controller`` flown on estimator ``name``, aligned as a flight controller is before take-off.

    The estimator starts where the vehicle's position sensors put it (the GPS's error at the start:
    :meth:`~mjrotor.sensors.SensorSuite.start_offset`), and the controller sees positions relative
    to that start, as PX4 flies a mission relative to the home its estimator set: the scenario's
    references are relative to the start, so no jump greets the first fix, and the GPS's error
    (and its slow drift) is what the vehicle flies off the truth by. Before the flight the IMU
    stands still for ALIGN_S seconds and the estimator takes the gyro's bias from it
    (``align_gyro``), as PX4 and ArduPilot calibrate the gyro at rest before arming."""
    offset = suite.start_offset()
    estimator = make_estimator(name, airframe, initial, offset)
    align = getattr(estimator, "align_gyro", None)
    if align is not None:  # the gyro's bias from the IMU at rest before take-off
        _, gyro = suite.imu_at_rest(ALIGN_S, initial.quaternion)
        align(gyro, ALIGN_S)
    return EstimatedPolicy(controller, suite, estimator, home=offset)
