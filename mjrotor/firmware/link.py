"""What a firmware in the loop is to mjrotor: a :class:`FirmwareLink`.

The bridge (:mod:`.bridge`) flies mjrotor's physics and sensors and talks to the firmware only
through this protocol, once per firmware loop: it hands over the loop's :class:`SensorFrame` (the
IMU as mjrotor's sensor models measure it, the attitude, velocity, position, pressure) and the RC
channels (:mod:`.rc`'s neutral order), and takes back the motor outputs, normalised to [0, 1] and
already in the airframe's rotor order. Frames are mjrotor's (body FLU, world Z up); each link
converts to its firmware's own. A lock-step link's firmware computes exactly one loop per frame
(``receive`` waits for it); a real-time one runs on the wall clock (``receive`` returns its newest
outputs, or None when none came since the last call).

Betaflight's SITL is one link (:class:`mjrotor.firmware.betaflight.link.BetaflightLink`); PX4's
MAVLink simulator interface (HIL_SENSOR / HIL_STATE_QUATERNION in, HIL_ACTUATOR_CONTROLS out,
lock step on its own timestamps) and ArduPilot's JSON interface (servo packets in, a JSON state
out, one reply per frame) fit the same three calls without touching the physics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..util.constants import GRAVITY


@dataclass
class SensorFrame:
    """One firmware loop's inputs, mjrotor's frames; the bridge refills one object every loop."""

    time: float = 0.0  # s, simulated
    gyro: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad/s, the IMU's frame (FLU mounted level)
    specific_force: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, GRAVITY]))  # m/s^2, IMU frame
    quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))  # w x y z, body -> world
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m/s, world
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m, world
    pressure: float = 101325.0  # Pa, static


class FirmwareLink(Protocol):
    """A running firmware, ready for its first frame (see the module docstring)."""

    name: str  # what is flying, for reports: "Betaflight 4.6.0 SITL (lock step, 8000 Hz)"
    period: float  # s: one firmware loop (the bridge's tick)
    lockstep: bool
    n_motors: int

    def hover_throttle(self) -> float:
        """The throttle stick (0..1) at which the motor outputs would hold the vehicle's weight."""
        ...

    def send(self, frame: SensorFrame, rc: np.ndarray) -> None:
        """One loop's sensors and RC channels (:data:`mjrotor.firmware.rc.CHANNELS`)."""
        ...

    def receive(self) -> np.ndarray | None:
        """The motor outputs (n_motors,) in [0, 1], airframe rotor order (lock step: of the last frame)."""
        ...

    def describe(self) -> dict:
        """What the report shows of the firmware: version, build, mixer, rates, motor order."""
        ...

    def close(self) -> None:
        """End the firmware (also when it has failed); callable more than once."""
        ...
