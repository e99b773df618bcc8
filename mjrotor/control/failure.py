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

import math
from typing import Any

import numpy as np

from ..model.mjcf import MOTOR_OFF
from ..types.state import VehicleState
from .loop import CompiledLoop, Pilot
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

    # -- flown compiled (mjrotor.control.loop) --------------------------------------------------
    def pilot(self, engine: Any, vehicles: list[int] | None = None, one: bool | None = None) -> Pilot | None:
        if type(self).__call__ is not RotorFailure.__call__:
            return None
        p = self.controller.pilot(engine, vehicles, one)
        return None if p is None else p.wrap(_Failing(self))

    def compiled_loop(self, engine: Any) -> CompiledLoop | None:
        p = self.pilot(engine)
        return None if p is None else p.loop(engine, [p])


class _Failing:
    """What a :class:`RotorFailure` does in a compiled loop: the motor off from ``time``, the
    controller told at ``detect_time`` (events a segment of ticks ends at)."""

    def __init__(self, failure: RotorFailure) -> None:
        self.f = failure

    def next_event(self, t: float) -> float:
        f = self.f
        ahead = [x for x in (math.inf if f.detected else f.detect_time, f.time) if t < x - TICK_TOLERANCE]
        return min(ahead, default=math.inf)

    def at(self, t: float, rotor_omega2: np.ndarray) -> None:
        f = self.f
        if not f.detected and t >= f.detect_time - TICK_TOLERANCE:
            f.controller.fail_rotor(f.rotor)
            f.detected = True

    def prepare(self, pilot: Pilot, t: float) -> None:
        if t >= self.f.time - TICK_TOLERANCE:
            off = np.zeros((len(pilot.vehicles), self.f.controller.n_rotors), dtype=bool)
            off[:, self.f.rotor] = True
            pilot.off = off

    def finish(self, pilot: Pilot, ticks: np.ndarray, out: np.ndarray, watch: np.ndarray) -> None:
        pass
