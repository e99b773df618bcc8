"""Betaflight's configuration for a flight: the CLI lines mjrotor sends before it saves.

* the mixer and its yaw sense for the airframe (:mod:`.mixer`);
* the switches: ARM on AUX1 (high), the flight mode on AUX2 (low acro, middle HORIZON, high
  ANGLE), as the RC link sends them (:func:`channels_us`);
* the rates, set explicitly to the values the rate curve is computed from (:class:`Rates`,
  Betaflight 4.6's defaults unless given);
* ``pwr_on_arm_grace = 0`` (no 5 s wait after power-on: the script's own wait covers the gyro
  calibration); the IMU's mounting as the board alignment, when it is not level.

Betaflight's sticks: ``rcCommand = rcData - 1500`` for roll, pitch and yaw (yaw negated inside:
stick right yaws right), throttle mapped from ``min_check`` (1050 us) to 2000 us onto 0..1, motor
output = 1000 us + idle (``motor_idle`` 5.5 %) + throttle x (the rest of the range) + the mix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.airframe import Airframe
from ..errors import FirmwareSetupError
from ..rc import ARM, MODE, PITCH, ROLL, THROTTLE, YAW
from .mixer import MixerChoice

MIN_CHECK_US = 1050.0  # min_check: the throttle's zero
MOTOR_IDLE = 0.055  # motor_idle 550 (0.01 %): the armed motors' floor, of the output range
AUX_ARM, AUX_MODE = 4, 5  # channel indices of AUX1 and AUX2 (AETR1234)
SWITCH_US = (1000, 1500, 2000)  # a switch's low, middle and high


@dataclass(frozen=True)
class Rates:
    """Betaflight's ACTUAL rates per axis (roll, pitch, yaw): centre sensitivity (``rc_rate``,
    x 10 deg/s), max rate (``srate``, x 10 deg/s), expo (0..100); the rate limit (deg/s)."""

    rc_rate: tuple[int, int, int] = (7, 7, 7)
    srate: tuple[int, int, int] = (67, 67, 67)
    expo: tuple[int, int, int] = (0, 0, 0)
    rate_limit: tuple[int, int, int] = (1998, 1998, 1998)

    def cli(self) -> list[str]:
        lines = ["set rates_type = ACTUAL"]
        for i, axis in enumerate(("roll", "pitch", "yaw")):
            lines += [f"set {axis}_rc_rate = {self.rc_rate[i]}", f"set {axis}_srate = {self.srate[i]}",
                      f"set {axis}_expo = {self.expo[i]}", f"set {axis}_rate_limit = {self.rate_limit[i]}"]
        return lines

    def rate_deg_s(self, axis: int, stick: float) -> float:
        """The rate (deg/s) the ACTUAL curve gives for a stick deflection in [-1, 1] on ``axis``
        (0 roll, 1 pitch, 2 yaw): ``x c + max(0, s - c) |x| (x^5 e + x (1 - e))``, c and s the
        centre and max rates, limited to the rate limit."""
        x = float(np.clip(stick, -1.0, 1.0))
        c = 10.0 * self.rc_rate[axis]
        s = 10.0 * self.srate[axis]
        e = self.expo[axis] / 100.0
        expof = abs(x) * (x**5 * e + x * (1.0 - e))
        rate = x * c + max(0.0, s - c) * expof
        return float(np.clip(rate, -self.rate_limit[axis], self.rate_limit[axis]))


def switch_lines() -> list[str]:
    return [
        "aux 0 0 0 1700 2100 0 0",  # ARM (box 0) on AUX1, high
        "aux 1 1 1 1700 2100 0 0",  # ANGLE (box 1) on AUX2, high
        "aux 2 2 1 1300 1700 0 0",  # HORIZON (box 2) on AUX2, middle
    ]


def alignment_lines(airframe: Airframe) -> list[str]:
    """The board alignment for an IMU mounted rotated (whole degrees, as Betaflight takes it)."""
    sensors = airframe.sensors
    imu = getattr(sensors, "imu", None) if sensors is not None else None
    if imu is None:
        return []
    roll, pitch, yaw = (float(a) for a in imu.orientation)
    if roll == pitch == yaw == 0.0:
        return []
    if any(abs(a - round(a)) > 1e-9 for a in (roll, pitch, yaw)):
        raise FirmwareSetupError(f"{airframe.source}: sensors.imu.orientation {[roll, pitch, yaw]}: Betaflight's board "
                                 "alignment takes whole degrees")
    # the IMU's frame relative to the body, FLU roll-pitch-yaw -> Betaflight's alignment (its pitch and
    # yaw about its own y (left) and z (up) axes: the same senses)
    return [f"set align_board_roll = {int(round(roll))}", f"set align_board_pitch = {int(round(pitch))}",
            f"set align_board_yaw = {int(round(yaw))}"]


def cli_lines(airframe: Airframe, mixer: MixerChoice, rates: Rates) -> list[str]:
    """Every CLI line of the configuration, in order (``save`` not included)."""
    return [*mixer.cli(), *switch_lines(), *rates.cli(), "set pwr_on_arm_grace = 0", *alignment_lines(airframe)]


def hover_throttle(airframe: Airframe) -> float:
    """The throttle stick (0..1) whose motor output spins the rotors at their hover speed, in
    still air, with the ESC model w = u w_max (:mod:`.link`): u_hover = w_hover / w_max, motor
    output u = idle + (1 - idle) x throttle, throttle = (stick_us - min_check) / (2000 - min_check)."""
    from ...model.cas import hover_allocation

    omega = np.sqrt(np.clip(hover_allocation(airframe).omega2, 0.0, None))
    u = float(np.mean(omega / airframe.omega_max))
    throttle = (u - MOTOR_IDLE) / (1.0 - MOTOR_IDLE)
    stick_us = MIN_CHECK_US + throttle * (2000.0 - MIN_CHECK_US)
    return float(np.clip((stick_us - 1000.0) / 1000.0, 0.0, 1.0))


def channels_us(values: np.ndarray, out: list[int]) -> list[int]:
    """The neutral channels (:data:`mjrotor.firmware.rc.CHANNELS`) as Betaflight's 16 channel
    pulses in us (AETR, AUX1 arm, AUX2 mode), written into ``out``."""
    out[0] = int(round(1500.0 + 500.0 * values[ROLL]))
    out[1] = int(round(1500.0 + 500.0 * values[PITCH]))
    out[2] = int(round(1000.0 + 1000.0 * values[THROTTLE]))
    out[3] = int(round(1500.0 + 500.0 * values[YAW]))
    out[AUX_ARM] = SWITCH_US[2] if values[ARM] > 0.5 else SWITCH_US[0]
    out[AUX_MODE] = SWITCH_US[int(values[MODE])]
    return out
