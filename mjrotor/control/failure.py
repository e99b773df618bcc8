"""A rotor failure, injected honestly into a closed-loop run.

:class:`RotorFailure` wraps the controller as the policy the simulator calls. From ``time`` on,
the failed rotor's motor is switched off *after* the controller has spoken (command MOTOR_OFF: the
plant side; the recorded commands, which the cross-check replays, carry it): a motor on w then
gives no torque and the rotor free-wheels down against its own drag (the paper's motor on w^2
decays with its lag). At ``time + detect_delay`` the controller is told, as failure
detection would tell it, and rebuilds its allocation without that column
(:meth:`~mjrotor.control.position_cascade.CascadeController.fail_rotor`).
"""

from __future__ import annotations

import numpy as np

from ..model.mjcf import MOTOR_OFF
from ..types.state import VehicleState
from .position_cascade import CascadeController

TICK_TOLERANCE = 1e-9  # s


class RotorFailure:
    """Policy: ``controller`` with rotor ``rotor`` (0-based) failing at ``time`` (s)."""

    def __init__(self, controller: CascadeController, rotor: int, time: float, detect_delay: float = 0.0) -> None:
        self.controller = controller
        self.period = controller.period
        self.rotor = int(rotor)
        self.time = float(time)
        self.detect_time = self.time + float(detect_delay)
        self.detected = False

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        if not self.detected and t >= self.detect_time - TICK_TOLERANCE:
            self.controller.fail_rotor(self.rotor)
            self.detected = True
        out = self.controller(t, state)
        if t >= self.time - TICK_TOLERANCE:
            out[..., self.rotor] = MOTOR_OFF
        return out
